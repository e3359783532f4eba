#ifndef VKRT_SVGF_VIEW_GLSL
#define VKRT_SVGF_VIEW_GLSL

#include "camera.glsl"

// Per-frame values of the SVGF denoiser beside the camera (set 1): the previous frame's camera
// for reprojection, whether there is a history and the camera is still, and the filter's
// parameters.
layout(set = SET_VIEW, binding = 1, std140) uniform SvgfView {
    mat4 prev_camera_from_world;
    uint history_valid;       // 0 on the first frame: the previous frame's images hold nothing yet
    uint camera_still;        // 1: the camera has not moved since the previous frame
    float max_history;        // history length cap while the camera moves (an exponential average)
    float still_max_history;  // the cap while it is still (a running mean, as accumulation is)
    float phi_luminance;      // the luminance edge-stopping width, in standard deviations
    float atrous_full_count;  // the A-Trous radius is full below this history length, shrinking above
    uint output_view;         // what remodulate writes: an SVGF_VIEW_* below
    uint svgf_pad;
} svgf;

const uint SVGF_VIEW_IMAGE = 0u;
const uint SVGF_VIEW_VARIANCE = 1u; // the standard deviation of the illumination's luminance
const uint SVGF_VIEW_HISTORY = 2u;  // history length / max_history
const uint SVGF_VIEW_ILLUMINATION = 3u; // the filtered demodulated illumination

bool svgf_inside(ivec2 pixel) {
    return all(greaterThanEqual(pixel, ivec2(0))) &&
           all(lessThan(pixel, ivec2(camera.width, camera.height)));
}

// Where the previous frame's camera saw world point `world`, in pixels with pixel centres at
// integers (so the nearest pixel is floor(f + 0.5)); far off the image when behind it. The
// inverse of camera_ray in camera.glsl.
vec2 svgf_previous_pixel(vec3 world) {
    vec3 p = (svgf.prev_camera_from_world * vec4(world, 1.0)).xyz;
    vec2 plane;
    if (camera.projection == PROJECTION_ORTHOGRAPHIC) {
        plane = p.xy;
    } else {
        if (p.z >= 0.0) {
            return vec2(-1e9);
        }
        plane = p.xy / -p.z;
    }
    vec2 ndc = vec2(plane.x / (camera.tan_half_fov_y * camera.aspect), -plane.y / camera.tan_half_fov_y);
    return (ndc * 0.5 + 0.5) * vec2(camera.width, camera.height) - 0.5;
}

// Demodulation divides by the albedo where it is not black; the same rule remodulates.
vec3 svgf_demodulator(vec3 albedo) {
    return mix(vec3(1.0), albedo, greaterThan(albedo, vec3(1e-3)));
}

#endif
