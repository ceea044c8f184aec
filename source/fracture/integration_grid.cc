#include <peridsif/base/exceptions.h>
#include <peridsif/fracture/integration_grid.h>

#include <array>
#include <cmath>

namespace peridsif::fracture
{
  QuadratureRule1D gauss_legendre(const unsigned int n_points)
  {
    require(n_points >= 1, "a Gauss-Legendre rule needs at least one point");
    const unsigned int n = n_points;
    QuadratureRule1D   rule;
    rule.points.resize(n);
    rule.weights.resize(n);
    // Roots are symmetric: compute the upper half by Newton from the
    // asymptotic guess cos(pi (i + 3/4) / (n + 1/2)).
    const auto legendre = [n](const double x, double &derivative) {
      // P_n(x) by the recurrence (k+1) P_{k+1} = (2k+1) x P_k - k P_{k-1},
      // and P_n'(x) = n (x P_n - P_{n-1}) / (x^2 - 1).
      double p_previous = 1., p = x;
      for (unsigned int k = 1; k < n; ++k)
        {
          const double p_next = ((2. * k + 1.) * x * p - k * p_previous) / (k + 1.);
          p_previous          = p;
          p                   = p_next;
        }
      derivative = n * (x * p - p_previous) / (x * x - 1.);
      return p;
    };
    for (unsigned int i = 0; i < (n + 1) / 2; ++i)
      {
        double x          = std::cos(M_PI * (i + 0.75) / (n + 0.5));
        double derivative = 0.;
        for (unsigned int iteration = 0; iteration < 100; ++iteration)
          {
            const double dx = legendre(x, derivative) / derivative;
            x -= dx;
            if (std::abs(dx) < 1e-15)
              break;
          }
        legendre(x, derivative);
        const double weight     = 2. / ((1. - x * x) * derivative * derivative);
        rule.points[n - 1 - i]  = x;
        rule.points[i]          = -x;
        rule.weights[n - 1 - i] = weight;
        rule.weights[i]         = weight;
      }
    if (n % 2 == 1)
      rule.points[n / 2] = 0.;
    return rule;
  }

  namespace
  {
    /// Tensor Gauss on the tip-frame rectangle [x0, x1] x [y0, y1].
    void add_rectangle(const TipFrame &frame, const QuadratureRule1D &rule, const double x0,
                       const double x1, const double y0, const double y1, IntegrationPoints &points)
    {
      const double hx = 0.5 * (x1 - x0), hy = 0.5 * (y1 - y0);
      for (std::size_t i = 0; i < rule.points.size(); ++i)
        for (std::size_t j = 0; j < rule.points.size(); ++j)
          {
            const Point2 local{x0 + hx * (rule.points[i] + 1.), y0 + hy * (rule.points[j] + 1.)};
            points.position.push_back(frame.to_global(local));
            points.weight.push_back(rule.weights[i] * rule.weights[j] * hx * hy);
          }
    }

    /**
     * Duffy rule on the tip-frame triangle (0, a, b) with the singular vertex
     * at the tip: x = u a + u v (b - a), dA = u |a x (b - a)| du dv, u = s^2.
     */
    void add_tip_triangle(const TipFrame &frame, const QuadratureRule1D &rule, const Point2 &a,
                          const Point2 &b, IntegrationPoints &points)
    {
      const Point2 edge     = b - a;
      const double jacobian = std::abs(cross(a, edge));
      for (std::size_t i = 0; i < rule.points.size(); ++i)
        for (std::size_t j = 0; j < rule.points.size(); ++j)
          {
            const double s = 0.5 * (rule.points[i] + 1.), ws = 0.5 * rule.weights[i];
            const double v = 0.5 * (rule.points[j] + 1.), wv = 0.5 * rule.weights[j];
            const double u = s * s;
            // du = 2 s ds, dA = u |J| du dv = 2 s^3 |J| ds dv.
            const Point2 local = (a + edge * v) * u;
            points.position.push_back(frame.to_global(local));
            points.weight.push_back(2. * s * s * s * jacobian * ws * wv);
          }
    }
  } // namespace

