// The scene's GPU structs (render/gpu_types.rs mirrors them), apart from set 0's bindings so
// stages that cannot declare an acceleration structure (the G-buffer's fragment shader) can use
// them.
#ifndef VKRT_SCENE_TYPES_GLSL
#define VKRT_SCENE_TYPES_GLSL

const uint NO_LIGHT = 0xFFFFFFFFu;
const uint NO_TEXTURE = 0xFFFFFFFFu;

struct Vertex {
    vec4 position_u; // object-space position, texture set 0 u
    vec4 normal_v;   // object-space normal (zero: flat shading), texture set 0 v
    vec4 tangent;    // object-space tangent, w = bitangent sign (zero: none)
    vec4 uv1;        // texture set 1 in xy; COLOR_0 in zw (packUnorm2x16 of rg and ba, uint bits)
};

// A vertex's COLOR_0 (white when the primitive has none).
vec4 vertex_color(Vertex v) {
    return vec4(unpackUnorm2x16(floatBitsToUint(v.uv1.z)), unpackUnorm2x16(floatBitsToUint(v.uv1.w)));
}

// COLOR_0 at barycentrics (b1, b2), as c0 + b1 (c1 - c0) + b2 (c2 - c0): a constant colour (white,
// without COLOR_0) comes out exactly, where the weighted sum would round.
vec4 interpolate_color(Vertex v0, Vertex v1, Vertex v2, vec2 bary) {
    vec4 c0 = vertex_color(v0);
    return c0 + bary.x * (vertex_color(v1) - c0) + bary.y * (vertex_color(v2) - c0);
}

// One row per (instance, primitive): the TLAS instance custom index is the row of the instance's
// first primitive, and the BLAS geometry index selects the primitive.
struct GeometryData {
    uint first_index;   // into Indices, of the primitive's first triangle
    uint vertex_offset; // added to every index of the primitive
    uint material;
    uint light_offset;  // light index of the row's triangle 0, or NO_LIGHT
};

// A material's texture: KHR_texture_transform's matrix, the bindless index and the UV set.
struct TextureSlot {
    vec4 transform;    // columns of the 2x2 part
    vec4 offset_index; // xy translation, z bindless index (uint bits), w UV set (uint bits)
};

const uint ALPHA_OPAQUE = 0u;
const uint ALPHA_MASK = 1u;
const uint ALPHA_BLEND = 2u;

struct MaterialData {
    vec4 base_color;
    vec4 emission_normal_scale;           // rgb radiance (one-sided), w normal-map scale
    vec4 metallic_roughness_specular_ior;
    vec4 specular_color_alpha_cutoff;
    vec4 transmission_sigma_a;            // x transmission factor, yzw absorption per metre
    vec4 clearcoat;                       // x factor, y roughness, z normal-map scale
    vec4 sheen;                           // rgb colour, w roughness
    vec4 anisotropy;                      // x strength, y cos, z sin of the rotation
    vec4 iridescence;                     // x factor, y film IOR, z-w thickness min, max (nm)
    vec4 diffuse_transmission;            // rgb colour, w factor
    vec4 dispersion;                      // x 20 / the Abbe number (0: none), yzw unused
    uvec4 flags;                          // x alpha mode, y 1 = encloses a volume, z-w unused
    TextureSlot base_color_tex;
    TextureSlot metallic_roughness_tex;
    TextureSlot normal_tex;
    TextureSlot emissive_tex;
    TextureSlot specular_tex;
    TextureSlot specular_color_tex;
    TextureSlot transmission_tex;
    TextureSlot clearcoat_tex;
    TextureSlot clearcoat_roughness_tex;
    TextureSlot clearcoat_normal_tex;
    TextureSlot sheen_color_tex;
    TextureSlot sheen_roughness_tex;
    TextureSlot anisotropy_tex;
    TextureSlot iridescence_tex;
    TextureSlot iridescence_thickness_tex;
    TextureSlot diffuse_transmission_tex;
    TextureSlot diffuse_transmission_color_tex;
};

const uint LIGHT_TRIANGLE = 0u;
const uint LIGHT_POINT = 1u;
const uint LIGHT_SPOT = 2u;
const uint LIGHT_DIRECTIONAL = 3u;
const uint LIGHT_ENVIRONMENT = 4u;

// One entry of the light-selection distribution (alias table over every light's power).
//   triangle:    p0, p1, p2 world space, area in p0.w, emission factor
//   point/spot:  position in p0, axis (direction of travel) in p1, spot (cos outer, scale,
//                offset) in p2, intensity
//   directional: direction of travel in p1, irradiance
struct LightData {
    vec4 p0_area;
    vec4 p1_pmf;         // w: probability of selecting this light
    vec4 p2_alias_prob;  // w: alias-table probability of keeping this entry
    vec4 emission_alias; // rgb radiance / intensity / irradiance, w alias index (uint bits)
    uvec4 info;          // x kind, y geometry row, z primitive, w range (float bits, 0 = none)
    uvec4 tree;          // xy the trail to the light's leaf of the light BVH (bit k: the second
                         // child at depth k; x the low word), for a light before
                         // frame.light_infinite_first
};

// A node of the light BVH over the local lights (src/scene/lights/bvh.rs builds it,
// lib/light_bvh.glsl descends it): its lights' bounds, power and orientation cone.
// What the importance needs is stored rather than the bounds' corners, so that it is computed
// once at upload rather than at every visit.
struct LightNode {
    vec4 centre_phi; // the bounds' centre, w the power (0: no light)
    vec4 half_cos_o; // half the bounds' extent, w cos of the normals' spread about the axis
    vec4 w_cos_e;    // the cone's axis, w cos of how far past the spread the emission reaches
    uvec4 child;     // x the first child (the second follows it), or LIGHT_LEAF | light;
                     // y sin of the spread (float bits), z the half-diagonal (float bits),
                     // w 1 where the children are chosen by power alone
};

// The environment map's alias table: one entry per texel, weights luminance x sin(theta).
struct EnvTexel {
    float prob;
    uint alias;
    float pmf;
    float pad;
};

const uint ENV_NONE = 0u;
const uint ENV_UNIFORM = 1u;
const uint ENV_MAP = 2u;

#endif
