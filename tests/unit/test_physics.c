/* Bullet shim: character controller, queries, dynamic bones, determinism. */
#include "tests/unit/unit.h"

#include <unistd.h>

#include "core/arena.h"
#include "core/physics.h"

#define G 9.8
#define DT (1.0 / 60.0)

static ab_phys_world *world_new(void)
{
    ab_err err = {0};
    ab_phys_world *w = NULL;
    assert_true(ab_phys_world_create(NULL, &w, &err));
    assert_non_null(w);
    return w;
}

static int add_plane_y(ab_phys_world *w, double y, int id)
{
    ab_err err = {0};
    ab_phys_plane p = {.normal = {0, 1, 0}, .constant = y, .id = id};
    int h = -1;
    assert_true(ab_phys_add_plane(w, &p, &h, &err));
    return h;
}

static int add_box(ab_phys_world *w, ab_v3 centre, ab_v3 half, int id)
{
    ab_err err = {0};
    ab_phys_box b = {.half_extents = half, .position = centre, .id = id};
    int h = -1;
    assert_true(ab_phys_add_box(w, &b, &h, &err));
    return h;
}

static ab_phys_character *char_new(ab_phys_world *w, ab_v3 foot)
{
    ab_err err = {0};
    ab_phys_character_desc d = {.radius = 0.3, .height = 1.8, .position = foot};
    ab_phys_character *c = NULL;
    assert_true(ab_phys_character_add(w, &d, &c, &err));
    return c;
}

static ab_phys_character_state move(ab_phys_world *w, ab_phys_character *c, ab_v3 vel)
{
    ab_err err = {0};
    ab_phys_character_state s;
    if (!ab_phys_character_move(w, c, vel, 0, &s, &err))
        fail_msg("move failed: %s", err.msg);
    return s;
}

/* Capsule shape matching the test character, for penetration checks. */
static double char_penetration(ab_phys_world *w, ab_v3 foot)
{
    ab_err err = {0};
    ab_phys_shape cap = {.type = AB_PHYS_SHAPE_CAPSULE, .radius = 0.3, .half_height = 0.6};
    double depth = -1;
    assert_true(ab_phys_penetration(w, &cap, ab_v3_make(foot.x, foot.y + 0.9, foot.z),
                                    ab_quat_identity(), 0, &depth, NULL, &err));
    return depth;
}

static void test_world_settings(void **state)
{
    (void)state;
    ab_phys_world *w = world_new();
    assert_near(ab_phys_world_step_length(w), 1.0 / 60.0, 0);
    ab_v3 g = ab_phys_world_gravity(w), up = ab_phys_world_up(w);
    assert_near(g.y, -9.8, 0);
    assert_near(up.y, 1, 0);
    assert_int_equal(ab_phys_world_ticks(w), 0);
    assert_true(ab_phys_step(w, NULL));
    assert_int_equal(ab_phys_world_ticks(w), 1);
    ab_phys_world_destroy(w);

    ab_err err = {0};
    ab_phys_world_desc d = {.up = 2, .step = 0.01};
    assert_true(ab_phys_world_create(&d, &w, &err));
    g = ab_phys_world_gravity(w);
    assert_near(g.z, -9.8, 0);
    assert_near(g.y, 0, 0);
    assert_near(ab_phys_world_step_length(w), 0.01, 0);
    ab_phys_world_destroy(w);

    d = (ab_phys_world_desc){.weightless = true};
    assert_true(ab_phys_world_create(&d, &w, &err));
    assert_near(ab_v3_len(ab_phys_world_gravity(w)), 0, 0);
    ab_phys_world_destroy(w);

    d = (ab_phys_world_desc){.up = 3};
    assert_false(ab_phys_world_create(&d, &w, &err));
    assert_int_equal(err.code, AB_E_RANGE);
    assert_null(w);
    ab_err_clear(&err);
    d = (ab_phys_world_desc){.step = NAN};
    assert_false(ab_phys_world_create(&d, &w, &err));
    assert_int_equal(err.code, AB_E_NUMBER);
    ab_err_clear(&err);
    d = (ab_phys_world_desc){.step = 2};
    assert_false(ab_phys_world_create(&d, &w, &err));
    assert_int_equal(err.code, AB_E_RANGE);
    ab_err_clear(&err);
    d = (ab_phys_world_desc){.gravity = {0, INFINITY, 0}};
    assert_false(ab_phys_world_create(&d, &w, &err));
    assert_int_equal(err.code, AB_E_NUMBER);

    /* The world's own allocation goes through ab_mem_* and fails cleanly. */
    ab_err_clear(&err);
    ab_mem_fail_after(0);
    bool ok = ab_phys_world_create(NULL, &w, &err);
    ab_mem_fail_after(-1);
    assert_false(ok);
    assert_int_equal(err.code, AB_E_NOMEM);
    assert_null(w);
}

static void test_walk_on_plane(void **state)
{
    (void)state;
    ab_phys_world *w = world_new();
    add_plane_y(w, 0, 1);
    ab_phys_character *c = char_new(w, ab_v3_make(0, 0, 0));
    ab_phys_character_state s;
    ab_phys_character_get(c, &s);
    assert_true(s.grounded);
    for (int i = 0; i < 600; i++) {
        s = move(w, c, ab_v3_make(1.5, 3.0 /* up part ignored */, 0.5));
        assert_true(s.grounded);
        assert_false(s.landed);
        assert_false(s.blocked);
        assert_int_equal(s.ground_id, 1);
        assert_true(s.position.y >= 0 && s.position.y < 0.01);
        assert_near(s.ground_normal.y, 1, 1e-5);
    }
    /* 10 s at (1.5, 0.5) */
    assert_near(s.position.x, 15.0, 0.01);
    assert_near(s.position.z, 5.0, 0.01);
    assert_near(s.velocity.x, 1.5, 1e-3);
    assert_near(s.velocity.y, 0, 1e-3);
    assert_true(char_penetration(w, s.position) < 1e-3);
    ab_phys_world_destroy(w);
}

/* Drops from rest, and walks off ledges of three heights. */
static void test_fall_and_land(void **state)
{
    (void)state;
    const double heights[3] = {0.5, 1.0, 2.0};
    double last_impact = 0;
    for (int k = 0; k < 3; k++) {
        double h = heights[k];
        /* Straight drop from rest: the impact speed is sqrt(2 g h). */
        ab_phys_world *w = world_new();
        add_plane_y(w, 0, 1);
        ab_phys_character *c = char_new(w, ab_v3_make(0, h, 0));
        ab_phys_character_state s;
        ab_phys_character_get(c, &s);
        assert_false(s.grounded);
        int landings = 0;
        double impact = 0;
        for (int i = 0; i < 240; i++) {
            s = move(w, c, ab_v3_make(0, 0, 0));
            if (s.landed) {
                landings++;
                impact = s.impact_speed;
            }
        }
        assert_int_equal(landings, 1);
        assert_true(s.grounded);
        assert_near(s.position.y, 0, 0.01);
        assert_near(impact, sqrt(2 * G * h), 0.005 * sqrt(2 * G * h));
        ab_phys_world_destroy(w);

        /* Walk off a box ledge (top at y = h, edge at x = 0) onto the floor. */
        w = world_new();
        add_plane_y(w, 0, 1);
        add_box(w, ab_v3_make(-5, h / 2, 0), ab_v3_make(5, h / 2, 5), 2);
        c = char_new(w, ab_v3_make(-1, h, 0));
        ab_phys_character_get(c, &s);
        assert_true(s.grounded);
        double last_ground_y = h;
        landings = 0;
        impact = 0;
        double land_x = 0;
        for (int i = 0; i < 300; i++) {
            ab_phys_character_state prev = s;
            s = move(w, c, ab_v3_make(1.5, 0, 0));
            if (prev.grounded && !s.grounded)
                last_ground_y = prev.position.y;
            if (s.landed) {
                landings++;
                impact = s.impact_speed;
                land_x = s.position.x;
                assert_int_equal(s.ground_id, 1);
            }
            assert_true(char_penetration(w, s.position) < 2e-3);
        }
        assert_int_equal(landings, 1);
        assert_true(s.grounded);
        assert_near(s.position.y, 0, 0.01);
        assert_true(land_x > 0);
        /* The capsule's round bottom follows the edge down until the contact
         * normal passes the 45 degree walkable limit, r (1 - cos 45) below
         * the top, and falls from there. */
        double drop = last_ground_y;
        assert_true(drop > h - 0.3 * (1 - cos(AB_PI / 4)) - 0.01 && drop < h);
        assert_near(impact, sqrt(2 * G * drop), 0.01 * sqrt(2 * G * drop));
        assert_true(impact > last_impact);
        last_impact = impact;
        ab_phys_world_destroy(w);
    }
}

