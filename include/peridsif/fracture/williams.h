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
   * The x'_1-derivative of the Williams displacement gradient, u_i,1j
   * (row-major {u_1,11, u_1,12, u_2,11, u_2,12}), in the tip frame, analytic.
   * It is computed from the Kolosov-Muskhelishvili form of the same field,
   *   2 G (u_1 + i u_2) = kappa phi(z) - z conj(phi'(z)) - conj(psi(z)),
   *   phi = a sqrt(z), psi = b sqrt(z), a = (K_I - i K_II) / sqrt(2 pi), b = conj(a) - a / 2
   * (a from sigma_11 + sigma_22 = 4 Re phi' and sigma_12 ahead of the tip, b from
   * traction-free faces), which gives
   *   2 G (u_1,11 + i u_2,11) = kappa phi'' - 2 conj(phi'') - z conj(phi''') - conj(psi''),
   *   2 G (u_1,12 + i u_2,12) = i [kappa phi'' + z conj(phi''') + conj(psi'')].
   * Used for the time derivatives of a slowly moving crack (d/dt = -v d/dx'_1).
   *
   * @param[in] local_point the point in the tip frame (m), not the tip itself
   * @param[in] sif K_I, K_II (Pa sqrt(m))
   * @param[in] material elastic constants; their plane condition sets kappa
   * @return u_i,1j (1/m)
   */
  Tensor2 williams_displacement_x1_gradient_local(const Point2 &local_point, const SifPair &sif,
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
