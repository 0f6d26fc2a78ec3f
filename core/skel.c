#include "core/skel.h"

#include <string.h>

bool ab_skel_below(const ab_skel *s, int j, int a)
{
    while (j > a)
        j = s->joints[j].parent;
    return j == a && a >= 0;
}

int ab_skel_find(const ab_skel *s, const char *name)
{
    for (int i = 0; i < s->count; i++)
        if (strcmp(s->joints[i].name, name) == 0)
            return i;
    return -1;
}

bool ab_joint_has_rot(const ab_joint *j)
{
    for (int c = 0; c < j->nchan; c++)
        if (j->chan[c] >= AB_CH_XROT)
            return true;
    return false;
}

bool ab_joint_has_pos(const ab_joint *j)
{
    for (int c = 0; c < j->nchan; c++)
        if (j->chan[c] <= AB_CH_ZPOS)
            return true;
    return false;
}

ab_order ab_joint_order(const ab_joint *j, ab_order fallback)
{
    int axes[3], n = 0;
    bool seen[3] = {false, false, false};
    for (int c = 0; c < j->nchan && n < 3; c++) {
        if (j->chan[c] >= AB_CH_XROT) {
            int a = j->chan[c] - AB_CH_XROT;
            if (!seen[a]) {
                seen[a] = true;
                axes[n++] = a;
            }
        }
    }
    if (n == 0)
        return fallback;
    for (int a = 0; a < 3 && n < 3; a++)
        if (!seen[a])
            axes[n++] = a;
    return (ab_order)ab_order_from_axes(axes[0], axes[1], axes[2]);
}

int ab_skel_joint_count(const ab_skel *s)
{
    int n = 0;
    for (int i = 0; i < s->count; i++)
        n += !s->joints[i].end_site;
    return n;
}

void ab_skel_index_channels(ab_skel *s)
{
    int n = 0;
    for (int i = 0; i < s->count; i++) {
        s->joints[i].first_chan = n;
        n += s->joints[i].nchan;
    }
    s->nchannels = n;
}

bool ab_skel_copy(ab_arena *a, const ab_skel *src, ab_skel *dst, ab_err *err)
{
    ab_joint *j = ab_arena_array(a, (size_t)(src->count ? src->count : 1), sizeof *j);
    if (!j)
        return ab_err_set(err, AB_E_NOMEM, NULL, 0, 0, "out of memory copying a skeleton");
    for (int i = 0; i < src->count; i++) {
        j[i] = src->joints[i];
        j[i].name = ab_arena_strdup(a, src->joints[i].name);
        if (!j[i].name)
            return ab_err_set(err, AB_E_NOMEM, NULL, 0, 0, "out of memory copying a skeleton");
    }
    *dst = *src;
    dst->joints = j;
    return true;
}

bool ab_skel_validate(const ab_skel *s, ab_err *err)
{
    if (s->count <= 0)
        return ab_err_set(err, AB_E_RANGE, NULL, 0, 0, "skeleton has no joints");
    if (ab_skel_joint_count(s) > AB_SKEL_MAX_JOINTS)
        return ab_err_set(err, AB_E_LIMIT, NULL, 0, 0, "skeleton has %d joints (at most %d)",
                          ab_skel_joint_count(s), AB_SKEL_MAX_JOINTS);
    for (int i = 0; i < s->count; i++) {
        const ab_joint *j = &s->joints[i];
        if (j->parent >= i || j->parent < -1)
            return ab_err_set(err, AB_E_RANGE, NULL, 0, 0,
                              "joint '%s' comes before its parent", j->name);
        if (j->nchan > 6)
            return ab_err_set(err, AB_E_RANGE, NULL, 0, 0, "joint '%s' has %d channels",
                              j->name, j->nchan);
        if (!ab_v3_finite(j->offset))
            return ab_err_set(err, AB_E_NUMBER, NULL, 0, 0, "joint '%s' has a non-finite offset",
                              j->name);
        for (int k = 0; k < i; k++)
            if (strcmp(s->joints[k].name, j->name) == 0)
                return ab_err_set(err, AB_E_DUPLICATE, NULL, 0, 0, "duplicate joint name '%s'",
                                  j->name);
    }
    return true;
}