static void test_wall_slide(void **state)
{
    (void)state;
    ab_phys_world *w = world_new();
    add_plane_y(w, 0, 1);
    /* Wall face at x = 2. */
    add_box(w, ab_v3_make(2.5, 1.5, 0), ab_v3_make(0.5, 1.5, 20), 7);
    ab_phys_character *c = char_new(w, ab_v3_make(0, 0, 0));
    ab_phys_character_state s;
    bool blocked = false;
    double z_prev = 0;
    for (int i = 0; i < 300; i++) {
        s = move(w, c, ab_v3_make(1, 0, 1));
        assert_true(s.position.x <= 2 - 0.3 + 1e-3);
        assert_true(s.position.z >= z_prev);
        z_prev = s.position.z;
        assert_true(s.grounded);
        assert_true(s.position.y < 0.01);
        assert_true(char_penetration(w, s.position) < 1e-3);
        if (s.blocked)
            blocked = true;
    }
    assert_true(blocked);
    assert_near(s.position.x, 2 - 0.3, 0.01);
    /* Sliding keeps the along-wall component: 5 s at 1 unit/s along z. */
    assert_near(s.position.z, 5.0, 0.02);
    assert_near(s.velocity.z, 1.0, 0.01);
    assert_near(s.velocity.x, 0.0, 0.01);

    /* Into a corner: it stops there. */
    add_box(w, ab_v3_make(0, 1.5, 7.5), ab_v3_make(5, 1.5, 0.5), 8); /* face at z = 7 */
    for (int i = 0; i < 300; i++) {
        s = move(w, c, ab_v3_make(1, 0, 1));
        assert_true(s.position.z <= 7 - 0.3 + 1e-3);
        assert_true(s.position.x <= 2 - 0.3 + 1e-3);
    }
    assert_near(s.position.x, 1.7, 0.01);
    assert_near(s.position.z, 6.7, 0.01);
    assert_near(ab_v3_len(s.velocity), 0, 0.01);
    ab_phys_world_destroy(w);
}

static void test_step_up(void **state)
{
    (void)state;
    ab_phys_world *w = world_new();
    add_plane_y(w, 0, 1);
    /* A 0.1 step (below the default step height 0.15) from x = 1, and a
     * 0.4 block (above it) from x = 4. */
    add_box(w, ab_v3_make(3, 0.05, 0), ab_v3_make(2, 0.05, 2), 2);
    add_box(w, ab_v3_make(6, 0.25, 0), ab_v3_make(1, 0.2, 2), 3);
    ab_phys_character *c = char_new(w, ab_v3_make(0, 0, 0));
    ab_phys_character_state s;
    bool on_step = false;
    for (int i = 0; i < 240; i++) {
        s = move(w, c, ab_v3_make(1.5, 0, 0));
        assert_true(s.grounded);
        assert_false(s.landed);
        if (s.ground_id == 2 && s.position.x > 1.5) {
            on_step = true;
            assert_near(s.position.y, 0.1, 0.01);
        }
        assert_true(char_penetration(w, s.position) < 1e-3);
    }
    assert_true(on_step);
    /* The block stops it (its face at x = 5). */
    assert_near(s.position.x, 5 - 0.3, 0.01);
    assert_true(s.blocked);
    assert_near(s.position.y, 0.1, 0.01);
    ab_phys_world_destroy(w);
}

/* A step higher than the round bottom can stand on by its edge alone
 * (r (1 - cos 45) = 0.088 here) and under the step height (0.15): the down
 * sweep after the lift meets the step's corner with a steep normal, and
 * the ground just past the corner makes it a step (it stopped there). */
static void test_step_up_past_the_round_bottom(void **state)
{
    (void)state;
    ab_phys_world *w = world_new();
    add_plane_y(w, 0, 1);
    add_box(w, ab_v3_make(4, 0.07, 0), ab_v3_make(3, 0.07, 2), 2); /* 0.14 high, from x = 1 */
    ab_phys_character *c = char_new(w, ab_v3_make(0, 0, 0));
    ab_phys_character_state s;
    for (int i = 0; i < 120; i++) {
        s = move(w, c, ab_v3_make(1.5, 0, 0));
        assert_false(s.landed);
        assert_true(char_penetration(w, s.position) < 1e-3);
    }
    assert_true(s.grounded);
    assert_int_equal(s.ground_id, 2);
    assert_near(s.position.y, 0.14, 0.01);
    assert_true(s.position.x > 2.5);
    ab_phys_world_destroy(w);
}

static void test_slope(void **state)
{
    (void)state;
    ab_phys_world *w = world_new();
    add_plane_y(w, 0, 1);
    ab_err err = {0};
    /* A 20 degree ramp rising along +x, starting near x = 1. */
    double a = 20 * AB_DEG2RAD;
    ab_phys_box ramp = {.half_extents = {3, 0.1, 2},
                        .position = {1 + 3 * cos(a) + 0.1 * sin(a), 3 * sin(a) - 0.1 * cos(a), 0},
                        .rotation = ab_quat_axis_angle(ab_v3_make(0, 0, 1), a),
                        .id = 4};
    assert_true(ab_phys_add_box(w, &ramp, NULL, &err));
    ab_phys_character *c = char_new(w, ab_v3_make(0, 0, 0));
    ab_phys_character_state s;
    for (int i = 0; i < 120; i++) {
        s = move(w, c, ab_v3_make(1, 0, 0));
        assert_true(s.grounded);
        assert_true(char_penetration(w, s.position) < 1e-3);
    }
    /* 2 s at 1 unit/s horizontally: on the ramp at x ~ 2. The capsule's
     * round bottom touches the slope uphill of the foot point, which rides
     * r (1 / cos a - 1) above the surface (plus the skin). */
    assert_int_equal(s.ground_id, 4);
    assert_near(s.position.x, 2.0, 0.01);
    assert_near(s.position.y, (s.position.x - 1) * tan(a) + 0.3 * (1 / cos(a) - 1), 0.006);
    assert_near(s.ground_normal.y, cos(a), 1e-3);
    ab_phys_world_destroy(w);

    /* A 60 degree slope is a wall. */
    w = world_new();
    add_plane_y(w, 0, 1);
    a = 60 * AB_DEG2RAD;
    ramp.position =
        (ab_v3){1 + 3 * cos(a) + 0.1 * sin(a), 3 * sin(a) - 0.1 * cos(a), 0};
    ramp.rotation = ab_quat_axis_angle(ab_v3_make(0, 0, 1), a);
    assert_true(ab_phys_add_box(w, &ramp, NULL, &err));
    c = char_new(w, ab_v3_make(0, 0, 0));
    for (int i = 0; i < 120; i++)
        s = move(w, c, ab_v3_make(1, 0, 0));
    assert_true(s.blocked);
    assert_true(s.position.y < 0.02);
    assert_true(s.position.x < 1.0);
    ab_phys_world_destroy(w);
}

static void test_jump(void **state)
{
    (void)state;
    ab_phys_world *w = world_new();
    add_plane_y(w, 0, 1);
    ab_phys_character *c = char_new(w, ab_v3_make(0, 0, 0));
    ab_err err = {0};
    ab_phys_character_state s;
    assert_true(ab_phys_character_move(w, c, ab_v3_make(0, 0, 0), 4.0, &s, &err));
    assert_false(s.grounded);
    double top = 0;
    int steps = 1;
    while (!s.landed && steps < 200) {
        s = move(w, c, ab_v3_make(0, 0, 0));
        if (s.position.y > top)
            top = s.position.y;
        steps++;
    }
    assert_true(s.landed);
    /* Apex v^2 / 2g and the flight time 2 v / g, to a step. */
    assert_near(top, 16.0 / (2 * G), 0.02);
    assert_near(steps * DT, 8.0 / G, 2 * DT);
    assert_near(s.impact_speed, 4.0, 0.05);
    ab_phys_world_destroy(w);
}

/* The same controller in a Z-up world: walks, steps off a ledge, lands. */
static void test_z_up(void **state)
{
    (void)state;
    ab_err err = {0};
    ab_phys_world_desc wd = {.up = 2};
    ab_phys_world *w = NULL;
    assert_true(ab_phys_world_create(&wd, &w, &err));
    ab_phys_plane p = {.normal = {0, 0, 1}, .constant = 0, .id = 1};
    assert_true(ab_phys_add_plane(w, &p, NULL, &err));
    double h = 1.0;
    add_box(w, ab_v3_make(-5, 0, h / 2), ab_v3_make(5, 5, h / 2), 2);
    ab_phys_character *c = char_new(w, ab_v3_make(-2, 0, h));
    ab_phys_character_state s, prev;
    ab_phys_character_get(c, &s);
    assert_true(s.grounded);
    assert_near(s.ground_normal.z, 1, 1e-5);
    double last_ground = h, impact = 0;
    int landings = 0;
    for (int i = 0; i < 240; i++) {
        prev = s;
        s = move(w, c, ab_v3_make(1.5, 0, 5.0 /* up part ignored */));
        if (prev.grounded && !s.grounded)
            last_ground = prev.position.z;
        if (s.landed) {
            landings++;
            impact = s.impact_speed;
        }
        if (s.grounded && s.position.x < -0.5)
            assert_near(s.position.z, h, 0.01);
    }
    assert_int_equal(landings, 1);
    assert_true(s.grounded);
    assert_near(s.position.z, 0, 0.01);
    assert_near(s.position.y, 0, 1e-6);
    assert_near(s.position.x, -2 + 1.5 * 4, 0.01);
    assert_near(impact, sqrt(2 * G * last_ground), 0.01 * sqrt(2 * G * last_ground));
    ab_phys_world_destroy(w);
}

