#include "core/rotfit.h"

#include <stddef.h>

double ab_rotfit_score(ab_quat r, const ab_v3 *a, const ab_v3 *v, const double *w, int n)
{
    double s = 0.0;
    for (int i = 0; i < n; i++)
        s += (w ? w[i] : 1.0) * ab_v3_dot(v[i], ab_quat_rotate(r, a[i]));
    return s;
}

/* Everything the fit needs is in S = sum w a v^T (3x3) and a bound on
 * sum w |a||v| (sum w (|a|^2 + |v|^2) / 2, equal to it at a perfect fit):
 * for a rotation R the score is tr(R S), the gradient with respect to a
 * small turn applied on top of R is the axial vector of M = R S, the
 * Hessian is tr(M) I - sym(M) and bound*I - sym(M) is a positive
 * semi-definite upper bound of it. */
typedef struct fit_eval {
    double score;
    ab_v3 g;
    double h[6]; /* xx yy zz xy xz yz of bound*I - sym(M) */
} fit_eval;

static void fit_evaluate(double S[3][3], double bound, ab_quat q, fit_eval *e)
{
    double M[3][3];
    if (q.x == 0 && q.y == 0 && q.z == 0) {
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++)
                M[i][j] = S[i][j];
    } else {
        double R[3][3];
        ab_quat_to_mat3(q, R);
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++)
                M[i][j] = R[i][0] * S[0][j] + R[i][1] * S[1][j] + R[i][2] * S[2][j];
    }
    e->score = M[0][0] + M[1][1] + M[2][2];
    e->g = (ab_v3){M[1][2] - M[2][1], M[2][0] - M[0][2], M[0][1] - M[1][0]};
    e->h[0] = bound - M[0][0];
    e->h[1] = bound - M[1][1];
    e->h[2] = bound - M[2][2];
    e->h[3] = -0.5 * (M[0][1] + M[1][0]);
    e->h[4] = -0.5 * (M[0][2] + M[2][0]);
    e->h[5] = -0.5 * (M[1][2] + M[2][1]);
}

/* Solves (H + eps I) x = g for symmetric H; false when it is not positive
 * definite. */
static bool solve_pd3(const double h[6], double eps, ab_v3 g, ab_v3 *x)
{
    double a = h[0] + eps, b = h[1] + eps, c = h[2] + eps, d = h[3], e = h[4], f = h[5];
    double A = b * c - f * f, B = e * f - d * c, C = d * f - b * e;
    double D = a * c - e * e, E = d * e - a * f, F = a * b - d * d;
    double det = a * A + d * B + e * C;
    if (!(a > 0 && F > 0 && det > 0))
        return false;
    double inv = 1.0 / det;
    *x = (ab_v3){(A * g.x + B * g.y + C * g.z) * inv, (B * g.x + D * g.y + E * g.z) * inv,
                 (C * g.x + E * g.y + F * g.z) * inv};
    return true;
}

/* Solves H x = g when H - margin I is positive definite (Sylvester's
 * minors, the determinant from H's own cofactors: det(H - m I) =
 * det H - m (A + D + F) + m^2 tr H - m^3), so that H is well clear of
 * singular; false otherwise. */
static bool solve_clear_pd3(const double h[6], double m, ab_v3 g, ab_v3 *x)
{
    double a = h[0], b = h[1], c = h[2], d = h[3], e = h[4], f = h[5];
    double A = b * c - f * f, B = e * f - d * c, C = d * f - b * e;
    double D = a * c - e * e, E = d * e - a * f, F = a * b - d * d;
    double det = a * A + d * B + e * C;
    double detm = det - m * (A + D + F) + m * m * (a + b + c) - m * m * m;
    if (!(a - m > 0 && (a - m) * (b - m) - d * d > 0 && detm > 0 && det > 0))
        return false;
    double inv = 1.0 / det;
    *x = (ab_v3){(A * g.x + B * g.y + C * g.z) * inv, (B * g.x + D * g.y + E * g.z) * inv,
                 (C * g.x + E * g.y + F * g.z) * inv};
    return true;
}

/* Newton from q; false when a step loses ground or it does not settle. The
 * step uses the true Hessian tr(M) I - sym(M) where it is positive definite
 * (quadratic convergence even when the fit leaves residuals) and the bound
 * otherwise (positive semi-definite: still an ascent direction). */
static bool newton(double S[3][3], double bound, ab_quat *q, int maxit, double step_tol)
{
    fit_eval e;
    fit_evaluate(S, bound, *q, &e);
    /* Regularised: a direction the data does not determine gets no turn
     * from rounding noise in the gradient. */
    double eps = 1e-6 * bound;
    for (int it = 0; it < maxit; it++) {
        if (ab_v3_len2(e.g) <= 1e-30 * bound * bound)
            return true;
        double ht[6], shift = e.score - bound;
        for (int k = 0; k < 6; k++)
            ht[k] = e.h[k] + (k < 3 ? shift : 0.0);
        ab_v3 om;
        /* exact Newton only where the Hessian is well clear of singular
         * (smallest eigenvalue above eps: ht - eps I positive definite) */
        bool exact = solve_clear_pd3(ht, eps, e.g, &om) && ab_v3_len2(om) < 1.0;
        if (!exact && !solve_pd3(e.h, eps, e.g, &om))
            return true; /* nothing left to turn */
        double o2 = ab_v3_len2(om);
        if (o2 > 1.0) /* a step past a radian is not trusted: keep it to one */
            om = ab_v3_scale(om, 1.0 / sqrt(o2)), o2 = 1.0;
        double k = 1.0 / sqrt(1.0 + 0.25 * o2);
        ab_quat dq = {0.5 * om.x * k, 0.5 * om.y * k, 0.5 * om.z * k, k};
        ab_quat nq = ab_quat_mul(dq, *q);
        if (exact && o2 < step_tol * step_tol) {
            /* Quadratic convergence: what is left after this step is of
             * the order of its square. */
            *q = ab_quat_norm(nq);
            return true;
        }
        fit_eval ne;
        fit_evaluate(S, bound, nq, &ne);
        if (ne.score < e.score - 1e-13 * bound)
            return false;
        *q = nq;
        e = ne;
        if (o2 < 1e-20)
            break;
    }
    *q = ab_quat_norm(*q);
    return ab_v3_len2(e.g) <= 1e-18 * bound * bound;
}

