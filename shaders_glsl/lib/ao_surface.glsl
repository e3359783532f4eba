#ifndef VKRT_AO_SURFACE_GLSL
#define VKRT_AO_SURFACE_GLSL

// Same-surface tests for the spatial passes, from view depth and its screen derivatives: the
// depth a neighbour would have on the centre's tangent plane, predicted by the smaller one-sided
// difference along each axis (so a depth edge beside the centre does not tilt its plane).

float ao_one_sided(float z, float minus, float plus) {
    float a = minus > 0.0 ? z - minus : 1e30;
    float b = plus > 0.0 ? plus - z : 1e30;
    float d = abs(a) < abs(b) ? a : b;
    return d > 1e29 ? 0.0 : d;
}

// `geometry` holds the view depth in w (ao/prepare.comp, svgf/temporal.comp).
vec2 ao_depth_gradient(sampler2D geometry, ivec2 pixel, float z) {
    ivec2 hi = textureSize(geometry, 0) - 1;
    float l = texelFetch(geometry, clamp(pixel - ivec2(1, 0), ivec2(0), hi), 0).w;
    float r = texelFetch(geometry, clamp(pixel + ivec2(1, 0), ivec2(0), hi), 0).w;
    float u = texelFetch(geometry, clamp(pixel - ivec2(0, 1), ivec2(0), hi), 0).w;
    float d = texelFetch(geometry, clamp(pixel + ivec2(0, 1), ivec2(0), hi), 0).w;
    return vec2(ao_one_sided(z, l, r), ao_one_sided(z, u, d));
}

// How far (in units of the centre's view depth) a neighbour at `offset` is off the centre's
// plane.
float ao_plane_error(float z, vec2 gradient, vec2 offset, float zq) {
    return abs(zq - (z + dot(gradient, offset))) / z;
}

// max(cos, 0)^32 by squaring: the normal weight of the filters, without pow's exp and log.
float ao_normal_weight(vec3 n, vec3 nq) {
    float c = max(dot(n, nq), 0.0);
    c *= c;
    c *= c;
    c *= c;
    c *= c;
    return c * c;
}

// Whether a point seen last frame (`pq`, normal `nq`) is the surface now at `p` (normal `n`, view
// depth `z`), for temporal reuse: the same point give or take the sub-pixel jitter (inside 1.5
// pixel footprints; a crease, where the jitter lands on one face or the other, keeps its own
// history, as the box filter does) seen from the same side (normals face the camera, so a thin
// wall seen from its other side has them opposed), or a point on its plane (within 1% of the view
// depth) with a normal within ~25 degrees.
bool ao_same_surface(vec3 p, vec3 n, float z, vec3 pq, vec3 nq, float footprint) {
    if (distance(p, pq) <= 1.5 * footprint && dot(n, nq) > -0.5) {
        return true;
    }
    return abs(dot(p - pq, nq)) <= 0.01 * z && dot(n, nq) >= 0.9;
}

#endif