static void test_ray(void **state)
{
    (void)state;
    ab_phys_world *w = world_new();
    ab_err err = {0};
    int plane = add_plane_y(w, 0, 10);
    int near_box = add_box(w, ab_v3_make(0, 1, 0), ab_v3_make(0.5, 1, 0.5), 11);
    int far_box = add_box(w, ab_v3_make(5, 1, 0), ab_v3_make(0.5, 1, 0.5), 12);
    ab_phys_hit hit;
    /* Down onto the near box's top. */
    assert_true(ab_phys_ray(w, ab_v3_make(0.1, 5, 0.2), ab_v3_make(0.1, -5, 0.2), 0, &hit, &err));
    assert_true(hit.found);
    assert_int_equal(hit.handle, near_box);
    assert_int_equal(hit.id, 11);
    assert_int_equal(hit.kind, AB_PHYS_STATIC);
    assert_near(hit.point.y, 2, 1e-4);
    assert_near(hit.normal.y, 1, 1e-5);
    assert_near(hit.fraction, 0.3, 1e-5);
    assert_near(hit.distance, 3, 1e-4);
    /* Sideways: the far box's -x face, past the near one. */
    assert_true(ab_phys_ray(w, ab_v3_make(1, 1, 0), ab_v3_make(10, 1, 0), 0, &hit, &err));
    assert_int_equal(hit.handle, far_box);
    assert_near(hit.point.x, 4.5, 1e-4);
    assert_near(hit.normal.x, -1, 1e-5);
    /* Between the boxes, down to the plane. */
    assert_true(ab_phys_ray(w, ab_v3_make(2, 3, 0), ab_v3_make(2, -1, 0), 0, &hit, &err));
    assert_int_equal(hit.handle, plane);
    assert_near(hit.point.y, 0, 1e-4);
    /* Too short to reach anything. */
    assert_true(ab_phys_ray(w, ab_v3_make(2, 3, 0), ab_v3_make(2, 1, 0), 0, &hit, &err));
    assert_false(hit.found);
    assert_int_equal(hit.handle, -1);
    /* A zero-length ray hits nothing. */
    assert_true(ab_phys_ray(w, ab_v3_make(0, 1, 0), ab_v3_make(0, 1, 0), 0, &hit, &err));
    assert_false(hit.found);
    /* Static-only by default: a kinematic capsule is seen only through the mask. */
    ab_phys_kinematic_desc kd = {.shape = {.type = AB_PHYS_SHAPE_CAPSULE, .radius = 0.2, .half_height = 0.5},
                                 .position = {2, 1, 0}, .id = 13};
    int kin = -1;
    assert_true(ab_phys_add_kinematic(w, &kd, &kin, &err));
    assert_true(ab_phys_ray(w, ab_v3_make(2, 3, 0), ab_v3_make(2, -1, 0), 0, &hit, &err));
    assert_int_equal(hit.handle, plane);
    assert_true(ab_phys_ray(w, ab_v3_make(2, 3, 0), ab_v3_make(2, -1, 0), AB_PHYS_ALL, &hit, &err));
    assert_int_equal(hit.handle, kin);
    assert_int_equal(hit.kind, AB_PHYS_KINEMATIC);
    assert_near(hit.point.y, 1.7, 1e-3);
    assert_true(ab_phys_ray(w, ab_v3_make(2, 3, 0), ab_v3_make(2, -1, 0), AB_PHYS_KINEMATIC, &hit, &err));
    assert_int_equal(hit.handle, kin);

    /* A mesh quad at y = 3 over x, z in [-1, 1] x [-1, 1], hit from either side. */
    const double v[] = {-1, 3, -1, 1, 3, -1, 1, 3, 1, -1, 3, 1};
    const int ix[] = {0, 1, 2, 0, 2, 3};
    ab_phys_mesh m = {.vertices = v, .nvertices = 4, .indices = ix, .ntriangles = 2, .id = 14};
    int mh = -1;
    assert_true(ab_phys_add_mesh(w, &m, &mh, &err));
    assert_int_equal(ab_phys_mesh_triangles(w, mh), 2);
    assert_true(ab_phys_ray(w, ab_v3_make(0.3, 5, 0.1), ab_v3_make(0.3, 0, 0.1), 0, &hit, &err));
    assert_int_equal(hit.handle, mh);
    assert_near(hit.point.y, 3, 1e-4);
    assert_near(hit.normal.y, 1, 1e-5);
    assert_true(ab_phys_ray(w, ab_v3_make(0.3, 2.5, 0.1), ab_v3_make(0.3, 5, 0.1), 0, &hit, &err));
    assert_int_equal(hit.handle, mh);
    assert_near(hit.normal.y, -1, 1e-5);

    /* Bad input. */
    assert_false(ab_phys_ray(w, ab_v3_make(NAN, 0, 0), ab_v3_make(0, 1, 0), 0, &hit, &err));
    assert_int_equal(err.code, AB_E_NUMBER);
    ab_err_clear(&err);
    assert_false(ab_phys_ray(w, ab_v3_make(0, 0, 0), ab_v3_make(0, 1, 0), 64, &hit, &err));
    assert_int_equal(err.code, AB_E_RANGE);
    ab_phys_world_destroy(w);
}

static void test_sphere_query(void **state)
{
    (void)state;
    ab_phys_world *w = world_new();
    ab_err err = {0};
    add_plane_y(w, 0, 1);
    /* Centre at (0, 2, 0): a wall face 1.0 away at x = +1, a far wall face
     * 3.0 away at x = -3, the floor 2.0 below. Radius 1.75 reaches only the
     * near wall. */
    int near_wall = add_box(w, ab_v3_make(1.25, 2, 0), ab_v3_make(0.25, 2, 3), 2);
    add_box(w, ab_v3_make(-3.25, 2, 0), ab_v3_make(0.25, 2, 3), 3);
    ab_phys_contact cs[8];
    int n = -1;
    assert_true(ab_phys_sphere_query(w, ab_v3_make(0, 2, 0), 1.75, 0, cs, 8, &n, &err));
    assert_int_equal(n, 1);
    assert_int_equal(cs[0].handle, near_wall);
    assert_int_equal(cs[0].id, 2);
    assert_near(cs[0].normal.x, -1, 1e-4);
    assert_near(cs[0].point.x, 1, 1e-3);
    assert_near(cs[0].point.y, 2, 1e-3);
    assert_near(cs[0].distance, 1, 1e-3);

    /* Lower: the floor comes in reach too, sorted by distance. */
    assert_true(ab_phys_sphere_query(w, ab_v3_make(0, 1.5, 0), 1.75, 0, cs, 8, &n, &err));
    assert_int_equal(n, 2);
    assert_int_equal(cs[0].handle, near_wall);
    assert_int_equal(cs[1].id, 1);
    assert_near(cs[1].distance, 1.5, 1e-3);
    assert_near(cs[1].normal.y, 1, 1e-4);
    /* A short array gets the nearest; the count tells them all. */
    assert_true(ab_phys_sphere_query(w, ab_v3_make(0, 1.5, 0), 1.75, 0, cs, 1, &n, &err));
    assert_int_equal(n, 2);
    assert_int_equal(cs[0].handle, near_wall);
    assert_true(ab_phys_sphere_query(w, ab_v3_make(0, 1.5, 0), 1.75, 0, NULL, 0, &n, &err));
    assert_int_equal(n, 2);

    /* A mesh wall (two triangles in the plane z = 1): one contact per
     * triangle in reach. The centre projects into the second triangle (face
     * contact, normal -z); the first one's closest point is on the shared
     * diagonal, 0.149 away in the plane. */
    const double v[] = {-5, 0, 1, 5, 0, 1, 5, 4, 1, -5, 4, 1};
    const int ix[] = {0, 1, 2, 0, 2, 3};
    ab_phys_mesh m = {.vertices = v, .nvertices = 4, .indices = ix, .ntriangles = 2, .id = 9};
    int mh = -1;
    assert_true(ab_phys_add_mesh(w, &m, &mh, &err));
    assert_true(ab_phys_sphere_query(w, ab_v3_make(-0.4, 2, 0), 1.2, 0, cs, 8, &n, &err));
    assert_int_equal(n, 2);
    assert_int_equal(cs[0].handle, mh);
    assert_near(cs[0].normal.z, -1, 1e-4);
    assert_near(cs[0].point.x, -0.4, 1e-3);
    assert_near(cs[0].point.y, 2, 1e-3);
    assert_near(cs[0].point.z, 1, 1e-4);
    assert_near(cs[0].distance, 1, 1e-3);
    double edge = fabs((-0.4 + 5) * 4 - 2 * 10) / sqrt(116);
    assert_int_equal(cs[1].handle, mh);
    assert_near(cs[1].distance, sqrt(1 + edge * edge), 1e-3);
    assert_near(cs[1].point.z, 1, 1e-4);
    assert_near(cs[1].normal.z, -1 / sqrt(1 + edge * edge), 1e-3);

    assert_false(ab_phys_sphere_query(w, ab_v3_make(0, 2, 0), 0, 0, cs, 8, &n, &err));
    assert_int_equal(err.code, AB_E_RANGE);
    ab_err_clear(&err);
    assert_false(ab_phys_sphere_query(w, ab_v3_make(0, 2, 0), 1, 0, NULL, 3, &n, &err));
    assert_int_equal(err.code, AB_E_USAGE);
    ab_phys_world_destroy(w);
}

