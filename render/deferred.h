/* The deferred renderer: one frame = these passes, in order
 *
 *   shadow       depth from the sun into a square shadow map     (shadows)
 *   gbuffer      albedo RGBA8, world normal RGBA16F, velocity RG16F
 *                (pixels, this frame minus the previous), depth 32F
 *   ssao         hemisphere occlusion at half resolution (8 samples of a
 *                half-resolution view depth) + 4x4 blur, R8     (ssao)
 *   light        sun * shadow + hemispheric ambient * AO; the sky with the
 *                sun disk where there is no geometry; HDR RGBA16F
 *   god-rays     sky-around-the-sun mask and a radial blur toward the sun,
 *                half resolution                                   (god-rays)
 *   bloom        the part of the lit scene above AB_BLOOM_THRESHOLD, at
 *                quarter resolution, Gaussian-blurred              (bloom)
 *   composite    HDR = motion-blurred scene (a gather along each pixel's
 *                velocity, one tap per pixel of streak up to 8: motion-blur)
 *                + bloom + rays; LDR = sRGB(filmic(HDR * exposure)) (this
 *                goes to PNG). A frame stores only the LDR image; reading
 *                the HDR one (EXR) draws the composite again into it.
 *
 * A switched-off effect is skipped and its input replaced by a neutral
 * 1x1 texture (AO 1, no bloom, no rays), through the same shaders, so
 * turning an effect off gives exactly the image without it. Shaders are
 * compiled once, in ab_renderer_create. Same inputs, same bytes out (on
 * the same Mesa build and CPU). All GL work happens on the calling thread.
 *
 * Effect isolation guarantees (tested): shadows and SSAO only darken lit
 * geometry and never touch the sky; bloom only adds, and only within
 * AB_BLOOM_REACH_PX of pixels whose HDR luminance exceeds the threshold;
 * motion blur changes nothing where the velocity is below half a pixel (a
 * still frame); god rays only add, and add nothing while the sun is behind
 * the camera. */
#ifndef AB_RENDER_DEFERRED_H
#define AB_RENDER_DEFERRED_H

#include <stdbool.h>
#include <stdint.h>

#include "core/err.h"
#include "render/camera.h"
#include "render/image.h"
#include "render/mesh.h"

/* Effects (--effects). */
#define AB_FX_SHADOWS 1u
#define AB_FX_SSAO 2u
#define AB_FX_BLOOM 4u
#define AB_FX_MOTION_BLUR 8u
#define AB_FX_GOD_RAYS 16u
#define AB_FX_ALL 31u

/* Extra EXR channels (--aov). */
#define AB_AOV_DEPTH 1u    /* "Z": float, distance along the view axis; 1e10 where empty */
#define AB_AOV_NORMAL 2u   /* "normal.X/Y/Z": half, world-space unit normal; 0 where empty */
#define AB_AOV_VELOCITY 4u /* "velocity.X/Y": half, pixels, x right, y down; 0 where empty */

/* Image side limit for rendering, both sides. Default: 4096 */
#define AB_RENDER_MAX_SIDE 4096
/* Largest joint coordinate (absolute, in the motion's units) render draws.
 * Positions reach the GPU relative to a local origin near the motion
 * (ab_figure_local_origin), so where a motion is does not matter below
 * this; past it, its double positions are over a hundred units apart, and
 * a motion scaled that large has lengths whose squares overflow the GPU's
 * 32-bit floats (at 1e20 the lighting does). */
#define AB_RENDER_MAX_COORD 1e18
/* HDR luminance above which bloom picks light up. */
#define AB_BLOOM_THRESHOLD 1.2f
/* Bloom reaches at most this far (pixels, each axis) from a source pixel:
 * 4x downsample, 3 quarter-resolution texels of blur, bilinear upsampling
 * (4 * 3 + 5 = 17 at most). */
#define AB_BLOOM_REACH_PX 20
/* Motion blur: shutter open for this fraction of a frame interval, and the
 * longest streak in pixels. */
#define AB_MOTION_SHUTTER 0.5f
#define AB_MOTION_MAX_PX 40.0f
/* Shadow map size (it covers only the figure's surroundings). Default: 1024 */
#define AB_SHADOW_SIZE 1024

/* "all", "none" or a comma list of shadows, ssao, bloom, motion-blur,
 * god-rays. On failure `bad` receives the offending item. */
bool ab_fx_parse(const char *s, unsigned *out, char *bad, size_t badlen);
/* Comma list of depth, normal, velocity (or "none"). */
bool ab_aov_parse(const char *s, unsigned *out, char *bad, size_t badlen);

