#version 460
// Reflection fixture: the closest-hit stage of the rt.* pipeline. Its push constants start at
// byte 16, so its range differs from raygen's.
#extension GL_EXT_ray_tracing : require
#extension GL_EXT_nonuniform_qualifier : require

struct Vertex {
    vec4 position_u;
    vec4 normal_v;
};

layout(set = 0, binding = 0) uniform accelerationStructureEXT tlas; // declared, unused here
layout(set = 0, binding = 2, std430) readonly buffer Vertices { Vertex vertices[]; };
layout(set = 0, binding = 3) uniform sampler2D textures[];

layout(push_constant) uniform Push {
    layout(offset = 16) vec4 tint;
} pc;

layout(location = 0) rayPayloadInEXT vec3 radiance;
hitAttributeEXT vec2 bary;

void main() {
    Vertex v = vertices[3 * gl_PrimitiveID];
    vec2 uv = vec2(v.position_u.w, v.normal_v.w) + bary;
    radiance = texture(textures[nonuniformEXT(gl_InstanceCustomIndexEXT)], uv).rgb * pc.tint.rgb;
}
