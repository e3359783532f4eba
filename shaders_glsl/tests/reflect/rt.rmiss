#version 460
// Reflection fixture: the miss stage of the rt.* pipeline; it shares the camera with raygen.
#extension GL_EXT_ray_tracing : require

layout(set = 0, binding = 1, std140) uniform Camera {
    mat4 world_from_camera;
    vec4 background;
} camera;

layout(location = 0) rayPayloadInEXT vec3 radiance;

void main() {
    radiance = camera.background.rgb;
}
