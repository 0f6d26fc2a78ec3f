/* FABRIK solver (core/fabrik.h): single chains, multiple effectors on the
 * reference character, limits, poles, rotations, degenerate input. */
#include "tests/unit/unit.h"

#include "config/config.h"
#include "config/limits.h"
#include "core/bvh.h"
#include "core/embedded.h"
#include "core/fabrik.h"
#include "core/rsqrt.h"

#define STAND "thesis/animations/protagonist/keyframes/stand.bvh"
#define MAXJ 64

#ifndef SEED
#define SEED 0x9E3779B97F4A7C15ull
#endif
static uint64_t rng = SEED;

static ab_v3 rand_unit_from(uint64_t *state)
{
    double z = unit_rng_uniform(state, -1, 1), t = unit_rng_uniform(state, 0, 2 * AB_PI);
    double r = sqrt(1 - z * z);
    return ab_v3_make(r * cos(t), r * sin(t), z);
}

static ab_v3 rand_unit(void) { return rand_unit_from(&rng); }

/* A bend of up to max_angle about a random axis (the benchmark's protocol). */
static ab_quat rand_bend(double max_angle)
{
    return ab_quat_axis_angle(rand_unit(), unit_rng_uniform(&rng, 0, max_angle));
}

static double rot_dist(ab_quat a, ab_quat b)
{
    return ab_quat_angle(ab_quat_mul(ab_quat_conj(a), b));
}

/* ------------------------------------------------------------- fixtures */

static ab_joint chain_joints[MAXJ];
static char chain_names[MAXJ][8];

/* A chain of `bones` bones along +Y, lengths from `len` (or 1). */
static ab_skel make_chain(int bones, const double *len)
{
    ab_skel s = {bones + 1, 0, chain_joints};
    for (int i = 0; i <= bones; i++) {
        ab_joint *j = &chain_joints[i];
        memset(j, 0, sizeof *j);
        snprintf(chain_names[i], sizeof chain_names[i], "j%d", i);
        j->name = chain_names[i];
        j->parent = i - 1;
        j->offset = i ? ab_v3_make(0, len ? len[i - 1] : 1.0, 0) : ab_v3_make(0, 0, 0);
        j->rest_rot = ab_quat_identity();
        j->rest_scale = ab_v3_make(1, 1, 1);
    }
    return s;
}

static bool load_stand(ab_arena *a, ab_clip *clip)
{
    const char *path = unit_shared(STAND);
    if (!path)
        return false;
    ab_err e;
    ab_err_clear(&e);
    if (!ab_bvh_read_file(path, a, clip, &e))
        fail_msg("%s: %s", path, e.msg);
    return true;
}

#define NEED_STAND(a, clip)                                                        \
    do {                                                                           \
        if (!load_stand(a, clip)) {                                                \
            const char *ci_ = getenv("CI");                                        \
            if (ci_ && strcmp(ci_, "true") == 0)                                   \
                fail_msg("missing shared test data: %s", STAND);                   \
            skip();                                                                \
        }                                                                          \
    } while (0)

static int find(const ab_skel *s, const char *name)
{
    int j = ab_skel_find(s, name);
    if (j < 0)
        fail_msg("no joint %s", name);
    return j;
}

static int first_child(const ab_skel *s, int j)
{
    for (int c = j + 1; c < s->count; c++)
        if (s->joints[c].parent == j)
            return c;
    return -1;
}

/* Limits like the benchmark's: elliptical cones with a twist range
 * everywhere, hinges at knees and elbows (axes in the parents' frames). */
static void make_limits(const ab_skel *s, ab_joint_limit *lim, ab_limit_frame *fr)
{
    const double d = AB_DEG2RAD;
    for (int j = 0; j < s->count; j++) {
        ab_joint_limit l = {0};
        int c = first_child(s, j);
        const char *n = s->joints[j].name;
        ab_v3 bone = c >= 0 ? s->joints[c].offset : ab_v3_make(0, 0, 0);
        if (c >= 0 && ab_v3_len(bone) > 0) {
            if (!strcmp(n, "rShin") || !strcmp(n, "lShin") || !strcmp(n, "rForeArm") ||
                !strcmp(n, "lForeArm")) {
                l.type = AB_LIMIT_HINGE;
                l.axis = n[1] == 'S' ? ab_v3_make(1, 0, 0) : ab_v3_make(0, 0, 1);
                l.min = -150 * d;
                l.max = 150 * d;
            } else {
                l.type = AB_LIMIT_BALL;
                l.axis = bone;
                l.cone[AB_CONE_UP] = 70 * d;
                l.cone[AB_CONE_SIDE] = 85 * d;
                l.cone[AB_CONE_DOWN] = 50 * d;
                l.cone[AB_CONE_OTHER] = 90 * d;
                l.twist = 1;
                l.twist_min = -40 * d;
                l.twist_max = 45 * d;
            }
        }
        lim[j] = l;
        ab_err e;
        ab_err_clear(&e);
        if (!ab_limit_prepare(&l, bone, j, &fr[j], &e))
            fail_msg("limit %s: %s", n, e.msg);
    }
}

/* Rest pose with every joint bent (limited if fr is given); targets are the
 * effector joints' positions in it. */
static void bent_targets(const ab_skel *s, const ab_limit_frame *fr, double max_angle,
                         const int *eff, int neff, ab_v3 *targets)
{
    ab_xform pose[MAXJ], model[MAXJ];
    ab_pose_rest(s, pose);
    for (int j = 0; j < s->count; j++) {
        ab_quat b = rand_bend(max_angle);
        if (fr)
            b = ab_limit_clamp(&fr[j], b);
        pose[j].r = ab_quat_mul(b, s->joints[j].rest_rot);
    }
    ab_pose_to_model(s, pose, NULL, model);
    for (int e = 0; e < neff; e++)
        targets[e] = model[eff[e]].t;
}

typedef struct solve_out {
    ab_xform pose[MAXJ];
    ab_v3 pos[MAXJ];
    double err[8];
    unsigned char reached[8];
    ab_fabrik_stats st;
} solve_out;

static void job_init(ab_fabrik_job *job, const ab_skel *s, const ab_xform *pose,
                     const ab_fabrik_effector *eff, int neff, solve_out *o)
{
    memset(job, 0, sizeof *job);
    job->skel = s;
    job->pose = pose;
    job->effectors = eff;
    job->neffectors = neff;
    job->out_pose = o->pose;
    job->out_count = MAXJ;
    job->out_positions = o->pos;
    job->out_error = o->err;
    job->out_reached = o->reached;
    job->out_neffectors = 8;
    job->out_stats = &o->st;
}

static void run_ok(const ab_fabrik_job *job)
{
    ab_arena a;
    ab_arena_init(&a);
    ab_err e;
    ab_err_clear(&e);
    if (!ab_fabrik_solve(job, &a, &e))
        fail_msg("solve: %s", e.msg);
    ab_arena_free(&a);
}

static bool all_finite(const ab_skel *s, const solve_out *o)
{
    for (int j = 0; j < s->count; j++) {
        const ab_xform *x = &o->pose[j];
        if (!ab_v3_finite(x->t) || !ab_v3_finite(x->s) || !ab_v3_finite(o->pos[j]) ||
            !isfinite(x->r.x + x->r.y + x->r.z + x->r.w))
            return false;
    }
    return true;
}

/* Bone lengths of the output equal the input's (1e-5 relative), and
 * forward kinematics of the output puts every joint where the solver says
 * (1e-4). */
static void check_rigid(const ab_skel *s, const ab_xform *in, const ab_xform *root,
                        const solve_out *o)
{
    ab_xform mi[MAXJ], mo[MAXJ];
    ab_pose_to_model(s, in, root, mi);
    ab_pose_to_model(s, o->pose, root, mo);
    for (int j = 0; j < s->count; j++) {
        int p = s->joints[j].parent;
        assert_true(ab_v3_dist(mo[j].t, o->pos[j]) <= 1e-4);
        assert_near(ab_quat_dot(o->pose[j].r, o->pose[j].r), 1.0, 1e-12);
        if (p < 0)
            continue;
        double li = ab_v3_dist(mi[j].t, mi[p].t), lo = ab_v3_dist(mo[j].t, mo[p].t);
        assert_true(fabs(lo - li) <= 1e-5 * (li > 1 ? li : 1));
    }
}

/* ------------------------------------------------------------- validation */

