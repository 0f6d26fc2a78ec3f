// Per-pixel motion blur along the velocity of each pixel (geometry: from
// the G-buffer; sky: from the camera's turn), centred on the frame time.
#ifdef VERTEX
out vec2 v_uv;
void main() { gl_Position = ab_fullscreen(v_uv); }
#endif

#ifdef FRAGMENT
#define AB_MOTION_SAMPLES 8
uniform sampler2D u_color;
uniform sampler2D u_velocity;
uniform sampler2D u_depth;
uniform mat4 u_inv_viewproj;
uniform mat4 u_prev_viewproj;
uniform vec3 u_eye;
uniform float u_shutter;   // fraction of the frame interval the shutter is open
uniform float u_max_px;    // longest blur, pixels
in vec2 v_uv;
layout(location = 0) out vec4 o_color;
void main()
{
    vec2 size = vec2(textureSize(u_color, 0));
    ivec2 pix = ivec2(gl_FragCoord.xy);
    vec4 c0 = texelFetch(u_color, pix, 0);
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
    if (!(len >= 0.5)) {  // also catches NaN
        o_color = c0;
        return;
    }
    if (len > u_max_px)
        v *= u_max_px / len;
    // Nearest-texel taps: on llvmpipe a bilinear half-float fetch costs
    // about four plain ones, and 8 taps over a streak hide the difference.
    vec2 c = vec2(pix) + 0.5;
    ivec2 hi = ivec2(size) - 1;
    vec3 sum = vec3(0.0);
    for (int i = 0; i < AB_MOTION_SAMPLES; i++) {
        float t = (float(i) + 0.5) / float(AB_MOTION_SAMPLES) - 0.5;
        sum += texelFetch(u_color, clamp(ivec2(floor(c - v * t)), ivec2(0), hi), 0).rgb;
    }
    o_color = vec4(sum / float(AB_MOTION_SAMPLES), c0.a);
}
#endif
