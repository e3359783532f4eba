// glTF metallic-roughness materials at a surface point: factors times textures, normal mapping,
// and alpha coverage (the same function serves closest hits and candidate/any-hit tests).
#ifndef VKRT_MATERIAL_GLSL
#define VKRT_MATERIAL_GLSL

#include "bsdf.glsl"
#include "features.glsl"
#include "rng.glsl"
#include "surface.glsl"

#include "texture_slots.glsl"

// Coverage of a point of a primitive, for alpha MASK and BLEND (BLEND as stochastic coverage
// against `threshold`, a uniform number the caller draws; MASK uses the material's cutoff).
bool alpha_covers(uint row, uint primitive, vec2 bary, float threshold) {
    GeometryData geo = geometries[row];
    MaterialData m = materials[geo.material];
    // (Not `!FEATURE_ALPHA || ...`: a spec-constant-only expression becomes OpSpecConstantOp,
    // which the reflection's spirq cannot evaluate.)
    if (!(FEATURE_ALPHA && m.flags.x != ALPHA_OPAQUE)) {
        return true;
    }
    float alpha = m.base_color.a;
    uint base = geo.first_index + 3u * primitive;
    Vertex v0 = vertices[indices[base + 0u] + geo.vertex_offset];
    Vertex v1 = vertices[indices[base + 1u] + geo.vertex_offset];
    Vertex v2 = vertices[indices[base + 2u] + geo.vertex_offset];
    vec3 w = vec3(1.0 - bary.x - bary.y, bary.x, bary.y);
    // COLOR_0's alpha multiplies the base colour's, as its RGB does.
    alpha *= interpolate_color(v0, v1, v2, bary).a;
    if (has_texture(m.base_color_tex)) {
        vec2 uv0 = w.x * vec2(v0.position_u.w, v0.normal_v.w) + w.y * vec2(v1.position_u.w, v1.normal_v.w) +
                   w.z * vec2(v2.position_u.w, v2.normal_v.w);
        vec2 uv1 = w.x * v0.uv1.xy + w.y * v1.uv1.xy + w.z * v2.uv1.xy;
        // Level 0: coverage decided by the finest texels, identically for every kind of ray.
        uint index = floatBitsToUint(m.base_color_tex.offset_index.z);
        alpha *= textureLod(textures[nonuniformEXT(index)], slot_uv(m.base_color_tex, uv0, uv1), 0.0).a;
    }
    if (m.flags.x == ALPHA_MASK) {
        return alpha >= m.specular_color_alpha_cutoff.w;
    }
    return alpha > threshold;
}

// A hash of a candidate hit for stochastic (BLEND) coverage: fixed for a given ray and point, so
// that any-hit and ray-query traversal agree, independent between rays.
float coverage_hash(vec3 origin, vec3 direction, uint row, uint primitive) {
    uvec3 o = floatBitsToUint(origin);
    uvec3 d = floatBitsToUint(direction);
    uint h = o.x * 0x8da6b343u ^ o.y * 0xd8163841u ^ o.z * 0xcb1ab31fu;
    h ^= d.x * 0x165667b1u ^ d.y * 0x27d4eb2fu ^ d.z * 0x9e3779b1u;
    // Every surface along the ray needs its own threshold, or stacked layers (instances of one
    // mesh) would pass together: transmittance 1 - max(alpha) instead of the product.
    h = pcg_hash(h ^ pcg_hash(row ^ pcg_hash(primitive)));
    h ^= h >> 16;
    h *= 0x7feb352du;
    h ^= h >> 15;
    h *= 0x846ca68bu;
    h ^= h >> 16;
    return float(h >> 8) * (1.0 / 16777216.0);
}

struct ShadingPoint {
    BsdfMaterial bsdf;
    vec3 emission;     // radiance leaving the front face
    vec3 normal;       // shading normal after normal mapping, on the incoming ray's side
    vec3 coat_normal;  // the clearcoat's, after its own normal map (= the interpolated normal)
    vec3 anisotropy_direction; // world space, in the tangent plane; zero without anisotropy
};

