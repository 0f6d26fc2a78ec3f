#include "render/follow.h"

#include <string.h>

#include "core/arena.h"

/* ---- filters over frames ------------------------------------------------- */

/* Gaussian weights w[0..reach] (sigma reach / 3), unnormalised. */
static void gauss_weights(long reach, double *w)
{
    double sigma = reach > 0 ? (double)reach / 3.0 : 1.0;
    for (long k = 0; k <= reach; k++)
        w[k] = exp(-0.5 * ((double)k / sigma) * ((double)k / sigma));
}

/* x at frame i, the clip mirrored through its end values beyond its ends
 * (2 x[0] - x[-i]): a steady motion goes on steadily. */
static double mirrored(const double *x, long n, long i)
{
    if (i < 0) {
        long j = -i < n ? -i : n - 1;
        return 2.0 * x[0] - x[j];
    }
    if (i >= n) {
        long j = 2 * (n - 1) - i;
        return 2.0 * x[n - 1] - x[j >= 0 ? j : 0];
    }
    return x[i];
}

/* out = x eased by the Gaussian w[0..reach]: the clip's ends mirrored
 * (mirror) or the window cut at the ends and the weights renormalised, so
 * that every value taken is one of x. */
static void gauss_filter(const double *x, long n, const double *w, long reach, bool mirror,
                         double *out)
{
    for (long i = 0; i < n; i++) {
        double sum = 0, wsum = 0;
        for (long k = -reach; k <= reach; k++) {
            long j = i + k;
            double v;
            if (mirror)
                v = mirrored(x, n, j);
            else if (j < 0 || j >= n)
                continue;
            else
                v = x[j];
            double wk = w[k < 0 ? -k : k];
            sum += wk * v;
            wsum += wk;
        }
        out[i] = sum / wsum;
    }
}

/* out[i] = the largest (sign 1) or smallest (sign -1) x within reach of i. */
static void extreme_filter(const double *x, long n, long reach, double sign, double *out)
{
    for (long i = 0; i < n; i++) {
        long lo = i - reach > 0 ? i - reach : 0, hi = i + reach < n - 1 ? i + reach : n - 1;
        double e = x[lo];
        for (long j = lo + 1; j <= hi; j++)
            if (sign * x[j] > sign * e)
                e = x[j];
        out[i] = e;
    }
}

/* ---- the plan --------------------------------------------------------------- */

/* Frames in `seconds`, at least 0 and at most the clip. */
static long frames_in(double seconds, double frame_time, long frames)
{
    double k = frame_time > 0 ? floor(seconds / frame_time + 0.5) : 0;
    if (!(k > 0))
        return 0;
    return k < (double)frames ? (long)k : frames;
}

static ab_v3 box_middle(const ab_box *b)
{
    return ab_v3_scale(ab_v3_add(b->min, b->max), 0.5);
}

static ab_v3 dir_of(double az, double el)
{
    return ab_v3_make(sin(az) * cos(el), sin(el), cos(az) * cos(el));
}

/* Candidate directions: AB_FOLLOW_AZIMUTHS steps round the figure at each
 * of these elevations, relative to the preferred direction's. */
static const double ELEVATION_STEPS[] = {0.0, -12.0, 18.0};
#define NELEV ((int)(sizeof ELEVATION_STEPS / sizeof ELEVATION_STEPS[0]))
#define NCAND (AB_FOLLOW_AZIMUTHS * NELEV)
_Static_assert(NCAND <= 256, "a candidate's index must fit a byte");

typedef struct {
    const ab_follow_input *in;
    long n, reach;
    double *w; /* Gaussian weights, reach + 1 */
    double radius;
    ab_v3 *target;   /* eased, per frame */
    double *az, *el; /* the chosen direction per frame, eased */
} planner;

static void candidate_angles(const planner *p, int k, double *az, double *el)
{
    ab_v3 d = p->in->dir;
    double az0 = atan2(d.x, d.z), el0 = asin(fmax(-1.0, fmin(1.0, d.y)));
    *az = az0 + 2.0 * AB_PI * (double)(k % AB_FOLLOW_AZIMUTHS) / AB_FOLLOW_AZIMUTHS;
    *el = el0 + ELEVATION_STEPS[k / AB_FOLLOW_AZIMUTHS] * AB_DEG2RAD;
}

