#version 450
// Wire frame and bones (spec §6), and the selected bone of the weight view drawn over the
// figure (§11). Reads the position of the skinned vertex stream (binding 0, location 0) and
// the static colour stream (binding 1, location 2). Inputs and push constants must match
// src/render/shader_interface.rs (`LINE_PROGRAM`, `PushConstants`).

layout(location = 0) in vec3 position;
layout(location = 2) in vec4 colour;

layout(push_constant) uniform Push {
    mat4 mvp;
    vec4 light_position;
    vec4 ambient;
    vec4 diffuse;
} push;

layout(location = 0) out vec3 vertex_colour;

void main() {
    vertex_colour = colour.rgb;
    gl_Position = push.mvp * vec4(position, 1.0);
}
