#version 450
// The textured look (issue 24): the material's base colour factor times its base colour
// texture (an sRGB image: the sampler gives linear light), lit by mesh.frag's light. That
// light is a display value (the plain figure writes it to the 8-bit target as it is), so it is
// taken to linear light, multiplied by the colour, and the product encoded back to sRGB: a
// white material looks as the plain figure does, and a fully lit texel as the image has it.
// Alpha: MASK discards below the cutoff; BLEND writes alpha for the blend state; OPAQUE
// writes 1. Set 0 (binding 0 the texture, 1 the material) and push constants must match
// src/render/shader_interface.rs (`MaterialUniform`, `PushConstants`).

layout(push_constant) uniform Push {
    mat4 mvp;
    vec4 light_position;
    vec4 ambient;
    vec4 diffuse;
} push;

layout(set = 0, binding = 0) uniform sampler2D base_colour_texture;
layout(set = 0, binding = 1) uniform Material {
    vec4 base_colour; // linear RGBA
    vec4 alpha;       // x: MASK's cutoff (below 0: no cutoff), y: 1 for BLEND, else 0
} material;

layout(location = 0) in vec3 world_position;
layout(location = 1) in vec3 world_normal;
layout(location = 2) in vec2 texture_uv;

layout(location = 0) out vec4 colour;

vec3 to_linear(vec3 c) {
    return mix(c / 12.92, pow((c + 0.055) / 1.055, vec3(2.4)), step(0.04045, c));
}

vec3 to_srgb(vec3 c) {
    return mix(c * 12.92, 1.055 * pow(c, vec3(1.0 / 2.4)) - 0.055, step(0.0031308, c));
}

void main() {
    vec4 base = material.base_colour * texture(base_colour_texture, texture_uv);
    if (material.alpha.x >= 0.0 && base.a < material.alpha.x) {
        discard;
    }
    vec3 n = normalize(world_normal);
    vec3 l = normalize(push.light_position.xyz - world_position);
    float lambert = abs(dot(n, l));
    vec3 light = min(push.ambient.rgb + push.diffuse.rgb * lambert, vec3(1.0));
    vec3 lit = to_srgb(clamp(to_linear(light) * base.rgb, 0.0, 1.0));
    colour = vec4(lit, material.alpha.y > 0.5 ? base.a : 1.0);
}
