/* Post-processing: SSAO (before lighting), then god rays, bloom and the
 * composite (motion blur, filmic tonemap). */
#include "render/pipeline.h"

#include <string.h>

/* SSAO kernel radius and depth bias as fractions of the scene scale (the
 * figure's height), and the contrast exponent. */
#define SSAO_RADIUS 0.12
#define SSAO_BIAS 0.004
#define SSAO_POWER 1.5f
/* Hemisphere samples per pixel (ssao.glsl gets it as AB_SSAO_SAMPLES):
 * with the 16 rotations of the 4x4 pattern that the blur averages, 128
 * directions per 4x4 block. */
#define SSAO_SAMPLES 8
#define SSAO_STR2(x) #x
#define SSAO_STR(x) SSAO_STR2(x)
/* God rays: how far toward the sun the samples reach, decay per sample,
 * overall strength. */
#define RAYS_DENSITY 0.9f
#define RAYS_DECAY 0.965f
#define RAYS_STRENGTH 0.5f
/* Bloom: Gaussian sigma in quarter-resolution texels (blur_gauss.glsl's
 * radius is BLOOM_RADIUS), and how much is added. */
#define BLOOM_SIGMA 1.75
#define BLOOM_RADIUS 3
#define BLOOM_STRENGTH 0.6f

/* A fixed pseudo-random sequence (xorshift), so the kernel is the same on
 * every run and machine. */
static double rng(uint32_t *s)
{
    *s ^= *s << 13;
    *s ^= *s >> 17;
    *s ^= *s << 5;
    return (double)(*s >> 8) / 16777216.0;
}

static void make_kernels(ab_renderer *r)
{
    uint32_t s = 0x2545F491u;
    for (int i = 0; i < 16; i++) {
        /* A direction in the upper hemisphere, pushed toward the centre so
         * near occluders count more (the shader uses the first
         * SSAO_SAMPLES). */
        double x = rng(&s) * 2 - 1, y = rng(&s) * 2 - 1, z = rng(&s) * 0.9 + 0.1;
        ab_v3 d = ab_v3_norm_or(ab_v3_make(x, y, z), ab_v3_make(0, 0, 1));
        double t = (double)(i + 1) / SSAO_SAMPLES;
        double len = 0.1 + 0.9 * t * t;
        d = ab_v3_scale(d, len);
        r->ssao_kernel[i][0] = (float)d.x;
        r->ssao_kernel[i][1] = (float)d.y;
        r->ssao_kernel[i][2] = (float)d.z;
        double a = 2.0 * AB_PI * ((double)((i * 7) % 16) + 0.5) / 16.0;
        r->ssao_rot[i][0] = (float)cos(a);
        r->ssao_rot[i][1] = (float)sin(a);
        r->ssao_rot[i][2] = 0.0f;
    }
    double sum = 0, w[BLOOM_RADIUS + 1];
    for (int i = 0; i <= BLOOM_RADIUS; i++) {
        w[i] = exp(-(double)(i * i) / (2.0 * BLOOM_SIGMA * BLOOM_SIGMA));
        sum += i ? 2 * w[i] : w[i];
    }
    for (int i = 0; i <= BLOOM_RADIUS; i++)
        r->gauss[i] = (float)(w[i] / sum);
}

bool ab_post_init(ab_renderer *r, ab_err *err)
{
    unsigned fx = r->s.effects;
    make_kernels(r);
    bool ok = true;
    if (fx & AB_FX_SSAO) {
        ok = ok && (r->p_ssao = ab_gl_program(
                        "ssao", "#define AB_SSAO_SAMPLES " SSAO_STR(SSAO_SAMPLES) "\n", err)) != 0;
        ok = ok && (r->p_ssao_z = ab_gl_program("ssao_depth", NULL, err)) != 0;
        ok = ok && (r->p_blur4 = ab_gl_program("blur4", NULL, err)) != 0;
        ok = ok && ab_target_make(&r->ao_z, r->hw, r->hh, GL_R32F, GL_RED, GL_FLOAT, GL_NEAREST,
                                  "SSAO depth", err);
        /* 8 bits are plenty for a factor on the ambient light. */
        /* Linear: the blur reads 2x2 texels per bilinear tap. */
        ok = ok && ab_target_make(&r->ao_raw, r->hw, r->hh, GL_R8, GL_RED, GL_UNSIGNED_BYTE,
                                  GL_LINEAR, "SSAO", err);
        ok = ok && ab_target_make(&r->ao, r->hw, r->hh, GL_R8, GL_RED, GL_UNSIGNED_BYTE, GL_LINEAR,
                                  "SSAO blur", err);
    }
    if (fx & AB_FX_GOD_RAYS) {
        ok = ok && (r->p_rmask = ab_gl_program("rays_mask", NULL, err)) != 0;
        ok = ok && (r->p_rblur = ab_gl_program("rays_blur", NULL, err)) != 0;
        ok = ok && ab_target_make(&r->mask, r->hw, r->hh, GL_RGBA16F, GL_RGBA, GL_HALF_FLOAT,
                                  GL_LINEAR, "god-ray mask", err);
        ok = ok && ab_target_make(&r->rays, r->hw, r->hh, GL_RGBA16F, GL_RGBA, GL_HALF_FLOAT,
                                  GL_LINEAR, "god rays", err);
    }
    /* Motion blur is a gather inside the composite. */
    ok = ok && (r->p_comp = ab_gl_program("composite",
                                          (fx & AB_FX_MOTION_BLUR) ? "#define AB_MOTION_BLUR 1\n"
                                                                   : NULL,
                                          err)) != 0;
    if (fx & AB_FX_BLOOM) {
        ok = ok && (r->p_bright = ab_gl_program("bloom_bright", NULL, err)) != 0;
        ok = ok && (r->p_gauss = ab_gl_program("blur_gauss", NULL, err)) != 0;
        int qw = (r->w + 3) / 4, qh = (r->h + 3) / 4;
        ok = ok && ab_target_make(&r->bloom_a, qw, qh, GL_RGBA16F, GL_RGBA, GL_HALF_FLOAT,
                                  GL_LINEAR, "bloom", err);
        ok = ok && ab_target_make(&r->bloom_b, qw, qh, GL_RGBA16F, GL_RGBA, GL_HALF_FLOAT,
                                  GL_LINEAR, "bloom blur", err);
    }
    return ok;
}

