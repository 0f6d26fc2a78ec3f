#include "core/modeltips.h"

#include <string.h>

bool ab_model_leaf_tips(const ab_model *m, ab_arena *scratch, ab_v3 *tip, ab_err *err)
{
    const ab_skel *s = &m->skel;
    int n = s->count;
    for (int j = 0; j < n; j++)
        tip[j] = ab_v3_make(0, 0, 0);
    if (n == 0)
        return true;
    ab_arena_mark mark = ab_arena_save(scratch);
    ab_xform *local = ab_arena_array(scratch, (size_t)n, sizeof *local);
    ab_xform *model = ab_arena_array(scratch, (size_t)n, sizeof *model);
    ab_model_m4 *mats = ab_arena_array(scratch, (size_t)n, sizeof *mats);
    ab_v3 *sum = ab_arena_array(scratch, (size_t)n, sizeof *sum);
    long *count = ab_arena_array(scratch, (size_t)n, sizeof *count);
    unsigned char *leaf = ab_arena_array(scratch, (size_t)n, 1);
    if (!local || !model || !mats || !sum || !count || !leaf) {
        ab_arena_restore(scratch, mark);
        return ab_err_set(err, AB_E_NOMEM, m->path, 0, 0, "out of memory measuring bones");
    }
    memset(leaf, 1, (size_t)n);
    for (int j = 0; j < n; j++)
        if (s->joints[j].parent >= 0)
            leaf[s->joints[j].parent] = 0;
    ab_pose_rest(s, local);
    ab_pose_to_model(s, local, NULL, model);

    /* Two passes over the skinned rest mesh: mean direction, then reach. */
    for (int pass = 0; pass < 2; pass++) {
        for (int i = 0; i < m->nmeshes; i++) {
            const ab_model_mesh *mesh = &m->meshes[i];
            if (mesh->binding != AB_MODEL_SKINNED)
                continue;
            float *pos = ab_arena_array(scratch, (size_t)mesh->nverts * 3, sizeof(float));
            if (!pos) {
                ab_arena_restore(scratch, mark);
                return ab_err_set(err, AB_E_NOMEM, m->path, 0, 0, "out of memory measuring bones");
            }
            ab_model_mesh_skin(m, mesh, model, mats, pos);
            for (long v = 0; v < mesh->nverts; v++) {
                int j = mesh->joints[4 * v];
                if (j >= n || !leaf[j] || mesh->weights[4 * v] < 0.5f)
                    continue;
                ab_v3 d = ab_v3_sub(ab_v3_make(pos[3 * v], pos[3 * v + 1], pos[3 * v + 2]),
                                    model[j].t);
                if (pass == 0) {
                    sum[j] = ab_v3_add(sum[j], d);
                    count[j]++;
                } else {
                    ab_v3 dir = ab_v3_norm_or(sum[j], ab_v3_make(0, 0, 0));
                    double along = ab_v3_dot(d, dir);
                    if (along > ab_v3_len(tip[j]))
                        tip[j] = ab_v3_scale(dir, along);
                }
            }
        }
    }
    ab_arena_restore(scratch, mark);
    return true;
}
