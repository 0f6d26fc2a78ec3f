/* Internal to render/: the renderer's GL objects, shared by deferred.c
 * (targets, G-buffer, shadow map, lighting, readback) and post.c (SSAO,
 * god rays, motion blur, bloom, composite). */
#ifndef AB_RENDER_PIPELINE_H
#define AB_RENDER_PIPELINE_H

#include "render/deferred.h"
#include "render/gl.h"

typedef struct ab_gpu_mesh {
    GLuint vao, vbo, ibo;
    GLsizei count;
} ab_gpu_mesh;

/* A texture and the framebuffer that draws into it. */
typedef struct ab_target {
    GLuint tex, fb;
    int w, h;
} ab_target;

struct ab_renderer {
    ab_gl gl;
    ab_render_settings s;
    int w, h, hw, hh; /* full and half resolution */
    GLuint vao_empty;
    ab_gpu_mesh *meshes;
    int nmeshes, cap_meshes;
    GLuint joint_buf, joint_tex;
    size_t joint_cap; /* bytes */
    /* G-buffer */
    GLuint t_albedo, t_normal, t_velocity, t_depth, fb_gbuf;
    /* shadow map (a 1x1 far-depth stand-in when shadows are off) */
    GLuint t_shadow, fb_shadow;
    int shadow_size;
    ab_target ao_z, ao_raw, ao; /* SSAO: view depth, occlusion, blurred */
    ab_target hdr;       /* lighting output */
    ab_target mask, rays;
    ab_target bloom_a, bloom_b;
    GLuint t_final_hdr, t_ldr, fb_final;
    GLuint comp_bloom, comp_rays; /* the composite's inputs of the last frame */
    GLuint t_white, t_black;
    GLuint p_gbuf, p_shadow, p_ssao, p_ssao_z, p_blur4, p_light, p_rmask, p_rblur, p_bright,
        p_gauss, p_comp;
    float ssao_kernel[16][3], ssao_rot[16][3];
    float gauss[9];
    double times[AB_PASS_COUNT], cpu[AB_PASS_COUNT];
    double cpu0;
    ab_view view; /* of the last frame drawn, for the depth AOV */
    bool drawn;
};

/* Uniform setters by name (a missing uniform is ignored, as GL does). */
void ab_u1i(GLuint p, const char *name, int v);
void ab_u1f(GLuint p, const char *name, float v);
void ab_u2f(GLuint p, const char *name, float x, float y);
void ab_u3f(GLuint p, const char *name, const float v[3]);
void ab_u3v(GLuint p, const char *name, ab_v3 v);
void ab_um4(GLuint p, const char *name, const double m[16]);
void ab_bind_tex(GLuint p, const char *name, int unit, GLenum target, GLuint tex);
/* Binds fb, sets the viewport and draws the fullscreen triangle with p. */
void ab_fullscreen(ab_renderer *r, GLuint p, GLuint fb, int w, int h);
/* glFinish and the time since *t0 into times[pass] (when timing), then
 * restarts the clock. */
void ab_pass_end(ab_renderer *r, ab_pass pass, double *t0);
double ab_now_ms(void);
double ab_cpu_ms(void);

bool ab_target_make(ab_target *t, int w, int h, GLenum internal, GLenum format, GLenum type,
                    GLenum filter, const char *what, ab_err *err);
void ab_target_free(ab_target *t);

/* post.c */
bool ab_post_init(ab_renderer *r, ab_err *err);
void ab_post_free(ab_renderer *r);
/* SSAO into r->ao (returns the AO texture to light with). */
GLuint ab_post_ssao(ab_renderer *r, const ab_frame *f);
/* Everything after lighting, ending in the LDR image of fb_final. */
void ab_post_finish(ab_renderer *r, const ab_frame *f, double *t0);
/* Draws the last frame's composite into fb_final's LDR attachment, or with
 * hdr into its HDR one (which a frame leaves unwritten). */
void ab_post_composite(ab_renderer *r, bool hdr);

#endif
