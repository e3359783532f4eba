// Scene data in set 0, as uploaded by render/scene_gpu/ (the Rust mirror structs live in
// src/render/gpu_types.rs and are checked against this layout by reflection).
#ifndef VKRT_SCENE_GLSL
#define VKRT_SCENE_GLSL

#extension GL_EXT_ray_tracing : require
#extension GL_EXT_nonuniform_qualifier : require

#include "bindings.glsl"

#include "scene_types.glsl"

layout(set = SET_FRAME, binding = 0, std140) uniform FrameConstants {
    uint light_count;
    uint geometry_count;
    uint env_kind;
    uint env_light;             // index of the environment in lights[], or NO_LIGHT
    vec4 env_radiance_rotation; // rgb uniform radiance, w rotation about +Y (radians)
    uint env_width;
    uint env_height;
    uint light_infinite_first;  // lights before it are in the light BVH, the rest are infinite
    float light_tree_share;     // the local lights' share of all lights' power
} frame;

layout(set = SET_FRAME, binding = 1) uniform accelerationStructureEXT tlas;

layout(set = SET_FRAME, binding = 2, std430) readonly buffer Vertices { Vertex vertices[]; };
layout(set = SET_FRAME, binding = 3, std430) readonly buffer Indices { uint indices[]; };
layout(set = SET_FRAME, binding = 4, std430) readonly buffer Geometries { GeometryData geometries[]; };
layout(set = SET_FRAME, binding = 5, std430) readonly buffer Materials { MaterialData materials[]; };
layout(set = SET_FRAME, binding = 6, std430) readonly buffer Lights { LightData lights[]; };
layout(set = SET_FRAME, binding = 7) uniform sampler2D environment_map;
layout(set = SET_FRAME, binding = 8, std430) readonly buffer EnvDistribution { EnvTexel env_texels[]; };
layout(set = SET_FRAME, binding = 9, std430) readonly buffer LightNodes { LightNode light_nodes[]; };
// Every material texture; runtime-sized, partially bound (descriptor indexing).
layout(set = SET_FRAME, binding = 10) uniform sampler2D textures[];

#endif