  IntegrationPoints integration_grid(const TipFrame &frame, const QDomain &domain,
                                     const IntegrationGridOrders &orders)
  {
    domain.validate();
    require(orders.n_radial_inner >= 1 && orders.n_radial_ring >= 1 && orders.n_angular >= 1 &&
                orders.n_rectangle >= 1,
            "integration grid orders must all be at least 1");
    IntegrationPoints points;

    if (domain.shape == QDomain::Shape::circle)
      {
        const QuadratureRule1D inner   = gauss_legendre(orders.n_radial_inner);
        const QuadratureRule1D ring    = gauss_legendre(orders.n_radial_ring);
        const QuadratureRule1D angular = gauss_legendre(orders.n_angular);
        const double           r1 = domain.inner, r2 = domain.outer;
        const std::size_t n = (inner.points.size() + ring.points.size()) * angular.points.size();
        points.position.reserve(n);
        points.weight.reserve(n);
        for (std::size_t k = 0; k < angular.points.size(); ++k)
          {
            const double theta = M_PI * angular.points[k];
            const double w_th  = M_PI * angular.weights[k];
            const Point2 radial{std::cos(theta), std::sin(theta)};
            // Disc r < r1: r = r1 s^2, s in [0, 1]; r dr = 2 r1^2 s^3 ds.
            for (std::size_t i = 0; i < inner.points.size(); ++i)
              {
                const double s = 0.5 * (inner.points[i] + 1.), w_s = 0.5 * inner.weights[i];
                const double r = r1 * s * s;
                points.position.push_back(frame.to_global(radial * r));
                points.weight.push_back(2. * r1 * r1 * s * s * s * w_s * w_th);
              }
            // Annulus r1 < r < r2.
            for (std::size_t i = 0; i < ring.points.size(); ++i)
              {
                const double half = 0.5 * (r2 - r1);
                const double r    = r1 + half * (ring.points[i] + 1.);
                points.position.push_back(frame.to_global(radial * r));
                points.weight.push_back(r * half * ring.weights[i] * w_th);
              }
          }
        return points;
      }

    const QuadratureRule1D      rule = gauss_legendre(orders.n_rectangle);
    const double                a1 = 0.5 * domain.inner, b1 = 0.5 * domain.outer;
    const double                a2 = 0.5 * domain.inner_height, b2 = 0.5 * domain.outer_height;
    const std::array<double, 5> xs         = {{-b1, -a1, 0., a1, b1}};
    const std::array<double, 5> ys         = {{-b2, -a2, 0., a2, b2}};
    const std::size_t           n_per_cell = rule.points.size() * rule.points.size();
    points.position.reserve(20 * n_per_cell);
    points.weight.reserve(20 * n_per_cell);
    for (unsigned int i = 0; i < 4; ++i)
      for (unsigned int j = 0; j < 4; ++j)
        {
          const bool touches_tip = (i == 1 || i == 2) && (j == 1 || j == 2);
          if (!touches_tip)
            {
              add_rectangle(frame, rule, xs[i], xs[i + 1], ys[j], ys[j + 1], points);
              continue;
            }
          // The cell has the tip at one corner: corner a along x'_1, b along
          // x'_2, c opposite; two Duffy triangles (tip, a, c) and (tip, c, b).
          const double x_far = (i == 1) ? xs[i] : xs[i + 1];
          const double y_far = (j == 1) ? ys[j] : ys[j + 1];
          add_tip_triangle(frame, rule, {x_far, 0.}, {x_far, y_far}, points);
          add_tip_triangle(frame, rule, {x_far, y_far}, {0., y_far}, points);
        }
    return points;
  }
} // namespace peridsif::fracture
