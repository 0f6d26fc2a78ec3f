#include "render/pipeline.h"

#include <stddef.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "core/arena.h"

/* ---- options ------------------------------------------------------------ */

static bool parse_list(const char *s, const char *const *names, const unsigned *bits, int n,
                       unsigned *out, char *bad, size_t badlen)
{
    *out = 0;
    if (bad && badlen)
        bad[0] = '\0';
    if (!s || !*s)
        return false;
    const char *p = s;
    for (;;) {
        const char *comma = strchr(p, ',');
        size_t len = comma ? (size_t)(comma - p) : strlen(p);
        int k;
        for (k = 0; k < n; k++)
            if (strlen(names[k]) == len && strncmp(names[k], p, len) == 0)
                break;
        if (k == n) {
            if (bad && badlen)
                snprintf(bad, badlen, "%.*s", (int)len, p);
            return false;
        }
        *out |= bits[k];
        if (!comma)
            return true;
        p = comma + 1;
    }
}

bool ab_fx_parse(const char *s, unsigned *out, char *bad, size_t badlen)
{
    if (s && strcmp(s, "all") == 0) {
        *out = AB_FX_ALL;
        return true;
    }
    if (s && strcmp(s, "none") == 0) {
        *out = 0;
        return true;
    }
    static const char *const names[] = {"shadows", "ssao", "bloom", "motion-blur", "god-rays"};
    static const unsigned bits[] = {AB_FX_SHADOWS, AB_FX_SSAO, AB_FX_BLOOM, AB_FX_MOTION_BLUR,
                                    AB_FX_GOD_RAYS};
    return parse_list(s, names, bits, 5, out, bad, badlen);
}

bool ab_aov_parse(const char *s, unsigned *out, char *bad, size_t badlen)
{
    if (s && strcmp(s, "none") == 0) {
        *out = 0;
        return true;
    }
    static const char *const names[] = {"depth", "normal", "velocity"};
    static const unsigned bits[] = {AB_AOV_DEPTH, AB_AOV_NORMAL, AB_AOV_VELOCITY};
    return parse_list(s, names, bits, 3, out, bad, badlen);
}

const char *ab_pass_name(ab_pass p)
{
    static const char *const names[AB_PASS_COUNT] = {
        "shadow", "gbuffer", "ssao", "light", "god-rays", "motion-blur", "bloom", "composite",
        "readback"};
    return (unsigned)p < AB_PASS_COUNT ? names[p] : "?";
}

ab_lighting ab_lighting_default(void)
{
    ab_lighting l;
    memset(&l, 0, sizeof l);
    l.sun_dir = ab_v3_norm_or(ab_v3_make(0.5, 0.7, 0.5), ab_v3_make(0, 1, 0));
    const float sun[3] = {1.35f, 1.28f, 1.17f};
    const float sky[3] = {0.22f, 0.26f, 0.34f};
    const float ground[3] = {0.12f, 0.11f, 0.10f};
    const float zen[3] = {0.28f, 0.45f, 0.85f};
    const float hor[3] = {0.80f, 0.88f, 1.00f};
    memcpy(l.sun_color, sun, sizeof sun);
    memcpy(l.sky_ambient, sky, sizeof sky);
    memcpy(l.ground_ambient, ground, sizeof ground);
    memcpy(l.zenith, zen, sizeof zen);
    memcpy(l.horizon, hor, sizeof hor);
    l.sun_radiance = 30.0f;
    l.sun_radius_deg = 1.5f;
    return l;
}

/* ---- small GL helpers ----------------------------------------------------- */

void ab_u1i(GLuint p, const char *name, int v) { glUniform1i(glGetUniformLocation(p, name), v); }
void ab_u1f(GLuint p, const char *name, float v) { glUniform1f(glGetUniformLocation(p, name), v); }
void ab_u2f(GLuint p, const char *name, float x, float y)
{
    glUniform2f(glGetUniformLocation(p, name), x, y);
}
void ab_u3f(GLuint p, const char *name, const float v[3])
{
    glUniform3fv(glGetUniformLocation(p, name), 1, v);
}
void ab_u3v(GLuint p, const char *name, ab_v3 v)
{
    glUniform3f(glGetUniformLocation(p, name), (float)v.x, (float)v.y, (float)v.z);
}
void ab_um4(GLuint p, const char *name, const double m[16])
{
    float f[16];
    ab_m4_to_float(m, f);
    glUniformMatrix4fv(glGetUniformLocation(p, name), 1, GL_FALSE, f);
}
void ab_bind_tex(GLuint p, const char *name, int unit, GLenum target, GLuint tex)
{
    glActiveTexture(GL_TEXTURE0 + (GLenum)unit);
    glBindTexture(target, tex);
    glUniform1i(glGetUniformLocation(p, name), unit);
}

