#version 460
// Closest hit: report where the ray landed; the raygen shader shades it (one level of recursion).
#extension GL_EXT_ray_tracing : require
#extension GL_GOOGLE_include_directive : require

#include "rt_payload.glsl"

layout(location = PAYLOAD_HIT) rayPayloadInEXT HitPayload payload;
hitAttributeEXT vec2 bary;

void main() {
    payload.valid = 1u;
    payload.t = gl_HitTEXT;
    payload.instance = uint(gl_InstanceCustomIndexEXT);
    payload.geometry = uint(gl_GeometryIndexEXT);
    payload.primitive = uint(gl_PrimitiveID);
    payload.bary = bary;
    payload.object_to_world = gl_ObjectToWorldEXT;
    payload.world_to_object = gl_WorldToObjectEXT;
}
