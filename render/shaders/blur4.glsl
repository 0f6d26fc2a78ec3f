// 4x4 box blur that undoes the SSAO rotation pattern.
#ifdef VERTEX
out vec2 v_uv;
void main() { gl_Position = ab_fullscreen(v_uv); }
#endif

#ifdef FRAGMENT
uniform sampler2D u_src;
in vec2 v_uv;
layout(location = 0) out vec4 o_color;
void main()
{
    ivec2 size = textureSize(u_src, 0);
    ivec2 c = ivec2(gl_FragCoord.xy);
    float s = 0.0;
    for (int y = -2; y < 2; y++)
        for (int x = -2; x < 2; x++)
            s += texelFetch(u_src, clamp(c + ivec2(x, y), ivec2(0), size - 1), 0).r;
    o_color = vec4(s / 16.0);
}
#endif
