// Screen-space ambient occlusion at reduced resolution: a fixed hemisphere
// kernel turned by a fixed 4x4 pattern (deterministic), range-checked.
#ifdef VERTEX
out vec2 v_uv;
void main() { gl_Position = ab_fullscreen(v_uv); }
#endif

#ifdef FRAGMENT
#define AB_SSAO_SAMPLES 16
uniform sampler2D u_depth;
uniform sampler2D u_normal;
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

vec3 view_pos(vec2 uv)
{
    float z = texture(u_depth, uv).r;
    vec4 h = u_inv_proj * vec4(uv * 2.0 - 1.0, z * 2.0 - 1.0, 1.0);
    return h.xyz / h.w;
}

void main()
{
    float z = texture(u_depth, v_uv).r;
    if (z >= 1.0) {
        o_ao = vec4(1.0);
        return;
    }
    vec3 p = view_pos(v_uv);
    vec3 n = normalize(mat3(u_view) * texture(u_normal, v_uv).xyz);
    ivec2 pix = ivec2(gl_FragCoord.xy) & 3;
    vec3 r = u_rot[pix.y * 4 + pix.x];
    vec3 t = normalize(r - n * dot(r, n));
    vec3 b = cross(n, t);
    mat3 tbn = mat3(t, b, n);
    float occ = 0.0;
    for (int i = 0; i < AB_SSAO_SAMPLES; i++) {
        vec3 s = p + tbn * u_kernel[i] * u_radius;
        vec4 c = u_proj * vec4(s, 1.0);
        vec2 uv = c.xy / c.w * 0.5 + 0.5;
        if (uv.x < 0.0 || uv.x > 1.0 || uv.y < 0.0 || uv.y > 1.0)
            continue;
        float sz = view_pos(uv).z;
        float range = smoothstep(0.0, 1.0, u_radius / max(abs(p.z - sz), 1e-6));
        occ += (sz >= s.z + u_bias ? 1.0 : 0.0) * range;
    }
    float ao = clamp(1.0 - occ / float(AB_SSAO_SAMPLES), 0.0, 1.0);
    o_ao = vec4(pow(ao, u_power));
}
#endif
