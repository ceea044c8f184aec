// The moving-tip branch of prepare_interaction_integral() and
// interaction_integral() (RUNNING_CRACKS.md sec. 3). It lives in its own file,
// and repeats the stationary loop's per-sample set-up rather than sharing it,
// so that the stationary branch keeps its own code: with -march=native GCC
// contracts products into FMAs, and factoring the set-up (or a second call site
// of point_terms in the same file) changed its last bits (checked against the
// previous build on 24 stationary cases).
#include <peridsif/base/exceptions.h>
#include <peridsif/fracture/analytic.h>
#include <peridsif/fracture/running_crack.h>

#include "interaction_integral_kernel.h"

#include <algorithm>
#include <cmath>
#include <string>

namespace peridsif::fracture::internal
{
  namespace
  {
    /// The moving-tip contributions of one sample for one auxiliary mode, per unit weight.
    struct MovingPointTerms
    {
      double kinetic;
      double transient;
    };

    /**
     * The cross terms of a moving tip that the stationary integrand lacks (tip
     * frame), from the cross terms of T delta_1j q_,j and of
     * rho (u_tt_i u_i,1 - u_t_i u_t_i,1) q in the dynamic J:
     *   kinetic   = - rho u_t_i u_t^aux_i q_,1,
     *   transient = rho (u_tt^aux_i u_i,1 - u_t_i u_t^aux_i,1 - u_t^aux_i u_t_i,1) q
     *             = rho [v^2 u_i,1 u^aux_i,11 + v u_t_i u^aux_i,11 + v u_t_i,1 u^aux_i,1] q
     * (u_t^aux = -v u^aux_,1, u_tt^aux = v^2 u^aux_,11).
     */
    MovingPointTerms moving_point_terms(const double density, const Tensor2 &grad_u,
                                        const Point2 &velocity, const Tensor2 &velocity_gradient,
                                        const RunningCrackField &aux, const double q,
                                        const Point2 &grad_q)
    {
      const Point2  &vaux    = aux.velocity;
      const Tensor2 &gvaux   = aux.velocity_gradient;
      const Point2  &aaux    = aux.acceleration;
      const double   kinetic = -density * dot(velocity, vaux) * grad_q.x;
      // u_i,1 and u_t_i,1 are entries 2 i of the row-major gradients.
      const double transient =
          density *
          (aaux.x * grad_u[0] + aaux.y * grad_u[2] - velocity.x * gvaux[0] - velocity.y * gvaux[2] -
           vaux.x * velocity_gradient[0] - vaux.y * velocity_gradient[2]) *
          q;
      return {kinetic, transient};
    }
  } // namespace

  void prepare_moving_tip(PreparedInteractionIntegral &prepared, const std::vector<Point2> &position,
                          const std::vector<double> &weight)
  {
    const QDomain          &domain             = prepared.domain;
    const TipFrame         &frame              = prepared.frame;
    const ElasticConstants &material           = prepared.material;
    const double            near_tip_exclusion = prepared.near_tip_exclusion;
    const double            density            = prepared.density;
    const double            tip_speed          = prepared.tip_speed;
    const double            inner              = domain.inner_radius();
    require(std::isfinite(near_tip_exclusion) && near_tip_exclusion >= 0. &&
              near_tip_exclusion <= inner,
            "interaction integral: the near-tip exclusion radius (" +
              std::to_string(near_tip_exclusion) + " m) must lie in [0, " + std::to_string(inner) +
              "], inside the inner boundary of q-domain '" + domain.name + "'");
    const double exclusion2 = near_tip_exclusion * near_tip_exclusion;
    require(std::isfinite(density) && density > 0.,
            "interaction integral: a moving tip needs the density (> 0) for the wave speeds, got " +
                std::to_string(density) + " kg/m^3");
    const WaveSpeeds speeds = wave_speeds(material, density);
    check_running_crack_speed(tip_speed, speeds);

    for (std::size_t p = 0; p < position.size(); ++p)
      {
        const Point2 x = frame.to_local(position[p]);
        if (!domain.in_support(x))
          continue;
        if (x.x == 0. && x.y == 0.)
          {
            ++prepared.n_skipped_at_tip;
            continue;
          }
        const double w = weight[p];
        prepared.index.push_back(p);
        prepared.weight.push_back(w);
        // inside the exclusion the inertia and transient terms are left out
        prepared.inertia_weight.push_back(x.norm_square() < exclusion2 ? 0. : w);
        prepared.q.push_back(domain.value(x));
        prepared.grad_q.push_back(domain.gradient(x));
        for (unsigned int mode = 0; mode < 2; ++mode)
          prepared.running[mode].push_back(running_crack_field_local(
            x, mode == 0 ? SifPair{1., 0.} : SifPair{0., 1.}, tip_speed, material, speeds));
      }

    // K = E* M / (2 A(v)) (RUNNING_CRACKS.md sec. 3).
    const SifPair A = running_crack_velocity_factors(tip_speed, material, speeds);
    prepared.factor = {0.5 * material.E_star() / A.K_I, 0.5 * material.E_star() / A.K_II};
  }

