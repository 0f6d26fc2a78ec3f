#include "core/skirt.h"

#include <string.h>

/* A capsule lying along the bone from a joint to `tip` (model positions),
 * in the joint's body frame. */
static ab_phys_shape bone_capsule(ab_xform joint, ab_v3 tip, double radius)
{
    ab_v3 b = ab_quat_rotate(ab_quat_conj(joint.r), ab_v3_sub(tip, joint.t));
    double len = ab_v3_len(b);
    ab_phys_shape sh;
    memset(&sh, 0, sizeof sh);
    sh.type = AB_PHYS_SHAPE_CAPSULE;
    sh.radius = radius;
    sh.half_height = fmax(0.0, 0.5 * len - radius);
    sh.offset = ab_v3_scale(b, 0.5);
    sh.rotation = ab_quat_from_to(ab_v3_make(0, 1, 0), ab_v3_norm_or(b, ab_v3_make(0, 1, 0)));
    return sh;
}

/* A dynamic bone's capsule in its joint frame (Z up the bone, from the tip
 * at -len to the joint at 0), the capsule's axis along Z from `near` to
 * `far` below the joint (near < far). */
static ab_phys_shape strip_capsule(double near, double far, double radius)
{
    ab_phys_shape sh;
    memset(&sh, 0, sizeof sh);
    sh.type = AB_PHYS_SHAPE_CAPSULE;
    sh.radius = radius;
    sh.half_height = fmax(0.0, 0.5 * (far - near) - radius);
    sh.offset = ab_v3_make(0, 0, -0.5 * (near + far));
    sh.rotation = ab_quat_axis_angle(ab_v3_make(1, 0, 0), AB_PI / 2);
    return sh;
}

/* The body of a dynamic bone of length `len`, at rest at `at` (its joint
 * frame): it ends at the bone's tip; a bone longer than the body leaves the
 * part next to its joint (where it cannot swing away from a leg) without
 * collision. Nor does the body start inside a leg: where the rest pose puts
 * its end next to the joint inside one (the reference's bodies on a short
 * bone reach past its joint into the thigh, and every standing frame had
 * them 3 cm into it, a spring pulling them back in), that end is moved down
 * the bone, to no shorter than a ball at the far end, as far as clears the
 * legs. The gap is a leg's alone to close: a leg that comes up pushes the
 * body, which then stops only at its limits. */
static bool strip_body(ab_phys_world *w, const ab_bake_features *f, ab_v3 at, ab_quat frame,
                       double len, ab_phys_shape *out, ab_err *err)
{
    double r = f->skirt_radius, reach = f->skirt_half_height + r;
    /* centred on a bone shorter than the body */
    double centre = fmax(0.5 * len, len - reach);
    double near = centre - reach, far = centre + reach;
    double depth;
    *out = strip_capsule(near, far, r);
    if (!ab_phys_penetration(w, out, at, frame, AB_PHYS_KINEMATIC, &depth, NULL, err))
        return false;
    if (!(depth > 0))
        return true;
    /* Bisect on the near end: overlapping below lo, clear at hi (or the
     * ball at the far end, if even that overlaps). */
    double lo = near, hi = far - 2 * r;
    for (int it = 0; it < 30; it++) {
        double mid = 0.5 * (lo + hi);
        ab_phys_shape sh = strip_capsule(mid, far, r);
        if (!ab_phys_penetration(w, &sh, at, frame, AB_PHYS_KINEMATIC, &depth, NULL, err))
            return false;
        if (depth > 0)
            lo = mid;
        else
            hi = mid;
    }
    *out = strip_capsule(hi, far, r);
    return true;
}