static void test_penetration(void **state)
{
    (void)state;
    ab_phys_world *w = world_new();
    ab_err err = {0};
    add_plane_y(w, 0, 1);
    int box = add_box(w, ab_v3_make(0, 1, 0), ab_v3_make(1, 1, 1), 2);
    /* A capsule (radius 0.2) standing on the box top with its bottom 0.15 deep. */
    ab_phys_shape cap = {.type = AB_PHYS_SHAPE_CAPSULE, .radius = 0.2, .half_height = 0.5};
    double depth = -1;
    ab_phys_contact deep;
    assert_true(ab_phys_penetration(w, &cap, ab_v3_make(0.2, 2 + 0.7 - 0.15, 0.1),
                                    ab_quat_identity(), 0, &depth, &deep, &err));
    assert_near(depth, 0.15, 2e-3);
    assert_int_equal(deep.handle, box);
    assert_near(deep.normal.y, 1, 1e-3);
    /* Lifted clear of it: 0. */
    assert_true(ab_phys_penetration(w, &cap, ab_v3_make(0.2, 2.75, 0.1), ab_quat_identity(), 0,
                                    &depth, &deep, &err));
    assert_near(depth, 0, 0);
    assert_int_equal(deep.handle, -1);
    /* Lying across the floor beside the box, 0.05 into the plane; the shape's
     * own rotation turns its axis to x. */
    ab_phys_shape lying = cap;
    lying.rotation = ab_quat_axis_angle(ab_v3_make(0, 0, 1), AB_PI / 2);
    assert_true(ab_phys_penetration(w, &lying, ab_v3_make(3, 0.15, 0), ab_quat_identity(), 0,
                                    &depth, &deep, &err));
    assert_near(depth, 0.05, 2e-3);
    assert_int_equal(deep.id, 1);
    /* The contact list of that pose. */
    ab_phys_contact cs[4];
    int n = 0;
    assert_true(ab_phys_shape_contacts(w, &lying, ab_v3_make(3, 0.15, 0), ab_quat_identity(), 0,
                                       cs, 4, &n, &err));
    assert_true(n >= 1);
    assert_near(cs[0].distance, -0.05, 2e-3);
    /* A body's own penetration. */
    ab_phys_kinematic_desc kd = {.shape = cap, .position = {-0.5, 2.6, 0}};
    int kin = -1;
    assert_true(ab_phys_add_kinematic(w, &kd, &kin, &err));
    assert_true(ab_phys_body_penetration(w, kin, 0, &depth, &deep, &err));
    assert_near(depth, 0.1, 2e-3);
    ab_phys_world_destroy(w);
}

/* A hip anchor at (0, 1, 0) with one skirt bone hanging from (0.2, 1, 0)
 * outwards and down, 30 degrees from vertical; the joint's X axis is world
 * Z (the outward swing axis, as the reference's limits expect). */
typedef struct skirt_rig {
    ab_phys_world *w;
    int hip, bone;
} skirt_rig;

static ab_quat skirt_rotation(double tilt)
{
    /* columns: X = (0,0,1), Y = (sin t, -cos t, 0), Z = X x Y */
    ab_v3 x = {0, 0, 1}, y = {sin(tilt), -cos(tilt), 0};
    ab_v3 z = ab_v3_cross(x, y);
    const double m[3][3] = {{x.x, y.x, z.x}, {x.y, y.y, z.y}, {x.z, y.z, z.z}};
    return ab_quat_from_mat3(m);
}

static int add_skirt_bone(ab_phys_world *w, int parent, ab_v3 at, double tilt, int id)
{
    ab_err err = {0};
    ab_phys_dynamic_desc d = {
        .parent = parent,
        .shape = {.type = AB_PHYS_SHAPE_CAPSULE, .radius = 0.15, .half_height = 0.3,
                  .offset = {0, 0.3, 0}},
        .mass = 1,
        .position = at,
        .rotation = skirt_rotation(tilt),
        .id = id,
    };
    int h = -1;
    if (!ab_phys_add_dynamic(w, &d, &h, &err))
        fail_msg("add_dynamic: %s", err.msg);
    return h;
}

static skirt_rig skirt_new(void)
{
    skirt_rig r;
    ab_err err = {0};
    r.w = world_new();
    ab_phys_kinematic_desc hip = {.position = {0, 1, 0}, .id = 100};
    assert_true(ab_phys_add_kinematic(r.w, &hip, &r.hip, &err));
    r.bone = add_skirt_bone(r.w, r.hip, ab_v3_make(0.2, 1, 0), 30 * AB_DEG2RAD, 101);
    return r;
}

static void test_skirt_spring(void **state)
{
    (void)state;
    skirt_rig r = skirt_new();
    ab_err err = {0};
    double ang[3];
    assert_true(ab_phys_body_angles(r.w, r.bone, ang, &err));
    assert_near(ang[0], 0, 1e-6);
    /* Hang for 3 s: gravity pulls it towards vertical against the spring. */
    for (int i = 0; i < 180; i++) {
        assert_true(ab_phys_step(r.w, &err));
        assert_true(ab_phys_body_angles(r.w, r.bone, ang, &err));
        assert_true(ang[0] >= -0.5 - 0.01 && ang[0] <= 0.35 + 0.01);
        assert_true(fabs(ang[1]) <= 0.1 + 0.01);
        assert_true(fabs(ang[2]) < 0.01);
    }
    /* Static balance k a = m g d sin(30 deg - a), d = 0.3 to the centre of
     * mass; the swing is about +X here, so it is the positive direction. */
    double a = 0;
    for (int i = 0; i < 50; i++)
        a = 1 * G * 0.3 * sin(30 * AB_DEG2RAD - a) / 50;
    double rest = ang[0];
    assert_near(rest, a, 0.01 * a);
    ab_v3 lin, angv;
    assert_true(ab_phys_body_velocity(r.w, r.bone, &lin, &angv, &err));
    assert_true(ab_v3_len(angv) < 0.01);
    /* Queries see the body where the step left it. */
    ab_v3 centre = ab_v3_add(ab_v3_make(0.2, 1, 0),
                             ab_quat_rotate(skirt_rotation(30 * AB_DEG2RAD - rest), ab_v3_make(0, 0.3, 0)));
    ab_phys_hit hit;
    assert_true(ab_phys_ray(r.w, ab_v3_add(centre, ab_v3_make(0, 0, 1)),
                            ab_v3_add(centre, ab_v3_make(0, 0, -1)), AB_PHYS_DYNAMIC, &hit, &err));
    assert_true(hit.found);
    assert_int_equal(hit.handle, r.bone);
    assert_int_equal(hit.id, 101);
    assert_near(hit.point.z, 0.15, 2e-3);
    /* The joint holds the bone's top at the hip's (0.2, 1, 0). */
    ab_v3 p;
    ab_quat q;
    assert_true(ab_phys_body_transform(r.w, r.bone, &p, &q, &err));
    assert_true(ab_v3_dist(p, ab_v3_make(0.2, 1, 0)) < 2e-3);

    /* Jerk the hip 0.3 in +x over 0.1 s: the skirt lags (swings), stays in
     * its limits, and settles back. */
    double peak = 0;
    for (int i = 1; i <= 6; i++) {
        assert_true(ab_phys_kinematic_move(r.w, r.hip, ab_v3_make(0.05 * i, 1, 0),
                                           ab_quat_identity(), &err));
        assert_true(ab_phys_step(r.w, &err));
        assert_true(ab_phys_body_angles(r.w, r.bone, ang, &err));
        if (fabs(ang[0] - rest) > peak)
            peak = fabs(ang[0] - rest);
    }
    for (int i = 0; i < 180; i++) {
        assert_true(ab_phys_step(r.w, &err));
        assert_true(ab_phys_body_angles(r.w, r.bone, ang, &err));
        assert_true(ang[0] >= -0.5 - 0.02 && ang[0] <= 0.35 + 0.02);
        assert_true(fabs(ang[1]) <= 0.1 + 0.01);
        if (i < 30 && fabs(ang[0] - rest) > peak)
            peak = fabs(ang[0] - rest);
    }
    assert_true(peak > 0.05);
    assert_near(ang[0], rest, 0.005);
    assert_true(ab_phys_body_transform(r.w, r.bone, &p, &q, &err));
    assert_true(ab_v3_dist(p, ab_v3_make(0.5, 1, 0)) < 2e-3);
    ab_phys_world_destroy(r.w);
}

/* A kinematic leg that sweeps fast up through the skirt would turn the
 * bone far past its limits (a contact with a kinematic body beats the
 * joint's limit rows): the limits hold after every step, exactly, and once
 * the leg is gone the bone swings back to where it hangs. */