static void test_validation(void **state)
{
    (void)state;
    rng = SEED;
    ab_skel s = make_chain(3, NULL);
    ab_xform rest[MAXJ];
    ab_pose_rest(&s, rest);
    ab_fabrik_effector eff = {.joint = 3, .target = {1, 1, 0}};
    solve_out o;
    ab_fabrik_job job;
    ab_arena a;
    ab_arena_init(&a);
    ab_err e;
    /* each spoilt field in turn */
    for (int k = 0; k < 16; k++) {
        job_init(&job, &s, rest, &eff, 1, &o);
        ab_fabrik_effector f = eff;
        ab_xform bad[MAXJ];
        memcpy(bad, rest, sizeof bad);
        ab_fabrik_pole pole = {2, {0, 0, 1}};
        ab_errcode want = AB_E_OK;
        job.effectors = &f;
        switch (k) {
        case 0: f.target.x = NAN; want = AB_E_NUMBER; break;
        case 1: f.target.z = INFINITY; want = AB_E_NUMBER; break;
        case 2: f.joint = 0; want = AB_E_RANGE; break;           /* a root */
        case 3: f.joint = 9; want = AB_E_RANGE; break;
        case 4: f.weight = -1; want = AB_E_RANGE; break;
        case 5: f.chain = -2; want = AB_E_RANGE; break;
        case 6: f.has_orient = 1; f.orient = (ab_quat){0, 0, 0, 0}; want = AB_E_NUMBER; break;
        case 7: job.out_count = 2; want = AB_E_USAGE; break;
        case 8: job.tolerance = -1; want = AB_E_RANGE; break;
        case 9: job.tolerance = NAN; want = AB_E_RANGE; break;
        case 10: job.iterations = AB_FABRIK_MAX_ITERATIONS + 1; want = AB_E_RANGE; break;
        case 11: bad[1].r.x = NAN; job.pose = bad; want = AB_E_NUMBER; break;
        case 12: pole.target.y = NAN; job.poles = &pole; job.npoles = 1; want = AB_E_NUMBER; break;
        case 13: job.out_neffectors = 0; want = AB_E_USAGE; break;
        case 14: job.nlimits = 2; job.limits = (ab_joint_limit[2]){{0}}; want = AB_E_USAGE; break;
        case 15: break; /* the unspoilt job */
        }
        ab_err_clear(&e);
        bool ok = ab_fabrik_validate(&job, &e);
        if (want == AB_E_OK) {
            assert_true(ok);
            continue;
        }
        if (ok)
            fail_msg("case %d validated", k);
        assert_int_equal(e.code, want);
        /* run and solve validate first and write nothing */
        memset(&o, 0x5a, sizeof o);
        ab_err_clear(&e);
        assert_false(ab_fabrik_solve(&job, &a, &e));
        assert_int_equal(e.code, want);
        assert_true(o.st.iterations == 0x5a5a5a5a);
    }
    /* a pole must sit in the middle of two bones on one chain */
    job_init(&job, &s, rest, &eff, 1, &o);
    ab_fabrik_pole pole = {3, {0, 0, 1}};
    job.poles = &pole;
    job.npoles = 1;
    ab_err_clear(&e);
    assert_false(ab_fabrik_solve(&job, &a, &e));
    assert_int_equal(e.code, AB_E_RANGE);
    pole.joint = 2;
    ab_err_clear(&e);
    assert_true(ab_fabrik_solve(&job, &a, &e));
    ab_arena_free(&a);
}

static void test_plan_mismatch(void **state)
{
    (void)state;
    rng = SEED;
    ab_skel s = make_chain(4, NULL);
    ab_xform rest[MAXJ];
    ab_pose_rest(&s, rest);
    ab_fabrik_effector eff = {.joint = 4, .target = {1, 2, 0}};
    solve_out o;
    ab_fabrik_job job;
    job_init(&job, &s, rest, &eff, 1, &o);
    ab_arena a;
    ab_arena_init(&a);
    ab_fabrik_plan *plan;
    ab_err e;
    ab_err_clear(&e);
    assert_true(ab_fabrik_plan_build(&job, &a, &plan, &e));
    ab_fabrik_effector other = eff;
    other.joint = 3;
    job.effectors = &other;
    ab_err_clear(&e);
    assert_false(ab_fabrik_run(&job, plan, &e));
    assert_int_equal(e.code, AB_E_MISMATCH);
    other = eff;
    other.chain = 2;
    ab_err_clear(&e);
    assert_false(ab_fabrik_run(&job, plan, &e));
    assert_int_equal(e.code, AB_E_MISMATCH);
    job.effectors = &eff;
    ab_joint_limit lim[MAXJ] = {{0}};
    job.limits = lim;
    job.nlimits = s.count;
    ab_err_clear(&e);
    assert_false(ab_fabrik_run(&job, plan, &e));
    assert_int_equal(e.code, AB_E_MISMATCH);
    job.limits = NULL;
    job.nlimits = 0;
    ab_err_clear(&e);
    assert_true(ab_fabrik_run(&job, plan, &e));
    ab_arena_free(&a);
}

/* ------------------------------------------------------------- single chains */

/* Reachable random targets: nearly all reached, the mean well under the
 * iteration cap, hardly any solve running into it (the few that do are
 * targets within a hair of full reach, where FABRIK crawls). */
static void chain_convergence(int bones, int sets, double max_mean)
{
    double len[16];
    for (int i = 0; i < bones; i++)
        len[i] = unit_rng_uniform(&rng, 0.5, 1.5);
    ab_skel s = make_chain(bones, len);
    ab_xform rest[MAXJ];
    ab_pose_rest(&s, rest);
    int end = bones, cap = AB_FABRIK_DEFAULT_ITERATIONS, at_cap = 0, reached = 0;
    double sum = 0;
    for (int k = 0; k < sets; k++) {
        ab_fabrik_effector eff = {.joint = end};
        bent_targets(&s, NULL, 60 * AB_DEG2RAD, &end, 1, &eff.target);
        solve_out o;
        ab_fabrik_job job;
        job_init(&job, &s, rest, &eff, 1, &o);
        run_ok(&job);
        reached += o.reached[0];
        assert_true(o.reached[0] == (o.err[0] <= AB_FABRIK_DEFAULT_TOLERANCE));
        assert_true(o.st.iterations >= 1 && o.st.iterations <= cap);
        check_rigid(&s, rest, NULL, &o);
        assert_near(ab_v3_dist(o.pos[end], eff.target), o.err[0], 1e-12);
        sum += o.st.iterations;
        at_cap += o.st.iterations == cap;
    }
    double mean = sum / sets;
    if (!(mean <= max_mean))
        fail_msg("%d bones: mean %.2f iterations (cap %d)", bones, mean, cap);
    if (reached < sets * 99 / 100 || at_cap > sets / 100)
        fail_msg("%d bones: %d of %d reached, %d at the cap", bones, reached, sets, at_cap);
}

static void test_chain_convergence(void **state)
{
    (void)state;
    rng = SEED;
    chain_convergence(4, 400, 7.0);
    chain_convergence(10, 200, 7.0);
}

/* Largest move of any joint between solves of targets a small step apart
 * along a curve (the largest step in *step), each solved from the same
 * input (frame-by-frame animation). */
static double largest_jump(const ab_skel *s, const ab_xform *rest, int plain, int steps,
                           double *step)
{
    int end = s->count - 1;
    double r = 0.55 * end;
    ab_v3 prev[MAXJ], prev_target = {0, 0, 0};
    double worst = 0;
    *step = 0;
    for (int k = 0; k <= steps; k++) {
        double t = 0.2 + 1.2 * k / steps;
        ab_fabrik_effector eff = {.joint = end,
                                  .target = ab_v3_make(r * sin(t), r * cos(t), 0.3 * end * sin(3 * t))};
        solve_out o;
        ab_fabrik_job job;
        job_init(&job, s, rest, &eff, 1, &o);
        job.plain = plain;
        run_ok(&job);
        assert_true(o.reached[0]);
        if (k > 0) {
            *step = fmax(*step, ab_v3_dist(eff.target, prev_target));
            for (int j = 0; j <= end; j++)
                worst = fmax(worst, ab_v3_dist(o.pos[j], prev[j]));
        }
        memcpy(prev, o.pos, sizeof prev);
        prev_target = eff.target;
    }
    return worst;
}

/* job.plain: the solved pose follows a target that moves in small steps
 * (no joint moves more than a few times the target's step; measured 2.1
 * times), where the accelerated solve of this redundant chain jumps between
 * solutions (10 times). */
static void test_plain_follows_targets(void **state)
{
    (void)state;
    ab_skel s = make_chain(3, NULL);
    ab_xform rest[MAXJ];
    ab_pose_rest(&s, rest);
    double step, jump = largest_jump(&s, rest, 1, 600, &step);
    if (!(jump <= 4 * step))
        fail_msg("plain: a joint moved %.4f for a target step of %.4f", jump, step);
}

static void test_unreachable_stretches(void **state)
{
    (void)state;
    rng = SEED;
    double len[4] = {1, 2, 0.5, 1.5};
    ab_skel s = make_chain(4, len);
    ab_xform rest[MAXJ];
    ab_pose_rest(&s, rest);
    rest[1].r = ab_quat_axis_angle(ab_v3_make(0, 0, 1), 0.7); /* start bent */
    rest[3].r = ab_quat_axis_angle(ab_v3_make(1, 0, 0), -0.4);
    ab_fabrik_effector eff = {.joint = 4, .target = {3, 6, -4}};
    solve_out o;
    ab_fabrik_job job;
    job_init(&job, &s, rest, &eff, 1, &o);
    run_ok(&job);
    assert_int_equal(o.st.iterations, 1);
    assert_false(o.reached[0]);
    double reach = 5, dist = ab_v3_len(eff.target);
    assert_near(o.err[0], dist - reach, 1e-9);
    ab_v3 dir = ab_v3_scale(eff.target, 1.0 / dist);
    double along = 0;
    for (int j = 1; j <= 4; j++) {
        along += len[j - 1];
        assert_true(ab_v3_dist(o.pos[j], ab_v3_scale(dir, along)) < 1e-9);
    }
    check_rigid(&s, rest, NULL, &o);
    /* exactly at full reach: reached in the same single pass */
    eff.target = ab_v3_scale(dir, reach);
    run_ok(&job);
    assert_int_equal(o.st.iterations, 1);
    assert_true(o.reached[0]);
}

static void test_within_tolerance_is_bit_exact(void **state)
{
    (void)state;
    rng = SEED;
    ab_skel s = make_chain(5, NULL);
    ab_xform in[MAXJ], model[MAXJ];
    ab_pose_rest(&s, in);
    for (int j = 0; j < s.count; j++)
        in[j].r = rand_bend(0.8);
    ab_pose_to_model(&s, in, NULL, model);
    ab_fabrik_effector eff = {.joint = 5, .target = ab_v3_add(model[5].t, ab_v3_make(4e-4, -5e-4, 3e-4))};
    solve_out o;
    ab_fabrik_job job;
    job_init(&job, &s, in, &eff, 1, &o);
    run_ok(&job);
    assert_int_equal(o.st.iterations, 0);
    assert_true(o.reached[0]);
    assert_memory_equal(o.pose, in, (size_t)s.count * sizeof *in);
    /* in place too */
    ab_xform work[MAXJ];
    memcpy(work, in, sizeof work);
    job.pose = work;
    job.out_pose = work;
    run_ok(&job);
    assert_int_equal(o.st.iterations, 0);
    assert_memory_equal(work, in, (size_t)s.count * sizeof *in);
    /* a target just outside the tolerance does move it */
    eff.target = ab_v3_add(model[5].t, ab_v3_make(2e-3, 0, 0));
    job.pose = in;
    job.out_pose = o.pose;
    run_ok(&job);
    assert_true(o.st.iterations >= 1);
    assert_true(o.reached[0]);
}

