// Scene data in set 0, as uploaded by render/scene_gpu.rs (the Rust mirror structs live in
// src/render/gpu_types.rs and are checked against this layout by reflection).
#ifndef VKRT_SCENE_GLSL
#define VKRT_SCENE_GLSL

#extension GL_EXT_ray_tracing : require

#include "bindings.glsl"

const uint NO_LIGHT = 0xFFFFFFFFu;

struct Vertex {
    vec4 position_u; // object-space position, texture u
    vec4 normal_v;   // object-space normal (zero: flat shading), texture v
};

struct InstanceData {
    uint first_index;   // into Indices, of the mesh's first triangle
    uint vertex_offset; // added to every index of the mesh
    uint material;
    uint light_offset;  // light index of the instance's triangle 0, or NO_LIGHT
};

struct MaterialData {
    vec4 base_color; // rgb albedo
    vec4 emission;   // rgb radiance, one-sided (front face)
};

// An emissive triangle in world space with its alias-table entry.
struct LightTriangle {
    vec4 p0_area;
    vec4 p1_pmf;
    vec4 p2_alias_prob;
    vec4 emission_alias; // rgb radiance, w = alias index as uint bits
};

layout(set = SET_FRAME, binding = 0, std140) uniform FrameConstants {
    uint light_count;
    uint instance_count;
    uint frame_pad0;
    uint frame_pad1;
} frame;

layout(set = SET_FRAME, binding = 1) uniform accelerationStructureEXT tlas;

layout(set = SET_FRAME, binding = 2, std430) readonly buffer Vertices { Vertex vertices[]; };
layout(set = SET_FRAME, binding = 3, std430) readonly buffer Indices { uint indices[]; };
layout(set = SET_FRAME, binding = 4, std430) readonly buffer Instances { InstanceData instances[]; };
layout(set = SET_FRAME, binding = 5, std430) readonly buffer Materials { MaterialData materials[]; };
layout(set = SET_FRAME, binding = 6, std430) readonly buffer Lights { LightTriangle lights[]; };

#endif
