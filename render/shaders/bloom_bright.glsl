// Bloom, step 1: the part of each pixel above the threshold, averaged 4x4
// into the quarter-resolution target. Exactly zero below the threshold.
#ifdef VERTEX
out vec2 v_uv;
void main() { gl_Position = ab_fullscreen(v_uv); }
#endif

#ifdef FRAGMENT
uniform sampler2D u_color;
uniform float u_threshold;
in vec2 v_uv;
layout(location = 0) out vec4 o_color;
vec3 bright(ivec2 p)
{
    ivec2 size = textureSize(u_color, 0);
    vec3 c = texelFetch(u_color, clamp(p, ivec2(0), size - 1), 0).rgb;
    float l = ab_luma(c);
    return l > u_threshold ? c * ((l - u_threshold) / l) : vec3(0.0);
}
void main()
{
    ivec2 p = ivec2(gl_FragCoord.xy) * 4;
    vec3 s = vec3(0.0);
    for (int y = 0; y < 4; y++)
        for (int x = 0; x < 4; x++)
            s += bright(p + ivec2(x, y));
    o_color = vec4(s * (1.0 / 16.0), 1.0);
}
#endif
