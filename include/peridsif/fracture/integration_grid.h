#pragma once
/**
 * @file integration_grid.h
 * Gauss-Legendre rules and quadrature grids covering the whole support of a
 * q-function about a crack tip (the annulus or frame where q_,j != 0, and
 * the inner region where q = 1 that the inertia term needs). Fields sampled
 * at these points from anywhere (MLS, FE) can then be fed to
 * interaction_integral().
 */
#include <peridsif/base/point.h>
#include <peridsif/fracture/q_domain.h>
#include <peridsif/fracture/tip_frame.h>

#include <vector>

namespace peridsif::fracture
{
  /// A 1D quadrature rule.
  struct QuadratureRule1D
  {
    std::vector<double> points;
    std::vector<double> weights;
  };

  /**
   * The n-point Gauss-Legendre rule on [-1, 1], computed by Newton's method
   * on the Legendre polynomial P_n (three-term recurrence); exact for
   * polynomials of degree 2n - 1. Points in increasing order.
   * @param[in] n_points n >= 1
   * @throws peridsif::Error if @p n_points is 0
   */
  QuadratureRule1D gauss_legendre(unsigned int n_points);

  /// Quadrature orders of an integration grid.
  struct IntegrationGridOrders
  {
    /// Circle: Gauss points in s on [0, 1] for the disc r < r1, with r = r1 s^2 (see
    /// integration_grid()).
    unsigned int n_radial_inner = 8;
    /// Circle: Gauss points in r on [r1, r2] (the ramp of q).
    unsigned int n_radial_ring = 4;
    /// Circle: Gauss points in theta on (-pi, pi) (tip frame).
    unsigned int n_angular = 48;
    /// Rectangle: Gauss points per direction on each sub-rectangle.
    unsigned int n_rectangle = 12;
  };

  /// Quadrature points and weights in the global frame.
  struct IntegrationPoints
  {
    std::vector<Point2> position; ///< global coordinates (m)
    std::vector<double> weight;   ///< area weights (m^2); they sum to the support's area
  };

  /**
   * Quadrature points covering the support of @p domain about the tip of
   * @p frame.
   *
   * Circle: polar Gauss-Legendre in the tip frame, theta in (-pi, pi) so that
   * the crack (theta = +-pi) is the boundary of the angular range; radial
   * segments [0, r1] and [r1, r2], split at the kink of q. On [0, r1] the
   * radius is r = r1 s^2 with s Gauss on [0, 1]: this makes an r^(-1/2)
   * integrand (the auxiliary gradient in the inertia term) polynomial in s.
   *
   * Rectangle: tensor Gauss on the sub-rectangles cut at the kinks of q
   * (x'_1 = +-w1/2, +-w2/2; x'_2 = +-h1/2, +-h2/2) and at the lines x'_1 = 0
   * and x'_2 = 0 (the crack). The four cells with the tip at a corner are
   * each split into two triangles from the tip and integrated with a Duffy
   * map (radial parameter u = s^2), which likewise removes the r^(-1/2)
   * singularity.
   *
   * @param[in] frame the crack tip and its direction
   * @param[in] domain the q-function (validated)
   * @param[in] orders the quadrature orders (each >= 1)
   * @return points and weights in the global frame
   * @throws peridsif::Error on an invalid domain or a zero order
   */
  IntegrationPoints integration_grid(const TipFrame &frame, const QDomain &domain,
                                     const IntegrationGridOrders &orders = IntegrationGridOrders());
} // namespace peridsif::fracture
