// The running mean's update, shared by post/accumulate.comp and post/accumulate_aov.comp so the
// beauty is folded with one arithmetic whether or not AOVs ride along.
#ifndef VKRT_ACCUMULATE_GLSL
#define VKRT_ACCUMULATE_GLSL

// `mean` of `count` earlier values, plus `sum` of `added` new ones: the mean of all of them.
vec3 fold_mean(vec3 mean, vec3 sum, float added, float count) {
    return mean + (sum - added * mean) / count;
}

float fold_mean(float mean, float sum, float added, float count) {
    return mean + (sum - added * mean) / count;
}

#endif
