/* Physics benchmark: steps per second of what the bake asks of Bullet per
 * tick, and where the time goes.
 *
 * Scene: the reference level (testRoomLedge.obj through the Assimp adapter,
 * scale 0.5, one triangle mesh) plus a floor plane far below and four boxes;
 * without the shared data a procedural terrain mesh (128 x 128 quads with
 * bumps) stands in. Per tick: the character capsule (radius 0.5, height
 * 3.2, the reference's proportions) walks a circle of radius 20 at the
 * reference walk speed 7.5 units/s; a hip anchor and two kinematic leg
 * capsules follow it; eight skirt capsules (r 0.15, half height 0.3, mass 1,
 * the reference 6-DoF springs) hang from the hip; one world step; one ray up
 * 3.0 from the head (ducking) and one sphere query of radius 1.75 around the
 * upper body (touching).
 *
 *   bench_physics [--steps N]     Default: 20000 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "core/arena.h"
#include "core/model.h"
#include "core/physics.h"

static double now_sec(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static void die(const char *what, const ab_err *err)
{
    fprintf(stderr, "bench_physics: %s: %s\n", what, err->msg);
    exit(1);
}

/* The reference level, or false when it cannot be loaded. */
static bool add_level(ab_phys_world *w, int *ntris, ab_err *err)
{
    const char *root = getenv("AB_SHARED");
    char path[1024];
    snprintf(path, sizeof path, "%s/testdata/thesis/models/testRoomLedge.obj",
             root ? root : "../shared");
    ab_arena a;
    ab_arena_init(&a);
    ab_model m;
    ab_model_opts o = {.flags = AB_MODEL_FLATTEN | AB_MODEL_NO_CLIPS};
    ab_err lerr = {0};
    if (!ab_model_load(path, &o, &a, &m, &lerr)) {
        ab_arena_free(&a);
        return false;
    }
    long nv = m.world.nverts, nt = m.world.ntris;
    double *v = malloc(sizeof *v * 3 * (size_t)nv);
    int *ix = malloc(sizeof *ix * 3 * (size_t)nt);
    if (!v || !ix) {
        fprintf(stderr, "bench_physics: out of memory\n");
        exit(1);
    }
    for (long i = 0; i < 3 * nv; i++)
        v[i] = m.world.pos[i];
    for (long i = 0; i < 3 * nt; i++)
        ix[i] = (int)m.world.idx[i];
    ab_phys_mesh pm = {.vertices = v, .nvertices = (int)nv, .indices = ix, .ntriangles = (int)nt,
                       .scale = {0.5, 0.5, 0.5}, .id = 1};
    int h = -1;
    bool ok = ab_phys_add_mesh(w, &pm, &h, err);
    free(v);
    free(ix);
    ab_arena_free(&a);
    if (!ok)
        die("adding the level", err);
    *ntris = ab_phys_mesh_triangles(w, h);
    printf("scene: %s (%d triangles, scale 0.5)\n", path, *ntris);
    return true;
}

/* A 128 x 128 quad terrain over [-40, 80] x [-60, 60] with gentle bumps. */
static void add_terrain(ab_phys_world *w, int *ntris, ab_err *err)
{
    enum { N = 128 };
    double *v = malloc(sizeof *v * 3 * (N + 1) * (N + 1));
    int *ix = malloc(sizeof *ix * 6 * N * N);
    if (!v || !ix) {
        fprintf(stderr, "bench_physics: out of memory\n");
        exit(1);
    }
    for (int i = 0; i <= N; i++)
        for (int j = 0; j <= N; j++) {
            double x = -40 + 120.0 * i / N, z = -60 + 120.0 * j / N;
            double *p = v + 3 * (i * (N + 1) + j);
            p[0] = x;
            p[1] = 0.15 * sin(0.7 * x) * cos(0.5 * z);
            p[2] = z;
        }
    int t = 0;
    for (int i = 0; i < N; i++)
        for (int j = 0; j < N; j++) {
            int a = i * (N + 1) + j, b = a + 1, c = a + N + 1, d = c + 1;
            int q[6] = {a, b, d, a, d, c};
            memcpy(ix + 6 * t++, q, sizeof q);
        }
    ab_phys_mesh pm = {.vertices = v, .nvertices = (N + 1) * (N + 1), .indices = ix,
                       .ntriangles = 2 * N * N, .id = 1};
    int h = -1;
    if (!ab_phys_add_mesh(w, &pm, &h, err))
        die("adding the terrain", err);
    free(v);
    free(ix);
    *ntris = ab_phys_mesh_triangles(w, h);
    printf("scene: procedural terrain (%d triangles; shared level not found)\n", *ntris);
}

