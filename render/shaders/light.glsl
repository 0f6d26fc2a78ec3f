// Deferred lighting: sun with a shadow map, hemispheric ambient times SSAO,
// and the sky (with the sun disk) where there is no geometry. HDR out.
#ifdef VERTEX
out vec2 v_uv;
void main() { gl_Position = ab_fullscreen(v_uv); }
#endif

#ifdef FRAGMENT
uniform sampler2D u_albedo;
uniform sampler2D u_normal;
uniform sampler2D u_depth;
uniform sampler2D u_ao;            // 1x1 white when SSAO is off
uniform sampler2DShadow u_shadow;  // 1x1 far depth when shadows are off
uniform mat4 u_inv_viewproj;
uniform mat4 u_light_viewproj;
uniform vec3 u_eye;
uniform vec3 u_sun_dir;            // toward the sun, unit
uniform vec3 u_sun_color;
uniform vec3 u_sky_ambient;
uniform vec3 u_ground_ambient;
uniform vec3 u_zenith;
uniform vec3 u_horizon;
uniform float u_sun_cos;           // cosine of the sun disk's angular radius
uniform float u_sun_radiance;
uniform float u_shadow_bias;       // world units along the normal
uniform vec2 u_shadow_texel;       // 1 / shadow map size
in vec2 v_uv;
layout(location = 0) out vec4 o_color;

vec3 sky(vec3 d)
{
    float up = d.y;
    vec3 c = mix(u_horizon, u_zenith, pow(clamp(up, 0.0, 1.0), 0.6));
    if (up < 0.0)
        c = mix(u_horizon, u_ground_ambient * 2.0, clamp(-up * 4.0, 0.0, 1.0));
    float s = dot(d, u_sun_dir);
    // A disk with a soft edge one tenth of its radius wide.
    float edge = (1.0 - u_sun_cos) * 0.2;
    c += u_sun_color * u_sun_radiance * smoothstep(u_sun_cos - edge, u_sun_cos + edge, s);
    return c;
}

// llvmpipe runs both sides of a branch (under a mask) but leaves a loop
// as soon as no pixel of its SIMD group is still in it: the taps are in a
// loop that is empty where there is nothing to look up.
float shadow(vec3 p, vec3 n, bool lit)
{
    vec4 l = u_light_viewproj * vec4(p + n * u_shadow_bias, 1.0);
    vec3 q = l.xyz / l.w * 0.5 + 0.5;
    bool inside = q.x > 0.0 && q.x < 1.0 && q.y > 0.0 && q.y < 1.0 && q.z < 1.0;
    // 2x2 taps of 2x2 hardware PCF half a texel apart: a 3x3 texel footprint.
    vec2 o = 0.5 * u_shadow_texel;
    float s = 0.0;
    int taps = lit && inside ? 4 : 0;
    for (int i = 0; i < taps; i++) {
        vec2 d = vec2((i & 1) != 0 ? o.x : -o.x, (i & 2) != 0 ? o.y : -o.y);
        s += texture(u_shadow, vec3(q.xy + d, q.z));
    }
    return lit ? (inside ? s * 0.25 : 1.0) : 0.0;
}

void main()
{
    ivec2 pix = ivec2(gl_FragCoord.xy);
    float z = texelFetch(u_depth, pix, 0).r;
    vec2 uv = (vec2(pix) + 0.5) / vec2(textureSize(u_depth, 0));
    vec4 h = u_inv_viewproj * vec4(uv * 2.0 - 1.0, z * 2.0 - 1.0, 1.0);
    vec3 p = h.xyz / h.w;
    if (z >= 1.0) {
        o_color = vec4(sky(normalize(p - u_eye)), 1.0);
        return;
    }
    vec3 albedo = texelFetch(u_albedo, pix, 0).rgb;
    vec3 n = normalize(texelFetch(u_normal, pix, 0).xyz);
    float ndl = max(dot(n, u_sun_dir), 0.0);
    float sh = shadow(p, n, ndl > 0.0 && z < 1.0);
    float ao = texture(u_ao, uv).r;
    vec3 amb = mix(u_ground_ambient, u_sky_ambient, 0.5 + 0.5 * n.y);
    vec3 c = albedo * (u_sun_color * ndl * sh + amb * ao);
    o_color = vec4(c, 1.0);
}
#endif