static void test_skirt_limits_hold(void **state)
{
    (void)state;
    ab_err err = {0};
    skirt_rig r = skirt_new();
    const ab_phys_joint lim = ab_phys_joint_default();
    double ang[3];
    for (int i = 0; i < 120; i++)
        assert_true(ab_phys_step(r.w, &err));
    assert_true(ab_phys_body_angles(r.w, r.bone, ang, &err));
    double rest = ang[0];
    ab_phys_shape leg = {.type = AB_PHYS_SHAPE_CAPSULE, .radius = 0.08, .half_height = 0.1};
    ab_phys_kinematic_desc kd = {.shape = leg, .position = {0.15, 0.45, 0}, .id = 200};
    int legh = -1;
    assert_true(ab_phys_add_kinematic(r.w, &kd, &legh, &err));
    double lowest = 0, highest = 0;
    for (int i = 1; i <= 60; i++) {
        double u = i < 20 ? i / 20.0 : 1.0; /* out and up in a third of a second */
        ab_v3 at = ab_v3_make(0.15 + 0.8 * u, 0.45 + 0.3 * u, 0);
        assert_true(ab_phys_kinematic_move(r.w, legh, at, ab_quat_identity(), &err));
        assert_true(ab_phys_step(r.w, &err));
        assert_true(ab_phys_body_angles(r.w, r.bone, ang, &err));
        for (int k = 0; k < 3; k++) {
            if (ang[k] < lim.lower[k] - 1e-5 || ang[k] > lim.upper[k] + 1e-5)
                fail_msg("step %d: angle %d is %g, outside [%g, %g]", i, k, ang[k], lim.lower[k],
                         lim.upper[k]);
        }
        lowest = fmin(lowest, ang[0]);
        highest = fmax(highest, ang[0]);
    }
    /* The leg drove it all the way to a limit. */
    assert_true(fabs(lowest - lim.lower[0]) < 1e-4 || fabs(highest - lim.upper[0]) < 1e-4);
    assert_true(ab_phys_kinematic_move(r.w, legh, ab_v3_make(5, 0.45, 0), ab_quat_identity(), &err));
    for (int i = 0; i < 240; i++)
        assert_true(ab_phys_step(r.w, &err));
    assert_true(ab_phys_body_angles(r.w, r.bone, ang, &err));
    assert_near(ang[0], rest, 0.005);
    ab_phys_world_destroy(r.w);
}

static void test_skirt_filtering(void **state)
{
    (void)state;
    ab_err err = {0};
    /* A second bone overlapping the first must not disturb it: dynamic
     * bodies never collide with each other. */
    skirt_rig a = skirt_new(), b = skirt_new();
    add_skirt_bone(b.w, b.hip, ab_v3_make(0.22, 1, 0.05), 30 * AB_DEG2RAD, 102);
    for (int i = 0; i < 120; i++) {
        assert_true(ab_phys_kinematic_move(a.w, a.hip, ab_v3_make(0.01 * i, 1, 0), ab_quat_identity(), &err));
        assert_true(ab_phys_kinematic_move(b.w, b.hip, ab_v3_make(0.01 * i, 1, 0), ab_quat_identity(), &err));
        assert_true(ab_phys_step(a.w, &err));
        assert_true(ab_phys_step(b.w, &err));
    }
    ab_v3 pa, pb;
    ab_quat qa, qb;
    assert_true(ab_phys_body_transform(a.w, a.bone, &pa, &qa, &err));
    assert_true(ab_phys_body_transform(b.w, b.bone, &pb, &qb, &err));
    assert_memory_equal(&pa, &pb, sizeof pa);
    assert_memory_equal(&qa, &qb, sizeof qa);
    ab_phys_world_destroy(a.w);
    ab_phys_world_destroy(b.w);

    /* A parent with a shape overlapping the bone does not touch it: the
     * bone hangs as it does from a shapeless anchor. */
    skirt_rig r0 = skirt_new();
    ab_phys_world *w2 = world_new();
    ab_phys_kinematic_desc fat = {
        .shape = {.type = AB_PHYS_SHAPE_CAPSULE, .radius = 0.3, .half_height = 0.2},
        .position = {0, 1, 0}};
    int fat_hip = -1;
    assert_true(ab_phys_add_kinematic(w2, &fat, &fat_hip, &err));
    int bone2 = add_skirt_bone(w2, fat_hip, ab_v3_make(0.2, 1, 0), 30 * AB_DEG2RAD, 101);
    double ang[3], ang2[3];
    for (int i = 0; i < 60; i++) {
        assert_true(ab_phys_step(r0.w, &err));
        assert_true(ab_phys_step(w2, &err));
    }
    assert_true(ab_phys_body_angles(r0.w, r0.bone, ang, &err));
    assert_true(ab_phys_body_angles(w2, bone2, ang2, &err));
    for (int k = 0; k < 3; k++)
        assert_near(ang2[k], ang[k], 1e-6);
    ab_phys_world_destroy(r0.w);
    ab_phys_world_destroy(w2);

    /* A kinematic leg capsule moving out through the skirt pushes it
     * outwards (about the joint's X) without staying inside it. */
    skirt_rig r = skirt_new();
    ab_phys_shape leg = {.type = AB_PHYS_SHAPE_CAPSULE, .radius = 0.08, .half_height = 0.1};
    ab_phys_kinematic_desc kd = {.shape = leg, .position = {0.15, 0.45, 0}, .id = 200};
    int legh = -1;
    assert_true(ab_phys_add_kinematic(r.w, &kd, &legh, &err));
    for (int i = 0; i < 120; i++)
        assert_true(ab_phys_step(r.w, &err));
    assert_true(ab_phys_body_angles(r.w, r.bone, ang, &err));
    double rest = ang[0], max_swing = 0, worst = 0;
    for (int i = 0; i < 120; i++) {
        double x = 0.15 + 0.2 * (i < 60 ? i / 60.0 : 1.0);
        assert_true(ab_phys_kinematic_move(r.w, legh, ab_v3_make(x, 0.45, 0), ab_quat_identity(), &err));
        assert_true(ab_phys_step(r.w, &err));
        assert_true(ab_phys_body_angles(r.w, r.bone, ang, &err));
        assert_true(ang[0] >= -0.5 - 0.02 && ang[0] <= 0.35 + 0.02);
        assert_true(fabs(ang[1]) <= 0.1 + 0.01 && fabs(ang[2]) <= 0.01);
        if (fabs(ang[0] - rest) > max_swing)
            max_swing = fabs(ang[0] - rest);
        double depth = 0;
        assert_true(ab_phys_body_penetration(r.w, r.bone, AB_PHYS_KINEMATIC, &depth, NULL, &err));
        if (depth > worst)
            worst = depth;
    }
    /* It swings out as far as the leg demands (about 0.33 rad here), in
     * contact but not inside it. */
    assert_true(max_swing > 0.2);
    assert_true(worst < 0.005);
    /* The hip anchor (AB_PHYS_SHAPE_NONE) touches nothing. */
    double depth = -1;
    assert_true(ab_phys_body_penetration(r.w, r.hip, AB_PHYS_ALL, &depth, NULL, &err));
    assert_near(depth, 0, 0);
    ab_phys_world_destroy(r.w);
}

/* A scene with everything: floor, ledge, wall, mesh, character, skirt on a
 * moving hip, a leg, a ray and a sphere query per step. Writes every result
 * it sees to out (n doubles). */
