// Tests of the fracture module: Williams and running-crack fields, q-functions,
// quadrature grids, the interaction integral (stationary and moving tips) and
// the analytic reference solutions.
#include <peridsif/base/exceptions.h>
#include <peridsif/fracture/analytic.h>
#include <peridsif/fracture/elastic_constants.h>
#include <peridsif/fracture/integration_grid.h>
#include <peridsif/fracture/interaction_integral.h>
#include <peridsif/fracture/q_domain.h>
#include <peridsif/fracture/running_crack.h>
#include <peridsif/fracture/tip_frame.h>
#include <peridsif/fracture/williams.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <vector>

using namespace peridsif;
using namespace peridsif::fracture;

namespace
{
  // The seed's plate material (THEORY.md sec. 4).
  constexpr double seed_E = 199.992e9, seed_nu = 0.3, seed_rho = 5000.;

  ElasticConstants material(const PlaneCondition condition)
  {
    return ElasticConstants(seed_E, seed_nu, condition);
  }

  double norm(const Tensor2 &t)
  {
    return std::sqrt(t[0] * t[0] + t[1] * t[1] + t[2] * t[2] + t[3] * t[3]);
  }

  double max_difference(const Tensor2 &a, const Tensor2 &b)
  {
    double d = 0.;
    for (unsigned int i = 0; i < 4; ++i)
      d = std::max(d, std::abs(a[i] - b[i]));
    return d;
  }

  Point2 polar(const double r, const double theta)
  {
    return {r * std::cos(theta), r * std::sin(theta)};
  }

  /// The case-1 domains A, B, C (CASES.md) and a non-square rectangle.
  std::vector<QDomain> test_domains()
  {
    return {QDomain::make_circle("A", 0.8e-3, 1.0e-3), QDomain::make_circle("B", 1.2e-3, 1.4e-3),
            QDomain::make_square("C", 1.5e-3, 1.7e-3),
            QDomain::make_rectangle("R", 1.2e-3, 0.8e-3, 1.6e-3, 1.4e-3)};
  }

  /// Exact Williams fields (global frame) at the grid points of a domain.
  Samples williams_samples(const TipFrame &frame, const QDomain &domain, const SifPair &sif,
                           const ElasticConstants &elastic, const bool dynamic)
  {
    const IntegrationPoints grid = integration_grid(frame, domain);
    Samples                 samples;
    samples.resize(grid.position.size(), dynamic);
    for (std::size_t p = 0; p < grid.position.size(); ++p)
      {
        const WilliamsField field        = williams_field(grid.position[p], frame, sif, elastic);
        samples.position[p]              = grid.position[p];
        samples.weight[p]                = grid.weight[p];
        samples.displacement_gradient[p] = field.displacement_gradient;
        samples.stress[p]                = field.stress;
        if (dynamic)
          {
            samples.acceleration[p] = {0., 0.};
            samples.density[p]      = seed_rho;
          }
      }
    return samples;
  }

  /// Central differences of a vector field @p f at @p x with step @p h: d f_i / d x_j, row-major.
  template <class Field> Tensor2 central_gradient(const Field &f, const Point2 &x, const double h)
  {
    Tensor2 gradient;
    for (unsigned int j = 0; j < 2; ++j)
      {
        const Point2 step  = j == 0 ? Point2{h, 0.} : Point2{0., h};
        const Point2 plus  = f(x + step);
        const Point2 minus = f(x - step);
        gradient[j]        = (plus.x - minus.x) / (2. * h);
        gradient[2 + j]    = (plus.y - minus.y) / (2. * h);
      }
    return gradient;
  }

  double norm(const Point2 &p)
  {
    return p.norm();
  }

  /// Fractions of c_R of the moving-tip checks (RUNNING_CRACKS.md sec. 2 checks 0.2, 0.5, 0.8).
  const std::vector<double> running_speed_fractions = {0.2, 0.3, 0.5, 0.6, 0.8, 0.9};

  /**
   * The exact running-crack field (global frame) at the grid points of a
   * domain: gradient, stress, velocity -v u_,1, velocity gradient -v u_,1j,
   * acceleration v^2 u_,11, density.
   */
  Samples running_samples(const TipFrame &frame, const QDomain &domain, const SifPair &sif,
                          const double speed, const ElasticConstants &elastic)
  {
    const IntegrationPoints grid = integration_grid(frame, domain);
    Samples                 samples;
    samples.resize(grid.position.size(), true, false, true);
    for (std::size_t p = 0; p < grid.position.size(); ++p)
      {
        const RunningCrackField field =
            running_crack_field(grid.position[p], frame, sif, speed, elastic, seed_rho);
        samples.position[p]              = grid.position[p];
        samples.weight[p]                = grid.weight[p];
        samples.displacement_gradient[p] = field.displacement_gradient;
        samples.stress[p]                = field.stress;
        samples.acceleration[p]          = field.acceleration;
        samples.density[p]               = seed_rho;
        samples.velocity[p]              = field.velocity;
        samples.velocity_gradient[p]     = field.velocity_gradient;
      }
    return samples;
  }
} // namespace

// ---------------------------------------------------------------- quadrature

TEST(GaussLegendre, IntegratesPolynomialsExactly)
{
  // Tolerance 1e-14: an n-point rule is exact for degree 2n - 1; only
  // round-off in the nodes and weights (Newton to 1e-15) remains.
  for (unsigned int n = 1; n <= 40; ++n)
    {
      const QuadratureRule1D rule = gauss_legendre(n);
      ASSERT_EQ(rule.points.size(), n);
      for (unsigned int degree = 0; degree <= 2 * n - 1; ++degree)
        {
          double sum = 0.;
          for (unsigned int i = 0; i < n; ++i)
            sum += rule.weights[i] * std::pow(rule.points[i], degree);
          const double exact = degree % 2 == 1 ? 0. : 2. / (degree + 1.);
          EXPECT_NEAR(sum, exact, 1e-14) << "n = " << n << ", degree = " << degree;
        }
      for (unsigned int i = 1; i < n; ++i)
        EXPECT_LT(rule.points[i - 1], rule.points[i]);
    }
  // The 2-point rule is +-1/sqrt(3): round-off.
  const QuadratureRule1D two = gauss_legendre(2);
  EXPECT_NEAR(two.points[1], 1. / std::sqrt(3.), 1e-15);
  // Degree 2n is not integrated exactly (the test above can fail): x^2 with n = 1.
  const QuadratureRule1D one = gauss_legendre(1);
  EXPECT_GT(std::abs(one.weights[0] * one.points[0] * one.points[0] - 2. / 3.), 0.1);
}

TEST(IntegrationGrid, AreaAndIntegralOfQ)
{
  // Tolerance 1e-12 relative: the area and int q dA are integrals of
  // polynomials in each cell's (radial, Cartesian or Duffy) coordinates,
  // integrated exactly by the Gauss rules; only round-off remains.
  const TipFrame frame({2e-3, -1e-3}, {std::cos(0.7), std::sin(0.7)});
  for (const QDomain &domain : test_domains())
    {
      const IntegrationPoints grid = integration_grid(frame, domain);
      double                  area = 0., integral_q = 0.;
      for (std::size_t p = 0; p < grid.position.size(); ++p)
        {
          const Point2 x = frame.to_local(grid.position[p]);
          EXPECT_TRUE(domain.in_support(x)) << domain.name;
          EXPECT_GT(grid.weight[p], 0.);
          area += grid.weight[p];
          integral_q += grid.weight[p] * domain.value(x);
        }
      double exact_area, exact_q;
      if (domain.shape == QDomain::Shape::circle)
        {
          const double r1 = domain.inner, r2 = domain.outer;
          exact_area = M_PI * r2 * r2;
          // pi r1^2 + 2 pi int_r1^r2 (r2 - r) r dr / (r2 - r1)
          exact_q = M_PI * r1 * r1 +
                    2. * M_PI / (r2 - r1) *
                        (r2 * (r2 * r2 - r1 * r1) / 2. - (r2 * r2 * r2 - r1 * r1 * r1) / 3.);
        }
      else
        {
          exact_area = domain.outer * domain.outer_height;
          // Product of two 1D ramps: int ramp = a + b per direction (half sides a < b).
          exact_q =
              0.25 * (domain.inner + domain.outer) * (domain.inner_height + domain.outer_height);
        }
      EXPECT_NEAR(area / exact_area, 1., 1e-12) << domain.name;
      EXPECT_NEAR(integral_q / exact_q, 1., 1e-12) << domain.name;
    }
}

// ---------------------------------------------------------- elastic constants

TEST(ElasticConstants, HookeLaw)
{
  // THEORY.md sec. 1 example: eps_xx = 1e-6, seed material. Tolerance
  // 0.006 kPa: the quoted values are rounded to 0.01 kPa.
  const Tensor2 grad          = {{1e-6, 0., 0., 0.}};
  const Tensor2 strain_stress = material(PlaneCondition::strain).stress(grad);
  EXPECT_NEAR(strain_stress[0], 269.22e3, 6.);
  EXPECT_NEAR(strain_stress[3], 115.38e3, 6.);
  const Tensor2 plane_stress = material(PlaneCondition::stress).stress(grad);
  EXPECT_NEAR(plane_stress[0], 219.77e3, 6.);
  EXPECT_NEAR(plane_stress[3], 65.93e3, 6.);

  // Uniaxial stress states (tolerance 1e-9 relative: round-off):
  // plane stress eps_yy = -nu eps_xx gives sigma = (E eps, 0);
  // plane strain eps_yy = -nu/(1 - nu) eps_xx gives sigma = (E/(1 - nu^2) eps, 0).
  const double  e  = 1e-4;
  const Tensor2 ps = material(PlaneCondition::stress).stress({{e, 0., 0., -seed_nu * e}});
  EXPECT_NEAR(ps[0] / (seed_E * e), 1., 1e-12);
  EXPECT_NEAR(ps[3] / (seed_E * e), 0., 1e-12);
  const Tensor2 pe =
      material(PlaneCondition::strain).stress({{e, 0., 0., -seed_nu / (1. - seed_nu) * e}});
  EXPECT_NEAR(pe[0] / (seed_E / (1. - seed_nu * seed_nu) * e), 1., 1e-12);
  EXPECT_NEAR(pe[3] / (seed_E * e), 0., 1e-12);
  // A rigid rotation carries no stress (exactly zero by construction).
  const Tensor2 rotation = material(PlaneCondition::strain).stress({{0., -1e-3, 1e-3, 0.}});
  EXPECT_EQ(norm(rotation), 0.);
  // Kolosov constants (exact formulas, round-off).
  EXPECT_NEAR(material(PlaneCondition::strain).kappa(), 1.8, 1e-15);
  EXPECT_NEAR(material(PlaneCondition::stress).kappa(), 2.7 / 1.3, 1e-15);
}

