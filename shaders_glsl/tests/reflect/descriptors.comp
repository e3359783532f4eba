#version 460
// Reflection fixture (tools/shader-reflect/tests/golden.rs): every descriptor type a compute
// shader can bind, nested structs and arrays in std140 and std430 blocks, a bindless runtime
// array, storage images of several formats and accesses, specialization constants and a
// workgroup size partly from one. Follows vkrt's binding convention, so build.rs compiles it too.
#extension GL_EXT_ray_query : require
#extension GL_EXT_nonuniform_qualifier : require

layout(local_size_x = 8, local_size_y = 4, local_size_z = 1, local_size_y_id = 1) in;

layout(constant_id = 2) const bool USE_LUT = true;
layout(constant_id = 3) const float SCALE = 0.5;
layout(constant_id = 4) const int BIAS = -3;

struct Inner {
    vec2 uv;
    float weight;
};

struct Light {
    vec3 position;
    float intensity;
    Inner inner[2];
    mat3 basis;
};

layout(set = 0, binding = 0, std140) uniform Params {
    Light lights[2];
    float weights[4];
    mat2x3 tilt;
    ivec3 dims;
    uint count;
} params;

layout(set = 0, binding = 1) uniform accelerationStructureEXT tlas;

struct Particle {
    vec3 position;
    float mass;
    vec2 velocity[2];
};

layout(set = 0, binding = 2, std430) buffer Particles {
    vec3 origin;
    uint alive;
    Particle particles[];
} swarm;

layout(set = 0, binding = 3) uniform sampler2D lut;
layout(set = 0, binding = 4) uniform texture2D albedo;
layout(set = 0, binding = 5) uniform sampler nearest;
layout(set = 0, binding = 6) uniform samplerBuffer weight_texels;
layout(set = 0, binding = 7) uniform sampler2D textures[];

layout(set = 1, binding = 0, rgba16f) uniform readonly image2D history;
layout(set = 1, binding = 1, r32ui) uniform uimage2D counters;
layout(set = 1, binding = 2, rgba8) uniform writeonly image2D result;
layout(set = 1, binding = 3, r32f) uniform writeonly imageBuffer out_texels;
layout(set = 1, binding = 4, rgba32f) uniform image2D tiles[4];

layout(set = 2, binding = 0, std430, row_major) readonly buffer Transforms {
    mat4x3 transforms[];
};

layout(push_constant, std430) uniform Push {
    uint frame;
    float exposure;
} pc;

void main() {
    ivec2 pixel = ivec2(gl_GlobalInvocationID.xy);
    Light light = params.lights[pc.frame % 2u];
    vec3 sum = light.basis * light.position * light.intensity * light.inner[1].weight;
    sum += vec3(params.weights[pixel.x & 3] * SCALE + float(BIAS)) * (params.tilt * vec2(1.0));
    sum += vec3(params.dims) * float(params.count);
    if (USE_LUT) {
        sum *= texture(lut, light.inner[0].uv).rgb;
    }
    sum += texture(sampler2D(albedo, nearest), vec2(0.5)).rgb;
    sum += texelFetch(weight_texels, pixel.x).rgb;
    sum += texture(textures[nonuniformEXT(pc.frame)], vec2(0.5)).rgb;
    sum += (transforms[pixel.x] * vec4(swarm.origin, 1.0)).xyz;
    Particle p = swarm.particles[pixel.y];
    sum += p.position * p.mass + vec3(p.velocity[1], float(swarm.alive));

    rayQueryEXT rq;
    rayQueryInitializeEXT(rq, tlas, gl_RayFlagsOpaqueEXT, 0xFF, sum, 0.0, vec3(0.0, 0.0, 1.0), 1.0);
    rayQueryProceedEXT(rq);
    float hit = rayQueryGetIntersectionTypeEXT(rq, true) == gl_RayQueryCommittedIntersectionNoneEXT ? 0.0 : 1.0;

    vec4 previous = imageLoad(history, pixel);
    imageAtomicAdd(counters, pixel, 1u);
    imageStore(result, pixel, vec4(sum * pc.exposure, hit) + previous);
    imageStore(out_texels, pixel.x, vec4(hit));
    imageStore(tiles[pixel.x & 3], pixel, imageLoad(tiles[pixel.y & 3], pixel) + vec4(1.0));
}