void ab_post_free(ab_renderer *r)
{
    GLuint progs[] = {r->p_ssao, r->p_ssao_z, r->p_blur4, r->p_rmask, r->p_rblur,
                      r->p_comp, r->p_bright, r->p_gauss};
    for (size_t i = 0; i < sizeof progs / sizeof progs[0]; i++)
        if (progs[i])
            glDeleteProgram(progs[i]);
    ab_target *ts[] = {&r->ao_z, &r->ao_raw, &r->ao, &r->mask, &r->rays, &r->bloom_a,
                       &r->bloom_b};
    for (size_t i = 0; i < sizeof ts / sizeof ts[0]; i++)
        ab_target_free(ts[i]);
}

GLuint ab_post_ssao(ab_renderer *r, const ab_frame *f)
{
    GLuint p = r->p_ssao_z;
    glUseProgram(p);
    ab_bind_tex(p, "u_depth", 0, GL_TEXTURE_2D, r->t_depth);
    ab_um4(p, "u_inv_proj", f->view.inv_proj);
    ab_fullscreen(r, p, r->ao_z.fb, r->hw, r->hh);
    p = r->p_ssao;
    glUseProgram(p);
    ab_bind_tex(p, "u_view_z", 2, GL_TEXTURE_2D, r->ao_z.tex);
    ab_bind_tex(p, "u_depth", 0, GL_TEXTURE_2D, r->t_depth);
    ab_bind_tex(p, "u_normal", 1, GL_TEXTURE_2D, r->t_normal);
    ab_um4(p, "u_proj", f->view.proj);
    ab_um4(p, "u_inv_proj", f->view.inv_proj);
    ab_um4(p, "u_view", f->view.view);
    glUniform3fv(glGetUniformLocation(p, "u_kernel"), SSAO_SAMPLES, &r->ssao_kernel[0][0]);
    glUniform3fv(glGetUniformLocation(p, "u_rot"), 16, &r->ssao_rot[0][0]);
    double scale = f->scale > 0 ? f->scale : 1.0;
    ab_u1f(p, "u_radius", (float)(SSAO_RADIUS * scale));
    ab_u1f(p, "u_bias", (float)(SSAO_BIAS * scale));
    ab_u1f(p, "u_power", SSAO_POWER);
    ab_fullscreen(r, p, r->ao_raw.fb, r->hw, r->hh);
    glUseProgram(r->p_blur4);
    ab_bind_tex(r->p_blur4, "u_src", 0, GL_TEXTURE_2D, r->ao_raw.tex);
    ab_fullscreen(r, r->p_blur4, r->ao.fb, r->hw, r->hh);
    return r->ao.tex;
}

/* God rays into r->rays; returns the texture to composite (black when the
 * sun is behind the camera). */