/* The dominant eigenvector of Horn's symmetric 4x4 matrix N (in w, x, y, z
 * order), the one nearest the identity when it is not unique. N + bound*I is
 * positive semi-definite (each eigenvalue of N is a fit score, at most bound
 * in size); its 1024th power, reached by ten squarings, is the projector onto
 * the top eigenspace up to a factor (the rest shrinks as ratio^1024), and its
 * identity column is the identity's projection there. */
static ab_quat horn_solve(double S[3][3], double bound)
{
    double xx = S[0][0], xy = S[0][1], xz = S[0][2];
    double yx = S[1][0], yy = S[1][1], yz = S[1][2];
    double zx = S[2][0], zy = S[2][1], zz = S[2][2];
    double P[4][4] = {
        {xx + yy + zz, yz - zy, zx - xz, xy - yx},
        {yz - zy, xx - yy - zz, xy + yx, zx + xz},
        {zx - xz, xy + yx, -xx + yy - zz, yz + zy},
        {xy - yx, zx + xz, yz + zy, -xx - yy + zz},
    };
    for (int k = 0; k < 4; k++)
        P[k][k] += bound;
    for (int it = 0; it < 10; it++) {
        double tr = P[0][0] + P[1][1] + P[2][2] + P[3][3];
        if (!(tr > 0))
            return ab_quat_identity();
        double inv = 1.0 / tr, Q[4][4];
        for (int r = 0; r < 4; r++)
            for (int c = r; c < 4; c++) {
                double s = 0.0;
                for (int k = 0; k < 4; k++)
                    s += P[r][k] * P[k][c];
                Q[r][c] = Q[c][r] = s * inv * inv;
            }
        for (int r = 0; r < 4; r++)
            for (int c = 0; c < 4; c++)
                P[r][c] = Q[r][c];
    }
    /* Column 0 is the identity's image; if the identity is (nearly)
     * orthogonal to the top eigenspace take the strongest column. */
    int best = 0;
    double bn = 0.0, n0 = 0.0;
    for (int c = 0; c < 4; c++) {
        double s = 0.0;
        for (int r = 0; r < 4; r++)
            s += P[r][c] * P[r][c];
        if (c == 0)
            n0 = s;
        if (s > bn) {
            bn = s;
            best = c;
        }
    }
    int col = n0 >= 1e-12 * bn ? 0 : best;
    return ab_quat_norm((ab_quat){P[1][col], P[2][col], P[3][col], P[0][col]});
}

ab_quat ab_rotfit(const ab_v3 *a, const ab_v3 *v, const double *w, int n)
{
    return ab_quat_norm(ab_rotfit_tol(a, v, w, n, 1e-5));
}

ab_quat ab_rotfit_tol(const ab_v3 *a, const ab_v3 *v, const double *w, int n, double step_tol)
{
    double S[3][3] = {{0}};
    double bound = 0.0;
    for (int i = 0; i < n; i++) {
        double wi = w ? w[i] : 1.0;
        ab_v3 aw = ab_v3_scale(a[i], wi), u = v[i];
        S[0][0] += aw.x * u.x, S[0][1] += aw.x * u.y, S[0][2] += aw.x * u.z;
        S[1][0] += aw.y * u.x, S[1][1] += aw.y * u.y, S[1][2] += aw.y * u.z;
        S[2][0] += aw.z * u.x, S[2][1] += aw.z * u.y, S[2][2] += aw.z * u.z;
        bound += wi * 0.5 * (ab_v3_len2(a[i]) + ab_v3_len2(u)); /* >= w|a||v| */
    }
    if (!(bound > 0) || !isfinite(bound))
        return ab_quat_identity();
    double tr = S[0][0] + S[1][1] + S[2][2];
    if (tr > 0.0) {
        /* The first Newton step from the identity, where M = S, written
         * out: a warm-started caller mostly stops right here. */
        ab_v3 g = {S[1][2] - S[2][1], S[2][0] - S[0][2], S[0][1] - S[1][0]};
        if (ab_v3_len2(g) <= 1e-30 * bound * bound)
            return ab_quat_identity();
        double ht[6] = {tr - S[0][0], tr - S[1][1], tr - S[2][2], -0.5 * (S[0][1] + S[1][0]),
                        -0.5 * (S[0][2] + S[2][0]), -0.5 * (S[1][2] + S[2][1])};
        ab_v3 om;
        if (solve_clear_pd3(ht, 1e-6 * bound, g, &om) && ab_v3_len2(om) < step_tol * step_tol)
            return (ab_quat){0.5 * om.x, 0.5 * om.y, 0.5 * om.z, 1.0}; /* not unit */
    }
    ab_quat q = ab_quat_identity();
    if (tr > 0.0 && newton(S, bound, &q, 8, step_tol))
        return q;
    q = horn_solve(S, bound);
    newton(S, bound, &q, 4, step_tol);
    return q;
}
