// What the integrator needs to know about a ray hit, however it was traced (ray query or pipeline).
#ifndef VKRT_SURFACE_GLSL
#define VKRT_SURFACE_GLSL

#include "scene.glsl"

struct Hit {
    bool valid;
    float t;
    uint instance;  // instance custom index: row of Instances
    uint primitive; // triangle index within the mesh
    vec2 bary;      // barycentrics of vertices 1 and 2
    mat4x3 object_to_world;
    mat4x3 world_to_object;
};

struct Surface {
    vec3 position;
    vec3 geometric_normal; // facing the incoming ray
    vec3 shading_normal;   // facing the incoming ray, same side as geometric_normal
    bool front_face;       // the ray hit the counter-clockwise side
    uint material;
    uint light_index;      // NO_LIGHT unless the triangle is an emitter
    float area;            // world-space triangle area
};

Surface surface_from_hit(Hit hit, vec3 ray_dir) {
    InstanceData inst = instances[hit.instance];
    uint base = inst.first_index + 3u * hit.primitive;
    uint i0 = indices[base + 0u] + inst.vertex_offset;
    uint i1 = indices[base + 1u] + inst.vertex_offset;
    uint i2 = indices[base + 2u] + inst.vertex_offset;
    Vertex v0 = vertices[i0];
    Vertex v1 = vertices[i1];
    Vertex v2 = vertices[i2];
    vec3 p0 = hit.object_to_world * vec4(v0.position_u.xyz, 1.0);
    vec3 p1 = hit.object_to_world * vec4(v1.position_u.xyz, 1.0);
    vec3 p2 = hit.object_to_world * vec4(v2.position_u.xyz, 1.0);
    vec3 w = vec3(1.0 - hit.bary.x - hit.bary.y, hit.bary.x, hit.bary.y);

    Surface s;
    s.position = w.x * p0 + w.y * p1 + w.z * p2;
    vec3 c = cross(p1 - p0, p2 - p0);
    s.area = 0.5 * length(c);
    vec3 ng = normalize(c);
    // A mirroring transform reverses the winding; glTF keeps the object-space front face.
    if (determinant(mat3(hit.object_to_world)) < 0.0) {
        ng = -ng;
    }
    s.front_face = dot(ng, ray_dir) < 0.0;
    if (!s.front_face) {
        ng = -ng;
    }
    vec3 n_obj = w.x * v0.normal_v.xyz + w.y * v1.normal_v.xyz + w.z * v2.normal_v.xyz;
    vec3 ns = ng;
    if (dot(n_obj, n_obj) > 0.0) {
        // Normals transform with the inverse transpose of object-to-world.
        ns = normalize(n_obj * mat3(hit.world_to_object));
        if (dot(ns, ng) < 0.0) {
            ns = -ns;
        }
    }
    s.geometric_normal = ng;
    s.shading_normal = ns;
    s.material = inst.material;
    s.light_index = inst.light_offset == NO_LIGHT ? NO_LIGHT : inst.light_offset + hit.primitive;
    return s;
}

#endif
