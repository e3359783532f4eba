#version 460
// Miss for camera and bounce rays: the ray escaped (the raygen shader adds the environment).
#extension GL_EXT_ray_tracing : require
#extension GL_GOOGLE_include_directive : require

#include "rt_payload.glsl"

layout(location = PAYLOAD_HIT) rayPayloadInEXT HitPayload payload;

void main() {
    payload.valid = 0u;
}
