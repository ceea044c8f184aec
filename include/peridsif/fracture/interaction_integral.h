#pragma once
/**
 * @file interaction_integral.h
 * The domain form of the dynamic interaction integral for a stationary crack
 * (THEORY.md sec. 2) or a crack running at a given speed (RUNNING_CRACKS.md
 * sec. 3) over sampled fields. The fields may come from anywhere (MLS over
 * particles, FE quadrature points, an exact solution): this module only sees
 * positions, weights, gradients, stresses, velocities and accelerations.
 */
#include <peridsif/base/point.h>
#include <peridsif/fracture/elastic_constants.h>
#include <peridsif/fracture/q_domain.h>
#include <peridsif/fracture/running_crack.h>
#include <peridsif/fracture/sif_pair.h>
#include <peridsif/fracture/tip_frame.h>
#include <peridsif/fracture/williams.h>

#include <cstddef>
#include <vector>

namespace peridsif::fracture
{
  /**
   * The actual fields at quadrature (or sample) points, one entry per point,
   * all in the GLOBAL frame. acceleration, density, velocity,
   * velocity_gradient and body_force may be empty: an empty acceleration (or
   * density) means a static field (no inertia term), an empty body_force means
   * no body force. velocity and velocity_gradient come together and are only
   * read for a moving tip (tip_speed > 0 in interaction_integral()).
   */
  struct Samples
  {
    std::vector<Point2>  position;              ///< x (m)
    std::vector<double>  weight;                ///< quadrature weight (m^2)
    std::vector<Tensor2> displacement_gradient; ///< du_i/dx_j, row-major
    std::vector<Tensor2> stress;                ///< sigma_ij (Pa), row-major
    std::vector<Point2>  acceleration;          ///< u_tt (m/s^2), or empty
    std::vector<double>  density;               ///< rho (kg/m^3), or empty
    std::vector<Point2>  body_force;            ///< b (N/m^3), or empty
    std::vector<Point2>  velocity;              ///< u_t (m/s), or empty
    std::vector<Tensor2> velocity_gradient;     ///< d u_t_i / dx_j (1/s), row-major, or empty

    /// Number of samples (the size of position).
    std::size_t size() const { return position.size(); }
    /// Resize every non-optional vector to @p n (and the optional ones if @p dynamic / @p
    /// with_body_force / @p with_velocity; the others to 0).
    void resize(std::size_t n, bool dynamic = true, bool with_body_force = false,
                bool with_velocity = false);
    /// Throw peridsif::Error if the vectors' sizes disagree.
    void validate() const;
  };

  /**
   * The parts of the interaction integral, each already turned into K by
   * (E* / 2) M (stationary tip) or (E* / (2 A(v))) M (moving tip).
   */
  struct InteractionIntegralTerms
  {
    SifPair q_gradient; ///< the (sigma u^aux_,1 + sigma^aux u_,1 - W_int delta_1j) q_,j part
    SifPair inertia;    ///< the rho u_tt_i u^aux_i,1 q part
    SifPair body_force; ///< the - b_i u^aux_i,1 q part
    /// Moving tip: the kinetic cross term - rho u_t_i u_t^aux_i q_,1 (zero when stationary).
    SifPair kinetic;
    /// Moving tip: rho [v^2 u_i,1 u^aux_i,11 + v u_t_i,1 u^aux_i,1 + v u_t_i u^aux_i,11] q
    /// (zero when stationary; zero pointwise for an exactly steady field).
    SifPair     transient;
    std::size_t n_used           = 0; ///< samples inside the support of q
    std::size_t n_skipped_at_tip = 0; ///< samples exactly at the tip (aux fields singular)
  };