static void run_scene(int steps, double *out, int nout, int *written)
{
    ab_err err = {0};
    ab_phys_world *w = world_new();
    add_plane_y(w, 0, 1);
    add_box(w, ab_v3_make(6, 0.25, 0), ab_v3_make(1, 0.25, 3), 2);
    add_box(w, ab_v3_make(3, 1.5, 2.5), ab_v3_make(4, 1.5, 0.2), 3);
    const double v[] = {-5, 0.02, -5, 5, 0.02, -5, 5, 0.3, 5, -5, 0.02, 5};
    const int ix[] = {0, 1, 2, 0, 2, 3};
    ab_phys_mesh m = {.vertices = v, .nvertices = 4, .indices = ix, .ntriangles = 2, .id = 4,
                      .position = {-8, 0, 0}};
    assert_true(ab_phys_add_mesh(w, &m, NULL, &err));
    ab_phys_character *c = char_new(w, ab_v3_make(0, 0, 0));
    ab_phys_kinematic_desc hip = {.position = {0, 1, 0}, .id = 100};
    int hiph = -1;
    assert_true(ab_phys_add_kinematic(w, &hip, &hiph, &err));
    int bones[8];
    for (int k = 0; k < 8; k++) {
        double yaw = k * AB_PI / 4;
        ab_quat turn = ab_quat_axis_angle(ab_v3_make(0, 1, 0), yaw);
        ab_v3 at = ab_v3_add(ab_v3_make(0, 1, 0), ab_quat_rotate(turn, ab_v3_make(0.2, 0, 0)));
        ab_err e2 = {0};
        ab_phys_dynamic_desc d = {
            .parent = hiph,
            .shape = {.type = AB_PHYS_SHAPE_CAPSULE, .radius = 0.15, .half_height = 0.3,
                      .offset = {0, 0.3, 0}},
            .mass = 1,
            .position = at,
            .rotation = ab_quat_mul(turn, skirt_rotation(20 * AB_DEG2RAD)),
            .id = 101 + k,
        };
        assert_true(ab_phys_add_dynamic(w, &d, &bones[k], &e2));
    }
    ab_phys_kinematic_desc legd = {
        .shape = {.type = AB_PHYS_SHAPE_CAPSULE, .radius = 0.08, .half_height = 0.35},
        .position = {0.1, 0.5, 0}, .id = 200};
    int leg = -1;
    assert_true(ab_phys_add_kinematic(w, &legd, &leg, &err));
    int n = 0;
#define PUT(x)                    \
    do {                          \
        if (n < nout)             \
            out[n] = (x);         \
        n++;                      \
    } while (0)
    for (int i = 0; i < steps; i++) {
        double t = i * DT;
        ab_v3 vel = ab_v3_make(1.5 * cos(0.3 * t), 0, 1.5 * sin(0.7 * t));
        ab_phys_character_state s;
        assert_true(ab_phys_character_move(w, c, vel, (i % 400) == 200 ? 3.0 : 0, &s, &err));
        ab_v3 hp = ab_v3_add(s.position, ab_v3_make(0, 1.0, 0));
        ab_quat hq = ab_quat_axis_angle(ab_v3_make(0, 1, 0), 0.5 * sin(2 * t));
        assert_true(ab_phys_kinematic_move(w, hiph, hp, hq, &err));
        ab_v3 lp = ab_v3_add(hp, ab_quat_rotate(hq, ab_v3_make(0.1, -0.5, 0.15 * sin(6 * t))));
        assert_true(ab_phys_kinematic_move(w, leg, lp, hq, &err));
        assert_true(ab_phys_step(w, &err));
        ab_phys_hit hit;
        assert_true(ab_phys_ray(w, ab_v3_add(hp, ab_v3_make(0, 1, 0)), ab_v3_add(hp, ab_v3_make(0, 4, 0)), 0, &hit, &err));
        ab_phys_contact cs[16];
        int nc = 0;
        assert_true(ab_phys_sphere_query(w, ab_v3_add(hp, ab_v3_make(0, 1, 0)), 1.75, 0, cs, 16, &nc, &err));
        PUT(s.position.x);
        PUT(s.position.y);
        PUT(s.position.z);
        PUT(s.velocity.y);
        PUT(s.impact_speed);
        PUT(hit.found ? hit.point.y : -1);
        PUT(nc);
        for (int k = 0; k < nc && k < 16; k++) {
            PUT(cs[k].distance);
            PUT(cs[k].normal.x);
        }
        for (int k = 0; k < 8; k++) {
            ab_v3 p;
            ab_quat q;
            assert_true(ab_phys_body_transform(w, bones[k], &p, &q, &err));
            PUT(p.x);
            PUT(p.y);
            PUT(p.z);
            PUT(q.x);
            PUT(q.y);
            PUT(q.z);
            PUT(q.w);
        }
    }
#undef PUT
    *written = n;
    ab_phys_world_destroy(w);
}

static void test_determinism(void **state)
{
    (void)state;
    enum { STEPS = 600, CAP = STEPS * 120 };
    double *a = calloc(CAP, sizeof *a), *b = calloc(CAP, sizeof *b);
    assert_non_null(a);
    assert_non_null(b);
    int na = 0, nb = 0;
    run_scene(STEPS, a, CAP, &na);
    run_scene(STEPS, b, CAP, &nb);
    assert_int_equal(na, nb);
    assert_true(na <= CAP);
    assert_true(na > STEPS * 60);
    assert_memory_equal(a, b, (size_t)na * sizeof *a);
    free(a);
    free(b);
}

/* The same scene in another process (another heap layout, ASLR) gives the
 * same bits: this binary run with AB_PHYS_DUMP_STEPS set writes its results
 * to stdout instead of running the tests (see main). */
static void test_determinism_across_processes(void **state)
{
    (void)state;
    enum { STEPS = 300, CAP = STEPS * 120 };
    char self[1024];
    ssize_t len = readlink("/proc/self/exe", self, sizeof self - 1);
    if (len <= 0)
        skip();
    self[len] = 0;
    char cmd[1200];
    snprintf(cmd, sizeof cmd, "AB_PHYS_DUMP_STEPS=%d '%s'", STEPS, self);
    double *a = calloc(CAP, sizeof *a), *b = calloc(CAP, sizeof *b);
    assert_non_null(a);
    assert_non_null(b);
    int na = 0;
    run_scene(STEPS, a, CAP, &na);
    FILE *p = popen(cmd, "r");
    assert_non_null(p);
    size_t nb = fread(b, sizeof *b, CAP, p);
    assert_int_equal(pclose(p), 0);
    assert_int_equal((int)nb, na);
    assert_memory_equal(a, b, (size_t)na * sizeof *a);
    free(a);
    free(b);
}

static void test_long_run_finite(void **state)
{
    (void)state;
    enum { STEPS = 10000, CAP = 4096 };
    double *out = calloc(CAP, sizeof *out);
    assert_non_null(out);
    int n = 0;
    /* run_scene asserts every call succeeds (ab_phys_step fails on a
     * non-finite body); the tail of the run must be finite too. */
    run_scene(STEPS, out, CAP, &n);
    assert_true(n > CAP);
    for (int i = 0; i < CAP; i++)
        assert_true(isfinite(out[i]));
    free(out);
}

/* A small OBJ reader for the level (v and f lines; faces fanned into
 * triangles; v/vt/vn and negative indices). */
typedef struct obj_mesh {
    double *v;
    int *ix;
    int nv, nt;
} obj_mesh;

static bool obj_read(const char *path, obj_mesh *m)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        return false;
    int cap_v = 1024, cap_t = 1024;
    m->v = malloc(sizeof(double) * 3 * cap_v);
    m->ix = malloc(sizeof(int) * 3 * cap_t);
    m->nv = m->nt = 0;
    char line[1024];
    while (fgets(line, sizeof line, f)) {
        if (line[0] == 'v' && line[1] == ' ') {
            if (m->nv == cap_v) {
                cap_v *= 2;
                m->v = realloc(m->v, sizeof(double) * 3 * cap_v);
            }
            double *p = m->v + 3 * m->nv;
            if (sscanf(line + 2, "%lf %lf %lf", &p[0], &p[1], &p[2]) == 3)
                m->nv++;
        } else if (line[0] == 'f' && line[1] == ' ') {
            int face[64], n = 0;
            char *q = line + 2;
            while (n < 64) {
                char *end;
                long k = strtol(q, &end, 10);
                if (end == q)
                    break;
                face[n++] = (int)(k < 0 ? m->nv + k : k - 1);
                q = end;
                while (*q && *q != ' ' && *q != '\t' && *q != '\n')
                    q++;
            }
            for (int i = 1; i + 1 < n; i++) {
                if (m->nt == cap_t) {
                    cap_t *= 2;
                    m->ix = realloc(m->ix, sizeof(int) * 3 * cap_t);
                }
                int *t = m->ix + 3 * m->nt++;
                t[0] = face[0];
                t[1] = face[i];
                t[2] = face[i + 1];
            }
        }
    }
    fclose(f);
    return m->nv > 0 && m->nt > 0;
}

/* The reference level (testRoomLedge.obj at scale 0.5, triangle-mesh
 * collision, as the reference placed it) with a capsule of the reference
 * character's proportions (3.2 units tall, radius 0.5, step height 0.25).
 * Along z = 0 from the origin: flat floor at y = -0.1346, a small wedge at
 * x ~ 18 (its ramp faces -x), a second wedge whose 0.377 high vertical face
 * (x = 59.02) faces -x, and a platform 2.49 above the floor from x ~ 65.4
 * with a raised rim at its edge. */
