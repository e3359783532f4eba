#version 460
// The AO image at the G-buffer's resolution: r = g = b = AO, a = the samples behind it (-1 where
// nothing was drawn: background is AO 1 with no samples, which is not a hole). At full
// resolution each pixel takes its own AO pixel; at half resolution a joint bilateral upsample
// weighs the four nearest AO pixels by distance, depth (on the pixel's plane) and normal. A
// pixel whose candidates hold no sample yet (interleaving, before its first trace, filters off)
// takes the nearest AO pixel within two that has one. Background (nothing drawn) is 1.
#extension GL_GOOGLE_include_directive : require

layout(local_size_x = 8, local_size_y = 8, local_size_z = 1) in;

#include "ao_view.glsl"

layout(push_constant) uniform ResolveParams {
    uint support_channel; // where the sample count is in `result`: 1 (g) or 3 (a)
    float support_scale;  // and by what it is multiplied (255 for the UNORM history)
    uint view;            // what to show: an AO_VIEW_* below
} resolve;

// AO (of whichever stage `result` is), or the G-buffer for the viewer's debug views.
const uint AO_VIEW_AO = 0u;
const uint AO_VIEW_NORMAL = 1u;   // world normal * 0.5 + 0.5
const uint AO_VIEW_DEPTH = 2u;    // 1 / (1 + view depth)
const uint AO_VIEW_VELOCITY = 3u; // 0.5 + velocity * 8 (G-buffer UV per frame)
const uint AO_VIEW_RAW = 4u;      // `result` as it is, nearest AO pixel, no hole filling
const uint AO_VIEW_ALBEDO = 5u;   // the material's base colour

layout(set = SET_PASS, binding = 0) uniform sampler2D result;
layout(set = SET_PASS, binding = 1) uniform sampler2D depth;
layout(set = SET_PASS, binding = 2) uniform sampler2D normals;
layout(set = SET_PASS, binding = 3) uniform sampler2D ao_geometry;
layout(set = SET_PASS, binding = 4) uniform sampler2D velocity;
layout(set = SET_PASS, binding = 5) uniform sampler2D albedo;
layout(set = SET_PASS, binding = 6, rgba32f) uniform writeonly image2D ao_image;

vec2 fetch(ivec2 q) {
    vec4 r = texelFetch(result, q, 0);
    return vec2(r.r, r[resolve.support_channel] * resolve.support_scale);
}

void main() {
    ivec2 pixel = ivec2(gl_GlobalInvocationID.xy);
    if (pixel.x >= int(camera.width) || pixel.y >= int(camera.height)) {
        return;
    }
    float d = texelFetch(depth, pixel, 0).r;
    if (d <= 0.0) {
        imageStore(ao_image, pixel, vec4(1.0, 1.0, 1.0, -1.0));
        return;
    }
    float z = ao_view.near_plane / d;
    vec3 n = normalize(texelFetch(normals, pixel, 0).xyz);
    if (resolve.view != AO_VIEW_AO) {
        vec3 c = resolve.view == AO_VIEW_NORMAL   ? n * 0.5 + 0.5
               : resolve.view == AO_VIEW_DEPTH    ? vec3(1.0 / (1.0 + z))
               : resolve.view == AO_VIEW_VELOCITY ? vec3(0.5 + texelFetch(velocity, pixel, 0).rg * 8.0, 0.5)
               : resolve.view == AO_VIEW_ALBEDO   ? texelFetch(albedo, pixel, 0).rgb
               : vec3(texelFetch(result, pixel / int(ao_view.trace_scale), 0).r);
        imageStore(ao_image, pixel, vec4(c, 1.0));
        return;
    }
    float ao = 0.0;
    float support = 0.0;
    if (ao_view.trace_scale == 1u) {
        vec2 r = fetch(pixel);
        ao = r.x;
        support = r.y;
    } else {
        vec2 f = (vec2(pixel) + 0.5) / float(ao_view.trace_scale) - 0.5;
        ivec2 base = ivec2(floor(f));
        vec2 t = f - vec2(base);
        float sum = 0.0, weight = 0.0, samples = 0.0;
        for (int i = 0; i < 4; i++) {
            ivec2 o = ivec2(i & 1, i >> 1);
            ivec2 q = clamp(base + o, ivec2(0), ao_size() - 1);
            vec2 r = fetch(q);
            vec4 gq = texelFetch(ao_geometry, q, 0);
            if (r.y <= 0.0 || gq.w <= 0.0) {
                continue;
            }
            vec2 b = mix(1.0 - t, t, vec2(o));
            float dz = abs(gq.w - z) / (0.02 * z);
            float c = max(dot(n, gq.xyz), 0.0);
            c *= c;
            float w = (b.x * b.y + 1e-3) * exp(-dz * dz) * c * c * c * c;
            sum += r.x * w;
            weight += w;
            samples = max(samples, r.y);
        }
        if (weight > 1e-8) {
            ao = sum / weight;
            support = samples;
        }
    }
    if (support <= 0.0) {
        // Nothing here yet: the nearest AO pixel with a sample, preferring the closest depth.
        ivec2 centre = pixel / int(ao_view.trace_scale);
        float best = 1e30;
        for (int dy = -2; dy <= 2; dy++) {
            for (int dx = -2; dx <= 2; dx++) {
                ivec2 q = centre + ivec2(dx, dy);
                if (!ao_inside(q)) {
                    continue;
                }
                vec2 r = fetch(q);
                float zq = texelFetch(ao_geometry, q, 0).w;
                float cost = float(dx * dx + dy * dy) + abs(zq - z) / (0.01 * z);
                if (r.y > 0.0 && zq > 0.0 && cost < best) {
                    best = cost;
                    ao = r.x;
                    support = r.y;
                }
            }
        }
    }
    imageStore(ao_image, pixel, vec4(ao, ao, ao, support));
}