  /**
   * K_I and K_II of the crack tip @p frame from the sampled actual fields.
   *
   * Stationary tip (@p tip_speed == 0, THEORY.md sec. 2):
   *
   *   M = sum_p w_p [ (sigma_ij u^aux_i,1 + sigma^aux_ij u_i,1 - W_int delta_1j) q_,j
   *                   + rho u_tt_i u^aux_i,1 q - b_i u^aux_i,1 q ]
   *   W_int = 1/2 (sigma_ij eps^aux_ij + sigma^aux_ij eps_ij),  eps = sym(grad u)
   *   K_I = (E* / 2) M for (K_I^aux, K_II^aux) = (1, 0); K_II likewise with (0, 1),
   *
   * all in the tip frame (the actual fields are rotated first: sigma' = R sigma
   * R^T, grad u' = R grad u R^T, u_tt' = R u_tt, b' = R b). The auxiliary
   * fields are Williams fields with the material's plane condition. Samples
   * outside the support of q are skipped, and so are samples exactly at the tip
   * (counted in @p terms). It is prepare_interaction_integral() over the
   * samples' positions and weights followed by the sums of
   * interaction_integral(prepared, samples).
   *
   * Moving tip (@p tip_speed = v > 0, RUNNING_CRACKS.md sec. 3; the q-domain
   * moves with the tip): the auxiliary fields are the running-crack fields at
   * v (running_crack_field_local(), unit K^aux) with u_t^aux = -v u^aux_,1,
   * u_tt^aux = v^2 u^aux_,11, and the cross terms of the dynamic J
   *   J = int [sigma_ij u_i,1 - (W + T) delta_1j] q_,j + rho (u_tt_i u_i,1 - u_t_i u_t_i,1) q,
   * T = rho |u_t|^2 / 2, give
   *   M = sum_p w_p [ (sigma_ij u^aux_i,1 + sigma^aux_ij u_i,1
   *                    - (W_int + rho u_t_i u_t^aux_i) delta_1j) q_,j
   *                   + rho (u_tt_i u^aux_i,1 + u_tt^aux_i u_i,1
   *                          - u_t_i u_t^aux_i,1 - u_t^aux_i u_t_i,1) q - b_i u^aux_i,1 q ],
   * i.e. the bracket rho [u_tt_i u^aux_i,1 + v^2 u_i,1 u^aux_i,11
   * + v u_t_i,1 u^aux_i,1 + v u_t_i u^aux_i,11] q of the notes, and
   *   K_I = E* M / (2 A_I(v)), K_II = E* M / (2 A_II(v))
   * (running_crack_velocity_factors()). The samples must then carry
   * acceleration, density, velocity and velocity_gradient (rotated like the
   * others: u_t' = R u_t, grad u_t' = R grad u_t R^T).
   *
   * The near-tip exclusion (moving tip only): the q dA terms (inertia and
   * transient) are left out of the samples closer than @p near_tip_exclusion
   * to the tip. Each of them diverges like log r at a running tip (u_tt ~
   * v^2 u_,11 ~ r^-3/2 against u^aux_,1 ~ r^-1/2) and only their sum, which
   * vanishes identically for the steady near-tip field, is integrable. Sampled
   * fields that cannot represent that cancellation (MLS or finite elements
   * within a few spacings of the tip) turn it into an O((v/c_s)^2) error of K
   * that does not shrink with the spacing (measured: 4 % at 0.3 c_R, 20 % at
   * 0.6 c_R on an imposed exact field at d = 0.05 mm). With q = 1 inside the
   * exclusion radius r_c, leaving the disc out replaces J at the tip by the
   * contour J at r_c: the same for the steady field, and for a transient one
   * off by the transient terms inside r_c only. r_c must lie inside the
   * inner boundary of q (the ramp is kept whole).
   *
   * @param[in] samples the actual fields (global frame)
   * @param[in] frame the crack tip and its direction of advance
   * @param[in] domain the q-function
   * @param[in] material elastic constants (E*, and the auxiliary fields)
   * @param[out] terms if not null, the separate contributions
   * @param[in] tip_speed v (m/s) along the frame's direction, 0 <= v < c_R;
   *   0 (the default) is the stationary integral, unchanged
   * @param[in] density rho (kg/m^3) for the wave speeds of the auxiliary
   *   fields, > 0 when @p tip_speed > 0 (unused otherwise)
   * @param[in] near_tip_exclusion r_c (m) of a moving tip, >= 0, at most the
   *   inner radius of q (half the inner side of a rectangle); unused for a
   *   stationary tip
   * @return K_I, K_II (Pa sqrt(m))
   * @throws peridsif::Error if the samples' sizes disagree, the domain or
   *   material is invalid, or (moving tip) the speed or density is out of
   *   range or the samples lack velocities or accelerations
   */
  SifPair interaction_integral(const Samples &samples, const TipFrame &frame, const QDomain &domain,
                               const ElasticConstants   &material,
                               InteractionIntegralTerms *terms = nullptr, double tip_speed = 0.,
                               double density = 0., double near_tip_exclusion = 0.);

