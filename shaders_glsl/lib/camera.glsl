#ifndef VKRT_CAMERA_GLSL
#define VKRT_CAMERA_GLSL

#include "bindings.glsl"

layout(set = SET_VIEW, binding = 0, std140) uniform CameraConstants {
    mat4 world_from_camera;
    float tan_half_fov_y;
    float aspect;
    uint width;
    uint height;
} camera;

// A primary ray through `pixel + jitter` (jitter in [0,1)^2: a box filter). glTF convention: the
// camera looks down its local -Z with +Y up; image rows go down.
void camera_ray(vec2 pixel, vec2 jitter, out vec3 origin, out vec3 direction) {
    vec2 ndc = (pixel + jitter) / vec2(camera.width, camera.height) * 2.0 - 1.0;
    vec3 d = vec3(ndc.x * camera.tan_half_fov_y * camera.aspect, -ndc.y * camera.tan_half_fov_y, -1.0);
    origin = camera.world_from_camera[3].xyz;
    direction = normalize(mat3(camera.world_from_camera) * d);
}

#endif
