// SSAO, step 0 (half resolution): the view-space depth of the first
// full-resolution texel of each 2x2 block, for the occlusion samples to
// read from a texture a quarter the size (fewer cache misses, no
// unprojection per sample).
#ifdef VERTEX
out vec2 v_uv;
void main() { gl_Position = ab_fullscreen(v_uv); }
#endif

#ifdef FRAGMENT
uniform sampler2D u_depth;
uniform mat4 u_inv_proj;
in vec2 v_uv;
layout(location = 0) out vec4 o_z;
void main()
{
    vec2 size = vec2(textureSize(u_depth, 0));
    ivec2 t = min(ivec2(gl_FragCoord.xy) * 2, ivec2(size) - 1);
    vec4 q = vec4((vec2(t) + 0.5) / size * 2.0 - 1.0, texelFetch(u_depth, t, 0).r * 2.0 - 1.0, 1.0);
    // Only the two rows of the inverse projection that give z and w.
    float hz = dot(vec4(u_inv_proj[0][2], u_inv_proj[1][2], u_inv_proj[2][2], u_inv_proj[3][2]), q);
    float hw = dot(vec4(u_inv_proj[0][3], u_inv_proj[1][3], u_inv_proj[2][3], u_inv_proj[3][3]), q);
    o_z = vec4(hz / hw);
}
#endif
