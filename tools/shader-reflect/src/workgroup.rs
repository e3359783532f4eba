//! Compute workgroup size. Precedence follows the SPIR-V spec: a `WorkgroupSize` built-in
//! overrides `LocalSizeId`, which replaces `LocalSize`. When the size is specialisable, the
//! reflected value is the specialisation constants' defaults, which is what a pipeline gets unless
//! it passes `VkSpecializationInfo`.

use crate::words::{exec_mode, EntryPointDecl, Scan};
use crate::ReflectError;

pub(crate) fn workgroup_size(
    scan: &Scan,
    entry: &EntryPointDecl,
    file: &str,
) -> Result<[u32; 3], ReflectError> {
    let constant = |id: &u32| {
        scan.scalars
            .get(id)
            .copied()
            .ok_or_else(|| ReflectError::Malformed {
                file: file.to_owned(),
                reason: format!("workgroup size component %{id} is not a scalar constant"),
            })
    };
    let three = |values: Vec<u32>, what: &str| -> Result<[u32; 3], ReflectError> {
        values
            .try_into()
            .map_err(|v: Vec<u32>| ReflectError::Malformed {
                file: file.to_owned(),
                reason: format!("{what} has {} components, not 3", v.len()),
            })
    };

    // glslang also writes the defaults into `LocalSize` literals, but other compilers need not.
    if let Some(id) = scan.workgroup_size_builtin() {
        let parts = scan
            .composites
            .get(&id)
            .map(Vec::as_slice)
            .unwrap_or_default();
        let values = parts.iter().map(constant).collect::<Result<Vec<_>, _>>()?;
        return three(values, "the WorkgroupSize built-in");
    }
    let modes = scan.exec_modes.iter().filter(|m| m.func == entry.func);
    let mut literal = None;
    for mode in modes {
        match mode.mode {
            exec_mode::LOCAL_SIZE_ID => {
                let values = mode
                    .operands
                    .iter()
                    .map(constant)
                    .collect::<Result<_, _>>()?;
                return three(values, "LocalSizeId");
            }
            exec_mode::LOCAL_SIZE => literal = Some(mode.operands.clone()),
            _ => {}
        }
    }
    match literal {
        Some(values) => three(values, "LocalSize"),
        None => Err(ReflectError::Malformed {
            file: file.to_owned(),
            reason: "compute entry point declares no workgroup size".to_owned(),
        }),
    }
}
