#version 460
// Adaptive sampling: folds a dispatch's samples into the two halves and decides which halves have
// converged (lib/adaptive_fold.glsl holds the rule and why it is unbiased).
#extension GL_GOOGLE_include_directive : require

#include "adaptive_fold.glsl"
