#pragma once
/**
 * @file analytic.h
 * Reference solutions of THEORY.md sec. 4: elastic wave speeds, Freund's
 * K_I(t) of a suddenly loaded semi-infinite crack, Tada's geometry factors
 * and the inclined Griffith crack.
 */
#include <peridsif/fracture/elastic_constants.h>
#include <peridsif/fracture/sif_pair.h>

namespace peridsif::fracture
{
  /// In-plane elastic wave speeds (m/s).
  struct WaveSpeeds
  {
    double dilatational = 0.; ///< c_d = sqrt((lambda* + 2 G) / rho)
    double shear        = 0.; ///< c_s = sqrt(G / rho)
    double rayleigh     = 0.; ///< c_R, root of the Rayleigh equation
  };

  /**
   * Wave speeds for the material's plane condition (plane stress uses
   * lambda* = 2 G nu / (1 - nu)). c_R solves
   * (2 - x)^2 = 4 sqrt(1 - x) sqrt(1 - k x), x = (c_R/c_s)^2, k = (c_s/c_d)^2,
   * on 0 < x < 1 (by bisection on its rationalised cubic).
   * @param[in] material elastic constants
   * @param[in] density rho (kg/m^3), > 0
   * @throws peridsif::Error if @p density <= 0
   */
  WaveSpeeds wave_speeds(const ElasticConstants &material, double density);

  /**
   * Freund's K_I(t) for a semi-infinite crack whose faces are loaded by a
   * uniform pressure @p pressure suddenly applied at t = 0 (THEORY.md sec. 4):
   *   plane strain: K_I = 2 p sqrt(c_d t (1 - 2 nu) / pi) / (1 - nu),
   * written here in wave speeds, K_I = 4 p (c_s/c_d) sqrt(1 - c_s^2/c_d^2)
   * sqrt(c_d t / pi), which is the same for plane strain and also holds in
   * plane stress with the plane-stress speeds. Zero for t <= 0. Valid until
   * waves from other features reach the tip.
   * @param[in] pressure p (Pa)
   * @param[in] time t since the load was applied (s)
   * @param[in] material elastic constants
   * @param[in] density rho (kg/m^3), > 0
   */
  double freund_mode_I_sif(double pressure, double time, const ElasticConstants &material,
                           double density);

  /**
   * Tada's geometry factor for a centre crack of half-length a in a strip of
   * width 2b under remote tension: K_I = sigma sqrt(pi a) F,
   * F = (1 - 0.025 L^2 + 0.06 L^4) sqrt(sec(pi L / 2)), L = a/b (0.1 % accurate).
   * @param[in] a_over_b L, 0 <= L < 1
   * @throws peridsif::Error outside that range
   */
  double tada_centre_crack_factor(double a_over_b);

  /**
   * Tada's geometry factor for a single edge crack of depth a in a strip of
   * width b under remote tension: K_I = sigma sqrt(pi a) F,
   * F = sqrt((2b/(pi a)) tan(pi a/(2b))) [0.752 + 2.02 (a/b)
   *     + 0.37 (1 - sin(pi a/(2b)))^3] / cos(pi a/(2b))  (0.5 % accurate);
   * F(0) = 1.122 (the limit).
   * @param[in] a_over_b a/b, 0 <= a/b < 1
   * @throws peridsif::Error outside that range
   */
  double tada_edge_crack_factor(double a_over_b);

  /**
   * Griffith crack of half-length @p half_length in an infinite plate, at
   * angle @p crack_angle (rad) from the x axis, remote uniaxial tension
   * @p remote_stress along y: K_I = sigma sqrt(pi a) cos^2 beta,
   * K_II = sigma sqrt(pi a) sin beta cos beta (the same at both tips, with the
   * tip frames of THEORY.md sec. 2).
   */
  SifPair inclined_griffith_sif(double remote_stress, double half_length, double crack_angle);
} // namespace peridsif::fracture
