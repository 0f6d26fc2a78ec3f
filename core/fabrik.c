#include "core/fabrik.h"

#include <string.h>

#include "core/rotfit.h"
#include "core/rsqrt.h"

/* A sub-base's fit inside the passes stops once its Newton step is below
 * this (radians); what is left is of the order of its square, and the
 * steps shrink as the solve converges (the fit starts from the rotation of
 * the previous pass). 0.2 rather than 0.05 leaves the benchmark's mean
 * iterations as they were (to 0.01) and takes the second Newton step less
 * often. */
#define FIT_STEP_TOL 0.2

/* Broyden updates kept (see accel_update). */
#define ACCEL_PAIRS 16

/* Squared lengths below this are zero when normalising. */
#define EPS2 (AB_EPS_LEN * AB_EPS_LEN)

/* Forward-pass kinds. */
enum { FW_LEAF, FW_ONE, FW_MULTI };
/* Backward-pass kinds. BW_LIMB solves a joint and its hinged child
 * together (see backward_limb); the child is then BW_DONE. */
enum { BW_LEAF, BW_FAST, BW_ONE, BW_MULTI, BW_LIMB, BW_DONE };

/* One solver joint. Nodes are grouped (groups in anchor order) and, within
 * a group, in skeleton order, so parents come first: the backward pass is a
 * forward loop and the forward pass a reverse one. */
typedef struct fab_node {
    int joint;  /* skeleton index */
    int parent; /* node index of the parent, -1 for the group's anchor */
    int kid0;   /* first child node in plan->kids */
    int nkids;  /* children on a chain */
    int kid;    /* the only child when nkids == 1, else -1 */
    int own;    /* effectors on this joint */
    int pole;   /* index into job->poles, or -1 */
    int limit;  /* index into plan->frames, or -1 */
    int fw_limit; /* the forward pass applies the limit (see limit_forward) */
    int track;  /* the backward pass keeps this joint's rotation current */
    int group;
    int hinge_kid; /* its child on the chain has a hinge and a bone on the chain */
    unsigned char fw, bw;
    unsigned char rest_id; /* rest rotation is the identity */
} fab_node;

typedef struct fab_group {
    int start, end; /* node range; start is the anchor */
    int single;     /* one chain, one effector at its end */
    int chain;      /* single, its nodes in chain order: the forward pass's tight loop */
    int fw_limits;  /* some node's forward pass applies its limit */
    int plain;      /* chain, and no limits or poles: the backward pass's tight loop too */
    int body_anchor; /* no poles, and the anchor is a sub-base */
    int limited;    /* some joint it turns has a limit (see unjam) */
    int eff0, neff; /* its effectors, in plan->geff */
    int own0, nown; /* its nodes with effectors, in plan->own_nodes */
} fab_group;

struct ab_fabrik_plan {
    const ab_skel *skel;
    int count;
    int neff;
    int *eff_joint, *eff_chain, *eff_node;
    const ab_joint_limit *limits;
    int nlimits;
    int npoles;
    int *pole_joint;
    int nnodes;
    fab_node *nodes;
    int *kids;
    int ngroups;
    fab_group *groups;
    int *geff;      /* effector indices by group */
    int *own_nodes; /* nodes with effectors by group */
    int maxown;
    int nfk;
    int *fk;         /* joints whose model transform is needed, in skeleton order */
    int *joint_node; /* skeleton index -> node, or -1 */
    ab_limit_frame *frames;
    int maxkids;
    int nsub;
    int *sub;
    /* Each group's nodes (in its node range) in the order the passes take
     * them: the forward pass by height (leaves first), the backward pass by
     * depth (the anchor first). Nodes of one height or depth do not depend
     * on each other, so their square roots and divisions overlap. */
    int *fw_order, *bw_order;
    /* workspace, reused by every run */
    ab_xform *model;
    ab_v3 *P, *F, *B, *Bm, *Din, *T, *Tf, *E;
    double *len, *ilen, *W, *Tw;
    ab_v3 *Bc; /* B of the last run, whose len is still good */
    ab_quat *R, *Rin;
    ab_v3 *Pbest, *Bmbest; /* the group's best iterate so far (solve_group) */
    ab_quat *Rbest;
    ab_quat *Mold; /* unjam: the model rotations before easing */
    ab_v3 *fa, *fv;
    double *fw;
    double *err;
    double *rw; /* effector weight over its group's largest */
    ab_v3 *U, *D; /* Broyden pairs: H = h0 I + sum_j U_j D_j^T */
    double H3[9]; /* one effector: H itself */
    int nbr;      /* pairs held */
    double h0;    /* H's diagonal under the pairs (several effectors) */
    int lens_ok;  /* len, ilen and Bc hold values */
    bool fast;    /* this run's passes use the fast reciprocal square root */
    ab_v3 *vdf, *vde, *vres, *vstep, *vhde;
    /* BW_LIMB nodes: |v(theta)|^2 = limbK + limbA cos theta + limbB sin
     * theta (see backward_limb), and the hinged child's angle of the last
     * pass as a unit (cos, sin) */
    double *limbL, *limbK, *limbA, *limbB, *limbC, *limbS;
};

static const ab_v3 zero3 = {0, 0, 0};

/* ---------------------------------------------------------------- validation */

static bool xform_finite(const ab_xform *x)
{
    /* 0 * v is 0 for every finite v and NaN for NaN and the infinities */
    double z = 0.0 * x->t.x + 0.0 * x->t.y + 0.0 * x->t.z + 0.0 * x->s.x + 0.0 * x->s.y +
               0.0 * x->s.z + 0.0 * x->r.x + 0.0 * x->r.y + 0.0 * x->r.z + 0.0 * x->r.w;
    return z == 0.0;
}

static bool quat_usable(ab_quat q)
{
    if (!(isfinite(q.x) && isfinite(q.y) && isfinite(q.z) && isfinite(q.w)))
        return false;
    return ab_quat_dot(q, q) > AB_EPS_LEN;
}

bool ab_fabrik_coord_ok(ab_v3 v)
{
    return fabs(v.x) <= AB_FABRIK_MAX_COORD && fabs(v.y) <= AB_FABRIK_MAX_COORD &&
           fabs(v.z) <= AB_FABRIK_MAX_COORD;
}

/* What may change from one run of a plan to the next. */
static bool validate_frame(const ab_fabrik_job *job, const ab_fabrik_plan *p, ab_err *err)
{
    const ab_skel *s = job->skel;
    if (!job->pose)
        return ab_err_set(err, AB_E_USAGE, NULL, 0, 0, "ik: no input pose");
    if (!job->out_pose || job->out_count < s->count)
        return ab_err_set(err, AB_E_USAGE, NULL, 0, 0,
                          "ik: output pose needs %d entries, has %d", s->count,
                          job->out_pose ? job->out_count : 0);
    /* With a plan, the joints the solver reads; without, all of them. */
    int nj = p ? p->nfk : s->count;
    for (int k = 0; k < nj; k++) {
        int i = p ? p->fk[k] : k;
        if (!xform_finite(&job->pose[i]))
            return ab_err_set(err, AB_E_NUMBER, NULL, 0, 0,
                              "ik: input pose of joint '%s' is not finite", s->joints[i].name);
    }
    if (job->root && !xform_finite(job->root))
        return ab_err_set(err, AB_E_NUMBER, NULL, 0, 0, "ik: root transform is not finite");
    for (int e = 0; e < job->neffectors; e++) {
        const ab_fabrik_effector *f = &job->effectors[e];
        if (!ab_v3_finite(f->target))
            return ab_err_set(err, AB_E_NUMBER, NULL, 0, 0,
                              "effector %d: target is not finite", e);
        if (!ab_fabrik_coord_ok(f->target))
            return ab_err_set(err, AB_E_RANGE, NULL, 0, 0,
                              "effector %d: target coordinate beyond %g", e, AB_FABRIK_MAX_COORD);
        if (f->has_orient && !quat_usable(f->orient))
            return ab_err_set(err, AB_E_NUMBER, NULL, 0, 0,
                              "effector %d: orientation is not a finite nonzero quaternion", e);
        if (!(isfinite(f->weight) && f->weight >= 0))
            return ab_err_set(err, AB_E_RANGE, NULL, 0, 0,
                              "effector %d: weight %g is not a finite value >= 0", e, f->weight);
    }
    for (int k = 0; k < job->npoles; k++) {
        if (!ab_v3_finite(job->poles[k].target))
            return ab_err_set(err, AB_E_NUMBER, NULL, 0, 0, "pole %d: target is not finite", k);
        if (!ab_fabrik_coord_ok(job->poles[k].target))
            return ab_err_set(err, AB_E_RANGE, NULL, 0, 0, "pole %d: target coordinate beyond %g",
                              k, AB_FABRIK_MAX_COORD);
    }
    if (job->iterations < 0 || job->iterations > AB_FABRIK_MAX_ITERATIONS)
        return ab_err_set(err, AB_E_RANGE, NULL, 0, 0, "ik: iteration cap %d not in 0..%d",
                          job->iterations, AB_FABRIK_MAX_ITERATIONS);
    if (!(isfinite(job->tolerance) && job->tolerance >= 0))
        return ab_err_set(err, AB_E_RANGE, NULL, 0, 0,
                          "ik: tolerance %g is not a finite value >= 0", job->tolerance);
    if ((job->out_error || job->out_reached) && job->out_neffectors < job->neffectors)
        return ab_err_set(err, AB_E_USAGE, NULL, 0, 0,
                          "ik: per-effector outputs need %d entries, have %d", job->neffectors,
                          job->out_neffectors);
    return true;
}

/* What a plan is built from. */
static bool validate_structure(const ab_fabrik_job *job, ab_err *err)
{
    const ab_skel *s = job->skel;
    if (!s || !s->joints || s->count <= 0)
        return ab_err_set(err, AB_E_USAGE, NULL, 0, 0, "ik: no skeleton");
    for (int i = 0; i < s->count; i++) {
        int p = s->joints[i].parent;
        if (p >= i || p < -1)
            return ab_err_set(err, AB_E_RANGE, NULL, 0, 0,
                              "ik: joint '%s' comes before its parent", s->joints[i].name);
    }
    if (job->neffectors < 0)
        return ab_err_set(err, AB_E_RANGE, NULL, 0, 0, "ik: negative effector count");
    if (job->neffectors > 0 && !job->effectors)
        return ab_err_set(err, AB_E_USAGE, NULL, 0, 0, "ik: effector array missing");
    for (int e = 0; e < job->neffectors; e++) {
        const ab_fabrik_effector *f = &job->effectors[e];
        if (f->joint < 0 || f->joint >= s->count)
            return ab_err_set(err, AB_E_RANGE, NULL, 0, 0,
                              "effector %d: joint index %d out of range", e, f->joint);
        if (s->joints[f->joint].parent < 0)
            return ab_err_set(err, AB_E_RANGE, NULL, 0, 0,
                              "effector %d: joint '%s' is a root and has no bone to move "
                              "(place the root in the input pose)",
                              e, s->joints[f->joint].name);
        if (f->chain < 0)
            return ab_err_set(err, AB_E_RANGE, NULL, 0, 0, "effector %d: chain length %d < 0",
                              e, f->chain);
    }
    if (job->limits) {
        if (job->nlimits != s->count)
            return ab_err_set(err, AB_E_USAGE, NULL, 0, 0,
                              "ik: %d joint limits for %d joints", job->nlimits, s->count);
        for (int i = 0; i < s->count; i++)
            if (!ab_limit_check(&job->limits[i], i, err))
                return false;
    }
    if (job->npoles < 0)
        return ab_err_set(err, AB_E_RANGE, NULL, 0, 0, "ik: negative pole count");
    if (job->npoles > 0 && !job->poles)
        return ab_err_set(err, AB_E_USAGE, NULL, 0, 0, "ik: pole array missing");
    for (int k = 0; k < job->npoles; k++)
        if (job->poles[k].joint < 0 || job->poles[k].joint >= s->count)
            return ab_err_set(err, AB_E_RANGE, NULL, 0, 0,
                              "pole %d: joint index %d out of range", k, job->poles[k].joint);
    return true;
}

bool ab_fabrik_validate(const ab_fabrik_job *job, ab_err *err)
{
    return validate_structure(job, err) && validate_frame(job, NULL, err);
}

/* ---------------------------------------------------------------- plan */

#define ALLOC(ptr, n)                                                                        \
    do {                                                                                     \
        size_t n_ = (size_t)(n);                                                             \
        (ptr) = ab_arena_array(a, n_ > 0 ? n_ : 1, sizeof *(ptr));                           \
        if (!(ptr))                                                                          \
            return ab_err_set(err, AB_E_NOMEM, NULL, 0, 0, "out of memory planning ik");     \
    } while (0)

/* The rest direction of joint j's bone in its parent's frame: toward the
 * child on a chain, else the first child. */
