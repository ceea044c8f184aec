#pragma once
/**
 * @file interaction_integral.h
 * The domain form of the dynamic interaction integral for a stationary crack
 * (THEORY.md sec. 2) over sampled fields. The fields may come from anywhere
 * (MLS over particles, FE quadrature points, an exact solution): this module
 * only sees positions, weights, gradients, stresses and accelerations.
 */
#include <peridsif/base/point.h>
#include <peridsif/fracture/elastic_constants.h>
#include <peridsif/fracture/q_domain.h>
#include <peridsif/fracture/sif_pair.h>
#include <peridsif/fracture/tip_frame.h>

#include <cstddef>
#include <vector>

namespace peridsif::fracture
{
  /**
   * The actual fields at quadrature (or sample) points, one entry per point,
   * all in the GLOBAL frame. acceleration, density and body_force may be
   * empty: an empty acceleration (or density) means a static field (no
   * inertia term), an empty body_force means no body force.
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
    std::vector<Point2>  velocity;              ///< u_t (m/s), or empty (a stationary tip)
    std::vector<Tensor2> velocity_gradient;     ///< d u_t_i / d x_j, row-major (1/s), or empty

    /// Number of samples (the size of position).
    std::size_t size() const { return position.size(); }
    /// Resize every non-optional vector to @p n (and the optional ones if @p dynamic / @p
    /// with_body_force).
    void resize(std::size_t n, bool dynamic = true, bool with_body_force = false);
    /// Throw peridsif::Error if the vectors' sizes disagree.
    void validate() const;
  };

  /// The parts of the interaction integral, each already turned into K by (E* / 2) M.
  struct InteractionIntegralTerms
  {
    SifPair     q_gradient; ///< the (sigma u^aux_,1 + sigma^aux u_,1 - W_int delta_1j) q_,j part
    SifPair     inertia;    ///< the rho u_tt_i u^aux_i,1 q part
    SifPair     body_force; ///< the - b_i u^aux_i,1 q part
    std::size_t n_used           = 0; ///< samples inside the support of q
    std::size_t n_skipped_at_tip = 0; ///< samples exactly at the tip (aux fields singular)
  };

  /**
   * K_I and K_II of the crack tip @p frame from the sampled actual fields:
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
   * (counted in @p terms). The loop over samples allocates nothing.
   *
   * @param[in] samples the actual fields (global frame)
   * @param[in] frame the crack tip and its direction of advance
   * @param[in] domain the q-function
   * @param[in] material elastic constants (E*, and the auxiliary fields)
   * @param[out] terms if not null, the separate contributions
   * @return K_I, K_II (Pa sqrt(m))
   * @throws peridsif::Error if the samples' sizes disagree or the domain or
   *   material is invalid
   */
  SifPair interaction_integral(const Samples &samples, const TipFrame &frame, const QDomain &domain,
                               const ElasticConstants   &material,
                               InteractionIntegralTerms *terms = nullptr);
} // namespace peridsif::fracture
