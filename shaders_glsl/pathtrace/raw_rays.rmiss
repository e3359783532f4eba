#version 460
// Bare replay (raw_rays.rgen): the ray missed.
#extension GL_EXT_ray_tracing : require

layout(location = 0) rayPayloadInEXT uint hit;

void main() {
    hit = 0u;
}
