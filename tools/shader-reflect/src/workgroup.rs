//! Compute workgroup size. Precedence follows the SPIR-V spec: a `WorkgroupSize` built-in
//! overrides `LocalSizeId`, which replaces `LocalSize`. When the size is specialisable, the
//! reflected value is the specialisation constants' defaults, which is what a pipeline gets unless
//! it passes `VkSpecializationInfo`, and each dimension also names its constant id.

use crate::words::{exec_mode, EntryPointDecl, Scan};
use crate::ReflectError;

pub(crate) struct Workgroup {
    pub size: [u32; 3],
    pub spec_ids: [Option<u32>; 3],
}

pub(crate) fn workgroup_size(
    scan: &Scan,
    entry: &EntryPointDecl,
    file: &str,
) -> Result<Workgroup, ReflectError> {
    let malformed = |reason: String| ReflectError::Malformed {
        file: file.to_owned(),
        reason,
    };
    // Constant ids -> defaults and, for specialization constants, their ids.
    let from_ids = |ids: &[u32], what: &str| -> Result<Workgroup, ReflectError> {
        let [x, y, z] = ids else {
            return Err(malformed(format!(
                "{what} has {} components, not 3",
                ids.len()
            )));
        };
        let mut size = [0; 3];
        let mut spec_ids = [None; 3];
        for (i, id) in [x, y, z].into_iter().enumerate() {
            size[i] = scan.scalars.get(id).copied().ok_or_else(|| {
                malformed(format!(
                    "workgroup size component %{id} is not a scalar constant"
                ))
            })?;
            if scan.spec_constants.contains_key(id) {
                spec_ids[i] = scan.spec_ids.get(id).copied();
            }
        }
        Ok(Workgroup { size, spec_ids })
    };

    // glslang also writes the defaults into `LocalSize` literals, but other compilers need not.
    if let Some(id) = scan.workgroup_size_builtin() {
        let parts = scan
            .composites
            .get(&id)
            .map(Vec::as_slice)
            .unwrap_or_default();
        return from_ids(parts, "the WorkgroupSize built-in");
    }
    let modes = scan.exec_modes.iter().filter(|m| m.func == entry.func);
    let mut literal = None;
    for mode in modes {
        match mode.mode {
            exec_mode::LOCAL_SIZE_ID => return from_ids(&mode.operands, "LocalSizeId"),
            exec_mode::LOCAL_SIZE => literal = Some(mode.operands.clone()),
            _ => {}
        }
    }
    match literal {
        Some(values) => {
            let size = values.try_into().map_err(|v: Vec<u32>| {
                malformed(format!("LocalSize has {} components, not 3", v.len()))
            })?;
            Ok(Workgroup {
                size,
                spec_ids: [None; 3],
            })
        }
        None => Err(malformed(
            "compute entry point declares no workgroup size".to_owned(),
        )),
    }
}
