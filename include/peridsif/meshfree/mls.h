#pragma once
/**
 * @file mls.h
 * Moving least squares (MLS) shape functions and their gradients at
 * arbitrary evaluation points, built from a cloud of particles, with the
 * diffraction method of Organ, Fleming, Terry & Belytschko (Comput. Mech.
 * 1996) near crack tips (THEORY.md section 3).
 *
 * The shape functions depend only on the reference positions: build them
 * once per run with mls_shape_functions(), then each output time costs one
 * sparse product per field (interpolate_scalar(), interpolate_vector_gradient()
 * and the others below).
 *
 * Formulas, at an evaluation point x with neighbours I (those with a weight
 * w_I > 0):
 *
 *     p = [1, X, Y, X^2, XY, Y^2],  X = (x_I - xbar)/h, Y likewise, h = R,
 *     A = sum_I w_I p_I p_I^T,  gamma = A^-1 p(x),  phi_I = w_I gamma^T p_I,
 *     gamma_,k = A^-1 (p_,k - A_,k gamma),  A_,k = sum_I w_I,k p_I p_I^T,
 *     phi_I,k  = w_I gamma_,k^T p_I + w_I,k gamma^T p_I,
 *
 * with the basis centre xbar held fixed while differentiating and then set
 * to x (the MLS interpolant does not depend on xbar, so this is exact), hence
 * p(x) = e_0 and p_,x = e_1/h, p_,y = e_2/h. The weight is the cubic spline
 * of seed Eq. (26), w(s) = 1 - 3/2 s^2 + 3/4 s^3 (s <= 1), 1/4 (2 - s)^3
 * (1 <= s < 2), 0 beyond, of s = 2 d_I / R, so its support radius is R; its
 * constant cancels and is left out. d_I is the distance |x - x_I|, or the
 * diffracted distance for a node that a crack hides from x (see
 * mls_shape_functions()).
 */
#include <peridsif/base/point.h>

#include <cstddef>
#include <vector>

namespace peridsif::meshfree
{
  /**
   * A crack as the MLS code sees it: its segments and the tips among their
   * ends. Build it from a geometry::Crack as {crack.segments(), crack.tips}.
   * A crack with no tips (it runs from boundary to boundary) simply hides
   * every node behind it.
   */
  struct MlsCrack
  {
    std::vector<Segment2> segments; ///< the crack polyline as segments (m)
    std::vector<Point2>   tips;     ///< tips inside the domain (m)
  };

  /// Options of the MLS construction.
  struct MlsOptions
  {
    /// Support radius R of the weight (m), usually 2 x the PD horizon.
    double support_radius = 0.;
    /// Whether a node hidden by a crack is seen through the nearest tip
    /// (diffraction, true) or not at all (visibility criterion, false).
    bool diffraction = true;
    /// Exponent lambda of the diffracted distance
    /// d_I = ((s1 + s2)/s0)^lambda s0; must be > 0. lambda = 1 is the bent
    /// path length. The default 2 was chosen by the test
    /// MlsDiffraction.LambdaChoiceOnCrackTipField (it gave the smaller
    /// error on a sqrt(r) crack-tip field).
    double diffraction_lambda = 2.;
    /// Smallest accepted reciprocal 1-norm condition number
    /// 1/(|A|_1 |A^-1|_1) of the scaled moment matrix A; below it, or when
    /// the Cholesky factorisation of A meets a pivot that is not positive,
    /// the point is rejected with peridsif::Error (too few or badly placed
    /// neighbours). |A^-1|_1 is Eigen's LLT::rcond() estimate (Hager and
    /// Higham's, as in LAPACK): a lower bound, measured exact on 98 % of
    /// random MLS supports and within a factor 3.5 on the others, so the
    /// accepted condition is at worst 3.5 times worse than this bound.
    /// Measured: about 1e-4 at the corners of a lattice cloud with R = 3 to
    /// 8 spacings, 1e-12 with R = 2 spacings; at 1e-8 the reproduction error
    /// can reach about 1e-8.
    double min_reciprocal_condition = 1e-8;
  };

  /**
   * Shape functions at a set of evaluation points, stored as a CSR matrix:
   * row i (evaluation point i) holds the entries offsets[i] to
   * offsets[i + 1] - 1, entry j is for particle particle[j], with value
   * phi = value[j] and gradient (dx[j], dy[j]) (1/m). Only particles with a
   * nonzero weight appear; within a row they are in increasing order.
   */
  struct ShapeFunctions
  {
    std::size_t               n_particles = 0; ///< number of columns
    std::vector<std::size_t>  offsets;         ///< n_points() + 1 entries
    std::vector<unsigned int> particle;        ///< column of each entry
    std::vector<double>       value;           ///< phi_I(x_i)
    std::vector<double>       dx;              ///< d phi_I / dx at x_i
    std::vector<double>       dy;              ///< d phi_I / dy at x_i

    /// Number of evaluation points (rows).
    std::size_t n_points() const { return offsets.empty() ? 0 : offsets.size() - 1; }
  };

