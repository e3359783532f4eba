// The scene's features as specialization constants. src/render/features.rs picks them from the
// scene at upload and the path tracer's pipelines are specialized with them, so the driver's
// compiler folds away what a scene never uses (Cycles compiles its kernels with only the features
// a scene needs, for the same reason): a Lambertian box does not pay for clearcoat layering,
// sheen tables or a medium stack. Each constant only gates code; with every one true (the
// defaults, which unspecialized shaders such as the sampling tests keep) the shader is the
// general one. A constant that is false for a scene that uses the feature renders it wrongly, so
// they are never set by hand: tests/specialization.rs checks both directions.
#ifndef VKRT_FEATURES_GLSL
#define VKRT_FEATURES_GLSL

layout(constant_id = 0) const bool FEATURE_TEXTURES = true;         // any texture slot is used
layout(constant_id = 1) const bool FEATURE_NORMAL_MAPS = true;      // normal or clearcoat-normal textures
layout(constant_id = 2) const bool FEATURE_ALPHA = true;            // alpha MASK or BLEND materials
layout(constant_id = 3) const bool FEATURE_TRANSMISSION = true;     // KHR_materials_transmission
layout(constant_id = 4) const bool FEATURE_VOLUMES = true;          // KHR_materials_volume (the medium stack)
layout(constant_id = 5) const bool FEATURE_CLEARCOAT = true;        // KHR_materials_clearcoat
layout(constant_id = 6) const bool FEATURE_SHEEN = true;            // KHR_materials_sheen
layout(constant_id = 7) const bool FEATURE_ANISOTROPY = true;       // KHR_materials_anisotropy
layout(constant_id = 8) const bool FEATURE_ENVIRONMENT_MAP = true;  // an equirectangular environment
layout(constant_id = 9) const bool FEATURE_PUNCTUAL_LIGHTS = true;  // point, spot or directional lights
layout(constant_id = 10) const bool FEATURE_IRIDESCENCE = true;     // KHR_materials_iridescence
layout(constant_id = 11) const bool FEATURE_DIFFUSE_TRANSMISSION = true; // KHR_materials_diffuse_transmission
layout(constant_id = 12) const bool FEATURE_DISPERSION = true;      // KHR_materials_dispersion (volumes)

#endif