static double angle_between(ab_v3 a, ab_v3 b)
{
    return atan2(ab_v3_len(ab_v3_cross(a, b)), ab_v3_dot(a, b));
}

/* 1. The middle of the character's bounds, eased (ends mirrored). */
static void ease_target(planner *p, double *x, double *y, double *z, double *tmp)
{
    for (long i = 0; i < p->n; i++) {
        ab_v3 m = box_middle(&p->in->bounds[i]);
        x[i] = m.x;
        y[i] = m.y;
        z[i] = m.z;
    }
    gauss_filter(x, p->n, p->w, p->reach, true, tmp);
    memcpy(x, tmp, (size_t)p->n * sizeof *x);
    gauss_filter(y, p->n, p->w, p->reach, true, tmp);
    memcpy(y, tmp, (size_t)p->n * sizeof *y);
    gauss_filter(z, p->n, p->w, p->reach, true, tmp);
    for (long i = 0; i < p->n; i++)
        p->target[i] = ab_v3_make(x[i], y[i], tmp[i]);
}

/* How far the camera may go from `target` along d toward an eye at
 * distance `want`: where the sphere first touches the scene. */
static double clearance(const planner *p, ab_v3 target, ab_v3 d, double want)
{
    const ab_sweep_tree *t = p->in->statics;
    return t ? ab_sweep_sphere(t, target, d, want, p->radius) : want;
}

/* The least distance from `target` along d at frame i: where the ray
 * leaves the character's bounds grown by the sphere's radius, so that
 * neither the eye nor the near plane (inside the sphere) is in the figure. */
static double room(const planner *p, long i, ab_v3 target, ab_v3 d)
{
    const ab_box *b = &p->in->bounds[i];
    ab_v3 grow = ab_v3_make(p->radius, p->radius, p->radius);
    ab_box grown = {ab_v3_sub(b->min, grow), ab_v3_add(b->max, grow)};
    return ab_box_exit(&grown, target, d);
}

static double fit(const planner *p, long i, ab_v3 d)
{
    const ab_follow_input *in = p->in;
    return ab_camera_fit_distance(&in->bounds[i], p->target[i], d, in->fov_deg, in->width,
                                  in->height, AB_CAMERA_FOLLOW_FILL, room(p, i, p->target[i], d));
}

/* What candidate d costs at each frame, per second, cost[i * NCAND + k]:
 * AB_FOLLOW_BLOCKED times the square of the part of its fit distance the
 * scene takes away, and AB_FOLLOW_CRAMPED when the scene leaves it less
 * than its room, both taken at the worst frame within AB_FOLLOW_EASE
 * either side (the distance eases from below over that window: the camera
 * would be in there then). col: scratch, 4 frames a frame. */
static void blocked_costs(const planner *p, int k, ab_v3 d, double *cost, double *col)
{
    long n = p->n;
    double *part = col, *slack = col + n, *worst_part = col + 2 * n, *worst_slack = col + 3 * n;
    for (long i = 0; i < n; i++) {
        double want = fit(p, i, d), clear = clearance(p, p->target[i], d, want);
        part[i] = clear / want;
        slack[i] = clear - room(p, i, p->target[i], d);
    }
    extreme_filter(part, n, p->reach, -1.0, worst_part);
    extreme_filter(slack, n, p->reach, -1.0, worst_slack);
    for (long i = 0; i < n; i++) {
        double lost = 1.0 - worst_part[i];
        cost[i * NCAND + k] =
            AB_FOLLOW_BLOCKED * lost * lost + (worst_slack[i] < 0 ? AB_FOLLOW_CRAMPED : 0.0);
    }
}

/* 2. The direction: of the candidates, the sequence over the clip that
 * costs least (dynamic programming, exact over the candidates), where a
 * frame costs, per second, what the scene takes away (blocked_costs) plus
 * the square of the angle (radians) from the preferred direction, and
 * moving from one candidate to the next costs AB_FOLLOW_TURN per radian
 * turned. The chosen angles are then eased by the Gaussian (the clip's
 * ends cut, not mirrored). az and el: scratch, a frame each. */
