/* The rotation that best fits a set of directions (weighted least squares
 * about a fixed point), as a joint with several moved children needs.
 *
 * ab_rotfit returns the unit quaternion R that maximises
 *
 *     sum_i w_i v_i . (R a_i)      (= minimises sum_i w_i |R a_i - v_i|^2)
 *
 * (Wahba's problem; Horn's quaternion solution). When several rotations fit
 * equally well (fewer than two usable pairs, or every a_i on one line) the
 * one nearest the identity is returned: rotation the data does not determine
 * is left alone. Callers therefore pass a_i already turned by their current
 * estimate and compose the result on top of it, which also makes each call
 * start from the answer of the last one.
 *
 * Method: everything comes from S = sum w_i a_i v_i^T. Newton steps on the
 * rotation vector use the true Hessian tr(RS) I - sym(RS) where it is well
 * clear of singular (quadratic convergence), else the positive
 * semi-definite bound b I - sym(RS) with b = sum w_i (|a_i|^2 + |v_i|^2)/2
 * (an ascent step that never turns about an undetermined axis); a start
 * more than a quarter turn away, a step that loses ground or one that does
 * not settle is handed to Horn's eigenvector, found by power iteration with
 * repeated squaring (no SVD, no eigen-solver), and then polished by Newton.
 * Pairs with a zero vector or zero weight count for nothing; if nothing
 * counts the result is the identity. Inputs must be finite. */
#ifndef AB_ROTFIT_H
#define AB_ROTFIT_H

#include "core/vecmath.h"

/* w may be NULL (every weight 1, else every w_i >= 0). n >= 0. The result
 * is within about 1e-10 rad of the best fit. */
ab_quat ab_rotfit(const ab_v3 *a, const ab_v3 *v, const double *w, int n);

/* The same with the accuracy chosen: Newton stops once its step is below
 * step_tol radians (the error left is of the order of step_tol^2 rad), so a
 * caller that calls it every iteration with a warm start can stop early.
 * ab_rotfit uses step_tol = 1e-5. With step_tol at most 1, the result may
 * be longer than unit, by a factor of at most sqrt(1 + step_tol^2 / 4): the
 * caller composes it with its estimate and normalises once. */
ab_quat ab_rotfit_tol(const ab_v3 *a, const ab_v3 *v, const double *w, int n, double step_tol);

/* The same objective, for tests and callers that compare fits. */
double ab_rotfit_score(ab_quat r, const ab_v3 *a, const ab_v3 *v, const double *w, int n);

#endif