void ab_pose_rest(const ab_skel *s, ab_xform *local)
{
    for (int i = 0; i < s->count; i++) {
        const ab_joint *j = &s->joints[i];
        local[i].t = j->offset;
        local[i].r = j->rest_rot;
        local[i].s = j->rest_scale;
    }
}

void ab_pose_to_model(const ab_skel *s, const ab_xform *local, const ab_xform *root,
                      ab_xform *model)
{
    for (int i = 0; i < s->count; i++) {
        int p = s->joints[i].parent;
        if (p >= 0)
            model[i] = ab_xform_mul(model[p], local[i]);
        else
            model[i] = root ? ab_xform_mul(*root, local[i]) : local[i];
    }
}

void ab_pose_from_model(const ab_skel *s, const ab_xform *model, ab_xform *local)
{
    for (int i = 0; i < s->count; i++) {
        int p = s->joints[i].parent;
        if (p < 0) {
            local[i].t = model[i].t;
            local[i].r = model[i].r;
            continue;
        }
        ab_quat inv = ab_quat_conj(model[p].r);
        ab_v3 d = ab_quat_rotate(inv, ab_v3_sub(model[i].t, model[p].t));
        ab_v3 ps = model[p].s;
        local[i].t = ab_v3_make(ps.x != 0 ? d.x / ps.x : 0, ps.y != 0 ? d.y / ps.y : 0,
                                ps.z != 0 ? d.z / ps.z : 0);
        local[i].r = ab_quat_norm(ab_quat_mul(inv, model[i].r));
    }
}

static double *axis_ref(ab_v3 *v, int axis) { return axis == 0 ? &v->x : axis == 1 ? &v->y : &v->z; }

void ab_pose_from_channels(const ab_skel *s, const double *values, ab_xform *local)
{
    static const ab_v3 axes[3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
    for (int i = 0; i < s->count; i++) {
        const ab_joint *j = &s->joints[i];
        const double *v = values + j->first_chan;
        ab_xform x = {j->offset, j->rest_rot, j->rest_scale};
        for (int c = 0; c < j->nchan; c++) {
            int ch = j->chan[c];
            if (ch <= AB_CH_ZPOS)
                *axis_ref(&x.t, ch) = v[c];
            else
                x.r = ab_quat_mul(x.r, ab_quat_axis_angle(axes[ch - AB_CH_XROT], v[c] * AB_DEG2RAD));
        }
        local[i] = x;
    }
}

void ab_pose_to_channels(const ab_skel *s, const ab_xform *local, const double *hint,
                         double *values)
{
    for (int i = 0; i < s->count; i++) {
        const ab_joint *j = &s->joints[i];
        if (j->nchan == 0)
            continue;
        double *v = values + j->first_chan;
        ab_order o = ab_joint_order(j, AB_ORDER_ZYX);
        /* The rest rotation sits under the channels: remove it first. */
        ab_quat q = ab_quat_mul(ab_quat_conj(j->rest_rot), local[i].r);
        double h[3], deg[3];
        int n = 0;
        if (hint) {
            for (int c = 0; c < j->nchan && n < 3; c++)
                if (j->chan[c] >= AB_CH_XROT)
                    h[n++] = hint[j->first_chan + c];
            while (n < 3)
                h[n++] = 0.0;
        }
        ab_quat_to_euler(o, q, hint ? h : NULL, deg);
        ab_v3 t = local[i].t;
        n = 0;
        for (int c = 0; c < j->nchan; c++) {
            int ch = j->chan[c];
            if (ch <= AB_CH_ZPOS)
                v[c] = *axis_ref(&t, ch);
            else
                v[c] = n < 3 ? deg[n++] : 0.0;
        }
    }
}