static ab_v3 rest_bone(const ab_skel *s, int j, int child)
{
    if (child < 0)
        for (int c = j + 1; c < s->count; c++)
            if (s->joints[c].parent == j) {
                child = c;
                break;
            }
    if (child < 0)
        return zero3;
    const ab_joint *jj = &s->joints[j];
    return ab_quat_rotate(jj->rest_rot, ab_v3_mul(jj->rest_scale, s->joints[child].offset));
}

static bool quat_is_identity(ab_quat q)
{
    return q.x == 0 && q.y == 0 && q.z == 0 && q.w == 1;
}

bool ab_fabrik_plan_build(const ab_fabrik_job *job, ab_arena *a, ab_fabrik_plan **out,
                          ab_err *err)
{
    if (!ab_fabrik_validate(job, err))
        return false;
    const ab_skel *s = job->skel;
    int n = s->count;
    ab_fabrik_plan *p = ab_arena_alloc(a, sizeof *p);
    if (!p)
        return ab_err_set(err, AB_E_NOMEM, NULL, 0, 0, "out of memory planning ik");
    p->skel = s;
    p->count = n;
    p->neff = job->neffectors;
    p->limits = job->limits;
    p->nlimits = job->nlimits;
    p->npoles = job->npoles;
    ALLOC(p->eff_joint, p->neff);
    ALLOC(p->eff_chain, p->neff);
    ALLOC(p->eff_node, p->neff);
    ALLOC(p->pole_joint, p->npoles);
    ALLOC(p->joint_node, n);

    unsigned char *on, *act, *need;
    int *anchor, *gid, *owncount, *effgroup;
    ALLOC(on, n);
    ALLOC(act, n);
    ALLOC(need, n);
    ALLOC(anchor, n);
    ALLOC(gid, n);
    ALLOC(owncount, n);
    ALLOC(effgroup, p->neff);

    /* Bones on a chain: on[j] means the bone parent(j) -> j. */
    for (int e = 0; e < p->neff; e++) {
        const ab_fabrik_effector *f = &job->effectors[e];
        p->eff_joint[e] = f->joint;
        p->eff_chain[e] = f->chain;
        owncount[f->joint]++;
        int j = f->joint, left = f->chain;
        while (s->joints[j].parent >= 0 && (f->chain == 0 || left > 0)) {
            on[j] = 1;
            j = s->joints[j].parent;
            left--;
        }
    }
    for (int j = 0; j < n; j++)
        if (on[j]) {
            act[j] = 1;
            act[s->joints[j].parent] = 1;
        }
    /* Groups in anchor order; nodes by (group, joint). */
    int ngroups = 0, nnodes = 0;
    for (int j = 0; j < n; j++) {
        p->joint_node[j] = -1;
        if (!act[j])
            continue;
        nnodes++;
        if (!on[j]) {
            anchor[j] = j;
            gid[j] = ngroups++;
        } else {
            anchor[j] = anchor[s->joints[j].parent];
            gid[j] = gid[anchor[j]];
        }
    }
    p->nnodes = nnodes;
    p->ngroups = ngroups;
    ALLOC(p->nodes, nnodes);
    ALLOC(p->groups, ngroups);
    ALLOC(p->kids, nnodes);
    {
        int *gcount;
        ALLOC(gcount, ngroups + 1);
        for (int j = 0; j < n; j++)
            if (act[j])
                gcount[gid[j] + 1]++;
        for (int g = 0; g < ngroups; g++)
            gcount[g + 1] += gcount[g];
        for (int g = 0; g < ngroups; g++) {
            p->groups[g].start = gcount[g];
            p->groups[g].end = gcount[g + 1];
        }
        for (int j = 0; j < n; j++) {
            if (!act[j])
                continue;
            int i = gcount[gid[j]]++;
            p->joint_node[j] = i;
            fab_node *nd = &p->nodes[i];
            nd->joint = j;
            nd->parent = on[j] ? p->joint_node[s->joints[j].parent] : -1;
            nd->own = owncount[j];
            nd->pole = -1;
            nd->limit = -1;
            nd->group = gid[j];
            nd->rest_id = quat_is_identity(s->joints[j].rest_rot);
        }
    }
    /* Children lists: nodes are in skeleton order within a group, so a
     * node's children follow it. */
    {
        int k = 0;
        for (int i = 0; i < nnodes; i++) {
            fab_node *nd = &p->nodes[i];
            nd->kid0 = k;
            for (int c = i + 1; c < p->groups[nd->group].end; c++)
                if (p->nodes[c].parent == i)
                    p->kids[k++] = c;
            nd->nkids = k - nd->kid0;
            nd->kid = nd->nkids == 1 ? p->kids[nd->kid0] : -1;
            if (nd->nkids > p->maxkids)
                p->maxkids = nd->nkids;
            if (nd->nkids >= 2)
                p->nsub++;
        }
    }
    ALLOC(p->sub, p->nsub);
    {
        int k = 0;
        for (int i = 0; i < nnodes; i++)
            if (p->nodes[i].nkids >= 2)
                p->sub[k++] = p->nodes[i].joint;
        for (int x = 1; x < k; x++) /* ascending skeleton order */
            for (int y = x; y > 0 && p->sub[y - 1] > p->sub[y]; y--) {
                int t = p->sub[y];
                p->sub[y] = p->sub[y - 1];
                p->sub[y - 1] = t;
            }
    }
    /* Effectors and effector nodes by group. */
    ALLOC(p->geff, p->neff);
    ALLOC(p->own_nodes, nnodes);
    for (int e = 0; e < p->neff; e++) {
        p->eff_node[e] = p->joint_node[p->eff_joint[e]];
        effgroup[e] = p->nodes[p->eff_node[e]].group;
    }
    {
        int k = 0, o = 0;
        for (int g = 0; g < ngroups; g++) {
            fab_group *gr = &p->groups[g];
            gr->eff0 = k;
            for (int e = 0; e < p->neff; e++)
                if (effgroup[e] == g)
                    p->geff[k++] = e;
            gr->neff = k - gr->eff0;
            gr->own0 = o;
            int leaves = 0, branch = 0, inner_own = 0;
            for (int i = gr->start; i < gr->end; i++) {
                const fab_node *nd = &p->nodes[i];
                if (nd->own)
                    p->own_nodes[o++] = i;
                if (nd->nkids == 0)
                    leaves++;
                else if (nd->own)
                    inner_own = 1;
                if (nd->nkids >= 2)
                    branch = 1;
            }
            gr->nown = o - gr->own0;
            if (gr->nown > p->maxown)
                p->maxown = gr->nown;
            gr->single = leaves == 1 && !branch && !inner_own && gr->neff == 1;
        }
    }
    /* Poles: the middle of two bones on one chain. */
    for (int k = 0; k < p->npoles; k++) {
        int j = job->poles[k].joint;
        p->pole_joint[k] = j;
        int i = p->joint_node[j];
        if (i < 0 || p->nodes[i].parent < 0 || p->nodes[i].nkids != 1 ||
            p->nodes[p->nodes[i].parent].nkids != 1)
            return ab_err_set(err, AB_E_RANGE, NULL, 0, 0,
                              "pole %d: joint '%s' is not the middle joint of two bones on one "
                              "chain",
                              k, s->joints[j].name);
        if (p->nodes[i].pole >= 0)
            return ab_err_set(err, AB_E_DUPLICATE, NULL, 0, 0,
                              "pole %d: joint '%s' already has a pole", k, s->joints[j].name);
        p->nodes[i].pole = k;
    }
    /* Limits of solved joints. */
    if (job->limits) {
        int nf = 0;
        for (int i = 0; i < nnodes; i++)
            if (job->limits[p->nodes[i].joint].type != AB_LIMIT_NONE)
                nf++;
        ALLOC(p->frames, nf);
        nf = 0;
        for (int i = 0; i < nnodes; i++) {
            fab_node *nd = &p->nodes[i];
            const ab_joint_limit *l = &job->limits[nd->joint];
            if (l->type == AB_LIMIT_NONE)
                continue;
            int child = nd->nkids ? p->nodes[p->kids[nd->kid0]].joint : -1;
            if (!ab_limit_prepare(l, rest_bone(s, nd->joint, child), nd->joint, &p->frames[nf],
                                  err))
                return ab_err_context(err, "reading the limit of joint '%s'",
                                      s->joints[nd->joint].name);
            nd->limit = nf++;
        }
    }
    for (int g = 0; g < ngroups; g++) {
        fab_group *gr = &p->groups[g];
        gr->chain = gr->single;
        for (int i = gr->start + 1; i < gr->end && gr->chain; i++)
            if (p->nodes[i].parent != i - 1)
                gr->chain = 0;
        gr->plain = gr->chain;
        for (int i = gr->start; i < gr->end && gr->plain; i++)
            if (p->nodes[i].limit >= 0 || p->nodes[i].pole >= 0)
                gr->plain = 0;
        gr->body_anchor = p->nodes[gr->start].nkids >= 2;
        for (int i = gr->start; i < gr->end; i++)
            if (p->nodes[i].limit >= 0 && p->nodes[i].nkids > 0)
                gr->limited = 1;
        for (int i = gr->start; i < gr->end && gr->body_anchor; i++)
            if (p->nodes[i].pole >= 0)
                gr->body_anchor = 0;
    }
    /* Which rotations the backward pass must keep current: a sub-base's
     * (its fit starts from it), a limited joint's, and the parent of a
     * limited joint with a bone on a chain (the limit is in its frame). */
    for (int i = 0; i < nnodes; i++) {
        fab_node *nd = &p->nodes[i];
        if (nd->nkids >= 2 || (nd->nkids >= 1 && nd->limit >= 0))
            nd->track = 1;
        for (int k = 0; k < nd->nkids; k++) {
            const fab_node *kid = &p->nodes[p->kids[nd->kid0 + k]];
            if (kid->limit >= 0 && kid->nkids > 0)
                nd->track = 1;
        }
        if (nd->nkids == 1) {
            const fab_node *kid = &p->nodes[nd->kid];
            nd->hinge_kid = kid->limit >= 0 && kid->nkids == 1 &&
                            p->frames[kid->limit].type == AB_LIMIT_HINGE &&
                            ab_v3_len2(p->frames[kid->limit].bone) > 0.5;
        }
    }
    for (int i = 0; i < nnodes; i++) {
        fab_node *nd = &p->nodes[i];
        nd->fw = nd->nkids == 0 ? FW_LEAF : nd->nkids == 1 ? FW_ONE : FW_MULTI;
        if (nd->limit >= 0) {
            const fab_node *par = nd->parent >= 0 ? &p->nodes[nd->parent] : NULL;
            nd->fw_limit = !p->frames[nd->limit].axis_is_bone || (par && par->parent < 0) ||
                           (par && par->nkids >= 2);
            if (nd->fw_limit && nd->parent >= 0)
                p->groups[nd->group].fw_limits = 1;
        }
        if (nd->nkids == 0)
            nd->bw = BW_LEAF;
        else if (nd->nkids >= 2)
            nd->bw = BW_MULTI;
        else
            nd->bw = nd->track || p->nodes[nd->kid].pole >= 0 ? BW_ONE : BW_FAST;
    }
    /* Two bones whose lower joint is a hinge without an effector of its
     * own: solved together (backward_limb; limb_aim takes a pole). */
    for (int i = 0; i < nnodes; i++) {
        fab_node *nd = &p->nodes[i];
        if (nd->bw != BW_ONE || !nd->hinge_kid || !nd->track)
            continue;
        fab_node *kid = &p->nodes[nd->kid];
        if (kid->own || kid->bw != BW_ONE || !p->frames[kid->limit].aims)
            continue;
        nd->bw = BW_LIMB;
        kid->bw = BW_DONE;
    }
    ALLOC(p->fw_order, nnodes);
    ALLOC(p->bw_order, nnodes);
    {
        int *height, *depth;
        ALLOC(height, nnodes);
        ALLOC(depth, nnodes);
        for (int i = nnodes - 1; i >= 0; i--) {
            const fab_node *nd = &p->nodes[i];
            for (int k = 0; k < nd->nkids; k++) {
                int h = height[p->kids[nd->kid0 + k]] + 1;
                if (h > height[i])
                    height[i] = h;
            }
        }
        for (int i = 0; i < nnodes; i++)
            depth[i] = p->nodes[i].parent >= 0 ? depth[p->nodes[i].parent] + 1 : 0;
        for (int g = 0; g < ngroups; g++) {
            const fab_group *gr = &p->groups[g];
            /* stable insertion sorts: the forward order starts from the
             * reverse node order, the backward one from the node order */
            for (int x = gr->start; x < gr->end; x++) {
                int fi = gr->end - 1 - (x - gr->start), y = x;
                for (; y > gr->start && height[p->fw_order[y - 1]] > height[fi]; y--)
                    p->fw_order[y] = p->fw_order[y - 1];
                p->fw_order[y] = fi;
                int bi = x;
                for (y = x; y > gr->start && depth[p->bw_order[y - 1]] > depth[bi]; y--)
                    p->bw_order[y] = p->bw_order[y - 1];
                p->bw_order[y] = bi;
            }
        }
    }
    /* Forward kinematics only where the solver looks. */
    for (int j = 0; j < n; j++)
        need[j] = act[j];
    for (int j = n - 1; j >= 0; j--)
        if (need[j] && s->joints[j].parent >= 0)
            need[s->joints[j].parent] = 1;
    for (int j = 0; j < n; j++)
        p->nfk += need[j];
    ALLOC(p->fk, p->nfk);
    {
        int k = 0;
        for (int j = 0; j < n; j++)
            if (need[j])
                p->fk[k++] = j;
    }
    ALLOC(p->model, n);
    ALLOC(p->P, nnodes);
    ALLOC(p->F, nnodes);
    ALLOC(p->B, nnodes);
    ALLOC(p->Bm, nnodes);
    ALLOC(p->Din, nnodes);
    ALLOC(p->T, nnodes);
    ALLOC(p->Tf, nnodes);
    ALLOC(p->E, nnodes);
    ALLOC(p->len, nnodes);
    ALLOC(p->ilen, nnodes);
    ALLOC(p->Bc, nnodes);
    ALLOC(p->W, nnodes);
    ALLOC(p->Tw, nnodes);
    ALLOC(p->R, nnodes);
    ALLOC(p->Rin, nnodes);
    ALLOC(p->Pbest, nnodes);
    ALLOC(p->Bmbest, nnodes);
    ALLOC(p->Rbest, nnodes);
    ALLOC(p->Mold, nnodes);
    ALLOC(p->fa, p->maxkids);
    ALLOC(p->fv, p->maxkids);
    ALLOC(p->fw, p->maxkids);
    ALLOC(p->err, p->neff);
    ALLOC(p->rw, p->neff);
    {
        size_t hn;
        if (!ab_mul_size((size_t)p->maxown, ACCEL_PAIRS, &hn))
            return ab_err_set(err, AB_E_LIMIT, NULL, 0, 0, "ik: too many effectors");
        ALLOC(p->U, hn);
        ALLOC(p->D, hn);
        ALLOC(p->vdf, p->maxown);
        ALLOC(p->vde, p->maxown);
        ALLOC(p->vres, p->maxown);
        ALLOC(p->vstep, p->maxown);
        ALLOC(p->vhde, p->maxown);
    }
    ALLOC(p->limbL, nnodes);
    ALLOC(p->limbK, nnodes);
    ALLOC(p->limbA, nnodes);
    ALLOC(p->limbB, nnodes);
    ALLOC(p->limbC, nnodes);
    ALLOC(p->limbS, nnodes);
    *out = p;
    return true;
}