/* An orientation asked of an effector already within tolerance is still
 * applied (0 iterations, every other joint bit for bit the input), limited
 * by the joint's limit. */
static void test_orientation_within_tolerance(void **state)
{
    (void)state;
    rng = SEED;
    ab_skel s = make_chain(5, NULL);
    ab_xform in[MAXJ], model[MAXJ], mo[MAXJ];
    ab_pose_rest(&s, in);
    for (int j = 0; j < s.count; j++)
        in[j].r = rand_bend(0.8);
    ab_pose_to_model(&s, in, NULL, model);
    ab_quat want = ab_quat_norm((ab_quat){0.1, 0.7, -0.3, 0.6});
    assert_true(rot_dist(model[5].r, want) > 0.5);
    ab_fabrik_effector eff = {.joint = 5,
                              .target = ab_v3_add(model[5].t, ab_v3_make(4e-4, -5e-4, 3e-4)),
                              .has_orient = 1,
                              .orient = {want.x * 2.5, want.y * 2.5, want.z * 2.5, want.w * 2.5}};
    solve_out o;
    ab_fabrik_job job;
    job_init(&job, &s, in, &eff, 1, &o);
    run_ok(&job);
    assert_int_equal(o.st.iterations, 0);
    assert_true(o.reached[0]);
    assert_memory_equal(o.pose, in, 5 * sizeof *in);
    assert_memory_equal(&o.pose[5].t, &in[5].t, sizeof in[5].t);
    assert_memory_equal(&o.pose[5].s, &in[5].s, sizeof in[5].s);
    ab_pose_to_model(&s, o.pose, NULL, mo);
    assert_true(rot_dist(mo[5].r, want) < 1e-12);
    for (int j = 0; j < s.count; j++)
        assert_true(ab_v3_dist(o.pos[j], model[j].t) < 1e-12);
    /* in place: the same */
    ab_xform work[MAXJ];
    memcpy(work, in, sizeof work);
    job.pose = work;
    job.out_pose = work;
    run_ok(&job);
    assert_int_equal(o.st.iterations, 0);
    assert_memory_equal(work, in, 5 * sizeof *in);
    assert_memory_equal(&work[5].r, &o.pose[5].r, sizeof work[5].r);
    job.pose = in;
    job.out_pose = o.pose;
    /* a hinge on the end joint limits the orientation */
    ab_joint_limit lim[MAXJ] = {{0}};
    lim[5].type = AB_LIMIT_HINGE;
    lim[5].axis = ab_v3_make(1, 0, 0);
    lim[5].min = -0.2;
    lim[5].max = 0.2;
    ab_limit_frame fr;
    ab_err e;
    ab_err_clear(&e);
    assert_true(ab_limit_prepare(&lim[5], ab_v3_make(0, 0, 0), 5, &fr, &e));
    job.limits = lim;
    job.nlimits = s.count;
    run_ok(&job);
    assert_int_equal(o.st.iterations, 0);
    assert_memory_equal(o.pose, in, 5 * sizeof *in);
    assert_true(ab_limit_excess(&fr, o.pose[5].r) <= 1e-9);
    assert_true(rot_dist(o.pose[5].r, in[5].r) > 1e-3);
    /* the same orientation when the chain has to move first */
    eff.target = ab_v3_add(model[5].t, ab_v3_make(0.5, 0, 0));
    job.limits = NULL;
    job.nlimits = 0;
    run_ok(&job);
    assert_true(o.st.iterations >= 1);
    ab_pose_to_model(&s, o.pose, NULL, mo);
    assert_true(rot_dist(mo[5].r, want) < 1e-12);
}

static void test_in_place_matches(void **state)
{
    (void)state;
    rng = SEED;
    ab_arena a;
    ab_arena_init(&a);
    ab_clip clip;
    NEED_STAND(&a, &clip);
    const ab_skel *s = &clip.skel;
    ab_xform pose[MAXJ], work[MAXJ];
    ab_pose_from_channels(s, clip.values, pose);
    int eff_j[4] = {find(s, "rHand"), find(s, "lHand"), find(s, "rFoot"), find(s, "lFoot")};
    ab_fabrik_effector eff[4] = {{0}};
    ab_v3 t[4];
    bent_targets(s, NULL, 30 * AB_DEG2RAD, eff_j, 4, t);
    for (int e = 0; e < 4; e++) {
        eff[e].joint = eff_j[e];
        eff[e].target = t[e];
    }
    solve_out o;
    ab_fabrik_job job;
    job_init(&job, s, pose, eff, 4, &o);
    run_ok(&job);
    memcpy(work, pose, sizeof work);
    job.pose = work;
    job.out_pose = work;
    run_ok(&job);
    assert_memory_equal(work, o.pose, (size_t)s->count * sizeof *work);
    ab_arena_free(&a);
}

static void test_twist_survives(void **state)
{
    (void)state;
    rng = SEED;
    /* A chain with twisted joints and a side branch off joint 2. */
    ab_joint js[7];
    const char *names[7] = {"a", "b", "c", "d", "e", "side", "side.End"};
    int parent[7] = {-1, 0, 1, 2, 3, 2, 5};
    ab_v3 off[7] = {{0, 0, 0}, {0, 1, 0}, {0, 1.5, 0}, {0, 1, 0.2}, {0, 1, 0}, {0.7, 0, 0}, {0, 0.5, 0}};
    for (int i = 0; i < 7; i++) {
        memset(&js[i], 0, sizeof js[i]);
        js[i].name = names[i];
        js[i].parent = parent[i];
        js[i].offset = off[i];
        js[i].rest_rot = ab_quat_identity();
        js[i].rest_scale = ab_v3_make(1, 1, 1);
    }
    ab_skel s = {7, 0, js};
    ab_xform in[MAXJ], mi[MAXJ], mo[MAXJ];
    ab_pose_rest(&s, in);
    for (int t = 0; t < 50; t++) {
        for (int j = 0; j < 5; j++)
            in[j].r = ab_quat_mul(rand_bend(0.5), ab_quat_axis_angle(ab_v3_make(0, 1, 0), 0.9));
        ab_pose_to_model(&s, in, NULL, mi);
        ab_fabrik_effector eff = {.joint = 4, .target = ab_v3_add(mi[4].t, ab_v3_scale(rand_unit(), 0.8))};
        solve_out o;
        ab_fabrik_job job;
        job_init(&job, &s, in, &eff, 1, &o);
        run_ok(&job);
        ab_pose_to_model(&s, o.pose, NULL, mo);
        /* each moved joint turned by the minimal rotation between its input
         * and output bone directions, on top of its input rotation */
        for (int j = 0; j < 4; j++) {
            int c = j + 1;
            ab_v3 di = ab_v3_norm_or(ab_v3_sub(mi[c].t, mi[j].t), ab_v3_make(0, 1, 0));
            ab_v3 dout = ab_v3_norm_or(ab_v3_sub(mo[c].t, mo[j].t), ab_v3_make(0, 1, 0));
            ab_quat want = ab_quat_mul(ab_quat_from_to(di, dout), mi[j].r);
            assert_true(rot_dist(mo[j].r, want) < 1e-9);
        }
        /* the side branch moves rigidly with its parent */
        ab_v3 rel_in = ab_quat_rotate(ab_quat_conj(mi[2].r), ab_v3_sub(mi[6].t, mi[2].t));
        ab_v3 rel_out = ab_quat_rotate(ab_quat_conj(mo[2].r), ab_v3_sub(mo[6].t, mo[2].t));
        assert_true(ab_v3_dist(rel_in, rel_out) < 1e-9);
        assert_memory_equal(&o.pose[5], &in[5], sizeof in[5]);
    }
    /* A bone whose direction does not change keeps its rotation, twist
     * and all: a straight chain pulled along its own line past its reach
     * stays as it is. */
    double len[4] = {1, 1, 1, 1};
    ab_skel c = make_chain(4, len);
    ab_xform cin[MAXJ];
    ab_pose_rest(&c, cin);
    for (int j = 0; j < c.count; j++)
        cin[j].r = ab_quat_axis_angle(ab_v3_make(0, 1, 0), 0.3 * (j + 1));
    ab_fabrik_effector eff = {.joint = 4, .target = {0, 5, 0}};
    solve_out o;
    ab_fabrik_job job;
    job_init(&job, &c, cin, &eff, 1, &o);
    run_ok(&job);
    assert_true(all_finite(&c, &o));
    for (int j = 0; j < c.count; j++)
        assert_true(rot_dist(o.pose[j].r, cin[j].r) < 1e-12);
}

/* A straight chain asked to reach a point on its own line nearer than its
 * reach (a straight leg raising its foot along itself), or all but on it:
 * every pull lies along the line, and the chain stayed straight, its end
 * where it was. It folds and reaches. */
static void test_straight_chain_folds(void **state)
{
    (void)state;
    for (int bones = 2; bones <= 6; bones += 2) {
        double len[6] = {1, 1, 1, 1, 1, 1};
        ab_skel c = make_chain(bones, len);
        ab_xform cin[MAXJ];
        ab_pose_rest(&c, cin);
        for (int k = 0; k < 3; k++) {
            /* on the line, 1e-4 off it, and on it with a twisted input */
            ab_fabrik_effector eff = {.joint = bones, .target = {k == 1 ? 1e-4 : 0, bones - 0.5, 0}};
            if (k == 2)
                for (int j = 0; j < c.count; j++)
                    cin[j].r = ab_quat_axis_angle(ab_v3_make(0, 1, 0), 0.3 * (j + 1));
            solve_out o;
            ab_fabrik_job job;
            job_init(&job, &c, cin, &eff, 1, &o);
            run_ok(&job);
            if (!o.reached[0])
                fail_msg("%d bones, target %d: error %g after %d iterations", bones, k, o.err[0],
                         o.st.iterations);
            check_rigid(&c, cin, NULL, &o);
        }
    }
}

