#version 460
// Set 0's one layout. Every pipeline that uses the scene gets this set-0 layout imposed
// (render/scene_gpu/layout.rs), whatever subset of it the pipeline's own shaders use, so one set
// written at upload is bound by every technique. Reflection keeps only what a shader uses, so
// this shader uses every binding of lib/scene.glsl once; it is never dispatched.
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_ray_query : require

#include "scene.glsl"

layout(local_size_x = 1, local_size_y = 1, local_size_z = 1) in;

layout(set = SET_PASS, binding = 0, std430) writeonly buffer Sink { vec4 sink; };

void main() {
    rayQueryEXT q;
    rayQueryInitializeEXT(q, tlas, gl_RayFlagsNoneEXT, 0xFF, vec3(0.0), 0.0, vec3(0.0, 0.0, 1.0), 1.0);
    rayQueryProceedEXT(q);
    vec4 x = vec4(float(frame.light_count), 0.0, 0.0, 0.0);
    x += vertices[0].position_u;
    x.x += float(indices[0]) + float(geometries[0].material);
    x += materials[0].base_color;
    x += lights[0].p0_area;
    x += textureLod(environment_map, vec2(0.5), 0.0);
    x.y += env_texels[0].prob;
    x += light_nodes[0].centre_phi;
    x += textureLod(textures[nonuniformEXT(int(x.w))], vec2(0.5), 0.0);
    x.z += float(rayQueryGetIntersectionTypeEXT(q, true));
    sink = x;
}
