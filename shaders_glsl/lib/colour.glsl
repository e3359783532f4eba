#ifndef VKRT_COLOUR_GLSL
#define VKRT_COLOUR_GLSL

float luminance(vec3 c) {
    return dot(c, vec3(0.2126, 0.7152, 0.0722));
}

float max_component(vec3 c) {
    return max(c.x, max(c.y, c.z));
}

#endif