void ab_fullscreen(ab_renderer *r, GLuint p, GLuint fb, int w, int h)
{
    glBindFramebuffer(GL_FRAMEBUFFER, fb);
    glViewport(0, 0, w, h);
    glUseProgram(p);
    glBindVertexArray(r->vao_empty);
    glDrawArrays(GL_TRIANGLES, 0, 3);
}

double ab_now_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec * 1e3 + (double)ts.tv_nsec * 1e-6;
}

double ab_cpu_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return (double)ts.tv_sec * 1e3 + (double)ts.tv_nsec * 1e-6;
}

void ab_pass_end(ab_renderer *r, ab_pass pass, double *t0)
{
    if (!r->s.timing)
        return;
    glFinish();
    double t = ab_now_ms(), c = ab_cpu_ms();
    r->times[pass] += t - *t0;
    r->cpu[pass] += c - r->cpu0;
    *t0 = t;
    r->cpu0 = c;
}

bool ab_target_make(ab_target *t, int w, int h, GLenum internal, GLenum format, GLenum type,
                    GLenum filter, const char *what, ab_err *err)
{
    t->w = w;
    t->h = h;
    t->tex = ab_gl_texture(w, h, internal, format, type, filter);
    t->fb = ab_gl_framebuffer(&t->tex, 1, 0, what, err);
    return t->fb != 0;
}

void ab_target_free(ab_target *t)
{
    if (t->fb)
        glDeleteFramebuffers(1, &t->fb);
    if (t->tex)
        glDeleteTextures(1, &t->tex);
    memset(t, 0, sizeof *t);
}

/* ---- creation --------------------------------------------------------------- */

static GLuint tex1x1(GLenum internal, GLenum format, GLenum type, const void *px)
{
    GLuint t = ab_gl_texture(1, 1, internal, format, type, GL_NEAREST);
    glBindTexture(GL_TEXTURE_2D, t);
    glTexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, 1, 1, format, type, px);
    glBindTexture(GL_TEXTURE_2D, 0);
    return t;
}

static void shadow_compare(GLuint t)
{
    glBindTexture(GL_TEXTURE_2D, t);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_COMPARE_MODE, GL_COMPARE_REF_TO_TEXTURE);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_COMPARE_FUNC, GL_LEQUAL);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glBindTexture(GL_TEXTURE_2D, 0);
}

