//! The scene's content hash: what `vkrt render --resume` and `vkrt merge` check before they
//! combine samples, so samples of one scene are never folded into another's image.
//!
//! It covers everything that changes what a pixel converges to: geometry (in the triangle
//! order the front end sorted it into), materials, textures and their images, samplers,
//! instances, punctual lights, the rendering camera and the environment. Names (of meshes, materials, lights, the scene) and the list of
//! other cameras do not change a pixel, so renaming a material keeps the hash. Bulk arrays are
//! hashed as bytes; small records as their `Debug` text, which prints every float exactly (the
//! shortest text that reads back to the same bits). XXH3 is a specified algorithm, so the hash is
//! the same on every machine of a cluster and across vkrt versions that load the scene the same way.

use super::{Environment, Scene};
use std::fmt::Write as _;
use xxhash_rust::xxh3::Xxh3;

/// The scene's content hash as 16 hex digits (the EXR attribute `vkrt.sceneHash`).
pub fn content_hash(scene: &Scene) -> String {
    format!("{:016x}", content_hash_u64(scene))
}

pub fn content_hash_u64(scene: &Scene) -> u64 {
    let mut h = Hasher(Xxh3::new());
    h.tag("meshes", scene.meshes.len());
    for mesh in &scene.meshes {
        h.tag("primitives", mesh.primitives.len());
        for p in &mesh.primitives {
            h.bytes("positions", bytemuck::cast_slice(&p.positions));
            h.bytes("normals", bytemuck::cast_slice(&p.normals));
            h.bytes("tangents", bytemuck::cast_slice(&p.tangents));
            h.bytes("uv0", bytemuck::cast_slice(&p.uv0));
            h.bytes("uv1", bytemuck::cast_slice(&p.uv1));
            h.bytes("colors", bytemuck::cast_slice(&p.colors));
            h.bytes("indices", bytemuck::cast_slice(&p.indices));
            h.tag("material", p.material as usize);
        }
    }
    h.tag("materials", scene.materials.len());
    for m in &scene.materials {
        let mut m = m.clone();
        m.name.clear();
        h.debug(&m);
    }
    h.tag("instances", scene.instances.len());
    for i in &scene.instances {
        h.tag("mesh", i.mesh as usize);
        h.bytes("transform", bytemuck::bytes_of(&i.transform));
    }
    h.tag("images", scene.images.len());
    for image in &scene.images {
        h.debug(&(image.width, image.height));
        h.bytes("pixels", &image.pixels);
    }
    h.debug(&scene.samplers);
    h.tag("textures", scene.textures.len());
    for t in &scene.textures {
        h.debug(&(t.image, t.sampler));
    }
    h.tag("lights", scene.lights.len());
    for l in &scene.lights {
        h.debug(&(l.kind, l.intensity, l.position, l.direction, l.range));
    }
    h.debug(&scene.camera);
    match &scene.environment {
        Environment::None => h.tag("no environment", 0),
        Environment::Uniform(c) => h.debug(&("uniform environment", c)),
        Environment::Map(map) => {
            h.debug(&("environment map", map.width, map.height, map.rotation));
            h.bytes("texels", bytemuck::cast_slice(&map.texels));
        }
    }
    h.0.digest()
}

/// Every field is preceded by its name and length, so no two scenes feed the same byte stream.
struct Hasher(Xxh3);

impl Hasher {
    fn tag(&mut self, name: &str, n: usize) {
        self.0.update(name.as_bytes());
        self.0.update(&(n as u64).to_le_bytes());
    }

    fn bytes(&mut self, name: &str, data: &[u8]) {
        self.tag(name, data.len());
        self.0.update(data);
    }

    fn debug(&mut self, value: &impl std::fmt::Debug) {
        let mut text = String::new();
        let _ = write!(text, "{value:?}");
        self.bytes("record", text.as_bytes());
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::builtin;

    fn cornell() -> Scene {
        builtin::cornell_box()
    }

    #[test]
    fn the_hash_is_stable_and_sees_what_changes_a_pixel() {
        let base = cornell();
        let h = content_hash(&base);
        assert_eq!(h.len(), 16);
        assert_eq!(
            h,
            content_hash(&base.clone()),
            "the same scene hashes the same"
        );

        let mut renamed = base.clone();
        renamed.name = "another name".into();
        renamed.materials[0].name = "renamed".into();
        assert_eq!(h, content_hash(&renamed), "names do not change a pixel");

        let mut moved = base.clone();
        moved.meshes[0].primitives[0].positions[0].x += 1e-6;
        let mut recoloured = base.clone();
        recoloured.materials[0].base_color.x *= 0.5;
        let mut camera = base.clone();
        camera.camera.transform.w_axis.x += 0.01;
        let mut env = base.clone();
        env.environment = Environment::Uniform(glam::Vec3::splat(0.5));
        let mut reordered = base.clone();
        reordered.meshes[0].primitives[0].indices.swap(0, 1);
        for (what, s) in [
            ("a vertex moved by 1e-6", moved),
            ("a base colour", recoloured),
            ("the camera", camera),
            ("the environment", env),
            ("the triangle order", reordered),
        ] {
            assert_ne!(h, content_hash(&s), "{what} must change the hash");
        }
    }
}