// The front face's tangent frame at s (tangent space belongs to the front face): its normal nf,
// the tangent made orthogonal to it, and the bitangent with the tangent's sign. Needs a tangent.
void tangent_frame(Surface s, out vec3 nf, out vec3 t, out vec3 b) {
    nf = s.front_face ? s.shading_normal : -s.shading_normal;
    t = normalize(s.tangent.xyz - nf * dot(nf, s.tangent.xyz));
    b = cross(nf, t) * s.tangent.w;
}

// The interpolated normal perturbed by a tangent-space normal map (`slot`, `scale` as glTF's
// normalTexture.scale), on the incoming ray's side.
vec3 mapped_normal(Surface s, TextureSlot slot, float scale, vec2 uv_lod) {
    vec3 n = s.shading_normal;
    if (FEATURE_NORMAL_MAPS && has_texture(slot) && dot(s.tangent.xyz, s.tangent.xyz) > 0.0) {
        // Perturb in the front face's tangent space, then turn to the ray's side.
        vec3 nf, t, b;
        tangent_frame(s, nf, t, b);
        vec3 tn = sample_slot(slot, s.uv0, s.uv1, uv_lod).xyz * 2.0 - 1.0;
        tn.xy *= scale;
        vec3 mapped = t * tn.x + b * tn.y + nf * tn.z;
        if (dot(mapped, mapped) > 1e-12) {
            mapped = normalize(mapped);
            n = s.front_face ? mapped : -mapped;
        }
    }
    return n;
}