static void test_reference_level(void **state)
{
    (void)state;
    UNIT_SHARED_OR_SKIP(path, "thesis/models/testRoomLedge.obj");
    obj_mesh om = {0};
    assert_true(obj_read(path, &om));
    ab_phys_world *w = world_new();
    ab_err err = {0};
    ab_phys_mesh m = {.vertices = om.v, .nvertices = om.nv, .indices = om.ix,
                      .ntriangles = om.nt, .scale = {0.5, 0.5, 0.5}, .id = 1};
    int mh = -1;
    assert_true(ab_phys_add_mesh(w, &m, &mh, &err));
    free(om.v);
    free(om.ix);
    assert_true(ab_phys_mesh_triangles(w, mh) > 6000);
    ab_phys_hit hit;
    assert_true(ab_phys_ray(w, ab_v3_make(0, 50, 0), ab_v3_make(0, -50, 0), 0, &hit, &err));
    assert_true(hit.found);
    assert_near(hit.point.y, -0.1346, 1e-3);
    assert_near(hit.normal.y, 1, 1e-4);
    double floor_y = hit.point.y;
    assert_true(ab_phys_ray(w, ab_v3_make(50, 0, 0), ab_v3_make(70, 0, 0), 0, &hit, &err));
    assert_near(hit.point.x, 59.02, 0.01);
    assert_near(hit.normal.x, -1, 1e-3);

    ab_phys_character_desc cd = {.radius = 0.5, .height = 3.2, .position = {0, floor_y, 0}};
    ab_phys_character *c = NULL;
    assert_true(ab_phys_character_add(w, &cd, &c, &err));
    ab_phys_shape body = {.type = AB_PHYS_SHAPE_CAPSULE, .radius = 0.5, .half_height = 1.1};
    ab_phys_character_state s;
    ab_phys_character_get(c, &s);
    assert_true(s.grounded);
    /* Walk +x at the reference walk speed: over the first wedge, then
     * stopped by the second one's face. */
    double top = floor_y;
    for (int i = 0; i < 720; i++) {
        assert_true(ab_phys_character_move(w, c, ab_v3_make(7.5, 0, 0), 0, &s, &err));
        if (s.position.y > top)
            top = s.position.y;
        if (i % 4 == 0) {
            double depth = -1;
            assert_true(ab_phys_penetration(w, &body, ab_v3_add(s.position, ab_v3_make(0, 1.6, 0)),
                                            ab_quat_identity(), 0, &depth, NULL, &err));
            assert_true(depth < 0.005);
        }
    }
    assert_true(top > floor_y + 0.3);
    assert_true(s.grounded);
    assert_true(s.blocked);
    assert_near(s.position.x, 59.02 - 0.5, 0.02);
    /* It rides the mesh margin (0.01) plus its skin (0.005) above the
     * triangles. */
    assert_near(s.position.y, floor_y + 0.015, 0.002);

    /* From the platform, walk -x over its rim and off: the first landing
     * (on the second wedge's slope) comes at sqrt(2 g drop). */
    assert_true(ab_phys_character_teleport(w, c, ab_v3_make(75, 2.3524, 0), &err));
    ab_phys_character_get(c, &s);
    assert_true(s.grounded);
    int landings = 0;
    double impact = 0, last_ground = 0, drop = 0;
    for (int i = 0; i < 240; i++) {
        ab_phys_character_state prev = s;
        assert_true(ab_phys_character_move(w, c, ab_v3_make(-7.5, 0, 0), 0, &s, &err));
        if (prev.grounded && !s.grounded)
            last_ground = prev.position.y;
        if (s.landed && ++landings == 1) {
            impact = s.impact_speed;
            drop = last_ground - s.position.y;
        }
        if (i % 4 == 0) {
            double depth = -1;
            assert_true(ab_phys_penetration(w, &body, ab_v3_add(s.position, ab_v3_make(0, 1.6, 0)),
                                            ab_quat_identity(), 0, &depth, NULL, &err));
            assert_true(depth < 0.005);
        }
    }
    assert_true(landings >= 1);
    assert_true(drop > 2.0);
    assert_near(impact, sqrt(2 * G * drop), 0.02 * sqrt(2 * G * drop));
    assert_true(s.grounded);
    assert_near(s.position.y, floor_y + 0.015, 0.002);
    assert_true(s.position.x < 50);
    ab_phys_world_destroy(w);
}

/* One small world in any unit: `per_metre` scene units to the metre (100:
 * centimetres), every length and speed scaled by it. What it reports, back
 * in metres, for the comparison below. */
typedef struct unit_run {
    ab_v3 climb; /* the character after walking onto a 0.15 m step */
    bool grounded;
    int ground_id;
    double gap;    /* a sphere's gap to the step's top */
    ab_v3 hit;     /* a ray down onto the step */
    double angle;  /* a skirt bone's swing after 2 s and a jerk of its hip */
    ab_v3 bone_at; /* the bone's joint point then */
} unit_run;

static unit_run run_in_unit(double per_metre)
{
    const double k = per_metre;
    ab_err err = {0};
    ab_phys_world *w = NULL;
    ab_phys_world_desc d = {.unit = 1.0 / k, .gravity = {0, -G * k, 0}};
    assert_true(ab_phys_world_create(&d, &w, &err));
    assert_near(ab_phys_world_unit(w), 1.0 / k, 0);
    add_plane_y(w, 0, 1);
    /* the bake's capsule for a 1.825 m character, a 0.15 m step from x = 1 */
    add_box(w, ab_v3_make(4 * k, 0.075 * k, 0), ab_v3_make(3 * k, 0.075 * k, 2 * k), 2);
    ab_phys_character_desc cd = {.radius = 0.219 * k, .height = 1.00375 * k,
                                 .step_height = 0.219 * k};
    ab_phys_character *c = NULL;
    assert_true(ab_phys_character_add(w, &cd, &c, &err));
    ab_phys_character_state s;
    for (int i = 0; i < 120; i++)
        if (!ab_phys_character_move(w, c, ab_v3_make(1.5 * k, 0, 0), 0, &s, &err))
            fail_msg("move failed: %s", err.msg);
    unit_run r;
    r.climb = ab_v3_scale(s.position, 1 / k);
    r.grounded = s.grounded;
    r.ground_id = s.ground_id;
    ab_phys_contact ct[2];
    int n = 0;
    assert_true(ab_phys_sphere_query(w, ab_v3_make(4 * k, 0.2 * k, 0), 0.1 * k, 0, ct, 2, &n,
                                     &err));
    assert_true(n >= 1);
    r.gap = ct[0].distance / k;
    ab_phys_hit hit;
    assert_true(ab_phys_ray(w, ab_v3_make(4 * k, k, 0), ab_v3_make(4 * k, -k, 0), 0, &hit, &err));
    assert_true(hit.found);
    r.hit = ab_v3_scale(hit.point, 1 / k);
    ab_phys_kinematic_desc hip = {.position = {0, 3 * k, 0}, .id = 100};
    int hh = -1;
    assert_true(ab_phys_add_kinematic(w, &hip, &hh, &err));
    ab_phys_dynamic_desc bd = {
        .parent = hh,
        .shape = {.type = AB_PHYS_SHAPE_CAPSULE, .radius = 0.15 * k, .half_height = 0.3 * k,
                  .offset = {0, 0.3 * k, 0}},
        .mass = 1,
        .position = {0.2 * k, 3 * k, 0},
        .rotation = skirt_rotation(30 * AB_DEG2RAD),
        .id = 101,
    };
    int bone = -1;
    assert_true(ab_phys_add_dynamic(w, &bd, &bone, &err));
    for (int i = 0; i < 126; i++) {
        if (i >= 120)
            assert_true(ab_phys_kinematic_move(w, hh, ab_v3_make(0.05 * k * (i - 119), 3 * k, 0),
                                               ab_quat_identity(), &err));
        assert_true(ab_phys_step(w, &err));
    }
    double ang[3];
    assert_true(ab_phys_body_angles(w, bone, ang, &err));
    r.angle = ang[0];
    assert_true(ab_phys_body_transform(w, bone, &r.bone_at, NULL, &err));
    r.bone_at = ab_v3_scale(r.bone_at, 1 / k);
    ab_phys_world_destroy(w);
    return r;
}

/* The world runs in metres whatever the caller's unit: the same world in
 * centimetres (and in kilometres) moves as in metres. In centimetres the
 * capsule stopped in front of the step it climbs in metres (Bullet's
 * 0.01 margin rounded the step's edge by 0.1 mm instead of 1 cm), and the
 * skirt's spring, against a moment of inertia 1e4 times larger, hardly
 * held the bone. */
static void test_units(void **state)
{
    (void)state;
    unit_run m = run_in_unit(1);
    assert_true(m.grounded);
    assert_int_equal(m.ground_id, 2);
    assert_near(m.climb.y, 0.15, 0.01);
    assert_true(m.climb.x > 2.5);
    const double per_metre[] = {100, 0.001, 1000};
    for (int i = 0; i < 3; i++) {
        unit_run u = run_in_unit(per_metre[i]);
        assert_true(u.grounded);
        assert_int_equal(u.ground_id, 2);
        assert_true(ab_v3_dist(u.climb, m.climb) < 1e-6);
        assert_near(u.gap, m.gap, 1e-6);
        assert_true(ab_v3_dist(u.hit, m.hit) < 1e-6);
        assert_near(u.angle, m.angle, 1e-5);
        assert_true(ab_v3_dist(u.bone_at, m.bone_at) < 1e-6);
    }
    /* Limits hold in metres and are told in the caller's units. */
    ab_err err = {0};
    ab_phys_world *w = NULL;
    ab_phys_world_desc d = {.unit = 0.01};
    assert_true(ab_phys_world_create(&d, &w, &err));
    ab_v3 g = ab_phys_world_gravity(w);
    assert_near(g.y, -980, 1e-9);
    int n = 0;
    assert_true(ab_phys_sphere_query(w, ab_v3_make(0, 1e7, 0), 0.5, 0, NULL, 0, &n, &err));
    assert_false(ab_phys_sphere_query(w, ab_v3_make(0, 0, 0), 0.005, 0, NULL, 0, &n, &err));
    assert_int_equal(err.code, AB_E_RANGE);
    assert_non_null(strstr(err.msg, "[0.01, 1e+08]"));
    ab_err_clear(&err);
    ab_phys_box big = {.half_extents = {1, 1, 1}, .position = {0, 2e8, 0}};
    assert_false(ab_phys_add_box(w, &big, NULL, &err));
    assert_int_equal(err.code, AB_E_RANGE);
    assert_non_null(strstr(err.msg, "beyond 1e+08"));
    ab_phys_world_destroy(w);
    d = (ab_phys_world_desc){.unit = -1};
    assert_false(ab_phys_world_create(&d, &w, &err));
    assert_int_equal(err.code, AB_E_RANGE);
}

