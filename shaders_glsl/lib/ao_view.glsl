#ifndef VKRT_AO_VIEW_GLSL
#define VKRT_AO_VIEW_GLSL

#include "camera.glsl"

// Per-frame values of the AO technique beside the camera (set 1): the previous frame's camera
// and jitter for reprojection, this frame's sub-pixel jitter, the tracing pattern (resolution,
// interleaving, noise) and the reuse parameters.
layout(set = SET_VIEW, binding = 1, std140) uniform AoView {
    mat4 prev_world_from_camera;
    vec2 jitter;        // this frame's G-buffer sample inside the pixel, in [0,1)^2
    vec2 prev_jitter;   // the previous frame's
    uvec2 noise_offset; // this frame's toroidal shift of the blue-noise tile
    vec2 noise_shift;   // this frame's Cranley-Patterson rotation of the blue-noise values
    float near_plane;   // reversed infinite perspective: depth = near / view distance along -Z
    float ao_radius;    // ray length; <= 0 means unlimited (a miss is unoccluded)
    uint frame_index;   // the frame's sample index (random streams, interleave pattern)
    uint ao_rays;       // rays per traced pixel per frame
    uint ao_seed;
    uint trace_scale;   // G-buffer pixels per AO pixel along each axis: 1, or 2 at half resolution
    uint interleave;    // 1: trace one AO pixel of each 2x2 block per frame, rotating
    uint history_valid; // 0 on the first frame: the previous frame's images hold nothing yet
    uint blue_noise;    // 1: blue-noise ray directions; 0: white (independent per pixel)
    float history_fade; // history count factor when the depth changed between frames
    uint max_history;   // history sample count cap (255: the count is stored in 8 bits' range)
    float spatial_full_count; // spatial reuse fades out as the history count reaches this
    float atrous_full_count;  // the A-Trous radius is full below this count, shrinking above
    uint camera_still;  // 1: the camera has not moved since the previous frame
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

// The world point at view depth `z` (distance along the camera's -Z) seen through G-buffer pixel
// `pixel` at sub-pixel `jitter` by a camera at `world_from_camera`: the inverse of `ao_clip`.
vec3 ao_world_position(vec2 pixel, vec2 jitter, float z, mat4 world_from_camera) {
    vec2 ndc = (pixel + jitter) / vec2(camera.width, camera.height) * 2.0 - 1.0;
    vec2 plane = vec2(ndc.x * camera.tan_half_fov_y * camera.aspect, -ndc.y * camera.tan_half_fov_y);
    return (world_from_camera * vec4(plane * z, -z, 1.0)).xyz;
}

// View depth of a world point for the camera at `world_from_camera`.
float ao_view_depth(vec3 world, mat4 world_from_camera) {
    return dot(world - world_from_camera[3].xyz, -normalize(world_from_camera[2].xyz));
}

// The G-buffer pixel an AO pixel stands for: itself, or the top-left of its 2x2 block.
ivec2 ao_source_pixel(ivec2 ao_pixel) {
    ivec2 s = ao_pixel * int(ao_view.trace_scale);
    return min(s, ivec2(camera.width, camera.height) - 1);
}

// Interleaving visits the pixels of each 2x2 block in the order (0,0), (1,1), (1,0), (0,1): the
// two diagonals first, so any two consecutive frames cover the block evenly.
ivec2 ao_interleave_offset(uint frame) {
    const ivec2 order[4] = ivec2[4](ivec2(0, 0), ivec2(1, 1), ivec2(1, 0), ivec2(0, 1));
    return order[frame & 3u];
}

bool ao_traced(ivec2 ao_pixel) {
    return ao_view.interleave == 0u || (ao_pixel & 1) == ao_interleave_offset(ao_view.frame_index);
}

// The AO passes' resolution: the G-buffer's, or half of it rounded up.
ivec2 ao_size() {
    int s = int(ao_view.trace_scale);
    return (ivec2(camera.width, camera.height) + s - 1) / s;
}

bool ao_inside(ivec2 ao_pixel) {
    return all(greaterThanEqual(ao_pixel, ivec2(0))) && all(lessThan(ao_pixel, ao_size()));
}

#endif