static void test_orientation_target(void **state)
{
    (void)state;
    rng = SEED;
    ab_skel s = make_chain(4, NULL);
    ab_xform rest[MAXJ], mo[MAXJ];
    ab_pose_rest(&s, rest);
    ab_quat want = ab_quat_norm((ab_quat){0.3, -0.2, 0.5, 0.8});
    ab_fabrik_effector eff = {.joint = 3, .target = {1.2, 1.9, 0.4}, .has_orient = 1,
                              .orient = ab_quat_mul(want, (ab_quat){0, 0, 0, 3})};
    solve_out o;
    ab_fabrik_job job;
    job_init(&job, &s, rest, &eff, 1, &o);
    run_ok(&job);
    assert_true(o.reached[0]);
    ab_pose_to_model(&s, o.pose, NULL, mo);
    assert_true(rot_dist(mo[3].r, want) < 1e-9);
    check_rigid(&s, rest, NULL, &o);
    /* without one the end joint keeps its local rotation */
    eff.has_orient = 0;
    run_ok(&job);
    assert_memory_equal(&o.pose[3].r, &rest[3].r, sizeof rest[3].r);
}

static void test_root_transform(void **state)
{
    (void)state;
    rng = SEED;
    ab_skel s = make_chain(4, NULL);
    ab_xform rest[MAXJ], mo[MAXJ];
    ab_pose_rest(&s, rest);
    ab_xform root = {{5, -2, 1}, ab_quat_axis_angle(ab_v3_make(1, 0, 0), 1.1), {2, 2, 2}};
    int end = 4;
    ab_v3 local_t;
    bent_targets(&s, NULL, 1.0, &end, 1, &local_t);
    ab_fabrik_effector eff = {.joint = 4, .target = ab_xform_point(root, local_t)};
    solve_out o;
    ab_fabrik_job job;
    job_init(&job, &s, rest, &eff, 1, &o);
    job.root = &root;
    run_ok(&job);
    assert_true(o.reached[0]);
    check_rigid(&s, rest, &root, &o);
    ab_pose_to_model(&s, o.pose, &root, mo);
    assert_true(ab_v3_dist(mo[4].t, eff.target) <= AB_FABRIK_DEFAULT_TOLERANCE + 1e-9);
}

/* ------------------------------------------------------------- the reference character */

static void humanoid_case(const ab_skel *s, const char **names, int neff, const char **subs,
                          int nsub, int sets)
{
    int ej[5];
    for (int e = 0; e < neff; e++)
        ej[e] = find(s, names[e]);
    ab_xform rest[MAXJ];
    ab_pose_rest(s, rest);
    ab_fabrik_effector eff[5];
    memset(eff, 0, sizeof eff);
    for (int e = 0; e < neff; e++)
        eff[e].joint = ej[e];
    solve_out o;
    ab_fabrik_job job;
    job_init(&job, s, rest, eff, neff, &o);
    ab_arena a;
    ab_arena_init(&a);
    ab_fabrik_plan *plan;
    ab_err e;
    ab_err_clear(&e);
    ab_v3 t[5];
    for (int k = 0; k < neff; k++)
        eff[k].target = ab_v3_make(0, 0, 0);
    assert_true(ab_fabrik_plan_build(&job, &a, &plan, &e));
    /* sub-bases: exactly the expected joints, nested ones included */
    int sb[8];
    assert_int_equal(ab_fabrik_plan_subbases(plan, sb, 8), nsub);
    for (int k = 0; k < nsub; k++)
        assert_string_equal(s->joints[sb[k]].name, subs[k]);
    assert_int_equal(ab_fabrik_plan_groups(plan), 1);
    int reached = 0;
    for (int k = 0; k < sets; k++) {
        bent_targets(s, NULL, 60 * AB_DEG2RAD, ej, neff, t);
        for (int q = 0; q < neff; q++)
            eff[q].target = t[q];
        ab_err_clear(&e);
        assert_true(ab_fabrik_run(&job, plan, &e));
        reached += o.st.reached == neff;
        assert_true(all_finite(s, &o));
        check_rigid(s, rest, NULL, &o);
        for (int q = 0; q < neff; q++)
            assert_near(ab_v3_dist(o.pos[ej[q]], t[q]), o.err[q], 1e-9);
    }
    if (reached < sets * 95 / 100)
        fail_msg("%d effectors: %d of %d target sets reached", neff, reached, sets);
    ab_arena_free(&a);
}

static void test_humanoid_effectors(void **state)
{
    (void)state;
    rng = SEED;
    ab_arena a;
    ab_arena_init(&a);
    ab_clip clip;
    NEED_STAND(&a, &clip);
    const ab_skel *s = &clip.skel;
    const char *two[] = {"rHand", "lHand"};
    const char *three[] = {"rHand", "lHand", "head"};
    const char *four[] = {"rHand", "lHand", "rFoot", "lFoot"};
    const char *five[] = {"rHand", "lHand", "rFoot", "lFoot", "head"};
    const char *chest[] = {"chest"}, *both[] = {"hip", "chest"};
    humanoid_case(s, two, 2, chest, 1, 100);
    humanoid_case(s, three, 3, chest, 1, 100);
    humanoid_case(s, four, 4, both, 2, 100);
    humanoid_case(s, five, 5, both, 2, 100);
    ab_arena_free(&a);
}

/* The passes' reciprocal square root (core/rsqrt.h): the fast path is
 * good to 1e-8 relative over the range it serves, the exact one is
 * l / sqrt(x) itself, and 1e300 and above always go the exact way. */
static void test_div_sqrt(void **state)
{
    (void)state;
    bool fast = ab_rsqrt_fast_available();
    double worst = 0;
    for (double x = 1e-30; x < 1e300; x *= 1.37) {
        double want = 2.5 / sqrt(x);
        assert_true(ab_div_sqrt(2.5, x, false) == want);
        double rel = fabs(ab_div_sqrt(2.5, x, fast) / want - 1.0);
        worst = rel > worst ? rel : worst;
    }
    assert_true(worst < 1e-8);
    assert_true(ab_div_sqrt(1.0, 4e300, fast) == 1.0 / sqrt(4e300));
    assert_true(isfinite(ab_div_sqrt(1.0, 1.7e308, fast)));
    print_message("fast reciprocal square root %s; worst relative error %.2e\n",
                  fast ? "in use" : "not available (exact path only)", worst);
}

/* The same solves with the fast reciprocal square root and with exact
 * lengths land within 1e-6 of the chain's reach of each other, in the same
 * number of iterations nearly always, and both are rigid. */
static void fast_exact_case(const ab_skel *s, const int *eff_joint, int neff,
                            const ab_joint_limit *lim, const ab_limit_frame *fr, int sets,
                            double reach)
{
    ab_xform rest[MAXJ];
    ab_pose_rest(s, rest);
    int same_it = 0;
    for (int k = 0; k < sets; k++) {
        ab_fabrik_effector eff[5];
        ab_v3 targets[5];
        memset(eff, 0, sizeof eff);
        bent_targets(s, fr, 60 * AB_DEG2RAD, eff_joint, neff, targets);
        for (int e = 0; e < neff; e++)
            eff[e].joint = eff_joint[e], eff[e].target = targets[e];
        solve_out o[2];
        for (int exact = 0; exact < 2; exact++) {
            ab_fabrik_job job;
            job_init(&job, s, rest, eff, neff, &o[exact]);
            job.limits = lim;
            job.nlimits = lim ? s->count : 0;
            job.exact_math = exact;
            run_ok(&job);
            check_rigid(s, rest, NULL, &o[exact]);
        }
        if (o[0].st.iterations != o[1].st.iterations)
            continue;
        same_it++;
        for (int j = 0; j < s->count; j++)
            if (!(ab_v3_dist(o[0].pos[j], o[1].pos[j]) <= 1e-6 * reach))
                fail_msg("set %d joint %s: fast and exact %.3g apart", k, s->joints[j].name,
                         ab_v3_dist(o[0].pos[j], o[1].pos[j]));
    }
    if (same_it < sets * 98 / 100)
        fail_msg("only %d of %d solves took the same iterations fast and exact", same_it, sets);
}

static void test_fast_matches_exact(void **state)
{
    (void)state;
    rng = SEED;
    ab_skel c = make_chain(10, NULL);
    int end = 10;
    fast_exact_case(&c, &end, 1, NULL, NULL, 300, 10);
    ab_arena a;
    ab_arena_init(&a);
    ab_clip clip;
    NEED_STAND(&a, &clip);
    const ab_skel *s = &clip.skel;
    int four[4] = {find(s, "rHand"), find(s, "lHand"), find(s, "rFoot"), find(s, "lFoot")};
    fast_exact_case(s, four, 4, NULL, NULL, 200, 100);
    ab_joint_limit lim[MAXJ];
    ab_limit_frame fr[MAXJ];
    make_limits(s, lim, fr);
    fast_exact_case(s, four, 4, lim, fr, 200, 100);
    ab_arena_free(&a);
}

/* The reference engine collapsed the bones from a sub-base to its child
 * chains (chest->neck, chest->collars) to zero length. Here the chest and
 * its children stay one rigid body. */