int ab_fabrik_plan_groups(const ab_fabrik_plan *p) { return p->ngroups; }

int ab_fabrik_plan_subbases(const ab_fabrik_plan *p, int *joints, int max)
{
    for (int k = 0; k < p->nsub && k < max; k++)
        joints[k] = p->sub[k];
    return p->nsub;
}

static bool plan_matches(const ab_fabrik_plan *p, const ab_fabrik_job *job, ab_err *err)
{
    if (job->skel != p->skel || !job->skel || job->skel->count != p->count)
        return ab_err_set(err, AB_E_MISMATCH, NULL, 0, 0,
                          "ik: plan was built for another skeleton");
    if (job->neffectors != p->neff || job->npoles != p->npoles)
        return ab_err_set(err, AB_E_MISMATCH, NULL, 0, 0,
                          "ik: plan was built for %d effectors and %d poles", p->neff, p->npoles);
    if ((p->neff > 0 && !job->effectors) || (p->npoles > 0 && !job->poles))
        return ab_err_set(err, AB_E_USAGE, NULL, 0, 0, "ik: effector or pole array missing");
    for (int e = 0; e < p->neff; e++)
        if (job->effectors[e].joint != p->eff_joint[e] ||
            job->effectors[e].chain != p->eff_chain[e])
            return ab_err_set(err, AB_E_MISMATCH, NULL, 0, 0,
                              "effector %d: joint or chain differs from the plan's", e);
    for (int k = 0; k < p->npoles; k++)
        if (job->poles[k].joint != p->pole_joint[k])
            return ab_err_set(err, AB_E_MISMATCH, NULL, 0, 0,
                              "pole %d: joint differs from the plan's", k);
    if (job->limits != p->limits || job->nlimits != p->nlimits)
        return ab_err_set(err, AB_E_MISMATCH, NULL, 0, 0, "ik: limits differ from the plan's");
    return true;
}

/* ---------------------------------------------------------------- solving */

typedef struct fab_run {
    ab_fabrik_plan *p;
    const ab_fabrik_job *job;
    const ab_xform *pose;
    ab_quat root_r;
    double tol;
} fab_run;

/* Model rotation of the parent of node i (solved, or as forward kinematics
 * puts it). */
static inline ab_quat parent_rot(const fab_run *r, int i)
{
    const ab_fabrik_plan *p = r->p;
    const fab_node *nd = &p->nodes[i];
    if (nd->parent >= 0)
        return p->R[nd->parent];
    int pj = p->skel->joints[nd->joint].parent;
    return pj >= 0 ? p->model[pj].r : r->root_r;
}

/* ab_quat_norm, inside the passes: with `fast`, by the reciprocal square
 * root of core/rsqrt.h (unit to 1e-8; finish_group normalises what the
 * passes leave exactly). */
static inline __attribute__((always_inline)) ab_quat norm_pass(ab_quat q, bool fast)
{
    double l2 = ab_quat_dot(q, q);
    if (!(l2 > EPS2 && l2 < INFINITY))
        return ab_quat_identity();
    double k = ab_div_sqrt(1.0, l2, fast);
    return (ab_quat){q.x * k, q.y * k, q.z * k, q.w * k};
}

/* ab_quat_from_to for unit a and (nearly) unit b, without its general
 * checks: (a x b, |b| + a.b), normalised (with `fast`, as norm_pass does).
 * A direction from the fast passes is unit to 1e-8, and near a half turn
 * that error would swamp 1 + a.b: |b| = (1 + b.b) / 2 to 1e-16 there. */
static inline __attribute__((always_inline)) ab_quat turn(ab_v3 a, ab_v3 b, bool fast)
{
    double w = 0.5 * (1.0 + ab_v3_len2(b)) + ab_v3_dot(a, b);
    if (!(w > 1e-9))
        return ab_quat_from_to(a, ab_v3_norm_or(b, a));
    ab_v3 x = ab_v3_cross(a, b);
    double k = ab_div_sqrt(1.0, ab_v3_len2(x) + w * w, fast);
    return (ab_quat){x.x * k, x.y * k, x.z * k, w * k};
}

/* Model rotation that keeps node i's local rotation under its (new) parent. */
static ab_quat keep_local(const fab_run *r, int i)
{
    return ab_quat_mul(parent_rot(r, i), r->pose[r->p->nodes[i].joint].r);
}

/* Node i's model rotation q limited; *changed tells whether it moved.
 * `fast` as for norm_pass. */
static inline __attribute__((always_inline)) ab_quat apply_limit(const fab_run *r, int i, ab_quat q,
                                                                 bool *changed, bool fast)
{
    const ab_fabrik_plan *p = r->p;
    const fab_node *nd = &p->nodes[i];
    ab_quat par = parent_rot(r, i);
    ab_quat d = ab_quat_mul(ab_quat_conj(par), q);
    ab_quat rest = p->skel->joints[nd->joint].rest_rot;
    if (!nd->rest_id)
        d = ab_quat_mul(d, ab_quat_conj(rest));
    const ab_limit_frame *fr = &p->frames[nd->limit];
    if (ab_limit_inside(fr, d)) {
        *changed = false;
        return q;
    }
    d = norm_pass(d, fast);
    ab_quat c = ab_limit_clamp(fr, d);
    *changed = c.x != d.x || c.y != d.y || c.z != d.z || c.w != d.w;
    if (!*changed)
        return q;
    ab_quat m = ab_quat_mul(par, c);
    if (!nd->rest_id)
        m = ab_quat_mul(m, rest);
    return norm_pass(m, fast);
}

/* A hinge on child c only bends in the plane normal to its axis, and that
 * plane turns with joint i: the minimal rotation of i never turns it toward
 * where c's own child wants to go. So i takes, on top of q, the twist about
 * its bone (direction dir) that puts the forward-pass direction of c's bone
 * on the hinge's cone (its plane, when the bone is square to the axis); of
 * the two such twists, the one whose bend the hinge's range allows (else
 * the nearer to it), then the smaller.
 *
 * The work is done in i's own frame, where the bone (c's offset) and the
 * hinge axis are fixed: only the target direction e is rotated there, once,
 * and each candidate twist turns it back by Rodrigues' formula; the
 * rotation is made for the chosen twist alone. */
static inline __attribute__((always_inline)) ab_quat hinge_twist(const fab_run *r, int i, int c,
                                                                  ab_quat q, ab_v3 dir)
{
    const ab_fabrik_plan *p = r->p;
    const ab_limit_frame *fr = &p->frames[p->nodes[c].limit];
    int d = p->nodes[c].kid;
    /* e: from c's joint toward its child's forward position, of length el
     * (the tests below are homogeneous in it: el is taken only when needed),
     * in i's frame */
    ab_v3 pc = ab_v3_add(p->P[i], ab_v3_scale(dir, p->len[c]));
    ab_v3 ew = ab_v3_sub(p->F[d], pc);
    double e2 = ab_v3_len2(ew);
    if (!(e2 > EPS2))
        return q;
    if (e2 > 1e100) {
        /* the twists below go as e2 squared: keep them finite */
        ew = ab_v3_scale(ew, 1.0 / sqrt(e2));
        e2 = 1.0;
    }
    ab_v3 e = ab_quat_rotate(ab_quat_conj(q), ew);
    /* the bone and the hinge axis in i's frame: k, and a = ad k + aperp */
    ab_v3 k = ab_v3_scale(p->B[c], p->ilen[c]), a = fr->axis;
    double ad = ab_v3_dot(a, k), ek = ab_v3_dot(e, k);
    ab_v3 aperp = ab_v3_sub(a, ab_v3_scale(k, ad));
    ab_v3 kxe = ab_v3_cross(k, e);
    /* B = (k x aperp) . e = aperp . (e x k) */
    double A = ab_v3_dot(aperp, e), B = -ab_v3_dot(aperp, kxe), C = ad * ek;
    double R2 = A * A + B * B;
    if (!(R2 > 1e-12 * e2))
        return q; /* the hinge axis lies along the bone: twisting changes nothing */
    /* The bone may lean along the hinge axis: then its direction keeps
     * that component, and e must too: A cos(psi) + B sin(psi) = Cn with
     * Cn = lean el - C. Each twist is kept as (X, Y) = N (cos psi, sin psi):
     * two of them with N = R2 (no square root), or, when Cn is out of
     * reach, the nearest, (A, B) or its opposite, with N = |(A, B)|. */
    double el = fr->lean != 0.0 ? sqrt(e2) : 0.0, Cn = fr->lean * el - C;
    double cand[2][2], N;
    int nc;
    if (Cn * Cn >= R2) {
        double sg = Cn >= 0 ? 1.0 : -1.0;
        cand[0][0] = sg * A, cand[0][1] = sg * B, N = sqrt(R2), nc = 1;
    } else {
        double S = sqrt(R2 - Cn * Cn);
        cand[0][0] = A * Cn - B * S, cand[0][1] = B * Cn + A * S;
        cand[1][0] = A * Cn + B * S, cand[1][1] = B * Cn - A * S;
        N = R2, nc = 2;
        if (cand[1][0] > cand[0][0]) {
            /* the smaller twist first */
            double t0 = cand[0][0], t1 = cand[0][1];
            cand[0][0] = cand[1][0], cand[0][1] = cand[1][1];
            cand[1][0] = t0, cand[1][1] = t1;
        }
    }
    int best = -1;
    double best_miss = INFINITY, best_cos = -INFINITY;
    for (int j = 0; j < nc; j++) {
        double X = cand[j][0], Y = cand[j][1];
        /* N times e turned by -psi about k, where the twisted joint sees it */
        double m = (N - X) * ek;
        ab_v3 eloc = {X * e.x - Y * kxe.x + m * k.x, X * e.y - Y * kxe.y + m * k.y,
                      X * e.z - Y * kxe.z + m * k.z};
        /* With two candidates e lies on the hinge's cone under either; when
         * the smaller twist's hinge angle is within range it misses nothing
         * and wins the tie, so the other need not be looked at. */
        if (j == 0 && nc == 2 && ab_limit_hinge_free(fr, eloc)) {
            best = 0;
            break;
        }
        /* how far c's bone, limited, stays from e under this twist: aim it
         * along e, clamp, compare (1 - cos of the miss) */
        ab_v3 hb;
        double miss = 0.0;
        if (ab_limit_hinge_dir(fr, eloc, p->fast, &hb)) {
            if (el == 0.0)
                el = sqrt(e2);
            miss = 1.0 - ab_v3_dot(hb, eloc) / (N * el);
        }
        double cpsi = X / N;
        if (miss < best_miss - 1e-12 || (fabs(miss - best_miss) <= 1e-12 && cpsi > best_cos)) {
            best = j;
            best_miss = miss;
            best_cos = cpsi;
        }
    }
    if (best < 0)
        return q;
    /* the half-angle twist (k sin, cos) of psi, made as (k Y, N + X) or,
     * past a quarter turn, (k sgn(Y) (N - X), |Y|), so that neither cancels
     * (w >= 0); on the right of q, as it turns about i's own bone */
    double X = cand[best][0], Y = cand[best][1], hx, hw;
    if (X >= 0) {
        double kk = ab_div_sqrt(1.0, 2.0 * N * (N + X), p->fast);
        hx = Y * kk, hw = (N + X) * kk;
    } else {
        double kk = ab_div_sqrt(1.0, 2.0 * N * (N - X), p->fast);
        hx = copysign((N - X) * kk, Y), hw = fabs(Y) * kk;
    }
    return ab_quat_mul(q, (ab_quat){k.x * hx, k.y * hx, k.z * hx, hw});
}

