// The interface a user method's fragment shader is written against:
//     (include this file, common/ssgi_method.glsl, first; README "Your own method")
// It declares a sampler for each input the spec lists (and only those: reading another is a
// compile error), the camera uniforms, and the one output. Channel meanings are those of
// renderer/frame.py (view space: camera at the origin looking down -z; row 0 at the bottom).
#ifndef SSGI_METHOD_GLSL
#define SSGI_METHOD_GLSL

#define SSGI_PI 3.14159265358979323846

#ifdef SSGI_INPUT_POSITION
uniform sampler2D u_position;        // xyz view-space position, w linear depth (> 0)
#endif
#ifdef SSGI_INPUT_NORMAL
uniform sampler2D u_normal;          // xyz unit view-space shading normal, w coverage (1/0)
#endif
#ifdef SSGI_INPUT_ALBEDO
uniform sampler2D u_albedo;          // rgb diffuse reflectance, w material index (-1: none)
#endif
#ifdef SSGI_INPUT_MATERIAL
uniform sampler2D u_material;        // x GGX alpha, y lobe bits (LOBE_DIFFUSE | LOBE_GLOSSY)
#endif
#ifdef SSGI_INPUT_EMISSION
uniform sampler2D u_emission;        // rgb emitted radiance toward the camera
#endif
#ifdef SSGI_INPUT_DIRECT
uniform sampler2D u_direct;          // rgb direct + emitted radiance toward the camera
#endif
#ifdef SSGI_INPUT_DIRECT_DIFFUSE
uniform sampler2D u_direct_diffuse;  // rgb diffuse direct light: what a sender pixel sends
#endif
#ifdef SSGI_INPUT_ENVIRONMENT
uniform sampler2D u_environment;     // rgb the unshadowed environment term inside `direct`
#endif
#ifdef SSGI_INPUT_ENVIRONMENT_OPEN
uniform sampler2D u_environment_open; // rgb the same term unshadowed (what AO scales)
#endif

uniform ivec2 u_size;    // film size, pixels
uniform mat4 u_proj;     // view -> clip, OpenGL convention
uniform mat4 u_inv_proj; // clip -> view
uniform float u_near;
uniform float u_far;

// rgb: the method's output (a scalar output in .r); a: 1 on geometry, 0 on background.
layout(location = 0) out vec4 o_output;

ivec2 ssgi_pixel() { return ivec2(gl_FragCoord.xy); }

// The pixel a view-space point projects to, or (-1, -1) when it is off screen or behind.
ivec2 ssgi_project(vec3 p) {
    vec4 c = u_proj * vec4(p, 1.0);
    if (c.w <= 1e-8) return ivec2(-1);
    vec2 px = (c.xy / c.w * 0.5 + 0.5) * vec2(u_size);
    if (any(lessThan(px, vec2(0.0))) || any(greaterThanEqual(px, vec2(u_size)))) return ivec2(-1);
    return ivec2(px);
}

// The shader's main() is called by one of the interface's, which first sets o_output to NaN:
// a pixel the shader leaves unwritten (a return before writing it) then fails the render's
// finiteness check, where it would hold an undefined value, most often a black that scores.
#define main ssgi_user_main

#endif
