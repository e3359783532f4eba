//! Emissive triangles: extracted from a scene's emissive primitives into world space, one light
//! each, with the power that weighs it for selection.

use std::f32::consts::PI;

use glam::Vec3;

use super::selection_luminance;
use crate::scene::{texture, Scene};

/// An emitting triangle in world space. Its front (emitting) face is the side that
/// cross(p1 - p0, p2 - p0) points to.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightTriangle {
    pub p0: Vec3,
    pub p1: Vec3,
    pub p2: Vec3,
    /// Emitted radiance factor, linear Rec.709 (an emissive texture multiplies it on the GPU).
    pub emission: Vec3,
    /// World-space area in square metres.
    pub area: f32,
    /// Row of the GPU geometry table (instance x primitive) and triangle within the primitive, so
    /// the shader can find the triangle's texture coordinates.
    pub geometry: u32,
    pub primitive: u32,
    /// The mean of the emissive texture over the triangle, estimated at seven points (1 without a
    /// texture): it scales the power used for selection, so black texels cost no light samples.
    pub texture_scale: f32,
    /// p1 and p2 were swapped (a mirroring instance transform) to keep the emitting side.
    pub mirrored: bool,
}

impl LightTriangle {
    /// Emitted power of a one-sided Lambertian emitter, as a luminance: L * A * PI.
    pub fn power(&self) -> f32 {
        selection_luminance(self.emission) * self.texture_scale * self.area * PI
    }

    /// Unit geometric normal of the emitting side (zero for a degenerate triangle).
    pub fn normal(&self) -> Vec3 {
        (self.p1 - self.p0)
            .cross(self.p2 - self.p0)
            .normalize_or_zero()
    }
}

/// Every triangle of every emissive primitive in world space, in GPU geometry-row order, and per
/// row the light index of its triangle 0 (u32::MAX for a row that does not emit).
pub(super) fn emissive_triangles(scene: &Scene) -> (Vec<LightTriangle>, Vec<u32>) {
    let mut triangles = Vec::new();
    let mut geometry_offset = Vec::new();
    for inst in &scene.instances {
        // A mirroring transform turns object-space CCW into world-space CW; the emitting side
        // is still the object's front side (glTF), so swap two vertices to keep the
        // world-space cross product pointing out of it.
        let mirrored = inst.transform.determinant() < 0.0;
        for prim in &scene.meshes[inst.mesh as usize].primitives {
            let geometry = geometry_offset.len() as u32;
            let material = &scene.materials[prim.material as usize];
            if !material.is_emissive() {
                geometry_offset.push(u32::MAX);
                continue;
            }
            geometry_offset.push(triangles.len() as u32);
            for t in 0..prim.triangle_count() {
                let [a, b, c] = prim.triangle(t).map(|p| inst.transform.transform_point3(p));
                let (p1, p2) = if mirrored { (c, b) } else { (b, c) };
                let area = 0.5 * (p1 - a).cross(p2 - a).length();
                let texture_scale = match &material.emissive_texture {
                    Some(r) => {
                        texture::mean_over_triangle(scene, r, &prim.triangle_uv(t, r.tex_coord))
                    }
                    None => 1.0,
                };
                triangles.push(LightTriangle {
                    p0: a,
                    p1,
                    p2,
                    emission: material.emission,
                    area,
                    geometry,
                    primitive: t as u32,
                    texture_scale,
                    mirrored,
                });
            }
        }
    }
    (triangles, geometry_offset)
}
