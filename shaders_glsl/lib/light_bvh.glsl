// The light BVH over the local lights (src/scene/lights/bvh.rs builds it), after pbrt-v4's
// BVHLightSampler: a shading point descends it choosing each child in proportion to its
// importance, and a light's pmf is the product of the choices along its trail, so that
// light_bvh_pmf gives exactly what light_bvh_sample used. Both backends call these functions
// (lib/lights.glsl); tests/light_bvh.rs fits them against tests/support/light_bvh_f64.rs.
#ifndef VKRT_LIGHT_BVH_GLSL
#define VKRT_LIGHT_BVH_GLSL

#include "scene.glsl"

const uint LIGHT_LEAF = 0x80000000u;
// The largest float below 1: a remapped u must stay in [0, 1).
const float LIGHT_ONE_MINUS_EPSILON = 0.99999994;
// The deepest trail (src/scene/lights/bvh.rs's MAX_DEPTH): also a bound on the descent should
// the data be corrupt.
const uint LIGHT_MAX_DEPTH = 64u;

// cos(max(0, a - b)) and sin(max(0, a - b)) from the angles' sines and cosines.
float light_cos_sub_clamped(float sin_a, float cos_a, float sin_b, float cos_b) {
    return cos_a > cos_b ? 1.0 : cos_a * cos_b + sin_a * sin_b;
}

float light_sin_sub_clamped(float sin_a, float cos_a, float sin_b, float cos_b) {
    return cos_a > cos_b ? 0.0 : sin_a * cos_b - cos_a * sin_b;
}

// A node's importance at p (normal n) after pbrt-v4's LightBounds::Importance, bounded two ways
// as Cycles' light tree does: x with the squared distance to the nearest point of the node's box
// (what its nearest light could give), y with the squared distance to its farthest corner (what
// its farthest could). Each is the power over that squared distance, times the cosine of the
// smallest angle between the node's emission cone and the direction to p, widened by the cone
// of directions the box's bounding sphere subtends from p, times the same widened cosine at the
// receiver's normal (absolute: a transmissive surface sees both sides); zero where the cone
// cannot reach p.
vec2 light_importance(uint index, vec3 p, vec3 n) {
    // Without branches: lavapipe runs eight invocations in lock step, and a node of no power
    // (an empty tree's root) comes out 0 through phi. Fields are read one by one where they are
    // needed (lavapipe gathers each word of a struct copied from a buffer).
    vec4 centre_phi = light_nodes[index].centre_phi;
    float phi = centre_phi.w;
    vec3 d = p - centre_phi.xyz;
    vec3 half_extent = light_nodes[index].half_cos_o.xyz;
    float dist2 = dot(d, d);
    vec3 near = max(abs(d) - half_extent, vec3(0.0));
    vec3 far = abs(d) + half_extent;
    // The floor keeps p sitting on a light finite.
    vec2 d2 = max(vec2(dot(near, near), dot(far, far)), vec2(1.0e-12));
    float inv_dist = dist2 > 0.0 ? inversesqrt(dist2) : 0.0;
    vec3 wi = d * inv_dist;

    // The cone the box's bounding sphere (radius r) subtends from p: everything from inside it.
    // sin_b from the ratio rather than from cos_b: 1 - cos_b^2 cancels where the sphere is small.
    float r = uintBitsToFloat(light_nodes[index].child.z);
    bool outside = dist2 > r * r;
    float sin_b = outside ? r * inv_dist : 0.0;
    float cos_b = outside ? sqrt(max(1.0 - sin_b * sin_b, 0.0)) : -1.0;

#ifdef VKRT_PLANTED_IMPORTANCE_NO_CONE
    // Planted (tests/light_bvh.rs): the orientation ignored, as if every light shone everywhere.
    float cos_p = 1.0;
    bool reaches = true;
#else
    vec4 w_cos_e = light_nodes[index].w_cos_e;
    float cos_w = dot(w_cos_e.xyz, wi);
    float sin_w = sqrt(max(1.0 - cos_w * cos_w, 0.0));
    float cos_o = light_nodes[index].half_cos_o.w;
    float sin_o = uintBitsToFloat(light_nodes[index].child.y);
    float cos_x = light_cos_sub_clamped(sin_w, cos_w, sin_o, cos_o);
    float sin_x = light_sin_sub_clamped(sin_w, cos_w, sin_o, cos_o);
    float cos_p = light_cos_sub_clamped(sin_x, cos_x, sin_b, cos_b);
    bool reaches = cos_p > w_cos_e.w;
#endif
    float cos_i = abs(dot(wi, n));
    float sin_i = sqrt(max(1.0 - cos_i * cos_i, 0.0));
    float angular = phi * cos_p * light_cos_sub_clamped(sin_i, cos_i, sin_b, cos_b);
    return reaches ? max(vec2(angular) / d2, vec2(0.0)) : vec2(0.0);
}

