#version 460
// SVGF's last stage: remodulation, or one of the debug views. The filter's change of the
// illumination (filtered minus the history's mean) times the history's mean albedo (the
// demodulator lib/svgf_view.glsl defines), added to the history's mean colour: where the filter
// changes nothing (a converged still history) the picture is the colour's own running mean, with
// none of the bias that mean(illumination) x mean(albedo) has where a pixel's samples see
// surfaces of different albedo and light. Output: linear RGB, alpha 1.
#extension GL_GOOGLE_include_directive : require

layout(local_size_x = 8, local_size_y = 8, local_size_z = 1) in;

#include "svgf_view.glsl"

layout(set = SET_PASS, binding = 0) uniform sampler2D filtered;     // illumination, variance
layout(set = SET_PASS, binding = 1) uniform sampler2D estimate;     // the variance pass's output
layout(set = SET_PASS, binding = 2) uniform sampler2D illumination; // the history length in a
layout(set = SET_PASS, binding = 3) uniform sampler2D albedo;
layout(set = SET_PASS, binding = 4) uniform sampler2D colour;
layout(set = SET_PASS, binding = 5, rgba32f) uniform writeonly image2D image;

void main() {
    ivec2 pixel = ivec2(gl_GlobalInvocationID.xy);
    if (!svgf_inside(pixel)) {
        return;
    }
    vec4 f = texelFetch(filtered, pixel, 0);
    vec3 c;
    if (svgf.output_view == SVGF_VIEW_VARIANCE) {
        c = vec3(sqrt(texelFetch(estimate, pixel, 0).a));
    } else if (svgf.output_view == SVGF_VIEW_HISTORY) {
        c = vec3(min(texelFetch(illumination, pixel, 0).a / svgf.max_history, 1.0));
    } else if (svgf.output_view == SVGF_VIEW_ILLUMINATION) {
        c = f.rgb;
    } else {
        vec3 change = f.rgb - texelFetch(illumination, pixel, 0).rgb;
        c = max(texelFetch(colour, pixel, 0).rgb + change * texelFetch(albedo, pixel, 0).rgb, vec3(0.0));
    }
    imageStore(image, pixel, vec4(c, 1.0));
}