static void test_chest_bones_keep_length(void **state)
{
    (void)state;
    rng = SEED;
    ab_arena a;
    ab_arena_init(&a);
    ab_clip clip;
    NEED_STAND(&a, &clip);
    const ab_skel *s = &clip.skel;
    ab_xform in[MAXJ], mi[MAXJ], mo[MAXJ];
    ab_pose_from_channels(s, clip.values, in); /* the stand pose itself */
    ab_pose_to_model(s, in, NULL, mi);
    const char *names[5] = {"rHand", "lHand", "rFoot", "lFoot", "head"};
    int chest = find(s, "chest");
    int kids[3] = {find(s, "neck"), find(s, "rCollar"), find(s, "lCollar")};
    for (int t = 0; t < 40; t++) {
        ab_fabrik_effector eff[5];
        memset(eff, 0, sizeof eff);
        for (int e = 0; e < 5; e++) {
            eff[e].joint = find(s, names[e]);
            /* pulls of several units in every direction, reachable or not */
            eff[e].target = ab_v3_add(mi[eff[e].joint].t, ab_v3_scale(rand_unit(), unit_rng_uniform(&rng, 1, 12)));
        }
        solve_out o;
        ab_fabrik_job job;
        job_init(&job, s, in, eff, 5, &o);
        run_ok(&job);
        assert_true(o.st.iterations >= 1);
        ab_pose_to_model(s, o.pose, NULL, mo);
        for (int k = 0; k < 3; k++) {
            double li = ab_v3_dist(mi[kids[k]].t, mi[chest].t);
            assert_true(li > 1);
            assert_near(ab_v3_dist(o.pos[kids[k]], o.pos[chest]), li, 1e-9 * li);
            assert_near(ab_v3_dist(mo[kids[k]].t, mo[chest].t), li, 1e-9 * li);
            /* where the child sits in the chest's frame does not change */
            ab_v3 ri = ab_quat_rotate(ab_quat_conj(mi[chest].r), ab_v3_sub(mi[kids[k]].t, mi[chest].t));
            ab_v3 ro = ab_quat_rotate(ab_quat_conj(mo[chest].r), ab_v3_sub(o.pos[kids[k]], o.pos[chest]));
            assert_true(ab_v3_dist(ri, ro) < 1e-9 * li);
        }
        check_rigid(s, in, NULL, &o);
    }
    ab_arena_free(&a);
}

/* The reference humanoid's stand pose with the benchmark's limits (make_limits)
 * and its rest pose; skips the test without the shared data, as NEED_STAND. */
typedef struct limited_stand {
    ab_arena a;
    ab_clip clip;
    ab_joint_limit lim[MAXJ];
    ab_limit_frame fr[MAXJ];
    ab_xform rest[MAXJ];
} limited_stand;

static void limited_stand_load(limited_stand *h)
{
    ab_arena_init(&h->a);
    NEED_STAND(&h->a, &h->clip);
    make_limits(&h->clip.skel, h->lim, h->fr);
    ab_pose_rest(&h->clip.skel, h->rest);
}

static void test_limits_honoured(void **state)
{
    (void)state;
    rng = SEED;
    limited_stand h;
    limited_stand_load(&h);
    const ab_skel *s = &h.clip.skel;
    /* hands; hands and head (the neck's cone under the chest, a sub-base,
     * decides where the chest can go); hands and feet; all five */
    const char *names[4][5] = {{"rHand", "lHand"},
                               {"rHand", "lHand", "head"},
                               {"rHand", "lHand", "rFoot", "lFoot"},
                               {"rHand", "lHand", "rFoot", "lFoot", "head"}};
    for (int neff = 2; neff <= 5; neff++) {
        int ej[5];
        ab_fabrik_effector eff[5];
        memset(eff, 0, sizeof eff);
        for (int e = 0; e < neff; e++)
            eff[e].joint = ej[e] = find(s, names[neff - 2][e]);
        int reached = 0, sets = 60;
        for (int k = 0; k < sets; k++) {
            ab_v3 t[5];
            /* reachable within the limits, or pulled beyond them */
            bent_targets(s, k % 3 ? h.fr : NULL, (k % 3 ? 60 : 120) * AB_DEG2RAD, ej, neff, t);
            for (int e = 0; e < neff; e++)
                eff[e].target = t[e];
            solve_out o;
            ab_fabrik_job job;
            job_init(&job, s, h.rest, eff, neff, &o);
            job.limits = h.lim;
            job.nlimits = s->count;
            run_ok(&job);
            assert_true(all_finite(s, &o));
            check_rigid(s, h.rest, NULL, &o);
            for (int j = 0; j < s->count; j++) {
                ab_quat d = ab_quat_mul(o.pose[j].r, ab_quat_conj(s->joints[j].rest_rot));
                double ex = ab_limit_excess(&h.fr[j], d);
                if (!(ex <= 1e-4))
                    fail_msg("set %d: %s is %.3g rad outside its limit", k, s->joints[j].name, ex);
            }
            if (k % 3)
                reached += o.st.reached == neff;
        }
        if (reached < sets * 2 / 3 * 85 / 100)
            fail_msg("%d effectors with limits: %d of %d reachable sets reached", neff, reached,
                     sets * 2 / 3);
    }
    /* an out-of-reach chain stretches toward its target only as far as its
     * limits let it */
    double len[4] = {1, 1, 1, 1};
    ab_skel c = make_chain(4, len);
    ab_joint_limit cl[MAXJ] = {{0}};
    ab_limit_frame cf[MAXJ];
    for (int j = 0; j < 4; j++) {
        cl[j].type = AB_LIMIT_BALL;
        for (int q = 0; q < 4; q++)
            cl[j].cone[q] = 0.3;
        ab_err e;
        ab_err_clear(&e);
        assert_true(ab_limit_prepare(&cl[j], ab_v3_make(0, 1, 0), j, &cf[j], &e));
    }
    ab_xform crest[MAXJ];
    ab_pose_rest(&c, crest);
    ab_fabrik_effector eff = {.joint = 4, .target = {20, 0, 0}};
    solve_out o;
    ab_fabrik_job job;
    job_init(&job, &c, crest, &eff, 1, &o);
    job.limits = cl;
    job.nlimits = c.count;
    run_ok(&job);
    assert_int_equal(o.st.iterations, 1);
    for (int j = 0; j < 4; j++)
        assert_true(ab_limit_excess(&cf[j], o.pose[j].r) <= 1e-4);
    assert_true(o.pos[4].x > 1.0); /* it did lean toward the target */
    ab_arena_free(&h.a);
}

/* Two bones whose lower joint is a hinge (a knee under a thigh that turns
 * freely) are solved as one limb: the triangle of the two bones gives the
 * hinge angle, so a reachable target is hit in the first pass (the passes
 * that twisted the thigh and then aimed the shin took 4 to 16), the hinge
 * bends within its range, and its other angle is taken when the nearer
 * one is out of range. */
static void test_hinged_limb_in_one_pass(void **state)
{
    (void)state;
    rng = SEED;
    double len[2] = {1.0, 0.8};
    /* with rest rotations of the identity (BVH) and not (a model's bind
     * pose): the limits are taken from the rest */
    for (int rested = 0; rested < 2; rested++) {
        ab_skel s = make_chain(2, len);
        for (int j = 0; rested && j < 3; j++)
            s.joints[j].rest_rot = rand_bend(AB_PI);
        ab_joint_limit lim[MAXJ] = {{0}};
        ab_limit_frame fr[MAXJ];
        lim[0].type = AB_LIMIT_BALL;
        for (int q = 0; q < 4; q++)
            lim[0].cone[q] = AB_PI;
        lim[1].type = AB_LIMIT_HINGE;
        lim[1].axis = ab_v3_make(1, 0, 0);
        lim[1].min = 0.0;
        lim[1].max = 150 * AB_DEG2RAD;
        for (int j = 0; j < 2; j++) {
            ab_err e;
            ab_err_clear(&e);
            ab_v3 bone = ab_quat_rotate(s.joints[j].rest_rot, s.joints[j + 1].offset);
            assert_true(ab_limit_prepare(&lim[j], bone, j, &fr[j], &e));
        }
        ab_xform rest[MAXJ];
        ab_pose_rest(&s, rest);
        for (int k = 0; k < 50; k++) {
            /* a pose within the limits: any turn of the thigh, the knee
             * bent 5 to 145 degrees */
            ab_xform pose[MAXJ], model[MAXJ];
            memcpy(pose, rest, sizeof pose);
            pose[0].r = ab_quat_mul(rand_bend(AB_PI), s.joints[0].rest_rot);
            pose[1].r = ab_quat_mul(ab_quat_axis_angle(ab_v3_make(1, 0, 0),
                                                       unit_rng_uniform(&rng, 5, 145) *
                                                           AB_DEG2RAD),
                                    s.joints[1].rest_rot);
            ab_pose_to_model(&s, pose, NULL, model);
            ab_fabrik_effector eff = {.joint = 2, .target = model[2].t};
            solve_out o;
            ab_fabrik_job job;
            job_init(&job, &s, rest, &eff, 1, &o);
            job.limits = lim;
            job.nlimits = s.count;
            run_ok(&job);
            if (o.st.iterations != 1 || !o.reached[0])
                fail_msg("rest %d, target %d: %d iterations, error %g", rested, k,
                         o.st.iterations, o.err[0]);
            check_rigid(&s, rest, NULL, &o);
            for (int j = 0; j < 2; j++) {
                ab_quat d = ab_quat_mul(o.pose[j].r, ab_quat_conj(s.joints[j].rest_rot));
                assert_true(ab_limit_excess(&fr[j], d) <= 1e-6);
            }
        }
    }
}

/* A hinged limb whose upper bone has no length (a hip joint in the same
 * place as the thigh's): the upper joint still turns, as it turns the
 * hinge's plane, so the end reaches what the lower bone can (the upper
 * joint kept its rotation, and the end missed a point at its length). */