// The probability of taking the first child of a node whose children have importance bounds
// ia, ib: the mean of the shares by either bound (one alone where the other's sum is 0).
float light_first_share(vec2 ia, vec2 ib) {
    vec2 sum = ia + ib;
    if (!(sum.y > 0.0)) {
        return ia.x / sum.x;
    }
    if (!(sum.x > 0.0) || isinf(sum.x)) {
        return ia.y / sum.y;
    }
    return 0.5 * (ia.x / sum.x + ia.y / sum.y);
}

// The probability of descending from node `parent` (whose children start at `child`) to its
// first child. Two touching lights of one cone (src/scene/lights/bvh.rs's LightNode::by_power)
// go by power alone. So do children of which neither can reach p although their parent seemed
// to (its bounds are looser): neither can light p, and so the pmfs of all lights sum to 1.
float light_children_share(uint parent, uint child, vec3 p, vec3 n) {
    float phi_a = light_nodes[child].centre_phi.w;
    float phi_b = light_nodes[child + 1u].centre_phi.w;
    if (light_nodes[parent].child.w != 0u) {
        return phi_a / (phi_a + phi_b);
    }
    vec2 ia = light_importance(child, p, n);
    vec2 ib = light_importance(child + 1u, p, n);
    if (!(ia.x + ib.x > 0.0)) {
        return phi_a / (phi_a + phi_b);
    }
    return light_first_share(ia, ib);
}

// Picks a local light for point p (normal n) with u in [0, 1). False only for a tree of one
// light (or none) that cannot reach p; a deeper tree always picks one (see
// light_children_share), and a light that cannot reach p then gives NEE nothing to trace.
bool light_bvh_sample(vec3 p, vec3 n, float u, out uint light, out float pmf) {
    light = 0u;
    pmf = 0.0;
    uint child = light_nodes[0].child.x;
    if ((child & LIGHT_LEAF) != 0u) {
        // One light (or none): the root itself, if it can reach p.
        if (!(light_importance(0u, p, n).x > 0.0)) {
            return false;
        }
        light = child & ~LIGHT_LEAF;
        pmf = 1.0;
        return true;
    }
    float prob = 1.0;
    uint node = 0u;
    for (uint depth = 0u; depth < LIGHT_MAX_DEPTH && (child & LIGHT_LEAF) == 0u; ++depth) {
        float pa = light_children_share(node, child, p, n);
        node = child;
        if (u < pa) {
            u = min(u / pa, LIGHT_ONE_MINUS_EPSILON);
            prob *= pa;
        } else {
            u = min((u - pa) / (1.0 - pa), LIGHT_ONE_MINUS_EPSILON);
            prob *= 1.0 - pa;
            node += 1u;
        }
        child = light_nodes[node].child.x;
    }
    if ((child & LIGHT_LEAF) == 0u) {
        return false;
    }
    light = child & ~LIGHT_LEAF;
    pmf = prob;
    return true;
}

// The probability that light_bvh_sample picks local light `light` at p (normal n), along the
// light's trail: the same importances, in the same order, as the descent that found it.
float light_bvh_pmf(vec3 p, vec3 n, uint light) {
    uvec2 trail = lights[light].tree.xy;
    uint child = light_nodes[0].child.x;
    if ((child & LIGHT_LEAF) != 0u) {
        return child == (LIGHT_LEAF | light) && light_importance(0u, p, n).x > 0.0 ? 1.0 : 0.0;
    }
    float prob = 1.0;
    uint node = 0u;
    for (uint depth = 0u; depth < LIGHT_MAX_DEPTH && (child & LIGHT_LEAF) == 0u; ++depth) {
        float pa = light_children_share(node, child, p, n);
        uint word = depth < 32u ? trail.x : trail.y;
        bool second = ((word >> (depth & 31u)) & 1u) != 0u;
#ifdef VKRT_PLANTED_LEAF_NO_PARENT
        // Planted (tests/light_bvh.rs): the last choice alone, without its parents' share.
        prob = second ? 1.0 - pa : pa;
#else
        prob *= second ? 1.0 - pa : pa;
#endif
        node = child + (second ? 1u : 0u);
        child = light_nodes[node].child.x;
    }
    return child == (LIGHT_LEAF | light) ? prob : 0.0;
}

#endif
