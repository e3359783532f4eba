//! Set 0's one layout, the scene's: declared by `shaders_glsl/scene/set0.comp`, which uses every
//! binding of `lib/scene.glsl`, and imposed on every pipeline that uses the scene, whatever
//! subset of it that pipeline's shaders use. Every such pipeline then has the same set-0
//! `VkDescriptorSetLayout` (the layout cache shares identical ones), so the frame runtime writes
//! one scene set at start and every technique binds it: the root-signature slot model, one slot
//! per change frequency shared by all pipelines.
//!
//! ```text
//! shader's reflected layout  --impose-->  set 0 := the scene's (all bindings, all scene stages)
//!                                         sets 1, 2, push constants: the shader's own
//! ```
//!
//! A shader whose set 0 disagrees with the scene's (another name, type or count at a binding)
//! is an error naming the shader and the binding.

use crate::gpu::{GpuError, GpuResult};
use crate::shaders;
use shader_reflect::{set, stage, Binding, Layout};

/// Every stage that may read the scene: compute (ray queries), the ray-tracing stages and the
/// raster G-buffer's. Fixed, so that all set-0 layouts are the same.
pub const SCENE_STAGES: u32 = stage::COMPUTE
    | stage::VERTEX
    | stage::FRAGMENT
    | stage::RAYGEN
    | stage::MISS
    | stage::CLOSEST_HIT
    | stage::ANY_HIT;

/// The scene's set-0 bindings, visible to `SCENE_STAGES`.
pub fn scene_bindings() -> Vec<Binding> {
    shaders::SCENE_SET0_COMP
        .layout
        .bindings
        .iter()
        .filter(|b| b.set == set::FRAME)
        .map(|b| Binding {
            stages: SCENE_STAGES,
            ..b.clone()
        })
        .collect()
}

/// A layout holding only the scene's set 0 (for writing the scene set).
pub fn scene_only() -> Layout {
    let mut layout = shaders::SCENE_SET0_COMP.layout.clone();
    layout.bindings = scene_bindings().into();
    layout.blocks = layout
        .blocks
        .iter()
        .filter(|b| b.set == set::FRAME)
        .cloned()
        .collect::<Vec<_>>()
        .into();
    layout.push_constants = None;
    layout.push_constant_ranges = Vec::new().into();
    layout
}

/// `shader` (the reflected layout of `file`) with the scene's set 0 in place of its own; a
/// layout that uses nothing of set 0 is returned as it is.
pub fn impose(shader: &Layout, file: &str) -> GpuResult<Layout> {
    let own: Vec<&Binding> = shader
        .bindings
        .iter()
        .filter(|b| b.set == set::FRAME)
        .collect();
    if own.is_empty() {
        return Ok(shader.clone());
    }
    let scene = scene_bindings();
    for b in &own {
        let matches = scene
            .iter()
            .find(|s| s.binding == b.binding)
            .is_some_and(|s| s.name == b.name && s.kind == b.kind && s.count == b.count);
        if !matches {
            let expected = scene.iter().find(|s| s.binding == b.binding).map_or_else(
                || "nothing".to_string(),
                |s| format!("'{}' ({})", s.name, s.kind.name()),
            );
            return Err(GpuError::Invalid(format!(
                "{file}: set 0, binding {} is '{}' ({}), but the scene's set 0 (lib/scene.glsl) \
                 has {expected} there",
                b.binding,
                b.name,
                b.kind.name()
            )));
        }
    }
    let mut layout = shader.clone();
    let mut bindings: Vec<Binding> = shader
        .bindings
        .iter()
        .filter(|b| b.set != set::FRAME)
        .cloned()
        .chain(scene)
        .collect();
    bindings.sort_by_key(|b| (b.set, b.binding));
    layout.bindings = bindings.into();
    let scene_blocks = shaders::SCENE_SET0_COMP
        .layout
        .blocks
        .iter()
        .filter(|b| b.set == set::FRAME)
        .cloned();
    let mut blocks: Vec<_> = shader
        .blocks
        .iter()
        .filter(|b| b.set != set::FRAME)
        .cloned()
        .chain(scene_blocks)
        .collect();
    blocks.sort_by_key(|b| (b.set, b.binding));
    layout.blocks = blocks.into();
    Ok(layout)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_scene_binding_of_scene_glsl_is_in_the_layout() {
        let names: Vec<String> = scene_bindings()
            .iter()
            .map(|b| b.name.to_string())
            .collect();
        assert_eq!(
            names,
            [
                "frame",
                "tlas",
                "Vertices",
                "Indices",
                "Geometries",
                "Materials",
                "Lights",
                "environment_map",
                "EnvDistribution",
                "LightNodes",
                "textures"
            ]
        );
    }

    #[test]
    fn a_pipeline_using_part_of_set_0_gets_all_of_it_and_keeps_its_own_sets() {
        let trace = &shaders::AO_TRACE_COMP.layout;
        let own_set0 = trace.bindings.iter().filter(|b| b.set == 0).count();
        assert!(
            own_set0 < scene_bindings().len(),
            "AO's trace uses part of set 0"
        );
        let imposed = impose(trace, "ao/trace.comp").unwrap();
        let set0: Vec<&Binding> = imposed.bindings.iter().filter(|b| b.set == 0).collect();
        assert_eq!(set0.len(), scene_bindings().len());
        assert!(set0.iter().all(|b| b.stages == SCENE_STAGES));
        let others = |l: &Layout| -> Vec<Binding> {
            l.bindings.iter().filter(|b| b.set != 0).cloned().collect()
        };
        assert_eq!(others(&imposed), others(trace));
        assert_eq!(imposed.push_constants, trace.push_constants);
    }

    #[test]
    fn the_gbuffer_reads_its_materials_from_the_scene_set() {
        let gbuffer = &shaders::AO_GBUFFER_PIPELINE;
        let materials = gbuffer
            .binding_by_name("Materials")
            .expect("the G-buffer reads materials");
        assert_eq!(materials.set, 0);
        assert!(impose(gbuffer, "ao/gbuffer").is_ok());
    }

    #[test]
    fn a_set_0_that_disagrees_with_the_scene_is_an_error_naming_shader_and_binding() {
        let mut layout = shaders::AO_TRACE_COMP.layout.clone();
        let mut bindings = layout.bindings.to_vec();
        let tlas = bindings.iter_mut().find(|b| b.name == "tlas").unwrap();
        tlas.binding = 5; // where the scene has Materials
        layout.bindings = bindings.into();
        let e = impose(&layout, "ao/trace.comp").unwrap_err().to_string();
        assert!(
            e.contains("ao/trace.comp") && e.contains("binding 5") && e.contains("'tlas'"),
            "{e}"
        );
        assert!(e.contains("'Materials'"), "{e}");
    }

    #[test]
    fn a_layout_without_set_0_is_unchanged() {
        let display = &shaders::POST_DISPLAY_COMP.layout;
        assert_eq!(&impose(display, "post/display.comp").unwrap(), display);
    }
}
