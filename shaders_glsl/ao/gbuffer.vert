#version 460
// G-buffer vertices: positions, normals and texture coordinates from the scene's vertex buffer
// (GpuVertex, 64 bytes), one draw per (instance, primitive) with its world matrix and material
// as push constants.
#extension GL_GOOGLE_include_directive : require

#include "ao_view.glsl"

layout(push_constant) uniform DrawConstants {
    mat4 world_from_object;
    uint material;
    uint draw_pad0;
    uint draw_pad1;
    uint draw_pad2;
} draw;

layout(location = 0) in vec4 position_u;
layout(location = 1) in vec4 normal_v;
layout(location = 2) in vec4 uv1;

layout(location = 0) out vec3 world_normal;
layout(location = 1) out vec3 world_position;
layout(location = 2) out vec4 uvs; // set 0 in xy, set 1 in zw

void main() {
    vec4 world = draw.world_from_object * vec4(position_u.xyz, 1.0);
    world_position = world.xyz;
    world_normal = transpose(inverse(mat3(draw.world_from_object))) * normal_v.xyz;
    uvs = vec4(position_u.w, normal_v.w, uv1.xy);
    gl_Position = ao_clip(inverse(camera.world_from_camera), world.xyz, ao_view.jitter);
}