  SifPair moving_tip_interaction_integral(const PreparedInteractionIntegral &prepared,
                                          const Samples &samples, InteractionIntegralTerms *terms)
  {
    require(!samples.acceleration.empty() && !samples.velocity.empty(),
            "interaction integral: a moving tip needs acceleration, density, velocity and "
            "velocity_gradient samples");
    const TipFrame &frame           = prepared.frame;
    const bool      with_body_force = !samples.body_force.empty();

    double M_grad[2] = {0., 0.}, M_inertia[2] = {0., 0.}, M_body[2] = {0., 0.};
    double M_kinetic[2] = {0., 0.}, M_transient[2] = {0., 0.};

    for (std::size_t k = 0; k < prepared.index.size(); ++k)
      {
        const std::size_t p             = prepared.index[k];
        const double      q             = prepared.q[k];
        const Point2     &grad_q        = prepared.grad_q[k];
        const Tensor2     sigma         = frame.tensor_to_local(samples.stress[p]);
        const Tensor2     grad_u        = frame.tensor_to_local(samples.displacement_gradient[p]);
        const double      e12           = 0.5 * (grad_u[1] + grad_u[2]);
        const Tensor2     eps           = {{grad_u[0], e12, e12, grad_u[3]}};
        const double      rho           = samples.density[p];
        const Point2      inertia_force = frame.vector_to_local(samples.acceleration[p]) * rho;
        const Point2      body =
            with_body_force ? frame.vector_to_local(samples.body_force[p]) : Point2{0., 0.};
        const Point2  velocity      = frame.vector_to_local(samples.velocity[p]);
        const Tensor2 grad_velocity = frame.tensor_to_local(samples.velocity_gradient[p]);

        const double w   = prepared.weight[k];
        const double w_q = prepared.inertia_weight[k];
        for (unsigned int mode = 0; mode < 2; ++mode)
          {
            const RunningCrackField &aux = prepared.running[mode][k];
            const PointTerms         t =
                point_terms(sigma, grad_u, eps, aux, q, grad_q, inertia_force, body);
            const MovingPointTerms m =
                moving_point_terms(rho, grad_u, velocity, grad_velocity, aux, q, grad_q);
            M_grad[mode] += w * t.q_gradient;
            M_inertia[mode] += w_q * t.inertia;
            M_body[mode] += w * t.body_force;
            M_kinetic[mode] += w * m.kinetic;
            M_transient[mode] += w_q * m.transient;
          }
      }

    const double factor[2] = {prepared.factor.K_I, prepared.factor.K_II};
    const auto   scaled    = [&factor](const double(&part)[2]) {
      return SifPair{factor[0] * part[0], factor[1] * part[1]};
    };
    if (terms != nullptr)
      {
        terms->q_gradient       = scaled(M_grad);
        terms->inertia          = scaled(M_inertia);
        terms->body_force       = scaled(M_body);
        terms->kinetic          = scaled(M_kinetic);
        terms->transient        = scaled(M_transient);
        terms->n_used           = prepared.index.size();
        terms->n_skipped_at_tip = prepared.n_skipped_at_tip;
      }
    return {factor[0] * (M_grad[0] + M_inertia[0] + M_body[0] + M_kinetic[0] + M_transient[0]),
            factor[1] * (M_grad[1] + M_inertia[1] + M_body[1] + M_kinetic[1] + M_transient[1])};
  }
} // namespace peridsif::fracture::internal