ab_renderer *ab_renderer_create(const ab_render_settings *s, ab_err *err)
{
    if (s->width < 1 || s->height < 1 || s->width > AB_RENDER_MAX_SIDE ||
        s->height > AB_RENDER_MAX_SIDE) {
        ab_err_set(err, AB_E_LIMIT, NULL, 0, 0, "image size %dx%d is outside 1..%d on each side",
                   s->width, s->height, AB_RENDER_MAX_SIDE);
        return NULL;
    }
    ab_renderer *r = ab_mem_alloc(sizeof *r);
    if (!r) {
        ab_err_set(err, AB_E_NOMEM, NULL, 0, 0, "out of memory for the renderer");
        return NULL;
    }
    memset(r, 0, sizeof *r);
    r->s = *s;
    if (!(r->s.exposure > 0) || !isfinite(r->s.exposure))
        r->s.exposure = 1.0f;
    if (r->s.shadow_size <= 0)
        r->s.shadow_size = AB_SHADOW_SIZE;
    r->w = s->width;
    r->h = s->height;
    r->hw = (s->width + 1) / 2;
    r->hh = (s->height + 1) / 2;
    if (!ab_gl_init(&r->gl, err)) {
        ab_mem_free(r);
        return NULL;
    }
    unsigned fx = r->s.effects;
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    glGenVertexArrays(1, &r->vao_empty);
    glGenBuffers(1, &r->joint_buf);
    glGenTextures(1, &r->joint_tex);

    /* G-buffer */
    r->t_albedo = ab_gl_texture(r->w, r->h, GL_RGBA8, GL_RGBA, GL_UNSIGNED_BYTE, GL_NEAREST);
    r->t_normal = ab_gl_texture(r->w, r->h, GL_RGBA16F, GL_RGBA, GL_HALF_FLOAT, GL_NEAREST);
    r->t_velocity = ab_gl_texture(r->w, r->h, GL_RG16F, GL_RG, GL_HALF_FLOAT, GL_NEAREST);
    r->t_depth = ab_gl_texture(r->w, r->h, GL_DEPTH_COMPONENT32F, GL_DEPTH_COMPONENT, GL_FLOAT,
                               GL_NEAREST);
    GLuint gcol[3] = {r->t_albedo, r->t_normal, r->t_velocity};
    bool ok = (r->fb_gbuf = ab_gl_framebuffer(gcol, 3, r->t_depth, "the G-buffer", err)) != 0;

    /* Shadow map */
    if (ok && (fx & AB_FX_SHADOWS)) {
        r->shadow_size = r->s.shadow_size;
        r->t_shadow = ab_gl_texture(r->shadow_size, r->shadow_size, GL_DEPTH_COMPONENT32F,
                                    GL_DEPTH_COMPONENT, GL_FLOAT, GL_LINEAR);
        ok = (r->fb_shadow = ab_gl_framebuffer(NULL, 0, r->t_shadow, "the shadow map", err)) != 0;
    } else if (ok) {
        const float far = 1.0f;
        r->shadow_size = 1;
        r->t_shadow = tex1x1(GL_DEPTH_COMPONENT32F, GL_DEPTH_COMPONENT, GL_FLOAT, &far);
    }
    if (ok)
        shadow_compare(r->t_shadow);

    const float white[4] = {1, 1, 1, 1}, black[4] = {0, 0, 0, 0};
    r->t_white = tex1x1(GL_RGBA16F, GL_RGBA, GL_FLOAT, white);
    r->t_black = tex1x1(GL_RGBA16F, GL_RGBA, GL_FLOAT, black);

    if (ok)
        ok = ab_target_make(&r->hdr, r->w, r->h, GL_RGBA16F, GL_RGBA, GL_HALF_FLOAT, GL_LINEAR,
                            "the lighting target", err);
    if (ok) {
        r->t_final_hdr = ab_gl_texture(r->w, r->h, GL_RGBA16F, GL_RGBA, GL_HALF_FLOAT, GL_NEAREST);
        r->t_ldr = ab_gl_texture(r->w, r->h, GL_RGBA8, GL_RGBA, GL_UNSIGNED_BYTE, GL_NEAREST);
        GLuint fcol[2] = {r->t_final_hdr, r->t_ldr};
        ok = (r->fb_final = ab_gl_framebuffer(fcol, 2, 0, "the final image", err)) != 0;
    }

    /* Programs: the ones every frame needs, then the effects'. */
    if (ok)
        ok = (r->p_gbuf = ab_gl_program("gbuffer", NULL, err)) != 0;
    if (ok)
        ok = (r->p_light = ab_gl_program("light", NULL, err)) != 0;
    if (ok && (fx & AB_FX_SHADOWS))
        ok = (r->p_shadow = ab_gl_program("shadow", NULL, err)) != 0;
    if (ok)
        ok = ab_post_init(r, err);
    if (ok)
        ok = ab_gl_check(err, "creating the render targets");
    if (!ok) {
        ab_err_context(err, "setting up the renderer (%dx%d)", r->w, r->h);
        ab_renderer_destroy(r);
        return NULL;
    }
    return r;
}

