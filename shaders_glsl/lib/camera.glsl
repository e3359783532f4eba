#ifndef VKRT_CAMERA_GLSL
#define VKRT_CAMERA_GLSL

#include "bindings.glsl"

const uint PROJECTION_PERSPECTIVE = 0u;
const uint PROJECTION_ORTHOGRAPHIC = 1u;

layout(set = SET_VIEW, binding = 0, std140) uniform CameraConstants {
    mat4 world_from_camera;
    float tan_half_fov_y; // perspective: tan(yfov / 2); orthographic: ymag
    float aspect;
    uint width;
    uint height;
    uint projection;
    float pixel_spread;   // ray-cone spread angle of one pixel (perspective)
    float pixel_width;    // ray-cone width at the camera (orthographic: one pixel)
    uint camera_pad;
} camera;

// A primary ray through `pixel + jitter` (jitter in [0,1)^2: a box filter). glTF convention: the
// camera looks down its local -Z with +Y up; image rows go down.
void camera_ray(vec2 pixel, vec2 jitter, out vec3 origin, out vec3 direction) {
    vec2 ndc = (pixel + jitter) / vec2(camera.width, camera.height) * 2.0 - 1.0;
    vec2 plane = vec2(ndc.x * camera.tan_half_fov_y * camera.aspect, -ndc.y * camera.tan_half_fov_y);
    if (camera.projection == PROJECTION_ORTHOGRAPHIC) {
        origin = (camera.world_from_camera * vec4(plane, 0.0, 1.0)).xyz;
        direction = normalize(-camera.world_from_camera[2].xyz);
        return;
    }
    origin = camera.world_from_camera[3].xyz;
    direction = normalize(mat3(camera.world_from_camera) * vec3(plane, -1.0));
}

#endif
