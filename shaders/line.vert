#version 450
// Wire frame and bones (SPEC §6), and the selected bone of the weight view drawn over the
// figure (§11). Reads the position of src/skinning/vertex.rs `Vertex` (binding 0) and the
// static colour of src/render/frames.rs `VertexColour` (binding 1, location 2); the vertex
// input must match src/render/pipelines.rs `create_pipeline`, and the push constants
// src/render/pipelines.rs `PushConstants`.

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