// ------------------------------------------------------------------ tip frame

TEST(TipFrame, RotationsAreConsistent)
{
  // Tolerance 1e-15 (relative): rotations are exact up to round-off.
  const double   phi = 2.3;
  const TipFrame frame({1e-3, 2e-3}, {3. * std::cos(phi), 3. * std::sin(phi)});
  EXPECT_NEAR(frame.direction.norm(), 1., 1e-15);
  // A point ahead of the tip is on the positive x'_1 axis.
  const Point2 ahead = frame.to_local(frame.tip + frame.direction * 1e-3);
  EXPECT_NEAR(ahead.x, 1e-3, 1e-18);
  EXPECT_NEAR(ahead.y, 0., 1e-18);
  // x'_2 is x'_1 turned by +90 degrees.
  const Point2 left = frame.to_local(frame.tip + Point2{-frame.direction.y, frame.direction.x});
  EXPECT_NEAR(left.x, 0., 1e-15);
  EXPECT_NEAR(left.y, 1., 1e-15);
  const Point2 p    = {0.3e-3, -0.7e-3};
  const Point2 back = frame.to_global(frame.to_local(p));
  EXPECT_NEAR(back.x, p.x, 1e-18);
  EXPECT_NEAR(back.y, p.y, 1e-18);
  // Traction: (R sigma R^T)(R n) = R (sigma n).
  const Tensor2 sigma = {{3., 1., 1., -2.}};
  const Point2  n     = {0.6, 0.8};
  const Tensor2 s     = frame.tensor_to_local(sigma);
  const Point2  nl    = frame.vector_to_local(n);
  const Point2  t =
      frame.vector_to_local({sigma[0] * n.x + sigma[1] * n.y, sigma[2] * n.x + sigma[3] * n.y});
  EXPECT_NEAR(s[0] * nl.x + s[1] * nl.y, t.x, 1e-14);
  EXPECT_NEAR(s[2] * nl.x + s[3] * nl.y, t.y, 1e-14);
  // Round trip of a non-symmetric tensor; invariants kept.
  const Tensor2 g  = {{1., 2., -3., 4.}};
  const Tensor2 gl = frame.tensor_to_local(g);
  EXPECT_LT(max_difference(frame.tensor_to_global(gl), g), 1e-14);
  EXPECT_NEAR(gl[0] + gl[3], 5., 1e-14);
  EXPECT_NEAR(gl[0] * gl[3] - gl[1] * gl[2], 10., 1e-13);
  EXPECT_NEAR(gl[1] - gl[2], 5., 1e-14); // the skew part is rotation invariant in 2D
}

// ------------------------------------------------------------ Williams fields

TEST(Williams, GradientMatchesFiniteDifferences)
{
  // Tolerance 1e-7 relative to |grad u|: central differences with step
  // h = 1e-4 r have truncation error ~ (h/r)^2 = 1e-8 and round-off
  // ~ 1e-16 r/h = 1e-12.
  const SifPair sif{1.7e6, -0.9e6};
  for (const PlaneCondition condition : {PlaneCondition::strain, PlaneCondition::stress})
    {
      const ElasticConstants elastic = material(condition);
      for (const double r : {1e-5, 1e-3, 0.2})
        for (const double theta : {-0.9 * M_PI, -0.5 * M_PI, -0.1, 0., 0.3, 0.5 * M_PI, 0.9 * M_PI})
          {
            const Point2  x    = polar(r, theta);
            const Tensor2 grad = williams_field_local(x, sif, elastic).displacement_gradient;
            const double  h    = 1e-4 * r;
            Tensor2       fd;
            for (unsigned int j = 0; j < 2; ++j)
              {
                const Point2 step    = j == 0 ? Point2{h, 0.} : Point2{0., h};
                const Point2 u_plus  = williams_field_local(x + step, sif, elastic).displacement;
                const Point2 u_minus = williams_field_local(x - step, sif, elastic).displacement;
                fd[j]                = (u_plus.x - u_minus.x) / (2. * h);
                fd[2 + j]            = (u_plus.y - u_minus.y) / (2. * h);
              }
            EXPECT_LT(max_difference(grad, fd) / norm(grad), 1e-7)
                << "r = " << r << ", theta = " << theta;
          }
    }
}

TEST(Williams, GradientMatchesTheoryClosedForms)
{
  // THEORY.md sec. 2 gives u_1,1 and u_2,1 in closed form, an expression
  // independent of the code's chain rule. Tolerance 1e-12 relative: round-off.
  for (const PlaneCondition condition : {PlaneCondition::strain, PlaneCondition::stress})
    {
      const ElasticConstants elastic = material(condition);
      const double           kappa   = elastic.kappa();
      const double           A       = 1. / (2. * elastic.G() * std::sqrt(2. * M_PI));
      const double           KI = 2.1e6, KII = 0.6e6;
      for (const double theta : {-2.5, -1., 0., 0.4, 1.9, 3.})
        {
          const double r  = 3e-4;
          const double ch = std::cos(theta / 2), sh = std::sin(theta / 2), c = std::cos(theta);
          const double s2 = std::sin(theta) * std::sin(theta);
          const double u11 =
              A / std::sqrt(r) *
              (KI * ch * (0.5 * (kappa - c) - s2) - KII * sh * (0.5 * (kappa + 2. + c) - s2));
          const double u21 =
              -A / std::sqrt(r) *
              (KI * sh * (0.5 * (kappa - c) + s2) + KII * ch * (0.5 * (kappa - 2. + c) + s2));
          const Tensor2 g =
              williams_field_local(polar(r, theta), {KI, KII}, elastic).displacement_gradient;
          EXPECT_NEAR(g[0], u11, 1e-12 * norm(g));
          EXPECT_NEAR(g[2], u21, 1e-12 * norm(g));
        }
    }
}

TEST(Williams, StressIsHookeOfGradient)
{
  // The closed-form Williams stress and C : sym(grad u) come from different
  // formulas; they agree to round-off (tolerance 1e-12 relative) only if
  // kappa, G and the plane condition are consistent.
  for (const PlaneCondition condition : {PlaneCondition::strain, PlaneCondition::stress})
    {
      const ElasticConstants elastic = material(condition);
      for (const SifPair sif : {SifPair{1e6, 0.}, SifPair{0., 1e6}, SifPair{-0.4e6, 2.2e6}})
        for (const double theta : {-3.0, -2., -0.7, 0., 0.5, 1.6, 2.8})
          {
            const WilliamsField field = williams_field_local(polar(2e-4, theta), sif, elastic);
            const Tensor2       hooke = elastic.stress(field.displacement_gradient);
            EXPECT_LT(max_difference(field.stress, hooke), 1e-12 * norm(field.stress));
          }
    }
  // And the other plane condition's Hooke law does NOT match (so the check can fail).
  const WilliamsField field =
      williams_field_local(polar(2e-4, 0.5), {1e6, 0.}, material(PlaneCondition::strain));
  const Tensor2 wrong = material(PlaneCondition::stress).stress(field.displacement_gradient);
  EXPECT_GT(max_difference(field.stress, wrong), 1e-3 * norm(field.stress));
}

TEST(Williams, TractionFreeFacesAndEquilibrium)
{
  const ElasticConstants elastic = material(PlaneCondition::strain);
  const SifPair          sif{1.3e6, 0.8e6};
  const double           r     = 5e-4;
  const double           scale = std::hypot(sif.K_I, sif.K_II) / std::sqrt(2. * M_PI * r);
  // Crack faces theta = +pi (y = +0) and -pi (y = -0): sigma_22 = sigma_12 = 0.
  // Tolerance 1e-14 of the stress scale: cos(pi/2) = 6e-17 is the only error.
  const WilliamsField upper = williams_field_local({-r, 0.}, sif, elastic);
  const WilliamsField lower = williams_field_local({-r, -0.}, sif, elastic);
  for (const WilliamsField &face : {upper, lower})
    {
      EXPECT_NEAR(face.stress[3], 0., 1e-14 * scale);
      EXPECT_NEAR(face.stress[1], 0., 1e-14 * scale);
    }
  // The faces are distinct: opening u_2(+pi) - u_2(-pi) = 2 A sqrt(r) K_I (kappa + 1),
  // sliding u_1(+pi) - u_1(-pi) = 2 A sqrt(r) K_II (kappa + 1). Round-off, 1e-12.
  const double A       = 1. / (2. * elastic.G() * std::sqrt(2. * M_PI));
  const double opening = 2. * A * std::sqrt(r) * (elastic.kappa() + 1.);
  EXPECT_NEAR((upper.displacement.y - lower.displacement.y) / (opening * sif.K_I), 1., 1e-12);
  EXPECT_NEAR((upper.displacement.x - lower.displacement.x) / (opening * sif.K_II), 1., 1e-12);
  // Sign convention: K_II > 0 gives sigma'_12 > 0 ahead of the tip.
  EXPECT_GT(williams_field_local({r, 0.}, {0., 1e6}, elastic).stress[1], 0.);

  // div sigma = 0 by central differences: tolerance 1e-7 of scale / r
  // (truncation ~ (h/r)^2 = 1e-8 with h = 1e-4 r).
  for (const double theta : {-2.8, -1.5, -0.2, 0., 0.9, 2.0, 2.8})
    {
      const Point2 x = polar(r, theta);
      const double h = 1e-4 * r;
      const auto s = [&](const Point2 &p) { return williams_field_local(p, sif, elastic).stress; };
      const Tensor2 sx_plus = s(x + Point2{h, 0.}), sx_minus = s(x - Point2{h, 0.});
      const Tensor2 sy_plus = s(x + Point2{0., h}), sy_minus = s(x - Point2{0., h});
      const double  div_1       = (sx_plus[0] - sx_minus[0] + sy_plus[1] - sy_minus[1]) / (2. * h);
      const double  div_2       = (sx_plus[2] - sx_minus[2] + sy_plus[3] - sy_minus[3]) / (2. * h);
      const double  local_scale = norm(s(x)) / r;
      EXPECT_LT(std::abs(div_1), 1e-7 * local_scale) << theta;
      EXPECT_LT(std::abs(div_2), 1e-7 * local_scale) << theta;
      // The derivative itself is not small (the check can fail).
      EXPECT_GT(std::abs(sx_plus[0] - sx_minus[0]) / (2. * h), 1e-2 * local_scale) << theta;
    }
}

