// Separable Gaussian blur, one direction per pass (texel taps).
#ifdef VERTEX
out vec2 v_uv;
void main() { gl_Position = ab_fullscreen(v_uv); }
#endif

#ifdef FRAGMENT
#define AB_GAUSS_RADIUS 3
uniform sampler2D u_src;
uniform ivec2 u_dir;
uniform float u_weight[AB_GAUSS_RADIUS + 1];
in vec2 v_uv;
layout(location = 0) out vec4 o_color;
void main()
{
    ivec2 size = textureSize(u_src, 0);
    ivec2 c = ivec2(gl_FragCoord.xy);
    vec3 s = texelFetch(u_src, c, 0).rgb * u_weight[0];
    for (int i = 1; i <= AB_GAUSS_RADIUS; i++) {
        s += texelFetch(u_src, clamp(c + u_dir * i, ivec2(0), size - 1), 0).rgb * u_weight[i];
        s += texelFetch(u_src, clamp(c - u_dir * i, ivec2(0), size - 1), 0).rgb * u_weight[i];
    }
    o_color = vec4(s, 1.0);
}
#endif
