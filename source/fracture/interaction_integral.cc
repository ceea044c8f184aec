#include <peridsif/base/exceptions.h>
#include <peridsif/fracture/interaction_integral.h>
#include <peridsif/fracture/williams.h>

#include "interaction_integral_kernel.h"

#include <cmath>
#include <string>

namespace peridsif::fracture
{
  void Samples::resize(const std::size_t n, const bool dynamic, const bool with_body_force,
                       const bool with_velocity)
  {
    position.resize(n);
    weight.resize(n);
    displacement_gradient.resize(n);
    stress.resize(n);
    acceleration.resize(dynamic ? n : 0);
    density.resize(dynamic ? n : 0);
    body_force.resize(with_body_force ? n : 0);
    velocity.resize(with_velocity ? n : 0);
    velocity_gradient.resize(with_velocity ? n : 0);
  }

  void Samples::validate() const
  {
    const std::size_t n     = position.size();
    const auto        check = [n](const std::size_t size, const char *what, const bool optional) {
      require(size == n || (optional && size == 0),
                     std::string("interaction integral samples: ") + what + " has " +
                         std::to_string(size) + " entries for " + std::to_string(n) + " positions" +
                         (optional ? " (it must have one per position, or none)" : ""));
    };
    check(weight.size(), "weight", false);
    check(displacement_gradient.size(), "displacement_gradient", false);
    check(stress.size(), "stress", false);
    check(acceleration.size(), "acceleration", true);
    check(density.size(), "density", true);
    check(body_force.size(), "body_force", true);
    check(velocity.size(), "velocity", true);
    check(velocity_gradient.size(), "velocity_gradient", true);
    require(acceleration.empty() == density.empty(),
            "interaction integral samples: give both acceleration and density, or neither");
    require(velocity.empty() == velocity_gradient.empty(),
            "interaction integral samples: give both velocity and velocity_gradient, or neither");
  }