void ab_renderer_destroy(ab_renderer *r)
{
    if (!r)
        return;
    if (r->gl.ctx) {
        ab_post_free(r);
        for (int i = 0; i < r->nmeshes; i++) {
            glDeleteVertexArrays(1, &r->meshes[i].vao);
            glDeleteBuffers(1, &r->meshes[i].vbo);
            glDeleteBuffers(1, &r->meshes[i].ibo);
        }
        GLuint progs[] = {r->p_gbuf, r->p_shadow, r->p_light};
        for (size_t i = 0; i < sizeof progs / sizeof progs[0]; i++)
            if (progs[i])
                glDeleteProgram(progs[i]);
        GLuint fbs[] = {r->fb_gbuf, r->fb_shadow, r->fb_final};
        for (size_t i = 0; i < sizeof fbs / sizeof fbs[0]; i++)
            if (fbs[i])
                glDeleteFramebuffers(1, &fbs[i]);
        GLuint texs[] = {r->t_albedo, r->t_normal,    r->t_velocity, r->t_depth, r->t_shadow,
                         r->t_white,  r->t_black,     r->t_final_hdr, r->t_ldr,  r->joint_tex};
        for (size_t i = 0; i < sizeof texs / sizeof texs[0]; i++)
            if (texs[i])
                glDeleteTextures(1, &texs[i]);
        ab_target_free(&r->hdr);
        glDeleteBuffers(1, &r->joint_buf);
        glDeleteVertexArrays(1, &r->vao_empty);
        ab_gl_free(&r->gl);
    }
    ab_mem_free(r->meshes);
    ab_mem_free(r);
}

const char *ab_renderer_name(const ab_renderer *r) { return r->gl.renderer; }
const char *ab_renderer_version(const ab_renderer *r) { return r->gl.version; }

const double *ab_renderer_timings(const ab_renderer *r) { return r->times; }
const double *ab_renderer_cpu_timings(const ab_renderer *r) { return r->cpu; }

int ab_renderer_add_mesh(ab_renderer *r, const ab_mesh *m, ab_err *err)
{
    if (m->nv == 0 || m->ni == 0) {
        ab_err_set(err, AB_E_USAGE, NULL, 0, 0, "empty mesh");
        return -1;
    }
    if (r->nmeshes == r->cap_meshes) {
        int nc = r->cap_meshes ? r->cap_meshes * 2 : 8;
        ab_gpu_mesh *nm = ab_mem_realloc(r->meshes, (size_t)nc * sizeof *nm);
        if (!nm) {
            ab_err_set(err, AB_E_NOMEM, NULL, 0, 0, "out of memory for meshes");
            return -1;
        }
        r->meshes = nm;
        r->cap_meshes = nc;
    }
    ab_gpu_mesh *g = &r->meshes[r->nmeshes];
    memset(g, 0, sizeof *g);
    glGenVertexArrays(1, &g->vao);
    glGenBuffers(1, &g->vbo);
    glGenBuffers(1, &g->ibo);
    glBindVertexArray(g->vao);
    glBindBuffer(GL_ARRAY_BUFFER, g->vbo);
    glBufferData(GL_ARRAY_BUFFER, (GLsizeiptr)(m->nv * sizeof(ab_vertex)), m->v, GL_STATIC_DRAW);
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, g->ibo);
    glBufferData(GL_ELEMENT_ARRAY_BUFFER, (GLsizeiptr)(m->ni * sizeof(uint32_t)), m->idx,
                 GL_STATIC_DRAW);
    GLsizei st = (GLsizei)sizeof(ab_vertex);
    glEnableVertexAttribArray(0);
    glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, st, (void *)offsetof(ab_vertex, pos));
    glEnableVertexAttribArray(1);
    glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, st, (void *)offsetof(ab_vertex, nrm));
    glEnableVertexAttribArray(2);
    glVertexAttribPointer(2, 4, GL_FLOAT, GL_FALSE, st, (void *)offsetof(ab_vertex, color));
    glEnableVertexAttribArray(3);
    glVertexAttribIPointer(3, 4, GL_UNSIGNED_SHORT, st, (void *)offsetof(ab_vertex, joint));
    glEnableVertexAttribArray(4);
    glVertexAttribPointer(4, 4, GL_FLOAT, GL_FALSE, st, (void *)offsetof(ab_vertex, weight));
    glBindVertexArray(0);
    g->count = (GLsizei)m->ni;
    if (!ab_gl_check(err, "uploading a mesh")) {
        glDeleteVertexArrays(1, &g->vao);
        glDeleteBuffers(1, &g->vbo);
        glDeleteBuffers(1, &g->ibo);
        return -1;
    }
    return r->nmeshes++;
}

