#pragma once
/**
 * @file running_crack.h
 * Cracks running at constant speed v (RUNNING_CRACKS.md secs. 1-2): the
 * steady-state near-tip fields of modes I and II (used as the auxiliary
 * fields of the moving-crack interaction integral and to impose exact fields
 * in tests), Freund's universal functions k(v) and k_II(v), his K_I(t) of a
 * crack that starts to run under a step wave, and the velocity factors A_I(v),
 * A_II(v) of the energy release rate.
 *
 * Notation: c_d, c_s, c_R the dilatational, shear and Rayleigh speeds of the
 * material's plane condition (wave_speeds()), alpha_d = sqrt(1 - v^2/c_d^2),
 * alpha_s = sqrt(1 - v^2/c_s^2), D(v) = 4 alpha_d alpha_s - (1 + alpha_s^2)^2.
 */
#include <peridsif/base/point.h>
#include <peridsif/fracture/analytic.h>
#include <peridsif/fracture/elastic_constants.h>
#include <peridsif/fracture/sif_pair.h>
#include <peridsif/fracture/tip_frame.h>
#include <peridsif/fracture/williams.h>

namespace peridsif::fracture
{
  /**
   * Below this fraction of c_R the running-crack formulas cancel
   * catastrophically (D ~ 2 v^2 (1/c_s^2 - 1/c_d^2) and so do the numerators:
   * about 1e-16 (c_s/v)^2 relative, 1e-10 here) and the stationary Williams
   * fields are used instead; they differ from the exact running fields by
   * O((v/c_s)^2), about 1e-6 relative at the threshold.
   */
  constexpr double running_crack_williams_threshold = 1e-3;

  /**
   * The fields of a crack running steadily at speed v along +x'_1, at one
   * point of the tip frame: those of WilliamsField (displacement, its
   * gradient, stress, strain) and the time derivatives of the steady state,
   * d/dt = -v d/dx'_1.
   */
  struct RunningCrackField : WilliamsField
  {
    Point2  displacement_x1x1; ///< u_i,11 (1/m)
    Point2  velocity;          ///< du_i/dt = -v u_i,1 (m/s)
    Tensor2 velocity_gradient; ///< d(du_i/dt)/dx_j = -v u_i,1j, row-major (1/s)
    Point2  acceleration;      ///< d2u_i/dt2 = v^2 u_i,11 (m/s^2)
  };

  /**
   * Throw peridsif::Error unless 0 <= @p speed < c_R (and finite).
   * @param[in] speed tip speed v (m/s)
   * @param[in] speeds the material's wave speeds
   */
  void check_running_crack_speed(double speed, const WaveSpeeds &speeds);

  /**
   * Steady-state fields of a crack running at @p speed, in the tip frame
   * (RUNNING_CRACKS.md sec. 2; Freund's book, sec. 4.3). With
   * z_d = x1 + i alpha_d x2, z_s = x1 + i alpha_s x2 (principal square roots,
   * the cut on the crack faces) and C = sqrt(2/pi) / (mu D):
   *
   *   mode I:  u1 = C K_I  Re[ (1 + alpha_s^2) sqrt(z_d) - 2 alpha_d alpha_s sqrt(z_s) ]
   *            u2 = C K_I  Im[ -alpha_d (1 + alpha_s^2) sqrt(z_d) + 2 alpha_d sqrt(z_s) ]
   *   mode II: u1 = C K_II alpha_s Im[ 2 sqrt(z_d) - (1 + alpha_s^2) sqrt(z_s) ]
   *            u2 = C K_II Re[ 2 alpha_d alpha_s sqrt(z_d) - (1 + alpha_s^2) sqrt(z_s) ]
   *
   * so u_i = C Re[P_i sqrt(z_d) + Q_i sqrt(z_s)] with complex P_i, Q_i, and the
   * derivatives are analytic: d/dx1 sqrt(z) = 1/(2 sqrt z), d/dx2 sqrt(z_d) =
   * i alpha_d / (2 sqrt z_d), d2/dx1^2 sqrt(z) = -1/(4 z^(3/2)). The stress is
   * the closed form of RUNNING_CRACKS.md sec. 2 (in gamma_d, theta_d, gamma_s,
   * theta_s), which equals C : eps for the material's plane condition; the
   * strain is sym(grad u). Velocity -v u_,1, velocity gradient -v u_i,1j,
   * acceleration v^2 u_,11.
   *
   * Below running_crack_williams_threshold c_R the Williams fields
   * (williams_field_local(), williams_displacement_x1_gradient_local()) are
   * returned, with the same velocity, velocity gradient and acceleration
   * (-v u_,1, -v u_i,1j, v^2 u_,11 of the Williams field); at v = 0 they vanish.
   * Singular at r = 0 (the caller must avoid the tip).
   *
   * @param[in] local_point the point in the tip frame (m), not the tip itself
   * @param[in] sif K_I, K_II (Pa sqrt(m))
   * @param[in] speed tip speed v (m/s), 0 <= v < c_R
   * @param[in] material elastic constants (plane condition)
   * @param[in] density rho (kg/m^3), > 0
   * @return the fields, all in the tip frame
   * @throws peridsif::Error if the speed or density is out of range
   */
  RunningCrackField running_crack_field_local(const Point2 &local_point, const SifPair &sif,
                                              double speed, const ElasticConstants &material,
                                              double density);

  /**
   * running_crack_field_local() with the wave speeds given (computed once by
   * the caller, e.g. for every sample of an interaction integral). The speed
   * is not checked here: see check_running_crack_speed().
   */
  RunningCrackField running_crack_field_local(const Point2 &local_point, const SifPair &sif,
                                              double speed, const ElasticConstants &material,
                                              const WaveSpeeds &speeds);

