/* The follow camera's path (render/follow.h). The character is a box
 * walking along +X, 1.8 tall, at 60 frames a second. */
#include "tests/unit/unit.h"

#include "core/arena.h"
#include "render/follow.h"

#define FPS 60.0
#define HEIGHT 1.8

static const float GREY[4] = {0.5f, 0.5f, 0.5f, 0.0f};

/* The walking box: x at speed 1.3 from x0. */
static void walk(ab_box *bounds, long n, double x0)
{
    for (long i = 0; i < n; i++) {
        double x = x0 + 1.3 * (double)i / FPS;
        bounds[i].min = ab_v3_make(x - 0.25, 0, -0.15);
        bounds[i].max = ab_v3_make(x + 0.25, HEIGHT, 0.15);
    }
}

static void plan(const ab_box *bounds, long n, int w, int h, const ab_mesh *statics,
                 ab_camera_shot *shots)
{
    ab_sweep_tree tree;
    ab_err err = {0};
    memset(&tree, 0, sizeof tree);
    if (statics)
        assert_true(ab_sweep_build(&tree, statics, &err));
    ab_follow_input in = {.frames = n,
                          .frame_time = 1.0 / FPS,
                          .bounds = bounds,
                          .dir = ab_camera_follow_dir(ab_v3_make(0, 0, 1)),
                          .fov_deg = 50,
                          .width = w,
                          .height = h,
                          .scale = HEIGHT,
                          .statics = statics ? &tree : NULL};
    assert_true(ab_follow_plan(&in, shots, &err));
    ab_sweep_free(&tree);
}

/* The largest |x| and |y| of the box's corners on the screen (-1..1). */
static double screen_extent(const ab_camera_shot *shot, const ab_box *b, int w, int h)
{
    ab_camera_spec spec;
    ab_camera_parse("follow", &spec);
    ab_camera_subject sub;
    memset(&sub, 0, sizeof sub);
    sub.height = HEIGHT;
    sub.clip_min = b->min;
    sub.clip_max = b->max;
    sub.shot = shot;
    ab_view v;
    ab_camera_view(&spec, &sub, w, h, &v);
    double most = 0;
    for (int c = 0; c < 8; c++) {
        ab_v3 p = ab_v3_make((c & 1) ? b->max.x : b->min.x, (c & 2) ? b->max.y : b->min.y,
                             (c & 4) ? b->max.z : b->min.z);
        const double *m = v.viewproj;
        double x = m[0] * p.x + m[4] * p.y + m[8] * p.z + m[12];
        double y = m[1] * p.x + m[5] * p.y + m[9] * p.z + m[13];
        double cw = m[3] * p.x + m[7] * p.y + m[11] * p.z + m[15];
        assert_true(cw > v.znear);
        most = fmax(most, fmax(fabs(x / cw), fabs(y / cw)));
    }
    return most;
}

/* In the open the box fills the view up to the margin, whatever the
 * aspect ratio, and the target keeps to the box's middle (no lag, at the
 * ends of the clip too). */
static void test_fits_any_aspect(void **state)
{
    (void)state;
    enum { N = 240 };
    static ab_box bounds[N];
    static ab_camera_shot shots[N];
    walk(bounds, N, 0);
    static const int sizes[][2] = {{320, 240}, {240, 320}, {640, 360}, {100, 400}, {64, 64}};
    for (size_t s = 0; s < sizeof sizes / sizeof sizes[0]; s++) {
        int w = sizes[s][0], h = sizes[s][1];
        plan(bounds, N, w, h, NULL, shots);
        for (long i = 0; i < N; i++) {
            double e = screen_extent(&shots[i], &bounds[i], w, h);
            assert_true(e <= AB_CAMERA_FOLLOW_FILL + 1e-9);
            assert_true(e >= AB_CAMERA_FOLLOW_FILL - 1e-6); /* nothing changes: a tight fit */
            ab_v3 mid = ab_v3_scale(ab_v3_add(bounds[i].min, bounds[i].max), 0.5);
            assert_true(ab_v3_dist(shots[i].target, mid) < 1e-9);
        }
    }
}

