//! One SPIR-V module -> its `Layout`.

use std::borrow::Cow;
use std::collections::HashSet;

use spirq::prelude::*;
use spirq::ty::{AccessType, StructType};

use crate::exec_model::stage_bit;
use crate::merge::BindingUnion;
use crate::spec::spec_constants;
use crate::types::block;
use crate::uses::used_globals;
use crate::words::{storage_class, words_from_bytes, Scan};
use crate::workgroup::workgroup_size;
use crate::{
    merge, stage, Access, Binding, BoundBlock, Declared, DescriptorKind, Layout, Packing,
    PushConstants, PushRange, ReflectError,
};

/// Reflects a module with exactly one entry point. Only the resources that entry point statically
/// uses are reported, so that a binding declared by a shared include but unused by this stage does
/// not get this stage's bit. `file` is only used in error messages.
pub fn reflect_module(spirv: &[u32], file: &str) -> Result<Layout, ReflectError> {
    let scan = Scan::new(spirv, file)?;
    let [entry_decl] = scan.entry_points.as_slice() else {
        return Err(ReflectError::EntryPointCount {
            file: file.to_owned(),
            count: scan.entry_points.len(),
        });
    };

    // spirq supplies every resource with its type; `uses` decides which this entry point uses,
    // since spirq's own analysis misses some (see uses.rs).
    let entry_points = ReflectConfig::new()
        .spv(spirv)
        .ref_all_rscs(true)
        .reflect()
        .map_err(|e| ReflectError::Spirq {
            file: file.to_owned(),
            message: one_line(&format!("{e:#}")),
        })?;
    let [entry] = entry_points.as_slice() else {
        return Err(ReflectError::EntryPointCount {
            file: file.to_owned(),
            count: entry_points.len(),
        });
    };
    let stage = stage_bit(entry.exec_model, file)?;
    let used = used_globals(spirv, &scan, entry_decl.func);
    let used_bindings: HashSet<(u32, u32)> = used
        .iter()
        .filter_map(|&var| scan.descriptor_binding(var))
        .collect();
    let uses_push_constants = used
        .iter()
        .any(|var| scan.storage_class.get(var) == Some(&storage_class::PUSH_CONSTANT));

    let mut bindings = BindingUnion::default();
    let mut blocks = Vec::new();
    let mut declared = Vec::new();
    let mut push_constants = None;
    for var in &entry.vars {
        match var {
            Variable::Descriptor {
                name,
                desc_bind,
                desc_ty,
                ty,
                nbind,
            } => {
                let (set, binding) = desc_bind.into_inner();
                let fallback = format!("set{set}_binding{binding}");
                let element = innermost(ty);
                let struct_ty = element.as_struct();
                // An unnamed block instance (`buffer Vertices { ... };`) goes by its type name.
                let name = name
                    .clone()
                    .or_else(|| struct_ty.and_then(StructType::name).map(str::to_owned))
                    .unwrap_or_else(|| fallback.clone());
                declared.push(Declared {
                    set,
                    binding,
                    name: Cow::Owned(name.clone()),
                    file: Cow::Owned(file.to_owned()),
                });
                // Filtering by binding rather than by variable id, as spirq does not give ids.
                if !used_bindings.contains(&(set, binding)) {
                    continue;
                }
                let (kind, access) = descriptor_kind(desc_ty);
                let format = match (kind, element.as_storage_image()) {
                    (
                        DescriptorKind::StorageImage | DescriptorKind::StorageTexelBuffer,
                        Some(img),
                    ) => crate::format::glsl_name(img.fmt),
                    _ => "",
                };
                bindings.add(
                    file,
                    &Binding {
                        set,
                        binding,
                        name: Cow::Owned(name.clone()),
                        kind,
                        count: *nbind,
                        stages: stage,
                        access,
                        format: Cow::Borrowed(format),
                    },
                )?;
                if let (DescriptorKind::UniformBuffer | DescriptorKind::StorageBuffer, Some(st)) =
                    (kind, struct_ty)
                {
                    let packing = match kind {
                        DescriptorKind::UniformBuffer => Packing::Std140,
                        _ => Packing::Std430,
                    };
                    let what = format!("set {set}, binding {binding} (`{name}`)");
                    blocks.push(BoundBlock {
                        set,
                        binding,
                        variable: Cow::Owned(name),
                        kind,
                        block: block(st, &fallback, packing, &what, file)?,
                    });
                }
            }
            Variable::PushConstant { ty, .. } if uses_push_constants => {
                let Some(st) = ty.as_struct() else { continue };
                let block = block(st, "PushConstants", Packing::Std430, "push constants", file)?;
                push_constants = Some(PushConstants {
                    stages: stage,
                    size: block.size,
                    block,
                });
            }
            _ => {}
        }
    }
    blocks.sort_by_key(|b| (b.set, b.binding));
    blocks.dedup_by_key(|b| (b.set, b.binding));
    declared.sort_by_key(|d| (d.set, d.binding));
    declared.dedup_by_key(|d| (d.set, d.binding));

    let push_constant_ranges = push_constants
        .iter()
        .map(|pc| {
            let start = pc.block.members.iter().map(|m| m.offset).min().unwrap_or(0);
            PushRange {
                stages: stage,
                offset: start,
                size: pc.size.saturating_sub(start),
            }
        })
        .collect::<Vec<_>>();
    let workgroup = if stage == stage::COMPUTE {
        Some(workgroup_size(&scan, entry_decl, file)?)
    } else {
        None
    };
    let mut specs = spec_constants(&scan, file)?;
    // glslang leaves the constants of `local_size_x_id` and friends unnamed.
    if let Some(w) = &workgroup {
        for (id, axis) in w.spec_ids.iter().zip(["x", "y", "z"]) {
            let unnamed = specs
                .iter_mut()
                .find(|s| Some(s.id) == *id && s.name.is_empty());
            if let Some(s) = unnamed {
                s.name = Cow::Owned(format!("gl_WorkGroupSize.{axis}"));
            }
        }
    }
    Ok(Layout {
        stages: stage,
        bindings: Cow::Owned(bindings.finish()),
        push_constants,
        push_constant_ranges: Cow::Owned(push_constant_ranges),
        blocks: Cow::Owned(blocks),
        spec_constants: Cow::Owned(specs),
        workgroup_size: workgroup.as_ref().map_or([0; 3], |w| w.size),
        workgroup_spec_ids: workgroup.map_or([None; 3], |w| w.spec_ids),
        declared: Cow::Owned(declared),
    })
}

