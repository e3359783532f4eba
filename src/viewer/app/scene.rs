//! The viewer's scene: loading it (lit as `vkrt render` lights it), its environment settings
//! (a new strength or rotation is a new upload) and what the scene panel says of it.

use super::App;
use crate::gpu::frames::DEFAULT_FRAMES_IN_FLIGHT;
use crate::gpu::GpuResult;
use crate::render::runtime::FrameRuntime;
use crate::render::SceneGpu;
use crate::scene::load::{self, SceneOptions};
use crate::scene::triangle_order::TriangleOrder;
use crate::scene::{Environment, Scene};
use crate::viewer::settings::SceneInfo;
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Loads a built-in scene or a glTF file, lit the way `vkrt render` lights it (through the
/// library's one scene loader).
pub fn load_scene(source: &str, aspect: f32, allow_outside_paths: bool) -> anyhow::Result<Scene> {
    let loaded = load::load(&SceneOptions {
        allow_outside_paths,
        ..SceneOptions::new(Some(source), aspect)
    })?;
    // The same warning as vkrt render's: the picture is lit by a sky the file did not ask for.
    if let Some(reason) = loaded.default_environment {
        log::warn!(
            "scene '{}' has no {reason}: lighting it with a uniform environment of radiance 1",
            loaded.scene.name
        );
    }
    // Sorted once here, so the upload (and every re-upload) need not copy the scene to sort it.
    let mut scene = loaded.scene;
    scene.sort_triangles(TriangleOrder::default());
    Ok(scene)
}

impl App {
    /// A new environment strength or rotation is a new scene on the GPU (the light table's
    /// powers depend on it): uploaded once the settings have been still for 0.3 s.
    pub(super) fn apply_environment(&mut self) -> GpuResult<()> {
        if self.settings.environment_differs(&self.applied) && self.environment_changed.is_none() {
            self.environment_changed = Some(Instant::now());
        }
        let Some(since) = self.environment_changed else {
            return Ok(());
        };
        if since.elapsed() < Duration::from_millis(300) {
            return Ok(());
        }
        self.environment_changed = None;
        if !self.settings.environment_differs(&self.applied) {
            return Ok(());
        }
        self.scene.environment = adjusted_environment(
            &self.base_environment,
            self.settings.env_strength,
            self.settings.env_rotation_deg,
        );
        self.retire_techniques();
        self.counted.clear();
        self.linear = None;
        self.scene_gpu = Arc::new(SceneGpu::upload(&self.ctx, &self.scene)?);
        self.runtime = FrameRuntime::new(
            &self.ctx,
            self.scene_gpu.clone(),
            DEFAULT_FRAMES_IN_FLIGHT,
            "viewer",
        )?;
        self.applied.env_strength = self.settings.env_strength;
        self.applied.env_rotation_deg = self.settings.env_rotation_deg;
        self.stats.resets += 1;
        Ok(())
    }
}

/// The scene's own environment scaled by `strength` and (a map) turned by `rotation_deg` more.
pub(super) fn adjusted_environment(
    base: &Environment,
    strength: f32,
    rotation_deg: f32,
) -> Environment {
    match base {
        Environment::None => Environment::None,
        Environment::Uniform(c) => Environment::Uniform(*c * strength),
        Environment::Map(m) => {
            let mut m = m.clone();
            for t in &mut m.texels {
                *t *= strength;
            }
            m.rotation += rotation_deg.to_radians();
            Environment::Map(m)
        }
    }
}

pub(super) fn scene_info(scene: &Scene, source: &str) -> SceneInfo {
    let triangles = scene
        .instances
        .iter()
        .map(|i| {
            scene.meshes[i.mesh as usize]
                .primitives
                .iter()
                .map(|p| p.indices.len() / 3)
                .sum::<usize>()
        })
        .sum();
    SceneInfo {
        name: scene.name.clone(),
        source: source.to_string(),
        meshes: scene.meshes.len(),
        instances: scene.instances.len(),
        triangles,
        materials: scene.materials.len(),
        textures: scene.textures.len(),
        lights: scene.lights.len(),
        cameras: scene.cameras.iter().map(|c| c.name.clone()).collect(),
        extensions: scene
            .extensions_used
            .iter()
            .map(|e| {
                let read = crate::scene::gltf::SUPPORTED_EXTENSIONS.contains(&e.as_str());
                (e.clone(), read)
            })
            .collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_scene_panel_lists_the_files_extensions_and_which_are_read() {
        let path =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/glass/glass.gltf");
        let mut scene = crate::scene::gltf::load(&path, &Default::default()).expect("glass.gltf");
        scene.extensions_used.push("EXT_not_a_real_one".into());
        let info = scene_info(&scene, "file");
        for e in [
            "KHR_materials_transmission",
            "KHR_materials_volume",
            "KHR_materials_ior",
        ] {
            assert!(
                info.extensions.contains(&(e.to_string(), true)),
                "{e}: {:?}",
                info.extensions
            );
        }
        assert!(info
            .extensions
            .contains(&("EXT_not_a_real_one".to_string(), false)));
        assert!(
            scene_info(&crate::scene::builtin::cornell_box(), "built-in")
                .extensions
                .is_empty()
        );
    }
}
