//! glTF meshes to scene meshes: triangle lists (strips and fans converted), flat shading where
//! normals are missing, MikkTSpace tangents where a normal texture needs them.

use std::collections::HashMap;

use glam::{Vec2, Vec3, Vec4};
use gltf::json;
use gltf::json::mesh::{Mode, Semantic};
use gltf::json::validation::Checked;

use super::accessors::AccessorReader;
use super::deform::{self, Deform};
use super::error::{object_name, Fault, GltfErrorKind, Result};
use super::variants;
use crate::scene::{Material, Mesh, Primitive, TextureRef};

/// What meshes need from the rest of the import: the materials (for their normal textures) and
/// the default material, appended the first time a primitive has none.
pub(crate) struct MeshContext<'a> {
    pub root: &'a json::Root,
    pub buffers: &'a [Vec<u8>],
    pub materials: &'a mut Vec<Material>,
    pub default_material: Option<u32>,
    /// KHR_materials_variants: the chosen variant and how many the file has.
    pub variant: Option<(usize, usize)>,
}

impl MeshContext<'_> {
    fn default_material(&mut self) -> u32 {
        *self.default_material.get_or_insert_with(|| {
            self.materials.push(Material {
                name: "glTF default".into(),
                ..Material::default()
            });
            self.materials.len() as u32 - 1
        })
    }
}

/// The mesh with its triangle primitives; points and lines are skipped with a warning, and empty
/// primitives are dropped, so the result may have no primitives at all.
/// Mesh `m`, posed by `deform` (morph weights and skin) when given.
pub(crate) fn load_mesh(ctx: &mut MeshContext, m: usize, deform: Option<&Deform>) -> Result<Mesh> {
    let root = ctx.root;
    let Some(mesh) = root.meshes.get(m) else {
        return Err(Fault::new(
            GltfErrorKind::Invalid,
            format!("mesh {m}"),
            "does not exist",
        ));
    };
    let mesh_object = object_name("mesh", m, mesh.name.as_deref());
    let mut primitives = Vec::new();
    for (p, prim) in mesh.primitives.iter().enumerate() {
        let object = format!("{mesh_object} primitive {p}");
        if let Some(prim) = load_primitive(ctx, prim, &object, deform)? {
            primitives.push(prim);
        }
    }
    Ok(Mesh {
        name: mesh.name.clone().unwrap_or_else(|| format!("mesh {m}")),
        primitives,
    })
}