/* ---- one frame --------------------------------------------------------------- */

/* Current and previous matrix sets into the buffer texture; matrix 0 of
 * each set becomes the identity. */
static bool upload_joints(ab_renderer *r, const ab_frame *f, ab_err *err)
{
    int n = f->nmatrices > 0 ? f->nmatrices : 1;
    size_t bytes = (size_t)n * 2 * 16 * sizeof(float);
    float *buf = ab_mem_alloc(bytes);
    if (!buf)
        return ab_err_set(err, AB_E_NOMEM, NULL, 0, 0, "out of memory for joint matrices");
    for (int set = 0; set < 2; set++) {
        const float *src = set == 0 || !f->prev_matrices ? f->matrices : f->prev_matrices;
        float *dst = buf + (size_t)set * (size_t)n * 16;
        if (src && f->nmatrices > 0)
            memcpy(dst, src, (size_t)n * 16 * sizeof(float));
        memset(dst, 0, 16 * sizeof(float));
        dst[0] = dst[5] = dst[10] = dst[15] = 1.0f;
    }
    glBindBuffer(GL_TEXTURE_BUFFER, r->joint_buf);
    if (bytes > r->joint_cap) {
        glBufferData(GL_TEXTURE_BUFFER, (GLsizeiptr)bytes, buf, GL_STREAM_DRAW);
        r->joint_cap = bytes;
    } else {
        glBufferSubData(GL_TEXTURE_BUFFER, 0, (GLsizeiptr)bytes, buf);
    }
    glBindTexture(GL_TEXTURE_BUFFER, r->joint_tex);
    glTexBuffer(GL_TEXTURE_BUFFER, GL_RGBA32F, r->joint_buf);
    glBindBuffer(GL_TEXTURE_BUFFER, 0);
    ab_mem_free(buf);
    return ab_gl_check(err, "uploading joint matrices");
}

static void draw_meshes(ab_renderer *r, GLuint p, const ab_frame *f, bool shadow_pass)
{
    int n = f->nmatrices > 0 ? f->nmatrices : 1;
    for (int i = 0; i < f->ndraws; i++) {
        const ab_draw *d = &f->draws[i];
        if (d->mesh < 0 || d->mesh >= r->nmeshes || (shadow_pass && !d->casts_shadow))
            continue;
        ab_u1i(p, "u_base", d->base);
        ab_u1i(p, "u_prev_base", n + d->base);
        glBindVertexArray(r->meshes[d->mesh].vao);
        glDrawElements(GL_TRIANGLES, r->meshes[d->mesh].count, GL_UNSIGNED_INT, 0);
    }
    glBindVertexArray(0);
}

static void pass_shadow(ab_renderer *r, const ab_frame *f, ab_view *sun)
{
    ab_view_sun(f->light.sun_dir, f->shadow_center, f->shadow_radius, sun);
    if (!(r->s.effects & AB_FX_SHADOWS))
        return;
    glBindFramebuffer(GL_FRAMEBUFFER, r->fb_shadow);
    glViewport(0, 0, r->shadow_size, r->shadow_size);
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LESS);
    glDepthMask(GL_TRUE);
    glClearDepth(1.0);
    glClear(GL_DEPTH_BUFFER_BIT);
    glEnable(GL_POLYGON_OFFSET_FILL);
    glPolygonOffset(2.0f, 4.0f);
    glUseProgram(r->p_shadow);
    ab_bind_tex(r->p_shadow, "u_joints", 0, GL_TEXTURE_BUFFER, r->joint_tex);
    ab_um4(r->p_shadow, "u_viewproj", sun->viewproj);
    draw_meshes(r, r->p_shadow, f, true);
    glDisable(GL_POLYGON_OFFSET_FILL);
    glDisable(GL_DEPTH_TEST);
}

