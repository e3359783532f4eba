#ifndef VKRT_AO_VIEW_GLSL
#define VKRT_AO_VIEW_GLSL

#include "camera.glsl"

// Per-frame values of the AO technique beside the camera (set 1): the previous frame's camera
// for velocity, this frame's sub-pixel jitter and the tracing parameters.
layout(set = SET_VIEW, binding = 1, std140) uniform AoView {
    mat4 prev_world_from_camera;
    vec2 jitter;        // this frame's G-buffer sample inside the pixel, in [0,1)^2
    float near_plane;   // reversed infinite perspective: depth = near / view distance along -Z
    float ao_radius;    // ray length; <= 0 means unlimited (a miss is unoccluded)
    uint frame_index;   // the frame's sample index (random streams)
    uint ao_rays;       // rays per pixel per frame
    uint ao_seed;
    uint ao_pad;
} ao_view;

// Reversed infinite perspective: clip = (x', y', near, -z) for camera-space (x, y, z); the image
// is sampled at pixel centres, so the jitter moves the geometry by (0.5 - jitter) pixels.
vec4 ao_clip(mat4 camera_from_world, vec3 world, vec2 jitter) {
    vec3 p = (camera_from_world * vec4(world, 1.0)).xyz;
    float t = camera.tan_half_fov_y;
    vec4 clip = vec4(p.x / (t * camera.aspect), -p.y / t, ao_view.near_plane, -p.z);
    clip.xy += (0.5 - jitter) * 2.0 / vec2(camera.width, camera.height) * clip.w;
    return clip;
}

#endif
