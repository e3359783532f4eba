#version 460
// G-buffer: world normal (RGBA16F, facing the camera; the geometric normal where the mesh has no
// normals), velocity (RG16_SNORM: previous minus current position in UV units, unjittered) and
// albedo (RGBA8: the material's base colour, factor times texture, for the viewer's debug view).
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_nonuniform_qualifier : require
// scene.glsl declares the TLAS; its type needs a ray-tracing capability even where unused.
#extension GL_EXT_ray_query : require

#include "ao_view.glsl"
// Materials and textures come from the scene set (set 0), as for every technique.
#include "scene.glsl"

layout(push_constant) uniform DrawConstants {
    mat4 world_from_object;
    uint material;
    uint draw_pad0;
    uint draw_pad1;
    uint draw_pad2;
} draw;


#include "texture_slots.glsl"

layout(location = 0) in vec3 world_normal;
layout(location = 1) in vec3 world_position;
layout(location = 2) in vec4 uvs;

layout(location = 0) out vec4 out_normal;
layout(location = 1) out vec2 out_velocity;
layout(location = 2) out vec4 out_albedo;

vec2 uv_of(mat4 world_from_camera, vec3 world) {
    vec4 c = ao_clip(inverse(world_from_camera), world, vec2(0.5));
    return c.xy / c.w * 0.5 + 0.5;
}

void main() {
    vec3 geometric = cross(dFdx(world_position), dFdy(world_position));
    vec3 n = dot(world_normal, world_normal) > 0.0 ? world_normal : geometric;
    n = normalize(n);
    vec3 to_camera = camera.world_from_camera[3].xyz - world_position;
    if (dot(n, to_camera) < 0.0) {
        n = -n;
    }
    out_normal = vec4(n, 1.0);
    out_velocity = uv_of(ao_view.prev_world_from_camera, world_position) -
                   uv_of(camera.world_from_camera, world_position);
    MaterialData m = materials[draw.material];
    vec4 albedo = m.base_color;
    if (has_texture(m.base_color_tex)) {
        // The rasterizer's own derivatives pick the level of detail.
        uint index = floatBitsToUint(m.base_color_tex.offset_index.z);
        albedo *= texture(textures[nonuniformEXT(index)], slot_uv(m.base_color_tex, uvs.xy, uvs.zw));
    }
    out_albedo = vec4(albedo.rgb, 1.0);
}
