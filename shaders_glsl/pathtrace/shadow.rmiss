#version 460
// Miss for shadow rays: nothing blocks the light. Shadow rays skip closest-hit shaders and stop at
// the first hit, so this is the only shader that writes their payload.
#extension GL_EXT_ray_tracing : require
#extension GL_GOOGLE_include_directive : require

#include "rt_payload.glsl"

layout(location = PAYLOAD_SHADOW) rayPayloadInEXT uint visible;

void main() {
    visible = 1u;
}
