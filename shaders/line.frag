#version 450
// Lines are the material colour unlit (white on black, spec §6), times the vertex's static
// colour (white, or the weight and visibility colours of §11: flat in the wire frame).
// Input must match the output of line.vert; push constants src/render/shader_interface.rs.

layout(push_constant) uniform Push {
    mat4 mvp;
    vec4 light_position;
    vec4 ambient;
    vec4 diffuse;
} push;

layout(location = 0) in vec3 vertex_colour;

layout(location = 0) out vec4 colour;

void main() {
    colour = vec4(push.diffuse.rgb * vertex_colour, 1.0);
}
