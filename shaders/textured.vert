#version 450
// The textured look (issue 24): the solid figure's skinned positions and normals (binding 0,
// locations 0 and 1, as mesh.vert) and the static texture coordinates (binding 2, location 3,
// glTF's TEXCOORD_0: origin at the image's top left). Inputs and push constants must match
// src/render/shader_interface.rs (`TEXTURED_PROGRAM`, `PushConstants`).

layout(location = 0) in vec3 position;
layout(location = 1) in vec3 normal;
layout(location = 3) in vec2 uv;

layout(push_constant) uniform Push {
    mat4 mvp;
    vec4 light_position;
    vec4 ambient;
    vec4 diffuse;
} push;

layout(location = 0) out vec3 world_position;
layout(location = 1) out vec3 world_normal;
layout(location = 2) out vec2 texture_uv;

void main() {
    world_position = position;
    world_normal = normal;
    texture_uv = uv;
    gl_Position = push.mvp * vec4(position, 1.0);
}
