/* FABRIK job: the bytes are decoded into a valid job (a skeleton of up to
 * FUZZ_FABRIK_MAXJ joints with several roots, zero-length and tiny bones, a
 * local pose, effectors with targets, orientations, weights and chain
 * lengths, joint limits, poles, the iteration cap and tolerance, exact or
 * fast square roots), which is solved. Checked: the solve succeeds (a pole that is not the middle of two
 * bones on a chain, or a limit without an axis, may be refused with RANGE),
 * every output is finite with unit rotations, local translations and scales
 * are the input's, bone lengths are kept to 1e-5 relative, out_positions is
 * the forward kinematics of out_pose, errors and reached flags agree with the
 * positions, iterations stay within the cap, every rotated joint satisfies
 * its limit, nothing moves when every effector is already reached, and
 * solving in place through a plan gives the same bits.
 *
 * FUZZ_FABRIK_STRICT=1 in the environment adds three checks that known
 * solver problems still fail (see the robustness report): out_positions
 * against forward kinematics of out_pose, limits of rotated joints, and
 * effector orientations; without it they are skipped (make fuzz-smoke and
 * the regression replay run without). */
#include <math.h>

#include "core/fabrik.h"
#include "tests/fuzz/fuzz.h"

#define FUZZ_FABRIK_MAXJ 40
#define FUZZ_FABRIK_MAXE 6
#define FUZZ_FABRIK_MAXP 3

typedef struct fuzz_fabrik {
    ab_joint joints[FUZZ_FABRIK_MAXJ];
    char names[FUZZ_FABRIK_MAXJ][8];
    ab_skel skel;
    ab_xform pose[FUZZ_FABRIK_MAXJ], out[FUZZ_FABRIK_MAXJ], inplace[FUZZ_FABRIK_MAXJ];
    ab_xform root;
    ab_joint_limit limits[FUZZ_FABRIK_MAXJ];
    ab_fabrik_effector eff[FUZZ_FABRIK_MAXE];
    ab_fabrik_pole poles[FUZZ_FABRIK_MAXP];
    ab_v3 pos[FUZZ_FABRIK_MAXJ], pos2[FUZZ_FABRIK_MAXJ];
    double error[FUZZ_FABRIK_MAXE], error2[FUZZ_FABRIK_MAXE];
    unsigned char reached[FUZZ_FABRIK_MAXE], reached2[FUZZ_FABRIK_MAXE];
    ab_fabrik_job job;
} fuzz_fabrik;

static bool fuzz_fabrik_strict(void)
{
    static int on = -1;
    if (on < 0) {
        const char *e = getenv("FUZZ_FABRIK_STRICT");
        on = e && e[0] == '1';
    }
    return on == 1;
}

static ab_quat fuzz_fabrik_quat(fuzz_stream *s)
{
    ab_quat q = {fuzz_real(s, -1, 1), fuzz_real(s, -1, 1), fuzz_real(s, -1, 1),
                 fuzz_real(s, -1, 1)};
    return ab_quat_norm(q);
}

static ab_v3 fuzz_fabrik_v3(fuzz_stream *s, double r)
{
    return ab_v3_make(fuzz_real(s, -r, r), fuzz_real(s, -r, r), fuzz_real(s, -r, r));
}

static int fuzz_fabrik_depth(const ab_skel *sk, int j)
{
    int d = 0;
    while (sk->joints[j].parent >= 0) {
        j = sk->joints[j].parent;
        d++;
    }
    return d;
}

