#version 460
// Temporal accumulation: each AO pixel finds itself in the previous frame through the velocity
// buffer, checks that the previous pixel saw the same surface (within a pixel's footprint, or on
// its plane with a close normal; always, for the same pixel of a still camera), and
// if not retries the pixels one over around the reprojected point. Accepted
// history (mean, count) is faded (count times `history_fade`) when the depth changed between the
// frames; a pixel traced this frame then adds its sample to the running mean, with the count
// capped at `max_history` (an exponential average from there). Untraced pixels carry their
// reprojected history unchanged: the history holds only samples traced at that surface.
// Output: RG16_UNORM, mean in R, count / 255 in G.
#extension GL_GOOGLE_include_directive : require

layout(local_size_x = 8, local_size_y = 8, local_size_z = 1) in;

#include "ao_view.glsl"
#include "ao_surface.glsl"

layout(set = SET_PASS, binding = 0) uniform sampler2D raw;
layout(set = SET_PASS, binding = 1) uniform sampler2D ao_geometry;
layout(set = SET_PASS, binding = 2) uniform sampler2D prev_geometry;
layout(set = SET_PASS, binding = 3) uniform sampler2D prev_history;
layout(set = SET_PASS, binding = 4) uniform sampler2D velocity;
layout(set = SET_PASS, binding = 5, rg16) uniform writeonly image2D history;

const float COUNT_SCALE = 255.0;
// A depth change beyond this fraction of the view depth fades the history.
const float DEPTH_CHANGE = 0.01;

bool same_surface(vec3 p, vec3 n, float z, ivec2 q) {
    if (!ao_inside(q)) {
        return false;
    }
    vec4 g = texelFetch(prev_geometry, q, 0);
    float prev_z = g.w;
    if (prev_z <= 0.0) {
        return false;
    }
    vec3 pq = ao_world_position(vec2(ao_source_pixel(q)), ao_view.prev_jitter, prev_z,
                                ao_view.prev_world_from_camera);
    float footprint = camera.pixel_spread * z * float(ao_view.trace_scale);
    return ao_same_surface(p, n, z, pq, g.xyz, footprint);
}

void main() {
    ivec2 pixel = ivec2(gl_GlobalInvocationID.xy);
    if (!ao_inside(pixel)) {
        return;
    }
    vec4 geometry = texelFetch(ao_geometry, pixel, 0);
    float z = geometry.w;
    bool still = ao_view.camera_still != 0u;
    // A moving camera reprojects surfaces: background (nothing drawn, AO 1) keeps no history.
    if (z <= 0.0 && !still) {
        imageStore(history, pixel, vec4(1.0, 0.0, 0.0, 0.0));
        return;
    }
    float mean = 0.0;
    float count = 0.0;
    ivec2 found = ivec2(-1);
    vec3 p = vec3(0.0);
    if (ao_view.history_valid != 0u && still) {
        // A still camera sees the same footprint in every pixel each frame: the history holds
        // whatever surfaces (or background) the jitter lands on, and the running mean is the box
        // filter's, as with filters off.
        found = pixel;
    } else if (ao_view.history_valid != 0u) {
        vec3 n = geometry.xyz;
        ivec2 s = ao_source_pixel(pixel);
        p = ao_world_position(vec2(s), ao_view.jitter, z, camera.world_from_camera);
        // Velocity is in G-buffer UV (unjittered); the AO grid may be coarser.
        vec2 uv = (vec2(s) + 0.5) / vec2(camera.width, camera.height) +
                  texelFetch(velocity, s, 0).rg;
        vec2 f = uv * vec2(camera.width, camera.height) / float(ao_view.trace_scale) - 0.5;
        ivec2 nearest = ivec2(floor(f + 0.5));
        // The nearest pixel, else the closest of its 8 neighbours that saw this surface: with
        // the sub-pixel jitter an edge pixel sees one surface in one frame and the other in the
        // next, and the history of either is a pixel over.
        float best = 1e30;
        if (same_surface(p, n, z, nearest)) {
            found = nearest;
        } else {
            for (int dy = -1; dy <= 1; dy++) {
                for (int dx = -1; dx <= 1; dx++) {
                    ivec2 q = nearest + ivec2(dx, dy);
                    vec2 d = vec2(q) - f;
                    if ((dx != 0 || dy != 0) && dot(d, d) < best && same_surface(p, n, z, q)) {
                        best = dot(d, d);
                        found = q;
                    }
                }
            }
        }
    }
    if (found.x >= 0) {
        vec2 h = texelFetch(prev_history, found, 0).rg;
        mean = h.r;
        count = floor(h.g * COUNT_SCALE + 0.5);
        if (!still && abs(ao_view_depth(p, ao_view.prev_world_from_camera) - z) > DEPTH_CHANGE * z) {
            count = floor(count * ao_view.history_fade);
        }
    }
    if (ao_traced(pixel)) {
        count = min(count + 1.0, float(ao_view.max_history));
        mean += (texelFetch(raw, pixel, 0).r - mean) / count;
    }
    imageStore(history, pixel, vec4(mean, count / COUNT_SCALE, 0.0, 0.0));
}
