// Adaptive sampling's fold and stopping rule (post/adaptive.comp), after the dispatch's samples.
//
// The sample indices alternate in aligned blocks of four between half A and half B, each half a
// sample sequence of its own (lib/pathtrace_pixel.glsl); each half keeps its running mean and
// the mean of its squared luminance. A half has converged once it holds at least
// `min_half` samples and its relative standard error
//     e = sqrt(var / n) / sqrt(mean^2 + 0.01)         (luminance; var the sample variance)
// is under the threshold: e^2 is the expected per-pixel relMSE of the half's mean, in the form
// the project scores images with; the picture averages the two halves, so T = 0.02 asks each
// pixel for a relMSE of about 2e-4.
// A pixel takes samples until both halves have converged.
//
// Unbiased by cross-fitting. Stopping a pixel when its own estimate looks converged biases it:
// a run of samples that happen to agree (often a run of dark ones) stops it early, and the
// estimate keeps that run. Here each half's estimate is cut where the OTHER half converged: the
// picture is (A's mean over A's first tau_B samples + B's mean over B's first tau_A samples) / 2,
// tau_X being the round in which half X's own error first fell under the threshold. tau_B is a
// function of B's samples alone, which are independent of A's, so A's first tau_B samples are a
// sample of fixed size as far as A is concerned and their mean is unbiased; likewise for B.
// (Cycles compares the mean with a half-buffer in the same spirit, but keeps all samples in its
// picture, which is slightly biased.) A pixel's halves go on to the later of the two taus; the
// samples after its own cut are spent on the other half's decision, not on the picture.
// One caveat: a --time-limit ends every pixel at a round that depends on how many pixels were
// still sampling, this one among them, so a time-limited adaptive render is unbiased only to
// second order (a render limited by --spp, or converged, is not affected).
//
// VKRT_PLANTED_SELF_DECIDED (tests/adaptive.rs) is the usual biased rule instead: the picture is
// the mean of every sample, and the pixel stops when the error of that mean is under the
// threshold.
#ifndef VKRT_ADAPTIVE_FOLD_GLSL
#define VKRT_ADAPTIVE_FOLD_GLSL

#include "accumulate.glsl"
#include "colour.glsl"
#include "post_params.glsl"

layout(local_size_x = 8, local_size_y = 8, local_size_z = 1) in;

layout(push_constant, std430) uniform AdaptiveParams {
    float threshold; // T above
    uint min_half;   // samples a half holds before it may converge (--min-spp / 2, rounded up)
} adaptive;

layout(set = SET_PASS, binding = 0, rgba32f) uniform readonly image2D samples;    // the dispatch's: rgb sum, accepted
layout(set = SET_PASS, binding = 1, rgba32f) uniform readonly image2D samples_b;  // its half-B part
layout(set = SET_PASS, binding = 2, rgba32f) uniform readonly image2D samples_sq; // x, y: sum of luminance^2, A and B
layout(set = SET_PASS, binding = 3, rgba32f) uniform image2D half_a;              // running rgb mean, samples
layout(set = SET_PASS, binding = 4, rgba32f) uniform image2D half_b;
layout(set = SET_PASS, binding = 5, rgba32f) uniform image2D output_a;            // half_a when B converged
layout(set = SET_PASS, binding = 6, rgba32f) uniform image2D output_b;            // half_b when A converged
layout(set = SET_PASS, binding = 7, rgba32f) uniform image2D adaptive_moments;    // x, y: mean luminance^2 of A, B; z, w: converged
layout(set = SET_PASS, binding = 8, rgba32f) uniform image2D accumulation;        // the picture, samples taken

// Adds `added` samples of rgb sum `sum` and luminance^2 sum `sq` to a half.
void fold_half(inout vec4 half_state, inout float mean_sq, vec3 sum, float sq, float added) {
    if (added > 0.0) {
        float n = half_state.w + added;
        half_state.rgb = fold_mean(half_state.rgb, sum, added, n);
        mean_sq = fold_mean(mean_sq, sq, added, n);
        half_state.w = n;
    }
}

// `ready`: both halves hold min_half samples. A decision made while the other half had fewer
// (its picture cut short, or empty) would make which estimate the pixel keeps depend on this
// half's own samples; the counts alone decide readiness, and they follow the schedule.
bool half_converged(vec4 half_state, float mean_sq, bool ready) {
    float n = half_state.w;
    if (!ready) {
        return false;
    }
    float mean = luminance(half_state.rgb);
    float variance = max(mean_sq - mean * mean, 0.0) * n / (n - 1.0);
    return variance / n < adaptive.threshold * adaptive.threshold * (mean * mean + 0.01);
}

void main() {
    ivec2 pixel = ivec2(gl_GlobalInvocationID.xy);
    if (pixel.x >= int(post.width) || pixel.y >= int(post.height)) {
        return;
    }
    vec4 s = imageLoad(samples, pixel);
    if (s.w <= 0.0) {
        return; // converged, or every sample was NaN or Inf
    }
    vec4 sb = imageLoad(samples_b, pixel);
    vec4 sq = imageLoad(samples_sq, pixel);
    vec4 a = imageLoad(half_a, pixel);
    vec4 b = imageLoad(half_b, pixel);
    vec4 m = imageLoad(adaptive_moments, pixel);
    fold_half(a, m.x, s.rgb - sb.rgb, sq.x, s.w - sb.w);
    fold_half(b, m.y, sb.rgb, sq.y, sb.w);
    vec4 oa = imageLoad(output_a, pixel);
    vec4 ob = imageLoad(output_b, pixel);
    bool ready = min(a.w, b.w) >= max(float(adaptive.min_half), 2.0);
#ifdef VKRT_PLANTED_SELF_DECIDED
    float n = a.w + b.w;
    vec3 mean = (a.rgb * a.w + b.rgb * b.w) / n;
    vec4 pooled = vec4(mean, n);
    float pooled_sq = (m.x * a.w + m.y * b.w) / n;
    if (m.z < 0.5 && half_converged(pooled, pooled_sq, ready)) {
        m.zw = vec2(1.0);
    }
    imageStore(half_a, pixel, a);
    imageStore(half_b, pixel, b);
    imageStore(output_a, pixel, oa); // unchanged: kept so the bindings match the product fold's
    imageStore(output_b, pixel, ob);
    imageStore(adaptive_moments, pixel, m);
    imageStore(accumulation, pixel, pooled);
#else
    // Each decision freezes the other half's picture at this round.
    if (m.z < 0.5 && half_converged(a, m.x, ready)) {
        m.z = 1.0;
        ob = b;
    }
    if (m.w < 0.5 && half_converged(b, m.y, ready)) {
        m.w = 1.0;
        oa = a;
    }
    imageStore(half_a, pixel, a);
    imageStore(half_b, pixel, b);
    imageStore(output_a, pixel, oa);
    imageStore(output_b, pixel, ob);
    imageStore(adaptive_moments, pixel, m);
    vec4 pa = m.w > 0.5 ? oa : a;
    vec4 pb = m.z > 0.5 ? ob : b;
    vec3 picture = pa.w > 0.0 && pb.w > 0.0 ? 0.5 * (pa.rgb + pb.rgb) : (pa.w > 0.0 ? pa.rgb : pb.rgb);
    imageStore(accumulation, pixel, vec4(picture, a.w + b.w));
#endif
}

#endif
