//! The scene model: plain CPU data, no Vulkan, so everything here is tested without a device.
//! Conventions follow glTF: right-handed, +Y up, metres, cameras look down their local -Z,
//! colours and radiance in linear Rec.709.

pub mod builtin;
pub mod lights;
pub mod morton;

use glam::{Mat4, Vec3};

/// One triangle mesh with a single material (a glTF primitive).
#[derive(Clone, Debug, Default)]
pub struct Mesh {
    pub name: String,
    /// Object-space positions.
    pub positions: Vec<Vec3>,
    /// Per-vertex normals, or empty for flat shading from the geometric normal.
    pub normals: Vec<Vec3>,
    /// Three indices a triangle, counter-clockwise seen from the front face.
    pub indices: Vec<u32>,
    pub material: u32,
}

impl Mesh {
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
}

/// A Lambertian material that may also emit. Emission is one-sided: only the front face emits.
#[derive(Clone, Debug)]
pub struct Material {
    pub name: String,
    /// Diffuse albedo, linear.
    pub base_color: Vec3,
    /// Emitted radiance, linear (glTF emissiveFactor x emissive strength).
    pub emission: Vec3,
}

impl Material {
    pub fn diffuse(name: &str, base_color: Vec3) -> Self {
        Self {
            name: name.into(),
            base_color,
            emission: Vec3::ZERO,
        }
    }

    pub fn emitter(name: &str, base_color: Vec3, emission: Vec3) -> Self {
        Self {
            name: name.into(),
            base_color,
            emission,
        }
    }

    pub fn is_emissive(&self) -> bool {
        self.emission.max_element() > 0.0
    }
}

/// A placed mesh.
#[derive(Clone, Debug)]
pub struct Instance {
    pub mesh: u32,
    /// World from object.
    pub transform: Mat4,
}

/// A perspective camera; looks down its local -Z with +Y up.
#[derive(Clone, Debug)]
pub struct Camera {
    /// World from camera.
    pub transform: Mat4,
    /// Vertical field of view in radians.
    pub yfov: f32,
}

impl Camera {
    /// A camera at `eye` looking at `target`, +Y up.
    pub fn look_at(eye: Vec3, target: Vec3, yfov: f32) -> Self {
        let up = if (target - eye).normalize().abs().dot(Vec3::Y) > 0.999 {
            Vec3::Z
        } else {
            Vec3::Y
        };
        Self {
            transform: Mat4::look_at_rh(eye, target, up).inverse(),
            yfov,
        }
    }
}

#[derive(Clone, Debug)]
pub struct Scene {
    pub name: String,
    pub meshes: Vec<Mesh>,
    pub materials: Vec<Material>,
    pub instances: Vec<Instance>,
    pub camera: Camera,
}

impl Scene {
    pub fn triangle_count(&self) -> usize {
        self.instances
            .iter()
            .map(|i| self.meshes[i.mesh as usize].triangle_count())
            .sum()
    }

    /// Reorders every mesh's triangles along a Morton curve of their centroids. BVH builders that keep
    /// the given order (lavapipe's) trace hundreds of times slower on badly ordered meshes.
    pub fn sort_triangles_morton(&mut self) {
        for mesh in &mut self.meshes {
            morton::sort_triangles(&mesh.positions, &mut mesh.indices);
        }
    }

    /// Checks the indices the GPU will read; a broken scene must fail here, not in a shader.
    pub fn validate(&self) -> Result<(), String> {
        for (m, mesh) in self.meshes.iter().enumerate() {
            if mesh.indices.len() % 3 != 0 {
                return Err(format!(
                    "mesh {m} ('{}'): index count {} is not a multiple of 3",
                    mesh.name,
                    mesh.indices.len()
                ));
            }
            if let Some(&bad) = mesh
                .indices
                .iter()
                .find(|&&i| i as usize >= mesh.positions.len())
            {
                return Err(format!(
                    "mesh {m} ('{}'): index {bad} out of range ({} vertices)",
                    mesh.name,
                    mesh.positions.len()
                ));
            }
            if !mesh.normals.is_empty() && mesh.normals.len() != mesh.positions.len() {
                return Err(format!(
                    "mesh {m} ('{}'): {} normals for {} positions",
                    mesh.name,
                    mesh.normals.len(),
                    mesh.positions.len()
                ));
            }
            if mesh.material as usize >= self.materials.len() {
                return Err(format!(
                    "mesh {m} ('{}'): material {} out of range",
                    mesh.name, mesh.material
                ));
            }
        }
        for (i, inst) in self.instances.iter().enumerate() {
            if inst.mesh as usize >= self.meshes.len() {
                return Err(format!("instance {i}: mesh {} out of range", inst.mesh));
            }
        }
        if self.triangle_count() == 0 {
            return Err("the scene has no triangles".into());
        }
        Ok(())
    }
}
