#version 460
// Reflection fixture: an input attachment (fragment stages only) beside a uniform block.
layout(input_attachment_index = 0, set = 2, binding = 0) uniform subpassInput gbuffer;

layout(set = 2, binding = 1, std140) uniform Tonemap {
    float exposure;
    vec3 white;
} tonemap;

layout(location = 0) out vec4 color;

void main() {
    color = vec4(subpassLoad(gbuffer).rgb * tonemap.exposure / tonemap.white, 1.0);
}