TEST(Williams, GlobalFieldIsRotatedLocalField)
{
  // Tolerance 1e-7 relative (finite differences as above) for the gradient
  // of the global displacement; 1e-13 for the rotation identities.
  const ElasticConstants elastic = material(PlaneCondition::stress);
  const TipFrame         frame({4e-3, -2e-3}, {-1., 2.});
  const SifPair          sif{0.8e6, 1.4e6};
  for (const Point2 local : {polar(3e-4, 0.4), polar(1e-3, -2.), polar(2e-4, 2.9)})
    {
      const Point2        x      = frame.to_global(local);
      const WilliamsField global = williams_field(x, frame, sif, elastic);
      const WilliamsField here   = williams_field_local(local, sif, elastic);
      EXPECT_LT(max_difference(frame.tensor_to_local(global.stress), here.stress),
                1e-13 * norm(here.stress));
      const double h = 1e-4 * local.norm();
      Tensor2      fd;
      for (unsigned int j = 0; j < 2; ++j)
        {
          const Point2 step = j == 0 ? Point2{h, 0.} : Point2{0., h};
          const Point2 up   = williams_field(x + step, frame, sif, elastic).displacement;
          const Point2 um   = williams_field(x - step, frame, sif, elastic).displacement;
          fd[j]             = (up.x - um.x) / (2. * h);
          fd[2 + j]         = (up.y - um.y) / (2. * h);
        }
      EXPECT_LT(max_difference(global.displacement_gradient, fd) / norm(fd), 1e-7);
      // The global stress is Hooke of the global gradient (frame-independent law).
      EXPECT_LT(max_difference(global.stress, elastic.stress(global.displacement_gradient)),
                1e-12 * norm(global.stress));
    }
}

// -------------------------------------------------------------- running cracks

TEST(Williams, SecondDerivativesMatchFiniteDifferences)
{
  // u_i,1j of the Williams field against central differences of the analytic
  // gradient: tolerance 1e-7 relative to |u_,1j| (h = 1e-4 r: truncation
  // ~ (h/r)^2 = 1e-8, round-off ~ 1e-16 r/h = 1e-12).
  const SifPair sif{1.7e6, -0.9e6};
  double        worst = 0.;
  for (const PlaneCondition condition : {PlaneCondition::strain, PlaneCondition::stress})
    {
      const ElasticConstants elastic = material(condition);
      for (const double r : {1e-5, 1e-3})
        for (const double theta : {-0.9 * M_PI, -0.5 * M_PI, -0.1, 0., 0.3, 0.5 * M_PI, 0.9 * M_PI})
          {
            const Point2  x   = polar(r, theta);
            const Tensor2 u1j = williams_displacement_x1_gradient_local(x, sif, elastic);
            const Tensor2 fd  = central_gradient(
                [&](const Point2 &p) {
                  const Tensor2 g = williams_field_local(p, sif, elastic).displacement_gradient;
                  return Point2{g[0], g[2]};
                },
                x, 1e-4 * r);
            const double error = max_difference(u1j, fd) / norm(u1j);
            worst              = std::max(worst, error);
            EXPECT_LT(error, 1e-7) << "r = " << r << ", theta = " << theta;
          }
    }
  std::printf("[ measured ] Williams u_,1j against central differences: %.2e\n", worst);
}

TEST(RunningCrack, GradientsMatchFiniteDifferences)
{
  // The analytic gradient against central differences of the displacement,
  // and u_i,1j against central differences of the analytic gradient.
  // Tolerance 1e-7 relative (h = 1e-4 r: truncation ~ (h/r)^2 = 1e-8).
  const SifPair sif{1.3e6, 0.7e6};
  double        worst = 0.;
  for (const PlaneCondition condition : {PlaneCondition::strain, PlaneCondition::stress})
    for (const double fraction : running_speed_fractions)
      {
        const ElasticConstants elastic = material(condition);
        const double           speed   = fraction * wave_speeds(elastic, seed_rho).rayleigh;
        const auto             field   = [&](const Point2 &p) {
          return running_crack_field_local(p, sif, speed, elastic, seed_rho);
        };
        for (const double theta : {-0.95 * M_PI, -2., -0.4, 0., 0.7, 2.2, 0.95 * M_PI})
          {
            const double            r       = 8e-4;
            const Point2            x       = polar(r, theta);
            const RunningCrackField f       = field(x);
            const Tensor2           grad_fd = central_gradient(
                [&](const Point2 &p) { return field(p).displacement; }, x, 1e-4 * r);
            const Tensor2 u1j_fd = central_gradient(
                [&](const Point2 &p) {
                  const Tensor2 g = field(p).displacement_gradient;
                  return Point2{g[0], g[2]};
                },
                x, 1e-4 * r);
            Tensor2 u1j = f.velocity_gradient;
            for (double &entry : u1j)
              entry /= -speed;
            const double e_grad =
                max_difference(f.displacement_gradient, grad_fd) / norm(f.displacement_gradient);
            const double e_u1j = max_difference(u1j, u1j_fd) / norm(u1j);
            worst              = std::max({worst, e_grad, e_u1j});
            EXPECT_LT(e_grad, 1e-7) << fraction << " " << theta;
            EXPECT_LT(e_u1j, 1e-7) << fraction << " " << theta;
            // u_,11 and the time derivatives are consistent: u_t = -v u_,1, u_tt = v^2 u_,11.
            EXPECT_NEAR(f.displacement_x1x1.x, u1j[0], 1e-14 * norm(u1j));
            EXPECT_NEAR(f.displacement_x1x1.y, u1j[2], 1e-14 * norm(u1j));
            EXPECT_EQ(f.velocity.x, -speed * f.displacement_gradient[0]);
            EXPECT_EQ(f.velocity.y, -speed * f.displacement_gradient[2]);
            EXPECT_EQ(f.acceleration.x, speed * speed * f.displacement_x1x1.x);
            EXPECT_EQ(f.acceleration.y, speed * speed * f.displacement_x1x1.y);
          }
      }
  std::printf("[ measured ] running-crack gradients against central differences: %.2e\n", worst);
}

TEST(RunningCrack, StressIsHookeOfGradient)
{
  // The closed-form stress of RUNNING_CRACKS.md sec. 2 (in gamma, theta_d,
  // theta_s) against C : sym(grad u) of the complex-variable displacement:
  // two different formulas. Tolerance 1e-6 (the brief's) relative to the
  // stress scale |K| / sqrt(2 pi r) (not to |sigma|, which vanishes on the
  // faces in mode I; the 1/D cancellation costs about 1e-16 (c_s/v)^2 there).
  double worst = 0.;
  for (const PlaneCondition condition : {PlaneCondition::strain, PlaneCondition::stress})
    for (const double fraction : running_speed_fractions)
      {
        const ElasticConstants elastic = material(condition);
        const double           speed   = fraction * wave_speeds(elastic, seed_rho).rayleigh;
        for (const SifPair sif : {SifPair{1e6, 0.}, SifPair{0., 1e6}, SifPair{1.3e6, 0.7e6}})
          for (const double theta : {-M_PI, -3.0, -2., -0.7, 0., 0.5, 1.6, 2.8, M_PI})
            {
              const RunningCrackField field =
                  running_crack_field_local(polar(2e-4, theta), sif, speed, elastic, seed_rho);
              const Tensor2 hooke = elastic.stress(field.displacement_gradient);
              const double  scale = std::hypot(sif.K_I, sif.K_II) / std::sqrt(2. * M_PI * 2e-4);
              const double  error = max_difference(field.stress, hooke) / scale;
              worst               = std::max(worst, error);
              EXPECT_LT(error, 1e-6) << fraction << " " << theta;
            }
      }
  std::printf("[ measured ] running-crack stress against Hooke's law: %.2e\n", worst);
}

