// Auxiliary outputs of one path (the AOVs `vkrt render --aov` writes, and what a denoiser is
// guided by), filled by hooks the integrator calls when VKRT_AOV is defined (pathtrace/trace_aov.*);
// without it the hooks are empty and the integrator is the one the goldens were made with.
//
// - Albedo and normal belong to the first vertex that is not a near-perfect mirror, following the
//   mirror chain in front of it, as Open Image Denoise asks: what a mirror shows is what the
//   denoiser must keep sharp. Albedo is the vertex's directional reflectance as the BSDF estimates
//   it for wo (diffuse lobe plus the specular bound of bsdf_lobes), times the mirrors' Fresnel
//   reflectance on the way. A path that escapes while still looking takes the environment,
//   clamped to 1; one that ends at a mirror keeps the mirror's own reflectance and normal.
// - Depth (distance along the camera's view axis) and world position belong to the camera ray's
//   hit, and count only samples whose camera ray hit something; so does the luminance that hit
//   emits (SVGF keeps what a light shows out of its filter).
#ifndef VKRT_PATH_AOV_GLSL
#define VKRT_PATH_AOV_GLSL

#include "bsdf.glsl"
#include "camera.glsl"
#include "colour.glsl"

#ifdef VKRT_AOV

// A vertex is a mirror for the AOVs when its specular lobe is this sharp (roughness 0.1) and takes
// every sample: its image is a reflection, not a surface.
const float AOV_MIRROR_ALPHA = 1.0e-2;
const float AOV_MIRROR_P_SPEC = 0.999;

struct PathAov {
    vec3 albedo;
    vec3 normal;
    vec3 weight;   // the mirrors' reflectance so far
    bool open;     // still looking for the first vertex that is not a mirror
    bool hit;      // the camera ray hit something
    float emitted; // ... the luminance it emits towards the camera
    float depth;
    vec3 position;
};

PathAov path_aov;

void aov_begin() {
    path_aov.albedo = vec3(0.0);
    path_aov.normal = vec3(0.0);
    path_aov.weight = vec3(1.0);
    path_aov.open = true;
    path_aov.hit = false;
    path_aov.emitted = 0.0;
    path_aov.depth = 0.0;
    path_aov.position = vec3(0.0);
}

void aov_miss(vec3 le) {
    if (path_aov.open) {
        path_aov.albedo = path_aov.weight * min(le, vec3(1.0));
        path_aov.open = false;
    }
}

// `n`: the world shading normal used for shading (facing the ray); `wo`, `lobes`: as the BSDF saw them.
void aov_vertex(uint depth, float t, vec3 position, vec3 direction, vec3 n, BsdfMaterial m, BsdfLobes lobes, vec3 wo) {
    if (depth == 0u) {
        path_aov.hit = true;
        path_aov.depth = t * dot(direction, normalize(-camera.world_from_camera[2].xyz));
        path_aov.position = position;
    }
    if (!path_aov.open) {
        return;
    }
    // Smooth glass is a mirror here too: what it shows, through it or in it, is what to keep.
    bool mirror = max(lobes.spec_alpha.x, lobes.spec_alpha.y) <= AOV_MIRROR_ALPHA && lobes.p_spec + lobes.p_glass >= AOV_MIRROR_P_SPEC;
#ifdef VKRT_PLANTED_AOV_NO_MIRROR_CHAIN
    mirror = false;
#endif
    path_aov.normal = n;
    vec3 e_glass = lobes.glass_albedo;
    if (mirror) {
        // A smooth mirror's reflectance is Fresnel at its normal; kept in case the path ends here.
        path_aov.weight *= specular_fresnel(lobes, wo.z) + e_glass;
        path_aov.albedo = path_aov.weight;
        return;
    }
    // The specular lobe's and the coat's reflectance by the bounds they are layered with (the
    // film's where there is one); diffuse transmission counts with the diffuse, as glass does.
    path_aov.albedo = path_aov.weight * (lobes.diffuse + lobes.diffuse_t + lobes.spec_albedo + e_glass +
                                         vec3(lobes.coat_albedo) + lobes.sheen_albedo);
    path_aov.open = false;
}

void aov_emission(uint depth, vec3 le) {
    if (depth == 0u) {
        path_aov.emitted = luminance(le);
    }
}

// The vertex at `depth` has something to give the AOVs: the camera ray's hit, or the first
// vertex that is not a mirror.
#define AOV_WANTS_VERTEX(depth) ((depth) == 0u || path_aov.open)
#define AOV_BEGIN() aov_begin()
#define AOV_MISS(le) aov_miss(le)
#define AOV_EMISSION(depth, le) aov_emission(depth, le)
#define AOV_VERTEX(depth, t, p, d, n, m, lobes, wo) aov_vertex(depth, t, p, d, n, m, lobes, wo)

#else

#define AOV_WANTS_VERTEX(depth) false
#define AOV_BEGIN()
#define AOV_MISS(le)
#define AOV_EMISSION(depth, le)
#define AOV_VERTEX(depth, t, p, d, n, m, lobes, wo)

#endif

#endif