  PreparedInteractionIntegral prepare_interaction_integral(
    const std::vector<Point2> &position, const std::vector<double> &weight, const TipFrame &frame,
    const QDomain &domain, const ElasticConstants &material, const double tip_speed,
    const double density, const double near_tip_exclusion)
  {
    require(weight.size() == position.size(),
            "interaction integral samples: weight has " + std::to_string(weight.size()) +
                " entries for " + std::to_string(position.size()) + " positions");
    domain.validate();
    material.validate();
    require(std::isfinite(tip_speed) && tip_speed >= 0.,
            "interaction integral: the tip speed must be finite and >= 0, got " +
                std::to_string(tip_speed) + " m/s");
    PreparedInteractionIntegral prepared(frame, domain, material);
    prepared.tip_speed          = tip_speed;
    prepared.density            = density;
    prepared.near_tip_exclusion = near_tip_exclusion;
    prepared.n_samples          = position.size();
    if (tip_speed > 0.)
      {
        internal::prepare_moving_tip(prepared, position, weight);
        return prepared;
      }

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
        prepared.index.push_back(p);
        prepared.weight.push_back(weight[p]);
        prepared.inertia_weight.push_back(weight[p]);
        prepared.q.push_back(domain.value(x));
        prepared.grad_q.push_back(domain.gradient(x));
        for (unsigned int mode = 0; mode < 2; ++mode)
          prepared.williams[mode].push_back(
            williams_field_local(x, mode == 0 ? SifPair{1., 0.} : SifPair{0., 1.}, material));
      }
    // K = (E* / 2) M (THEORY.md sec. 2, the seed's Eq. 20 corrected).
    const double factor = 0.5 * material.E_star();
    prepared.factor     = {factor, factor};
    return prepared;
  }

  SifPair interaction_integral(const PreparedInteractionIntegral &prepared, const Samples &samples,
                               InteractionIntegralTerms *terms)
  {
    samples.validate();
    require(samples.size() == prepared.n_samples,
            "interaction integral: " + std::to_string(samples.size()) +
                " samples for an integral prepared for " + std::to_string(prepared.n_samples));
    if (prepared.tip_speed > 0.)
      return internal::moving_tip_interaction_integral(prepared, samples, terms);

    const TipFrame &frame           = prepared.frame;
    const bool      dynamic         = !samples.acceleration.empty();
    const bool      with_body_force = !samples.body_force.empty();

    double M_grad[2] = {0., 0.}, M_inertia[2] = {0., 0.}, M_body[2] = {0., 0.};

    for (std::size_t k = 0; k < prepared.index.size(); ++k)
      {
        const std::size_t p      = prepared.index[k];
        const double      q      = prepared.q[k];
        const Point2     &grad_q = prepared.grad_q[k];
        const Tensor2     sigma  = frame.tensor_to_local(samples.stress[p]);
        const Tensor2     grad_u = frame.tensor_to_local(samples.displacement_gradient[p]);
        const double      e12    = 0.5 * (grad_u[1] + grad_u[2]);
        const Tensor2     eps    = {{grad_u[0], e12, e12, grad_u[3]}};
        const Point2      inertia_force =
            dynamic ? frame.vector_to_local(samples.acceleration[p]) * samples.density[p]
                     : Point2{0., 0.};
        const Point2 body =
            with_body_force ? frame.vector_to_local(samples.body_force[p]) : Point2{0., 0.};

        const double w = prepared.weight[k];
        for (unsigned int mode = 0; mode < 2; ++mode)
          {
            const internal::PointTerms t = internal::point_terms(
              sigma, grad_u, eps, prepared.williams[mode][k], q, grad_q, inertia_force, body);
            M_grad[mode] += w * t.q_gradient;
            M_inertia[mode] += w * t.inertia;
            M_body[mode] += w * t.body_force;
          }
      }

    const double factor = prepared.factor.K_I;
    if (terms != nullptr)
      {
        terms->q_gradient       = {factor * M_grad[0], factor * M_grad[1]};
        terms->inertia          = {factor * M_inertia[0], factor * M_inertia[1]};
        terms->body_force       = {factor * M_body[0], factor * M_body[1]};
        terms->kinetic          = {0., 0.};
        terms->transient        = {0., 0.};
        terms->n_used           = prepared.index.size();
        terms->n_skipped_at_tip = prepared.n_skipped_at_tip;
      }
    return {factor * (M_grad[0] + M_inertia[0] + M_body[0]),
            factor * (M_grad[1] + M_inertia[1] + M_body[1])};
  }

  InteractionIntegralCoefficients interaction_integral_coefficients(
    const PreparedInteractionIntegral &prepared)
  {
    require(prepared.tip_speed == 0.,
            "interaction integral: the linear form of the fields is that of a stationary tip");
    const TipFrame                 &frame = prepared.frame;
    const std::size_t               n     = prepared.index.size();
    InteractionIntegralCoefficients result;
    for (auto &c : result.of_mode)
      c.resize(n);
    for (std::size_t k = 0; k < n; ++k)
      {
        const double w = prepared.weight[k];
        // the integrand of interaction_integral(prepared, samples) for unit
        // fields, one entry at a time (it is linear in each)
        for (unsigned int j = 0; j < 12; ++j)
          {
            Tensor2 sigma_global{{0., 0., 0., 0.}}, grad_global{{0., 0., 0., 0.}};
            Point2  inertia_global{0., 0.}, body_global{0., 0.};
            if (j < 4)
              sigma_global[j] = 1.;
            else if (j < 8)
              grad_global[j - 4] = 1.;
            else if (j < 10)
              (j == 8 ? inertia_global.x : inertia_global.y) = 1.;
            else
              (j == 10 ? body_global.x : body_global.y) = 1.;
            const Tensor2 sigma         = frame.tensor_to_local(sigma_global);
            const Tensor2 grad_u        = frame.tensor_to_local(grad_global);
            const double  e12           = 0.5 * (grad_u[1] + grad_u[2]);
            const Tensor2 eps           = {{grad_u[0], e12, e12, grad_u[3]}};
            const Point2  inertia_force = frame.vector_to_local(inertia_global);
            const Point2  body          = frame.vector_to_local(body_global);
            for (unsigned int mode = 0; mode < 2; ++mode)
              {
                const internal::PointTerms t =
                  internal::point_terms(sigma, grad_u, eps, prepared.williams[mode][k],
                                        prepared.q[k], prepared.grad_q[k], inertia_force, body);
                InteractionIntegralCoefficients::AtSample &c = result.of_mode[mode][k];
                if (j < 4)
                  c.stress[j] = w * t.q_gradient;
                else if (j < 8)
                  c.displacement_gradient[j - 4] = w * t.q_gradient;
                else if (j < 10)
                  (j == 8 ? c.inertia_force.x : c.inertia_force.y) = w * t.inertia;
                else
                  (j == 10 ? c.body_force.x : c.body_force.y) = w * t.body_force;
              }
          }
      }
    return result;
  }

  SifPair interaction_integral(const Samples &samples, const TipFrame &frame, const QDomain &domain,
                               const ElasticConstants &material, InteractionIntegralTerms *terms,
                               const double tip_speed, const double density,
                               const double near_tip_exclusion)
  {
    samples.validate();
    return interaction_integral(prepare_interaction_integral(samples.position, samples.weight, frame,
                                                             domain, material, tip_speed, density,
                                                             near_tip_exclusion),
                                samples, terms);
  }
} // namespace peridsif::fracture