TEST(RunningCrack, EquationOfMotionInTheMovingFrame)
{
  // sigma_ij,j = rho v^2 u_i,11 (steady state, d/dt = -v d/dx_1), the
  // divergence by central differences of the analytic stress with
  // h = 1e-4 r: truncation ~ (h/r)^2 = 1e-8 and round-off ~ 1e-16 r/h = 1e-12
  // of |sigma|/r; tolerance 1e-7 of |sigma|/r.
  const SifPair sif{1.3e6, 0.7e6};
  double        worst = 0., smallest_inertia = 1.;
  for (const PlaneCondition condition : {PlaneCondition::strain, PlaneCondition::stress})
    for (const double fraction : running_speed_fractions)
      {
        const ElasticConstants elastic = material(condition);
        const double           speed   = fraction * wave_speeds(elastic, seed_rho).rayleigh;
        const auto             stress  = [&](const Point2 &p) {
          return running_crack_field_local(p, sif, speed, elastic, seed_rho).stress;
        };
        for (const double theta : {-2.8, -1.5, -0.2, 0., 0.9, 2.0, 2.8})
          {
            const double  r = 5e-4, h = 1e-4 * r;
            const Point2  x       = polar(r, theta);
            const Tensor2 sx_plus = stress(x + Point2{h, 0.}), sx_minus = stress(x - Point2{h, 0.});
            const Tensor2 sy_plus = stress(x + Point2{0., h}), sy_minus = stress(x - Point2{0., h});
            const Point2  div = {(sx_plus[0] - sx_minus[0] + sy_plus[1] - sy_minus[1]) / (2. * h),
                                 (sx_plus[2] - sx_minus[2] + sy_plus[3] - sy_minus[3]) / (2. * h)};
            const Point2  inertia =
                running_crack_field_local(x, sif, speed, elastic, seed_rho).acceleration * seed_rho;
            const double scale = norm(stress(x)) / r;
            const double error = norm(div - inertia) / scale;
            worst              = std::max(worst, error);
            EXPECT_LT(error, 1e-7) << fraction << " " << theta;
            // The inertia is not small (the check can fail): above 1e-3 |sigma|/r,
            // 1e4 times the tolerance (it scales like (v/c_s)^2: 3e-3 at 0.2 c_R).
            EXPECT_GT(norm(inertia), 1e-3 * scale) << fraction << " " << theta;
            smallest_inertia = std::min(smallest_inertia, norm(inertia) / scale);
          }
      }
  std::printf("[ measured ] running-crack div sigma - rho v^2 u_,11: %.2e of |sigma|/r (inertia "
              ">= %.2e of it)\n",
              worst, smallest_inertia);
}

TEST(RunningCrack, TractionFreeFacesAndTipStresses)
{
  // Faces theta = +-pi: sigma_22 = sigma_12 = 0 (tolerance 1e-12 of the
  // stress scale: cos(pi/2) ~ 6e-17 amplified by the 1/D ~ 1e2 cancellation).
  // Ahead of the tip: sigma_22 sqrt(2 pi x) = K_I, sigma_12 sqrt(2 pi x) = K_II
  // (round-off, 1e-12 relative).
  const SifPair sif{1.3e6, 0.7e6};
  for (const PlaneCondition condition : {PlaneCondition::strain, PlaneCondition::stress})
    for (const double fraction : running_speed_fractions)
      {
        const ElasticConstants elastic = material(condition);
        const double           speed   = fraction * wave_speeds(elastic, seed_rho).rayleigh;
        for (const double r : {1e-4, 2e-3})
          {
            const double scale = std::hypot(sif.K_I, sif.K_II) / std::sqrt(2. * M_PI * r);
            for (const Point2 face : {Point2{-r, 0.}, Point2{-r, -0.}})
              {
                const Tensor2 s =
                    running_crack_field_local(face, sif, speed, elastic, seed_rho).stress;
                EXPECT_NEAR(s[3], 0., 1e-12 * scale) << fraction;
                EXPECT_NEAR(s[1], 0., 1e-12 * scale) << fraction;
              }
            const Tensor2 ahead =
                running_crack_field_local({r, 0.}, sif, speed, elastic, seed_rho).stress;
            EXPECT_NEAR(ahead[3] * std::sqrt(2. * M_PI * r) / sif.K_I, 1., 1e-12) << fraction;
            EXPECT_NEAR(ahead[1] * std::sqrt(2. * M_PI * r) / sif.K_II, 1., 1e-12) << fraction;
          }
      }
}

TEST(RunningCrack, ReducesToWilliams)
{
  // The running fields differ from Williams' by O((v/c_s)^2): at 1e-2 c_R
  // by less than 1e-3 (measured 5e-5 to 1.1e-4; 2e-6 to 4.6e-6 at 2e-3 c_R);
  // the difference falls like v^2 (the ratio within 10 % of (10/2)^2 = 25). Below 1e-3 c_R the
  // Williams fields are used (exactly equal) with u_t = -v u_,1, u_tt = v^2 u_,11 of Williams'.
  const SifPair sif{1.3e6, 0.7e6};
  for (const PlaneCondition condition : {PlaneCondition::strain, PlaneCondition::stress})
    {
      const ElasticConstants elastic    = material(condition);
      const double           c_R        = wave_speeds(elastic, seed_rho).rayleigh;
      const auto             difference = [&](const double speed, const Point2 &x) {
        const RunningCrackField running =
            running_crack_field_local(x, sif, speed, elastic, seed_rho);
        const WilliamsField williams = williams_field_local(x, sif, elastic);
        return std::max(
                        {max_difference(running.stress, williams.stress) / norm(williams.stress),
             max_difference(running.displacement_gradient, williams.displacement_gradient) /
                 norm(williams.displacement_gradient),
             norm(running.displacement - williams.displacement) / norm(williams.displacement)});
      };
      for (const double theta : {-3.0, -1.2, 0., 0.6, 2.5})
        {
          const Point2 x      = polar(3e-4, theta);
          const double coarse = difference(1e-2 * c_R, x), fine = difference(2e-3 * c_R, x);
          EXPECT_LT(coarse, 1e-3) << theta;
          EXPECT_NEAR(coarse / fine, 25., 2.5) << theta;
          std::printf("[ measured ] theta %5.2f: running - Williams %.2e (1e-2 c_R), %.2e "
                      "(2e-3 c_R)\n",
                      theta, coarse, fine);

          const double            slow = 0.5e-3 * c_R;
          const RunningCrackField below =
              running_crack_field_local(x, sif, slow, elastic, seed_rho);
          const WilliamsField williams = williams_field_local(x, sif, elastic);
          const Tensor2       u1j      = williams_displacement_x1_gradient_local(x, sif, elastic);
          EXPECT_EQ(below.stress, williams.stress);
          EXPECT_EQ(below.displacement_gradient, williams.displacement_gradient);
          EXPECT_EQ(below.velocity.x, -slow * williams.displacement_gradient[0]);
          EXPECT_EQ(below.acceleration.y, slow * slow * u1j[2]);
          EXPECT_EQ(below.velocity_gradient[3], -slow * u1j[3]);
        }
    }
}

TEST(RunningCrack, GlobalFieldIsRotatedLocalField)
{
  // Round-off (1e-13 relative): the global wrapper only rotates.
  const ElasticConstants  elastic = material(PlaneCondition::strain);
  const TipFrame          frame({4e-3, -2e-3}, {-1., 2.});
  const double            speed = 0.4 * wave_speeds(elastic, seed_rho).rayleigh;
  const Point2            local = polar(5e-4, 2.1);
  const RunningCrackField g =
      running_crack_field(frame.to_global(local), frame, {1e6, 2e6}, speed, elastic, seed_rho);
  const RunningCrackField l =
      running_crack_field_local(local, {1e6, 2e6}, speed, elastic, seed_rho);
  EXPECT_LT(max_difference(frame.tensor_to_local(g.stress), l.stress), 1e-13 * norm(l.stress));
  EXPECT_LT(max_difference(frame.tensor_to_local(g.velocity_gradient), l.velocity_gradient),
            1e-13 * norm(l.velocity_gradient));
  EXPECT_LT(norm(frame.vector_to_local(g.acceleration) - l.acceleration),
            1e-13 * norm(l.acceleration));
  EXPECT_LT(norm(frame.vector_to_local(g.velocity) - l.velocity), 1e-13 * norm(l.velocity));
}

TEST(RunningCrack, FreundUniversalFunction)
{
  // RUNNING_CRACKS.md sec. 1 table (nu = 0.3, plane strain), 4 decimals:
  // tolerance 1e-4 (rounding 5e-5 plus margin).
  const ElasticConstants    elastic       = material(PlaneCondition::strain);
  const WaveSpeeds          speeds        = wave_speeds(elastic, seed_rho);
  const std::vector<double> table         = {0.9406, 0.8777, 0.8106, 0.7384, 0.6599,
                                             0.5729, 0.4745, 0.3588, 0.2135};
  const std::vector<double> approximation = {0.9232, 0.8429, 0.7587, 0.6701, 0.5765,
                                             0.4772, 0.3713, 0.2575, 0.1344};
  double                    worst         = 0.;
  for (unsigned int i = 0; i < table.size(); ++i)
    {
      const double v = 0.1 * (i + 1) * speeds.rayleigh;
      const double k = freund_k(v, elastic, seed_rho);
      worst          = std::max(worst, std::abs(k - table[i]));
      EXPECT_NEAR(k, table[i], 1e-4) << "v/c_R = " << 0.1 * (i + 1);
      // The table's second row is the prefactor alone (same 4 decimals).
      EXPECT_NEAR((1. - v / speeds.rayleigh) / std::sqrt(1. - v / speeds.dilatational),
                  approximation[i], 1e-4);
      // Plane stress differs by less than 0.005 (the notes' claim).
      const ElasticConstants plane_stress = material(PlaneCondition::stress);
      const double v_stress = 0.1 * (i + 1) * wave_speeds(plane_stress, seed_rho).rayleigh;
      EXPECT_LT(std::abs(freund_k(v_stress, plane_stress, seed_rho) - k), 5e-3);
      // k_II / k = sqrt(1 - v/c_d) / sqrt(1 - v/c_s) (same S; round-off, 1e-14).
      EXPECT_NEAR(freund_k_II(v, elastic, seed_rho) / k,
                  std::sqrt((1. - v / speeds.dilatational) / (1. - v / speeds.shear)), 1e-14);
    }
  std::printf("[ measured ] k(v) against the table: largest difference %.2e\n", worst);
  EXPECT_EQ(freund_k(0., elastic, seed_rho), 1.);
  EXPECT_EQ(freund_k_II(0., elastic, seed_rho), 1.);

  // The quadrature against an independent brute-force rule for S(1/v): the
  // midpoint rule on 4e6 cells (error ~ h^(3/2) at the square-root ends,
  // about 1e-10 relative), tolerance 1e-8 relative on k.
  for (const double fraction : {0.3, 0.6, 0.9})
    {
      const double      v = fraction * speeds.rayleigh;
      const double      a = 1. / speeds.dilatational, b = 1. / speeds.shear;
      const std::size_t n        = 4000000;
      const double      h        = (b - a) / n;
      double            integral = 0.;
      for (std::size_t i = 0; i < n; ++i)
        {
          const double eta   = a + (i + 0.5) * h;
          const double theta = std::atan2(4. * eta * eta * std::sqrt(eta * eta - a * a) *
                                              std::sqrt(b * b - eta * eta),
                                          std::pow(b * b - 2. * eta * eta, 2));
          integral += h * theta / (1. / v - eta);
        }
      const double k = (1. - v / speeds.rayleigh) / std::sqrt(1. - v / speeds.dilatational) *
                       std::exp(integral / M_PI);
      EXPECT_NEAR(freund_k(v, elastic, seed_rho) / k, 1., 1e-8) << fraction;
      std::printf("[ measured ] k(%.1f c_R): Gauss %.12f, midpoint %.12f\n", fraction,
                  freund_k(v, elastic, seed_rho), k);
    }
}

