// SVGF (Schied et al. 2017), temporal stage. Turns this frame's path-traced sample (one a pixel)
// and its first-hit AOVs (lib/path_aov.glsl: albedo and normal of the first vertex that is not a
// mirror, depth and position of the camera ray's hit) into this frame's geometry, and folds the
// demodulated illumination (colour / albedo), its luminance moments, the albedo and the colour
// itself into the reprojected history (remodulation adds the filter's change of the illumination
// to the colour's mean, so the converged picture keeps no demodulation bias at edges).
//
// Reprojection: the pixel's hit point is projected into the previous camera, and the history
// taken from the nearest pixel there, else the closest of its 8 neighbours, that saw the same
// surface (ao_same_surface: the AO's temporal test) and whose history never held a sample of
// an emitter's face: a light is a hundred times its surroundings, so a pixel beside it that took
// the history of one that straddled its edge would show a ghost of the light (such pixels start
// again instead, and show what their own samples see). A still camera keeps each pixel's own
// history, whatever its jittered samples hit, so its mean is the box-filtered pixel as
// accumulation's is. The history length is capped at `still_max_history` while still (a running
// mean) and at `max_history` in motion (an exponential average, which forgets what moved).
// A pixel whose sample was rejected (not finite) carries its own history unchanged.
// svgf/temporal.comp compiles this; tests/ plant defects in it.
#ifndef VKRT_SVGF_TEMPORAL_GLSL
#define VKRT_SVGF_TEMPORAL_GLSL
layout(local_size_x = 8, local_size_y = 8, local_size_z = 1) in;

#include "svgf_view.glsl"
#include "ao_surface.glsl"
#include "colour.glsl"

// This frame's sums (pathtrace/trace_aov.*): one sample a pixel.
layout(set = SET_PASS, binding = 0, rgba32f) uniform readonly image2D samples;          // colour sum, accepted
layout(set = SET_PASS, binding = 1, rgba32f) uniform readonly image2D aov_albedo_depth; // albedo sum, depth sum
layout(set = SET_PASS, binding = 2, rgba32f) uniform readonly image2D aov_normal_hits;  // normal sum, hits
layout(set = SET_PASS, binding = 3, rgba32f) uniform readonly image2D aov_position;     // position sum, emitter hits
layout(set = SET_PASS, binding = 4) uniform sampler2D prev_geometry;
layout(set = SET_PASS, binding = 5) uniform sampler2D prev_position;
layout(set = SET_PASS, binding = 6) uniform sampler2D prev_illumination;
layout(set = SET_PASS, binding = 7) uniform sampler2D prev_moments;
layout(set = SET_PASS, binding = 8) uniform sampler2D prev_albedo;
layout(set = SET_PASS, binding = 9) uniform sampler2D prev_colour;
// This frame's: normal and view depth (0: the camera ray escaped; negative: it hit an emitter,
// which the filters then leave alone, as they leave the background: a light's radiance is
// not the illumination of its neighbours); hit point and whether there
// is one; illumination mean and history length; luminance moments and the fraction of samples
// that hit an emitter; the demodulator's mean; the colour's mean.
layout(set = SET_PASS, binding = 10, rgba32f) uniform writeonly image2D geometry;
layout(set = SET_PASS, binding = 11, rgba32f) uniform writeonly image2D position;
layout(set = SET_PASS, binding = 12, rgba32f) uniform writeonly image2D illumination;
layout(set = SET_PASS, binding = 13, rgba32f) uniform writeonly image2D moments;
layout(set = SET_PASS, binding = 14, rgba32f) uniform writeonly image2D albedo;
layout(set = SET_PASS, binding = 15, rgba32f) uniform writeonly image2D colour;

