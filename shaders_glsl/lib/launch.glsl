// The pixel an invocation of the path tracer's 8x8 compute workgroups takes. Lavapipe runs
// invocations in lock-step groups of 8 (its subgroup size) in gl_LocalInvocationIndex order,
// which in row-major order would make each group a row of 8 pixels; here each is a 4x2 block,
// whose rays stay closer together through the scene. It is worth a few percent: the path
// tracer's ray rate rose 1.03x on the Cornell box and 1.06x on DamagedHelmet, the bare replay's
// (which takes its pixels the same way) 1.0-1.07x (`vkrt bench --raw-rays`, binaries alternating,
// 2 rounds, against run-to-run noise of about 5%). A GPU's 32-wide warp takes an 8x4 block
// either way.
#ifndef VKRT_LAUNCH_GLSL
#define VKRT_LAUNCH_GLSL

uvec2 launch_pixel() {
    uint l = gl_LocalInvocationIndex;
    uint group = l >> 3u;
    uint lane = l & 7u;
    uvec2 local = uvec2((group & 1u) * 4u + (lane & 3u), (group >> 1u) * 2u + (lane >> 2u));
    return gl_WorkGroupID.xy * 8u + local;
}

#endif