/* Per frame, how far the eye moves at most. */
static double largest_step(const ab_camera_shot *shots, long n)
{
    double most = 0;
    for (long i = 1; i < n; i++)
        most = fmax(most, ab_v3_dist(shots[i].eye, shots[i - 1].eye));
    return most;
}

/* Inside a closed room the eye stays inside, its collision sphere clear
 * of the walls, and it never jumps, though the walls come close. */
static void test_stays_in_a_room(void **state)
{
    (void)state;
    enum { N = 300 };
    static ab_box bounds[N];
    static ab_camera_shot shots[N];
    walk(bounds, N, -3.0); /* from x = -3 to 3.5 */
    ab_mesh room;
    memset(&room, 0, sizeof room);
    ab_err err = {0};
    ab_v3 lo = ab_v3_make(-4, -0.5, -1.5), hi = ab_v3_make(4.5, 2.6, 1.5);
    ab_v3 c = ab_v3_scale(ab_v3_add(lo, hi), 0.5), half = ab_v3_scale(ab_v3_sub(hi, lo), 0.5);
    assert_true(ab_mesh_add_box(&room, c, half, ab_quat_identity(), GREY, 0, &err));
    plan(bounds, N, 320, 240, &room, shots);
    double clear = AB_FOLLOW_RADIUS * HEIGHT * (1 - 1e-9);
    for (long i = 0; i < N; i++) {
        ab_v3 e = shots[i].eye;
        assert_true(e.x - lo.x >= clear && hi.x - e.x >= clear);
        assert_true(e.y - lo.y >= clear && hi.y - e.y >= clear);
        assert_true(e.z - lo.z >= clear && hi.z - e.z >= clear);
    }
    /* Without the room the camera would be outside it. */
    static ab_camera_shot open[N];
    plan(bounds, N, 320, 240, NULL, open);
    assert_true(open[N / 2].eye.z > hi.z);
    assert_true(largest_step(shots, N) < 0.05 * HEIGHT);
    ab_mesh_free(&room);
}

/* A wall where the camera would be: the camera takes another direction (or
 * comes in) before the box gets there and goes back after, smoothly, and
 * never goes through the wall. */
static void test_turns_away_from_a_wall(void **state)
{
    (void)state;
    enum { N = 480 };
    static ab_box bounds[N];
    static ab_camera_shot shots[N], open[N];
    walk(bounds, N, -5.0); /* from x = -5 to 5.4 */
    ab_mesh wall;
    memset(&wall, 0, sizeof wall);
    ab_err err = {0};
    /* 1 in front of the walk, 2 long, 4 high, 0.1 thick. */
    assert_true(ab_mesh_add_box(&wall, ab_v3_make(0, 2, 1.05), ab_v3_make(1, 2, 0.05),
                                ab_quat_identity(), GREY, 0, &err));
    plan(bounds, N, 320, 240, &wall, shots);
    plan(bounds, N, 320, 240, NULL, open);
    assert_true(open[N / 2].eye.z > 1.5); /* the wall is in the way */
    ab_sweep_tree tree;
    assert_true(ab_sweep_build(&tree, &wall, &err));
    double r = AB_FOLLOW_RADIUS * HEIGHT;
    bool moved = false;
    for (long i = 0; i < N; i++) {
        /* The eye's sphere touches nothing on the way from the target. */
        ab_v3 d = ab_v3_sub(shots[i].eye, shots[i].target);
        double len = ab_v3_len(d);
        assert_true(ab_sweep_sphere(&tree, shots[i].target, ab_v3_scale(d, 1 / len), len, r) >=
                    len * (1 - 1e-9));
        moved = moved || ab_v3_dist(shots[i].eye, open[i].eye) > 0.5;
    }
    assert_true(moved);
    /* Far from the wall, at both ends, it is the open camera. */
    assert_true(ab_v3_dist(shots[0].eye, open[0].eye) < 1e-9);
    assert_true(ab_v3_dist(shots[N - 1].eye, open[N - 1].eye) < 1e-9);
    assert_true(largest_step(shots, N) < 0.05 * HEIGHT);
    ab_sweep_free(&tree);
    ab_mesh_free(&wall);
}

