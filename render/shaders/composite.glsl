// Final image: the scene (motion-blurred with AB_MOTION_BLUR) + bloom + god
// rays, tonemapped to sRGB (o_ldr). The HDR sum (o_hdr, for EXR) is only
// stored when its draw buffer is enabled.
#ifdef VERTEX
out vec2 v_uv;
void main() { gl_Position = ab_fullscreen(v_uv); }
#endif

#ifdef FRAGMENT
#define AB_MOTION_SAMPLES 8
uniform sampler2D u_color;
uniform sampler2D u_bloom;  // quarter resolution; 1x1 black when off
uniform sampler2D u_rays;   // 1x1 black when off
uniform float u_bloom_strength;
uniform float u_exposure;
#ifdef AB_MOTION_BLUR
uniform sampler2D u_velocity;
uniform sampler2D u_depth;
uniform mat4 u_inv_viewproj;
uniform mat4 u_prev_viewproj;
uniform vec3 u_eye;
uniform float u_shutter;   // fraction of the frame interval the shutter is open
uniform float u_max_px;    // longest blur, pixels
#endif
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

#ifdef AB_MOTION_BLUR
// A gather along the pixel's velocity (geometry: from the G-buffer; sky:
// from the camera's turn), centred on the frame time. One nearest-texel tap
// per pixel of streak, at most AB_MOTION_SAMPLES: llvmpipe leaves the loop
// once every pixel of its SIMD group is done, so still and slow pixels cost
// little (a branch would cost both sides).
vec3 motion(ivec2 pix, vec3 c0)
{
    vec2 size = vec2(textureSize(u_color, 0));
    vec2 v;
    if (texelFetch(u_depth, pix, 0).r >= 1.0) {
        // Sky at infinity: only the camera's rotation moves it.
        vec4 h = u_inv_viewproj * vec4(v_uv * 2.0 - 1.0, 1.0, 1.0);
        vec3 d = h.xyz / h.w - u_eye;
        vec4 pc = u_prev_viewproj * vec4(d, 0.0);
        v = pc.w > 1e-6 ? (v_uv * 2.0 - 1.0 - pc.xy / pc.w) * 0.5 * size : vec2(0.0);
    } else {
        v = texelFetch(u_velocity, pix, 0).xy;
    }
    v *= u_shutter;
    float len = length(v);
    if (!(len >= 0.5))  // also catches NaN
        len = 0.0;
    if (len > u_max_px) {
        v *= u_max_px / len;
        len = u_max_px;
    }
    int n = int(min(ceil(len), float(AB_MOTION_SAMPLES)));
    vec2 c = vec2(pix) + 0.5;
    ivec2 hi = ivec2(size) - 1;
    vec3 sum = vec3(0.0);
    for (int i = 0; i < n; i++) {
        float t = (float(i) + 0.5) / float(n) - 0.5;
        sum += texelFetch(u_color, clamp(ivec2(floor(c - v * t)), ivec2(0), hi), 0).rgb;
    }
    return n > 0 ? sum / float(n) : c0;
}
#endif

void main()
{
    ivec2 pix = ivec2(gl_FragCoord.xy);
    vec3 c = texelFetch(u_color, pix, 0).rgb;
#ifdef AB_MOTION_BLUR
    c = motion(pix, c);
#endif
    // Bloom texel k covers pixels 4k..4k+3: sample it at pixel / 4.
    vec2 buv = gl_FragCoord.xy * 0.25 / vec2(textureSize(u_bloom, 0));
    c += texture(u_bloom, buv).rgb * u_bloom_strength + texture(u_rays, v_uv).rgb;
    o_hdr = vec4(c, 1.0);
    o_ldr = vec4(srgb(filmic(max(c * u_exposure, vec3(0.0)))), 1.0);
}
#endif