static bool choose_directions(planner *p, double *az, double *el, ab_err *err)
{
    long n = p->n;
    double dt = p->in->frame_time > 0 ? p->in->frame_time : 1.0;
    double *cost =
        ab_mem_alloc(((size_t)n * (NCAND + 4) + 2 * NCAND + NCAND * NCAND) * sizeof *cost);
    unsigned char *from = ab_mem_alloc((size_t)n * NCAND);
    if (!cost || !from) {
        ab_mem_free(cost);
        ab_mem_free(from);
        return ab_err_set(err, AB_E_NOMEM, NULL, 0, 0, "out of memory for the follow camera");
    }
    double *col = cost + (size_t)n * NCAND, *acc = col + 4 * (size_t)n, *next = acc + NCAND,
           *turn = next + NCAND;
    ab_v3 dirs[NCAND];
    double caz[NCAND], cel[NCAND];
    for (int k = 0; k < NCAND; k++) {
        candidate_angles(p, k, &caz[k], &cel[k]);
        dirs[k] = dir_of(caz[k], cel[k]);
    }
    for (int j = 0; j < NCAND; j++)
        for (int k = 0; k < NCAND; k++)
            turn[j * NCAND + k] = AB_FOLLOW_TURN * angle_between(dirs[j], dirs[k]);
    for (int k = 0; k < NCAND; k++) {
        blocked_costs(p, k, dirs[k], cost, col);
        double off = angle_between(dirs[k], dirs[0]);
        for (long i = 0; i < n; i++)
            cost[i * NCAND + k] = dt * (cost[i * NCAND + k] + off * off);
    }
    for (int k = 0; k < NCAND; k++)
        acc[k] = cost[k];
    for (long i = 1; i < n; i++) {
        for (int k = 0; k < NCAND; k++) {
            int best = 0;
            double bv = acc[0] + turn[k];
            for (int j = 1; j < NCAND; j++) {
                double v = acc[j] + turn[j * NCAND + k];
                if (v < bv) {
                    bv = v;
                    best = j;
                }
            }
            next[k] = bv + cost[i * NCAND + k];
            from[i * NCAND + k] = (unsigned char)best;
        }
        memcpy(acc, next, NCAND * sizeof *acc);
    }
    int k = 0;
    for (int j = 1; j < NCAND; j++)
        if (acc[j] < acc[k])
            k = j;
    /* Back from the last frame; azimuths unwrapped (each within half a
     * turn of the next) so that easing turns the short way. */
    for (long i = n - 1; i >= 0; i--) {
        az[i] = caz[k];
        el[i] = cel[k];
        if (i < n - 1)
            az[i] = az[i + 1] + remainder(az[i] - az[i + 1], 2.0 * AB_PI);
        if (i > 0)
            k = from[i * NCAND + k];
    }
    gauss_filter(az, n, p->w, p->reach, false, p->az);
    gauss_filter(el, n, p->w, p->reach, false, p->el);
    ab_mem_free(cost);
    ab_mem_free(from);
    return true;
}

/* 4 and 5 (render/follow.h): shots[i] holds frame i's target and the eye
 * it wants; the subject is p->target[i], the character's eased middle. The
 * eye comes in along its line from the subject to the part k of the way,
 * the target by k^2 of its offset from the subject. Where the bounds leave
 * no room in front of the obstacle, the eye comes in front of it all the
 * same if the character's surface allows (in->surface_exit); else it keeps
 * the room, and the near plane passes through the last point the sphere
 * reached. part, least, k: scratch, a frame each. False (NOMEM) only when
 * memory runs out. */