/* A hinged joint aiming its bone along dir (model space): the hinge angle
 * that aims best, straight from the direction; false when the direction
 * gives no angle (then the general path clamps). */
static inline __attribute__((always_inline)) bool hinge_direct(const fab_run *r, int i, ab_v3 dir,
                                                                ab_quat *out)
{
    const ab_fabrik_plan *p = r->p;
    const fab_node *nd = &p->nodes[i];
    ab_quat par = parent_rot(r, i), d;
    if (!ab_limit_hinge_aim(&p->frames[nd->limit], ab_quat_rotate(ab_quat_conj(par), dir), p->fast,
                            &d))
        return false;
    ab_quat m = ab_quat_mul(par, d);
    if (!nd->rest_id)
        m = ab_quat_mul(m, p->skel->joints[nd->joint].rest_rot);
    *out = m;
    return true;
}

/* Where node A (i) should put its child B (c, which carries a pole): where
 * the triangle of B's two bones over the distance from A to the forward
 * position of C (B's child) puts B in the half-plane of the pole, so the
 * limb bends toward the pole and the pair is solved exactly for this A and
 * C. A pole on the line A-C leaves the plane free: B's forward position. */
static ab_v3 pole_aim(const fab_run *r, int i, int c)
{
    const ab_fabrik_plan *p = r->p;
    int d = p->nodes[c].kid;
    ab_v3 pa = p->P[i];
    ab_v3 u = ab_v3_sub(p->F[d], pa);
    double ul = ab_v3_len(u);
    double l1 = p->len[c], l2 = p->len[d];
    if (!(ul > AB_EPS_LEN))
        return p->F[c];
    u = ab_v3_scale(u, 1.0 / ul);
    ab_v3 pv = ab_v3_sub(r->job->poles[p->nodes[c].pole].target, pa);
    ab_v3 pp = ab_v3_sub(pv, ab_v3_scale(u, ab_v3_dot(pv, u)));
    double pl = ab_v3_len(pp);
    if (!(pl > 1e-9 * (l1 + l2) && pl > AB_EPS_LEN))
        return p->F[c];
    pp = ab_v3_scale(pp, 1.0 / pl);
    double x = (ul * ul + l1 * l1 - l2 * l2) / (2.0 * ul);
    if (x > l1)
        x = l1; /* out of reach: straight toward C */
    else if (x < -l1)
        x = -l1;
    double h2 = l1 * l1 - x * x;
    return ab_v3_add(pa, ab_v3_add(ab_v3_scale(u, x), ab_v3_scale(pp, h2 > 0 ? sqrt(h2) : 0.0)));
}

/* The forward pass applies limits too (as in the FABRIK paper), in the
 * frame the parent had after the last backward pass: the bone from the
 * proposed position of joint i to its child's forward position fc is
 * turned into i's limit (as the minimal rotation from rest would need),
 * and i moves instead of the child. u is the bone's direction from prop to
 * fc, any nonzero length: the tests are scale-free, so they need not wait
 * for prop's square root and division (the branch resolves early).
 *
 * A cone about the bone is limited here only under the group's anchor or
 * a sub-base (fab_node.fw_limit): elsewhere the parent's frame is stale by
 * the time the backward pass limits the joint in the parent's new frame,
 * and turning the bone by the old one misleads the pass. Measured with
 * bench_fabrik --limits (1000 target sets, 30,000 solves, fastest of 3
 * alternated runs): the 10-bone chain 4.53 -> 5.27 mean iterations but
 * 5.42 -> 3.39 us and 96.7 -> 97.6% reached, the 4-bone 1.96 -> 1.47 us;
 * the humanoid's cases keep their reached sets to 1% and their iterations
 * to 3%. Limiting no cone at all there loses the humanoid (93.7% ->
 * 59.5% reached with hands and head: the neck's proposal for the chest must
 * honour its cone), and hinges must be limited everywhere (their plane
 * decides the bend: 96% -> 27% reached with hands and feet without). */
static inline __attribute__((always_inline)) ab_v3 limit_forward(const fab_run *r, int i, ab_v3 fc,
                                                                  ab_v3 u, ab_v3 prop, double l)
{
    const ab_fabrik_plan *p = r->p;
    const ab_limit_frame *fr = &p->frames[p->nodes[i].limit];
    if (!(ab_v3_len2(fr->bone) > 0.5))
        return prop;
    ab_quat par = parent_rot(r, i);
    ab_v3 b = ab_quat_rotate(ab_quat_conj(par), u);
    /* the minimal rotation from rest has no twist: for a cone about the
     * bone the direction alone tells, and the clamp keeps the twist at 0,
     * so it only moves the direction */
    if (fr->axis_is_bone) {
        ab_v3 nb;
        if (ab_limit_cone_dir(fr, b, &nb))
            return prop;
        return ab_v3_sub(fc, ab_v3_scale(ab_quat_rotate(par, nb), l));
    }
    ab_v3 hb;
    if (fr->type == AB_LIMIT_HINGE && ab_limit_hinge_dir(fr, b, p->fast, &hb))
        return ab_v3_sub(fc, ab_v3_scale(ab_quat_rotate(par, hb), l));
    ab_quat d = ab_quat_from_to(fr->bone, ab_v3_norm_or(b, fr->bone));
    ab_quat c = ab_limit_clamp(fr, d);
    if (c.x == d.x && c.y == d.y && c.z == d.z && c.w == d.w)
        return prop;
    ab_v3 nb = ab_quat_rotate(par, ab_quat_rotate(c, fr->bone));
    return ab_v3_sub(fc, ab_v3_scale(nb, l));
}

/* Unit direction (to 1e-8 on the fast path) from P[i] toward `want`; when
 * they coincide, the bone's current direction, then its input one. */
static inline __attribute__((always_inline)) ab_v3 aim_dir(const ab_fabrik_plan *p, int i, int c,
                                                           ab_v3 want)
{
    ab_v3 d = ab_v3_sub(want, p->P[i]);
    double d2 = ab_v3_len2(d);
    if (d2 > EPS2)
        return ab_v3_scale(d, ab_div_sqrt(1.0, d2, p->fast));
    if (p->len[c] > 0)
        return ab_v3_scale(ab_v3_sub(p->P[c], p->P[i]), 1.0 / p->len[c]);
    return p->Din[i];
}

/* A chain: nodes start..end-1, each the child of the one before; the
 * forward pass of FW_ONE below, in a tight loop. `limited` is a constant at
 * each call (see forward_pass). */
static inline __attribute__((always_inline)) void forward_chain(fab_run *r, const fab_group *g,
                                                                bool limited)
{
    ab_fabrik_plan *p = r->p;
    const bool fast = p->fast;
    ab_v3 *P = p->P, *F = p->F;
    const double *len = p->len;
    ab_v3 f = F[g->end - 1] = p->Tf[g->end - 1];
    for (int i = g->end - 2; i > g->start; i--) {
        ab_v3 d = ab_v3_sub(P[i], f), fc = f;
        double d2 = ab_v3_len2(d), l = len[i + 1];
        if (d2 > EPS2)
            f = ab_v3_add(f, ab_v3_scale(d, ab_div_sqrt(l, d2, fast)));
        else if (l > 0)
            f = ab_v3_add(f, ab_v3_sub(P[i], P[i + 1]));
        if (limited && p->nodes[i].fw_limit && l > 0)
            f = limit_forward(r, i, fc, d2 > EPS2 ? ab_v3_scale(d, -1.0) : ab_v3_sub(P[i + 1], P[i]),
                              f, l);
        F[i] = f;
    }
}

static void backward_chain(ab_fabrik_plan *p, const fab_group *g)
{
    const bool fast = p->fast;
    ab_v3 *P = p->P, *F = p->F;
    const double *len = p->len;
    ab_v3 q = P[g->start];
    for (int i = g->start; i < g->end - 1; i++) {
        ab_v3 d = ab_v3_sub(F[i + 1], q);
        double d2 = ab_v3_len2(d), l = len[i + 1];
        if (d2 > EPS2) {
            q = ab_v3_add(q, ab_v3_scale(d, ab_div_sqrt(l, d2, fast)));
        } else {
            q = ab_v3_add(q, ab_v3_scale(aim_dir(p, i, i + 1, P[i + 1]), l));
        }
        P[i + 1] = q;
    }
}

/* The forward pass of a group that is not one chain; `limited` (a
 * constant at each call) as for forward_chain. */
static inline __attribute__((always_inline)) void forward_tree(fab_run *r, const fab_group *g,
                                                               bool limited)
{
    ab_fabrik_plan *p = r->p;
    const bool fast = p->fast;
    const fab_node *nodes = p->nodes;
    ab_v3 *P = p->P, *F = p->F;
    /* the anchor, highest of all, comes last and stays */
    for (int o = g->start; o < g->end - 1; o++) {
        int i = p->fw_order[o];
        const fab_node *nd = &nodes[i];
        ab_v3 prop;
        double ws;
        if (nd->fw == FW_LEAF) {
            F[i] = p->Tf[i];
            continue;
        }
        if (nd->fw == FW_ONE) {
            /* The joint is drawn toward where it was, at its bone's length
             * from its child. */
            int c = nd->kid;
            ab_v3 d = ab_v3_sub(P[i], F[c]);
            double d2 = ab_v3_len2(d), l = p->len[c];
            if (d2 > EPS2)
                prop = ab_v3_add(F[c], ab_v3_scale(d, ab_div_sqrt(l, d2, fast)));
            else if (l > 0)
                prop = ab_v3_add(F[c], ab_v3_sub(P[i], P[c]));
            else
                prop = F[c];
            if (limited && nd->fw_limit && l > 0)
                prop = limit_forward(r, i, F[c], d2 > EPS2 ? ab_v3_scale(d, -1.0) : ab_v3_sub(P[c], P[i]),
                                     prop, l);
            ws = p->W[c];
        } else {
            /* Each child chain proposes where the sub-base would be if the
             * body kept its rotation; the sub-base takes their weighted
             * centroid. */
            ab_v3 sum = zero3;
            ws = 0.0;
            for (int k = 0; k < nd->nkids; k++) {
                int c = p->kids[nd->kid0 + k];
                ab_v3 q = ab_v3_sub(F[c], p->Bm[c]);
                sum = ab_v3_add(sum, ab_v3_scale(q, p->W[c]));
                ws += p->W[c];
            }
            prop = ab_v3_scale(sum, 1.0 / ws);
        }
        if (nd->own) {
            double tw = p->Tw[i];
            F[i] = ab_v3_scale(ab_v3_add(ab_v3_scale(prop, ws), ab_v3_scale(p->Tf[i], tw)),
                               1.0 / (ws + tw));
        } else {
            F[i] = prop;
        }
    }
}

/* The limits' forward-pass code (limit_forward, inline) is compiled only
 * into the limited versions of the two loops: in the free ones it cost the
 * free humanoid 2-6% (A/B, 50,000 solves). */
static void forward_pass(fab_run *r, const fab_group *g)
{
    if (g->chain) {
        if (g->fw_limits)
            forward_chain(r, g, true);
        else
            forward_chain(r, g, false);
    } else if (g->fw_limits) {
        forward_tree(r, g, true);
    } else {
        forward_tree(r, g, false);
    }
}

/* Node i with one child c: the bone laid toward c's forward position (or
 * where c's pole puts it); when i is tracked, its rotation kept current,
 * with the twist a hinged child needs, and limited. */
