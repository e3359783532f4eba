//! Specialization constants from the raw words: spirq reports their ids and types but not their
//! defaults, which a pipeline gets unless it specialises them.

use std::borrow::Cow;

use crate::words::{ScalarDecl, Scan};
use crate::{ReflectError, SpecConstant, SpecValue};

/// Every scalar specialization constant with a `SpecId`, sorted by id.
pub(crate) fn spec_constants(scan: &Scan, file: &str) -> Result<Vec<SpecConstant>, ReflectError> {
    let mut out = Vec::new();
    for (result, decl) in &scan.spec_constants {
        // Without a SpecId the constant cannot be specialised: nothing to report.
        let Some(&id) = scan.spec_ids.get(result) else {
            continue;
        };
        let ty = scan
            .scalar_types
            .get(&decl.ty)
            .ok_or_else(|| ReflectError::Malformed {
                file: file.to_owned(),
                reason: format!("specialization constant {id} is not of a scalar type"),
            })?;
        let low = u64::from(decl.words.first().copied().unwrap_or(0));
        let high = u64::from(decl.words.get(1).copied().unwrap_or(0));
        let (ty_name, default) = match *ty {
            ScalarDecl::Bool => ("bool", SpecValue::Bool(decl.bool_default.unwrap_or(false))),
            ScalarDecl::Int { width, signed } => {
                let bits = if width > 32 { low | (high << 32) } else { low };
                match (width, signed) {
                    (64, true) => ("int64_t", SpecValue::Int(bits as i64)),
                    (64, false) => ("uint64_t", SpecValue::Uint(bits)),
                    // Narrow literals are sign-extended into their word (SPIR-V 2.2.1).
                    (_, true) => ("int", SpecValue::Int(i64::from(bits as u32 as i32))),
                    (_, false) => ("uint", SpecValue::Uint(bits)),
                }
            }
            ScalarDecl::Float { width: 64 } => (
                "double",
                SpecValue::Float(f64::from_bits(low | (high << 32))),
            ),
            ScalarDecl::Float { .. } => (
                "float",
                SpecValue::Float(f64::from(f32::from_bits(low as u32))),
            ),
        };
        out.push(SpecConstant {
            id,
            name: Cow::Owned(scan.names.get(result).cloned().unwrap_or_default()),
            ty: Cow::Borrowed(ty_name),
            default,
        });
    }
    out.sort_by_key(|s| s.id);
    Ok(out)
}