/* Boxes in one mesh: centres and half sizes. */
static void boxes(ab_mesh *m, const double (*box)[6], int count)
{
    ab_err err = {0};
    memset(m, 0, sizeof *m);
    for (int b = 0; b < count; b++)
        assert_true(ab_mesh_add_box(m, ab_v3_make(box[b][0], box[b][1], box[b][2]),
                                    ab_v3_make(box[b][3], box[b][4], box[b][5]), ab_quat_identity(),
                                    GREY, 0, &err));
}

/* How far the eye is out of the box: the largest distance to one of its
 * slabs (negative inside). */
static double out_of_box(ab_v3 p, const ab_box *b)
{
    return fmax(fmax(fmax(b->min.x - p.x, p.x - b->max.x), fmax(b->min.y - p.y, p.y - b->max.y)),
                fmax(b->min.z - p.z, p.z - b->max.z));
}

/* The box walks toward its front along a corridor 0.7 wide (its sides 0.2
 * from its middle) into a dead end, whose wall stops it 0.18 (0.1 of its
 * height) short of its middle, and stands there a second. The preferred
 * side is open until the end comes near, then cramped. The eye never
 * comes into the box (it did when the walls took its room: the sphere
 * sweep pulled it to AB_FOLLOW_LEAST from the middle), and at the end it
 * looks from the open side, down the corridor, from where the box fits
 * the view. */
static void test_dead_end(void **state)
{
    (void)state;
    enum { N = 360 };
    static ab_box bounds[N];
    static ab_camera_shot shots[N];
    double end = 1.5; /* the end wall's face (the third box) */
    for (long i = 0; i < N; i++) {
        double z = fmin(-3.0 + 1.3 * (double)i / FPS, end - 0.1 * HEIGHT);
        bounds[i].min = ab_v3_make(-0.25, 0, z - 0.15);
        bounds[i].max = ab_v3_make(0.25, HEIGHT, z + 0.15);
    }
    static const double walls[][6] = {
        {0.45, 1.25, -2, 0.1, 1.25, 4},  /* left side */
        {-0.45, 1.25, -2, 0.1, 1.25, 4}, /* right side */
        {0, 1.25, 1.6, 0.55, 1.25, 0.1},
    };
    ab_mesh mesh;
    boxes(&mesh, walls, 3);
    plan(bounds, N, 320, 240, &mesh, shots);
    double r = AB_FOLLOW_RADIUS * HEIGHT, nearest = INFINITY;
    long at = 0;
    for (long i = 0; i < N; i++)
        if (out_of_box(shots[i].eye, &bounds[i]) < nearest) {
            nearest = out_of_box(shots[i].eye, &bounds[i]);
            at = i;
        }
    if (!(nearest >= r * (1 - 1e-9)))
        fail_msg("frame %ld: the eye is %.4f out of the box (at least %.4f)", at, nearest, r);
    /* Standing at the end: behind, in the corridor, the whole box in view. */
    const ab_camera_shot *last = &shots[N - 1];
    assert_true(last->eye.z < last->target.z - 1.0);
    assert_true(fabs(last->eye.x) < 0.35 - r);
    assert_true(screen_extent(last, &bounds[N - 1], 320, 240) <= AB_CAMERA_FOLLOW_FILL + 1e-9);
    assert_true(largest_step(shots, N) < 0.05 * HEIGHT);
    ab_mesh_free(&mesh);
}

/* The follow input of an orbit at 50 degrees facing +Z round `bounds`
 * (n frames), the scene's statics in `tree`. */