  /**
   * Build the MLS shape functions and their gradients at
   * @p evaluation_points. Work is split over evaluation points in fixed
   * blocks (TBB); the result does not depend on the number of threads.
   *
   * Crack crossing: a crack hides node I from x when one of its segments
   * separates x_I from x by geometry::crack_separates(), the rule that cuts
   * bonds too (exact; a point exactly on a crack's line, node or evaluation
   * point, lies on the crack's left side, where orientation(a, b, .) > 0; a
   * crack tip on [x_I, x] counts as meeting the crack). With diffraction
   * a hidden node is seen instead through x_c, the tip of that crack that gives the
   * shortest bent path |x_I - x_c| + |x - x_c| (for a crack with one tip
   * near, that is the tip nearest the crossing; choosing by path length
   * keeps d_I continuous where a two-tip crack switches tips); a node
   * separated from x by two or more different cracks, or by a crack without
   * tips, stays hidden. So an evaluation point on a crack face interpolates
   * the field of the crack's left face, like the particles on that line. Since the
   * diffracted distance is never less than |x - x_I|, only particles within
   * R of x are candidates.
   *
   * @param[in] particles Reference positions of the particles (m).
   * @param[in] evaluation_points Points where phi and grad phi are wanted (m).
   * @param[in] cracks Cracks that hide or diffract the particles' weights.
   * @param[in] options Support radius, diffraction and condition threshold.
   * @return The shape functions, one row per evaluation point.
   * @throws peridsif::Error on bad options or points, or when a point's
   *   moment matrix is singular or ill-conditioned (too few neighbours); the
   *   message gives the point's coordinates.
   */
  ShapeFunctions mls_shape_functions(const std::vector<Point2>  &particles,
                                     const std::vector<Point2>  &evaluation_points,
                                     const std::vector<MlsCrack> &cracks,
                                     const MlsOptions           &options);

  /**
   * The cubic spline weight of seed Eq. (26) without its constant, and its
   * derivative with respect to s.
   * @param[in] s Normalised distance, s = 2 d / R >= 0.
   * @param[out] derivative dw/ds.
   * @return w(s), zero for s >= 2.
   */
  double cubic_spline_weight(const double s, double &derivative);

  /**
   * The diffracted distance of Organ et al. and its gradient with respect to
   * the evaluation point x: s0 = |x - x_I|, s1 = |x_I - x_c|, s2 = |x - x_c|,
   * d = ((s1 + s2)/s0)^lambda s0,
   * grad d = lambda ((s1 + s2)/s0)^(lambda - 1) (x - x_c)/s2
   *        + (1 - lambda) ((s1 + s2)/s0)^lambda (x - x_I)/s0.
   * At x = x_c (s2 = 0) the first unit vector is taken as zero.
   * @param[in] x Evaluation point.
   * @param[in] node Particle position x_I (must differ from x).
   * @param[in] tip Crack tip x_c.
   * @param[in] lambda Exponent lambda > 0.
   * @param[out] gradient grad d with respect to x.
   * @return d.
   */
  double diffracted_distance(const Point2 &x,
                             const Point2 &node,
                             const Point2 &tip,
                             const double  lambda,
                             Point2       &gradient);

  /**
   * Values of a scalar nodal field at the evaluation points:
   * values[i] = sum_I phi_I(x_i) nodal_values[I].
   * @param[in] shape_functions From mls_shape_functions().
   * @param[in] nodal_values One value per particle.
   * @param[out] values Resized to n_points().
   */
  void interpolate_scalar(const ShapeFunctions      &shape_functions,
                          const std::vector<double> &nodal_values,
                          std::vector<double>       &values);

  /**
   * Gradients of a scalar nodal field at the evaluation points.
   * @param[in] shape_functions From mls_shape_functions().
   * @param[in] nodal_values One value per particle.
   * @param[out] gradients (d/dx, d/dy) per point; resized to n_points().
   */
  void interpolate_scalar_gradient(const ShapeFunctions      &shape_functions,
                                   const std::vector<double> &nodal_values,
                                   std::vector<Point2>       &gradients);

  /**
   * Values of a vector nodal field (e.g. displacement, acceleration).
   * @param[in] shape_functions From mls_shape_functions().
   * @param[in] nodal_values One vector per particle.
   * @param[out] values Resized to n_points().
   */
  void interpolate_vector(const ShapeFunctions      &shape_functions,
                          const std::vector<Point2> &nodal_values,
                          std::vector<Point2>       &values);

  /**
   * Gradients of a vector nodal field, e.g. the displacement gradient:
   * gradients[i] = {du_x/dx, du_x/dy, du_y/dx, du_y/dy} (row-major,
   * (grad u)_jk = du_j/dx_k).
   * @param[in] shape_functions From mls_shape_functions().
   * @param[in] nodal_values One vector per particle.
   * @param[out] gradients Resized to n_points().
   */
  void interpolate_vector_gradient(const ShapeFunctions      &shape_functions,
                                   const std::vector<Point2> &nodal_values,
                                   std::vector<Tensor2>      &gradients);

  /**
   * Values of a tensor nodal field (e.g. a stress), component by component.
   * @param[in] shape_functions From mls_shape_functions().
   * @param[in] nodal_values One tensor per particle.
   * @param[out] values Resized to n_points().
   */
  void interpolate_tensor(const ShapeFunctions       &shape_functions,
                          const std::vector<Tensor2> &nodal_values,
                          std::vector<Tensor2>       &values);
} // namespace peridsif::meshfree
