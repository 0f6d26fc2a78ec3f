/* Scene reader: any bytes give clean, located errors or a scene whose
 * numbers are finite and within the documented ranges. Mesh paths resolve
 * under a folder that does not exist, so meshes fail to load (IO). */
#include <math.h>

#include "config/scenefile.h"
#include "tests/fuzz/fuzz_xml.h"

static int fuzz_scene_finite3(ab_v3 v)
{
    return isfinite(v.x) && isfinite(v.y) && isfinite(v.z);
}

static void fuzz_scene_check(const ab_scene *s, int max_line)
{
    FUZZ_CHECK(s->unit > 0 && isfinite(s->unit));
    FUZZ_CHECK(s->up == 1 || s->up == 2);
    FUZZ_CHECK(s->character_up == 1 || s->character_up == 2);
    FUZZ_CHECK(fuzz_scene_finite3(s->gravity));
    FUZZ_CHECK(s->step_rate >= 1 && s->step_rate <= 10000);
    FUZZ_CHECK(s->character_scale > 0 && isfinite(s->character_scale));
    FUZZ_CHECK(fuzz_scene_finite3(s->start) && isfinite(s->start_heading));
    fuzz_str(s->character);
    fuzz_str(s->model);
    fuzz_str(s->path);
    FUZZ_CHECK(s->nobjects >= 0 && s->nsteps >= 0);
    for (int i = 0; i < s->nobjects; i++) {
        const ab_scene_object *o = &s->objects[i];
        FUZZ_CHECK(fuzz_str(o->name) > 0);
        FUZZ_CHECK(o->line >= 1 && o->line <= max_line);
        FUZZ_CHECK(fuzz_scene_finite3(o->position));
        double q = ab_quat_dot(o->rotation, o->rotation);
        FUZZ_CHECK(fabs(q - 1) < 1e-9);
        FUZZ_CHECK(isfinite(o->friction) && isfinite(o->restitution));
        if (o->kind == AB_SHAPE_PLANE)
            FUZZ_CHECK(fabs(ab_v3_len(o->normal) - 1) < 1e-9);
        else if (o->kind == AB_SHAPE_BOX)
            FUZZ_CHECK(o->half_extents.x > 0 && o->half_extents.y > 0 && o->half_extents.z > 0 &&
                       fuzz_scene_finite3(o->half_extents));
        else {
            /* Relative paths resolve under a folder that does not exist;
             * only an absolute path naming a real model can load. */
            FUZZ_CHECK(o->mesh_path && o->mesh_path[0] == '/' &&
                       strncmp(o->mesh_path, "/nonexistent/", 13) != 0);
            FUZZ_CHECK(o->nvertices > 0 && o->ntriangles > 0);
            for (long k = 0; k < 3L * o->nvertices; k++)
                FUZZ_CHECK(isfinite(o->vertices[k]));
            for (long k = 0; k < 3L * o->ntriangles; k++)
                FUZZ_CHECK(o->indices[k] >= 0 && o->indices[k] < o->nvertices);
        }
    }
    for (int i = 0; i < s->nsteps; i++) {
        const ab_script_step *st = &s->steps[i];
        FUZZ_CHECK(st->line >= 1 && st->line <= max_line);
        FUZZ_CHECK(fuzz_scene_finite3(st->target));
        FUZZ_CHECK(isfinite(st->speed) && st->speed >= 0);
        FUZZ_CHECK(isfinite(st->heading));
        FUZZ_CHECK(isfinite(st->seconds) && st->seconds >= 0);
        if (st->kind == AB_STEP_PLAY)
            FUZZ_CHECK(fuzz_str(st->action) > 0);
    }
    const double *f = &s->features.walk_speed;
    const double *end = &s->features.ik_tolerance;
    for (; f <= end; f++)
        if ((const void *)f != (const void *)&s->features.ik_iterations)
            FUZZ_CHECK(isfinite(*f));
}

FUZZ_TARGET(scene)
{
    ab_arena a;
    ab_arena_init(&a);
    ab_err err;
    ab_diag d;
    fuzz_xml_ctx c;
    fuzz_xml_init(&c, data, size, &err, &d);
    ab_scene s;
    bool ok =
        ab_scene_read((const char *)data, size, "scene.xml", "/nonexistent/fuzz-scene", &a, &s, &d);
    fuzz_xml_done(&c, &d, ok);
    if (ok)
        fuzz_scene_check(&s, c.max_line);
    ab_arena_free(&a);
    return 0;
}
