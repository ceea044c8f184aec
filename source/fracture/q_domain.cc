#include <peridsif/base/exceptions.h>
#include <peridsif/fracture/q_domain.h>

#include <cmath>
#include <string>

namespace peridsif::fracture
{
  namespace
  {
    /// 1D ramp: 1 for |s| <= a, (b - |s|)/(b - a) for a < |s| < b, 0 beyond.
    double ramp(const double s, const double a, const double b)
    {
      const double t = std::abs(s);
      if (t <= a)
        return 1.;
      if (t < b)
        return (b - t) / (b - a);
      return 0.;
    }

    /// d ramp / ds (the outer one-sided value on the kinks).
    double ramp_derivative(const double s, const double a, const double b)
    {
      const double t = std::abs(s);
      if (t >= a && t < b)
        return (s >= 0. ? -1. : 1.) / (b - a);
      return 0.;
    }

    void check_pair(const std::string &name, const char *what, const double inner,
                    const double outer)
    {
      require(std::isfinite(inner) && std::isfinite(outer) && inner > 0. && outer > inner,
              "q-domain '" + name + "': need 0 < inner " + what + " < outer " + what +
                  ", got inner = " + std::to_string(inner) +
                  " m, outer = " + std::to_string(outer) + " m");
    }
  } // namespace

  QDomain QDomain::make_circle(const std::string &name, const double inner_radius,
                               const double outer_radius)
  {
    QDomain domain;
    domain.name  = name;
    domain.shape = Shape::circle;
    domain.inner = inner_radius;
    domain.outer = outer_radius;
    domain.validate();
    return domain;
  }

  QDomain QDomain::make_square(const std::string &name, const double inner_side,
                               const double outer_side)
  {
    return make_rectangle(name, inner_side, inner_side, outer_side, outer_side);
  }

  QDomain QDomain::make_rectangle(const std::string &name, const double inner_width,
                                  const double inner_height, const double outer_width,
                                  const double outer_height)
  {
    QDomain domain;
    domain.name         = name;
    domain.shape        = Shape::rectangle;
    domain.inner        = inner_width;
    domain.outer        = outer_width;
    domain.inner_height = inner_height;
    domain.outer_height = outer_height;
    domain.validate();
    return domain;
  }

  void QDomain::validate() const
  {
    if (shape == Shape::circle)
      check_pair(name, "radius", inner, outer);
    else
      {
        check_pair(name, "width", inner, outer);
        check_pair(name, "height", inner_height, outer_height);
      }
  }

  bool QDomain::in_support(const Point2 &p) const
  {
    if (shape == Shape::circle)
      return p.norm_square() < outer * outer;
    return std::abs(p.x) < 0.5 * outer && std::abs(p.y) < 0.5 * outer_height;
  }

  double QDomain::value(const Point2 &p) const
  {
    if (shape == Shape::circle)
      return ramp(p.norm(), inner, outer);
    return ramp(p.x, 0.5 * inner, 0.5 * outer) * ramp(p.y, 0.5 * inner_height, 0.5 * outer_height);
  }

  Point2 QDomain::gradient(const Point2 &p) const
  {
    if (shape == Shape::circle)
      {
        const double r = p.norm();
        if (r >= inner && r < outer)
          return p * (-1. / (r * (outer - inner)));
        return {0., 0.};
      }
    const double a1 = 0.5 * inner, b1 = 0.5 * outer;
    const double a2 = 0.5 * inner_height, b2 = 0.5 * outer_height;
    return {ramp_derivative(p.x, a1, b1) * ramp(p.y, a2, b2),
            ramp(p.x, a1, b1) * ramp_derivative(p.y, a2, b2)};
  }

  double QDomain::support_radius() const
  {
    if (shape == Shape::circle)
      return outer;
    return 0.5 * std::hypot(outer, outer_height);
  }

  double QDomain::inner_radius() const
  {
    return shape == Shape::circle ? inner : 0.5 * std::min(inner, inner_height);
  }
} // namespace peridsif::fracture
