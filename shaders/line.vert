#version 450
// Wire frame and bones (SPEC §6). Reads only the position of src/skinning/vertex.rs `Vertex`; push
// constants must match src/render/pipelines.rs `PushConstants`.

layout(location = 0) in vec3 position;

layout(push_constant) uniform Push {
    mat4 mvp;
    vec4 light_position;
    vec4 ambient;
    vec4 diffuse;
} push;

void main() {
    gl_Position = push.mvp * vec4(position, 1.0);
}
