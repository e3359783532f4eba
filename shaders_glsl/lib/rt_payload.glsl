// What the ray-tracing pipeline's hit and miss shaders hand back to the raygen shader: exactly
// the fields of `Hit` (surface.glsl) that the ray-query backend reads from a committed hit.
#ifndef VKRT_RT_PAYLOAD_GLSL
#define VKRT_RT_PAYLOAD_GLSL

struct HitPayload {
    uint valid;
    float t;
    uint instance;
    uint geometry;
    uint primitive;
    vec2 bary;
    mat4x3 object_to_world;
    mat4x3 world_to_object;
};

// Payload locations and shader-binding-table indices, shared by every stage of the pipeline.
const int PAYLOAD_HIT = 0;
const int PAYLOAD_SHADOW = 1;
const uint MISS_PRIMARY = 0u;
const uint MISS_SHADOW = 1u;

#endif