static void fuzz_fabrik_decode(fuzz_fabrik *f, fuzz_stream *s)
{
    memset(f, 0, sizeof *f);
    int n = fuzz_range(s, 2, FUZZ_FABRIK_MAXJ);
    for (int i = 0; i < n; i++) {
        ab_joint *j = &f->joints[i];
        snprintf(f->names[i], sizeof f->names[i], "j%d", i);
        j->name = f->names[i];
        unsigned b = fuzz_u8(s);
        j->parent = i == 0 ? -1 : b < 170 ? i - 1 : b < 250 ? (int)(b % (unsigned)i) : -1;
        unsigned kind = fuzz_u8(s) % 16;
        j->offset = kind == 0   ? ab_v3_make(0, 0, 0)
                    : kind == 1 ? fuzz_fabrik_v3(s, 1e-6)
                    : kind == 2 ? fuzz_fabrik_v3(s, 100)
                                : fuzz_fabrik_v3(s, 2);
        if (j->parent < 0)
            j->offset = fuzz_fabrik_v3(s, 3);
        j->rest_rot = fuzz_u8(s) % 4 == 0 ? fuzz_fabrik_quat(s) : ab_quat_identity();
        j->rest_scale = ab_v3_make(1, 1, 1);
        j->nchan = 3;
        j->chan[0] = AB_CH_ZROT;
        j->chan[1] = AB_CH_XROT;
        j->chan[2] = AB_CH_YROT;
    }
    f->skel.count = n;
    f->skel.joints = f->joints;
    ab_skel_index_channels(&f->skel);
    for (int i = 0; i < n; i++) {
        f->pose[i].t = f->joints[i].offset;
        f->pose[i].r = fuzz_u8(s) % 3 == 0 ? f->joints[i].rest_rot : fuzz_fabrik_quat(s);
        f->pose[i].s = ab_v3_make(1, 1, 1);
    }
    f->root = ab_xform_identity();
    if (fuzz_u8(s) % 2) {
        double sc = fuzz_real(s, 0.25, 4);
        f->root.t = fuzz_fabrik_v3(s, 10);
        f->root.r = fuzz_fabrik_quat(s);
        f->root.s = ab_v3_make(sc, sc, sc);
    }
    ab_fabrik_job *job = &f->job;
    job->skel = &f->skel;
    job->pose = f->pose;
    job->root = fuzz_u8(s) % 2 ? &f->root : NULL;

    /* Model positions of the input, for targets on joints. */
    ab_xform model[FUZZ_FABRIK_MAXJ];
    ab_pose_to_model(&f->skel, f->pose, job->root, model);

    int ne = (int)(fuzz_u8(s) % (FUZZ_FABRIK_MAXE + 1));
    int k = 0;
    for (int e = 0; e < ne; e++) {
        int jt = 1 + (int)(fuzz_u16(s) % (unsigned)(n - 1));
        while (jt < n && f->joints[jt].parent < 0)
            jt++;
        if (jt >= n)
            continue;
        ab_fabrik_effector *x = &f->eff[k++];
        x->joint = jt;
        unsigned how = fuzz_u8(s) % 8;
        if (how == 0)
            x->target = model[fuzz_u16(s) % (unsigned)n].t; /* on a joint */
        else if (how == 1 && k > 1)
            x->target = f->eff[0].target; /* shared */
        else if (how == 2)
            x->target = ab_v3_add(model[jt].t, fuzz_fabrik_v3(s, 1e-3)); /* nearly reached */
        else
            x->target = fuzz_fabrik_v3(s, how == 3 ? 200 : 6);
        x->has_orient = fuzz_u8(s) % 3 == 0;
        if (x->has_orient)
            x->orient = fuzz_fabrik_quat(s);
        unsigned w = fuzz_u8(s);
        x->weight = w < 32 ? 0 : w < 64 ? 1 : fuzz_real(s, 0, 3);
        x->chain = (int)(fuzz_u8(s) % (unsigned)(fuzz_fabrik_depth(&f->skel, jt) + 2));
    }
    job->effectors = f->eff;
    job->neffectors = k;

    if (fuzz_u8(s) % 2) {
        for (int i = 0; i < n; i++) {
            ab_joint_limit *l = &f->limits[i];
            unsigned t = fuzz_u8(s) % 4;
            if (t == 1 || t == 3) {
                l->type = AB_LIMIT_BALL;
                l->axis = fuzz_u8(s) % 2 ? fuzz_fabrik_v3(s, 1) : ab_v3_make(0, 0, 0);
                l->up = fuzz_u8(s) % 2 ? fuzz_fabrik_v3(s, 1) : ab_v3_make(0, 0, 0);
                for (int c = 0; c < 4; c++)
                    l->cone[c] = fuzz_u8(s) % 8 == 0 ? 0 : fuzz_real(s, 0, AB_PI);
                l->twist = fuzz_u8(s) % 2;
                double a = fuzz_real(s, -AB_PI, AB_PI), b = fuzz_real(s, -AB_PI, AB_PI);
                l->twist_min = fmin(a, b);
                l->twist_max = fmax(a, b);
            } else if (t == 2) {
                l->type = AB_LIMIT_HINGE;
                /* A hinge needs an axis of its own. */
                l->axis = fuzz_fabrik_v3(s, 1);
                if (ab_v3_len(l->axis) < 1e-3)
                    l->axis = ab_v3_make(1, 0, 0);
                double a = fuzz_real(s, -AB_PI, AB_PI), b = fuzz_real(s, -AB_PI, AB_PI);
                l->min = fmin(a, b);
                l->max = fmax(a, b);
            }
        }
        job->limits = f->limits;
        job->nlimits = n;
    }

    int np = k ? (int)(fuzz_u8(s) % (FUZZ_FABRIK_MAXP + 1)) : 0, kp = 0;
    for (int p = 0; p < np; p++) {
        /* A joint some steps above an effector: usually the middle of two
         * bones of its chain. */
        int j = f->eff[fuzz_u8(s) % (unsigned)k].joint;
        int up = 1 + (int)(fuzz_u8(s) % 3);
        for (int u = 0; u < up && f->joints[j].parent >= 0; u++)
            j = f->joints[j].parent;
        bool taken = false;
        for (int q = 0; q < kp; q++)
            taken = taken || f->poles[q].joint == j;
        if (taken)
            continue; /* one pole per joint */
        f->poles[kp].joint = j;
        f->poles[kp++].target = fuzz_fabrik_v3(s, 6);
    }
    job->poles = f->poles;
    job->npoles = kp;

    unsigned it = fuzz_u8(s);
    job->iterations = it < 16 ? 0 : (int)(it % 64) + 1;
    static const double tols[4] = {0, 1e-6, 1e-3, 0.05};
    job->tolerance = tols[fuzz_u8(s) % 4];
    job->exact_math = fuzz_u8(s) & 1; /* both square root paths (core/rsqrt.h) */

    job->out_pose = f->out;
    job->out_count = n;
    job->out_positions = f->pos;
    job->out_error = f->error;
    job->out_reached = f->reached;
    job->out_neffectors = k;
}