typedef struct ab_render_settings {
    int width, height;   /* 1..AB_RENDER_MAX_SIDE */
    unsigned effects;    /* AB_FX_* */
    float exposure;      /* linear multiplier before tonemapping. Default: 1 */
    int shadow_size;     /* Default: AB_SHADOW_SIZE */
    bool timing;         /* glFinish after each pass and record its time */
} ab_render_settings;

/* Light and sky (world space, Y up, linear HDR). ab_lighting_default()
 * gives the sun from the front left above a figure facing +Z
 * (the follow camera looks from the front right and sees the shadow). */
typedef struct ab_lighting {
    ab_v3 sun_dir;        /* toward the sun, unit */
    float sun_color[3];   /* irradiance on a surface facing the sun */
    float sun_radiance;   /* the disk's brightness, in sun_color units */
    float sun_radius_deg; /* angular radius of the drawn disk */
    float sky_ambient[3], ground_ambient[3];
    float zenith[3], horizon[3];
} ab_lighting;
ab_lighting ab_lighting_default(void);

/* One draw: a mesh uploaded with ab_renderer_add_mesh, whose joint index k
 * uses matrix base + k of the frame's matrix set (matrix 0 of the set is
 * always the identity, so base 0 suits static meshes). */
typedef struct ab_draw {
    int mesh;
    int base;
    bool casts_shadow;
} ab_draw;

typedef struct ab_frame {
    /* Every position of the frame (matrices, views, shadow centre) is
     * relative to this world point, which keeps the 32-bit floats the GPU
     * draws in small (render/figure.h, ab_figure_local_origin); the
     * renderer uses it only to keep the ground checker fixed in the world. */
    ab_v3 origin;
    /* Joint matrices (world space less origin, column-major 4x4) for this frame and
     * for the previous one (velocity); prev may be NULL (= no motion). Index
     * 0 is reserved for the identity: matrices[0] is ignored. */
    const float *matrices, *prev_matrices;
    int nmatrices;
    const ab_draw *draws;
    int ndraws;
    ab_view view, prev_view;
    ab_lighting light;
    /* What the shadow map covers (the casters), and the scene's scale
     * (the figure's height) for SSAO and bias sizes. */
    ab_v3 shadow_center;
    double shadow_radius;
    double scale;
    double checker_size; /* ground checker cell, world units */
} ab_frame;

/* Pass timings in milliseconds (with settings.timing). */
typedef enum {
    AB_PASS_SHADOW,
    AB_PASS_GBUFFER,
    AB_PASS_SSAO,
    AB_PASS_LIGHT,
    AB_PASS_GOD_RAYS,
    AB_PASS_MOTION_BLUR, /* 0: motion blur is part of the composite */
    AB_PASS_BLOOM,
    AB_PASS_COMPOSITE,
    AB_PASS_READBACK,
    AB_PASS_COUNT
} ab_pass;
const char *ab_pass_name(ab_pass p);

typedef struct ab_renderer ab_renderer;

/* Creates the GL context, targets and every shader program. */
ab_renderer *ab_renderer_create(const ab_render_settings *s, ab_err *err);
void ab_renderer_destroy(ab_renderer *r);
/* The GL_RENDERER string (e.g. "llvmpipe (LLVM 15.0.6, 256 bits)"). */
const char *ab_renderer_name(const ab_renderer *r);
/* The GL_VERSION string (e.g. "4.5 (Core Profile) Mesa 22.3.6"). */
const char *ab_renderer_version(const ab_renderer *r);
/* Uploads a mesh; returns its handle (>= 0) or -1 with err set. */
int ab_renderer_add_mesh(ab_renderer *r, const ab_mesh *m, ab_err *err);
/* Renders every pass of one frame. */
bool ab_renderer_draw(ab_renderer *r, const ab_frame *f, ab_err *err);
/* The tonemapped frame as 8-bit RGB, top row first (im is initialised). */
bool ab_renderer_read_ldr(ab_renderer *r, ab_image8 *im, ab_err *err);
/* The HDR frame: half R, G, B, A plus the AOVs asked for (im initialised). */
bool ab_renderer_read_hdr(ab_renderer *r, unsigned aovs, ab_image *im, ab_err *err);
/* Milliseconds of each pass of the last frame (0 without settings.timing):
 * wall-clock time, and CPU time of the whole process (llvmpipe's threads
 * included), which does not depend on what else the machine is running. */
const double *ab_renderer_timings(const ab_renderer *r);
const double *ab_renderer_cpu_timings(const ab_renderer *r);

#endif