static __attribute__((noinline)) void backward_one(fab_run *r, int i)
{
    ab_fabrik_plan *p = r->p;
    const fab_node *nd = &p->nodes[i];
    ab_v3 *P = p->P, *F = p->F;
    int c = nd->kid;
    ab_v3 want = p->nodes[c].pole >= 0 ? pole_aim(r, i, c) : F[c];
    ab_v3 dir = aim_dir(p, i, c, want);
    if (!nd->track) {
        P[c] = ab_v3_add(P[i], ab_v3_scale(dir, p->len[c]));
        return;
    }
    bool changed = false;
    ab_quat q;
    if (nd->limit >= 0 && p->frames[nd->limit].type == AB_LIMIT_HINGE &&
        hinge_direct(r, i, dir, &q)) {
        changed = true;
    } else {
        q = p->len[c] > 0 ? ab_quat_mul(turn(p->Din[i], dir, p->fast), p->Rin[i])
                          : keep_local(r, i);
        if (nd->hinge_kid && p->len[c] > 0)
            q = hinge_twist(r, i, c, q, dir);
        if (nd->limit >= 0)
            q = apply_limit(r, i, q, &changed, p->fast);
    }
    p->R[i] = q;
    P[c] = changed ? ab_v3_add(P[i], ab_quat_rotate(q, p->B[c]))
                   : ab_v3_add(P[i], ab_v3_scale(dir, p->len[c]));
}

/* Whether the second of two hinge angles (unit (cos, sin)) comes first:
 * the nearer the last pass's angle (lc, ls), and on a near tie (that
 * angle straight, the range bending either way) the positive one, by a
 * fixed rule, so that rounding does not choose the bend. */
static inline bool limb_second_first(double ang[2][2], double lc, double ls)
{
    double d0 = ang[0][0] * lc + ang[0][1] * ls, d1 = ang[1][0] * lc + ang[1][1] * ls;
    return fabs(d1 - d0) > 1e-6 ? d1 > d0 : ang[1][1] > ang[0][1];
}

/* The hinge angles for a limb (see backward_limb) that put its end at the
 * squared distance t2 from the upper joint, each as a unit (cos, sin),
 * written to ang in the order to try them: those within the hinge's range
 * (limb_second_first orders two); when none is within
 * range (or the distance is out of reach), the range end that comes
 * nearer. Returns how many (1 or 2). */
static inline __attribute__((always_inline)) int limb_angles(const ab_limit_frame *fr, double K,
                                                              double A, double B, double t2,
                                                              double lc, double ls, bool fast,
                                                              double ang[2][2])
{
    /* |v|^2 = K + A cos + B sin = t2: cos(theta - phi0) = m / rho with
     * (A, B) = rho (cos phi0, sin phi0) */
    double m = t2 - K, rho2 = A * A + B * B;
    double cand[2][2];
    int nc;
    if (m * m >= rho2) {
        double k = (m >= 0 ? 1.0 : -1.0) * ab_div_sqrt(1.0, rho2, fast);
        cand[0][0] = A * k, cand[0][1] = B * k, nc = 1;
    } else {
        double S = sqrt(rho2 - m * m), k = 1.0 / rho2;
        cand[0][0] = (A * m - B * S) * k, cand[0][1] = (B * m + A * S) * k;
        cand[1][0] = (A * m + B * S) * k, cand[1][1] = (B * m - A * S) * k;
        nc = 2;
    }
    int n = 0;
    for (int j = 0; j < nc; j++)
        if (ab_limit_hinge_side(fr, cand[j][0], cand[j][1]) == 0) {
            ang[n][0] = cand[j][0];
            ang[n][1] = cand[j][1];
            n++;
        }
    if (n == 2 && limb_second_first(ang, lc, ls)) {
        double c0 = ang[0][0], s0 = ang[0][1];
        ang[0][0] = ang[1][0], ang[0][1] = ang[1][1];
        ang[1][0] = c0, ang[1][1] = s0;
    }
    if (n)
        return n;
    /* none within range: the range end whose reach is nearer t2 */
    double dmin = fabs(K + A * fr->ce_min + B * fr->se_min - t2);
    double dmax = fabs(K + A * fr->ce_max + B * fr->se_max - t2);
    bool lo = dmin <= dmax;
    ang[0][0] = lo ? fr->ce_min : fr->ce_max;
    ang[0][1] = lo ? fr->se_min : fr->se_max;
    return 1;
}

/* How far (the sine of its angle) a limb's upper bone must lie off the
 * line to its end for the pole to choose its plane wholly (limb_aim): a
 * knee bent about 12 degrees; less bent, the pole's turn fades in. */
#define POLE_BENT 0.1

/* Node i's rotation (unlimited) that aims the limb of hinge angle (co, si)
 * along t (t2 = |t|^2): the minimal turn from its rotation of the last
 * pass (the input's, at first), so that a twist its limit imposed stays;
 * false when the limb has no length. */
static inline __attribute__((always_inline)) bool limb_aim(const fab_run *r, int i,
                                                            const ab_limit_frame *fr, ab_v3 t,
                                                            double t2, double co, double si,
                                                            ab_quat *q)
{
    const ab_fabrik_plan *p = r->p;
    int c = p->nodes[i].kid, d = p->nodes[c].kid;
    double il = p->limbL[i], ld = p->len[d] * il;
    double rc = ld * fr->reach * co, rs = ld * fr->reach * si, la = ld * fr->lean;
    ab_v3 bc = ab_v3_scale(p->B[c], il);
    ab_v3 v = {bc.x + la * fr->axis.x + rc * fr->u0.x + rs * fr->w0.x,
               bc.y + la * fr->axis.y + rc * fr->u0.y + rs * fr->w0.y,
               bc.z + la * fr->axis.z + rc * fr->u0.z + rs * fr->w0.z};
    double v2 = ab_v3_len2(v);
    if (!(v2 > 1e-24))
        return false;
    ab_v3 a = ab_v3_scale(ab_quat_rotate(p->R[i], v), ab_div_sqrt(1.0, v2, p->fast));
    ab_v3 b = ab_v3_scale(t, ab_div_sqrt(1.0, t2, p->fast));
    ab_quat qa = ab_quat_mul(turn(a, b, p->fast), p->R[i]);
    if (p->nodes[c].pole >= 0) {
        /* a pole on the hinged joint: the turn about the limb's line that
         * puts that joint in the pole's half-plane (a pole on the line
         * leaves the plane where it is). Nearly straight, the joint's side
         * of the line says little (a knee straightening past its straight
         * angle crosses it), and the turn fades out with the bend: as a
         * knee straightened and bent back by 2 degrees the thigh turned 75
         * degrees about the leg in a frame to bring it round again. */
        ab_v3 e = ab_quat_rotate(qa, p->B[c]);
        ab_v3 f = ab_v3_sub(r->job->poles[p->nodes[c].pole].target, p->P[i]);
        ab_v3 ep = ab_v3_sub(e, ab_v3_scale(b, ab_v3_dot(e, b)));
        ab_v3 fp = ab_v3_sub(f, ab_v3_scale(b, ab_v3_dot(f, b)));
        double e2 = ab_v3_len2(ep), f2 = ab_v3_len2(fp), el2 = ab_v3_len2(e);
        if (e2 > 1e-18 * el2 && f2 > 1e-18 * ab_v3_len2(f) && e2 > EPS2 && f2 > EPS2) {
            ab_quat swivel = turn(ab_v3_scale(ep, ab_div_sqrt(1.0, e2, p->fast)),
                                  ab_v3_scale(fp, ab_div_sqrt(1.0, f2, p->fast)), p->fast);
            double x2 = e2 / (POLE_BENT * POLE_BENT * el2);
            if (x2 < 1.0) {
                double x = sqrt(x2);
                swivel = ab_quat_slerp(ab_quat_identity(), swivel, x2 * (3.0 - 2.0 * x));
            }
            qa = ab_quat_mul(swivel, qa);
        }
    }
    *q = qa;
    return true;
}

/* Swivel steps (radians) and how many each way, then bisection steps:
 * limb_swivel's search. */
#define SWIVEL_STEP (AB_PI / 6)
#define SWIVEL_STEPS 6
#define SWIVEL_REFINE 6

/* Whether node i's limit allows model rotation q: the limit's quick test
 * first (ab_limit_inside: certainly allowed, without trig), then as
 * apply_limit finds. */
static inline bool limit_allows(const fab_run *r, int i, ab_quat q)
{
    const ab_fabrik_plan *p = r->p;
    const fab_node *nd = &p->nodes[i];
    ab_quat d = ab_quat_mul(ab_quat_conj(parent_rot(r, i)), q);
    if (!nd->rest_id)
        d = ab_quat_mul(d, ab_quat_conj(p->skel->joints[nd->joint].rest_rot));
    if (ab_limit_inside(&p->frames[nd->limit], d))
        return true;
    bool changed;
    apply_limit(r, i, q, &changed, p->fast);
    return !changed;
}

/* Node i's aim q (limb_aim) of a limb whose end lies along unit b from i,
 * and which i's limit moves: the end stays where q puts it for any turn of
 * the limb about b (its swivel), so the swivel nearest q's that the limit
 * allows is searched, out both ways in SWIVEL_STEP steps, the nearer
 * first, then narrowed toward q's by bisection. For limbs with a pole
 * (backward_limb): the pole's swivel is a preference, and where the limit
 * does not allow it the limb's end missed its target pass after pass
 * (0.17 to 0.23 off targets the limits allow); it now meets the pole as
 * nearly as the limit allows. Each step takes the exact test where the
 * quick one cannot tell: searched by the quick test alone first (an
 * elliptical cone's quick test is its smaller half-angle), a swivel it
 * allowed far out won over a nearer one it could not tell, and as the
 * pole's own came within the quick test the elbow of a hand reaching for
 * a wall swung 35 degrees about the arm in a frame. Without a pole the aim
 * is the minimal turn from the last pass and the passes move it on:
 * searching there too gained 0.4% of the limited humanoid's sets and cost
 * 2-3% (bench_fabrik). False when no swivel is found. */
static __attribute__((noinline)) bool limb_swivel(const fab_run *r, int i, ab_v3 b, ab_quat q,
                                                 ab_quat *out)
{
    const bool fast = r->p->fast;
    /* a step each way, its sine and cosine constants: no trig per step */
    const double hs = sin(0.5 * SWIVEL_STEP), hc = cos(0.5 * SWIVEL_STEP);
    const ab_quat step[2] = {{-b.x * hs, -b.y * hs, -b.z * hs, hc}, {b.x * hs, b.y * hs, b.z * hs, hc}};
    ab_quat at[2] = {q, q};
    for (int k = 1; k <= SWIVEL_STEPS; k++) {
        for (int side = 0; side < 2; side++) {
            ab_quat t = at[side] = norm_pass(ab_quat_mul(step[side], at[side]), fast);
            if (!limit_allows(r, i, t))
                continue;
            /* allowed at hi, not at lo: the boundary lies between */
            double sgn = side ? 1.0 : -1.0, hi = sgn * k * SWIVEL_STEP, lo = hi - sgn * SWIVEL_STEP;
            for (int n = 0; n < SWIVEL_REFINE; n++) {
                double mid = 0.5 * (lo + hi);
                ab_quat m = norm_pass(ab_quat_mul(ab_quat_axis_angle(b, mid), q), fast);
                if (limit_allows(r, i, m)) {
                    hi = mid;
                    t = m;
                } else {
                    lo = mid;
                }
            }
            *out = t;
            return true;
        }
    }
    return false;
}

/* Node i, its hinged child c and c's child d, solved as one limb: the
 * hinge angle is one that puts d at its forward position's distance from
 * i (the triangle of the two bones), and i turns (limb_aim) to aim the
 * limb there, so that d lands on its forward position in one pass. Of two
 * such angles, the first whose aim i's limit allows. When i's limit moves
 * it under every angle, c aims from where it is, as backward_one does.
 * This replaces hinge_twist and hinge_direct there: A/B over bench_fabrik
 * --limits, humanoid with hands and feet, 9.00 -> 6.71 mean iterations,
 * 96.8% -> 97.5% of the sets reached, 11.7 -> 8.4 us a solve. */