static bool keep_clear(const planner *p, ab_camera_shot *shots, double *part, double *least,
                       double *k, ab_err *err)
{
    const ab_follow_input *in = p->in;
    long n = p->n;
    for (long i = 0; i < n; i++) {
        ab_v3 line = ab_v3_sub(shots[i].eye, p->target[i]);
        double len = ab_v3_len(line);
        part[i] =
            len > 0 ? clearance(p, p->target[i], ab_v3_scale(line, 1.0 / len), len) / len : 1.0;
    }
    extreme_filter(part, n, p->reach, -1.0, least);
    gauss_filter(least, n, p->w, p->reach, false, k);
    /* The near plane's corners lie within half the sphere's radius of the
     * eye. */
    double aspect = in->height > 0 ? (double)in->width / in->height : 1.0;
    double ky = tan(in->fov_deg * AB_DEG2RAD * 0.5), kx = ky * aspect;
    double znear = 0.5 * p->radius / sqrt(1.0 + kx * kx + ky * ky);
    for (long i = 0; i < n; i++) {
        ab_v3 subject = p->target[i], line = ab_v3_sub(shots[i].eye, subject);
        double len = ab_v3_len(line);
        ab_v3 u = len > 0 ? ab_v3_scale(line, 1.0 / len) : in->dir;
        double least_room = room(p, i, subject, u);
        double clear = len > 0 ? part[i] * len : clearance(p, subject, u, least_room);
        double away = fmax(k[i] * len, least_room);
        if (away > clear && in->surface_exit) {
            double skin;
            if (!in->surface_exit(in->surface_ctx, i, subject, u, away, p->radius, &skin, err))
                return false;
            away = fmax(clear, skin);
        }
        double pull = len > 0 ? fmin(away / len, 1.0) : 1.0;
        ab_v3 aim = ab_v3_sub(shots[i].target, subject);
        shots[i].eye = ab_v3_add(subject, ab_v3_scale(u, away));
        shots[i].target = ab_v3_add(subject, ab_v3_scale(aim, pull * pull));
        /* Depth along the view of the point the sphere reached. */
        ab_v3 view = ab_v3_norm_or(ab_v3_sub(shots[i].eye, shots[i].target), u);
        shots[i].znear = fmax(znear, (away - clear) * ab_v3_dot(u, view));
    }
    return true;
}

/* The planner for `in`, its scratch and weights in one allocation of
 * `frames` frames per frame (plus the weights); the target array too when
 * `targets`. */
static bool planner_start(planner *p, const ab_follow_input *in, int frames, bool targets,
                          double **buf, ab_err *err)
{
    long n = in->frames;
    size_t nn = (size_t)n;
    double H = in->scale > 0 ? in->scale : 1.0;
    *p = (planner){.in = in,
                   .n = n,
                   .reach = frames_in(AB_FOLLOW_EASE, in->frame_time, n),
                   .radius = AB_FOLLOW_RADIUS * H};
    *buf = ab_mem_alloc((nn * (size_t)frames + (size_t)p->reach + 1) * sizeof **buf);
    p->target = targets ? ab_mem_alloc(nn * sizeof *p->target) : NULL;
    if (!*buf || (targets && !p->target)) {
        ab_mem_free(*buf);
        ab_mem_free(p->target);
        return ab_err_set(err, AB_E_NOMEM, NULL, 0, 0, "out of memory for the camera's path");
    }
    p->w = *buf + nn * (size_t)frames;
    gauss_weights(p->reach, p->w);
    return true;
}

bool ab_follow_plan(const ab_follow_input *in, ab_camera_shot *shots, ab_err *err)
{
    long n = in->frames;
    if (n < 1)
        return true;
    size_t nn = (size_t)n;
    planner p;
    double *buf;
    if (!planner_start(&p, in, 7, true, &buf, err))
        return false;
    double *a = buf, *b = buf + nn, *c = buf + 2 * nn, *d = buf + 3 * nn;
    p.az = buf + 4 * nn;
    p.el = buf + 5 * nn;
    ease_target(&p, a, b, c, d);
    bool ok = choose_directions(&p, a, b, err);
    if (ok) {
        /* 3. The fit along the chosen direction, the largest around each
         * frame, eased: the Gaussian of the smallest of those within reach,
         * which each bound the frame's own fit from above. Then 4 and 5. */
        for (long i = 0; i < n; i++)
            a[i] = fit(&p, i, dir_of(p.az[i], p.el[i]));
        extreme_filter(a, n, 2 * p.reach, 1.0, b);
        extreme_filter(b, n, p.reach, -1.0, a);
        gauss_filter(a, n, p.w, p.reach, false, b);
        for (long i = 0; i < n; i++) {
            shots[i].target = p.target[i];
            shots[i].eye = ab_v3_add(p.target[i], ab_v3_scale(dir_of(p.az[i], p.el[i]), b[i]));
        }
        ok = keep_clear(&p, shots, a, b, buf + 6 * nn, err);
    }
    ab_mem_free(buf);
    ab_mem_free(p.target);
    return ok;
}

bool ab_follow_keep_clear(const ab_follow_input *in, ab_camera_shot *shots, ab_err *err)
{
    if (in->frames < 1)
        return true;
    size_t nn = (size_t)in->frames;
    planner p;
    double *buf;
    if (!planner_start(&p, in, 4, true, &buf, err))
        return false;
    ease_target(&p, buf, buf + nn, buf + 2 * nn, buf + 3 * nn);
    bool ok = keep_clear(&p, shots, buf, buf + nn, buf + 2 * nn, err);
    ab_mem_free(buf);
    ab_mem_free(p.target);
    return ok;
}