  /**
   * What interaction_integral() derives from the sample positions and weights
   * alone, for one tip frame, q-domain, material and tip speed: which samples
   * lie in the support of q (and not at the tip), their weights, q, grad q and
   * the auxiliary fields of both unit modes at them. Made once by
   * prepare_interaction_integral(), it serves any number of sampled fields at
   * the same points (e.g. the output times of a run whose tip stays put):
   * interaction_integral(prepared, samples) then only rotates the actual
   * fields into the tip frame and sums.
   */
  struct PreparedInteractionIntegral
  {
    PreparedInteractionIntegral(const TipFrame &frame, const QDomain &domain,
                                const ElasticConstants &material)
      : frame(frame)
      , domain(domain)
      , material(material)
    {}

    TipFrame         frame;
    QDomain          domain;
    ElasticConstants material;
    double           tip_speed          = 0.; ///< v (m/s); 0 = a stationary tip
    double           density            = 0.; ///< rho of the auxiliary fields (moving tip)
    double           near_tip_exclusion = 0.; ///< r_c (m) (moving tip)
    std::size_t      n_samples          = 0;  ///< the samples it was prepared for
    std::size_t      n_skipped_at_tip   = 0;  ///< of them exactly at the tip
    /// Per sample used (in the support of q, not at the tip), in the samples' order:
    std::vector<std::size_t> index;          ///< its index among the n_samples
    std::vector<double>      weight;         ///< w
    std::vector<double>      inertia_weight; ///< w, or 0 inside the near-tip exclusion (moving tip)
    std::vector<double>      q;              ///< q
    std::vector<Point2>      grad_q;         ///< grad q (tip frame)
    /// The auxiliary fields of (K_I, K_II)^aux = (1, 0) and (0, 1) (tip frame): Williams
    /// fields of a stationary tip; running-crack fields of a moving one (then williams is empty).
    std::vector<WilliamsField>     williams[2];
    std::vector<RunningCrackField> running[2];
    SifPair                        factor; ///< K per unit M: E*/2, or E*/(2 A(v)) for a moving tip
  };

  /**
   * The part of interaction_integral() that depends on the sample positions
   * @p position and weights @p weight only (the arguments and checks are those
   * of interaction_integral(); the fields are not needed).
   * @throws peridsif::Error if the sizes disagree, the domain or material is
   *   invalid, or (moving tip) the speed, density or exclusion radius is out of range
   */
  PreparedInteractionIntegral prepare_interaction_integral(
    const std::vector<Point2> &position, const std::vector<double> &weight, const TipFrame &frame,
    const QDomain &domain, const ElasticConstants &material, double tip_speed = 0.,
    double density = 0., double near_tip_exclusion = 0.);

  /**
   * interaction_integral() of @p samples at the points @p prepared was made
   * for: the samples' positions and weights are not read again (those of
   * @p prepared count), their fields are. The sums allocate nothing.
   * @throws peridsif::Error if the samples' sizes disagree with each other or
   *   with @p prepared, or (moving tip) the samples lack velocities or accelerations
   */
  SifPair interaction_integral(const PreparedInteractionIntegral &prepared, const Samples &samples,
                               InteractionIntegralTerms *terms = nullptr);

  /**
   * M of a stationary tip as a linear form of the sampled fields: for each
   * sample used (in the order of PreparedInteractionIntegral::index) and each
   * auxiliary mode, the coefficients (global frame, the weight included) with
   * which its fields enter M, so that interaction_integral(prepared, samples)
   * is, to round-off,
   *   K_mode = factor_mode sum_k [ c.stress : sigma + c.displacement_gradient : grad u
   *                                + c.inertia_force . rho u_tt + c.body_force . b ]
   * (sigma, grad u row-major; the first two make the q_gradient term, the
   * others the inertia and body_force terms). They are the integrand's
   * values for unit fields, for a caller that folds them once with its own
   * interpolation of the fields (the FE shape functions).
   */
  struct InteractionIntegralCoefficients
  {
    struct AtSample
    {
      Tensor2 stress;
      Tensor2 displacement_gradient;
      Point2  inertia_force;
      Point2  body_force;
    };
    std::vector<AtSample> of_mode[2]; ///< [mode][k]: (K_I, K_II)^aux = (1, 0), (0, 1)
  };

  /**
   * The InteractionIntegralCoefficients of @p prepared.
   * @throws peridsif::Error for a moving tip (prepared.tip_speed > 0)
   */
  InteractionIntegralCoefficients interaction_integral_coefficients(
    const PreparedInteractionIntegral &prepared);
} // namespace peridsif::fracture