static void pass_gbuffer(ab_renderer *r, const ab_frame *f)
{
    glBindFramebuffer(GL_FRAMEBUFFER, r->fb_gbuf);
    glViewport(0, 0, r->w, r->h);
    const float zero[4] = {0, 0, 0, 0};
    glClearBufferfv(GL_COLOR, 0, zero);
    glClearBufferfv(GL_COLOR, 1, zero);
    glClearBufferfv(GL_COLOR, 2, zero);
    glDepthMask(GL_TRUE);
    glClearDepth(1.0);
    glClear(GL_DEPTH_BUFFER_BIT);
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LESS);
    glUseProgram(r->p_gbuf);
    ab_bind_tex(r->p_gbuf, "u_joints", 0, GL_TEXTURE_BUFFER, r->joint_tex);
    ab_um4(r->p_gbuf, "u_viewproj", f->view.viewproj);
    ab_um4(r->p_gbuf, "u_prev_viewproj", f->prev_view.viewproj);
    ab_u2f(r->p_gbuf, "u_size", (float)r->w, (float)r->h);
    double cell = f->checker_size > 0 ? f->checker_size : 1.0;
    ab_u1f(r->p_gbuf, "u_checker_size", (float)cell);
    /* The checker stays fixed in the world: positions come relative to
     * f->origin, so its pattern (two cells a period) starts where the
     * origin falls in it, worked out in double. */
    ab_u2f(r->p_gbuf, "u_checker_offset", (float)fmod(f->origin.x / cell, 2.0),
           (float)fmod(f->origin.z / cell, 2.0));
    draw_meshes(r, r->p_gbuf, f, false);
    glDisable(GL_DEPTH_TEST);
}

static void pass_light(ab_renderer *r, const ab_frame *f, const ab_view *sun, GLuint ao)
{
    GLuint p = r->p_light;
    glUseProgram(p);
    ab_bind_tex(p, "u_albedo", 0, GL_TEXTURE_2D, r->t_albedo);
    ab_bind_tex(p, "u_normal", 1, GL_TEXTURE_2D, r->t_normal);
    ab_bind_tex(p, "u_depth", 2, GL_TEXTURE_2D, r->t_depth);
    ab_bind_tex(p, "u_ao", 3, GL_TEXTURE_2D, ao);
    ab_bind_tex(p, "u_shadow", 4, GL_TEXTURE_2D, r->t_shadow);
    ab_um4(p, "u_inv_viewproj", f->view.inv_viewproj);
    double ident[16];
    ab_m4_identity(ident);
    ab_um4(p, "u_light_viewproj", (r->s.effects & AB_FX_SHADOWS) ? sun->viewproj : ident);
    ab_u3v(p, "u_eye", f->view.eye);
    ab_u3v(p, "u_sun_dir", f->light.sun_dir);
    ab_u3f(p, "u_sun_color", f->light.sun_color);
    ab_u3f(p, "u_sky_ambient", f->light.sky_ambient);
    ab_u3f(p, "u_ground_ambient", f->light.ground_ambient);
    ab_u3f(p, "u_zenith", f->light.zenith);
    ab_u3f(p, "u_horizon", f->light.horizon);
    ab_u1f(p, "u_sun_cos", (float)cos(f->light.sun_radius_deg * AB_DEG2RAD));
    ab_u1f(p, "u_sun_radiance", f->light.sun_radiance);
    /* Normal offset of one and a half shadow texels. */
    double texel = 2.0 * (f->shadow_radius > 0 ? f->shadow_radius : 1.0) / r->shadow_size;
    ab_u1f(p, "u_shadow_bias", (float)(1.5 * texel));
    ab_u2f(p, "u_shadow_texel", 1.0f / (float)r->shadow_size, 1.0f / (float)r->shadow_size);
    ab_fullscreen(r, p, r->hdr.fb, r->w, r->h);
}

bool ab_renderer_draw(ab_renderer *r, const ab_frame *f, ab_err *err)
{
    memset(r->times, 0, sizeof r->times);
    memset(r->cpu, 0, sizeof r->cpu);
    if (!upload_joints(r, f, err))
        return false;
    double t0 = ab_now_ms();
    r->cpu0 = ab_cpu_ms();
    glDisable(GL_CULL_FACE);
    glDisable(GL_BLEND);
    ab_view sun;
    pass_shadow(r, f, &sun);
    ab_pass_end(r, AB_PASS_SHADOW, &t0);
    pass_gbuffer(r, f);
    ab_pass_end(r, AB_PASS_GBUFFER, &t0);
    GLuint ao = r->t_white;
    if (r->s.effects & AB_FX_SSAO)
        ao = ab_post_ssao(r, f);
    ab_pass_end(r, AB_PASS_SSAO, &t0);
    pass_light(r, f, &sun, ao);
    ab_pass_end(r, AB_PASS_LIGHT, &t0);
    ab_post_finish(r, f, &t0);
    r->view = f->view;
    r->drawn = true;
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    return ab_gl_check(err, "drawing a frame");
}