TEST(RunningCrack, FreundRunningSif)
{
  // K_stat(t) before tau, k(v) K_stat(t) after, t from the wave's arrival
  // (exact: the same products).
  const ElasticConstants elastic = material(PlaneCondition::strain);
  const double           v       = 0.5 * wave_speeds(elastic, seed_rho).rayleigh;
  const double           sigma = 2e6, tau = 3e-6;
  const double           k = freund_k(v, elastic, seed_rho);
  EXPECT_EQ(freund_running_sif(sigma, 0., tau, v, elastic, seed_rho), 0.);
  EXPECT_EQ(freund_running_sif(sigma, -1e-6, tau, v, elastic, seed_rho), 0.);
  for (const double t : {1e-6, 2.9e-6, 3e-6, 5e-6, 1e-5})
    {
      const double K_stat = freund_mode_I_sif(sigma, t, elastic, seed_rho);
      EXPECT_EQ(freund_running_sif(sigma, t, tau, v, elastic, seed_rho),
                t < tau ? K_stat : k * K_stat);
    }
  // tau = 0: running from the start.
  EXPECT_EQ(freund_running_sif(sigma, 1e-6, 0., v, elastic, seed_rho),
            k * freund_mode_I_sif(sigma, 1e-6, elastic, seed_rho));
}

TEST(RunningCrack, VelocityFactorsAndEnergyReleaseRate)
{
  // RUNNING_CRACKS.md sec. 2 values (nu = 0.3, plane strain), 4 decimals:
  // tolerance 1e-4.
  const ElasticConstants                   elastic = material(PlaneCondition::strain);
  const WaveSpeeds                         speeds  = wave_speeds(elastic, seed_rho);
  const std::vector<std::array<double, 3>> table   = {
        {{0.3, 1.0619, 1.0314}}, {{0.6, 1.3374, 1.1639}}, {{0.9, 3.2635, 2.0083}}};
  for (const auto &[fraction, A_I, A_II] : table)
    {
      const SifPair A =
          running_crack_velocity_factors(fraction * speeds.rayleigh, elastic, seed_rho);
      EXPECT_NEAR(A.K_I, A_I, 1e-4) << fraction;
      EXPECT_NEAR(A.K_II, A_II, 1e-4) << fraction;
    }
  // G against Freund's form v^2 (alpha_d K_I^2 + alpha_s K_II^2) / (2 mu c_s^2 D)
  // with D computed directly (its cancellation is harmless at these speeds:
  // tolerance 1e-10 relative).
  const SifPair K{1.3e6, 0.7e6};
  for (const PlaneCondition condition : {PlaneCondition::strain, PlaneCondition::stress})
    for (const double fraction : running_speed_fractions)
      {
        const ElasticConstants e  = material(condition);
        const WaveSpeeds       c  = wave_speeds(e, seed_rho);
        const double           v  = fraction * c.rayleigh;
        const double           ad = std::sqrt(1. - v * v / (c.dilatational * c.dilatational));
        const double           as = std::sqrt(1. - v * v / (c.shear * c.shear));
        const double           D  = 4. * ad * as - (1. + as * as) * (1. + as * as);
        const double           G  = v * v * (ad * K.K_I * K.K_I + as * K.K_II * K.K_II) /
                         (2. * e.G() * c.shear * c.shear * D);
        EXPECT_NEAR(running_crack_energy_release_rate(K, v, e, seed_rho) / G, 1., 1e-10);
      }
  // v -> 0: A = 1 and G = (K_I^2 + K_II^2) / E* (round-off, 1e-12; at 1e-6 c_R
  // the factors differ from 1 by O((v/c_s)^2) = 1e-12).
  for (const PlaneCondition condition : {PlaneCondition::strain, PlaneCondition::stress})
    for (const double fraction : {0., 1e-6})
      {
        const ElasticConstants e = material(condition);
        const double           v = fraction * wave_speeds(e, seed_rho).rayleigh;
        const SifPair          A = running_crack_velocity_factors(v, e, seed_rho);
        EXPECT_NEAR(A.K_I, 1., 1e-12);
        EXPECT_NEAR(A.K_II, 1., 1e-12);
        EXPECT_NEAR(running_crack_energy_release_rate(K, v, e, seed_rho) * e.E_star() /
                        (K.K_I * K.K_I + K.K_II * K.K_II),
                    1., 1e-12);
      }
}

// ------------------------------------------------------------------ q domain

TEST(QDomain, ValuesAndGradients)
{
  // Exact piecewise-linear values (tolerance 1e-12: round-off).
  const QDomain circle = QDomain::make_circle("B", 1.2e-3, 1.4e-3);
  EXPECT_DOUBLE_EQ(circle.value({0.5e-3, 0.}), 1.);
  EXPECT_NEAR(circle.value(polar(1.3e-3, 2.)), 0.5, 1e-12);
  EXPECT_EQ(circle.value({1.5e-3, 0.}), 0.);
  const Point2 g = circle.gradient(polar(1.3e-3, 2.));
  EXPECT_NEAR(g.x, -std::cos(2.) / 0.2e-3, 1e-12 / 0.2e-3);
  EXPECT_NEAR(g.y, -std::sin(2.) / 0.2e-3, 1e-12 / 0.2e-3);
  EXPECT_EQ(circle.gradient({0.5e-3, 0.1e-3}).x, 0.);
  EXPECT_FALSE(circle.in_support({1.4e-3, 0.}));

  const QDomain rectangle = QDomain::make_rectangle("R", 1.2e-3, 0.8e-3, 1.6e-3, 1.4e-3);
  // Half sides: x: 0.6 -> 0.8 mm, y: 0.4 -> 0.7 mm.
  EXPECT_DOUBLE_EQ(rectangle.value({0.5e-3, -0.3e-3}), 1.);
  EXPECT_NEAR(rectangle.value({-0.7e-3, 0.55e-3}), 0.5 * 0.5, 1e-12);
  const Point2 gr = rectangle.gradient({-0.7e-3, 0.55e-3});
  EXPECT_NEAR(gr.x, 0.5 / 0.2e-3, 1e-9);
  EXPECT_NEAR(gr.y, -0.5 / 0.3e-3, 1e-9);
  // Gradient against central differences inside the ramps (linear: round-off, 1e-6 relative).
  const double h = 1e-9;
  for (const Point2 p : {Point2{0.7e-3, 0.1e-3}, Point2{-0.2e-3, -0.6e-3}, Point2{0.75e-3, 0.5e-3}})
    {
      const Point2 grad = rectangle.gradient(p);
      EXPECT_NEAR(grad.x,
                  (rectangle.value(p + Point2{h, 0.}) - rectangle.value(p - Point2{h, 0.})) /
                      (2. * h),
                  1e-6 * 5e3);
      EXPECT_NEAR(grad.y,
                  (rectangle.value(p + Point2{0., h}) - rectangle.value(p - Point2{0., h})) /
                      (2. * h),
                  1e-6 * 5e3);
    }
  EXPECT_FALSE(rectangle.in_support({0.9e-3, 0.}));
  EXPECT_TRUE(rectangle.in_support({0.79e-3, 0.69e-3}));
}

// -------------------------------------------------------- interaction integral

TEST(InteractionIntegral, RecoversWilliamsK)
{
  // Exact Williams fields at the grid's Gauss points: the domain integral
  // has a smooth integrand on every cell (the singularity is only in the
  // q = 1 region, where q_,j = 0), so Gauss quadrature converges
  // exponentially. Tolerance 1e-6 of |K| (the brief's; measured ~1e-12).
  const std::vector<SifPair>  sifs   = {{1e6, 0.}, {0., 1e6}, {2.3e6, -1.1e6}, {-0.7e6, 1.9e6}};
  const std::vector<TipFrame> frames = {TipFrame({0., 0.}, {1., 0.}),
                                        TipFrame({5e-3, 5e-3}, {1., 1.}),
                                        TipFrame({-3e-3, 2e-3}, {std::cos(3.5), std::sin(3.5)})};
  double                      worst  = 0.;
  for (const PlaneCondition condition : {PlaneCondition::strain, PlaneCondition::stress})
    for (const QDomain &domain : test_domains())
      for (const TipFrame &frame : frames)
        for (const SifPair &sif : sifs)
          {
            const ElasticConstants   elastic = material(condition);
            const Samples            samples = williams_samples(frame, domain, sif, elastic, true);
            InteractionIntegralTerms terms;
            const SifPair K    = interaction_integral(samples, frame, domain, elastic, &terms);
            const double  size = std::hypot(sif.K_I, sif.K_II);
            EXPECT_NEAR(K.K_I, sif.K_I, 1e-6 * size) << domain.name;
            EXPECT_NEAR(K.K_II, sif.K_II, 1e-6 * size) << domain.name;
            EXPECT_EQ(terms.n_used, samples.size());
            EXPECT_EQ(terms.inertia.K_I, 0.);
            worst = std::max(
                {worst, std::abs(K.K_I - sif.K_I) / size, std::abs(K.K_II - sif.K_II) / size});
          }
  std::printf("[ measured ] worst relative K error on Williams fields: %.2e\n", worst);
}