static ab_follow_input orbit_input(long n, const ab_box *bounds, int width, int height,
                                   const ab_sweep_tree *tree)
{
    return (ab_follow_input){.frames = n,
                             .frame_time = 1.0 / FPS,
                             .bounds = bounds,
                             .dir = ab_v3_make(0, 0, 1),
                             .fov_deg = 50,
                             .width = width,
                             .height = height,
                             .scale = HEIGHT,
                             .statics = tree};
}

/* The orbit round a box standing still, a wall 1.4 to the side of its
 * middle, inside the orbit's circle: where the orbit would pass behind the
 * wall, the eye comes in on its line to the target, in front of the wall
 * with its sphere, smoothly; elsewhere it is the orbit as ab_camera_orbit
 * puts it. */
static void test_orbit_in_front_of_a_wall(void **state)
{
    (void)state;
    enum { N = 240 };
    static ab_box bounds[N];
    static ab_camera_shot open[N], shots[N];
    ab_box stand = {ab_v3_make(-0.25, 0, -0.15), ab_v3_make(0.25, HEIGHT, 0.15)};
    for (long i = 0; i < N; i++) {
        bounds[i] = stand;
        ab_camera_subject sub = {stand.min, stand.max, HEIGHT, ab_v3_make(0, 0, 1), 0, i, N, NULL};
        ab_camera_orbit(&sub, 50, 320, 240, &open[i].eye, &open[i].target);
        shots[i] = open[i];
    }
    static const double wall[][6] = {{1.5, 1.5, 0, 0.1, 1.5, 4}};
    ab_mesh mesh;
    boxes(&mesh, wall, 1);
    ab_sweep_tree tree;
    ab_err err = {0};
    assert_true(ab_sweep_build(&tree, &mesh, &err));
    ab_follow_input in = orbit_input(N, bounds, 320, 240, &tree);
    assert_true(ab_follow_keep_clear(&in, shots, &err));
    double r = AB_FOLLOW_RADIUS * HEIGHT;
    long reach = (long)(AB_FOLLOW_EASE * FPS + 0.5), behind = 0, untouched = 0;
    double most = 0;
    for (long i = 0; i < N; i++) {
        ab_v3 d = ab_v3_sub(shots[i].eye, shots[i].target),
              o = ab_v3_sub(open[i].eye, open[i].target);
        double len = ab_v3_len(d), open_len = ab_v3_len(o);
        behind += open[i].eye.x > 1.6;
        /* In front of the wall's plane, its sphere clear of it all the way. */
        assert_true(shots[i].eye.x <= 1.4 - r * (1 - 1e-9));
        assert_true(ab_sweep_sphere(&tree, shots[i].target, ab_v3_scale(d, 1 / len), len, r) >=
                    len * (1 - 1e-9));
        /* The orbit's target and angle; no farther than its radius. */
        assert_true(ab_v3_dist(shots[i].target, open[i].target) < 1e-12);
        assert_true(ab_v3_dist(ab_v3_scale(d, 1 / len), ab_v3_scale(o, 1 / open_len)) < 1e-9);
        assert_true(len <= open_len * (1 + 1e-12));
        /* Where the wall is out of the way for the window of easing, the
         * orbit is untouched. */
        bool clear = true;
        for (long j = i - 2 * reach; j <= i + 2 * reach; j++) {
            long k = j < 0 ? 0 : j >= N ? N - 1 : j;
            ab_v3 dk = ab_v3_sub(open[k].eye, open[k].target);
            double lk = ab_v3_len(dk);
            clear = clear &&
                    ab_sweep_sphere(&tree, open[k].target, ab_v3_scale(dk, 1 / lk), lk, r) >= lk;
        }
        if (clear) {
            assert_true(ab_v3_dist(shots[i].eye, open[i].eye) < 1e-9);
            untouched++;
        }
        if (i > 0) {
            ab_v3 dp = ab_v3_sub(shots[i - 1].eye, shots[i - 1].target);
            most = fmax(most, fabs(len - ab_v3_len(dp)));
        }
    }
    /* The wall is in the way for a third of the turn, and far enough out
     * of it for an eighth. */
    assert_true(behind > N / 4 && untouched > N / 8);
    /* The distance changes smoothly: less a frame than the open orbit's
     * eye moves a frame. */
    assert_true(most < ab_v3_dist(open[1].eye, open[0].eye));
    ab_sweep_free(&tree);
    ab_mesh_free(&mesh);
}