// `cone_width`: the ray cone's width at the hit; the level of detail follows it (ray cones,
// Akenine-Moller et al., Ray Tracing Gems ch. 20).
ShadingPoint shade(Surface s, vec3 ray_dir, float cone_width) {
    MaterialData m = materials[s.material];
    float cos_hit = max(abs(dot(ray_dir, s.geometric_normal)), 1e-4);
    vec2 uv_lod = s.uv_density + log2(max(cone_width, 1e-12) / cos_hit);

    ShadingPoint sp;
    vec4 base = m.base_color * s.color;
    if (has_texture(m.base_color_tex)) {
        base *= sample_slot(m.base_color_tex, s.uv0, s.uv1, uv_lod);
    }
    float metallic = m.metallic_roughness_specular_ior.x;
    float roughness = m.metallic_roughness_specular_ior.y;
    if (has_texture(m.metallic_roughness_tex)) {
        vec4 mr = sample_slot(m.metallic_roughness_tex, s.uv0, s.uv1, uv_lod);
        roughness *= mr.g;
        metallic *= mr.b;
    }
    float specular = m.metallic_roughness_specular_ior.z;
    if (has_texture(m.specular_tex)) {
        specular *= sample_slot(m.specular_tex, s.uv0, s.uv1, uv_lod).a;
    }
    vec3 specular_color = m.specular_color_alpha_cutoff.rgb;
    if (has_texture(m.specular_color_tex)) {
        specular_color *= sample_slot(m.specular_color_tex, s.uv0, s.uv1, uv_lod).rgb;
    }
    sp.emission = m.emission_normal_scale.rgb;
    if (has_texture(m.emissive_tex) && any(greaterThan(sp.emission, vec3(0.0)))) {
        // Level 0, as next-event estimation sees it, so both strategies estimate one integrand.
        uint index = floatBitsToUint(m.emissive_tex.offset_index.z);
        sp.emission *= textureLod(textures[nonuniformEXT(index)], slot_uv(m.emissive_tex, s.uv0, s.uv1), 0.0).rgb;
    }

    sp.normal = mapped_normal(s, m.normal_tex, m.emission_normal_scale.w, uv_lod);
    sp.bsdf.base_color = base.rgb;
    sp.bsdf.metallic = clamp(metallic, 0.0, 1.0);
    sp.bsdf.roughness = clamp(roughness, 0.0, 1.0);
    sp.bsdf.specular = clamp(specular, 0.0, 1.0);
    sp.bsdf.specular_color = specular_color;
    sp.bsdf.ior = m.metallic_roughness_specular_ior.w;
    float transmission = FEATURE_TRANSMISSION ? m.transmission_sigma_a.x : 0.0;
    if (transmission > 0.0 && has_texture(m.transmission_tex)) {
        transmission *= sample_slot(m.transmission_tex, s.uv0, s.uv1, uv_lod).r;
    }
    sp.bsdf.transmission = clamp(transmission, 0.0, 1.0);
    sp.bsdf.thin_walled = !(FEATURE_VOLUMES && m.flags.y != 0u); // media.glsl's material_has_volume
    // Entering from air on the front face, leaving into air from behind; the integrator's
    // medium stack (media.glsl) replaces this with the media actually on either side.
    sp.bsdf.eta = sp.bsdf.thin_walled || s.front_face ? sp.bsdf.ior : 1.0 / sp.bsdf.ior;
    float coat = FEATURE_CLEARCOAT ? m.clearcoat.x : 0.0;
    float coat_roughness = m.clearcoat.y;
    sp.coat_normal = s.shading_normal;
    if (coat > 0.0) {
        if (has_texture(m.clearcoat_tex)) {
            coat *= sample_slot(m.clearcoat_tex, s.uv0, s.uv1, uv_lod).r;
        }
        if (has_texture(m.clearcoat_roughness_tex)) {
            coat_roughness *= sample_slot(m.clearcoat_roughness_tex, s.uv0, s.uv1, uv_lod).g;
        }
        sp.coat_normal = mapped_normal(s, m.clearcoat_normal_tex, m.clearcoat.z, uv_lod);
    }
    sp.bsdf.clearcoat = clamp(coat, 0.0, 1.0);
    sp.bsdf.clearcoat_roughness = clamp(coat_roughness, 0.0, 1.0);
    sp.bsdf.coat_normal = vec3(0.0, 0.0, 1.0); // the integrator's shading frame puts it in

    vec3 sheen_color = FEATURE_SHEEN ? m.sheen.rgb : vec3(0.0);
    float sheen_roughness = m.sheen.w;
    if (any(greaterThan(sheen_color, vec3(0.0)))) {
        if (has_texture(m.sheen_color_tex)) {
            sheen_color *= sample_slot(m.sheen_color_tex, s.uv0, s.uv1, uv_lod).rgb;
        }
        if (has_texture(m.sheen_roughness_tex)) {
            sheen_roughness *= sample_slot(m.sheen_roughness_tex, s.uv0, s.uv1, uv_lod).a;
        }
    }
    sp.bsdf.sheen_color = clamp(sheen_color, vec3(0.0), vec3(1.0));
    sp.bsdf.sheen_roughness = clamp(sheen_roughness, 0.0, 1.0);

    // KHR_materials_iridescence: the factor x texture red; the thickness between the minimum and
    // the maximum by the thickness texture's green, the maximum without one.
    float iridescence = FEATURE_IRIDESCENCE ? m.iridescence.x : 0.0;
    float film_thickness = m.iridescence.w;
    if (iridescence > 0.0) {
        if (has_texture(m.iridescence_tex)) {
            iridescence *= sample_slot(m.iridescence_tex, s.uv0, s.uv1, uv_lod).r;
        }
        if (has_texture(m.iridescence_thickness_tex)) {
            float g = sample_slot(m.iridescence_thickness_tex, s.uv0, s.uv1, uv_lod).g;
            film_thickness = mix(m.iridescence.z, m.iridescence.w, g);
        }
    }
    // No film at all where it is 0 nm thick (the formula would keep a residue of about 1%), as
    // the extension's sample renderer does.
    sp.bsdf.iridescence = film_thickness > 0.0 ? clamp(iridescence, 0.0, 1.0) : 0.0;
    sp.bsdf.iridescence_ior = m.iridescence.y;
    sp.bsdf.iridescence_thickness = max(film_thickness, 0.0);

    // KHR_materials_diffuse_transmission: the factor x texture alpha, the colour x texture rgb.
    float diffuse_transmission = FEATURE_DIFFUSE_TRANSMISSION ? m.diffuse_transmission.w : 0.0;
    vec3 dt_color = m.diffuse_transmission.rgb;
    if (diffuse_transmission > 0.0) {
        if (has_texture(m.diffuse_transmission_tex)) {
            diffuse_transmission *= sample_slot(m.diffuse_transmission_tex, s.uv0, s.uv1, uv_lod).a;
        }
        if (has_texture(m.diffuse_transmission_color_tex)) {
            dt_color *= sample_slot(m.diffuse_transmission_color_tex, s.uv0, s.uv1, uv_lod).rgb;
        }
    }
    sp.bsdf.diffuse_transmission = clamp(diffuse_transmission, 0.0, 1.0);
    sp.bsdf.diffuse_transmission_color = clamp(dt_color, vec3(0.0), vec3(1.0));

    // KHR_materials_anisotropy: a direction in tangent space (texture rg, else +x) turned by the
    // rotation, taken to world space by the front face's tangent frame. Without a tangent frame
    // (no tangents and no UVs to derive them) there is no direction: the lobe stays isotropic.
    float anisotropy = FEATURE_ANISOTROPY ? m.anisotropy.x : 0.0;
    sp.anisotropy_direction = vec3(0.0);
    if (anisotropy > 0.0 && dot(s.tangent.xyz, s.tangent.xyz) > 0.0) {
        vec2 d = vec2(1.0, 0.0);
        if (has_texture(m.anisotropy_tex)) {
            vec3 t = sample_slot(m.anisotropy_tex, s.uv0, s.uv1, uv_lod).rgb;
            d = t.rg * 2.0 - 1.0;
            anisotropy *= t.b;
        }
        vec2 cs = m.anisotropy.yz;
#ifdef VKRT_PLANTED_ANISO_CLOCKWISE
        cs.y = -cs.y; // tests/anisotropy_mitsuba.rs: the rotation read the other way
#endif
        d = vec2(cs.x * d.x - cs.y * d.y, cs.y * d.x + cs.x * d.y);
        vec3 nf, t, b;
        tangent_frame(s, nf, t, b);
        sp.anisotropy_direction = t * d.x + b * d.y;
    } else {
        anisotropy = 0.0;
    }
    sp.bsdf.anisotropy = clamp(anisotropy, 0.0, 1.0);
    return sp;
}