/// `reflect_module` on a file's bytes (a `.spv` file), checking that they are whole words.
pub fn reflect_bytes(bytes: &[u8], file: &str) -> Result<Layout, ReflectError> {
    reflect_module(&words_from_bytes(bytes, file)?, file)
}

/// Reflects and merges the modules of one pipeline, each given as (file name, file bytes): the
/// whole path from files to a pipeline layout, which is what the CLI and the fuzzer run.
pub fn reflect_pipeline(modules: &[(&str, &[u8])]) -> Result<Layout, ReflectError> {
    let layouts = modules
        .iter()
        .map(|(file, bytes)| reflect_bytes(bytes, file))
        .collect::<Result<Vec<_>, _>>()?;
    let named: Vec<(&str, &Layout)> = modules.iter().map(|m| m.0).zip(&layouts).collect();
    merge(&named)
}

fn innermost(ty: &spirq::ty::Type) -> &spirq::ty::Type {
    let mut t = ty;
    while let spirq::ty::Type::Array(a) = t {
        t = &a.element_ty;
    }
    t
}

/// spirq's messages can span lines (anyhow context chains); every error here is one line.
fn one_line(message: &str) -> String {
    message.split_whitespace().collect::<Vec<_>>().join(" ")
}

fn access(a: &AccessType) -> Access {
    match a {
        AccessType::ReadOnly => Access::ReadOnly,
        AccessType::WriteOnly => Access::WriteOnly,
        AccessType::ReadWrite => Access::ReadWrite,
    }
}

fn descriptor_kind(ty: &DescriptorType) -> (DescriptorKind, Access) {
    match ty {
        DescriptorType::Sampler() => (DescriptorKind::Sampler, Access::None),
        DescriptorType::CombinedImageSampler() => {
            (DescriptorKind::CombinedImageSampler, Access::None)
        }
        DescriptorType::SampledImage() => (DescriptorKind::SampledImage, Access::None),
        DescriptorType::StorageImage(a) => (DescriptorKind::StorageImage, access(a)),
        DescriptorType::UniformTexelBuffer() => (DescriptorKind::UniformTexelBuffer, Access::None),
        DescriptorType::StorageTexelBuffer(a) => (DescriptorKind::StorageTexelBuffer, access(a)),
        DescriptorType::UniformBuffer() => (DescriptorKind::UniformBuffer, Access::None),
        DescriptorType::StorageBuffer(a) => (DescriptorKind::StorageBuffer, access(a)),
        DescriptorType::InputAttachment(_) => (DescriptorKind::InputAttachment, Access::None),
        DescriptorType::AccelStruct() => (DescriptorKind::AccelerationStructure, Access::None),
    }
}
