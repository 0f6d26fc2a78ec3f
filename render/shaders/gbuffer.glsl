// G-buffer: albedo, world normal, screen velocity (pixels, current minus
// previous frame); depth goes to the depth attachment.
uniform mat4 u_viewproj;
uniform mat4 u_prev_viewproj;
uniform int u_base;      // this draw's first joint matrix (current frame)
uniform int u_prev_base; // the same joints in the previous frame

#ifdef VERTEX
layout(location = 0) in vec3 a_pos;
layout(location = 1) in vec3 a_nrm;
layout(location = 2) in vec4 a_color;
layout(location = 3) in uvec4 a_joint;
layout(location = 4) in vec4 a_weight;
out vec3 v_nrm;
out vec4 v_color;
out vec3 v_world;
out vec4 v_clip;
out vec4 v_prev_clip;
void main()
{
    mat4 s = ab_skin(a_joint, a_weight, u_base);
    mat4 sp = ab_skin(a_joint, a_weight, u_prev_base);
    vec4 w = s * vec4(a_pos, 1.0);
    vec4 wp = sp * vec4(a_pos, 1.0);
    v_world = w.xyz;
    v_nrm = mat3(s) * a_nrm;
    v_color = a_color;
    v_clip = u_viewproj * w;
    v_prev_clip = u_prev_viewproj * wp;
    gl_Position = v_clip;
}
#endif

#ifdef FRAGMENT
uniform vec2 u_size;          // viewport in pixels
uniform float u_checker_size; // ground checker cell, world units
uniform vec2 u_checker_offset; // where the local origin falls in the pattern, cells
in vec3 v_nrm;
in vec4 v_color;
in vec3 v_world;
in vec4 v_clip;
in vec4 v_prev_clip;
layout(location = 0) out vec4 o_albedo;
layout(location = 1) out vec4 o_normal;
layout(location = 2) out vec2 o_velocity;

// A box-filtered checker (no shimmer in the distance): the integral of a
// square wave over the pixel footprint.
float checker(vec2 p)
{
    vec2 w = max(fwidth(p), vec2(1e-5));
    vec2 i = 2.0 * (abs(fract((p - 0.5 * w) * 0.5) - 0.5) - abs(fract((p + 0.5 * w) * 0.5) - 0.5)) / w;
    return 0.5 - 0.5 * i.x * i.y;
}

void main()
{
    vec3 n = normalize(v_nrm);
    if (!gl_FrontFacing)
        n = -n;
    vec3 albedo = v_color.rgb;
    if (v_color.a > 0.0) {
        float c = checker(v_world.xz / u_checker_size + u_checker_offset);
        albedo *= mix(1.0, 0.72, c * v_color.a);
    }
    o_albedo = vec4(albedo, 1.0);
    o_normal = vec4(n, 1.0);
    vec2 a = v_clip.xy / v_clip.w;
    vec2 b = v_prev_clip.xy / v_prev_clip.w;
    o_velocity = (a - b) * 0.5 * u_size;
}
#endif