static inline __attribute__((always_inline)) void backward_limb(fab_run *r, int i)
{
    ab_fabrik_plan *p = r->p;
    const fab_node *nd = &p->nodes[i];
    ab_v3 *P = p->P;
    int c = nd->kid, d = p->nodes[c].kid;
    const ab_limit_frame *fr = &p->frames[p->nodes[c].limit];
    const bool fast = p->fast;
    /* in units of the limb's length (limb_setup) */
    ab_v3 t = ab_v3_scale(ab_v3_sub(p->F[d], P[i]), p->limbL[i]);
    double t2 = ab_v3_len2(t), A = p->limbA[i], B = p->limbB[i], K = p->limbK[i];
    double ang[2][2];
    int n = 0;
    if (t2 > 1e-24 && A * A + B * B > 1e-24) {
        n = limb_angles(fr, K, A, B, t2, p->limbC[c], p->limbS[c], fast, ang);
    } else if (t2 > 1e-24) {
        /* the distance does not depend on the hinge (the upper bone has no
         * length, or lies along the hinge's axis): the angle of the last
         * pass, within range, and the upper joint aims the limb */
        double lc = p->limbC[c], ls = p->limbS[c];
        int side = ab_limit_hinge_side(fr, lc, ls);
        ang[0][0] = side < 0 ? fr->ce_min : side > 0 ? fr->ce_max : lc;
        ang[0][1] = side < 0 ? fr->se_min : side > 0 ? fr->se_max : ls;
        n = 1;
    }
    ab_quat q = {0, 0, 0, 1}, q0 = q;
    bool changed = true;
    int k = 0, got = 0;
    for (; k < n && changed; k++) {
        if (!limb_aim(r, i, fr, t, t2, ang[k][0], ang[k][1], &q))
            break;
        if (!got++)
            q0 = q;
        changed = false;
        if (nd->limit >= 0)
            q = apply_limit(r, i, q, &changed, fast);
    }
    if (!got) {
        backward_one(r, i);
        backward_one(r, c);
        return;
    }
    if (changed) {
        /* every aim was limited: under a pole, the nearest swivel of an
         * aim that the limit allows (limb_swivel) */
        ab_v3 b = ab_v3_scale(t, ab_div_sqrt(1.0, t2, fast));
        for (k = 0; k < got && changed && p->nodes[c].pole >= 0; k++) {
            ab_quat a = k == 0 ? q0 : q;
            if (k > 0 && !limb_aim(r, i, fr, t, t2, ang[k][0], ang[k][1], &a))
                break;
            if (limb_swivel(r, i, b, a, &q))
                changed = false;
        }
    }
    if (changed) {
        /* no swivel is allowed: the first aim, limited, and c from there */
        if (got > 1 && nd->limit >= 0)
            q = apply_limit(r, i, q0, &changed, fast);
        p->R[i] = q;
        P[c] = ab_v3_add(P[i], ab_quat_rotate(q, p->B[c]));
        backward_one(r, c);
        return;
    }
    double co = ang[k - 1][0], si = ang[k - 1][1];
    p->R[i] = q;
    P[c] = ab_v3_add(P[i], ab_quat_rotate(q, p->B[c]));
    ab_quat qc = ab_quat_mul(q, ab_limit_hinge_rot(fr, co, si, 1.0, fast));
    if (!p->nodes[c].rest_id)
        qc = ab_quat_mul(qc, p->skel->joints[p->nodes[c].joint].rest_rot);
    p->R[c] = qc;
    P[d] = ab_v3_add(P[c], ab_quat_rotate(qc, p->B[d]));
    p->limbC[c] = co;
    p->limbS[c] = si;
}

static void backward_pass(fab_run *r, const fab_group *g)
{
    ab_fabrik_plan *p = r->p;
    const bool fast = p->fast;
    const fab_node *nodes = p->nodes;
    ab_v3 *P = p->P, *F = p->F;
    if (g->plain) {
        backward_chain(p, g);
        return;
    }
    for (int o = g->start; o < g->end; o++) {
        int i = p->bw_order[o];
        const fab_node *nd = &nodes[i];
        switch (nd->bw) {
        case BW_LEAF:
            break;
        case BW_FAST: {
            int c = nd->kid;
            ab_v3 d = ab_v3_sub(F[c], P[i]);
            double d2 = ab_v3_len2(d), l = p->len[c];
            if (d2 > EPS2) {
                P[c] = ab_v3_add(P[i], ab_v3_scale(d, ab_div_sqrt(l, d2, fast)));
            } else {
                P[c] = ab_v3_add(P[i], ab_v3_scale(aim_dir(p, i, c, P[c]), l));
            }
            break;
        }
        case BW_ONE:
            backward_one(r, i);
            break;
        case BW_LIMB:
            backward_limb(r, i);
            break;
        case BW_DONE:
            break;
        default: { /* BW_MULTI: the rigid body's best-fit rotation */
            int m = nd->nkids;
            for (int k = 0; k < m; k++) {
                int c = p->kids[nd->kid0 + k];
                p->fa[k] = p->Bm[c];
                p->fv[k] = ab_v3_sub(F[c], P[i]);
                p->fw[k] = p->W[c];
            }
            ab_quat dq = ab_rotfit_tol(p->fa, p->fv, p->fw, m, FIT_STEP_TOL);
            /* exact: the children's positions come from it, a rigid body */
            ab_quat q = ab_quat_norm(ab_quat_mul(dq, p->R[i]));
            bool changed = false;
            if (nd->limit >= 0)
                q = apply_limit(r, i, q, &changed, false);
            p->R[i] = q;
            for (int k = 0; k < m; k++) {
                int c = p->kids[nd->kid0 + k];
                p->Bm[c] = ab_quat_rotate(q, p->B[c]);
                P[c] = ab_v3_add(P[i], p->Bm[c]);
            }
            break;
        }
        }
    }
}

/* Weight of effector e in the pulls and in the summed error. */
static inline double eff_weight(const ab_fabrik_effector *f)
{
    return f->weight > 0 ? f->weight : 1.0;
}

/* Errors of the group's effectors; returns their summed error (each
 * weighted by its weight over the group's largest: the plain sum, bit for
 * bit, when the weights are equal), sets *all when every one is within
 * tolerance. */
static double group_errors(fab_run *r, const fab_group *g, bool *all)
{
    ab_fabrik_plan *p = r->p;
    const ab_fabrik_effector *eff = r->job->effectors;
    double sum = 0.0;
    bool ok = true;
    for (int k = 0; k < g->neff; k++) {
        int e = p->geff[g->eff0 + k];
        double d = ab_v3_dist(p->P[p->eff_node[e]], eff[e].target);
        p->err[e] = d;
        sum += p->rw[e] * d;
        ok = ok && d <= r->tol;
    }
    *all = ok;
    return sum;
}

/* Effector acceleration. FABRIK converges linearly, and slowly when a chain
 * is nearly straight (its end answers a pull along the chain far less than
 * one across it) or when sub-bases average their children's pulls. The
 * group keeps an inverse Broyden estimate H of how its effector joints'
 * positions (stacked) answer the points their forward pass
 * aims at (aim - before -> after - before), and the next forward pass aims
 * at before + H (target - before): a secant step on the aim, so the chains
 * land on the real targets. H = h0 I + sum U_j D_j^T is kept as its updates
 * (ACCEL_PAIRS at most, then it restarts). The step is kept within
 * (1 + trust) times the remaining error; H restarts as the identity (plain
 * FABRIK) after an iteration that makes no progress, and trust shrinks each
 * time.
 *
 * The first iteration has no secant to go by. A free chain (no limits or
 * poles) inside its reach answers the first pull with less than the pull:
 * the backward pass takes back what the anchor was dragged, most along the
 * chain, so its first aim lies FIRST_AIM times the error from the end
 * (measured on 4- and 10-bone chains from straight and from bent starts:
 * 1.5 cuts the 10-bone chain's iterations by 7-16% and leaves the 4-bone
 * chain's alone; limited chains and sub-bases do worse with it, so they
 * aim at the target). It counts as an accelerated step: if it makes no
 * progress the solve goes on plain. */
#define ACCEL_TRUST 30.0
/* Plain steps in a row that gain nothing, from the best iterate on, before
 * a solve ends: plain FABRIK with several effectors does not lower the
 * summed error every step (one effector gains what another loses), and
 * one such step had ended solves that plain steps reach in a few dozen
 * (five effectors, 25 tolerances off at 14 iterations whatever the cap;
 * reached in 38 with 4). bench_fabrik: within 0.08 of the mean iterations. */
#define PLAIN_PATIENCE 4
#define FIRST_AIM 1.5
/* A group whose anchor is a sub-base (a hip with legs and a spine) and
 * that has no poles starts H as ACCEL_BODY_H0 I rather than I:
 * the anchor stays, but its rotation is the compromise of all its child
 * chains, so each effector answers a pull with less than the pull (the
 * other chains turn the body back). Measured on the humanoid with hands
 * and feet and with all five effectors (bench_fabrik's 1000 target sets,
 * which depend on the cases run before, and a 4000-set run): 1.10-1.20
 * cut their mean iterations by 3-5%, 1.16 the most (--only humanoid:
 * 7.50 -> 7.22 and 10.52 -> 10.04; every case: 7.55 -> 7.29 and
 * 10.46 -> 10.01) with no target set fewer reached (1.10-1.15 lost one
 * of the five-effector sets). Where the anchor
 * is not a sub-base (both hands; hands and head) the scale made both
 * hands slower and lost target sets, so those groups start from I. With
 * limits the same holds (bench_fabrik --limits, hands and feet and all
 * five, 1000 / 5000 / 10000 sets: mean iterations 6.75 / 6.85 / 6.89 ->
 * 6.66 / 6.81 / 6.82 and 11.42 / 11.35 / 11.34 -> 11.04 / 11.09 / 11.06,
 * reached 97.6 / 97.9 / 97.5 -> 97.5 / 98.1 / 97.7% and 86.6 / 86.2 /
 * 87.1 -> 88.1 / 88.2 / 88.5%; 1.10 and 1.20 gained less). After a step
 * without progress H restarts as I. */
#define ACCEL_BODY_H0 1.16

/* Restarts H as the identity; the next forward pass aims `aim` times the
 * error past each effector joint (1: at the target). */
static void accel_reset(ab_fabrik_plan *p, const fab_group *g, double aim)
{
    p->nbr = 0;
    p->h0 = 1.0;
    for (int k = 0; k < 9; k++)
        p->H3[k] = k % 4 == 0 ? 1.0 : 0.0;
    for (int k = 0; k < g->nown; k++) {
        int i = p->own_nodes[g->own0 + k];
        p->E[i] = p->P[i];
        p->Tf[i] = aim == 1.0 ? p->T[i]
                              : ab_v3_add(p->P[i], ab_v3_scale(ab_v3_sub(p->T[i], p->P[i]), aim));
    }
}

/* y = H x and z = H w, vectors of m points, in one sweep over the pairs. */
static void accel_apply2(const ab_fabrik_plan *p, int m, const ab_v3 *x, ab_v3 *y,
                         const ab_v3 *w, ab_v3 *z)
{
    double h0 = p->h0;
    for (int k = 0; k < m; k++) {
        y[k] = ab_v3_scale(x[k], h0);
        z[k] = ab_v3_scale(w[k], h0);
    }
    for (int j = 0; j < p->nbr; j++) {
        const ab_v3 *u = p->U + (size_t)j * m, *d = p->D + (size_t)j * m;
        double s = 0.0, t = 0.0;
        for (int k = 0; k < m; k++) {
            s += ab_v3_dot(d[k], x[k]);
            t += ab_v3_dot(d[k], w[k]);
        }
        for (int k = 0; k < m; k++) {
            y[k] = ab_v3_add(y[k], ab_v3_scale(u[k], s));
            z[k] = ab_v3_add(z[k], ab_v3_scale(u[k], t));
        }
    }
}

static ab_v3 mat3_apply(const double *H, ab_v3 v)
{
    return (ab_v3){H[0] * v.x + H[1] * v.y + H[2] * v.z, H[3] * v.x + H[4] * v.y + H[5] * v.z,
                   H[6] * v.x + H[7] * v.y + H[8] * v.z};
}

/* One effector: the same update on a 3x3 H held whole. */
static void accel_update1(ab_fabrik_plan *p, int i, double trust)
{
    double *H = p->H3;
    ab_v3 de = ab_v3_sub(p->P[i], p->E[i]);
    double dd = ab_v3_len2(de);
    if (dd > EPS2) {
        ab_v3 u = ab_v3_scale(ab_v3_sub(ab_v3_sub(p->Tf[i], p->E[i]), mat3_apply(H, de)), 1.0 / dd);
        H[0] += u.x * de.x, H[1] += u.x * de.y, H[2] += u.x * de.z;
        H[3] += u.y * de.x, H[4] += u.y * de.y, H[5] += u.y * de.z;
        H[6] += u.z * de.x, H[7] += u.z * de.y, H[8] += u.z * de.z;
    }
    ab_v3 res = ab_v3_sub(p->T[i], p->P[i]);
    ab_v3 step = mat3_apply(H, res);
    double sl = ab_v3_len2(step), cap2 = (1.0 + trust) * (1.0 + trust) * ab_v3_len2(res);
    if (!(sl <= cap2))
        step = sl > 0 && isfinite(sl) ? ab_v3_scale(step, sqrt(cap2 / sl)) : res;
    p->E[i] = p->P[i];
    p->Tf[i] = ab_v3_add(p->P[i], step);
}

