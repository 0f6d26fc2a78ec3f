// Screen-space ambient occlusion at reduced resolution: a fixed hemisphere
// kernel turned by a fixed 4x4 pattern (deterministic), range-checked.
#ifdef VERTEX
out vec2 v_uv;
void main() { gl_Position = ab_fullscreen(v_uv); }
#endif

#ifdef FRAGMENT
#ifndef AB_SSAO_SAMPLES
#define AB_SSAO_SAMPLES 8
#endif
uniform sampler2D u_depth;
uniform sampler2D u_normal;
uniform sampler2D u_view_z; // half resolution, R32F
uniform mat4 u_proj;
uniform mat4 u_inv_proj;
uniform mat4 u_view;
uniform vec3 u_kernel[AB_SSAO_SAMPLES];
uniform vec3 u_rot[16];
uniform float u_radius;   // world units
uniform float u_bias;     // world units
uniform float u_power;
in vec2 v_uv;
layout(location = 0) out vec4 o_ao;

// The view-space position of the full-resolution texel under uv, rebuilt
// at that texel's centre (not at uv: on surfaces seen at a grazing angle the
// difference would put the point off the surface and make it occlude itself).
vec3 view_pos(vec2 uv, out float z)
{
    vec2 size = vec2(textureSize(u_depth, 0));
    ivec2 t = clamp(ivec2(uv * size), ivec2(0), ivec2(size) - 1);
    z = texelFetch(u_depth, t, 0).r;
    vec2 c = (vec2(t) + 0.5) / size;
    vec4 h = u_inv_proj * vec4(c * 2.0 - 1.0, z * 2.0 - 1.0, 1.0);
    return h.xyz / h.w;
}

// The view-space depth under uv, from the half-resolution depth of
// ssao_depth.glsl.
float view_z(vec2 uv)
{
    vec2 size = vec2(textureSize(u_view_z, 0));
    return texelFetch(u_view_z, clamp(ivec2(uv * size), ivec2(0), ivec2(size) - 1), 0).r;
}

void main()
{
    float z;
    vec3 p = view_pos(v_uv, z);
    // Far away the kernel shrinks below a pixel: nothing to resolve there,
    // only depth noise. Fade out between 3 and 1.5 pixels of radius.
    float r_px = u_radius * u_proj[1][1] / max(-p.z, 1e-6) * 0.5 * float(textureSize(u_depth, 0).y);
    float fade = z >= 1.0 ? 0.0 : clamp((r_px - 1.5) / 1.5, 0.0, 1.0);
    // The normal of the texel the depth came from.
    ivec2 tc = clamp(ivec2(v_uv * vec2(textureSize(u_depth, 0))), ivec2(0), textureSize(u_depth, 0) - 1);
    vec3 n = normalize(mat3(u_view) * texelFetch(u_normal, tc, 0).xyz);
    ivec2 pix = ivec2(gl_FragCoord.xy) & 3;
    vec3 r = u_rot[pix.y * 4 + pix.x];
    vec3 t = normalize(r - n * dot(r, n));
    vec3 b = cross(n, t);
    mat3 tbn = mat3(t, b, n);
    // Depth steps between neighbouring texels grow with distance and with
    // how obliquely the surface is seen; the comparison must not count them.
    float px_world = -p.z * 2.0 / (u_proj[1][1] * float(textureSize(u_depth, 0).y));
    float bias = u_bias + 1.5 * px_world / max(dot(n, normalize(-p)), 0.08);
    float occ = 0.0;
    // No samples for the sky and where the kernel has faded out: llvmpipe
    // leaves a loop once no pixel of its SIMD group is in it (a branch
    // would run both sides).
    int samples = fade > 0.0 ? AB_SSAO_SAMPLES : 0;
    for (int i = 0; i < samples; i++) {
        vec3 s = p + tbn * u_kernel[i] * u_radius;
        vec4 c = u_proj * vec4(s, 1.0);
        vec2 uv = c.xy / c.w * 0.5 + 0.5;
        if (uv.x < 0.0 || uv.x > 1.0 || uv.y < 0.0 || uv.y > 1.0)
            continue;
        float sz = view_z(uv);
        float range = smoothstep(0.0, 1.0, u_radius / max(abs(p.z - sz), 1e-6));
        occ += (sz >= s.z + bias ? 1.0 : 0.0) * range;
    }
    float ao = clamp(1.0 - fade * occ / float(AB_SSAO_SAMPLES), 0.0, 1.0);
    o_ao = vec4(fade > 0.0 ? pow(ao, u_power) : 1.0);
}
#endif