TEST(InteractionIntegral, MismatchedPlaneConditionIsDetected)
{
  // A plane-strain Williams field read with plane-stress constants gives a
  // wrong K (by more than 1 %): the auxiliary fields do follow the material.
  const TipFrame frame({0., 0.}, {1., 0.});
  const QDomain  domain = QDomain::make_circle("B", 1.2e-3, 1.4e-3);
  const Samples  samples =
      williams_samples(frame, domain, {1e6, 0.}, material(PlaneCondition::strain), false);
  const SifPair K = interaction_integral(samples, frame, domain, material(PlaneCondition::stress));
  EXPECT_GT(std::abs(K.K_I - 1e6), 1e-2 * 1e6);
}

TEST(InteractionIntegral, SamplesOutsideSupportAreSkipped)
{
  // Extra samples outside S2 (with garbage fields) and one exactly at the tip
  // change nothing: the result is identical to round-off (1e-12 relative).
  const ElasticConstants elastic = material(PlaneCondition::strain);
  const TipFrame         frame({1e-3, 0.}, {0., 1.});
  const QDomain          domain    = QDomain::make_square("C", 1.5e-3, 1.7e-3);
  Samples                samples   = williams_samples(frame, domain, {1e6, 2e6}, elastic, true);
  const SifPair          reference = interaction_integral(samples, frame, domain, elastic);
  for (const Point2 p : {frame.to_global({0.86e-3, 0.}), frame.to_global({0., -0.9e-3}), frame.tip})
    {
      samples.position.push_back(p);
      samples.weight.push_back(1.);
      samples.displacement_gradient.push_back({{1., 2., 3., 4.}});
      samples.stress.push_back({{1e9, 1e9, 1e9, 1e9}});
      samples.acceleration.push_back({1e9, 1e9});
      samples.density.push_back(seed_rho);
    }
  InteractionIntegralTerms terms;
  const SifPair            K = interaction_integral(samples, frame, domain, elastic, &terms);
  EXPECT_NEAR(K.K_I, reference.K_I, 1e-12 * 2e6);
  EXPECT_NEAR(K.K_II, reference.K_II, 1e-12 * 2e6);
  EXPECT_EQ(terms.n_skipped_at_tip, 1u);
  EXPECT_EQ(terms.n_used, samples.size() - 3);
}

TEST(InteractionIntegral, InertiaBalancedByBodyForce)
{
  // sigma_ij,j + b_i = rho a_i with div sigma = 0 (Williams) and b = rho a:
  // the inertia and body-force terms cancel (tolerance 1e-12 of the inertia
  // term: same products, opposite signs), and K stays the Williams K (1e-6).
  const ElasticConstants elastic = material(PlaneCondition::strain);
  const Point2           acceleration{3e7, -5e7};
  for (const QDomain &domain : test_domains())
    {
      const TipFrame frame({5e-3, 5e-3}, {1., 1.});
      const SifPair  sif{1.2e6, 0.7e6};
      Samples        samples = williams_samples(frame, domain, sif, elastic, true);
      samples.body_force.resize(samples.size());
      for (std::size_t p = 0; p < samples.size(); ++p)
        {
          samples.acceleration[p] = acceleration;
          samples.body_force[p]   = acceleration * samples.density[p];
        }
      InteractionIntegralTerms terms;
      const SifPair            K = interaction_integral(samples, frame, domain, elastic, &terms);
      const double             inertia = std::hypot(terms.inertia.K_I, terms.inertia.K_II);
      EXPECT_GT(inertia, 1e-3 * std::hypot(sif.K_I, sif.K_II)) << domain.name; // not trivially zero
      EXPECT_NEAR(terms.inertia.K_I + terms.body_force.K_I, 0., 1e-12 * inertia);
      EXPECT_NEAR(terms.inertia.K_II + terms.body_force.K_II, 0., 1e-12 * inertia);
      EXPECT_NEAR(K.K_I, sif.K_I, 1e-6 * std::hypot(sif.K_I, sif.K_II));
      EXPECT_NEAR(K.K_II, sif.K_II, 1e-6 * std::hypot(sif.K_I, sif.K_II));
    }
}

TEST(InteractionIntegral, InertiaTermOfUniformAcceleration)
{
  // A uniform acceleration a' (tip frame) and no stress: the result is the
  // inertia term (E* / 2) rho a'_i int u^aux_i,1 q dA alone. Two independent
  // references:
  //  - circles, analytic: u^aux_i,1 = (A/sqrt r) g_i(theta), so the integral is
  //    A R Theta_i with R = int_0^r2 q r^(1/2) dr and
  //    Theta = int_-pi^pi g dtheta = 2 kappa - 14/5 (mode I, i = 1) and
  //    -(2 kappa - 6/5) (mode II, i = 2); the other components are odd in theta.
  //  - any domain, integration by parts: int u^aux_i,1 q dA = -int u^aux_i q_,1 dA
  //    (q = 0 on the outer boundary, n_1 = 0 on the crack faces); the right
  //    side has no singularity and lives on the ramp only, integrated here
  //    with a finer grid.
  // Tolerances: 1e-11 relative for the circle (r = r1 s^2 makes the inner
  // integrand polynomial in s and the angular part converges exponentially;
  // what is left is the 4-point rule on the ring's (r2 - r) r^(1/2),
  // measured 3.6e-12 on domain A); 1e-8 for the by-parts reference (the Duffy
  // rule is polynomial in s and smooth in v; measured <= 4e-12).
  const double rho = seed_rho;
  const Point2 acceleration_local{4e7, -2.5e7};
  for (const PlaneCondition condition : {PlaneCondition::strain, PlaneCondition::stress})
    for (const QDomain &domain : test_domains())
      {
        const ElasticConstants  elastic = material(condition);
        const TipFrame          frame({-1e-3, 3e-3}, {std::cos(-0.6), std::sin(-0.6)});
        const IntegrationPoints grid = integration_grid(frame, domain);
        Samples                 samples;
        samples.resize(grid.position.size(), true);
        for (std::size_t p = 0; p < samples.size(); ++p)
          {
            samples.position[p]              = grid.position[p];
            samples.weight[p]                = grid.weight[p];
            samples.displacement_gradient[p] = {{0., 0., 0., 0.}};
            samples.stress[p]                = {{0., 0., 0., 0.}};
            samples.acceleration[p]          = frame.vector_to_global(acceleration_local);
            samples.density[p]               = rho;
          }
        InteractionIntegralTerms terms;
        const SifPair            K = interaction_integral(samples, frame, domain, elastic, &terms);
        EXPECT_EQ(terms.q_gradient.K_I, 0.);
        EXPECT_NEAR(K.K_I, terms.inertia.K_I, 1e-15 * std::abs(K.K_I));

        // By parts, on a finer grid.
        IntegrationGridOrders fine;
        fine.n_radial_ring                  = 12;
        fine.n_angular                      = 96;
        fine.n_rectangle                    = 24;
        const IntegrationPoints fine_grid   = integration_grid(frame, domain, fine);
        double                  by_parts[2] = {0., 0.}; // mode I, mode II
        for (std::size_t p = 0; p < fine_grid.position.size(); ++p)
          {
            const Point2 x      = frame.to_local(fine_grid.position[p]);
            const double dq_dx1 = domain.gradient(x).x;
            for (unsigned int mode = 0; mode < 2; ++mode)
              {
                const Point2 u =
                    williams_field_local(x, mode == 0 ? SifPair{1., 0.} : SifPair{0., 1.}, elastic)
                        .displacement;
                by_parts[mode] -= fine_grid.weight[p] * dq_dx1 * rho * dot(acceleration_local, u);
              }
          }
        const double factor = 0.5 * elastic.E_star();
        EXPECT_NEAR(K.K_I / (factor * by_parts[0]), 1., 1e-8) << domain.name;
        EXPECT_NEAR(K.K_II / (factor * by_parts[1]), 1., 1e-8) << domain.name;

        if (domain.shape == QDomain::Shape::circle)
          {
            const double r1 = domain.inner, r2 = domain.outer;
            const double R = 2. / 3. * std::pow(r1, 1.5) +
                             (r2 * 2. / 3. * (std::pow(r2, 1.5) - std::pow(r1, 1.5)) -
                              0.4 * (std::pow(r2, 2.5) - std::pow(r1, 2.5))) /
                                 (r2 - r1);
            const double A     = 1. / (2. * elastic.G() * std::sqrt(2. * M_PI));
            const double kappa = elastic.kappa();
            const double K_I_exact =
                factor * rho * acceleration_local.x * A * R * (2. * kappa - 14. / 5.);
            const double K_II_exact =
                -factor * rho * acceleration_local.y * A * R * (2. * kappa - 6. / 5.);
            EXPECT_NEAR(K.K_I / K_I_exact, 1., 1e-11) << domain.name;
            EXPECT_NEAR(K.K_II / K_II_exact, 1., 1e-11) << domain.name;
          }
      }
}