static GLuint god_rays(ab_renderer *r, const ab_frame *f)
{
    double facing = ab_v3_dot(f->view.forward, f->light.sun_dir);
    double sx, sy;
    if (!(facing > 0) || !ab_view_project_dir(&f->view, f->light.sun_dir, &sx, &sy))
        return r->t_black;
    GLuint p = r->p_rmask;
    glUseProgram(p);
    ab_bind_tex(p, "u_depth", 0, GL_TEXTURE_2D, r->t_depth);
    ab_um4(p, "u_inv_viewproj", f->view.inv_viewproj);
    ab_u3v(p, "u_eye", f->view.eye);
    ab_u3v(p, "u_sun_dir", f->light.sun_dir);
    ab_u3f(p, "u_sun_color", f->light.sun_color);
    ab_u1f(p, "u_sun_cos", (float)cos(f->light.sun_radius_deg * AB_DEG2RAD));
    ab_fullscreen(r, p, r->mask.fb, r->hw, r->hh);
    p = r->p_rblur;
    glUseProgram(p);
    ab_bind_tex(p, "u_mask", 0, GL_TEXTURE_2D, r->mask.tex);
    ab_u2f(p, "u_sun_uv", (float)(sx / r->w), (float)(1.0 - sy / r->h));
    ab_u1f(p, "u_density", RAYS_DENSITY);
    ab_u1f(p, "u_decay", RAYS_DECAY);
    /* Fade in as the sun comes in front of the camera. */
    double fade = facing >= 0.5 ? 1.0 : facing / 0.5;
    ab_u1f(p, "u_strength", (float)(RAYS_STRENGTH * fade * fade));
    ab_fullscreen(r, p, r->rays.fb, r->hw, r->hh);
    return r->rays.tex;
}

static GLuint bloom(ab_renderer *r, GLuint src)
{
    GLuint p = r->p_bright;
    glUseProgram(p);
    ab_bind_tex(p, "u_color", 0, GL_TEXTURE_2D, src);
    ab_u1f(p, "u_threshold", AB_BLOOM_THRESHOLD);
    ab_fullscreen(r, p, r->bloom_a.fb, r->bloom_a.w, r->bloom_a.h);
    p = r->p_gauss;
    glUseProgram(p);
    glUniform1fv(glGetUniformLocation(p, "u_weight"), BLOOM_RADIUS + 1, r->gauss);
    ab_bind_tex(p, "u_src", 0, GL_TEXTURE_2D, r->bloom_a.tex);
    glUniform2i(glGetUniformLocation(p, "u_dir"), 1, 0);
    ab_fullscreen(r, p, r->bloom_b.fb, r->bloom_b.w, r->bloom_b.h);
    ab_bind_tex(p, "u_src", 0, GL_TEXTURE_2D, r->bloom_b.tex);
    glUniform2i(glGetUniformLocation(p, "u_dir"), 0, 1);
    ab_fullscreen(r, p, r->bloom_a.fb, r->bloom_a.w, r->bloom_a.h);
    return r->bloom_a.tex;
}

/* The composite into fb_final: the LDR attachment, or (hdr) the HDR one.
 * Its inputs and uniforms stay as the frame left them, so drawing it again
 * after the frame gives the same pixels. */
void ab_post_composite(ab_renderer *r, bool hdr)
{
    GLuint p = r->p_comp;
    glUseProgram(p);
    ab_bind_tex(p, "u_color", 0, GL_TEXTURE_2D, r->hdr.tex);
    ab_bind_tex(p, "u_bloom", 1, GL_TEXTURE_2D, r->comp_bloom);
    ab_bind_tex(p, "u_rays", 2, GL_TEXTURE_2D, r->comp_rays);
    if (r->s.effects & AB_FX_MOTION_BLUR) {
        ab_bind_tex(p, "u_velocity", 3, GL_TEXTURE_2D, r->t_velocity);
        ab_bind_tex(p, "u_depth", 4, GL_TEXTURE_2D, r->t_depth);
    }
    glBindFramebuffer(GL_FRAMEBUFFER, r->fb_final);
    const GLenum ldr[2] = {GL_NONE, GL_COLOR_ATTACHMENT1}, hdrb[2] = {GL_COLOR_ATTACHMENT0, GL_NONE};
    glDrawBuffers(2, hdr ? hdrb : ldr);
    ab_fullscreen(r, p, r->fb_final, r->w, r->h);
}

void ab_post_finish(ab_renderer *r, const ab_frame *f, double *t0)
{
    unsigned fx = r->s.effects;
    GLuint rays = r->t_black, bl = r->t_black;
    if (fx & AB_FX_GOD_RAYS)
        rays = god_rays(r, f);
    ab_pass_end(r, AB_PASS_GOD_RAYS, t0);
    /* Bloom picks up the scene before motion blur (the composite blurs). */
    if (fx & AB_FX_BLOOM)
        bl = bloom(r, r->hdr.tex);
    ab_pass_end(r, AB_PASS_BLOOM, t0);
    r->comp_bloom = bl;
    r->comp_rays = rays;
    GLuint p = r->p_comp;
    glUseProgram(p);
    ab_u1f(p, "u_bloom_strength", BLOOM_STRENGTH);
    ab_u1f(p, "u_exposure", r->s.exposure);
    if (fx & AB_FX_MOTION_BLUR) {
        ab_um4(p, "u_inv_viewproj", f->view.inv_viewproj);
        ab_um4(p, "u_prev_viewproj", f->prev_view.viewproj);
        ab_u3v(p, "u_eye", f->view.eye);
        ab_u1f(p, "u_shutter", AB_MOTION_SHUTTER);
        ab_u1f(p, "u_max_px", AB_MOTION_MAX_PX);
    }
    ab_post_composite(r, false);
    ab_pass_end(r, AB_PASS_COMPOSITE, t0);
}
