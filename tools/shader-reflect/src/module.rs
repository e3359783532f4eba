//! One SPIR-V module -> its `Layout`.

use std::borrow::Cow;
use std::collections::HashSet;

use spirq::prelude::*;
use spirq::ty::StructType;

use crate::exec_model::stage_bit;
use crate::merge::BindingUnion;
use crate::types::block;
use crate::uses::used_globals;
use crate::words::{storage_class, Scan};
use crate::workgroup::workgroup_size;
use crate::{stage, Binding, BoundBlock, DescriptorKind, Layout, PushConstants, ReflectError};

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
            message: format!("{e:#}"),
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
    let mut uniform_blocks = Vec::new();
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
                // Filtering by binding rather than by variable id, as spirq does not give ids.
                if !used_bindings.contains(&(set, binding)) {
                    continue;
                }
                let fallback = format!("set{set}_binding{binding}");
                let struct_ty = ty.as_struct();
                // An unnamed block instance (`buffer Vertices { ... };`) goes by its type name.
                let name = name
                    .clone()
                    .or_else(|| struct_ty.and_then(StructType::name).map(str::to_owned))
                    .unwrap_or_else(|| fallback.clone());
                let kind = descriptor_kind(desc_ty);
                bindings.add(
                    file,
                    &Binding {
                        set,
                        binding,
                        name: Cow::Owned(name),
                        kind,
                        count: *nbind,
                        stages: stage,
                    },
                )?;
                if let (DescriptorKind::UniformBuffer, Some(st)) = (kind, struct_ty) {
                    uniform_blocks.push(BoundBlock {
                        set,
                        binding,
                        block: block(st, &fallback, file)?,
                    });
                }
            }
            Variable::PushConstant { ty, .. } if uses_push_constants => {
                let Some(st) = ty.as_struct() else { continue };
                let block = block(st, "PushConstants", file)?;
                push_constants = Some(PushConstants {
                    stages: stage,
                    size: block.size,
                    block,
                });
            }
            _ => {}
        }
    }
    uniform_blocks.sort_by_key(|b| (b.set, b.binding));
    uniform_blocks.dedup_by_key(|b| (b.set, b.binding));

    let workgroup = if stage == stage::COMPUTE {
        workgroup_size(&scan, entry_decl, file)?
    } else {
        [0; 3]
    };
    Ok(Layout {
        stages: stage,
        bindings: Cow::Owned(bindings.finish()),
        push_constants,
        uniform_blocks: Cow::Owned(uniform_blocks),
        workgroup_size: workgroup,
    })
}

fn descriptor_kind(ty: &DescriptorType) -> DescriptorKind {
    match ty {
        DescriptorType::Sampler() => DescriptorKind::Sampler,
        DescriptorType::CombinedImageSampler() => DescriptorKind::CombinedImageSampler,
        DescriptorType::SampledImage() => DescriptorKind::SampledImage,
        DescriptorType::StorageImage(_) => DescriptorKind::StorageImage,
        DescriptorType::UniformTexelBuffer() => DescriptorKind::UniformTexelBuffer,
        DescriptorType::StorageTexelBuffer(_) => DescriptorKind::StorageTexelBuffer,
        DescriptorType::UniformBuffer() => DescriptorKind::UniformBuffer,
        DescriptorType::StorageBuffer(_) => DescriptorKind::StorageBuffer,
        DescriptorType::InputAttachment(_) => DescriptorKind::InputAttachment,
        DescriptorType::AccelStruct() => DescriptorKind::AccelerationStructure,
    }
}
