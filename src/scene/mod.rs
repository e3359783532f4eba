//! The scene model: plain CPU data, no Vulkan, so everything here is tested without a device.
//! Conventions follow glTF: right-handed, +Y up, metres, cameras look down their local -Z,
//! colours and radiance in linear Rec.709.

pub mod builtin;
pub mod camera;
pub mod environment;
pub mod export;
pub mod exr_header;
pub mod gltf;
pub mod hash;
pub mod lights;
pub mod load;
pub mod material;
pub mod morton;
pub mod texture;
pub mod triangle_order;

pub use camera::{Camera, NamedCamera, Projection};
pub use environment::Environment;
pub use material::{
    AlphaMode, Anisotropy, Clearcoat, DiffuseTransmission, Iridescence, Material, Sheen,
    TextureRef, TextureTransform, Volume,
};
pub use texture::{Filter, Image, Sampler, Texture, Wrap};

use glam::{Mat4, Vec2, Vec3, Vec4};

/// A triangle list with one material (a glTF primitive). Every per-vertex array is either empty or
/// as long as `positions`.
#[derive(Clone, Debug, Default)]
pub struct Primitive {
    /// Object-space positions.
    pub positions: Vec<Vec3>,
    /// Per-vertex normals, or empty for flat shading from the geometric normal.
    pub normals: Vec<Vec3>,
    /// Per-vertex tangents: xyz and the bitangent sign in w (glTF's TANGENT); empty if unused.
    pub tangents: Vec<Vec4>,
    /// Texture coordinate sets 0 and 1 (glTF TEXCOORD_0/1; origin top-left, v down).
    pub uv0: Vec<Vec2>,
    pub uv1: Vec<Vec2>,
    /// glTF COLOR_0 as linear RGBA (RGB colours get alpha 1), multiplying the base colour;
    /// empty is white.
    pub colors: Vec<Vec4>,
    /// Three indices a triangle, counter-clockwise seen from the front face.
    pub indices: Vec<u32>,
    pub material: u32,
}

impl Primitive {
    pub fn triangle_count(&self) -> usize {
        self.indices.len() / 3
    }

    pub fn triangle(&self, t: usize) -> [Vec3; 3] {
        let i = &self.indices[3 * t..3 * t + 3];
        [
            self.positions[i[0] as usize],
            self.positions[i[1] as usize],
            self.positions[i[2] as usize],
        ]
    }

    /// Texture coordinates of triangle `t`'s vertices in set `set` (zero when the set is absent).
    pub fn triangle_uv(&self, t: usize, set: u32) -> [Vec2; 3] {
        let uv = if set == 0 { &self.uv0 } else { &self.uv1 };
        let i = &self.indices[3 * t..3 * t + 3];
        [i[0], i[1], i[2]].map(|k| uv.get(k as usize).copied().unwrap_or(Vec2::ZERO))
    }
}

/// A glTF mesh: one or more primitives, one bottom-level acceleration structure on the GPU, shared
/// by every instance that places it.
#[derive(Clone, Debug, Default)]
pub struct Mesh {
    pub name: String,
    pub primitives: Vec<Primitive>,
}