static void accel_update(ab_fabrik_plan *p, const fab_group *g, double trust)
{
    int m = g->nown;
    if (m == 1) {
        accel_update1(p, p->own_nodes[g->own0], trust);
        return;
    }
    ab_v3 *df = p->vdf, *de = p->vde, *res = p->vres, *st = p->vstep, *hde = p->vhde;
    const int *own = p->own_nodes + g->own0;
    double dd = 0.0, rr = 0.0;
    for (int k = 0; k < m; k++) {
        int i = own[k];
        df[k] = ab_v3_sub(p->Tf[i], p->E[i]);
        de[k] = ab_v3_sub(p->P[i], p->E[i]);
        res[k] = ab_v3_sub(p->T[i], p->P[i]);
        dd += ab_v3_len2(de[k]);
        rr += ab_v3_len2(res[k]);
    }
    /* H de and H res with the pairs held; a new pair adds u (d . res) to
     * the latter (as it would come last in the sum) */
    if (dd > EPS2 && p->nbr == ACCEL_PAIRS)
        p->nbr = 0;
    accel_apply2(p, m, res, st, de, hde);
    if (dd > EPS2) {
        /* H += (df - H de) de^T / (de . de) */
        ab_v3 *u = p->U + (size_t)p->nbr * m, *d = p->D + (size_t)p->nbr * m;
        double inv = 1.0 / dd, t = 0.0;
        for (int k = 0; k < m; k++) {
            u[k] = ab_v3_sub(df[k], hde[k]);
            d[k] = ab_v3_scale(de[k], inv);
            t += ab_v3_dot(d[k], res[k]);
        }
        for (int k = 0; k < m; k++)
            st[k] = ab_v3_add(st[k], ab_v3_scale(u[k], t));
        p->nbr++;
    }
    double sl = 0.0;
    for (int k = 0; k < m; k++)
        sl += ab_v3_len2(st[k]);
    double cap2 = (1.0 + trust) * (1.0 + trust) * rr, f = 1.0;
    if (!(sl <= cap2))
        f = sl > 0 && isfinite(sl) ? sqrt(cap2 / sl) : 0.0;
    for (int k = 0; k < m; k++) {
        int i = own[k];
        ab_v3 step = f > 0 ? ab_v3_scale(st[k], f) : res[k];
        p->E[i] = p->P[i];
        p->Tf[i] = ab_v3_add(p->P[i], step);
    }
}

static void fk_joint(fab_run *r, int j)
{
    const ab_fabrik_plan *p = r->p;
    int pj = p->skel->joints[j].parent;
    if (pj >= 0)
        p->model[j] = ab_xform_mul(p->model[pj], r->pose[j]);
    else
        p->model[j] = r->job->root ? ab_xform_mul(*r->job->root, r->pose[j]) : r->pose[j];
}

/* The model rotation effector node i (a leaf of group g) is given: the
 * orientation of its first effector that has one, limited; false when none
 * has one. Its parent's rotation must be final. */
static bool leaf_orient(const fab_run *r, const fab_group *g, int i, ab_quat *out)
{
    const ab_fabrik_plan *p = r->p;
    const ab_fabrik_effector *eff = r->job->effectors;
    for (int k = 0; k < g->neff; k++) {
        int e = p->geff[g->eff0 + k];
        if (p->eff_node[e] != i || !eff[e].has_orient)
            continue;
        ab_quat q = ab_quat_norm(eff[e].orient);
        if (p->nodes[i].limit >= 0 && p->frames) { /* a limit implies frames */
            bool changed;
            q = apply_limit(r, i, q, &changed, false);
        }
        *out = q;
        return true;
    }
    return false;
}

/* A group whose positions need nothing: only the orientations its end
 * effectors ask for (every other joint keeps its input, bit for bit). */
static void orient_only(fab_run *r, const fab_group *g)
{
    ab_fabrik_plan *p = r->p;
    for (int k = 0; k < g->nown; k++) {
        int i = p->own_nodes[g->own0 + k];
        if (p->nodes[i].nkids != 0 || !leaf_orient(r, g, i, &p->R[i]))
            continue;
        int j = p->nodes[i].joint;
        r->job->out_pose[j].r = ab_quat_mul(ab_quat_conj(parent_rot(r, i)), p->R[i]);
        p->model[j].r = p->R[i];
    }
}

/* The group's iterate: what the passes read and finish_group uses. */
static void iterate_copy(ab_fabrik_plan *p, const fab_group *g, bool save)
{
    size_t n = (size_t)(g->end - g->start);
    ab_v3 *P = p->P + g->start, *Bm = p->Bm + g->start, *Pb = p->Pbest + g->start,
          *Bmb = p->Bmbest + g->start;
    ab_quat *R = p->R + g->start, *Rb = p->Rbest + g->start;
    /* a plain chain's passes keep neither R nor Bm */
    if (save) {
        memcpy(Pb, P, n * sizeof *P);
        if (!g->plain) {
            memcpy(Rb, R, n * sizeof *R);
            memcpy(Bmb, Bm, n * sizeof *Bm);
        }
    } else {
        memcpy(P, Pb, n * sizeof *P);
        if (!g->plain) {
            memcpy(R, Rb, n * sizeof *R);
            memcpy(Bm, Bmb, n * sizeof *Bm);
        }
    }
}

/* Final rotations of the group's nodes, output local rotations, and the
 * solved model transforms for groups below. */
static void finish_group(fab_run *r, const fab_group *g)
{
    ab_fabrik_plan *p = r->p;
    const ab_fabrik_job *job = r->job;
    for (int i = g->start; i < g->end; i++) {
        const fab_node *nd = &p->nodes[i];
        /* keep: the joint keeps its input local rotation, bit for bit */
        bool keep = false;
        if (nd->nkids == 1 && !nd->track) {
            int c = nd->kid;
            if (p->len[c] > 0) {
                /* P[c] sits at the bone's length from P[i] */
                ab_v3 dir = ab_v3_scale(ab_v3_sub(p->P[c], p->P[i]), p->ilen[c]);
                p->R[i] = ab_quat_mul(turn(p->Din[i], dir, false), p->Rin[i]);
            } else {
                p->R[i] = keep_local(r, i);
                keep = true;
            }
        } else if (nd->nkids == 0) {
            if (!leaf_orient(r, g, i, &p->R[i])) {
                p->R[i] = keep_local(r, i);
                keep = true;
            }
        } else if (nd->nkids == 1) {
            /* the rotation the backward pass left (unit to 1e-8 on the
             * fast path: normalised here, once; its children's limits were
             * taken under it); a joint with no bone keeps its own, unless
             * it turns a limb's hinge */
            keep = p->len[nd->kid] == 0 && nd->limit < 0 && nd->bw != BW_LIMB;
            if (p->fast)
                p->R[i] = ab_quat_norm(p->R[i]);
        }
        int j = nd->joint;
        if (!keep)
            job->out_pose[j].r = ab_quat_mul(ab_quat_conj(parent_rot(r, i)), p->R[i]);
        p->model[j].t = p->P[i];
        p->model[j].r = p->R[i];
    }
}

/* Limits a pose may miss by and still count as within them (radians). */
#define LIMIT_SLACK 1e-6

/* Whether every limited joint of the group that the solver turns is
 * within its limit in the input pose (R holds the input's rotations). */
static bool input_within_limits(const fab_run *r, const fab_group *g)
{
    const ab_fabrik_plan *p = r->p;
    for (int i = g->start; i < g->end; i++) {
        const fab_node *nd = &p->nodes[i];
        if (nd->limit < 0 || nd->nkids == 0)
            continue;
        ab_quat d = ab_quat_mul(ab_quat_conj(parent_rot(r, i)), p->R[i]);
        if (!nd->rest_id)
            d = ab_quat_mul(d, ab_quat_conj(p->skel->joints[nd->joint].rest_rot));
        const ab_limit_frame *fr = &p->frames[nd->limit];
        if (!ab_limit_inside(fr, d) && ab_limit_excess(fr, ab_quat_norm(d)) > LIMIT_SLACK)
            return false;
    }
    return true;
}

/* A limb's constants for this run (backward_limb), in units of its length
 * (limbL is the reciprocal; so that squared lengths squared stay finite):
 * with the hinged child c at B[c] in i's frame and c's child d at length
 * ld along lean axis + reach (cos u0 + sin w0) under hinge angle theta, d
 * lies at v(theta) from i with |v|^2 = K + A cos theta + B sin theta. And the
 * hinge angle of the input (its bone square to the axis), the first
 * pass's tie-break. */
static void limb_setup(fab_run *r, int i)
{
    ab_fabrik_plan *p = r->p;
    int c = p->nodes[i].kid, d = p->nodes[c].kid;
    const ab_limit_frame *fr = &p->frames[p->nodes[c].limit];
    double l = p->len[c] + p->len[d], il = l > 0 ? 1.0 / l : 0.0;
    ab_v3 bc = ab_v3_scale(p->B[c], il);
    double ld = p->len[d] * il;
    p->limbL[i] = il;
    p->limbK[i] = ab_v3_len2(bc) + ld * ld + 2.0 * ld * fr->lean * ab_v3_dot(bc, fr->axis);
    p->limbA[i] = 2.0 * ld * fr->reach * ab_v3_dot(bc, fr->u0);
    p->limbB[i] = 2.0 * ld * fr->reach * ab_v3_dot(bc, fr->w0);
    ab_v3 u = ab_quat_rotate(ab_quat_conj(p->Rin[i]), ab_v3_sub(p->P[d], p->P[c]));
    double co = ab_v3_dot(u, fr->u0), si = ab_v3_dot(u, fr->w0), l2 = co * co + si * si;
    double k = l2 > 1e-300 ? 1.0 / sqrt(l2) : 0.0;
    p->limbC[c] = l2 > 1e-300 ? co * k : 1.0;
    p->limbS[c] = si * k;
}

/* A chain lying straight, its target on its line (or all but) and nearer
 * than its reach: every pull of a pass lies along the line, so FABRIK
 * never bends it (a straight leg asked to raise its foot along itself
 * stopped at once, the foot where it was). Such a chain starts its passes
 * bent: each bone turns a tenth of a radian more than the one above it,
 * toward the target's side of the line (or, on the line, some side), so
 * the pulls have a side to pull to. The input stays the best iterate
 * until one beats it. */
static void bend_straight_chain(ab_fabrik_plan *p, const fab_group *g, double reach)
{
    int a = g->start, e = g->end - 1;
    ab_v3 base = p->P[a], u = ab_v3_sub(p->P[e], base);
    double ul = ab_v3_len(u);
    /* a straight chain spans its reach; a bent one falls short of it */
    if (!(ul > 0 && ul >= reach * (1.0 - 1e-9)) || e - a < 2)
        return;
    u = ab_v3_scale(u, 1.0 / ul);
    for (int k = a + 1; k < e; k++) {
        ab_v3 v = ab_v3_sub(p->P[k], base);
        if (!(ab_v3_len(ab_v3_sub(v, ab_v3_scale(u, ab_v3_dot(v, u)))) <= 1e-6 * reach))
            return; /* bent already */
    }
    ab_v3 t = ab_v3_sub(p->T[e], base);
    ab_v3 side = ab_v3_sub(t, ab_v3_scale(u, ab_v3_dot(t, u)));
    double sl = ab_v3_len(side);
    if (sl > 1e-3 * reach)
        return; /* the target pulls to its side */
    side = sl > 1e-9 * reach ? ab_v3_scale(side, 1.0 / sl) : ab_v3_any_perp(u);
    ab_v3 q = base;
    for (int k = a + 1; k <= e; k++) {
        double ang = 0.1 * (k - a - 1);
        q = ab_v3_add(q, ab_v3_scale(ab_v3_add(ab_v3_scale(u, cos(ang)), ab_v3_scale(side, sin(ang))),
                                     p->len[k]));
        p->P[k] = q;
    }
}

/* Un-jamming. A limited solve can stall with the chain's joints parked on
 * their limits: each pass pulls them against the bound they sit on, the
 * clamp puts them back, and the pose the targets need lies elsewhere in
 * the ranges. When such a group stalls, the solve goes on from its best
 * iterate with every joint that lies on a bound turned part of the way
 * back into its range (ab_limit_ease: UNJAM_EASE of the way toward the
 * middle, for bounds within UNJAM_MARGIN radians), the joints below it
 * carried along rigidly, at most UNJAM_TRIES times a solve. The best
 * iterate is kept throughout, so the result is never worse than without. */
#define UNJAM_MARGIN 1e-3
#define UNJAM_EASE 0.8
#define UNJAM_TRIES 2

/* Node i's model rotation in the iterate (as finish_group takes it). */
static ab_quat iterate_rot(const fab_run *r, int i)
{
    const ab_fabrik_plan *p = r->p;
    const fab_node *nd = &p->nodes[i];
    if (nd->track || nd->nkids >= 2)
        return ab_quat_norm(p->R[i]);
    int c = nd->kid;
    if (p->len[c] > 0) {
        ab_v3 dir = ab_v3_norm_or(ab_v3_sub(p->P[c], p->P[i]), p->Din[i]);
        return ab_quat_mul(turn(p->Din[i], dir, false), p->Rin[i]);
    }
    ab_quat par = nd->parent >= 0 ? p->Mold[nd->parent] : parent_rot(r, i);
    return ab_quat_mul(par, r->pose[nd->joint].r);
}

/* The local rotation (rest taken out) of limited node i in the best
 * iterate: a limited joint's rotation and its parent's are kept current. */
static ab_quat best_local(const fab_run *r, int i)
{
    const ab_fabrik_plan *p = r->p;
    const fab_node *nd = &p->nodes[i];
    ab_quat par = nd->parent >= 0 ? p->Rbest[nd->parent] : parent_rot(r, i);
    ab_quat d = ab_quat_mul(ab_quat_conj(par), p->Rbest[i]);
    if (!nd->rest_id)
        d = ab_quat_mul(d, ab_quat_conj(p->skel->joints[nd->joint].rest_rot));
    return ab_quat_norm(d);
}

