// God rays, step 2: screen-space light scattering, a radial blur of the
// mask toward the sun's position on screen.
#ifdef VERTEX
out vec2 v_uv;
void main() { gl_Position = ab_fullscreen(v_uv); }
#endif

#ifdef FRAGMENT
#define AB_RAYS_SAMPLES 48
uniform sampler2D u_mask;
uniform vec2 u_sun_uv;     // may lie outside 0..1
uniform float u_density;   // fraction of the way to the sun the samples cover
uniform float u_decay;
uniform float u_strength;  // includes the fade as the sun leaves the view
in vec2 v_uv;
layout(location = 0) out vec4 o_color;
void main()
{
    vec2 step = (u_sun_uv - v_uv) * (u_density / float(AB_RAYS_SAMPLES));
    vec2 uv = v_uv;
    float w = 1.0;
    vec3 sum = vec3(0.0);
    for (int i = 0; i < AB_RAYS_SAMPLES; i++) {
        uv += step;
        if (uv.x < 0.0 || uv.x > 1.0 || uv.y < 0.0 || uv.y > 1.0)
            break;
        sum += texture(u_mask, uv).rgb * w;
        w *= u_decay;
    }
    o_color = vec4(sum * (u_strength / float(AB_RAYS_SAMPLES)), 1.0);
}
#endif