fn load_primitive(
    ctx: &mut MeshContext,
    prim: &json::mesh::Primitive,
    object: &str,
    deform: Option<&Deform>,
) -> Result<Option<Primitive>> {
    let fail = |kind, message: String| Fault::new(kind, object, message);
    let mode = match prim.mode {
        Checked::Valid(m) => m,
        Checked::Invalid => return Err(fail(GltfErrorKind::Parse, "invalid mode".into())),
    };
    if matches!(
        mode,
        Mode::Points | Mode::Lines | Mode::LineLoop | Mode::LineStrip
    ) {
        log::warn!("{object}: {mode:?} primitives are not rendered; skipped");
        return Ok(None);
    }
    let reader = AccessorReader {
        root: ctx.root,
        buffers: ctx.buffers,
        object: object.to_string(),
    };
    let attribute = |s: Semantic| prim.attributes.get(&Checked::Valid(s)).map(|i| i.value());
    let Some(pos) = attribute(Semantic::Positions) else {
        return Err(fail(
            GltfErrorKind::Accessor,
            "has no POSITION attribute".into(),
        ));
    };
    let mut positions: Vec<Vec3> = reader
        .floats::<3>(pos, "POSITION")?
        .into_iter()
        .map(Vec3::from)
        .collect();
    if let Some(i) = positions.iter().position(|p| !p.is_finite()) {
        return Err(fail(
            GltfErrorKind::Position,
            format!("position {i} is not finite: {}", positions[i]),
        ));
    }
    let n = positions.len();
    let same_count = |name: &str, a: usize, len: usize| -> Result<()> {
        if len == n {
            Ok(())
        } else {
            Err(fail(
                GltfErrorKind::Accessor,
                format!("accessor {a} ({name}) has {len} elements, POSITION has {n}"),
            ))
        }
    };
    let mut normals: Vec<Vec3> = Vec::new();
    if let Some(a) = attribute(Semantic::Normals) {
        normals = reader
            .floats::<3>(a, "NORMAL")?
            .into_iter()
            .map(|v| Vec3::from(v).normalize_or(Vec3::Z))
            .collect();
        same_count("NORMAL", a, normals.len())?;
    }
    let mut tangents: Vec<Vec4> = Vec::new();
    if let Some(a) = attribute(Semantic::Tangents) {
        tangents = reader
            .floats::<4>(a, "TANGENT")?
            .into_iter()
            .map(|v| {
                let t = Vec3::new(v[0], v[1], v[2]).normalize_or(Vec3::X);
                t.extend(if v[3] < 0.0 { -1.0 } else { 1.0 })
            })
            .collect();
        same_count("TANGENT", a, tangents.len())?;
    }
    if let Some(d) = deform {
        deform::apply(
            &reader,
            prim,
            d,
            deform::Attributes {
                positions: &mut positions,
                normals: &mut normals,
                tangents: &mut tangents,
            },
        )?;
        if let Some(i) = positions.iter().position(|p| !p.is_finite()) {
            return Err(fail(
                GltfErrorKind::Position,
                format!("posed position {i} is not finite: {}", positions[i]),
            ));
        }
    }
    let mut uv = [Vec::new(), Vec::new()];
    for (set, out) in uv.iter_mut().enumerate() {
        if let Some(a) = attribute(Semantic::TexCoords(set as u32)) {
            let name = format!("TEXCOORD_{set}");
            *out = reader
                .floats::<2>(a, &name)?
                .into_iter()
                .map(Vec2::from)
                .collect();
            same_count(&name, a, out.len())?;
        }
    }
    let [uv0, uv1] = uv;
    let mut colors: Vec<Vec4> = Vec::new();
    if let Some(a) = attribute(Semantic::Colors(0)) {
        colors = reader.colors(a, "COLOR_0")?;
        same_count("COLOR_0", a, colors.len())?;
    }

    let raw_indices = match prim.indices {
        Some(a) => reader.indices(a.value())?,
        None => (0..n as u32).collect(),
    };
    if let Some(&bad) = raw_indices.iter().find(|&&i| i as usize >= n) {
        return Err(fail(
            GltfErrorKind::Index,
            format!("index {bad} out of range ({n} vertices)"),
        ));
    }
    let indices = triangulate(mode, &raw_indices, object);
    if indices.is_empty() {
        log::warn!("{object}: no triangles; dropped");
        return Ok(None);
    }

    let mapped = match ctx.variant {
        Some((v, count)) => {
            variants::mapped_material(prim, v, count, ctx.root.materials.len(), object)?
        }
        None => None,
    };
    let material = match mapped.map(|m| json::Index::new(m as u32)).or(prim.material) {
        Some(i) if (i.value()) < ctx.root.materials.len() => i.value() as u32,
        Some(i) => {
            return Err(fail(
                GltfErrorKind::Invalid,
                format!("material {} does not exist", i.value()),
            ))
        }
        None => ctx.default_material(),
    };
    let normal_texture = ctx
        .materials
        .get(material as usize)
        .and_then(|m| m.normal_texture);

    let mut out = Primitive {
        positions,
        normals,
        tangents,
        uv0,
        uv1,
        colors,
        indices,
        material,
    };
    if out.normals.is_empty() {
        // The spec: without normals, shading is flat and any given tangents are ignored.
        out.tangents.clear();
    }
    if let Some(tex) = normal_texture {
        if out.tangents.is_empty() {
            let uv = if tex.tex_coord == 0 {
                &out.uv0
            } else {
                &out.uv1
            };
            if uv.is_empty() {
                log::warn!(
                    "{object}: the material's normal texture reads TEXCOORD_{}, which the primitive does not have: no tangents, the normal texture has no effect",
                    tex.tex_coord
                );
            } else {
                if out.normals.is_empty() {
                    unweld_flat(&mut out);
                }
                generate_tangents(&mut out, &tex, object);
            }
        }
    }
    Ok(Some(out))
}