/* Whether some limited joint of the group lies on a bound in the best
 * iterate (what unjam would ease). */
static bool best_on_bound(const fab_run *r, const fab_group *g)
{
    const ab_fabrik_plan *p = r->p;
    for (int i = g->start; i < g->end; i++) {
        const fab_node *nd = &p->nodes[i];
        ab_quat e;
        if (nd->limit >= 0 && nd->nkids > 0 &&
            ab_limit_ease(&p->frames[nd->limit], best_local(r, i), UNJAM_MARGIN, UNJAM_EASE, &e))
            return true;
    }
    return false;
}

/* Eases the group's joints that lie on a bound of their limits back into
 * range and lays the bones below them anew (forward kinematics from the
 * anchor, every other joint's local rotation kept). False when no joint
 * lies on a bound (nothing changed). */
static bool unjam(fab_run *r, const fab_group *g)
{
    ab_fabrik_plan *p = r->p;
    const ab_skel *s = p->skel;
    for (int i = g->start; i < g->end; i++)
        if (p->nodes[i].nkids > 0)
            p->Mold[i] = iterate_rot(r, i);
    bool eased = false;
    for (int i = g->start; i < g->end; i++) {
        const fab_node *nd = &p->nodes[i];
        if (nd->nkids == 0)
            continue;
        ab_quat above = nd->parent >= 0 ? p->Mold[nd->parent] : parent_rot(r, i);
        ab_quat now = nd->parent >= 0 ? p->R[nd->parent] : above;
        ab_quat local = ab_quat_mul(ab_quat_conj(above), p->Mold[i]);
        if (nd->limit >= 0) {
            ab_quat rest = s->joints[nd->joint].rest_rot;
            ab_quat d = nd->rest_id ? local : ab_quat_mul(local, ab_quat_conj(rest));
            ab_quat e;
            if (ab_limit_ease(&p->frames[nd->limit], ab_quat_norm(d), UNJAM_MARGIN, UNJAM_EASE,
                              &e)) {
                local = nd->rest_id ? e : ab_quat_mul(e, rest);
                eased = true;
            }
        }
        p->R[i] = ab_quat_norm(ab_quat_mul(now, local));
        for (int k = 0; k < nd->nkids; k++) {
            int c = p->kids[nd->kid0 + k];
            p->Bm[c] = ab_quat_rotate(p->R[i], p->B[c]);
            p->P[c] = ab_v3_add(p->P[i], p->Bm[c]);
        }
    }
    return eased;
}

static int solve_group(fab_run *r, int gi)
{
    ab_fabrik_plan *p = r->p;
    const fab_group *g = &p->groups[gi];
    const ab_skel *s = p->skel;
    double reach = 0.0;
    for (int i = g->start; i < g->end; i++) {
        const fab_node *nd = &p->nodes[i];
        int j = nd->joint;
        p->P[i] = p->model[j].t;
        p->R[i] = p->Rin[i] = p->model[j].r;
        if (nd->parent >= 0) {
            ab_v3 b = ab_v3_mul(p->model[s->joints[j].parent].s, r->pose[j].t);
            p->B[i] = b;
            if (b.x != p->Bc[i].x || b.y != p->Bc[i].y || b.z != p->Bc[i].z || !r->p->lens_ok) {
                /* the bone changed since the last run (or there was none) */
                double l = ab_v3_len(b);
                p->len[i] = l;
                p->ilen[i] = l > 0 ? 1.0 / l : 0.0;
                p->Bc[i] = b;
            }
            reach += p->len[i];
        } else {
            p->B[i] = zero3;
            p->len[i] = 0.0;
            p->ilen[i] = 0.0;
        }
    }
    for (int i = g->start; i < g->end; i++)
        if (p->nodes[i].bw == BW_LIMB)
            limb_setup(r, i);
    for (int i = g->start; i < g->end; i++) {
        const fab_node *nd = &p->nodes[i];
        p->Bm[i] = nd->parent >= 0 ? ab_v3_sub(p->P[i], p->P[nd->parent]) : zero3;
        if (nd->nkids >= 1) {
            int c = p->kids[nd->kid0];
            ab_v3 d = ab_v3_sub(p->P[c], p->P[i]);
            p->Din[i] = ab_v3_scale(d, p->ilen[c]);
        } else {
            p->Din[i] = zero3;
        }
    }
    {
        double wmax = 0.0;
        for (int k = 0; k < g->neff; k++)
            wmax = fmax(wmax, eff_weight(&r->job->effectors[p->geff[g->eff0 + k]]));
        for (int k = 0; k < g->neff; k++) {
            int e = p->geff[g->eff0 + k];
            p->rw[e] = eff_weight(&r->job->effectors[e]) / wmax; /* in (0, 1] */
        }
    }
    bool all;
    double best = group_errors(r, g, &all);
    /* An input outside its limits is no answer, however near its targets:
     * it is solved (any limited iterate beats it) */
    bool input_ok = !p->frames || input_within_limits(r, g);
    if (all && input_ok) {
        orient_only(r, g);
        return 0;
    }
    int cap = r->job->iterations ? r->job->iterations : AB_FABRIK_DEFAULT_ITERATIONS;
    int it;
    if (g->single && ab_v3_dist(p->T[g->end - 1], p->P[g->start]) >= reach) {
        /* Out of reach: every bone aims at the target, in one pass taken
         * with exact lengths (the chain lies straight on the line). */
        for (int i = g->start + 1; i < g->end; i++)
            p->F[i] = p->T[g->end - 1];
        bool fast = p->fast;
        p->fast = false;
        backward_pass(r, g);
        p->fast = fast;
        group_errors(r, g, &all);
        it = 1;
    } else {
        /* The input is the best iterate until one beats it; the solve
         * ends on the best (lowest summed error). */
        if (!input_ok)
            best = INFINITY;
        iterate_copy(p, g, true);
        if (g->plain && g->single)
            bend_straight_chain(p, g, reach);
        bool at_best = true;
        /* Progress is measured against the iterates: a first limited pass
         * may well end farther off than the input (a pose the limits turn
         * away from a reach it needs), and the iterations after it still
         * get there. The input stays the answer until an iterate beats it. */
        double best_it = INFINITY;
        int plain_stalls = 0, unjams = 0;
        bool unjammed = false; /* the iteration starts from an unjam */
        bool plain = r->job->plain;
        double first = g->plain && !plain ? FIRST_AIM : 1.0;
        accel_reset(p, g, first);
        if (g->body_anchor && !plain)
            p->h0 = ACCEL_BODY_H0;
        bool accel = first != 1.0;
        double trust = ACCEL_TRUST;
        bool retry = false; /* the last accelerated iteration made no progress */
        for (it = 1; it <= cap; it++) {
            forward_pass(r, g);
            backward_pass(r, g);
            double now = group_errors(r, g, &all);
            if (all) {
                at_best = true;
                break;
            }
            /* No progress (against the best so far): an accelerated
             * iteration falls back to plain and shrinks the step allowed
             * from then on. Plain FABRIK goes on from the overshoot, which
             * often finds a better way; when that gains less than tol/100
             * too, it takes one more step from the best iterate (an
             * overshoot that straightened a limb leaves plain FABRIK
             * crawling), and PLAIN_PATIENCE plain steps in a row that gain
             * nothing from there end the solve. */
            bool stalled = best_it - now < 0.01 * r->tol;
            at_best = now < best;
            best_it = fmin(best_it, now);
            if (at_best) {
                best = now;
                if (it < cap)
                    iterate_copy(p, g, true);
            }
            if (!stalled)
                plain_stalls = 0;
            /* an iterate after an unjam that does not beat the best ends
             * the solve (the best is kept) */
            if (unjammed && !at_best)
                break;
            unjammed = false;
            if (stalled && !accel) {
                /* a limited group whose best iterate has joints on their
                 * bounds goes on from it with them eased (unjam),
                 * progress counted afresh; not under job.plain, whose
                 * solves must vary continuously with their targets */
                if (!retry && g->limited && !plain && unjams < UNJAM_TRIES && it < cap &&
                    best_on_bound(r, g)) {
                    iterate_copy(p, g, false);
                    unjam(r, g);
                    unjams++;
                    unjammed = true;
                    plain_stalls = 0;
                    best_it = INFINITY;
                    accel_reset(p, g, 1.0);
                    at_best = false;
                    continue;
                }
                if (!retry && ++plain_stalls >= PLAIN_PATIENCE)
                    break;
                if (!retry)
                    continue;
                retry = false;
                iterate_copy(p, g, false);
                group_errors(r, g, &all); /* the errors reported are the iterate's */
                at_best = true;
                accel_reset(p, g, 1.0);
                continue;
            }
            retry = stalled;
            if (stalled) {
                trust *= 0.25;
                accel_reset(p, g, 1.0);
            } else if (!plain) {
                accel_update(p, g, trust);
            }
            accel = !stalled && !plain;
        }
        if (it > cap)
            it = cap;
        if (!at_best) {
            iterate_copy(p, g, false);
            group_errors(r, g, &all);
        }
    }
    finish_group(r, g);
    return it;
}

bool ab_fabrik_run(const ab_fabrik_job *job, ab_fabrik_plan *p, ab_err *err)
{
    if (!plan_matches(p, job, err) || !validate_frame(job, p, err))
        return false;
    const ab_skel *s = p->skel;
    fab_run r = {p, job, job->pose, job->root ? job->root->r : ab_quat_identity(),
                 job->tolerance > 0 ? job->tolerance : AB_FABRIK_DEFAULT_TOLERANCE};
    p->fast = !job->exact_math && ab_rsqrt_fast_available();
    if (job->out_pose != job->pose)
        memcpy(job->out_pose, job->pose, (size_t)s->count * sizeof *job->out_pose);
    /* In place (out_pose == pose) the solver reads only input entries it
     * has not written: a group writes its own joints' rotations last. */
    for (int k = 0; k < p->nfk; k++)
        fk_joint(&r, p->fk[k]);
    /* Targets per node (the weighted mean of the effectors on its joint)
     * and the weight under each node. */
    for (int i = 0; i < p->nnodes; i++) {
        p->T[i] = zero3;
        p->Tw[i] = 0.0;
    }
    for (int e = 0; e < p->neff; e++) {
        const ab_fabrik_effector *f = &job->effectors[e];
        double w = eff_weight(f);
        int i = p->eff_node[e];
        p->T[i] = ab_v3_add(p->T[i], ab_v3_scale(f->target, w));
        p->Tw[i] += w;
    }
    for (int i = p->nnodes - 1; i >= 0; i--) {
        const fab_node *nd = &p->nodes[i];
        if (nd->own)
            p->T[i] = ab_v3_scale(p->T[i], 1.0 / p->Tw[i]);
        double w = p->Tw[i];
        for (int k = 0; k < nd->nkids; k++)
            w += p->W[p->kids[nd->kid0 + k]];
        p->W[i] = w;
    }
    int iters = 0;
    for (int g = 0; g < p->ngroups; g++) {
        if (g > 0) {
            /* Joints below a solved group move with it. */
            for (int k = 0; k < p->nfk; k++) {
                int j = p->fk[k], i = p->joint_node[j];
                if (i < 0 || p->nodes[i].group >= g)
                    fk_joint(&r, j);
            }
        }
        int it = solve_group(&r, g);
        if (it > iters)
            iters = it;
    }
    p->lens_ok = 1;
    if (job->out_positions) {
        for (int j = 0; j < s->count; j++) {
            int i = p->joint_node[j];
            if (i >= 0) {
                job->out_positions[j] = p->P[i];
                continue;
            }
            int pj = s->joints[j].parent;
            if (pj >= 0)
                p->model[j] = ab_xform_mul(p->model[pj], job->out_pose[j]);
            else
                p->model[j] = job->root ? ab_xform_mul(*job->root, job->out_pose[j])
                                        : job->out_pose[j];
            job->out_positions[j] = p->model[j].t;
        }
    }
    int reached = 0;
    double maxe = 0.0;
    for (int e = 0; e < p->neff; e++) {
        double d = p->err[e];
        bool ok = d <= r.tol;
        reached += ok;
        if (d > maxe)
            maxe = d;
        if (job->out_error)
            job->out_error[e] = d;
        if (job->out_reached)
            job->out_reached[e] = ok;
    }
    if (job->out_stats) {
        job->out_stats->iterations = iters;
        job->out_stats->reached = reached;
        job->out_stats->max_error = maxe;
    }
    return true;
}

bool ab_fabrik_solve(const ab_fabrik_job *job, ab_arena *scratch, ab_err *err)
{
    ab_arena_mark m = ab_arena_save(scratch);
    ab_fabrik_plan *p;
    bool ok = ab_fabrik_plan_build(job, scratch, &p, err) && ab_fabrik_run(job, p, err);
    ab_arena_restore(scratch, m);
    return ok;
}