bool ab_skirt_init(ab_skirt *k, const ab_bake_character *ch, const ab_bake_features *f,
                   ab_phys_world *w, const ab_xform *model, ab_v3 left, double height, ab_err *err)
{
    memset(k, 0, sizeof *k);
    const ab_skel *s = ch->skel;
    if (!f->skirt)
        return true;
    k->leg_radius = 0.02 * height;
    static const char *const legs[4] = {"L_U_LEG", "L_L_LEG", "R_U_LEG", "R_L_LEG"};
    for (int i = 0; i < 4; i++) {
        int j = ab_bake_find_alias(ch, legs[i]);
        if (j < 0)
            continue;
        ab_phys_kinematic_desc d;
        memset(&d, 0, sizeof d);
        d.shape = bone_capsule(model[j], ab_bake_tip(ch, model, j), k->leg_radius);
        d.position = model[j].t;
        d.rotation = model[j].r;
        /* Frictionless: a leg pushes the skirt aside without twisting it. */
        d.material.set = true;
        d.material.friction = 0;
        d.material.restitution = 0;
        d.id = -2 - j;
        if (!ab_phys_add_kinematic(w, &d, &k->leg_body[k->nlegs], err))
            return ab_err_context(err, "adding the legs the skirt collides with");
        k->leg_joint[k->nlegs++] = j;
    }
    for (int j = 0; j < s->count; j++) {
        const ab_joint *jt = &s->joints[j];
        if (!ab_bake_dynamic(s, ch->alias, j))
            continue;
        if (k->n == AB_SKIRT_MAX)
            return ab_err_set(err, AB_E_LIMIT, NULL, 0, 0,
                              "more than %d dynamic bones (joints without an alias the physics drives)", AB_SKIRT_MAX);
        int i = k->n++;
        k->joint[i] = j;
        k->parent[i] = jt->parent;
        /* One anchor per parent joint. */
        k->anchor[i] = -1;
        for (int q = 0; q < i; q++)
            if (k->parent[q] == jt->parent)
                k->anchor[i] = k->anchor[q];
        if (k->anchor[i] < 0) {
            ab_phys_kinematic_desc d;
            memset(&d, 0, sizeof d);
            d.shape.type = AB_PHYS_SHAPE_NONE;
            d.position = model[jt->parent].t;
            d.rotation = model[jt->parent].r;
            d.id = -1000 - jt->parent;
            if (!ab_phys_add_kinematic(w, &d, &k->anchor[i], err))
                return ab_err_context(err, "anchoring the dynamic bones");
        }
        /* Joint frame: Z up the bone, X the character's left. */
        ab_v3 bone = ab_v3_sub(ab_bake_tip(ch, model, j), model[j].t);
        double len = ab_v3_len(bone);
        ab_v3 z = ab_v3_norm_or(ab_v3_scale(bone, -1), ab_v3_make(0, 1, 0));
        ab_v3 x = ab_v3_sub(left, ab_v3_scale(z, ab_v3_dot(left, z)));
        x = ab_v3_norm_or(x, ab_v3_any_perp(z));
        ab_v3 y = ab_v3_cross(z, x);
        double m[3][3] = {{x.x, y.x, z.x}, {x.y, y.y, z.y}, {x.z, y.z, z.z}};
        ab_quat rf = ab_quat_from_mat3((const double(*)[3])m);
        k->offset[i] = ab_quat_mul(ab_quat_conj(model[j].r), rf);
        ab_phys_dynamic_desc d;
        memset(&d, 0, sizeof d);
        d.parent = k->anchor[i];
        if (!strip_body(w, f, model[j].t, rf, len, &d.shape, err))
            return ab_err_context(err, "fitting dynamic bone '%s' to the legs", jt->name);
        d.mass = f->skirt_mass;
        d.position = model[j].t;
        d.rotation = rf;
        d.joint.set = true;
        d.joint.lower[0] = f->skirt_x_min;
        d.joint.upper[0] = f->skirt_x_max;
        d.joint.lower[1] = f->skirt_y_min;
        d.joint.upper[1] = f->skirt_y_max;
        d.joint.stiffness[0] = d.joint.stiffness[1] = f->skirt_stiffness;
        d.joint.damping[0] = d.joint.damping[1] = f->skirt_damping;
        d.material.set = true;
        d.material.friction = 0.8;
        d.material.restitution = 0.2;
        d.id = -1 - j;
        if (!ab_phys_add_dynamic(w, &d, &k->body[i], err)) {
            ab_err_context(err, "adding dynamic bone '%s'", jt->name);
            return false;
        }
    }
    return true;
}

bool ab_skirt_tick(ab_skirt *k, ab_phys_world *w, const ab_xform *model, bool step, ab_xform *local,
                   ab_err *err)
{
    if (k->n == 0)
        return true;
    bool (*place)(ab_phys_world *, int, ab_v3, ab_quat, ab_err *) =
        k->started ? ab_phys_kinematic_move : ab_phys_kinematic_teleport;
    for (int i = 0; i < k->n; i++) {
        bool shared = false;
        for (int q = 0; q < i; q++)
            shared |= k->anchor[q] == k->anchor[i];
        if (!shared && !place(w, k->anchor[i], model[k->parent[i]].t, model[k->parent[i]].r, err))
            return false;
    }
    for (int i = 0; i < k->nlegs; i++)
        if (!place(w, k->leg_body[i], model[k->leg_joint[i]].t, model[k->leg_joint[i]].r, err))
            return false;
    k->started = true;
    if (step && !ab_phys_step(w, err))
        return ab_err_context(err, "simulating the dynamic bones");
    for (int i = 0; i < k->n; i++) {
        ab_quat rb;
        if (!ab_phys_body_transform(w, k->body[i], NULL, &rb, err) ||
            !ab_phys_body_angles(w, k->body[i], k->angles[i], err))
            return false;
        ab_quat rj = ab_quat_mul(rb, ab_quat_conj(k->offset[i]));
        local[k->joint[i]].r = ab_quat_norm(ab_quat_mul(ab_quat_conj(model[k->parent[i]].r), rj));
    }
    return true;
}

bool ab_skirt_leg_gap(ab_skirt *k, ab_phys_world *w, double *gap, ab_err *err)
{
    *gap = 1e9;
    for (int i = 0; i < k->n; i++) {
        double depth;
        if (!ab_phys_body_penetration(w, k->body[i], AB_PHYS_KINEMATIC, &depth, NULL, err))
            return false;
        if (-depth < *gap)
            *gap = -depth;
    }
    return true;
}