/// Triangle lists from the spec's list, strip and fan rules (3.7.2.1); strip triangles alternate
/// winding so that every one keeps the strip's orientation.
fn triangulate(mode: Mode, idx: &[u32], object: &str) -> Vec<u32> {
    match mode {
        Mode::Triangles => {
            if !idx.len().is_multiple_of(3) {
                log::warn!(
                    "{object}: {} indices is not a multiple of 3; the last {} are ignored",
                    idx.len(),
                    idx.len() % 3
                );
            }
            idx[..idx.len() - idx.len() % 3].to_vec()
        }
        Mode::TriangleStrip => {
            let mut out = Vec::with_capacity(3 * idx.len().saturating_sub(2));
            for i in 0..idx.len().saturating_sub(2) {
                let odd = i % 2;
                out.extend([idx[i], idx[i + 1 + odd], idx[i + 2 - odd]]);
            }
            out
        }
        Mode::TriangleFan => {
            let mut out = Vec::with_capacity(3 * idx.len().saturating_sub(2));
            for i in 0..idx.len().saturating_sub(2) {
                out.extend([idx[i + 1], idx[i + 2], idx[0]]);
            }
            out
        }
        _ => Vec::new(),
    }
}

/// One vertex per triangle corner with the face normal: flat shading that tangent generation can
/// work on.
fn unweld_flat(p: &mut Primitive) {
    let expand = |v: &Vec<Vec2>| -> Vec<Vec2> {
        if v.is_empty() {
            Vec::new()
        } else {
            p.indices.iter().map(|&i| v[i as usize]).collect()
        }
    };
    let uv0 = expand(&p.uv0);
    let uv1 = expand(&p.uv1);
    let colors: Vec<Vec4> = if p.colors.is_empty() {
        Vec::new()
    } else {
        p.indices.iter().map(|&i| p.colors[i as usize]).collect()
    };
    let positions: Vec<Vec3> = p.indices.iter().map(|&i| p.positions[i as usize]).collect();
    let normals = positions
        .chunks_exact(3)
        .flat_map(|t| {
            let n = (t[1] - t[0]).cross(t[2] - t[0]).normalize_or(Vec3::Z);
            [n, n, n]
        })
        .collect();
    p.indices = (0..positions.len() as u32).collect();
    p.positions = positions;
    p.normals = normals;
    p.uv0 = uv0;
    p.uv1 = uv1;
    p.colors = colors;
    p.tangents.clear();
}

struct Mikk<'a> {
    p: &'a Primitive,
    uv: Vec<Vec2>,
    corner_tangents: Vec<Vec4>,
}

impl mikktspace::Geometry for Mikk<'_> {
    fn num_faces(&self) -> usize {
        self.p.indices.len() / 3
    }
    fn num_vertices_of_face(&self, _face: usize) -> usize {
        3
    }
    fn position(&self, face: usize, vert: usize) -> [f32; 3] {
        self.p.positions[self.p.indices[3 * face + vert] as usize].to_array()
    }
    fn normal(&self, face: usize, vert: usize) -> [f32; 3] {
        self.p.normals[self.p.indices[3 * face + vert] as usize].to_array()
    }
    fn tex_coord(&self, face: usize, vert: usize) -> [f32; 2] {
        self.uv[self.p.indices[3 * face + vert] as usize].to_array()
    }
    fn set_tangent_encoded(&mut self, tangent: [f32; 4], face: usize, vert: usize) {
        if let Some(t) = self.corner_tangents.get_mut(3 * face + vert) {
            *t = Vec4::from(tangent);
        }
    }
}

