#version 460
// G-buffer: world normal (RGBA16F, facing the camera; the geometric normal where the mesh has no
// normals) and velocity (RG16_SNORM: previous minus current position in UV units, unjittered).
#extension GL_GOOGLE_include_directive : require

#include "ao_view.glsl"

layout(location = 0) in vec3 world_normal;
layout(location = 1) in vec3 world_position;

layout(location = 0) out vec4 out_normal;
layout(location = 1) out vec2 out_velocity;

vec2 uv_of(mat4 world_from_camera, vec3 world) {
    vec4 c = ao_clip(inverse(world_from_camera), world, vec2(0.5));
    return c.xy / c.w * 0.5 + 0.5;
}

void main() {
    vec3 geometric = cross(dFdx(world_position), dFdy(world_position));
    vec3 n = dot(world_normal, world_normal) > 0.0 ? world_normal : geometric;
    n = normalize(n);
    vec3 to_camera = camera.world_from_camera[3].xyz - world_position;
    if (dot(n, to_camera) < 0.0) {
        n = -n;
    }
    out_normal = vec4(n, 1.0);
    out_velocity = uv_of(ao_view.prev_world_from_camera, world_position) -
                   uv_of(camera.world_from_camera, world_position);
}