/* How far p is from box b (0 inside). */
static double distance_to_box(ab_v3 p, const ab_box *b)
{
    double dx = fmax(0, fmax(b->min.x - p.x, p.x - b->max.x)),
           dy = fmax(0, fmax(b->min.y - p.y, p.y - b->max.y)),
           dz = fmax(0, fmax(b->min.z - p.z, p.z - b->max.z));
    return sqrt(dx * dx + dy * dy + dz * dz);
}

/* The figure's own surface for ab_follow_input.surface_exit: a box per
 * frame (ctx), grown by the radius. */
static bool body_exit(void *ctx, long frame, ab_v3 from, ab_v3 dir, double len, double radius,
                      double *exit, ab_err *err)
{
    (void)err;
    const ab_box *body = (const ab_box *)ctx + frame;
    ab_v3 grow = ab_v3_make(radius, radius, radius);
    ab_box grown = {ab_v3_sub(body->min, grow), ab_v3_add(body->max, grow)};
    *exit = fmin(len, ab_box_exit(&grown, from, dir));
    return true;
}

/* Where p is in the picture of shot (-1..1 across and up); false behind the
 * eye. */
static bool on_screen(const ab_camera_shot *shot, ab_v3 p, int w, int h, double *x, double *y)
{
    ab_camera_spec spec;
    ab_camera_parse("orbit", &spec);
    ab_camera_subject sub;
    memset(&sub, 0, sizeof sub);
    sub.height = HEIGHT;
    sub.shot = shot;
    ab_view v;
    ab_camera_view(&spec, &sub, w, h, &v);
    const double *m = v.viewproj;
    double cw = m[3] * p.x + m[7] * p.y + m[11] * p.z + m[15];
    *x = (m[0] * p.x + m[4] * p.y + m[8] * p.z + m[12]) / cw;
    *y = (m[1] * p.x + m[5] * p.y + m[9] * p.z + m[13]) / cw;
    return cw > v.znear;
}

/* The orbit round a box walking 7 down a corridor 1.2 wide, its arms out
 * for the middle of the walk, one hand on the left wall (its bounds 0.01
 * into it; its body, the figure's surface, 0.2 from its middle). The orbit
 * circles the middle of the whole walk; the walls stand between that
 * circle and the box for most of the turn. At every frame the eye is on
 * the line from the box's middle toward the orbit's eye, no farther than
 * it, with the sphere clear of the walls all the way from that middle (it
 * was swept from the orbit's target, the middle of the walk: the frames
 * showed only wall, the eye sat in one); out of the walls and of the body
 * though the bounds reach the wall; the box's middle in the picture; and
 * the part of the way the eye comes changes smoothly. */