TEST(InteractionIntegral, RecoversRunningCrackK)
{
  // The exact running-crack field (gradient, stress, u_t = -v u_,1,
  // grad u_t = -v u_,1j, u_tt = v^2 u_,11) at the grid's Gauss points, with
  // the tip moving at the field's speed: the transient bracket cancels the
  // inertia term pointwise, the rest is smooth on the ramp of q, so the
  // result is K to quadrature accuracy. Tolerance 1e-6 relative (the brief's).
  const SifPair               sif{1.3e6, 0.7e6};
  const std::vector<TipFrame> frames = {TipFrame({0., 0.}, {1., 0.}),
                                        TipFrame({-3e-3, 2e-3}, {std::cos(3.5), std::sin(3.5)})};
  double                      worst  = 0.;
  for (const PlaneCondition condition : {PlaneCondition::strain, PlaneCondition::stress})
    for (const double fraction : {0.3, 0.6})
      for (const QDomain &domain : test_domains())
        for (const TipFrame &frame : frames)
          {
            const ElasticConstants   elastic = material(condition);
            const double             speed   = fraction * wave_speeds(elastic, seed_rho).rayleigh;
            const Samples            samples = running_samples(frame, domain, sif, speed, elastic);
            InteractionIntegralTerms terms;
            const SifPair            K =
                interaction_integral(samples, frame, domain, elastic, &terms, speed, seed_rho);
            const double size = std::hypot(sif.K_I, sif.K_II);
            EXPECT_NEAR(K.K_I, sif.K_I, 1e-6 * size) << domain.name << " " << fraction;
            EXPECT_NEAR(K.K_II, sif.K_II, 1e-6 * size) << domain.name << " " << fraction;
            worst = std::max(
                {worst, std::abs(K.K_I - sif.K_I) / size, std::abs(K.K_II - sif.K_II) / size});
            // The parts add up; the kinetic term matters (more than 1 % of K, so
            // dropping it would fail the check); inertia and transient cancel.
            EXPECT_NEAR(terms.q_gradient.K_I + terms.kinetic.K_I + terms.inertia.K_I +
                            terms.transient.K_I + terms.body_force.K_I,
                        K.K_I, 1e-12 * size);
            EXPECT_GT(std::abs(terms.kinetic.K_I), 1e-2 * size) << domain.name;
            EXPECT_NEAR(terms.inertia.K_I + terms.transient.K_I, 0., 1e-6 * size) << domain.name;
            EXPECT_NEAR(terms.inertia.K_II + terms.transient.K_II, 0., 1e-6 * size) << domain.name;
            EXPECT_EQ(terms.n_used, samples.size());
            // The near-tip exclusion leaves out terms whose sum vanishes
            // pointwise for this steady field: the same K (1e-6), up to the
            // whole inner disc; beyond the inner boundary it is refused.
            const double r1 = domain.inner_radius();
            for (const double r_c : {0.25 * r1, r1})
              {
                const SifPair Kx = interaction_integral(samples, frame, domain, elastic, nullptr,
                                                        speed, seed_rho, r_c);
                EXPECT_NEAR(Kx.K_I, sif.K_I, 1e-6 * size) << domain.name << " r_c " << r_c;
                EXPECT_NEAR(Kx.K_II, sif.K_II, 1e-6 * size) << domain.name << " r_c " << r_c;
              }
            EXPECT_THROW(interaction_integral(samples, frame, domain, elastic, nullptr, speed,
                                              seed_rho, 1.01 * r1),
                         peridsif::Error);
          }
  std::printf("[ measured ] worst relative K error on running-crack fields: %.2e\n", worst);
}

TEST(InteractionIntegral, StationaryAuxiliaryFieldsMissARunningCrack)
{
  // The same running field read as stationary (tip_speed 0, Williams
  // auxiliary fields, no kinetic or transient terms) is off by more than 1 %
  // at 0.6 c_R: the moving-tip terms are needed.
  const ElasticConstants elastic = material(PlaneCondition::strain);
  const TipFrame         frame({0., 0.}, {1., 0.});
  const QDomain          domain  = QDomain::make_circle("B", 1.2e-3, 1.4e-3);
  const double           speed   = 0.6 * wave_speeds(elastic, seed_rho).rayleigh;
  const Samples          samples = running_samples(frame, domain, {1.3e6, 0.7e6}, speed, elastic);
  const SifPair          K       = interaction_integral(samples, frame, domain, elastic);
  EXPECT_GT(std::abs(K.K_I - 1.3e6), 1e-2 * 1.3e6);
}

TEST(InteractionIntegral, ZeroTipSpeedIsTheStationaryIntegral)
{
  // tip_speed = 0 takes the stationary code path: bit-identical results
  // (EXPECT_EQ on doubles) with or without velocity samples and a density.
  const ElasticConstants elastic = material(PlaneCondition::strain);
  for (const QDomain &domain : test_domains())
    {
      const TipFrame frame({5e-3, 5e-3}, {1., 1.});
      Samples        samples = williams_samples(frame, domain, {1.2e6, 0.7e6}, elastic, true);
      for (std::size_t p = 0; p < samples.size(); ++p)
        samples.acceleration[p] = {3e7 * std::sin(0.1 * p), -5e7};
      InteractionIntegralTerms old_terms, new_terms;
      const SifPair old_K = interaction_integral(samples, frame, domain, elastic, &old_terms);
      samples.velocity.assign(samples.size(), Point2{7., -3.});
      samples.velocity_gradient.assign(samples.size(), Tensor2{{1e3, 2e3, -4e3, 5e2}});
      const SifPair new_K =
          interaction_integral(samples, frame, domain, elastic, &new_terms, 0., seed_rho);
      EXPECT_EQ(new_K.K_I, old_K.K_I);
      EXPECT_EQ(new_K.K_II, old_K.K_II);
      EXPECT_EQ(new_terms.q_gradient.K_I, old_terms.q_gradient.K_I);
      EXPECT_EQ(new_terms.inertia.K_II, old_terms.inertia.K_II);
      EXPECT_EQ(new_terms.kinetic.K_I, 0.);
      EXPECT_EQ(new_terms.transient.K_II, 0.);
    }
}

TEST(InteractionIntegral, PreparedOnceServesManyFields)
{
  // Prepared once for the sample points, the integral of any fields there is
  // that of interaction_integral(samples, ...) (the same sums: EXPECT_EQ),
  // for a stationary and a moving tip; a prepared integral refuses samples
  // of another size. Its linear form (interaction_integral_coefficients())
  // gives the same K to round-off (1e-13 of |K|: sums in another order).
  const ElasticConstants elastic = material(PlaneCondition::strain);
  const double           speed   = 0.3 * wave_speeds(elastic, seed_rho).rayleigh;
  for (const QDomain &domain : test_domains())
    for (const double v : {0., speed})
      {
        const TipFrame frame({5e-3, 5e-3}, {1., 1.});
        Samples        samples = v > 0. ? running_samples(frame, domain, {1.2e6, 0.7e6}, v, elastic) :
                                          williams_samples(frame, domain, {1.2e6, 0.7e6}, elastic, true);
        samples.body_force.assign(samples.size(), Point2{2e3, -1e3});
        const PreparedInteractionIntegral prepared = prepare_interaction_integral(
          samples.position, samples.weight, frame, domain, elastic, v, seed_rho, 0.);
        for (int state = 0; state < 3; ++state)
          {
            for (std::size_t p = 0; p < samples.size(); ++p)
              {
                samples.acceleration[p] = samples.acceleration[p] * (1. + 0.1 * state) +
                                          Point2{3e5 * std::sin(0.1 * p + state), -5e5};
                samples.stress[p][1] += 1e3 * state * std::cos(0.3 * p);
                samples.displacement_gradient[p][2] *= 1. + 0.01 * state;
              }
            InteractionIntegralTerms direct_terms, prepared_terms;
            const SifPair            direct =
              interaction_integral(samples, frame, domain, elastic, &direct_terms, v, seed_rho);
            const SifPair K = interaction_integral(prepared, samples, &prepared_terms);
            EXPECT_EQ(K.K_I, direct.K_I);
            EXPECT_EQ(K.K_II, direct.K_II);
            EXPECT_EQ(prepared_terms.inertia.K_II, direct_terms.inertia.K_II);
            EXPECT_EQ(prepared_terms.n_used, direct_terms.n_used);
            if (v > 0.)
              continue;
            const InteractionIntegralCoefficients c = interaction_integral_coefficients(prepared);
            double M[2] = {0., 0.};
            for (unsigned int mode = 0; mode < 2; ++mode)
              for (std::size_t k = 0; k < prepared.index.size(); ++k)
                {
                  const auto       &a = c.of_mode[mode][k];
                  const std::size_t p = prepared.index[k];
                  const Point2      f = samples.acceleration[p] * samples.density[p];
                  for (unsigned int j = 0; j < 4; ++j)
                    M[mode] += a.stress[j] * samples.stress[p][j] +
                               a.displacement_gradient[j] * samples.displacement_gradient[p][j];
                  M[mode] += dot(a.inertia_force, f) + dot(a.body_force, samples.body_force[p]);
                }
            EXPECT_NEAR(prepared.factor.K_I * M[0], K.K_I, 1e-13 * std::abs(K.K_I));
            EXPECT_NEAR(prepared.factor.K_II * M[1], K.K_II, 1e-13 * std::abs(K.K_II));
          }
        Samples fewer = samples;
        fewer.resize(samples.size() - 1, true, true, true);
        EXPECT_THROW(interaction_integral(prepared, fewer), Error);
      }
  const PreparedInteractionIntegral moving = prepare_interaction_integral(
    {}, {}, TipFrame({0., 0.}, {1., 0.}), test_domains()[0], elastic, speed, seed_rho, 0.);
  EXPECT_THROW(interaction_integral_coefficients(moving), Error);
}

TEST(InteractionIntegral, SlowTipUsesWilliamsFields)
{
  // Below 1e-3 c_R the auxiliary fields are Williams': a Williams field with
  // u_t = -v u_,1 and u_tt = v^2 u_,11 at 5e-4 c_R gives its K to 1e-6
  // (the transient bracket again cancels the inertia term pointwise, and
  // A(v) - 1 = O((v/c_s)^2) ~ 3e-7).
  const ElasticConstants elastic = material(PlaneCondition::stress);
  const TipFrame         frame({1e-3, 0.}, {0., 1.});
  const QDomain          domain = QDomain::make_square("C", 1.5e-3, 1.7e-3);
  const double           speed  = 5e-4 * wave_speeds(elastic, seed_rho).rayleigh;
  const SifPair          sif{1.3e6, 0.7e6};
  const Samples          samples = running_samples(frame, domain, sif, speed, elastic);
  const SifPair K = interaction_integral(samples, frame, domain, elastic, nullptr, speed, seed_rho);
  EXPECT_NEAR(K.K_I, sif.K_I, 1e-6 * std::hypot(sif.K_I, sif.K_II));
  EXPECT_NEAR(K.K_II, sif.K_II, 1e-6 * std::hypot(sif.K_I, sif.K_II));
}

// ------------------------------------------------------------------- analytic

