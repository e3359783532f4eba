//! Execution model -> `stage` bit.

use spirq::entry_point::ExecutionModel;

use crate::{stage, ReflectError};

pub(crate) fn stage_bit(model: ExecutionModel, file: &str) -> Result<u32, ReflectError> {
    // spirq's `spirv` crate names the ray-tracing models *NV; the KHR ones are the same values.
    Ok(match model {
        ExecutionModel::Vertex => stage::VERTEX,
        ExecutionModel::Fragment => stage::FRAGMENT,
        ExecutionModel::GLCompute => stage::COMPUTE,
        ExecutionModel::RayGenerationNV => stage::RAYGEN,
        ExecutionModel::AnyHitNV => stage::ANY_HIT,
        ExecutionModel::ClosestHitNV => stage::CLOSEST_HIT,
        ExecutionModel::MissNV => stage::MISS,
        ExecutionModel::IntersectionNV => stage::INTERSECTION,
        ExecutionModel::CallableNV => stage::CALLABLE,
        other => {
            return Err(ReflectError::UnsupportedStage {
                file: file.to_owned(),
                model: format!("{other:?}"),
            })
        }
    })
}