static void test_hinged_limb_zero_upper_bone(void **state)
{
    (void)state;
    double len[2] = {0.0, 1.0};
    ab_skel s = make_chain(2, len);
    ab_joint_limit lim[MAXJ] = {{0}};
    lim[1].type = AB_LIMIT_HINGE;
    lim[1].axis = ab_v3_make(1, 0, 0);
    lim[1].min = 0.0;
    lim[1].max = 150 * AB_DEG2RAD;
    ab_xform rest[MAXJ];
    ab_pose_rest(&s, rest);
    /* points at the lower bone's length in three directions, off the
     * hinge's plane at rest */
    ab_v3 dirs[3] = {{1, 0, 0}, {0.6, 0.8, 0}, {0, 0.6, 0.8}};
    for (int k = 0; k < 3; k++) {
        ab_fabrik_effector eff = {.joint = 2, .target = dirs[k]};
        solve_out o;
        ab_fabrik_job job;
        job_init(&job, &s, rest, &eff, 1, &o);
        job.limits = lim;
        job.nlimits = s.count;
        run_ok(&job);
        if (!o.reached[0])
            fail_msg("target %d: error %g", k, o.err[0]);
        check_rigid(&s, rest, NULL, &o);
        ab_limit_frame fr;
        ab_err e;
        ab_err_clear(&e);
        assert_true(ab_limit_prepare(&lim[1], ab_v3_make(0, 1, 0), 1, &fr, &e));
        assert_true(ab_limit_excess(&fr, o.pose[1].r) <= 1e-6);
    }
}

/* The default character's stand pose with the head pulled where the
 * limits do not let it go and both feet held: the iterates oscillate. The
 * solve returns the best one (lowest summed error), so a higher cap never
 * gives a worse result, and it stops on no progress against the best. */
/* An input pose outside its limits is no answer, though it lies nearer
 * the target than any pose within them: the solve ends within the limits
 * (it handed back the input, the upper joint 80 degrees over a 35 degree
 * cone). */
static void test_input_outside_limits(void **state)
{
    (void)state;
    ab_skel s = make_chain(2, NULL);
    ab_xform pose[MAXJ];
    ab_pose_rest(&s, pose);
    pose[0].r = ab_quat_axis_angle(ab_v3_make(0, 0, 1), 80 * AB_DEG2RAD);
    pose[1].r = ab_quat_axis_angle(ab_v3_make(0, 0, 1), 40 * AB_DEG2RAD);
    ab_xform model[MAXJ];
    ab_pose_to_model(&s, pose, NULL, model);
    ab_joint_limit lim[MAXJ];
    memset(lim, 0, sizeof lim);
    lim[0].type = AB_LIMIT_BALL;
    for (int q = 0; q < 4; q++)
        lim[0].cone[q] = 35 * AB_DEG2RAD;
    ab_limit_frame fr;
    ab_err err;
    ab_err_clear(&err);
    assert_true(ab_limit_prepare(&lim[0], s.joints[1].offset, 0, &fr, &err));
    /* within reach, a little off the input's end; and on it, where an
     * input within its limits would cost no iteration */
    for (int on_end = 0; on_end < 2; on_end++) {
        ab_fabrik_effector eff = {.joint = 2, .target = model[2].t};
        if (!on_end)
            eff.target.z += 0.05;
        solve_out o;
        ab_fabrik_job job;
        job_init(&job, &s, pose, &eff, 1, &o);
        job.limits = lim;
        job.nlimits = s.count;
        run_ok(&job);
        double ex = ab_limit_excess(&fr, o.pose[0].r);
        if (!(ex <= 1e-4))
            fail_msg("target %s the end: the solved base is %.2f degrees outside its cone",
                     on_end ? "on" : "off", ex / AB_DEG2RAD);
        assert_true(o.st.iterations >= 1);
    }
}

/* The embedded character's stand pose (its clip) and its limits.cfg mapped
 * onto that skeleton (lim holds MAXJ entries). */
static void default_stand_limits(ab_arena *a, ab_clip *clip, ab_joint_limit *lim)
{
    ab_err err;
    ab_err_clear(&err);
    ab_character ch;
    if (!ab_character_load(NULL, NULL, a, &ch, &err))
        fail_msg("default character: %s", err.msg);
    const struct ab_embedded_file *f = ab_embedded_find("config/default/keyframes/stand.bvh");
    assert_non_null(f);
    if (!ab_bvh_read((const char *)f->data, f->size, "stand.bvh", a, clip, &err))
        fail_msg("stand.bvh: %s", err.msg);
    assert_true(clip->skel.count <= MAXJ);
    ab_diag d = {&err, NULL, NULL, 0};
    ab_limits_cfg cfg;
    bool found = false;
    if (!ab_limits_load_for_character(&ch, NULL, a, &cfg, &found, &d) || !found ||
        !ab_limits_map(&cfg, &ch, &clip->skel, lim, &d))
        fail_msg("limits: %s", err.msg);
}

static void test_limits_keep_best_iterate(void **state)
{
    (void)state;
    ab_arena a;
    ab_arena_init(&a);
    ab_clip clip;
    ab_joint_limit lim[MAXJ];
    default_stand_limits(&a, &clip, lim);
    const ab_skel *s = &clip.skel;
    ab_xform pose[MAXJ], model[MAXJ], mo[MAXJ];
    ab_pose_from_channels(s, clip.values, pose);
    ab_pose_to_model(s, pose, NULL, model);
    int lf = find(s, "l_foot"), rf = find(s, "r_foot");
    ab_fabrik_effector eff[3] = {
        {.joint = find(s, "head"), .target = {0, 1.45, 0.08}, .weight = 1},
        {.joint = lf, .target = model[lf].t, .weight = 1},
        {.joint = rf, .target = model[rf].t, .weight = 1},
    };
    solve_out o;
    ab_fabrik_job job;
    job_init(&job, s, pose, eff, 3, &o);
    job.limits = lim;
    job.nlimits = s->count;
    double prev = INFINITY;
    for (int cap = 1; cap <= 40; cap++) {
        job.iterations = cap;
        run_ok(&job);
        double sum = o.err[0] + o.err[1] + o.err[2];
        if (!(sum <= prev))
            fail_msg("cap %d: summed error %.6g, cap %d gave %.6g", cap, sum, cap - 1, prev);
        prev = sum;
        assert_true(o.st.iterations <= cap);
        assert_true(o.st.reached < 3);
        /* the errors are those of the pose returned */
        ab_pose_to_model(s, o.pose, NULL, mo);
        for (int e = 0; e < 3; e++)
            assert_true(fabs(ab_v3_dist(mo[eff[e].joint].t, eff[e].target) - o.err[e]) < 1e-6);
        check_rigid(s, pose, NULL, &o);
    }
    /* no progress ends the solve long before a large cap */
    job.iterations = 500;
    run_ok(&job);
    assert_true(o.st.iterations < 50);
    assert_true(o.err[0] + o.err[1] + o.err[2] <= prev);
    ab_arena_free(&a);
}

/* Targets for the left hand (chain up to the spine) from the stand pose
 * bent inside the default character's limits: spine, chest, collar, upper
 * arm by up to 40 degrees about a random axis, the elbow hinge by up to 40
 * either way, each bend kept only when the joint stays within its limit.
 * Every target is reachable within the limits, from where the solve
 * starts. Solves that stalled with the arm's joints parked on their limits
 * (collar and upper arm on their cones, the upper arm's twist or the elbow
 * at an end of its range) missed 17 of these 1000 targets; going on from
 * the best iterate with those joints eased back into range misses 10, and
 * the limits, bone lengths and forward kinematics still hold. */
static void test_limits_unjam(void **state)
{
    (void)state;
    ab_arena a;
    ab_arena_init(&a);
    ab_clip clip;
    ab_joint_limit lim[MAXJ];
    default_stand_limits(&a, &clip, lim);
    const ab_skel *s = &clip.skel;
    ab_err err;
    ab_err_clear(&err);
    ab_limit_frame fr[MAXJ];
    for (int j = 0; j < s->count; j++) {
        int c = -1;
        for (int k = j + 1; k < s->count && c < 0; k++)
            if (s->joints[k].parent == j)
                c = k;
        ab_v3 bone = c >= 0 ? ab_quat_rotate(s->joints[j].rest_rot, s->joints[c].offset)
                            : ab_v3_make(0, 0, 0);
        assert_true(ab_limit_prepare(&lim[j], bone, j, &fr[j], &err));
    }
    ab_xform stand[MAXJ], bent[MAXJ], model[MAXJ];
    ab_pose_from_channels(s, clip.values, stand);
    const char *names[5] = {"spine", "chest", "l_collar", "l_upper_arm", "l_forearm"};
    int hand = find(s, "l_hand");
    uint64_t seed = 0x2545F4914F6CDD1Dull; /* its own: the count below is for this set */
    int reached = 0;
    for (int t = 0; t < 1000; t++) {
        memcpy(bent, stand, (size_t)s->count * sizeof *bent);
        for (int k = 0; k < 5; k++) {
            int j = find(s, names[k]);
            for (int tries = 0; tries < 100; tries++) {
                double ang = unit_rng_uniform(&seed, 0, 40 * AB_DEG2RAD);
                ab_v3 axis = fr[j].type == AB_LIMIT_HINGE ? fr[j].axis : rand_unit_from(&seed);
                if (fr[j].type == AB_LIMIT_HINGE && unit_rng_uniform(&seed, 0, 1) < 0.5)
                    ang = -ang;
                ab_quat q = ab_quat_mul(ab_quat_axis_angle(axis, ang), stand[j].r);
                ab_quat dq = ab_quat_mul(q, ab_quat_conj(s->joints[j].rest_rot));
                if (ab_limit_excess(&fr[j], ab_quat_norm(dq)) == 0.0) {
                    bent[j].r = q;
                    break;
                }
            }
        }
        ab_pose_to_model(s, bent, NULL, model);
        ab_fabrik_effector eff = {.joint = hand, .target = model[hand].t, .chain = 5};
        solve_out o;
        ab_fabrik_job job;
        job_init(&job, s, stand, &eff, 1, &o);
        job.limits = lim;
        job.nlimits = s->count;
        run_ok(&job);
        reached += o.reached[0];
        check_rigid(s, stand, NULL, &o);
        for (int k = 0; k < 5; k++) {
            int j = find(s, names[k]);
            ab_quat dq = ab_quat_mul(o.pose[j].r, ab_quat_conj(s->joints[j].rest_rot));
            if (!(ab_limit_excess(&fr[j], ab_quat_norm(dq)) <= 1e-4))
                fail_msg("target %d: %s outside its limit", t, names[k]);
        }
    }
    if (reached < 988)
        fail_msg("%d of 1000 feasible targets reached, want at least 988", reached);
    ab_arena_free(&a);
}

