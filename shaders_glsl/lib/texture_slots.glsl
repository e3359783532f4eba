// A material's texture slot: whether it has a texture, its UV (set and KHR_texture_transform),
// and a fetch at a level of detail. Needs `textures[]` (bindless, declared by the includer) and
// TextureSlot (scene_types.glsl).
#ifndef VKRT_TEXTURE_SLOTS_GLSL
#define VKRT_TEXTURE_SLOTS_GLSL

#include "features.glsl"

bool has_texture(TextureSlot slot) {
    return FEATURE_TEXTURES && floatBitsToUint(slot.offset_index.z) != NO_TEXTURE;
}

vec2 slot_uv(TextureSlot slot, vec2 uv0, vec2 uv1) {
    vec2 uv = floatBitsToUint(slot.offset_index.w) == 0u ? uv0 : uv1;
    return slot.transform.xy * uv.x + slot.transform.zw * uv.y + slot.offset_index.xy;
}

// `uv_lod` is the ray-cone level of detail without the texture's size (log2 of the footprint in
// UV units, for UV sets 0 and 1); each texture adds log2 of its own resolution. The transform's scale changes the
// footprint too.
vec4 sample_slot(TextureSlot slot, vec2 uv0, vec2 uv1, vec2 uv_lod) {
    uint index = floatBitsToUint(slot.offset_index.z);
    vec2 size = vec2(textureSize(textures[nonuniformEXT(index)], 0));
    float scale = sqrt(abs(slot.transform.x * slot.transform.w - slot.transform.y * slot.transform.z));
    float set_lod = floatBitsToUint(slot.offset_index.w) == 0u ? uv_lod.x : uv_lod.y;
    float lod = set_lod + log2(max(sqrt(size.x * size.y) * scale, 1e-8));
    return textureLod(textures[nonuniformEXT(index)], slot_uv(slot, uv0, uv1), lod);
}

#endif
