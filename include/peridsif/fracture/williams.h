#pragma once
/**
 * @file williams.h
 * The Williams (leading-order, r^(1/2)) near-tip fields of a traction-free
 * crack along -x'_1 in an isotropic elastic plane (THEORY.md sec. 2). Used as
 * the auxiliary fields of the interaction integral and to impose exact K
 * fields in tests.
 */
#include <peridsif/base/point.h>
#include <peridsif/fracture/elastic_constants.h>
#include <peridsif/fracture/sif_pair.h>
#include <peridsif/fracture/tip_frame.h>

namespace peridsif::fracture
{
  /// Displacement, displacement gradient, stress and strain at one point.
  struct WilliamsField
  {
    Point2  displacement;          ///< u (m)
    Tensor2 displacement_gradient; ///< du_i/dx_j, row-major {11, 12, 21, 22}
    Tensor2 stress;                ///< sigma (Pa), symmetric
    Tensor2 strain;                ///< eps = sym(grad u), symmetric
  };

  /**
   * Williams fields in the tip frame at @p local_point = (r cos th, r sin th),
   * th in (-pi, pi] (th = +-pi are the upper and lower crack faces).
   *
   * Displacements with A = 1/(2 G sqrt(2 pi)) and the material's kappa:
   *   u_1 = A sqrt(r) [K_I cos(th/2)(kappa - cos th) + K_II sin(th/2)(kappa + 2 + cos th)]
   *   u_2 = A sqrt(r) [K_I sin(th/2)(kappa - cos th) - K_II cos(th/2)(kappa - 2 + cos th)]
   * The gradient is analytic: with u_i = A sqrt(r) f_i(th),
   *   u_i,1 = (A / sqrt r) [cos(th) f_i / 2 - sin(th) f_i']
   *   u_i,2 = (A / sqrt r) [sin(th) f_i / 2 + cos(th) f_i'];
   * the stress is the closed-form Williams stress (the same for plane strain
   * and plane stress), which equals C : eps for the material's plane
   * condition. Singular at r = 0 (the caller must avoid the tip).
   *
   * @param[in] local_point the point in the tip frame (m), not the tip itself
   * @param[in] sif K_I, K_II (Pa sqrt(m))
   * @param[in] material elastic constants; their plane condition sets kappa
   * @return the fields, all in the tip frame
   */
  WilliamsField williams_field_local(const Point2 &local_point, const SifPair &sif,
                                     const ElasticConstants &material);

  /**
   * Williams fields at a global point for the crack tip @p frame: the point is
   * taken to the tip frame, the fields evaluated there and rotated back
   * (u = R^T u', grad u = R^T grad u' R, sigma = R^T sigma' R).
   *
   * @param[in] point global position (m), not the tip itself
   * @param[in] frame the crack tip and its direction of advance
   * @param[in] sif K_I, K_II (Pa sqrt(m))
   * @param[in] material elastic constants
   * @return the fields in the global frame
   */
  WilliamsField williams_field(const Point2 &point, const TipFrame &frame, const SifPair &sif,
                               const ElasticConstants &material);
} // namespace peridsif::fracture
