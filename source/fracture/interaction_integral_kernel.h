#pragma once
// Private to the fracture module: the integrand shared by the stationary and the
// moving-tip interaction integral, and the moving-tip sums.
#include <peridsif/fracture/interaction_integral.h>
#include <peridsif/fracture/williams.h>

namespace peridsif::fracture::internal
{
  /// Contributions of one sample for one auxiliary mode, per unit weight.
  struct PointTerms
  {
    double q_gradient;
    double inertia;
    double body_force;
  };

  /**
   * The integrand of M for one auxiliary field (all tensors in the tip frame):
   * (sigma_ij u^aux_i,1 + sigma^aux_ij u_i,1 - W_int delta_1j) q_,j, and the
   * factors u^aux_i,1 q that multiply rho u_tt_i and -b_i.
   */
  inline PointTerms point_terms(const Tensor2 &stress, const Tensor2 &grad_u, const Tensor2 &strain,
                                const WilliamsField &aux, const double q, const Point2 &grad_q,
                                const Point2 &inertia_force, const Point2 &body_force)
  {
    const Tensor2 &gaux = aux.displacement_gradient;
    const Tensor2 &saux = aux.stress;
    const Tensor2 &eaux = aux.strain;
    // u_i,1 is row i, column 1 of the row-major gradient: index 2 i.
    const double W_int = 0.5 * (stress[0] * eaux[0] + stress[1] * eaux[1] + stress[2] * eaux[2] +
                                stress[3] * eaux[3] + saux[0] * strain[0] + saux[1] * strain[1] +
                                saux[2] * strain[2] + saux[3] * strain[3]);
    double       flux[2];
    for (unsigned int j = 0; j < 2; ++j)
      flux[j] = stress[j] * gaux[0] + stress[2 + j] * gaux[2] + saux[j] * grad_u[0] +
                saux[2 + j] * grad_u[2];
    flux[0] -= W_int;
    const double aux_dot_inertia = inertia_force.x * gaux[0] + inertia_force.y * gaux[2];
    const double aux_dot_body    = body_force.x * gaux[0] + body_force.y * gaux[2];
    return {flux[0] * grad_q.x + flux[1] * grad_q.y, aux_dot_inertia * q, -aux_dot_body * q};
  }

  /**
   * prepare_interaction_integral() for a moving tip (@p prepared: its
   * arguments set, tip_speed > 0) over positions and weights of equal size
   * (RUNNING_CRACKS.md sec. 3): checks the exclusion radius, the density and
   * the speed (< c_R); the running-crack auxiliary fields, the near-tip
   * exclusion of the q dA terms, K = E* M / (2 A(v)).
   */
  void prepare_moving_tip(PreparedInteractionIntegral &prepared, const std::vector<Point2> &position,
                          const std::vector<double> &weight);

  /**
   * interaction_integral(prepared, samples) for a moving tip over validated
   * samples of the prepared size: the kinetic and transient terms besides the
   * stationary ones. Checks that the samples carry accelerations and velocities.
   */
  SifPair moving_tip_interaction_integral(const PreparedInteractionIntegral &prepared,
                                          const Samples &samples, InteractionIntegralTerms *terms);
} // namespace peridsif::fracture::internal