static void test_bad_inputs(void **state)
{
    (void)state;
    ab_phys_world *w = world_new();
    ab_err err = {0};
    add_plane_y(w, 0, 1);
    int count = ab_phys_object_count(w);

    ab_phys_box box = {.half_extents = {1, 0, 1}};
    assert_false(ab_phys_add_box(w, &box, NULL, &err));
    assert_int_equal(err.code, AB_E_RANGE);
    ab_err_clear(&err);
    box = (ab_phys_box){.half_extents = {1, 1, 1}, .position = {0, NAN, 0}};
    assert_false(ab_phys_add_box(w, &box, NULL, &err));
    assert_int_equal(err.code, AB_E_NUMBER);
    ab_err_clear(&err);
    box = (ab_phys_box){.half_extents = {1, 1, 1}, .position = {0, 1e7, 0}};
    assert_false(ab_phys_add_box(w, &box, NULL, &err));
    assert_int_equal(err.code, AB_E_RANGE);
    ab_err_clear(&err);
    box = (ab_phys_box){.half_extents = {1, 1, 1},
                        .material = {.set = true, .friction = -1, .restitution = 0}};
    assert_false(ab_phys_add_box(w, &box, NULL, &err));
    assert_int_equal(err.code, AB_E_RANGE);
    ab_err_clear(&err);
    ab_phys_plane plane = {.normal = {0, 0, 0}};
    assert_false(ab_phys_add_plane(w, &plane, NULL, &err));
    assert_int_equal(err.code, AB_E_RANGE);
    ab_err_clear(&err);

    const double v[] = {0, 0, 0, 1, 0, 0, 0, 0, 1, 2, 0, 0};
    const int bad_ix[] = {0, 1, 4};
    ab_phys_mesh m = {.vertices = v, .nvertices = 4, .indices = bad_ix, .ntriangles = 1};
    assert_false(ab_phys_add_mesh(w, &m, NULL, &err));
    assert_int_equal(err.code, AB_E_RANGE);
    ab_err_clear(&err);
    const int flat_ix[] = {0, 1, 3, 1, 1, 2}; /* collinear, then a repeated vertex */
    m.indices = flat_ix;
    m.ntriangles = 2;
    assert_false(ab_phys_add_mesh(w, &m, NULL, &err));
    assert_int_equal(err.code, AB_E_RANGE);
    ab_err_clear(&err);
    const int mixed_ix[] = {0, 1, 3, 0, 1, 2};
    m.indices = mixed_ix;
    int mh = -1;
    assert_true(ab_phys_add_mesh(w, &m, &mh, &err));
    assert_int_equal(ab_phys_mesh_triangles(w, mh), 1);
    count++;
    m.scale = (ab_v3){1, 0, 1};
    assert_false(ab_phys_add_mesh(w, &m, NULL, &err));
    assert_int_equal(err.code, AB_E_RANGE);
    ab_err_clear(&err);

    /* Bodies. */
    ab_phys_dynamic_desc d = {.parent = 0, /* the plane: static */
                              .shape = {.type = AB_PHYS_SHAPE_SPHERE, .radius = 0.1},
                              .mass = 1};
    assert_false(ab_phys_add_dynamic(w, &d, NULL, &err));
    assert_int_equal(err.code, AB_E_MISMATCH);
    ab_err_clear(&err);
    d.parent = 99;
    assert_false(ab_phys_add_dynamic(w, &d, NULL, &err));
    assert_int_equal(err.code, AB_E_UNKNOWN);
    ab_err_clear(&err);
    ab_phys_kinematic_desc kd = {.position = {0, 1, 0}};
    int hip = -1;
    assert_true(ab_phys_add_kinematic(w, &kd, &hip, &err));
    count++;
    d.parent = hip;
    d.mass = 0;
    assert_false(ab_phys_add_dynamic(w, &d, NULL, &err));
    assert_int_equal(err.code, AB_E_RANGE);
    ab_err_clear(&err);
    d.mass = 1;
    d.shape.type = AB_PHYS_SHAPE_NONE;
    assert_false(ab_phys_add_dynamic(w, &d, NULL, &err));
    assert_int_equal(err.code, AB_E_RANGE);
    ab_err_clear(&err);
    d.shape.type = AB_PHYS_SHAPE_SPHERE;
    d.joint = ab_phys_joint_default();
    d.joint.lower[0] = 0.5; /* above the upper 0.35 */
    assert_false(ab_phys_add_dynamic(w, &d, NULL, &err));
    assert_int_equal(err.code, AB_E_RANGE);
    ab_err_clear(&err);
    d.joint = ab_phys_joint_default();
    d.joint.upper[1] = 2.0; /* Y beyond pi/2 */
    assert_false(ab_phys_add_dynamic(w, &d, NULL, &err));
    assert_int_equal(err.code, AB_E_RANGE);
    ab_err_clear(&err);
    d.joint = ab_phys_joint_default();
    d.joint.stiffness[0] = NAN;
    assert_false(ab_phys_add_dynamic(w, &d, NULL, &err));
    assert_int_equal(err.code, AB_E_NUMBER);
    ab_err_clear(&err);
    d.joint.set = false;
    int dyn = -1;
    assert_true(ab_phys_add_dynamic(w, &d, &dyn, &err));
    count++;
    assert_false(ab_phys_kinematic_move(w, dyn, ab_v3_make(0, 0, 0), ab_quat_identity(), &err));
    assert_int_equal(err.code, AB_E_MISMATCH);
    ab_err_clear(&err);
    assert_false(ab_phys_kinematic_move(w, hip, ab_v3_make(0, 0, 0), (ab_quat){NAN, 0, 0, 1}, &err));
    assert_int_equal(err.code, AB_E_NUMBER);
    ab_err_clear(&err);
    double ang[3];
    assert_false(ab_phys_body_angles(w, hip, ang, &err));
    assert_int_equal(err.code, AB_E_MISMATCH);
    ab_err_clear(&err);
    assert_false(ab_phys_body_transform(w, -1, NULL, NULL, &err));
    assert_int_equal(err.code, AB_E_UNKNOWN);
    ab_err_clear(&err);
    ab_phys_kind kind;
    int id;
    assert_true(ab_phys_object_info(w, dyn, &kind, &id, &err));
    assert_int_equal(kind, AB_PHYS_DYNAMIC);
    assert_false(ab_phys_object_info(w, 1000, &kind, &id, &err));
    assert_int_equal(err.code, AB_E_UNKNOWN);
    ab_err_clear(&err);

    /* Characters. */
    ab_phys_character *c = NULL;
    ab_phys_character_desc cd = {.radius = 0.3, .height = 0.5};
    assert_false(ab_phys_character_add(w, &cd, &c, &err));
    assert_int_equal(err.code, AB_E_RANGE);
    assert_null(c);
    ab_err_clear(&err);
    cd = (ab_phys_character_desc){.radius = 0, .height = 1.8};
    assert_false(ab_phys_character_add(w, &cd, &c, &err));
    assert_int_equal(err.code, AB_E_RANGE);
    ab_err_clear(&err);
    cd = (ab_phys_character_desc){.radius = 0.3, .height = 1.8, .max_slope = 2};
    assert_false(ab_phys_character_add(w, &cd, &c, &err));
    assert_int_equal(err.code, AB_E_RANGE);
    ab_err_clear(&err);
    c = char_new(w, ab_v3_make(0, 0, 0));
    ab_phys_character_state s0, s1;
    ab_phys_character_get(c, &s0);
    assert_false(ab_phys_character_move(w, c, ab_v3_make(INFINITY, 0, 0), 0, NULL, &err));
    assert_int_equal(err.code, AB_E_NUMBER);
    ab_err_clear(&err);
    assert_false(ab_phys_character_move(w, c, ab_v3_make(0, 0, 0), -1, NULL, &err));
    assert_int_equal(err.code, AB_E_RANGE);
    ab_err_clear(&err);
    ab_phys_character_get(c, &s1);
    assert_memory_equal(&s0, &s1, sizeof s0);

    /* Nothing was added by the failures. */
    assert_int_equal(ab_phys_object_count(w), count);
    ab_phys_world_destroy(w);
    ab_phys_world_destroy(NULL);
}

int main(void)
{
    const char *dump = getenv("AB_PHYS_DUMP_STEPS");
    if (dump) {
        int steps = atoi(dump), n = 0, cap = steps * 120;
        double *out = calloc((size_t)cap, sizeof *out);
        if (!out || steps <= 0)
            return 1;
        run_scene(steps, out, cap, &n);
        if (n > cap || fwrite(out, sizeof *out, (size_t)n, stdout) != (size_t)n)
            return 1;
        free(out);
        return 0;
    }
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_world_settings),
        cmocka_unit_test(test_walk_on_plane),
        cmocka_unit_test(test_fall_and_land),
        cmocka_unit_test(test_wall_slide),
        cmocka_unit_test(test_step_up),
        cmocka_unit_test(test_step_up_past_the_round_bottom),
        cmocka_unit_test(test_slope),
        cmocka_unit_test(test_jump),
        cmocka_unit_test(test_z_up),
        cmocka_unit_test(test_ray),
        cmocka_unit_test(test_sphere_query),
        cmocka_unit_test(test_penetration),
        cmocka_unit_test(test_skirt_spring),
        cmocka_unit_test(test_skirt_filtering),
        cmocka_unit_test(test_skirt_limits_hold),
        cmocka_unit_test(test_determinism),
        cmocka_unit_test(test_determinism_across_processes),
        cmocka_unit_test(test_long_run_finite),
        cmocka_unit_test(test_reference_level),
        cmocka_unit_test(test_bad_inputs),
        cmocka_unit_test(test_units),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
