//! KHR_materials_variants: named sets of materials for the same geometry (a shoe in three
//! colours). The file lists the variants' names; a primitive maps some of them to materials of
//! its own, and keeps its `material` for the rest. `--variant NAME` chooses one; without it every
//! primitive keeps its default material, as the extension says.

use gltf::json;
use gltf::json::Value;

use super::error::{Fault, GltfErrorKind, Result};

const EXT: &str = "KHR_materials_variants";

/// The variants' names, in the file's order (their indices are what mappings name).
pub(crate) fn names(root: &json::Root) -> Result<Vec<String>> {
    let Some(ext) = root.extensions.as_ref().and_then(|e| e.others.get(EXT)) else {
        return Ok(Vec::new());
    };
    let fail = |m: String| Fault::new(GltfErrorKind::Invalid, "", format!("{EXT}: {m}"));
    let Some(list) = ext.get("variants").and_then(Value::as_array) else {
        return Err(fail("no 'variants' array".into()));
    };
    list.iter()
        .enumerate()
        .map(|(i, v)| match v.get("name").and_then(Value::as_str) {
            Some(name) => Ok(name.to_string()),
            None => Err(fail(format!("variant {i} has no name"))),
        })
        .collect()
}

/// The index of the variant `choice` names, or an error listing the file's variants.
pub(crate) fn choose(names: &[String], choice: &str) -> Result<usize> {
    names.iter().position(|n| n == choice).ok_or_else(|| {
        let known = if names.is_empty() {
            "the file has no variants".to_string()
        } else {
            let quoted: Vec<String> = names.iter().map(|n| format!("'{n}'")).collect();
            format!("the file's variants are {}", quoted.join(", "))
        };
        Fault::new(
            GltfErrorKind::Variant,
            "",
            format!("no variant named '{choice}' ({known})"),
        )
    })
}

/// The material a primitive's mappings give `variant`, if any of them lists it. Mappings that
/// name a variant or material the file does not have are errors (`object` names the primitive).
pub(crate) fn mapped_material(
    prim: &json::mesh::Primitive,
    variant: usize,
    variants: usize,
    materials: usize,
    object: &str,
) -> Result<Option<usize>> {
    let Some(ext) = prim.extensions.as_ref().and_then(|e| e.others.get(EXT)) else {
        return Ok(None);
    };
    let fail = |m: String| Fault::new(GltfErrorKind::Invalid, object, format!("{EXT}: {m}"));
    let Some(mappings) = ext.get("mappings").and_then(Value::as_array) else {
        return Err(fail("no 'mappings' array".into()));
    };
    let mut found = None;
    for (k, mapping) in mappings.iter().enumerate() {
        let material = mapping.get("material").and_then(Value::as_u64);
        let listed = mapping.get("variants").and_then(Value::as_array);
        let (Some(material), Some(listed)) = (material, listed) else {
            return Err(fail(format!("mapping {k} needs a material and variants")));
        };
        if material as usize >= materials {
            return Err(fail(format!(
                "mapping {k}: material {material} does not exist"
            )));
        }
        for v in listed {
            match v.as_u64() {
                Some(v) if (v as usize) < variants => {
                    if v as usize == variant && found.is_none() {
                        found = Some(material as usize);
                    }
                }
                _ => return Err(fail(format!("mapping {k}: variant {v} does not exist"))),
            }
        }
    }
    Ok(found)
}