impl Mesh {
    /// Object-space bounds of every vertex, or None for a mesh without any.
    pub fn bounds(&self) -> Option<(Vec3, Vec3)> {
        let (lo, hi) = self.primitives.iter().flat_map(|p| &p.positions).fold(
            (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
            |(lo, hi), &p| (lo.min(p), hi.max(p)),
        );
        (lo.x <= hi.x).then_some((lo, hi))
    }

    pub fn single(name: &str, primitive: Primitive) -> Mesh {
        Mesh {
            name: name.into(),
            primitives: vec![primitive],
        }
    }

    pub fn triangle_count(&self) -> usize {
        self.primitives.iter().map(Primitive::triangle_count).sum()
    }
}

/// A placed mesh.
#[derive(Clone, Debug)]
pub struct Instance {
    pub mesh: u32,
    /// World from object.
    pub transform: Mat4,
}

/// A KHR_lights_punctual light placed in the world.
#[derive(Clone, Debug, PartialEq)]
pub struct PunctualLight {
    pub name: String,
    pub kind: PunctualKind,
    /// Linear colour x intensity: candela (W/sr here) for point and spot, lux (W/m^2) for directional.
    pub intensity: Vec3,
    /// World-space position (unused by directional lights).
    pub position: Vec3,
    /// World-space unit direction the light shines along (the node's -Z; unused by point lights).
    pub direction: Vec3,
    /// Distance at which the light's influence reaches zero (glTF `range`); None = infinite.
    pub range: Option<f32>,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PunctualKind {
    Point,
    /// Cone angles in radians from the axis; the falloff is glTF's smooth one between them.
    Spot {
        inner_cone: f32,
        outer_cone: f32,
    },
    Directional,
}

#[derive(Clone, Debug)]
pub struct Scene {
    pub name: String,
    pub meshes: Vec<Mesh>,
    pub materials: Vec<Material>,
    pub instances: Vec<Instance>,
    pub images: Vec<Image>,
    pub samplers: Vec<Sampler>,
    pub textures: Vec<Texture>,
    pub lights: Vec<PunctualLight>,
    /// Every camera the file places, in node order (glTF's first camera is cameras[0]).
    pub cameras: Vec<NamedCamera>,
    /// The camera that renders.
    pub camera: Camera,
    pub environment: Environment,
    /// The glTF file's extensionsUsed (empty for built-in scenes), for the viewer's panel and
    /// `vkrt info`; `gltf::SUPPORTED_EXTENSIONS` tells which vkrt reads.
    pub extensions_used: Vec<String>,
    /// KHR_materials_variants' names, in the file's order (`--variant` chooses one).
    pub variants: Vec<String>,
    /// The file's animations by name ("animation N" where unnamed) (`--time` poses them).
    pub animations: Vec<String>,
    /// The order `sort_triangles` last put every primitive's triangles in (`None`: as built or
    /// loaded). The upload orders a copy when this is not the order it builds with, so code that
    /// edits the meshes after sorting should reset it (a stale value costs traversal speed on
    /// lavapipe, not correctness).
    pub triangles_in: Option<triangle_order::TriangleOrder>,
}

impl Scene {
    /// A scene of meshes and materials only, with `camera` and no environment.
    pub fn new(
        name: &str,
        meshes: Vec<Mesh>,
        materials: Vec<Material>,
        instances: Vec<Instance>,
        camera: Camera,
    ) -> Scene {
        Scene {
            name: name.into(),
            meshes,
            materials,
            instances,
            images: Vec::new(),
            samplers: Vec::new(),
            textures: Vec::new(),
            lights: Vec::new(),
            cameras: Vec::new(),
            camera,
            environment: Environment::None,
            extensions_used: Vec::new(),
            variants: Vec::new(),
            animations: Vec::new(),
            triangles_in: None,
        }
    }

    /// The scene's size in words, for messages about uploading it: triangles placed, the bytes
    /// of vertex and index data, and of decoded images.
    pub fn totals(&self) -> String {
        let mib = |b: usize| b as f64 / (1u64 << 20) as f64;
        let geometry: usize = (self.meshes.iter())
            .flat_map(|m| &m.primitives)
            .map(|p| {
                std::mem::size_of_val(&p.positions[..])
                    + std::mem::size_of_val(&p.normals[..])
                    + std::mem::size_of_val(&p.tangents[..])
                    + std::mem::size_of_val(&p.uv0[..])
                    + std::mem::size_of_val(&p.uv1[..])
                    + std::mem::size_of_val(&p.colors[..])
                    + std::mem::size_of_val(&p.indices[..])
            })
            .sum();
        let images: usize = self.images.iter().map(|i| i.pixels.len()).sum();
        format!(
            "{} triangles in {} instances of {} meshes, {:.1} MiB of vertices and indices, {} images of {:.1} MiB decoded",
            self.triangle_count(),
            self.instances.len(),
            self.meshes.len(),
            mib(geometry),
            self.images.len(),
            mib(images)
        )
    }

    pub fn triangle_count(&self) -> usize {
        self.instances
            .iter()
            .map(|i| self.meshes[i.mesh as usize].triangle_count())
            .sum()
    }

