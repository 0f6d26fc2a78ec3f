// God rays, step 1 (reduced resolution): what can shine, the sky around
// the sun where no geometry covers it.
#ifdef VERTEX
out vec2 v_uv;
void main() { gl_Position = ab_fullscreen(v_uv); }
#endif

#ifdef FRAGMENT
uniform sampler2D u_depth;
uniform mat4 u_inv_viewproj;
uniform vec3 u_eye;
uniform vec3 u_sun_dir;
uniform vec3 u_sun_color;
uniform float u_sun_cos;
in vec2 v_uv;
layout(location = 0) out vec4 o_color;
void main()
{
    // Any geometry in the 2x2 full-resolution pixels this texel covers blocks it.
    vec2 px = 1.0 / vec2(textureSize(u_depth, 0));
    float z = min(min(texture(u_depth, v_uv + vec2(-0.5, -0.5) * px).r,
                      texture(u_depth, v_uv + vec2(0.5, -0.5) * px).r),
                  min(texture(u_depth, v_uv + vec2(-0.5, 0.5) * px).r,
                      texture(u_depth, v_uv + vec2(0.5, 0.5) * px).r));
    if (z < 1.0) {
        o_color = vec4(0.0);
        return;
    }
    vec4 h = u_inv_viewproj * vec4(v_uv * 2.0 - 1.0, 1.0, 1.0);
    vec3 d = normalize(h.xyz / h.w - u_eye);
    float s = max(dot(d, u_sun_dir), 0.0);
    // The disk plus a glow that falls off over a few degrees.
    float glow = 0.5 * pow(s, 120.0) + (s > u_sun_cos ? 4.0 : 0.0);
    o_color = vec4(u_sun_color * glow, 1.0);
}
#endif