// Emission of a triangle light at barycentrics b of (p0, p1, p2) as the light table stores them;
// info.w = 1 marks a mirrored instance, whose p1 and p2 were swapped to keep the emitting side.
vec3 light_emission(LightData l, vec3 b) {
    if (l.info.w != 0u) {
        b = b.xzy;
    }
    uint row = l.info.y;
    GeometryData geo = geometries[row];
    MaterialData m = materials[geo.material];
    vec3 e = l.emission_alias.rgb;
    if (has_texture(m.emissive_tex)) {
        uint base = geo.first_index + 3u * l.info.z;
        Vertex v0 = vertices[indices[base + 0u] + geo.vertex_offset];
        Vertex v1 = vertices[indices[base + 1u] + geo.vertex_offset];
        Vertex v2 = vertices[indices[base + 2u] + geo.vertex_offset];
        vec2 uv0 = b.x * vec2(v0.position_u.w, v0.normal_v.w) + b.y * vec2(v1.position_u.w, v1.normal_v.w) +
                   b.z * vec2(v2.position_u.w, v2.normal_v.w);
        vec2 uv1 = b.x * v0.uv1.xy + b.y * v1.uv1.xy + b.z * v2.uv1.xy;
        uint index = floatBitsToUint(m.emissive_tex.offset_index.z);
        e *= textureLod(textures[nonuniformEXT(index)], slot_uv(m.emissive_tex, uv0, uv1), 0.0).rgb;
    }
    return e;
}

#endif