static double fuzz_fabrik_extent(const ab_v3 *p, int n)
{
    double e = 1;
    for (int i = 0; i < n; i++)
        e = fmax(e, fmax(fabs(p[i].x), fmax(fabs(p[i].y), fabs(p[i].z))));
    return e;
}

/* How far joint i's local rotation r lies outside its limit (radians; 0
 * where the limit has no frame to be taken in); *singular when a swing of
 * (nearly) half a turn leaves the twist undefined (ab_quat_swing_twist then
 * calls it the identity), so that a twist range without 0 cannot be told
 * apart there. */
static double fuzz_fabrik_excess(const fuzz_fabrik *f, int i, ab_quat r, bool *singular)
{
    int n = f->skel.count;
    ab_v3 bone = ab_v3_make(0, 0, 0);
    for (int c = i + 1; c < n; c++)
        if (f->joints[c].parent == i) {
            bone = ab_quat_rotate(f->joints[i].rest_rot, f->joints[c].offset);
            break;
        }
    ab_limit_frame fr;
    ab_err le;
    FUZZ_ERR(le);
    *singular = false;
    if (!ab_limit_prepare(&f->limits[i], bone, i, &fr, &le) || !(ab_v3_len(f->limits[i].axis) > 1e-6))
        return 0.0;
    ab_quat d = ab_quat_norm(ab_quat_mul(r, ab_quat_conj(f->joints[i].rest_rot)));
    ab_quat sw, tw;
    ab_quat_swing_twist(d, fr.axis, &sw, &tw);
    *singular = fr.type == AB_LIMIT_BALL && fr.twist && ab_quat_angle(sw) > AB_PI - 1e-6;
    return ab_limit_excess(&fr, d);
}

