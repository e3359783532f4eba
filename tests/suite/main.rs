//! The suite's one test binary: every file of tests/ but those that need a process of their own
//! (Cargo.toml's other [[test]] targets, which count allocations with a global allocator). One binary links once instead of once per file, and its tests share the test
//! threads instead of waiting, file by file, for each file's slowest test. Each file is a module
//! (`cargo test --test suite -- long_render::` runs one); the helpers they share are declared
//! here once.
#![allow(dead_code)]

#[path = "../common/mod.rs"]
mod common;
#[path = "../support/ggx_f64.rs"]
mod ggx_f64;
#[path = "../common/gltf_writer.rs"]
mod gltf_writer;
#[path = "../support/golden.rs"]
mod golden;
#[path = "../support/iridescence_f64.rs"]
mod iridescence_f64;
#[path = "../support/light_bvh_f64.rs"]
mod light_bvh_f64;
#[path = "../support/lobe_bins.rs"]
mod lobe_bins;
#[path = "../data/models/Beacon/make_beacon.rs"]
mod make_beacon;
#[path = "../support/material_f64.rs"]
mod material_f64;
#[path = "../support/material_sampling.rs"]
mod material_sampling;
#[path = "../support/mitsuba_compare.rs"]
mod mitsuba_compare;

#[path = "../adaptive.rs"]
mod adaptive;
#[path = "../allocators.rs"]
mod allocators;
#[path = "../animation.rs"]
mod animation;
#[path = "../anisotropic_bsdf.rs"]
mod anisotropic_bsdf;
#[path = "../anisotropic_frame.rs"]
mod anisotropic_frame;
#[path = "../anisotropy_mitsuba.rs"]
mod anisotropy_mitsuba;
#[path = "../ao.rs"]
mod ao;
#[path = "../aov.rs"]
mod aov;
#[path = "../aov_exr.rs"]
mod aov_exr;
#[path = "../backends.rs"]
mod backends;
#[path = "../bsdf_sampling.rs"]
mod bsdf_sampling;
#[path = "../clearcoat_bsdf.rs"]
mod clearcoat_bsdf;
#[path = "../cli.rs"]
mod cli;
#[path = "../cli_flags.rs"]
mod cli_flags;
#[path = "../compare_cli.rs"]
mod compare_cli;
#[path = "../compressed_assets.rs"]
mod compressed_assets;
#[path = "../render_compare.rs"]
mod render_compare;
#[path = "../render_tests_cli.rs"]
mod render_tests_cli;
// Also a target of its own (Cargo.toml: `test = false`), built without Open Image Denoise.
#[path = "../denoise.rs"]
mod denoise;
#[path = "../determinism.rs"]
mod determinism;
#[path = "../diffuse_transmission.rs"]
mod diffuse_transmission;
#[path = "../dispersion.rs"]
mod dispersion;
#[path = "../docs.rs"]
mod docs;
#[path = "../draco_meshes.rs"]
mod draco_meshes;
#[path = "../environment_sampling.rs"]
mod environment_sampling;
#[path = "../firefly_clamp.rs"]
mod firefly_clamp;
#[path = "../frame_graph.rs"]
mod frame_graph;
#[path = "../frame_runtime.rs"]
mod frame_runtime;
#[path = "../furnace_materials.rs"]
mod furnace_materials;
#[path = "../glass_bsdf.rs"]
mod glass_bsdf;
#[path = "../glass_mitsuba.rs"]
mod glass_mitsuba;
#[path = "../gltf_import.rs"]
mod gltf_import;
#[path = "../gltf_render.rs"]
mod gltf_render;
#[path = "../graph_compile.rs"]
mod graph_compile;
#[path = "../graph_dot.rs"]
mod graph_dot;
#[path = "../graph_random.rs"]
mod graph_random;
#[path = "../instance_order.rs"]
mod instance_order;
#[path = "../iridescence.rs"]
mod iridescence;
#[path = "../iridescent_glass.rs"]
mod iridescent_glass;
#[path = "../light_bvh.rs"]
mod light_bvh;
#[path = "../light_transport.rs"]
mod light_transport;
#[path = "../lights.rs"]
mod lights;
#[path = "../long_render.rs"]
mod long_render;
#[path = "../mirrored_instances.rs"]
mod mirrored_instances;
#[path = "../no_device.rs"]
mod no_device;
#[path = "../noise_view.rs"]
mod noise_view;
#[path = "../pass_timestamps.rs"]
mod pass_timestamps;
#[path = "../raw_rays.rs"]
mod raw_rays;
#[path = "../reference_image.rs"]
mod reference_image;
#[path = "../render_graph_gpu.rs"]
mod render_graph_gpu;
#[path = "../sampling.rs"]
mod sampling;
#[path = "../sheen_bsdf.rs"]
mod sheen_bsdf;
#[path = "../slurm_cluster.rs"]
mod slurm_cluster;
#[path = "../sobol.rs"]
mod sobol;
#[path = "../specialization.rs"]
mod specialization;
#[path = "../svgf.rs"]
mod svgf;
#[path = "../textures_gpu.rs"]
mod textures_gpu;
#[path = "../upload_limits.rs"]
mod upload_limits;
#[path = "../validation.rs"]
mod validation;
#[path = "../viewer.rs"]
mod viewer;
#[path = "../viewer_soak.rs"]
mod viewer_soak;
#[path = "../viewer_window.rs"]
mod viewer_window;

/// Every file of tests/ is a module above or a test target of its own in Cargo.toml: cargo's
/// automatic discovery is off (`autotests = false`), so a new file listed nowhere would never run.
/// The one file that is both is denoise.rs, whose own target `cargo test` skips (`test = false`):
/// it exists for the build without Open Image Denoise.
#[test]
fn every_test_file_runs_in_some_test_binary() {
    let root = env!("CARGO_MANIFEST_DIR");
    let here = include_str!("main.rs");
    let manifest = std::fs::read_to_string(format!("{root}/Cargo.toml")).expect("Cargo.toml");
    let mut lost = Vec::new();
    for entry in std::fs::read_dir(format!("{root}/tests")).expect("tests/") {
        let name = entry
            .expect("entry")
            .file_name()
            .to_string_lossy()
            .into_owned();
        if !name.ends_with(".rs") {
            continue;
        }
        let folded = here.contains(&format!("#[path = \"../{name}\"]"));
        let own = manifest.contains(&format!("path = \"tests/{name}\""))
            && !manifest.contains(&format!("path = \"tests/{name}\"\ntest = false"));
        if folded == own {
            lost.push(format!(
                "{name} (in the suite: {folded}, a target of its own: {own})"
            ));
        }
    }
    assert!(
        lost.is_empty(),
        "each test file must be in exactly one test binary: {lost:?}"
    );
}