    /// Per instance, the centre of its world-space bounds: the centre of its mesh's object-space
    /// box, transformed (an affine map takes a box to a parallelepiped symmetric about the image
    /// of the box's centre, so that is also the centre of the world-space box around it), or the
    /// instance's origin for an empty mesh.
    pub fn instance_centres(&self) -> Vec<Vec3> {
        let centres: Vec<Vec3> = (self.meshes.iter())
            .map(|m| m.bounds().map_or(Vec3::ZERO, |(lo, hi)| (lo + hi) * 0.5))
            .collect();
        self.instances
            .iter()
            .map(|inst| inst.transform.transform_point3(centres[inst.mesh as usize]))
            .collect()
    }

    /// World-space bounds of every placed triangle, or None for an empty scene.
    pub fn bounds(&self) -> Option<(Vec3, Vec3)> {
        let mut lo = Vec3::splat(f32::INFINITY);
        let mut hi = Vec3::splat(f32::NEG_INFINITY);
        for inst in &self.instances {
            for prim in &self.meshes[inst.mesh as usize].primitives {
                for &p in &prim.positions {
                    let w = inst.transform.transform_point3(p);
                    lo = lo.min(w);
                    hi = hi.max(w);
                }
            }
        }
        (lo.x <= hi.x).then_some((lo, hi))
    }

    /// Why the scene should be lit by a uniform environment of radiance 1, if it should. A scene
    /// with no light at all gets one; so does a glTF file (`from_file`, and no environment was
    /// asked for) with neither a punctual light nor a light-emitting surface. glTF describes no
    /// sky, and an emitter of at most 1 (a helmet's visor, a screen) is a glow that is not meant
    /// to light the model, so like every glTF viewer both front ends add one. An emitter brighter
    /// than 1 in some channel is a light rig (Blender writes an Emission shader stronger than 1
    /// with KHR_materials_emissive_strength): adding a sky to it would brighten an open room and
    /// spend a closed room's shadow rays on an occluded environment.
    pub fn default_environment_reason(&self, from_file: bool) -> Option<&'static str> {
        if self.has_no_light() {
            Some("light at all")
        } else if from_file
            && self.lights.is_empty()
            && matches!(self.environment, Environment::None)
            && !self.has_light_emitter()
        {
            Some("punctual light, no emitter brighter than 1 and no environment")
        } else {
            None
        }
    }

    /// Materials placed on some instance, each once.
    fn used_materials(&self) -> impl Iterator<Item = &Material> {
        let mut used = vec![false; self.materials.len()];
        for inst in &self.instances {
            for p in &self.meshes[inst.mesh as usize].primitives {
                if let Some(u) = used.get_mut(p.material as usize) {
                    *u = true;
                }
            }
        }
        self.materials
            .iter()
            .zip(used)
            .filter_map(|(m, u)| u.then_some(m))
    }

    /// True when nothing in the scene emits light: no emissive material in use, no punctual light
    /// and no environment.
    pub fn has_no_light(&self) -> bool {
        !self.used_materials().any(Material::is_emissive)
            && self.lights.is_empty()
            && matches!(self.environment, Environment::None)
    }

    /// True when some placed surface emits radiance above 1 in some channel: a light, not a glow.
    pub fn has_light_emitter(&self) -> bool {
        self.used_materials()
            .any(|m| self.peak_emission(m).max_element() > 1.0)
    }

    /// The largest radiance a material emits, per channel: its emission (emissiveFactor x
    /// KHR_materials_emissive_strength) times the emissive texture's largest decoded texel.
    pub fn peak_emission(&self, material: &Material) -> Vec3 {
        let Some(r) = material.emissive_texture else {
            return material.emission;
        };
        let image = self
            .textures
            .get(r.texture as usize)
            .and_then(|t| self.images.get(t.image as usize));
        let Some(image) = image else {
            return material.emission;
        };
        let mut peak = [0u8; 3];
        for texel in image.pixels.chunks_exact(4) {
            for c in 0..3 {
                peak[c] = peak[c].max(texel[c]);
            }
        }
        // The emissive texture is sRGB-encoded (glTF), and the decode is monotonic.
        material.emission * Vec3::from(peak.map(|b| texture::srgb_to_linear(b as f32 / 255.0)))
    }