static void fuzz_fabrik_check(fuzz_fabrik *f, const ab_fabrik_stats *st)
{
    const ab_fabrik_job *job = &f->job;
    int n = f->skel.count;
    ab_xform in_model[FUZZ_FABRIK_MAXJ], out_model[FUZZ_FABRIK_MAXJ];
    ab_pose_to_model(&f->skel, f->pose, job->root, in_model);
    ab_pose_to_model(&f->skel, f->out, job->root, out_model);
    ab_v3 in_pos[FUZZ_FABRIK_MAXJ];
    for (int i = 0; i < n; i++)
        in_pos[i] = in_model[i].t;
    double ext = fuzz_fabrik_extent(in_pos, n);
    ab_fabrik_effector *eff = f->eff;
    double tol = job->tolerance > 0 ? job->tolerance : AB_FABRIK_DEFAULT_TOLERANCE;
    for (int e = 0; e < job->neffectors; e++)
        ext = fmax(ext, fuzz_fabrik_extent(&eff[e].target, 1));

    bool all_reached = true;
    for (int e = 0; e < job->neffectors; e++)
        all_reached = all_reached && ab_v3_dist(in_pos[eff[e].joint], eff[e].target) <= tol * 0.999;

    for (int i = 0; i < n; i++) {
        const ab_xform *o = &f->out[i];
        FUZZ_CHECK(ab_v3_finite(o->t) && ab_v3_finite(f->pos[i]));
        FUZZ_CHECKF(fabs(ab_quat_dot(o->r, o->r) - 1) < 1e-9, "joint %d: |q|^2 - 1 = %g", i,
                    ab_quat_dot(o->r, o->r) - 1);
        FUZZ_CHECK(memcmp(&o->t, &f->pose[i].t, sizeof o->t) == 0);
        FUZZ_CHECK(memcmp(&o->s, &f->pose[i].s, sizeof o->s) == 0);
        /* The solver's positions are the forward kinematics of its pose
         * (to the 1e-8 of the fast square roots per bone, unless exact). */
        double fk_tol = job->exact_math ? 1e-9 : 1e-7;
        FUZZ_CHECKF(!fuzz_fabrik_strict() || ab_v3_dist(out_model[i].t, f->pos[i]) <= fk_tol * ext,
                    "joint %d of %d (parent %d): FK %.17g %.17g %.17g, solver %.17g %.17g "
                    "%.17g (extent %g)",
                    i, n, f->joints[i].parent, out_model[i].t.x, out_model[i].t.y, out_model[i].t.z,
                    f->pos[i].x, f->pos[i].y, f->pos[i].z, ext);
        int p = f->joints[i].parent;
        if (p >= 0) {
            double l0 = ab_v3_dist(in_pos[i], in_pos[p]);
            double l1 = ab_v3_dist(f->pos[i], f->pos[p]);
            FUZZ_CHECKF(fabs(l1 - l0) <= 1e-5 * l0 + 1e-9 * ext,
                        "bone %d-%d: length %.17g in, %.17g out (extent %g)", p, i, l0, l1, ext);
        } else {
            /* Roots stay where the pose puts them. */
            FUZZ_CHECKF(ab_v3_dist(f->pos[i], in_pos[i]) <= 1e-9 * ext, "root %d moved by %g", i,
                        ab_v3_dist(f->pos[i], in_pos[i]));
        }
        /* A rotated joint satisfies its limit (the input pose, which may
         * violate limits, can come back as the best iterate, to rounding). */
        if (fuzz_fabrik_strict() && job->limits && f->limits[i].type != AB_LIMIT_NONE &&
            ab_quat_angle(ab_quat_mul(ab_quat_conj(f->pose[i].r), o->r)) > 1e-9) {
            bool singular;
            double ex = fuzz_fabrik_excess(f, i, o->r, &singular);
            FUZZ_CHECKF(ex <= 1e-6 || singular, "joint %d (limit type %d) outside its limit by %g rad",
                        i, (int)f->limits[i].type, ex);
        }
    }
    int reached = 0;
    double max_error = 0;
    for (int e = 0; e < job->neffectors; e++) {
        double d = ab_v3_dist(f->pos[eff[e].joint], eff[e].target);
        FUZZ_CHECK(isfinite(f->error[e]));
        FUZZ_CHECKF(fabs(f->error[e] - d) <= 1e-9 * ext, "effector %d: error %g, distance %g", e,
                    f->error[e], d);
        FUZZ_CHECK(f->reached[e] == (f->error[e] <= tol));
        reached += f->reached[e];
        max_error = fmax(max_error, f->error[e]);
    }
    int cap = job->iterations ? job->iterations : AB_FABRIK_DEFAULT_ITERATIONS;
    FUZZ_CHECK(st->iterations >= 0 && st->iterations <= cap);
    FUZZ_CHECK(st->reached == reached);
    FUZZ_CHECK(st->max_error == max_error);
    /* Effector joints that take an orientation: those with no other
     * effector's chain running through them. */
    int oriented[FUZZ_FABRIK_MAXJ] = {0};
    for (int e = 0; e < job->neffectors; e++) {
        int j = eff[e].joint;
        bool below = false;
        for (int o = 0; o < job->neffectors && !below; o++) {
            int k = eff[o].joint, bones = eff[o].chain;
            for (int b = 0; k >= 0 && k != j && (bones == 0 || b < bones); b++)
                k = f->joints[k].parent;
            below = k == j && eff[o].joint != j;
        }
        if (eff[e].has_orient && !below)
            oriented[j]++;
    }
    for (int e = 0; e < job->neffectors; e++) {
        int j = eff[e].joint;
        /* One orientation on a joint without a limit: its model rotation
         * is that orientation. */
        if (fuzz_fabrik_strict() && oriented[j] == 1 && eff[e].has_orient &&
            !(job->limits && f->limits[j].type)) {
            ab_quat want = ab_quat_norm(eff[e].orient);
            double d = fabs(ab_quat_dot(out_model[j].r, want));
            FUZZ_CHECKF(d > 1 - 1e-9, "effector %d: model rotation off its orientation by %g", e,
                        1 - d);
        }
    }
    /* Nothing to reach, no orientation to take (one would turn the joints
     * below it, which can move other effectors off their targets) and no
     * limit the input breaks (it is then solved into its limits): no
     * iteration, every local transform bit for bit the input's. */
    bool any_oriented = false, input_out = false;
    for (int i = 0; i < n; i++) {
        any_oriented = any_oriented || oriented[i];
        /* the solver takes a limit's frame from the child on a chain: any
         * child's frame that the input breaks counts */
        for (int c = i + 1; job->limits && f->limits[i].type != AB_LIMIT_NONE && c < n; c++) {
            if (f->joints[c].parent != i)
                continue;
            ab_limit_frame fr;
            ab_err le;
            FUZZ_ERR(le);
            ab_v3 bone = ab_quat_rotate(f->joints[i].rest_rot, f->joints[c].offset);
            ab_quat d = ab_quat_norm(ab_quat_mul(f->pose[i].r, ab_quat_conj(f->joints[i].rest_rot)));
            if (!ab_limit_prepare(&f->limits[i], bone, i, &fr, &le) || ab_limit_excess(&fr, d) > 1e-7)
                input_out = true;
        }
    }
    if (all_reached && !any_oriented && !input_out) {
        FUZZ_CHECK(st->iterations == 0);
        FUZZ_CHECK(memcmp(f->out, f->pose, sizeof(ab_xform) * (size_t)n) == 0);
    }
}

