// 4x4 box blur that undoes the SSAO rotation pattern.
#ifdef VERTEX
out vec2 v_uv;
void main() { gl_Position = ab_fullscreen(v_uv); }
#endif

#ifdef FRAGMENT
uniform sampler2D u_src; // linear filtering
in vec2 v_uv;
layout(location = 0) out vec4 o_color;
void main()
{
    // Texels c-2..c+1 on each axis as four bilinear taps, each on the
    // corner between 2x2 texels (their equal average); clamp-to-edge
    // sampling clamps the texels as the box needs.
    vec2 ts = 1.0 / vec2(textureSize(u_src, 0));
    vec2 c = floor(gl_FragCoord.xy);
    float s = textureLod(u_src, (c + vec2(-1.0, -1.0)) * ts, 0.0).r +
              textureLod(u_src, (c + vec2(1.0, -1.0)) * ts, 0.0).r +
              textureLod(u_src, (c + vec2(-1.0, 1.0)) * ts, 0.0).r +
              textureLod(u_src, (c + vec2(1.0, 1.0)) * ts, 0.0).r;
    o_color = vec4(s * 0.25);
}
#endif
