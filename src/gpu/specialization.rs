//! Specialization constants by name: the values a pipeline is made with, matched to each stage's
//! `constant_id`s through its reflected layout, so no id is written twice (once in GLSL, once
//! here) and a renamed or deleted constant is an error instead of a value the driver ignores.

use super::error::{GpuError, GpuResult};
use ash::vk;
use shader_reflect::{Layout, SpecValue};

/// Boolean specialization constants, by their GLSL names.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Specialization {
    pub values: Vec<(&'static str, bool)>,
}

/// One stage's `VkSpecializationInfo` and the storage it points into.
pub struct StageSpecialization {
    entries: Vec<vk::SpecializationMapEntry>,
    data: Vec<u8>,
}

impl StageSpecialization {
    /// The info to chain into the stage's create info; `None` when the stage declares none of
    /// the constants (its defaults then stand).
    pub fn info(&self) -> Option<vk::SpecializationInfo<'_>> {
        (!self.entries.is_empty()).then(|| {
            vk::SpecializationInfo::default()
                .map_entries(&self.entries)
                .data(&self.data)
        })
    }
}

impl Specialization {
    /// Every value must name a boolean constant of at least one of `layouts` (the pipeline's
    /// stages): a name no stage declares is a constant the shaders lost or renamed.
    pub fn check(&self, layouts: &[&Layout], pipeline: &str) -> GpuResult<()> {
        for (name, _) in &self.values {
            let declared = layouts.iter().flat_map(|l| l.spec_constants.iter());
            let found: Vec<_> = declared.filter(|s| s.name == *name).collect();
            if found.is_empty() {
                return Err(GpuError::Invalid(format!(
                    "{pipeline}: no stage declares the specialization constant {name}"
                )));
            }
            if let Some(s) = found
                .iter()
                .find(|s| !matches!(s.default, SpecValue::Bool(_)))
            {
                return Err(GpuError::Invalid(format!(
                    "{pipeline}: specialization constant {name} is a {}, not a bool",
                    s.ty
                )));
            }
        }
        Ok(())
    }

    /// The entries of the constants `layout` (one stage) declares, each a VkBool32.
    pub fn for_stage(&self, layout: &Layout) -> StageSpecialization {
        let mut entries = Vec::new();
        let mut data = Vec::new();
        for (name, value) in &self.values {
            let Some(s) = layout.spec_constants.iter().find(|s| s.name == *name) else {
                continue;
            };
            entries.push(vk::SpecializationMapEntry {
                constant_id: s.id,
                offset: data.len() as u32,
                size: std::mem::size_of::<vk::Bool32>(),
            });
            data.extend_from_slice(&vk::Bool32::from(*value).to_ne_bytes());
        }
        StageSpecialization { entries, data }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use shader_reflect::SpecConstant;
    use std::borrow::Cow;

    fn layout(constants: &[(u32, &'static str, SpecValue)]) -> Layout {
        Layout {
            spec_constants: Cow::Owned(
                constants
                    .iter()
                    .map(|(id, name, default)| SpecConstant {
                        id: *id,
                        name: Cow::Borrowed(name),
                        ty: Cow::Borrowed(match default {
                            SpecValue::Bool(_) => "bool",
                            _ => "float",
                        }),
                        default: *default,
                    })
                    .collect(),
            ),
            stages: 0,
            bindings: Cow::Borrowed(&[]),
            push_constants: None,
            push_constant_ranges: Cow::Borrowed(&[]),
            blocks: Cow::Borrowed(&[]),
            workgroup_size: [0; 3],
            workgroup_spec_ids: [None; 3],
            declared: Cow::Borrowed(&[]),
        }
    }

    #[test]
    fn entries_follow_the_stages_ids_and_skip_what_it_does_not_declare() {
        let stage = layout(&[
            (7, "B", SpecValue::Bool(true)),
            (3, "A", SpecValue::Bool(true)),
        ]);
        let spec = Specialization {
            values: vec![("A", false), ("C", true), ("B", true)],
        };
        let s = spec.for_stage(&stage);
        let ids: Vec<_> = s
            .entries
            .iter()
            .map(|e| (e.constant_id, e.offset))
            .collect();
        assert_eq!(ids, [(3, 0), (7, 4)]);
        assert_eq!(s.data, [0, 0, 0, 0, 1, 0, 0, 0]);
        assert!(Specialization::default().for_stage(&stage).info().is_none());
    }

    #[test]
    fn a_name_no_stage_declares_or_of_another_type_is_an_error() {
        let a = layout(&[(0, "A", SpecValue::Bool(true))]);
        let b = layout(&[(1, "F", SpecValue::Float(0.5))]);
        let ok = Specialization {
            values: vec![("A", false)],
        };
        assert!(ok.check(&[&a, &b], "p").is_ok());
        let lost = Specialization {
            values: vec![("A", false), ("GONE", true)],
        };
        let e = lost.check(&[&a, &b], "p").unwrap_err().to_string();
        assert!(e.contains("GONE"), "{e}");
        let float = Specialization {
            values: vec![("F", false)],
        };
        let e = float.check(&[&a, &b], "p").unwrap_err().to_string();
        assert!(e.contains("not a bool"), "{e}");
    }
}