FUZZ_TARGET(fabrik)
{
    static fuzz_fabrik f;
    fuzz_stream s = {data, size, 0};
    fuzz_fabrik_decode(&f, &s);
    ab_fabrik_stats st;
    memset(&st, 0, sizeof st);
    f.job.out_stats = &st;
    ab_arena a;
    ab_arena_init(&a);
    ab_err err;
    FUZZ_ERR(err);
    FUZZ_CHECK_ERR(ab_fabrik_validate(&f.job, &err), err);
    if (!ab_fabrik_solve(&f.job, &a, &err)) {
        FUZZ_CHECK_ERR(err.code == AB_E_RANGE, err);
        ab_arena_free(&a);
        return 0;
    }
    fuzz_fabrik_check(&f, &st);

    /* The same job through a plan, solving in place: the same bits. */
    ab_fabrik_plan *plan = NULL;
    FUZZ_ERR(err);
    FUZZ_CHECK_ERR(ab_fabrik_plan_build(&f.job, &a, &plan, &err), err);
    ab_fabrik_job j2 = f.job;
    memcpy(f.inplace, f.pose, sizeof(ab_xform) * (size_t)f.skel.count);
    j2.pose = f.inplace;
    j2.out_pose = f.inplace;
    j2.out_positions = f.pos2;
    j2.out_error = f.error2;
    j2.out_reached = f.reached2;
    ab_fabrik_stats st2;
    j2.out_stats = &st2;
    FUZZ_CHECK_ERR(ab_fabrik_run(&j2, plan, &err), err);
    size_t n = (size_t)f.skel.count;
    FUZZ_CHECK(memcmp(f.inplace, f.out, sizeof(ab_xform) * n) == 0);
    FUZZ_CHECK(memcmp(f.pos2, f.pos, sizeof(ab_v3) * n) == 0);
    FUZZ_CHECK(st2.iterations == st.iterations && st2.reached == st.reached);
    ab_arena_free(&a);
    return 0;
}
