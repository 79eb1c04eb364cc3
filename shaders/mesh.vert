#version 450
// Solid figure (spec §6): skinned positions and normals in world space (binding 0, locations
// 0 and 1), and the static per-vertex colour of §11 (binding 1, location 2: white unless a
// weight or visibility view colours the figure). Inputs and push constants must match
// src/render/shader_interface.rs (`MESH_PROGRAM`, `PushConstants`).

layout(location = 0) in vec3 position;
layout(location = 1) in vec3 normal;
layout(location = 2) in vec4 colour;

layout(push_constant) uniform Push {
    mat4 mvp;
    vec4 light_position; // world space; the camera's eye, so the light follows the camera
    vec4 ambient;        // rgb
    vec4 diffuse;        // rgb: the material's colour times the light's
} push;

layout(location = 0) out vec3 world_position;
layout(location = 1) out vec3 world_normal;
layout(location = 2) out vec3 vertex_colour;

void main() {
    world_position = position;
    world_normal = normal;
    vertex_colour = colour.rgb;
    gl_Position = push.mvp * vec4(position, 1.0);
}