/* The orbit's shots as ab_camera_orbit places them, the scene left out. */
static void orbit_shots(const ab_figure *fig, long n, double fov_deg, int width, int height,
                        ab_camera_shot *shots)
{
    for (long f = 0; f < n; f++) {
        ab_camera_subject sub = {fig->clip_min,     fig->clip_max, fig->height,
                                 fig->facing,       fig->ground,   f,
                                 fig->clip->frames, NULL};
        ab_camera_orbit(&sub, fov_deg, width, height, &shots[f].eye, &shots[f].target);
    }
}

/* The figure's own surface (ab_follow_input.surface_exit): posed at the
 * frame and swept from the far end of the line back toward `from`, where
 * the sphere first touches it is where the line leaves it for good. */
typedef struct {
    ab_figure *fig;
    float *mats;
    int slots;
    ab_mesh posed;
} figure_surface;

static bool figure_exit(void *ctx, long frame, ab_v3 from, ab_v3 dir, double len, double radius,
                        double *exit, ab_err *err)
{
    figure_surface *s = ctx;
    ab_figure_pose(s->fig, frame, s->mats, NULL);
    if (!ab_mesh_skinned(&s->fig->mesh, s->mats, s->slots, &s->posed, err))
        return false;
    ab_v3 end = ab_v3_add(from, ab_v3_scale(dir, len));
    *exit = len - ab_sweep_sphere_mesh(&s->posed, end, ab_v3_scale(dir, -1.0), len, radius);
    return true;
}

bool ab_camera_plan(ab_figure *fig, const ab_mesh *statics, const ab_camera_spec *spec, int width,
                    int height, ab_camera_shot **out, ab_err *err)
{
    *out = NULL;
    if (spec->mode == AB_CAM_FIXED)
        return true;
    long n = fig->clip->frames > 0 ? fig->clip->frames : 1;
    int slots = 1 + fig->nmats;
    float *mats = ab_mem_alloc((size_t)slots * 16 * sizeof *mats);
    ab_box *bounds = ab_mem_alloc((size_t)n * sizeof *bounds);
    ab_camera_shot *shots = ab_mem_alloc((size_t)n * sizeof *shots);
    ab_sweep_tree tree;
    memset(&tree, 0, sizeof tree);
    figure_surface surface = {fig, mats, slots, {0}};
    bool ok = false;
    if (!mats || !bounds || !shots) {
        ab_err_set(err, AB_E_NOMEM, NULL, 0, 0, "out of memory for the camera's path");
        goto done;
    }
    memset(mats, 0, 16 * sizeof *mats);
    for (long f = 0; f < n; f++) {
        ab_figure_pose(fig, f, mats, NULL);
        /* A frame with nothing finite to bound keeps the last one. */
        if (!ab_mesh_skinned_bounds(&fig->mesh, mats, slots, &bounds[f]))
            bounds[f] = f > 0 ? bounds[f - 1] : (ab_box){fig->clip_min, fig->clip_max};
    }
    if (statics && !ab_sweep_build(&tree, statics, err))
        goto done;
    double fov = spec->fov_deg > 0 ? spec->fov_deg : AB_CAMERA_FOV_DEFAULT;
    ab_follow_input in = {.frames = n,
                          .frame_time = fig->clip->frame_time,
                          .bounds = bounds,
                          .dir = ab_camera_follow_dir(fig->facing),
                          .fov_deg = fov,
                          .width = width,
                          .height = height,
                          .scale = fig->height,
                          .statics = &tree,
                          .surface_exit = figure_exit,
                          .surface_ctx = &surface};
    if (spec->mode == AB_CAM_ORBIT) {
        orbit_shots(fig, n, fov, width, height, shots);
        ok = ab_follow_keep_clear(&in, shots, err);
    } else {
        ok = ab_follow_plan(&in, shots, err);
    }
done:
    ab_sweep_free(&tree);
    ab_mesh_free(&surface.posed);
    ab_mem_free(mats);
    ab_mem_free(bounds);
    if (ok)
        *out = shots;
    else
        ab_mem_free(shots);
    return ok;
}