TEST(Analytic, WaveSpeeds)
{
  // THEORY.md sec. 4 values, rounded to 0.1 m/s (tolerance 0.06 m/s) and
  // to 1 m/s for the L-plate (tolerance 0.6 m/s).
  const WaveSpeeds seed = wave_speeds(material(PlaneCondition::strain), seed_rho);
  EXPECT_NEAR(seed.dilatational, 7337.8, 0.06);
  EXPECT_NEAR(seed.shear, 3922.2, 0.06);
  EXPECT_NEAR(seed.rayleigh, 3637.5, 0.06);
  const WaveSpeeds l_plate =
      wave_speeds(ElasticConstants(200e9, 0.3, PlaneCondition::strain), 8000.);
  EXPECT_NEAR(l_plate.dilatational, 5801., 0.6);
  EXPECT_NEAR(l_plate.shear, 3101., 0.6);
  // The Rayleigh speed solves the unsquared Rayleigh equation (round-off, 1e-12),
  // also in plane stress, where c_d = sqrt(E / (rho (1 - nu^2))).
  for (const PlaneCondition condition : {PlaneCondition::strain, PlaneCondition::stress})
    {
      const WaveSpeeds c = wave_speeds(material(condition), seed_rho);
      const double x = std::pow(c.rayleigh / c.shear, 2), k = std::pow(c.shear / c.dilatational, 2);
      EXPECT_NEAR(std::pow(2. - x, 2), 4. * std::sqrt(1. - x) * std::sqrt(1. - k * x), 1e-12);
      EXPECT_LT(c.rayleigh, c.shear);
    }
  const WaveSpeeds stress = wave_speeds(material(PlaneCondition::stress), seed_rho);
  EXPECT_NEAR(stress.dilatational / std::sqrt(seed_E / (seed_rho * (1. - seed_nu * seed_nu))), 1.,
              1e-14);
}

TEST(Analytic, Freund)
{
  // The code uses the wave-speed form; THEORY.md gives
  // K_I = 2 p sqrt(c_d t (1 - 2 nu)/pi)/(1 - nu) for plane strain. Round-off, 1e-12.
  const ElasticConstants elastic = material(PlaneCondition::strain);
  const double           c_d     = wave_speeds(elastic, seed_rho).dilatational;
  const double           p       = 2e6;
  for (const double t : {1e-7, 1e-6, 7.3e-6})
    {
      const double theory =
          2. * p * std::sqrt(c_d * t * (1. - 2. * seed_nu) / M_PI) / (1. - seed_nu);
      EXPECT_NEAR(freund_mode_I_sif(p, t, elastic, seed_rho) / theory, 1., 1e-12);
    }
  // Hand value: p = 1 MPa, t = 1 us: 2e6/0.7 sqrt(7337.8e-6 * 0.4 / pi) = 87332 Pa sqrt(m)
  // (tolerance 2 Pa sqrt(m): c_d rounded to 0.1 m/s).
  EXPECT_NEAR(freund_mode_I_sif(1e6, 1e-6, elastic, seed_rho), 87332., 2.);
  EXPECT_EQ(freund_mode_I_sif(p, 0., elastic, seed_rho), 0.);
  EXPECT_EQ(freund_mode_I_sif(p, -1e-6, elastic, seed_rho), 0.);
}

TEST(Analytic, TadaAndGriffith)
{
  // THEORY.md: F(0.24) = 1.0358 (4 decimals: tolerance 6e-5); F -> 1 as a/b -> 0.
  EXPECT_NEAR(tada_centre_crack_factor(0.24), 1.0358, 6e-5);
  EXPECT_NEAR(tada_centre_crack_factor(0.), 1., 1e-15);
  // Edge crack: F(0) = 0.752 + 0.37 = 1.122 (exact limit); Tada's handbook
  // tabulates F(0.5) = 2.83 (tolerance 0.01, the formula's stated 0.5 %).
  EXPECT_NEAR(tada_edge_crack_factor(0.), 1.122, 1e-12);
  EXPECT_NEAR(tada_edge_crack_factor(1e-9), 1.122, 1e-6);
  EXPECT_NEAR(tada_edge_crack_factor(0.5), 2.83, 0.01);
  // Griffith: beta = 45 deg gives K_I = K_II = sigma sqrt(pi a)/2 (round-off).
  const double  a  = 7.07e-3;
  const SifPair K  = inclined_griffith_sif(1e6, a, M_PI / 4.);
  const double  K0 = 1e6 * std::sqrt(M_PI * a);
  EXPECT_NEAR(K.K_I / K0, 0.5, 1e-15);
  EXPECT_NEAR(K.K_II / K0, 0.5, 1e-15);
  EXPECT_NEAR(inclined_griffith_sif(1e6, a, 0.).K_II, 0., 1e-9);
  EXPECT_NEAR(inclined_griffith_sif(1e6, a, 0.).K_I / K0, 1., 1e-15);
}

// ------------------------------------------------------------------ bad input

TEST(BadInput, Throws)
{
  EXPECT_THROW(ElasticConstants(200e9, 0.5, PlaneCondition::strain), Error);
  EXPECT_THROW(ElasticConstants(200e9, 0.7, PlaneCondition::stress), Error);
  EXPECT_THROW(ElasticConstants(200e9, -1., PlaneCondition::strain), Error);
  EXPECT_THROW(ElasticConstants(0., 0.3, PlaneCondition::strain), Error);
  EXPECT_THROW(ElasticConstants(-1e9, 0.3, PlaneCondition::strain), Error);
  EXPECT_THROW(QDomain::make_circle("x", 1e-3, 1e-3), Error);
  EXPECT_THROW(QDomain::make_circle("x", 1.2e-3, 1e-3), Error);
  EXPECT_THROW(QDomain::make_circle("x", 0., 1e-3), Error);
  EXPECT_THROW(QDomain::make_square("x", 1.7e-3, 1.5e-3), Error);
  EXPECT_THROW(QDomain::make_rectangle("x", 1e-3, 2e-3, 1.5e-3, 1.5e-3), Error);
  EXPECT_THROW(TipFrame({0., 0.}, {0., 0.}), Error);
  EXPECT_THROW(TipFrame({0., 0.}, {NAN, 1.}), Error);
  EXPECT_THROW(gauss_legendre(0), Error);
  EXPECT_THROW(wave_speeds(material(PlaneCondition::strain), 0.), Error);
  EXPECT_THROW(tada_centre_crack_factor(1.), Error);
  EXPECT_THROW(tada_edge_crack_factor(-0.1), Error);

  // Inconsistent samples.
  Samples samples;
  samples.resize(3, true);
  samples.stress.pop_back();
  const TipFrame frame({0., 0.}, {1., 0.});
  const QDomain  domain = QDomain::make_circle("A", 0.8e-3, 1e-3);
  EXPECT_THROW(interaction_integral(samples, frame, domain, material(PlaneCondition::strain)),
               Error);
  samples.resize(3, true);
  samples.density.clear();
  EXPECT_THROW(interaction_integral(samples, frame, domain, material(PlaneCondition::strain)),
               Error);
  // A domain edited into an invalid state after construction.
  QDomain edited = domain;
  edited.outer   = 0.5e-3;
  samples.resize(3, false);
  EXPECT_THROW(interaction_integral(samples, frame, edited, material(PlaneCondition::strain)),
               Error);
  IntegrationGridOrders zero;
  zero.n_angular = 0;
  EXPECT_THROW(integration_grid(frame, domain, zero), Error);

  // Running cracks: 0 <= v < c_R, tau >= 0, a density > 0.
  const ElasticConstants elastic = material(PlaneCondition::strain);
  const double           c_R     = wave_speeds(elastic, seed_rho).rayleigh;
  EXPECT_THROW(freund_k(-1., elastic, seed_rho), Error);
  EXPECT_THROW(freund_k(c_R, elastic, seed_rho), Error);
  EXPECT_THROW(freund_k_II(NAN, elastic, seed_rho), Error);
  EXPECT_THROW(freund_k(0.5 * c_R, elastic, 0.), Error);
  EXPECT_THROW(freund_running_sif(1e6, 1e-6, -1e-6, 0.5 * c_R, elastic, seed_rho), Error);
  EXPECT_THROW(running_crack_field_local({1e-3, 0.}, {1., 0.}, 1.01 * c_R, elastic, seed_rho),
               Error);
  EXPECT_THROW(running_crack_velocity_factors(-1e-3, elastic, seed_rho), Error);
  EXPECT_THROW(running_crack_energy_release_rate({1., 0.}, c_R, elastic, seed_rho), Error);
  EXPECT_NO_THROW(freund_k(0.999 * c_R, elastic, seed_rho));
  // A moving tip needs a density, a speed below c_R and velocity samples.
  Samples moving;
  moving.resize(3, true, false, true);
  for (std::size_t p = 0; p < 3; ++p)
    moving.position[p] = {0.9e-3, 0.1e-3 * p};
  EXPECT_NO_THROW(
      interaction_integral(moving, frame, domain, elastic, nullptr, 0.5 * c_R, seed_rho));
  EXPECT_THROW(interaction_integral(moving, frame, domain, elastic, nullptr, 0.5 * c_R), Error);
  EXPECT_THROW(interaction_integral(moving, frame, domain, elastic, nullptr, c_R, seed_rho), Error);
  EXPECT_THROW(interaction_integral(moving, frame, domain, elastic, nullptr, -1., seed_rho), Error);
  moving.velocity_gradient.pop_back();
  EXPECT_THROW(interaction_integral(moving, frame, domain, elastic), Error);
  moving.velocity_gradient.clear();
  EXPECT_THROW(interaction_integral(moving, frame, domain, elastic), Error); // velocity alone
  moving.velocity.clear();
  EXPECT_NO_THROW(interaction_integral(moving, frame, domain, elastic));
  EXPECT_THROW(interaction_integral(moving, frame, domain, elastic, nullptr, 0.5 * c_R, seed_rho),
               Error);
  moving.resize(3, false, false, true);
  EXPECT_THROW(interaction_integral(moving, frame, domain, elastic, nullptr, 0.5 * c_R, seed_rho),
               Error);
}
