#pragma once
/**
 * @file material.h
 * Le, Chan & Schwartz's 2D ordinary state-based peridynamic material
 * (THEORY.md section 1, with the seed's typos corrected), in its native 2D
 * form for small deformations (bond extension e = n . eta, n = xi/|xi|):
 *
 *   m       = sum_j omega |xi|^2 V_j beta_j                       (weighted volume)
 *   theta   = (2/m) sum_j omega |xi| e V_j beta_j                 (= tr eps in-plane)
 *   t_ij    = (2 omega/m_i)(lambda* - G) theta_i |xi| + (8 G/m_i) omega e
 *   f_i     = sum_j (t_ij + t_ji) n V_j beta_j
 *   lambda* = lambda (plane strain), 2 G nu / (1 - nu) (plane stress)
 *
 * which equals Le's (kappa', alpha, e^d) form exactly when the same m is
 * used throughout (checked in tests/test_ospd.cc).
 */
#include <peridsif/base/parameters.h>

namespace peridsif::ospd
{
  /// The elastic constants the bond kernels need.
  struct Material
  {
    double         youngs_modulus = 0.;
    double         poissons_ratio = 0.;
    double         density        = 0.;
    PlaneCondition plane_condition = PlaneCondition::strain;

    Material() = default;
    Material(double E, double nu, double rho, PlaneCondition plane);
    explicit Material(const parameters::Material &p);

    double shear_modulus() const { return youngs_modulus / (2. * (1. + poissons_ratio)); }
    double bulk_modulus() const { return youngs_modulus / (3. * (1. - 2. * poissons_ratio)); }
    /// Lame's lambda (3D).
    double lame_lambda() const;
    /// The in-plane lambda*: lambda in plane strain, 2 G nu / (1 - nu) in plane stress.
    double lambda_star() const;
    /// P-wave speed of the plane model: sqrt((lambda* + 2 G) / rho).
    double dilatational_wave_speed() const;
  };
} // namespace peridsif::ospd