  /**
   * Running-crack fields at a global point for the crack tip @p frame (moving
   * along its direction): the point is taken to the tip frame, the fields
   * evaluated there and rotated back (vectors R^T a', tensors R^T T' R;
   * displacement_x1x1 becomes the global components of d2u/dx'_1^2).
   *
   * @param[in] point global position (m), not the tip itself
   * @param[in] frame the crack tip and its direction of advance (and motion)
   * @param[in] sif K_I, K_II (Pa sqrt(m))
   * @param[in] speed tip speed v (m/s), 0 <= v < c_R
   * @param[in] material elastic constants
   * @param[in] density rho (kg/m^3), > 0
   * @return the fields in the global frame
   */
  RunningCrackField running_crack_field(const Point2 &point, const TipFrame &frame,
                                        const SifPair &sif, double speed,
                                        const ElasticConstants &material, double density);

  /**
   * Freund's universal function of mode I (RUNNING_CRACKS.md sec. 1):
   *
   *   k(v) = (1 - v/c_R) / sqrt(1 - v/c_d) S(1/v),
   *   S(1/v) = exp( (1/pi) int_{1/c_d}^{1/c_s} theta(eta) / (1/v - eta) d eta ),
   *   theta(eta) = atan2( 4 eta^2 sqrt(eta^2 - 1/c_d^2) sqrt(1/c_s^2 - eta^2),
   *                       (1/c_s^2 - 2 eta^2)^2 )  in [0, pi/2].
   *
   * The integral is split at eta = 1/(sqrt(2) c_s) (theta = pi/2; theta is
   * smooth there, pi/2 - atan(d^2 / N) with d the vanishing root) and each
   * half mapped by eta = end + (middle - end) s^2 from its square-root end
   * point (theta ~ sqrt(eta - 1/c_d), sqrt(1/c_s - eta) there), which makes
   * the integrand analytic in s; 64-point Gauss-Legendre on each half then
   * gives log S to round-off (32 and 128 points agree with it to 3e-16 up to
   * 0.999 c_R). k(0) = 1, k -> 0 as v -> c_R.
   *
   * @param[in] speed v (m/s), 0 <= v < c_R
   * @param[in] material elastic constants (plane condition)
   * @param[in] density rho (kg/m^3), > 0
   * @throws peridsif::Error if the speed or density is out of range
   */
  double freund_k(double speed, const ElasticConstants &material, double density);

  /**
   * The mode-II analogue k_II(v) = (1 - v/c_R) S(1/v) / sqrt(1 - v/c_s)
   * (RUNNING_CRACKS.md sec. 1, one source), with S as in freund_k().
   * @throws peridsif::Error if the speed or density is out of range
   */
  double freund_k_II(double speed, const ElasticConstants &material, double density);

  /**
   * Freund's K_I(t) of a semi-infinite crack hit at t = 0 by a plane step wave
   * of stress @p sigma_star, which starts to run at constant @p speed at
   * t = @p tau (RUNNING_CRACKS.md sec. 1):
   *
   *   K_I(t) = 0 (t <= 0),  K_stat(t) (0 < t < tau),  k(v) K_stat(t) (t >= tau),
   *
   * with K_stat(t) = freund_mode_I_sif(sigma_star, t) and t measured from the
   * wave's arrival (not from tau).
   *
   * @param[in] sigma_star incident step stress sigma* (Pa)
   * @param[in] time_since_arrival t (s)
   * @param[in] tau the time at which the crack starts to run (s), >= 0
   * @param[in] speed v (m/s), 0 <= v < c_R
   * @param[in] material elastic constants
   * @param[in] density rho (kg/m^3), > 0
   * @throws peridsif::Error if tau < 0 or the speed or density is out of range
   */
  double freund_running_sif(double sigma_star, double time_since_arrival, double tau, double speed,
                            const ElasticConstants &material, double density);

  /**
   * The velocity factors of G = (A_I K_I^2 + A_II K_II^2) / E*
   * (RUNNING_CRACKS.md sec. 2, Freund eqs. 5.3.10-11):
   *
   *   A_I = E* v^2 alpha_d / (2 mu c_s^2 D),  A_II = E* v^2 alpha_s / (2 mu c_s^2 D),
   *
   * i.e. v^2 alpha / ((1 - nu) c_s^2 D) in plane strain and (1 + nu) v^2 alpha /
   * (c_s^2 D) in plane stress. D / v^2 is evaluated without cancellation,
   * D / v^2 = 4 (v^2/(c_d^2 c_s^2) - 1/c_d^2 - 1/c_s^2) / (1 + alpha_d alpha_s)
   *           + (4 - v^2/c_s^2) / c_s^2,
   * so the factors are accurate down to v = 0, where both are 1.
   * Returned as a SifPair {A_I, A_II} (dimensionless).
   *
   * @throws peridsif::Error if the speed or density is out of range
   */
  SifPair running_crack_velocity_factors(double speed, const ElasticConstants &material,
                                         double density);

  /**
   * running_crack_velocity_factors() with the wave speeds given. The speed is
   * not checked here: see check_running_crack_speed().
   */
  SifPair running_crack_velocity_factors(double speed, const ElasticConstants &material,
                                         const WaveSpeeds &speeds);

  /**
   * Energy release rate of a crack running at @p speed,
   * G = (A_I(v) K_I^2 + A_II(v) K_II^2) / E* (J/m^2).
   * @throws peridsif::Error if the speed or density is out of range
   */
  double running_crack_energy_release_rate(const SifPair &sif, double speed,
                                           const ElasticConstants &material, double density);
} // namespace peridsif::fracture
