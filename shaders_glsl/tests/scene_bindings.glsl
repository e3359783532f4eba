// For the sampling tests that bind the scene's own set 0 (env_sampling_body.glsl,
// light_bvh_body.glsl). The binding convention numbers set 0 without gaps, and the optimizer
// drops what is unused: a test calls this behind a flag it never sets, so that its shader keeps
// the scene layout up to the light nodes (binding 9) and binds the scene's own set.
#ifndef VKRT_TESTS_SCENE_BINDINGS_GLSL
#define VKRT_TESTS_SCENE_BINDINGS_GLSL

#include "scene.glsl"

vec4 touch_scene_bindings() {
    rayQueryEXT rq;
    rayQueryInitializeEXT(rq, tlas, gl_RayFlagsNoneEXT, 0xFF, vec3(0.0), 0.0, vec3(0.0, 1.0, 0.0), 1.0);
    rayQueryProceedEXT(rq);
    return vertices[0].position_u + vec4(float(indices[0]), float(geometries[0].material),
                                         rayQueryGetIntersectionTEXT(rq, false), 0.0) +
           materials[0].base_color + lights[0].p0_area + texelFetch(environment_map, ivec2(0), 0) +
           vec4(env_texels[0].prob) + light_nodes[0].centre_phi;
}

#endif
