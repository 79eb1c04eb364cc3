#version 450
// Lines are the material colour unlit: white on black (SPEC §6).

layout(push_constant) uniform Push {
    mat4 mvp;
    vec4 light_position;
    vec4 ambient;
    vec4 diffuse;
} push;

layout(location = 0) out vec4 colour;

void main() {
    colour = vec4(push.diffuse.rgb, 1.0);
}
