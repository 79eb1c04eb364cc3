#version 450
// Solid figure (SPEC §6): skinned positions and normals in world space.
// Vertex input must match src/skinning/vertex.rs `Vertex`; push constants must match
// src/render/pipelines.rs `PushConstants`.

layout(location = 0) in vec3 position;
layout(location = 1) in vec3 normal;

layout(push_constant) uniform Push {
    mat4 mvp;
    vec4 light_position; // world space; the camera's eye, so the light follows the camera
    vec4 ambient;        // rgb
    vec4 diffuse;        // rgb: the material's colour times the light's
} push;

layout(location = 0) out vec3 world_position;
layout(location = 1) out vec3 world_normal;

void main() {
    world_position = position;
    world_normal = normal;
    gl_Position = push.mvp * vec4(position, 1.0);
}
