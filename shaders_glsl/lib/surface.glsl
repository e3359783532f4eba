// What the integrator needs to know about a ray hit, however it was traced (ray query or pipeline).
#ifndef VKRT_SURFACE_GLSL
#define VKRT_SURFACE_GLSL

#include "scene.glsl"

struct Hit {
    bool valid;
    float t;
    uint instance;  // instance custom index: the row of the instance's first primitive
    uint geometry;  // geometry index within the BLAS: which primitive
    uint primitive; // triangle index within the primitive
    vec2 bary;      // barycentrics of vertices 1 and 2
    mat4x3 object_to_world;
    mat4x3 world_to_object;
};

struct Surface {
    vec3 position;
    vec3 geometric_normal; // facing the incoming ray
    vec3 shading_normal;   // interpolated vertex normal, facing the incoming ray's side
    vec4 tangent;          // world-space tangent (xyz) and bitangent sign (w); zero if none
    bool front_face;       // the ray hit the counter-clockwise side
    uint row;              // GeometryData row
    uint material;
    uint light_index;      // NO_LIGHT unless the triangle is an emitter
    float area;            // world-space triangle area
    vec2 uv0;
    vec2 uv1;
    vec4 color;            // COLOR_0, interpolated (white without one)
    // Ray-cone texture LOD without the texture's own size: 0.5 log2(uv area / world area), for
    // UV sets 0 and 1.
    vec2 uv_density;
};

// The world-space tangent from dp/duv, for primitives without vertex tangents. glTF normal maps
// put +Y up in the image, which is -dp/dv (v grows downwards): w makes cross(n, t) w point there.
vec4 uv_tangent(vec3 p0, vec3 p1, vec3 p2, vec2 t0, vec2 t1, vec2 t2, vec3 n) {
    vec3 e1 = p1 - p0;
    vec3 e2 = p2 - p0;
    vec2 d1 = t1 - t0;
    vec2 d2 = t2 - t0;
    float det = d1.x * d2.y - d1.y * d2.x;
    if (abs(det) < 1e-20) {
        return vec4(0.0);
    }
    vec3 t = (e1 * d2.y - e2 * d1.y) / det;
    vec3 b = (e2 * d1.x - e1 * d2.x) / det;
    float sign = dot(cross(n, t), -b) < 0.0 ? -1.0 : 1.0;
    return vec4(t, sign);
}

Surface surface_from_hit(Hit hit, vec3 ray_dir) {
    uint row = hit.instance + hit.geometry;
    GeometryData geo = geometries[row];
    uint base = geo.first_index + 3u * hit.primitive;
    uint i0 = indices[base + 0u] + geo.vertex_offset;
    uint i1 = indices[base + 1u] + geo.vertex_offset;
    uint i2 = indices[base + 2u] + geo.vertex_offset;
    Vertex v0 = vertices[i0];
    Vertex v1 = vertices[i1];
    Vertex v2 = vertices[i2];
    vec3 p0 = hit.object_to_world * vec4(v0.position_u.xyz, 1.0);
    vec3 p1 = hit.object_to_world * vec4(v1.position_u.xyz, 1.0);
    vec3 p2 = hit.object_to_world * vec4(v2.position_u.xyz, 1.0);
    vec3 w = vec3(1.0 - hit.bary.x - hit.bary.y, hit.bary.x, hit.bary.y);

    Surface s;
    s.row = row;
    s.position = w.x * p0 + w.y * p1 + w.z * p2;
    vec3 c = cross(p1 - p0, p2 - p0);
    s.area = 0.5 * length(c);
    vec3 ng = normalize(c);
    // A mirroring transform reverses the winding; glTF keeps the object-space front face.
    // (VKRT_PLANTED_IGNORE_MIRROR: tests/mirrored_instances.rs shows that forgetting it is seen.)
    bool mirrored = determinant(mat3(hit.object_to_world)) < 0.0;
#ifdef VKRT_PLANTED_IGNORE_MIRROR
    mirrored = false;
#endif
    if (mirrored) {
        ng = -ng;
    }
    vec2 t0 = vec2(v0.position_u.w, v0.normal_v.w);
    vec2 t1 = vec2(v1.position_u.w, v1.normal_v.w);
    vec2 t2 = vec2(v2.position_u.w, v2.normal_v.w);
    s.uv0 = w.x * t0 + w.y * t1 + w.z * t2;
    s.uv1 = w.x * v0.uv1.xy + w.y * v1.uv1.xy + w.z * v2.uv1.xy;
    s.color = interpolate_color(v0, v1, v2, hit.bary);
    vec2 u0 = v0.uv1.xy, u1 = v1.uv1.xy, u2 = v2.uv1.xy;
    float uv_area0 = 0.5 * abs((t1.x - t0.x) * (t2.y - t0.y) - (t2.x - t0.x) * (t1.y - t0.y));
    float uv_area1 = 0.5 * abs((u1.x - u0.x) * (u2.y - u0.y) - (u2.x - u0.x) * (u1.y - u0.y));
    s.uv_density = 0.5 * log2(max(vec2(uv_area0, uv_area1), vec2(1e-30)) / max(s.area, 1e-30));

    // Front-face frame first (tangent space is defined there), flipped to the ray's side after.
    vec3 n_obj = w.x * v0.normal_v.xyz + w.y * v1.normal_v.xyz + w.z * v2.normal_v.xyz;
    vec3 ns = ng;
    if (dot(n_obj, n_obj) > 0.0) {
        // Normals transform with the inverse transpose of object-to-world.
        ns = normalize(n_obj * mat3(hit.world_to_object));
    }
    vec4 t_obj = w.x * v0.tangent + w.y * v1.tangent + w.z * v2.tangent;
    if (dot(t_obj.xyz, t_obj.xyz) > 0.0) {
        // Tangents lie in the surface: they transform with the matrix itself.
        s.tangent = vec4(mat3(hit.object_to_world) * t_obj.xyz, v0.tangent.w < 0.0 ? -1.0 : 1.0);
        // A mirroring transform turns the object-space bitangent cross(n, t) w around.
        if (mirrored) {
            s.tangent.w = -s.tangent.w;
        }
    } else {
        // Built from world-space positions: already right, mirrored or not.
        s.tangent = uv_tangent(p0, p1, p2, t0, t1, t2, ns);
    }

    s.front_face = dot(ng, ray_dir) < 0.0;
    if (!s.front_face) {
        ng = -ng;
    }
    if (dot(ns, ng) < 0.0) {
        ns = -ns;
    }
    s.geometric_normal = ng;
    s.shading_normal = ns;
    s.material = geo.material;
    s.light_index = geo.light_offset == NO_LIGHT ? NO_LIGHT : geo.light_offset + hit.primitive;
    return s;
}

#endif