static void test_orbit_down_a_corridor(void **state)
{
    (void)state;
    enum { N = 420, W = 320, H = 240 };
    static ab_box bounds[N], body[N];
    static ab_camera_shot open[N], shots[N];
    ab_box clip = ab_box_empty();
    for (long i = 0; i < N; i++) {
        double z = 7.0 * (double)i / (N - 1);
        double arm = z > 2.0 && z < 5.0 ? 0.56 : 0.25;
        bounds[i] = (ab_box){ab_v3_make(-arm, 0, z - 0.15), ab_v3_make(arm, HEIGHT, z + 0.15)};
        body[i] = (ab_box){ab_v3_make(-0.2, 0, z - 0.15), ab_v3_make(0.2, HEIGHT, z + 0.15)};
        ab_box_grow(&clip, bounds[i].min);
        ab_box_grow(&clip, bounds[i].max);
    }
    for (long i = 0; i < N; i++) {
        ab_camera_subject sub = {clip.min, clip.max, HEIGHT, ab_v3_make(0, 0, 1), 0, i, N, NULL};
        ab_camera_orbit(&sub, 50, W, H, &open[i].eye, &open[i].target);
        shots[i] = open[i];
    }
    static const double walls[][6] = {
        {0.6, 1.2, 3.5, 0.05, 1.2, 2.5},  /* left: face at x = 0.55, z 1..6 */
        {-0.7, 1.2, 4.0, 0.05, 1.2, 1.5}, /* right: face at x = -0.65, z 2.5..5.5 */
    };
    ab_box wall_box[2];
    for (int b = 0; b < 2; b++) {
        ab_v3 c = ab_v3_make(walls[b][0], walls[b][1], walls[b][2]),
              half = ab_v3_make(walls[b][3], walls[b][4], walls[b][5]);
        wall_box[b] = (ab_box){ab_v3_sub(c, half), ab_v3_add(c, half)};
    }
    ab_mesh mesh;
    boxes(&mesh, walls, 2);
    ab_sweep_tree tree;
    ab_err err = {0};
    assert_true(ab_sweep_build(&tree, &mesh, &err));
    ab_follow_input in = orbit_input(N, bounds, W, H, &tree);
    in.surface_exit = body_exit;
    in.surface_ctx = body;
    assert_true(ab_follow_keep_clear(&in, shots, &err));
    double r = AB_FOLLOW_RADIUS * HEIGHT, most = 0, last = 0;
    long close = 0;
    for (long i = 0; i < N; i++) {
        ab_v3 mid = ab_v3_scale(ab_v3_add(body[i].min, body[i].max), 0.5);
        ab_v3 d = ab_v3_sub(shots[i].eye, mid), o = ab_v3_sub(open[i].eye, mid);
        double len = ab_v3_len(d), open_len = ab_v3_len(o);
        assert_true(ab_v3_dist(ab_v3_scale(d, 1 / len), ab_v3_scale(o, 1 / open_len)) < 1e-9);
        assert_true(len <= open_len * (1 + 1e-12));
        if (ab_sweep_sphere(&tree, mid, ab_v3_scale(d, 1 / len), len, r) < len * (1 - 1e-9))
            fail_msg("frame %ld: a wall between the box and the eye", i);
        for (int b = 0; b < 2; b++) /* the mesh holds the walls as float */
            if (distance_to_box(shots[i].eye, &wall_box[b]) < r - 1e-6)
                fail_msg("frame %ld: the eye is %.4f from wall %d", i,
                         distance_to_box(shots[i].eye, &wall_box[b]), b);
        assert_true(out_of_box(shots[i].eye, &body[i]) >= r * (1 - 1e-9));
        double x, y;
        assert_true(on_screen(&shots[i], mid, W, H, &x, &y));
        if (!(fabs(x) < 1 && fabs(y) < 1))
            fail_msg("frame %ld: the box's middle is at %.3f, %.3f on the screen", i, x, y);
        double part = len / open_len;
        if (i > 0)
            most = fmax(most, fabs(part - last));
        last = part;
        close += len < 1.5;
    }
    assert_true(close > N / 3);
    /* The part eases at most as fast as the Gaussian (sigma a third of
     * AB_FOLLOW_EASE) takes a step from 0 to 1: 1 / (sigma sqrt(2 pi)) a
     * frame. */
    double sigma = AB_FOLLOW_EASE * FPS / 3.0;
    if (!(most < 1.0 / (sigma * sqrt(2.0 * AB_PI)) + 1e-3))
        fail_msg("the eye's part of the way changes by %.4f in a frame", most);
    ab_sweep_free(&tree);
    ab_mesh_free(&mesh);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_fits_any_aspect),
        cmocka_unit_test(test_stays_in_a_room),
        cmocka_unit_test(test_turns_away_from_a_wall),
        cmocka_unit_test(test_dead_end),
        cmocka_unit_test(test_orbit_in_front_of_a_wall),
        cmocka_unit_test(test_orbit_down_a_corridor),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