/* ---- readback --------------------------------------------------------------- */

bool ab_renderer_read_ldr(ab_renderer *r, ab_image8 *im, ab_err *err)
{
    double t0 = ab_now_ms();
    if (!ab_image8_init(im, r->w, r->h, 3, err))
        return false;
    size_t row = (size_t)r->w * 4;
    uint8_t *px = ab_mem_alloc(row * (size_t)r->h);
    if (!px) {
        ab_image8_free(im);
        return ab_err_set(err, AB_E_NOMEM, NULL, 0, 0, "out of memory reading the frame");
    }
    glBindFramebuffer(GL_READ_FRAMEBUFFER, r->fb_final);
    glReadBuffer(GL_COLOR_ATTACHMENT1);
    glReadPixels(0, 0, r->w, r->h, GL_RGBA, GL_UNSIGNED_BYTE, px);
    glBindFramebuffer(GL_READ_FRAMEBUFFER, 0);
    /* GL rows come bottom-up. */
    for (int y = 0; y < r->h; y++) {
        const uint8_t *s = px + (size_t)(r->h - 1 - y) * row;
        uint8_t *d = im->data + (size_t)y * (size_t)r->w * 3;
        for (int x = 0; x < r->w; x++) {
            d[x * 3 + 0] = s[x * 4 + 0];
            d[x * 3 + 1] = s[x * 4 + 1];
            d[x * 3 + 2] = s[x * 4 + 2];
        }
    }
    ab_mem_free(px);
    if (!ab_gl_check(err, "reading the frame")) {
        ab_image8_free(im);
        return false;
    }
    if (r->s.timing)
        r->times[AB_PASS_READBACK] += ab_now_ms() - t0;
    return true;
}

/* Reads `comps` half channels of attachment `att` of fb into the image's
 * channels ch[0..comps-1], flipping rows. */
static bool read_half(ab_renderer *r, GLuint fb, GLenum att, GLenum format, int comps,
                      ab_image *im, const int *ch, ab_err *err)
{
    size_t n = (size_t)r->w * (size_t)r->h;
    uint16_t *px = ab_mem_alloc(n * (size_t)comps * sizeof(uint16_t));
    if (!px)
        return ab_err_set(err, AB_E_NOMEM, NULL, 0, 0, "out of memory reading the frame");
    glBindFramebuffer(GL_READ_FRAMEBUFFER, fb);
    glReadBuffer(att);
    glReadPixels(0, 0, r->w, r->h, format, GL_HALF_FLOAT, px);
    glBindFramebuffer(GL_READ_FRAMEBUFFER, 0);
    for (int y = 0; y < r->h; y++) {
        const uint16_t *s = px + (size_t)(r->h - 1 - y) * (size_t)r->w * (size_t)comps;
        for (int c = 0; c < comps; c++) {
            uint16_t *d = (uint16_t *)im->ch[ch[c]].data + (size_t)y * (size_t)r->w;
            for (int x = 0; x < r->w; x++)
                d[x] = s[(size_t)x * (size_t)comps + (size_t)c];
        }
    }
    ab_mem_free(px);
    return ab_gl_check(err, "reading the HDR frame");
}