/* All five effectors with the benchmark's limits, on targets from rest
 * poses bent inside them (reachable at once): the hip, a sub-base, turns
 * as the compromise of its five chains, so its effectors answer a pull
 * with less than the pull, and the limited solve starts its estimate as
 * the free one does (1.16 times the identity: see fabrik.h). At the
 * default cap it then reaches more of the sets in fewer iterations
 * (2639 of 3000 in 33381, from 2590 in 34255). */
static void test_limits_body_anchor(void **state)
{
    (void)state;
    rng = 0x9E3779B97F4A7C15ull; /* the counts below are for this set */
    limited_stand h;
    limited_stand_load(&h);
    const ab_skel *s = &h.clip.skel;
    const char *names[5] = {"rHand", "lHand", "rFoot", "lFoot", "head"};
    int ej[5];
    ab_fabrik_effector eff[5];
    memset(eff, 0, sizeof eff);
    for (int e = 0; e < 5; e++)
        eff[e].joint = ej[e] = find(s, names[e]);
    int reached = 0, iterations = 0, sets = 3000;
    for (int k = 0; k < sets; k++) {
        ab_v3 t[5];
        bent_targets(s, h.fr, 60 * AB_DEG2RAD, ej, 5, t);
        for (int e = 0; e < 5; e++)
            eff[e].target = t[e];
        solve_out o;
        ab_fabrik_job job;
        job_init(&job, s, h.rest, eff, 5, &o);
        job.limits = h.lim;
        job.nlimits = s->count;
        run_ok(&job);
        reached += o.st.reached == 5;
        iterations += o.st.iterations;
    }
    /* from I: 2590 sets reached in 34255 iterations */
    if (reached < 2620 || iterations > 33750)
        fail_msg("%d of %d sets reached in %d iterations, want at least 2620 in at most 33750",
                 reached, sets, iterations);
    ab_arena_free(&h.a);
}

static void test_poles_honoured(void **state)
{
    (void)state;
    rng = SEED;
    ab_arena a;
    ab_arena_init(&a);
    ab_clip clip;
    NEED_STAND(&a, &clip);
    const ab_skel *s = &clip.skel;
    ab_xform rest[MAXJ], mi[MAXJ];
    ab_pose_rest(s, rest);
    ab_pose_to_model(s, rest, NULL, mi);
    int thigh = find(s, "rThigh"), knee = find(s, "rShin"), foot = find(s, "rFoot");
    double l1 = ab_v3_dist(mi[knee].t, mi[thigh].t), l2 = ab_v3_dist(mi[foot].t, mi[knee].t);
    /* Free, and with a hinged knee (0 to 150 degrees) also for targets too
     * near for the hinge's range (the knee went up to 8 degrees off the
     * pole's plane there) */
    ab_joint_limit lim[MAXJ] = {{0}};
    lim[knee].type = AB_LIMIT_HINGE;
    lim[knee].axis = ab_v3_make(1, 0, 0);
    lim[knee].min = 0.0;
    lim[knee].max = 150 * AB_DEG2RAD;
    ab_limit_frame kf;
    ab_err e;
    ab_err_clear(&e);
    assert_true(ab_limit_prepare(&lim[knee], s->joints[foot].offset, knee, &kf, &e));
    for (int hinged = 0; hinged < 2; hinged++) {
        int flips = 0;
        for (int t = 0; t < 200; t++) {
            /* a foot target inside the leg's reach, a pole on either side */
            ab_v3 dir = rand_unit();
            double d = unit_rng_uniform(&rng, hinged ? 0.02 : 0.3, 0.95) * (l1 + l2);
            ab_fabrik_effector eff = {.joint = foot, .chain = 2,
                                      .target = ab_v3_add(mi[thigh].t, ab_v3_scale(dir, d))};
            ab_fabrik_pole pole = {knee, ab_v3_add(mi[thigh].t, ab_v3_scale(rand_unit(), 30))};
            solve_out o;
            ab_fabrik_job job;
            job_init(&job, s, rest, &eff, 1, &o);
            job.poles = &pole;
            job.npoles = 1;
            job.limits = hinged ? lim : NULL;
            job.nlimits = hinged ? s->count : 0;
            run_ok(&job);
            check_rigid(s, rest, NULL, &o);
            if (hinged)
                assert_true(ab_limit_excess(&kf, o.pose[knee].r) <= 1e-6);
            ab_v3 A = o.pos[thigh], B = o.pos[knee], C = o.pos[foot];
            ab_v3 u = ab_v3_norm_or(ab_v3_sub(C, A), dir);
            ab_v3 pp = ab_v3_sub(ab_v3_sub(pole.target, A),
                                 ab_v3_scale(u, ab_v3_dot(ab_v3_sub(pole.target, A), u)));
            ab_v3 bp = ab_v3_sub(ab_v3_sub(B, A), ab_v3_scale(u, ab_v3_dot(ab_v3_sub(B, A), u)));
            if (ab_v3_len(pp) < 1.0 || ab_v3_len(bp) < 1e-6 * l1)
                continue; /* pole nearly on the limb's line, or a straight leg: no plane */
            /* the knee bends toward the pole: same half-plane, in its plane */
            double cosang = ab_v3_dot(bp, pp) / (ab_v3_len(bp) * ab_v3_len(pp));
            if (!(cosang > 1 - 1e-4))
                fail_msg("%s, case %d (target at %.2f of the reach): knee is %.3g rad off the "
                         "pole's plane",
                         hinged ? "hinged" : "free", t, d / (l1 + l2), acos(fmin(1, cosang)));
            flips += ab_v3_dot(bp, ab_v3_sub(mi[knee].t, mi[thigh].t)) < 0;
        }
        assert_true(flips > 10); /* poles did choose bends the rest pose does not have */
    }
    ab_arena_free(&a);
}

/* ------------------------------------------------------------- degenerate input */

static void test_degenerate_inputs(void **state)
{
    (void)state;
    rng = SEED;
    double len[5] = {1, 0, 1, 1, 0}; /* two zero-length bones */
    ab_skel s = make_chain(5, len);
    ab_xform rest[MAXJ], mi[MAXJ];
    ab_pose_rest(&s, rest);
    rest[2].r = ab_quat_axis_angle(ab_v3_make(0, 0, 1), 0.5);
    ab_pose_to_model(&s, rest, NULL, mi);
    ab_v3 targets[] = {
        {0.5, 1.5, 0.2},  /* ordinary */
        {0, 0, 0},        /* at the chain root */
        mi[2].t,          /* on a joint of the chain */
        mi[3].t,
        {0, 1e-14, 0},    /* within rounding of the root */
    };
    for (int k = 0; k < (int)(sizeof targets / sizeof targets[0]); k++) {
        for (int end = 2; end <= 5; end++) {
            ab_fabrik_effector eff = {.joint = end, .target = targets[k]};
            solve_out o;
            ab_fabrik_job job;
            job_init(&job, &s, rest, &eff, 1, &o);
            run_ok(&job);
            assert_true(all_finite(&s, &o));
            assert_true(isfinite(o.err[0]));
            check_rigid(&s, rest, NULL, &o);
        }
    }
    /* coincident effectors: two on one joint, and two joints sent to one
     * point; also a chain whose every bone is zero */
    ab_fabrik_effector two[3] = {{.joint = 3, .target = {1, 1, 0}},
                                 {.joint = 3, .target = {1, 1, 0}},
                                 {.joint = 5, .target = {1, 1, 0}}};
    solve_out o;
    ab_fabrik_job job;
    job_init(&job, &s, rest, two, 3, &o);
    run_ok(&job);
    assert_true(all_finite(&s, &o));
    check_rigid(&s, rest, NULL, &o);
    assert_near(o.err[0], o.err[1], 1e-15);
    double zero[3] = {0, 0, 0};
    ab_skel z = make_chain(3, zero);
    ab_xform zrest[MAXJ];
    ab_pose_rest(&z, zrest);
    ab_fabrik_effector ze = {.joint = 3, .target = {1, 2, 3}};
    job_init(&job, &z, zrest, &ze, 1, &o);
    run_ok(&job);
    assert_true(all_finite(&z, &o));
    assert_int_equal(o.st.iterations, 1); /* nothing to reach with: stretched, done */
    assert_near(o.err[0], ab_v3_len(ze.target), 1e-12);
    /* a hinged limb at a scale where its twist, made of squared lengths
     * squared, would overflow unless kept in hand */
    for (int k = 0; k < 2; k++) {
        double big[3] = {3e80, 2e80, 1e80};
        ab_skel h = make_chain(3, big);
        ab_xform hrest[MAXJ], hm[MAXJ];
        ab_pose_rest(&h, hrest);
        ab_joint_limit hl[MAXJ] = {{0}};
        hl[0].type = AB_LIMIT_BALL;
        for (int q = 0; q < 4; q++)
            hl[0].cone[q] = 1.5;
        hl[1].type = AB_LIMIT_HINGE;
        hl[1].axis = ab_v3_make(1, 0, 0);
        hl[1].min = -2.5;
        hl[1].max = 2.5;
        hrest[0].r = ab_quat_axis_angle(ab_v3_make(0, 0, 1), 0.4);
        hrest[1].r = ab_quat_axis_angle(ab_v3_make(1, 0, 0), k ? 1.2 : -0.7);
        ab_pose_to_model(&h, hrest, NULL, hm);
        ab_pose_rest(&h, hrest);
        ab_fabrik_effector he = {.joint = 3, .target = hm[3].t};
        job_init(&job, &h, hrest, &he, 1, &o);
        job.limits = hl;
        job.nlimits = h.count;
        run_ok(&job);
        assert_true(all_finite(&h, &o));
        assert_true(isfinite(o.err[0]) && o.err[0] < 1e-3 * 6e80);
    }
    /* a sub-base whose children all sit on it */
    ab_joint js[6];
    const char *names[6] = {"r", "hub", "a", "a2", "b", "b2"};
    int parent[6] = {-1, 0, 1, 2, 1, 4};
    ab_v3 off[6] = {{0, 0, 0}, {0, 1, 0}, {0, 0, 0}, {1, 0, 0}, {0, 0, 0}, {-1, 0, 0}};
    for (int i = 0; i < 6; i++) {
        memset(&js[i], 0, sizeof js[i]);
        js[i].name = names[i];
        js[i].parent = parent[i];
        js[i].offset = off[i];
        js[i].rest_rot = ab_quat_identity();
        js[i].rest_scale = ab_v3_make(1, 1, 1);
    }
    ab_skel y = {6, 0, js};
    ab_xform yrest[MAXJ];
    ab_pose_rest(&y, yrest);
    ab_fabrik_effector ye[2] = {{.joint = 3, .target = {0.5, 1.5, 0.5}}, {.joint = 5, .target = {0.5, 1.5, 0.5}}};
    job_init(&job, &y, yrest, ye, 2, &o);
    run_ok(&job);
    assert_true(all_finite(&y, &o));
    check_rigid(&y, yrest, NULL, &o);
}

