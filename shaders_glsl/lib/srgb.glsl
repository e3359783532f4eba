#ifndef VKRT_SRGB_GLSL
#define VKRT_SRGB_GLSL

// IEC 61966-2-1, input clamped to [0, 1]; output::linear_to_srgb on the CPU.
float linear_to_srgb(float x) {
    x = clamp(x, 0.0, 1.0);
    return x <= 0.0031308 ? 12.92 * x : 1.055 * pow(x, 1.0 / 2.4) - 0.055;
}

#endif
