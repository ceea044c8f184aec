#include <peridsif/base/exceptions.h>
#include <peridsif/fracture/interaction_integral.h>
#include <peridsif/fracture/williams.h>

#include <string>

namespace peridsif::fracture
{
  void Samples::resize(const std::size_t n, const bool dynamic, const bool with_body_force)
  {
    position.resize(n);
    weight.resize(n);
    displacement_gradient.resize(n);
    stress.resize(n);
    acceleration.resize(dynamic ? n : 0);
    density.resize(dynamic ? n : 0);
    body_force.resize(with_body_force ? n : 0);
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
    require(acceleration.empty() == density.empty(),
            "interaction integral samples: give both acceleration and density, or neither");
  }

  namespace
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
    PointTerms point_terms(const Tensor2 &stress, const Tensor2 &grad_u, const Tensor2 &strain,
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
  } // namespace

  SifPair interaction_integral(const Samples &samples, const TipFrame &frame, const QDomain &domain,
                               const ElasticConstants &material, InteractionIntegralTerms *terms)
  {
    samples.validate();
    domain.validate();
    material.validate();

    const bool dynamic         = !samples.acceleration.empty();
    const bool with_body_force = !samples.body_force.empty();

    double      M_grad[2] = {0., 0.}, M_inertia[2] = {0., 0.}, M_body[2] = {0., 0.};
    std::size_t n_used = 0, n_at_tip = 0;

    for (std::size_t p = 0; p < samples.size(); ++p)
      {
        const Point2 x = frame.to_local(samples.position[p]);
        if (!domain.in_support(x))
          continue;
        if (x.x == 0. && x.y == 0.)
          {
            ++n_at_tip;
            continue;
          }
        ++n_used;

        const double  q      = domain.value(x);
        const Point2  grad_q = domain.gradient(x);
        const Tensor2 sigma  = frame.tensor_to_local(samples.stress[p]);
        const Tensor2 grad_u = frame.tensor_to_local(samples.displacement_gradient[p]);
        const double  e12    = 0.5 * (grad_u[1] + grad_u[2]);
        const Tensor2 eps    = {{grad_u[0], e12, e12, grad_u[3]}};
        const Point2  inertia_force =
            dynamic ? frame.vector_to_local(samples.acceleration[p]) * samples.density[p]
                     : Point2{0., 0.};
        const Point2 body =
            with_body_force ? frame.vector_to_local(samples.body_force[p]) : Point2{0., 0.};

        const double w = samples.weight[p];
        for (unsigned int mode = 0; mode < 2; ++mode)
          {
            const SifPair       unit = mode == 0 ? SifPair{1., 0.} : SifPair{0., 1.};
            const WilliamsField aux  = williams_field_local(x, unit, material);
            const PointTerms    t =
                point_terms(sigma, grad_u, eps, aux, q, grad_q, inertia_force, body);
            M_grad[mode] += w * t.q_gradient;
            M_inertia[mode] += w * t.inertia;
            M_body[mode] += w * t.body_force;
          }
      }

    // K = (E* / 2) M (THEORY.md sec. 2, the seed's Eq. 20 corrected).
    const double factor = 0.5 * material.E_star();
    if (terms != nullptr)
      {
        terms->q_gradient       = {factor * M_grad[0], factor * M_grad[1]};
        terms->inertia          = {factor * M_inertia[0], factor * M_inertia[1]};
        terms->body_force       = {factor * M_body[0], factor * M_body[1]};
        terms->n_used           = n_used;
        terms->n_skipped_at_tip = n_at_tip;
      }
    return {factor * (M_grad[0] + M_inertia[0] + M_body[0]),
            factor * (M_grad[1] + M_inertia[1] + M_body[1])};
  }
} // namespace peridsif::fracture
