#version 450
// Smooth shading (spec §6): ambient + a point light at the camera, Lambert, with the
// interpolated skinned normal, times the vertex's static colour (§11: the weight and
// visibility views lit as usual; white leaves the grey figure as it was). Two-sided, because
// the light is at the eye: a face seen from behind (inside of an open mesh) is lit as it is
// seen instead of going black. Inputs must match the outputs of mesh.vert; push constants
// src/render/shader_interface.rs.

layout(push_constant) uniform Push {
    mat4 mvp;
    vec4 light_position;
    vec4 ambient;
    vec4 diffuse;
} push;

layout(location = 0) in vec3 world_position;
layout(location = 1) in vec3 world_normal;
layout(location = 2) in vec3 vertex_colour;

layout(location = 0) out vec4 colour;

void main() {
    vec3 n = normalize(world_normal);
    vec3 l = normalize(push.light_position.xyz - world_position);
    float lambert = abs(dot(n, l));
    vec3 light = min(push.ambient.rgb + push.diffuse.rgb * lambert, vec3(1.0));
    colour = vec4(light * vertex_colour, 1.0);
}