/// MikkTSpace tangents in glTF's convention (bitangent = cross(normal, tangent.xyz) * w, pointing
/// to +v of the normal map, which is up in the image: MikkTSpace is given v flipped, as the
/// tools that author glTF tangents do). Vertices whose corners get different tangents are split.
fn generate_tangents(p: &mut Primitive, tex: &TextureRef, object: &str) {
    // MikkTSpace buckets vertices on a grid over the positions' extent; an extent beyond f32's
    // range (finite positions near +-3e38) sends every vertex to the first cell, and the crate
    // then indexes past its table (a panic, found by tests/gltf_fuzz.rs).
    let (lo, hi) = p.positions.iter().fold(
        (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN)),
        |(lo, hi), &v| (lo.min(v), hi.max(v)),
    );
    if !(hi - lo).is_finite() {
        log::warn!(
            "{object}: positions span more than f32's range; no tangents are generated and the normal texture has no effect"
        );
        return;
    }
    let uv_set = if tex.tex_coord == 0 { &p.uv0 } else { &p.uv1 };
    let uv = uv_set
        .iter()
        .map(|&t| {
            let t = tex.transform.apply(t);
            Vec2::new(t.x, 1.0 - t.y)
        })
        .collect();
    let mut mikk = Mikk {
        p: &*p,
        uv,
        corner_tangents: vec![Vec4::ZERO; p.indices.len()],
    };
    if !mikktspace::generate_tangents(&mut mikk) {
        log::warn!(
            "{object}: MikkTSpace could not generate tangents; the normal texture has no effect"
        );
        return;
    }
    let corner_tangents = mikk.corner_tangents;

    let n = p.positions.len();
    let mut tangents: Vec<Option<Vec4>> = vec![None; n];
    let mut splits: HashMap<(u32, [u32; 4]), u32> = HashMap::new();
    let mut extra: Vec<(u32, Vec4)> = Vec::new();
    for (corner, t) in corner_tangents.into_iter().enumerate() {
        let t = if t.is_finite() && t.truncate().length_squared() > 0.0 {
            t.truncate()
                .normalize()
                .extend(if t.w < 0.0 { -1.0 } else { 1.0 })
        } else {
            Vec4::new(1.0, 0.0, 0.0, 1.0)
        };
        let v = p.indices[corner];
        match tangents[v as usize] {
            None => tangents[v as usize] = Some(t),
            Some(old) if old.w == t.w && old.truncate().dot(t.truncate()) > 0.9999 => {}
            Some(_) => {
                let key = (v, t.to_array().map(f32::to_bits));
                let new = *splits.entry(key).or_insert_with(|| {
                    extra.push((v, t));
                    (n + extra.len() - 1) as u32
                });
                p.indices[corner] = new;
            }
        }
    }
    let mut tangents: Vec<Vec4> = tangents
        .into_iter()
        .map(|t| t.unwrap_or(Vec4::new(1.0, 0.0, 0.0, 1.0)))
        .collect();
    for (v, t) in extra {
        let v = v as usize;
        p.positions.push(p.positions[v]);
        p.normals.push(p.normals[v]);
        if !p.uv0.is_empty() {
            p.uv0.push(p.uv0[v]);
        }
        if !p.uv1.is_empty() {
            p.uv1.push(p.uv1[v]);
        }
        if !p.colors.is_empty() {
            p.colors.push(p.colors[v]);
        }
        tangents.push(t);
    }
    p.tangents = tangents;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn strips_and_fans_keep_orientation() {
        // A strip 0-1-2-3 is the quad (0,1,2), (1,3,2): both counter-clockwise like the first.
        assert_eq!(
            triangulate(Mode::TriangleStrip, &[0, 1, 2, 3], "t"),
            [0, 1, 2, 1, 3, 2]
        );
        assert_eq!(
            triangulate(Mode::TriangleFan, &[0, 1, 2, 3], "t"),
            [1, 2, 0, 2, 3, 0]
        );
        assert_eq!(triangulate(Mode::Triangles, &[0, 1, 2, 3], "t"), [0, 1, 2]);
        assert!(triangulate(Mode::TriangleStrip, &[0, 1], "t").is_empty());
    }

    #[test]
    fn tangents_of_a_plain_quad_follow_u_and_image_up() {
        // A quad in the XY plane facing +Z, u along +X, v (glTF: downwards in the image) along -Y.
        let mut p = Primitive {
            positions: vec![
                Vec3::new(0.0, 0.0, 0.0),
                Vec3::new(1.0, 0.0, 0.0),
                Vec3::new(1.0, 1.0, 0.0),
                Vec3::new(0.0, 1.0, 0.0),
            ],
            normals: vec![Vec3::Z; 4],
            uv0: vec![
                Vec2::new(0.0, 1.0),
                Vec2::new(1.0, 1.0),
                Vec2::new(1.0, 0.0),
                Vec2::new(0.0, 0.0),
            ],
            indices: vec![0, 1, 2, 0, 2, 3],
            ..Primitive::default()
        };
        generate_tangents(&mut p, &TextureRef::new(0), "t");
        assert_eq!(p.positions.len(), 4, "no split on a plain quad");
        for t in &p.tangents {
            assert!((t.truncate() - Vec3::X).length() < 1e-5, "{t}");
            // Bitangent = cross(N, T) * w = +Y: image up, where the normal map's green points.
            assert_eq!(t.w, 1.0);
        }
    }
}