static void test_weights_pull(void **state)
{
    (void)state;
    rng = SEED;
    ab_arena a;
    ab_arena_init(&a);
    ab_clip clip;
    NEED_STAND(&a, &clip);
    const ab_skel *s = &clip.skel;
    ab_xform rest[MAXJ], mi[MAXJ];
    ab_pose_rest(s, rest);
    ab_pose_to_model(s, rest, NULL, mi);
    int rh = find(s, "rHand"), lh = find(s, "lHand");
    /* both hands pulled far apart sideways: they cannot both get there */
    ab_fabrik_effector eff[2] = {
        {.joint = rh, .target = ab_v3_add(mi[rh].t, ab_v3_make(-40, 0, 0)), .weight = 4},
        {.joint = lh, .target = ab_v3_add(mi[lh].t, ab_v3_make(40, 0, 0)), .weight = 1},
    };
    solve_out o;
    ab_fabrik_job job;
    job_init(&job, s, rest, eff, 2, &o);
    run_ok(&job);
    assert_false(o.reached[0] && o.reached[1]);
    assert_true(o.err[0] < o.err[1]);
    assert_true(o.st.iterations < AB_FABRIK_DEFAULT_ITERATIONS); /* stopped on no progress */
    eff[0].weight = 1;
    eff[1].weight = 4;
    run_ok(&job);
    assert_true(o.err[1] < o.err[0]);
    check_rigid(s, rest, NULL, &o);
    ab_arena_free(&a);
}

static void test_separate_groups(void **state)
{
    (void)state;
    rng = SEED;
    ab_arena a;
    ab_arena_init(&a);
    ab_clip clip;
    NEED_STAND(&a, &clip);
    const ab_skel *s = &clip.skel;
    ab_xform rest[MAXJ];
    ab_pose_rest(s, rest);
    int ej[2] = {find(s, "rHand"), find(s, "lHand")};
    ab_fabrik_effector eff[2] = {{.joint = ej[0]}, {.joint = ej[1], .chain = 2}};
    solve_out o;
    ab_fabrik_job job;
    job_init(&job, s, rest, eff, 2, &o);
    ab_fabrik_plan *plan;
    ab_err e;
    ab_err_clear(&e);
    assert_true(ab_fabrik_plan_build(&job, &a, &plan, &e));
    /* the left arm from lShldr is solved after (and moved with) the chest */
    assert_int_equal(ab_fabrik_plan_groups(plan), 2);
    assert_int_equal(ab_fabrik_plan_subbases(plan, NULL, 0), 0);
    int ok = 0;
    for (int k = 0; k < 50; k++) {
        ab_v3 t[2];
        /* bend only what the two groups can move: the right arm's chain to
         * the root, the left forearm and hand */
        ab_xform p[MAXJ], m[MAXJ];
        ab_pose_rest(s, p);
        for (int j = 0; j < s->count; j++)
            p[j].r = rand_bend(40 * AB_DEG2RAD);
        ab_pose_to_model(s, p, NULL, m);
        t[0] = m[ej[0]].t;
        /* the left hand's target: near where the moved chest leaves it */
        t[1] = ab_v3_add(m[ej[1]].t, ab_v3_scale(rand_unit(), 2));
        eff[0].target = t[0];
        eff[1].target = t[1];
        ab_err_clear(&e);
        assert_true(ab_fabrik_run(&job, plan, &e));
        check_rigid(s, rest, NULL, &o);
        ok += o.reached[0];
    }
    assert_true(ok >= 45);
    ab_arena_free(&a);
}

/* ------------------------------------------------------------- memory */

static void test_run_does_not_allocate(void **state)
{
    (void)state;
    rng = SEED;
    limited_stand h;
    limited_stand_load(&h);
    const ab_skel *s = &h.clip.skel;
    int ej[5] = {find(s, "rHand"), find(s, "lHand"), find(s, "rFoot"), find(s, "lFoot"), find(s, "head")};
    ab_fabrik_effector eff[5];
    memset(eff, 0, sizeof eff);
    for (int e = 0; e < 5; e++)
        eff[e].joint = ej[e];
    ab_fabrik_pole poles[2] = {{find(s, "rShin"), {0, 30, 0}}, {find(s, "lForeArm"), {0, -30, 0}}};
    solve_out o;
    ab_fabrik_job job;
    job_init(&job, s, h.rest, eff, 5, &o);
    job.limits = h.lim;
    job.nlimits = s->count;
    job.poles = poles;
    job.npoles = 2;
    ab_fabrik_plan *plan;
    ab_err e;
    ab_err_clear(&e);
    assert_true(ab_fabrik_plan_build(&job, &h.a, &plan, &e));
    ab_mem_fail_after(0); /* from here every allocation would fail */
    for (int k = 0; k < 30; k++) {
        ab_v3 t[5];
        bent_targets(s, h.fr, 60 * AB_DEG2RAD, ej, 5, t);
        for (int q = 0; q < 5; q++)
            eff[q].target = t[q];
        ab_err_clear(&e);
        bool ok = ab_fabrik_run(&job, plan, &e);
        if (!ok) {
            ab_mem_fail_after(-1);
            fail_msg("run: %s", e.msg);
        }
    }
    long made = ab_mem_count();
    ab_mem_fail_after(-1);
    assert_int_equal(made, 0);
    ab_arena_free(&h.a);
}

static void test_plan_out_of_memory(void **state)
{
    (void)state;
    rng = SEED;
    ab_arena la;
    ab_arena_init(&la);
    ab_clip clip;
    NEED_STAND(&la, &clip);
    const ab_skel *s = &clip.skel;
    ab_xform rest[MAXJ];
    ab_pose_rest(s, rest);
    ab_fabrik_effector eff[2] = {{.joint = find(s, "rHand")}, {.joint = find(s, "lFoot")}};
    solve_out o;
    ab_fabrik_job job;
    job_init(&job, s, rest, eff, 2, &o);
    bool done = false;
    for (long k = 0; k < 1000 && !done; k++) {
        ab_arena a;
        ab_arena_init(&a);
        a.block_size = 256; /* many blocks: many allocations to fail */
        ab_fabrik_plan *plan;
        ab_err e;
        ab_err_clear(&e);
        ab_mem_fail_after(k);
        bool ok = ab_fabrik_plan_build(&job, &a, &plan, &e);
        ab_mem_fail_after(-1);
        if (ok) {
            done = true;
            assert_true(k > 3);
            ab_err_clear(&e);
            assert_true(ab_fabrik_run(&job, plan, &e));
        } else {
            assert_int_equal(e.code, AB_E_NOMEM);
        }
        ab_arena_free(&a);
    }
    assert_true(done);
    ab_arena_free(&la);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_validation),
        cmocka_unit_test(test_plan_mismatch),
        cmocka_unit_test(test_chain_convergence),
        cmocka_unit_test(test_unreachable_stretches),
        cmocka_unit_test(test_within_tolerance_is_bit_exact),
        cmocka_unit_test(test_orientation_within_tolerance),
        cmocka_unit_test(test_in_place_matches),
        cmocka_unit_test(test_twist_survives),
        cmocka_unit_test(test_straight_chain_folds),
        cmocka_unit_test(test_orientation_target),
        cmocka_unit_test(test_root_transform),
        cmocka_unit_test(test_humanoid_effectors),
        cmocka_unit_test(test_chest_bones_keep_length),
        cmocka_unit_test(test_div_sqrt),
        cmocka_unit_test(test_fast_matches_exact),
        cmocka_unit_test(test_limits_honoured),
        cmocka_unit_test(test_limits_keep_best_iterate),
        cmocka_unit_test(test_limits_unjam),
        cmocka_unit_test(test_limits_body_anchor),
        cmocka_unit_test(test_poles_honoured),
        cmocka_unit_test(test_degenerate_inputs),
        cmocka_unit_test(test_plain_follows_targets),
        cmocka_unit_test(test_input_outside_limits),
        cmocka_unit_test(test_hinged_limb_in_one_pass),
        cmocka_unit_test(test_hinged_limb_zero_upper_bone),
        cmocka_unit_test(test_weights_pull),
        cmocka_unit_test(test_separate_groups),
        cmocka_unit_test(test_run_does_not_allocate),
        cmocka_unit_test(test_plan_out_of_memory),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
