// Final HDR (scene + bloom + god rays) and its tonemapped sRGB version.
#ifdef VERTEX
out vec2 v_uv;
void main() { gl_Position = ab_fullscreen(v_uv); }
#endif

#ifdef FRAGMENT
uniform sampler2D u_color;
uniform sampler2D u_bloom;  // 1x1 black when off
uniform sampler2D u_rays;   // 1x1 black when off
uniform float u_bloom_strength;
uniform float u_exposure;
in vec2 v_uv;
layout(location = 0) out vec4 o_hdr;
layout(location = 1) out vec4 o_ldr;

// Filmic curve: Narkowicz's fit of the ACES reference transform, with the
// 0.6 input scale that fit is meant to be used with.
vec3 filmic(vec3 x)
{
    x *= 0.6;
    return clamp((x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14), 0.0, 1.0);
}

vec3 srgb(vec3 c)
{
    vec3 lo = c * 12.92;
    vec3 hi = 1.055 * pow(c, vec3(1.0 / 2.4)) - 0.055;
    return mix(hi, lo, lessThanEqual(c, vec3(0.0031308)));
}

void main()
{
    vec3 c = texelFetch(u_color, ivec2(gl_FragCoord.xy), 0).rgb + texture(u_bloom, v_uv).rgb * u_bloom_strength +
             texture(u_rays, v_uv).rgb;
    o_hdr = vec4(c, 1.0);
    o_ldr = vec4(srgb(filmic(max(c * u_exposure, vec3(0.0)))), 1.0);
}
#endif
