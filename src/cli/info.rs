//! `vkrt info`: the Vulkan devices, which ray-tracing paths each has, what `--backend auto`
//! picks on it, and whether the validation layer is installed.

use vkrt::gpu::RayTracingPath;

pub fn run() -> anyhow::Result<()> {
    let devices = vkrt::gpu::context::list_devices()?;
    if devices.is_empty() {
        println!("no Vulkan devices found");
    }
    for d in &devices {
        println!(
            "[{}] {} ({}, Vulkan {})",
            d.index, d.name, d.device_type, d.api_version
        );
        println!("    driver: {}", d.driver);
        println!(
            "    ray query: {}",
            if d.caps.supports(RayTracingPath::RayQuery) {
                "yes"
            } else {
                "no"
            }
        );
        println!(
            "    ray-tracing pipeline: {}",
            if d.caps.supports(RayTracingPath::Pipeline) {
                "yes"
            } else {
                "no"
            }
        );
        if !d.missing.is_empty() {
            println!("    missing: {}", d.missing.join(", "));
        }
        let auto = if d.caps.supports(RayTracingPath::RayQuery) {
            "ray query"
        } else if d.caps.supports(RayTracingPath::Pipeline) {
            "ray-tracing pipeline"
        } else {
            "none (no hardware ray tracing)"
        };
        println!("    --backend auto: {auto}");
    }
    println!(
        "validation layer: {}",
        if vkrt::gpu::context::validation_layer_available() {
            "installed"
        } else {
            "not installed"
        }
    );
    Ok(())
}