bool ab_renderer_read_hdr(ab_renderer *r, unsigned aovs, ab_image *im, ab_err *err)
{
    double t0 = ab_now_ms();
    if (!ab_image_init(im, r->w, r->h, err))
        return false;
    int rgba[4];
    const char *names[4] = {"R", "G", "B", "A"};
    for (int c = 0; c < 4; c++)
        if ((rgba[c] = ab_image_add(im, names[c], AB_PIX_HALF, err)) < 0)
            goto fail;
    /* A frame stores only the LDR image: the HDR one is drawn now. */
    if (r->drawn)
        ab_post_composite(r, true);
    if (!read_half(r, r->fb_final, GL_COLOR_ATTACHMENT0, GL_RGBA, 4, im, rgba, err))
        goto fail;
    if (aovs & AB_AOV_DEPTH) {
        int z = ab_image_add(im, "Z", AB_PIX_FLOAT, err);
        if (z < 0)
            goto fail;
        size_t n = (size_t)r->w * (size_t)r->h;
        float *px = ab_mem_alloc(n * sizeof(float));
        if (!px) {
            ab_err_set(err, AB_E_NOMEM, NULL, 0, 0, "out of memory reading depth");
            goto fail;
        }
        glBindFramebuffer(GL_READ_FRAMEBUFFER, r->fb_gbuf);
        glReadPixels(0, 0, r->w, r->h, GL_DEPTH_COMPONENT, GL_FLOAT, px);
        glBindFramebuffer(GL_READ_FRAMEBUFFER, 0);
        double zn = r->view.znear, zf = r->view.zfar;
        float *d = im->ch[z].data;
        for (int y = 0; y < r->h; y++)
            for (int x = 0; x < r->w; x++) {
                double v = px[(size_t)(r->h - 1 - y) * (size_t)r->w + (size_t)x];
                double ndc = 2.0 * v - 1.0;
                double den = zf + zn - ndc * (zf - zn);
                double lin = v >= 1.0 || !(den > 0) ? 1e10 : 2.0 * zn * zf / den;
                d[(size_t)y * (size_t)r->w + (size_t)x] = (float)lin;
            }
        ab_mem_free(px);
        if (!ab_gl_check(err, "reading depth"))
            goto fail;
    }
    if (aovs & AB_AOV_NORMAL) {
        int nc[4];
        const char *nn[3] = {"normal.X", "normal.Y", "normal.Z"};
        for (int c = 0; c < 3; c++)
            if ((nc[c] = ab_image_add(im, nn[c], AB_PIX_HALF, err)) < 0)
                goto fail;
        /* The fourth component (the coverage flag) is read and dropped. */
        nc[3] = -1;
        size_t n = (size_t)r->w * (size_t)r->h;
        uint16_t *px = ab_mem_alloc(n * 4 * sizeof(uint16_t));
        if (!px) {
            ab_err_set(err, AB_E_NOMEM, NULL, 0, 0, "out of memory reading normals");
            goto fail;
        }
        glBindFramebuffer(GL_READ_FRAMEBUFFER, r->fb_gbuf);
        glReadBuffer(GL_COLOR_ATTACHMENT1);
        glReadPixels(0, 0, r->w, r->h, GL_RGBA, GL_HALF_FLOAT, px);
        glBindFramebuffer(GL_READ_FRAMEBUFFER, 0);
        for (int y = 0; y < r->h; y++)
            for (int x = 0; x < r->w; x++)
                for (int c = 0; c < 3; c++)
                    ((uint16_t *)im->ch[nc[c]].data)[(size_t)y * (size_t)r->w + (size_t)x] =
                        px[((size_t)(r->h - 1 - y) * (size_t)r->w + (size_t)x) * 4 + (size_t)c];
        ab_mem_free(px);
        if (!ab_gl_check(err, "reading normals"))
            goto fail;
    }
    if (aovs & AB_AOV_VELOCITY) {
        int vc[2];
        if ((vc[0] = ab_image_add(im, "velocity.X", AB_PIX_HALF, err)) < 0 ||
            (vc[1] = ab_image_add(im, "velocity.Y", AB_PIX_HALF, err)) < 0)
            goto fail;
        if (!read_half(r, r->fb_gbuf, GL_COLOR_ATTACHMENT2, GL_RG, 2, im, vc, err))
            goto fail;
        /* GL's y points up, the image's down: negate (keeping zero +0). */
        uint16_t *vy = im->ch[vc[1]].data;
        for (size_t i = 0; i < (size_t)r->w * (size_t)r->h; i++)
            if (vy[i] & 0x7fff)
                vy[i] ^= 0x8000;
            else
                vy[i] = 0;
    }
    if (r->s.timing)
        r->times[AB_PASS_READBACK] += ab_now_ms() - t0;
    return true;
fail:
    ab_image_free(im);
    return false;
}