bool same_surface(vec3 p, vec3 n, float z, ivec2 q) {
    if (!svgf_inside(q)) {
        return false;
    }
    vec4 g = texelFetch(prev_geometry, q, 0);
    if (g.w <= 0.0) {
        return false;
    }
    if (texelFetch(prev_moments, q, 0).z > 0.0) {
        return false;
    }
    vec3 pq = texelFetch(prev_position, q, 0).xyz;
    return ao_same_surface(p, n, z, pq, g.xyz, camera.pixel_spread * z);
}

void main() {
    ivec2 pixel = ivec2(gl_GlobalInvocationID.xy);
    if (!svgf_inside(pixel)) {
        return;
    }
    vec4 s = imageLoad(samples, pixel);
    vec4 ad = imageLoad(aov_albedo_depth, pixel);
    vec4 nh = imageLoad(aov_normal_hits, pixel);
    float accepted = s.w;
    float hits = nh.w;
    float z = hits > 0.0 ? ad.w / hits : 0.0;
    vec4 ps = imageLoad(aov_position, pixel);
    vec3 p = hits > 0.0 ? ps.xyz / hits : vec3(0.0);
    vec3 n = dot(nh.xyz, nh.xyz) > 0.0 ? normalize(nh.xyz) : vec3(0.0);
    bool emitter = ps.w > 0.0;
    if (accepted <= 0.0 && svgf.history_valid != 0u) {
        // No samples this frame (adaptive sampling found the pixel converged, which only
        // happens with the camera still): the surface is the one the history saw.
        vec4 g = texelFetch(prev_geometry, pixel, 0);
        vec4 pp = texelFetch(prev_position, pixel, 0);
        imageStore(geometry, pixel, g);
        imageStore(position, pixel, pp);
        n = g.xyz;
        z = abs(g.w);
        p = pp.xyz;
        emitter = g.w < 0.0;
    } else {
        imageStore(geometry, pixel, vec4(n, emitter ? -z : z));
        imageStore(position, pixel, vec4(p, hits > 0.0 ? 1.0 : 0.0));
    }

    bool still = svgf.camera_still != 0u;
    ivec2 found = ivec2(-1);
    bool same_pixel = still || accepted <= 0.0;
#ifdef VKRT_PLANTED_SVGF_NO_REPROJECTION
    same_pixel = true;
#endif
    if (svgf.history_valid != 0u && same_pixel) {
        found = pixel;
    } else if (svgf.history_valid != 0u && z > 0.0 && !emitter) {
        vec2 f = svgf_previous_pixel(p);
        ivec2 nearest = ivec2(floor(f + 0.5));
        if (same_surface(p, n, z, nearest)) {
            found = nearest;
        } else {
            float best = 1e30;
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
    vec4 h = vec4(0.0);
    vec4 m = vec4(0.0);
    vec4 a = vec4(0.0);
    vec4 c = vec4(0.0);
    if (found.x >= 0) {
        c = texelFetch(prev_colour, found, 0);
        h = texelFetch(prev_illumination, found, 0);
        m = texelFetch(prev_moments, found, 0);
        a = texelFetch(prev_albedo, found, 0);
#ifdef VKRT_PLANTED_SVGF_NO_HISTORY
        h.a = 0.0;
#endif
    }
    if (accepted > 0.0) {
        vec3 demodulator = svgf_demodulator(ad.rgb / accepted);
        vec3 sample_colour = s.rgb / accepted;
        vec3 l = sample_colour / demodulator;
        float y = luminance(l);
        float cap = still ? svgf.still_max_history : svgf.max_history;
        h.a = min(h.a + 1.0, cap);
        float alpha = 1.0 / h.a;
        h.rgb = mix(h.rgb, l, alpha);
        m.xyz = mix(m.xyz, vec3(y, y * y, emitter ? 1.0 : 0.0), alpha);
        a.rgb = mix(a.rgb, demodulator, alpha);
        c.rgb = mix(c.rgb, sample_colour, alpha);
    }
    imageStore(illumination, pixel, h);
    imageStore(moments, pixel, m);
    imageStore(albedo, pixel, a);
    imageStore(colour, pixel, c);
}

#endif