    /// Reorders every primitive's triangles into `order` (scene/triangle_order.rs). BVH builders
    /// that keep the given order (lavapipe's) trace hundreds of times slower on badly ordered
    /// meshes, and the order they are given sets how good their tree is.
    pub fn sort_triangles(&mut self, order: triangle_order::TriangleOrder) {
        for mesh in &mut self.meshes {
            for prim in &mut mesh.primitives {
                triangle_order::sort_triangles(&prim.positions, &mut prim.indices, order);
            }
        }
        self.triangles_in = Some(order);
    }

    /// Checks everything the GPU will index; a broken scene must fail here, not in a shader.
    pub fn validate(&self) -> Result<(), String> {
        if let Environment::Map(m) = &self.environment {
            if m.width == 0
                || m.height == 0
                || m.texels.len() as u64 != u64::from(m.width) * u64::from(m.height)
            {
                return Err(format!(
                    "environment map '{}' has {} texels, not {}x{}",
                    m.name,
                    m.texels.len(),
                    m.width,
                    m.height
                ));
            }
        }
        for (m, mesh) in self.meshes.iter().enumerate() {
            if mesh.primitives.is_empty() {
                return Err(format!("mesh {m} ('{}') has no primitives", mesh.name));
            }
            for (p, prim) in mesh.primitives.iter().enumerate() {
                let what = || format!("mesh {m} ('{}') primitive {p}", mesh.name);
                if prim.indices.is_empty() || prim.indices.len() % 3 != 0 {
                    return Err(format!(
                        "{}: index count {} is not a positive multiple of 3",
                        what(),
                        prim.indices.len()
                    ));
                }
                if let Some(&bad) = prim
                    .indices
                    .iter()
                    .find(|&&i| i as usize >= prim.positions.len())
                {
                    return Err(format!(
                        "{}: index {bad} out of range ({} vertices)",
                        what(),
                        prim.positions.len()
                    ));
                }
                if let Some(i) = prim.positions.iter().position(|p| !p.is_finite()) {
                    return Err(format!("{}: position {i} is not finite", what()));
                }
                let n = prim.positions.len();
                for (name, len) in [
                    ("normals", prim.normals.len()),
                    ("tangents", prim.tangents.len()),
                    ("uv0", prim.uv0.len()),
                    ("uv1", prim.uv1.len()),
                    ("colors", prim.colors.len()),
                ] {
                    if len != 0 && len != n {
                        return Err(format!("{}: {len} {name} for {n} positions", what()));
                    }
                }
                if prim.material as usize >= self.materials.len() {
                    return Err(format!(
                        "{}: material {} out of range",
                        what(),
                        prim.material
                    ));
                }
            }
        }
        for (i, inst) in self.instances.iter().enumerate() {
            if inst.mesh as usize >= self.meshes.len() {
                return Err(format!("instance {i}: mesh {} out of range", inst.mesh));
            }
        }
        for (t, tex) in self.textures.iter().enumerate() {
            if tex.image as usize >= self.images.len() {
                return Err(format!("texture {t}: image {} out of range", tex.image));
            }
            if tex.sampler as usize >= self.samplers.len() {
                return Err(format!("texture {t}: sampler {} out of range", tex.sampler));
            }
        }
        for (m, mat) in self.materials.iter().enumerate() {
            for r in mat.texture_refs() {
                if r.texture as usize >= self.textures.len() {
                    return Err(format!(
                        "material {m} ('{}'): texture {} out of range",
                        mat.name, r.texture
                    ));
                }
            }
        }
        for (i, img) in self.images.iter().enumerate() {
            if img.pixels.len() != img.width as usize * img.height as usize * 4 {
                return Err(format!(
                    "image {i} ('{}'): pixel data does not match its size",
                    img.name
                ));
            }
        }
        if self.triangle_count() == 0 {
            return Err("the scene has no triangles".into());
        }
        Ok(())
    }
}