/* Joint frame of a skirt bone hanging out and down at `tilt` from vertical,
 * turned by `yaw` about up: X is the outward swing axis. */
static ab_quat skirt_frame(double yaw, double tilt)
{
    ab_v3 x = {0, 0, 1}, y = {sin(tilt), -cos(tilt), 0};
    ab_v3 z = ab_v3_cross(x, y);
    const double m[3][3] = {{x.x, y.x, z.x}, {x.y, y.y, z.y}, {x.z, y.z, z.z}};
    return ab_quat_mul(ab_quat_axis_angle(ab_v3_make(0, 1, 0), yaw), ab_quat_from_mat3(m));
}

int main(int argc, char **argv)
{
    long steps = 20000;
    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--steps") == 0 && i + 1 < argc)
            steps = strtol(argv[++i], NULL, 10);
        else {
            fprintf(stderr, "usage: bench_physics [--steps N]\n");
            return 2;
        }
    }
    if (steps < 1)
        steps = 1;
    ab_err err = {0};
    ab_phys_world *w = NULL;
    if (!ab_phys_world_create(NULL, &w, &err))
        die("creating the world", &err);
    int ntris = 0;
    if (!add_level(w, &ntris, &err))
        add_terrain(w, &ntris, &err);
    ab_phys_plane floor = {.normal = {0, 1, 0}, .constant = -5, .id = 2};
    if (!ab_phys_add_plane(w, &floor, NULL, &err))
        die("adding the plane", &err);
    for (int k = 0; k < 4; k++) {
        double a = k * AB_PI / 2 + 0.4;
        ab_phys_box b = {.half_extents = {0.6, 1.0 + 0.5 * k, 0.6},
                         .position = {30 + 24 * cos(a), 0.9 + 0.5 * k, 24 * sin(a)},
                         .id = 10 + k};
        if (!ab_phys_add_box(w, &b, NULL, &err))
            die("adding a box", &err);
    }

    /* Find the ground under the start. */
    ab_phys_hit hit;
    if (!ab_phys_ray(w, ab_v3_make(50, 30, 0), ab_v3_make(50, -30, 0), 0, &hit, &err))
        die("ray", &err);
    ab_v3 start = {50, hit.found ? hit.point.y : 0, 0};
    ab_phys_character_desc cd = {.radius = 0.5, .height = 3.2, .position = start};
    ab_phys_character *ch = NULL;
    if (!ab_phys_character_add(w, &cd, &ch, &err))
        die("adding the character", &err);

    ab_v3 hip_at = ab_v3_add(start, ab_v3_make(0, 1.6, 0));
    ab_phys_kinematic_desc hd = {.position = hip_at, .id = 100};
    int hip = -1;
    if (!ab_phys_add_kinematic(w, &hd, &hip, &err))
        die("adding the hip", &err);
    int legs[2];
    for (int k = 0; k < 2; k++) {
        ab_phys_kinematic_desc ld = {
            .shape = {.type = AB_PHYS_SHAPE_CAPSULE, .radius = 0.12, .half_height = 0.45,
                      .offset = {0, -0.6, 0}},
            .position = ab_v3_add(hip_at, ab_v3_make(0, 0, k ? 0.2 : -0.2)),
            .id = 200 + k};
        if (!ab_phys_add_kinematic(w, &ld, &legs[k], &err))
            die("adding a leg", &err);
    }
    int skirt[8];
    for (int k = 0; k < 8; k++) {
        double yaw = k * AB_PI / 4;
        ab_v3 at = ab_v3_add(hip_at, ab_v3_make(0.35 * cos(yaw), 0, -0.35 * sin(yaw)));
        ab_phys_dynamic_desc d = {
            .parent = hip,
            .shape = {.type = AB_PHYS_SHAPE_CAPSULE, .radius = 0.15, .half_height = 0.3,
                      .offset = {0, 0.3, 0}},
            .mass = 1,
            .position = at,
            .rotation = skirt_frame(yaw, 0.35),
            .id = 101 + k};
        if (!ab_phys_add_dynamic(w, &d, &skirt[k], &err))
            die("adding a skirt bone", &err);
    }

    const double dt = ab_phys_world_step_length(w), speed = 7.5, radius = 20;
    double t_char = 0, t_kin = 0, t_step = 0, t_ray = 0, t_sphere = 0;
    long contacts = 0, ray_hits = 0, landings = 0, airborne = 0;
    ab_phys_character_state s;
    ab_phys_character_get(ch, &s);
    double t0 = now_sec();
    for (long i = 0; i < steps; i++) {
        double t = i * dt;
        double ang = speed / radius * t;
        ab_v3 vel = {-speed * sin(ang), 0, speed * cos(ang)};
        double a = now_sec();
        if (!ab_phys_character_move(w, ch, vel, 0, &s, &err))
            die("character", &err);
        double b = now_sec();
        landings += s.landed;
        airborne += !s.grounded;
        ab_quat face = ab_quat_axis_angle(ab_v3_make(0, 1, 0), -ang);
        ab_v3 hp = ab_v3_add(s.position, ab_v3_make(0, 1.6, 0));
        if (!ab_phys_kinematic_move(w, hip, hp, face, &err))
            die("hip", &err);
        for (int k = 0; k < 2; k++) {
            double swing = 0.5 * sin(2 * AB_PI * t / 0.8 + k * AB_PI);
            ab_quat lr = ab_quat_mul(face, ab_quat_axis_angle(ab_v3_make(0, 0, 1), swing));
            ab_v3 lp = ab_v3_add(hp, ab_quat_rotate(face, ab_v3_make(0, 0, k ? 0.2 : -0.2)));
            if (!ab_phys_kinematic_move(w, legs[k], lp, lr, &err))
                die("leg", &err);
        }
        double c = now_sec();
        if (!ab_phys_step(w, &err))
            die("step", &err);
        double d = now_sec();
        ab_v3 head = ab_v3_add(s.position, ab_v3_make(0, 2.9, 0));
        if (!ab_phys_ray(w, head, ab_v3_add(head, ab_v3_make(0, 3.0, 0)), 0, &hit, &err))
            die("ray", &err);
        ray_hits += hit.found;
        double e = now_sec();
        ab_phys_contact cs[32];
        int n = 0;
        if (!ab_phys_sphere_query(w, ab_v3_add(s.position, ab_v3_make(0, 2, 0)), 1.75, 0, cs, 32,
                                  &n, &err))
            die("sphere", &err);
        contacts += n;
        double f = now_sec();
        t_char += b - a;
        t_kin += c - b;
        t_step += d - c;
        t_ray += e - d;
        t_sphere += f - e;
    }
    double total = now_sec() - t0;
    double us = 1e6 / (double)steps;
    printf("physics: %ld ticks in %.3f s: %.0f ticks/s (%.1f us/tick, %.0fx real time at %.0f Hz)\n",
           steps, total, steps / total, total * us, steps * dt / total, 1 / dt);
    printf("  character move  %7.2f us/tick\n", t_char * us);
    printf("  kinematic moves %7.2f us/tick (hip + 2 legs)\n", t_kin * us);
    printf("  world step      %7.2f us/tick (8 skirt bodies on 6-DoF springs)\n", t_step * us);
    printf("  ray (3.0 up)    %7.2f us/tick (%.0f%% hit)\n", t_ray * us, 100.0 * ray_hits / steps);
    printf("  sphere (1.75)   %7.2f us/tick (%.1f contacts per query)\n", t_sphere * us,
           (double)contacts / steps);
    printf("  character: %ld landings, %.1f%% of ticks airborne; final position %.2f %.2f %.2f\n",
           landings, 100.0 * airborne / steps, s.position.x, s.position.y, s.position.z);
    ab_phys_world_destroy(w);
    return 0;
}
