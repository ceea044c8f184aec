/**
 * @file test_meshfree.cc
 * Tests of the MLS shape functions with diffraction (THEORY.md section 3).
 */
#include <peridsif/base/exceptions.h>
#include <peridsif/geometry/domain.h>
#include <peridsif/meshfree/mls.h>

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <random>
#include <vector>

using namespace peridsif;
using namespace peridsif::meshfree;

namespace
{
  /// n_x x n_y particles of spacing d at (lower + (i + 1/2) d, ...).
  std::vector<Point2> lattice(const Point2 lower, const int n_x, const int n_y, const double d)
  {
    std::vector<Point2> points;
    for (int j = 0; j < n_y; ++j)
      for (int i = 0; i < n_x; ++i)
        points.push_back({lower.x + (i + 0.5) * d, lower.y + (j + 0.5) * d});
    return points;
  }

  /// Seed Eq. (31): x + d r beta, r uniform in [-1, 1]^2, seeded generator.
  std::vector<Point2> perturbed(std::vector<Point2> points, const double d, const double beta,
                                const unsigned int seed)
  {
    std::mt19937                           generator(seed);
    std::uniform_real_distribution<double> r(-1., 1.);
    for (Point2 &p : points)
      {
        const double rx = r(generator), ry = r(generator);
        p = p + Point2{rx, ry} * (d * beta);
      }
    return points;
  }

  std::vector<Point2> random_points(const Point2 lower, const Point2 upper, const int n,
                                    const unsigned int seed)
  {
    std::mt19937                           generator(seed);
    std::uniform_real_distribution<double> r(0., 1.);
    std::vector<Point2>                    points;
    for (int i = 0; i < n; ++i)
      {
        const double a = r(generator), b = r(generator);
        points.push_back({lower.x + a * (upper.x - lower.x), lower.y + b * (upper.y - lower.y)});
      }
    return points;
  }

  /// A general quadratic field of order-one coefficients and its gradient.
  double quadratic(const Point2 &p)
  {
    return 0.7 - 1.3 * p.x + 2.1 * p.y + 0.9 * p.x * p.x - 1.7 * p.x * p.y + 1.1 * p.y * p.y;
  }
  Point2 quadratic_gradient(const Point2 &p)
  {
    return {-1.3 + 1.8 * p.x - 1.7 * p.y, 2.1 - 1.7 * p.x + 2.2 * p.y};
  }

  /// Shape function values of row @p i by particle.
  std::map<unsigned int, double> row_values(const ShapeFunctions &sf, const std::size_t i)
  {
    std::map<unsigned int, double> row;
    for (std::size_t k = sf.offsets[i]; k < sf.offsets[i + 1]; ++k)
      row[sf.particle[k]] = sf.value[k];
    return row;
  }

  /// The straight crack along y = 0 from far left (outside every cloud
  /// used here) to a tip at the origin.
  std::vector<MlsCrack> crack_to_origin()
  {
    return {MlsCrack{{Segment2{{-10., 0.}, {0., 0.}}}, {Point2{0., 0.}}}};
  }

  /// The field jumping across the crack: x + 1 above, x - 1 below.
  double jump_field(const Point2 &p) { return p.y > 0. ? p.x + 1. : p.x - 1.; }

  /// Largest error of interpolating jump_field at @p points.
  double jump_error(const std::vector<Point2> &particles, const std::vector<Point2> &points,
                    const std::vector<MlsCrack> &cracks, const MlsOptions &options)
  {
    const ShapeFunctions sf = mls_shape_functions(particles, points, cracks, options);
    std::vector<double>  nodal(particles.size()), values;
    for (std::size_t i = 0; i < particles.size(); ++i)
      nodal[i] = jump_field(particles[i]);
    interpolate_scalar(sf, nodal, values);
    double error = 0.;
    for (std::size_t i = 0; i < points.size(); ++i)
      error = std::max(error, std::abs(values[i] - jump_field(points[i])));
    return error;
  }
} // namespace

// ---------------------------------------------------------------------------
// Geometric predicates and the weight.

TEST(MlsGeometry, WeightAndDiffractedDistance)
{
  // Spline: value and slope continuous at s = 1 and s = 2, w(0) = 1
  // (exact in binary floating point, tolerance 1e-15 for one rounding).
  double       d_left, d_right;
  const double w_left = cubic_spline_weight(1. - 1e-12, d_left);
  const double w_right = cubic_spline_weight(1., d_right);
  EXPECT_NEAR(w_left, w_right, 1e-11);   // |w'| <= 0.75, step 1e-12
  EXPECT_NEAR(d_left, d_right, 1e-11);   // |w''| <= 3, step 1e-12
  EXPECT_NEAR(w_right, 0.25, 1e-15);
  double d0;
  EXPECT_EQ(cubic_spline_weight(0., d0), 1.);
  EXPECT_EQ(d0, 0.);
  EXPECT_EQ(cubic_spline_weight(2., d0), 0.);
  EXPECT_EQ(d0, 0.);

  // lambda = 1 gives the bent path s1 + s2 (tolerance 1e-15: a few
  // roundings of numbers of order one).
  const Point2 x{0.3, 0.2}, node{-0.4, -0.1}, tip{0., 0.};
  Point2       g;
  EXPECT_NEAR(diffracted_distance(x, node, tip, 1., g), x.norm() + node.norm(), 1e-15);

  // Gradient against central differences, step 1e-6: the truncation error
  // is about h^2 |d'''| ~ 1e-12 |d''| and rounding 1e-16/1e-6 = 1e-10, so
  // tolerance 1e-8.
  for (const double lambda : {0.5, 1., 2., 3.})
    {
      diffracted_distance(x, node, tip, lambda, g);
      const double h = 1e-6;
      Point2       unused;
      const double fx = (diffracted_distance({x.x + h, x.y}, node, tip, lambda, unused) -
                         diffracted_distance({x.x - h, x.y}, node, tip, lambda, unused)) /
                        (2. * h);
      const double fy = (diffracted_distance({x.x, x.y + h}, node, tip, lambda, unused) -
                         diffracted_distance({x.x, x.y - h}, node, tip, lambda, unused)) /
                        (2. * h);
      EXPECT_NEAR(g.x, fx, 1e-8) << "lambda " << lambda;
      EXPECT_NEAR(g.y, fy, 1e-8) << "lambda " << lambda;
    }
}

// ---------------------------------------------------------------------------
// Reproduction and gradient consistency away from cracks.

namespace
{
  /// Largest errors of the six monomials (and so of any quadratic) and
  /// their gradients, over all evaluation points. The monomials are taken
  /// in coordinates centred at @p centre and scaled by @p scale so that
  /// each is of order one on the cloud.
  void monomial_errors(const std::vector<Point2> &particles, const std::vector<Point2> &points,
                       const MlsOptions &options, const Point2 centre, const double scale,
                       double &value_error, double &gradient_error)
  {
    const ShapeFunctions sf = mls_shape_functions(particles, points, {}, options);
    value_error = gradient_error = 0.;
    for (int m = 0; m < 6; ++m)
      {
        const auto f = [&](const Point2 &p, Point2 &g) {
          const double X = (p.x - centre.x) / scale, Y = (p.y - centre.y) / scale;
          const double v[6]  = {1., X, Y, X * X, X * Y, Y * Y};
          const double gx[6] = {0., 1., 0., 2. * X, Y, 0.};
          const double gy[6] = {0., 0., 1., 0., X, 2. * Y};
          g                  = Point2{gx[m], gy[m]} * (1. / scale);
          return v[m];
        };
        std::vector<double> nodal(particles.size()), values;
        std::vector<Point2> gradients;
        Point2              g;
        for (std::size_t i = 0; i < particles.size(); ++i)
          nodal[i] = f(particles[i], g);
        interpolate_scalar(sf, nodal, values);
        interpolate_scalar_gradient(sf, nodal, gradients);
        for (std::size_t i = 0; i < points.size(); ++i)
          {
            const double v = f(points[i], g);
            value_error    = std::max(value_error, std::abs(values[i] - v));
            // Gradient error made dimensionless by the scale of the field.
            gradient_error = std::max(gradient_error, scale * (gradients[i] - g).norm());
          }
      }
  }
} // namespace

TEST(MlsReproduction, QuadraticsOnRegularAndIrregularParticles)
{
  // 40 x 40 particles of spacing d on [0, 1]^2, R = 8 d (about 200
  // neighbours). Evaluation points everywhere in the cloud, boundary strip
  // included (half supports), plus points on particles.
  const double d        = 1. / 40.;
  MlsOptions   options;
  options.support_radius = 8. * d;
  std::vector<Point2> points = random_points({0., 0.}, {1., 1.}, 400, 7);
  points.push_back({0.5 * d, 0.5 * d});     // a particle, at a corner
  points.push_back({20.5 * d, 10.5 * d});   // a particle, inside
  points.push_back({1., 1.});               // the corner of the box

  const std::vector<Point2> regular = lattice({0., 0.}, 40, 40, d);
  const std::vector<Point2> irregular = perturbed(regular, d, 0.3, 2024);
  for (const auto *particles : {&regular, &irregular})
    {
      double value_error, gradient_error;
      monomial_errors(*particles, points, options, {0.5, 0.5}, 0.5, value_error, gradient_error);
      std::printf("[ measured ] %s particles: quadratic reproduction error %.2e, gradient "
                  "error x scale %.2e\n",
                  particles == &regular ? "regular" : "irregular", value_error, gradient_error);
      // Tolerance 1e-10: MLS reproduces its basis exactly; what is left is
      // rounding, about eps x cond(A) with cond(A) < 1e5 here.
      EXPECT_LT(value_error, 1e-10);
      EXPECT_LT(gradient_error, 1e-10);
    }

  // The same through interpolate_vector / interpolate_vector_gradient, with
  // a quadratic vector field (same tolerance and reason).
  const ShapeFunctions sf = mls_shape_functions(irregular, points, {}, options);
  std::vector<Point2>  nodal(irregular.size());
  for (std::size_t i = 0; i < irregular.size(); ++i)
    nodal[i] = {quadratic(irregular[i]), quadratic({irregular[i].y, irregular[i].x})};
  std::vector<Point2>  values;
  std::vector<Tensor2> gradients;
  interpolate_vector(sf, nodal, values);
  interpolate_vector_gradient(sf, nodal, gradients);
  for (std::size_t i = 0; i < points.size(); ++i)
    {
      const Point2 &p = points[i];
      const Point2  g0 = quadratic_gradient(p), g1 = quadratic_gradient({p.y, p.x});
      EXPECT_NEAR(values[i].x, quadratic(p), 1e-10);
      EXPECT_NEAR(values[i].y, quadratic({p.y, p.x}), 1e-10);
      EXPECT_NEAR(gradients[i][0], g0.x, 1e-10); // du_x/dx
      EXPECT_NEAR(gradients[i][1], g0.y, 1e-10); // du_x/dy
      EXPECT_NEAR(gradients[i][2], g1.y, 1e-10); // du_y/dx
      EXPECT_NEAR(gradients[i][3], g1.x, 1e-10); // du_y/dy
    }

  // A tensor field linear in x, y (reproduced; same tolerance and reason).
  std::vector<Tensor2> nodal_tensor(irregular.size()), tensor_values;
  for (std::size_t i = 0; i < irregular.size(); ++i)
    {
      const Point2 &p = irregular[i];
      nodal_tensor[i] = {{p.x, p.y, 1. + p.x * p.y, quadratic(p)}};
    }
  interpolate_tensor(sf, nodal_tensor, tensor_values);
  for (std::size_t i = 0; i < points.size(); ++i)
    {
      const Point2 &p = points[i];
      EXPECT_NEAR(tensor_values[i][0], p.x, 1e-10);
      EXPECT_NEAR(tensor_values[i][1], p.y, 1e-10);
      EXPECT_NEAR(tensor_values[i][2], 1. + p.x * p.y, 1e-10);
      EXPECT_NEAR(tensor_values[i][3], quadratic(p), 1e-10);
    }
}

TEST(MlsReproduction, QuadraticsAwayFromTheCrack)
{
  // With a crack in the cloud, points whose support does not reach the
  // crack are unaffected by it: quadratics are still reproduced to 1e-10
  // (rounding only). Points within R of the crack see a hidden/diffracted
  // support; MLS still reproduces quadratics there (the weights change,
  // not the basis), as long as the moment matrix stays regular, since a
  // continuous quadratic is one smooth field on both sides.
  const double        d = 0.05;
  MlsOptions          options;
  options.support_radius           = 8. * d;
  const auto          particles = perturbed(lattice({-1., -1.}, 40, 40, d), d, 0.3, 11);
  std::vector<Point2> points    = random_points({-0.95, -0.95}, {0.95, 0.95}, 400, 3);
  for (const bool diffraction : {true, false})
    {
      options.diffraction     = diffraction;
      const ShapeFunctions sf = mls_shape_functions(particles, points, crack_to_origin(), options);
      std::vector<double>  nodal(particles.size()), values;
      std::vector<Point2>  gradients;
      for (std::size_t i = 0; i < particles.size(); ++i)
        nodal[i] = quadratic(particles[i]);
      interpolate_scalar(sf, nodal, values);
      interpolate_scalar_gradient(sf, nodal, gradients);
      double value_error = 0., gradient_error = 0.;
      for (std::size_t i = 0; i < points.size(); ++i)
        {
          value_error = std::max(value_error, std::abs(values[i] - quadratic(points[i])));
          gradient_error =
            std::max(gradient_error, (gradients[i] - quadratic_gradient(points[i])).norm());
        }
      std::printf("[ measured ] cracked cloud, %s: quadratic error %.2e, gradient error %.2e\n",
                  diffraction ? "diffraction" : "visibility", value_error, gradient_error);
      // Tolerance 1e-9 (values of order 5, gradients of order 5 on this
      // cloud of half-width 1): rounding x cond(A), cond larger near the
      // crack faces where half the support is hidden.
      EXPECT_LT(value_error, 1e-9);
      EXPECT_LT(gradient_error, 1e-9);
    }
}

TEST(MlsGradient, AnalyticAgainstFiniteDifferences)
{
  // Central differences of phi_I with step h = 1e-5 R: truncation
  // h^2/6 |phi'''| ~ 2e-11 |phi| / R, rounding ~ eps cond(A) |phi| / h
  // ~ 1e-10 |phi| / R (cond(A) < 1e4 here), with |phi| < 1. Tolerance
  // 1e-7 / R on each entry leaves room for the larger derivatives of the
  // diffracted weights near the tip (their curvature grows like 1/s2).
  const double d = 0.05;
  MlsOptions   options;
  options.support_radius = 8. * d;
  const double R         = options.support_radius;
  const double h         = 1e-5 * R;
  const auto   particles = perturbed(lattice({-1., -1.}, 40, 40, d), d, 0.3, 5);
  // Points near the tip, where diffraction changes the weights, and away.
  std::vector<Point2> points = random_points({-0.5, -0.5}, {0.5, 0.5}, 60, 9);
  for (const bool with_crack : {false, true})
    {
      const std::vector<MlsCrack> cracks = with_crack ? crack_to_origin() : std::vector<MlsCrack>{};
      std::vector<Point2>         shifted;
      for (const Point2 &p : points)
        {
          shifted.push_back({p.x + h, p.y});
          shifted.push_back({p.x - h, p.y});
          shifted.push_back({p.x, p.y + h});
          shifted.push_back({p.x, p.y - h});
        }
      const ShapeFunctions sf       = mls_shape_functions(particles, points, cracks, options);
      const ShapeFunctions sf_shift = mls_shape_functions(particles, shifted, cracks, options);
      double               max_error = 0., max_gradient = 0.;
      for (std::size_t i = 0; i < points.size(); ++i)
        {
          auto xp = row_values(sf_shift, 4 * i), xm = row_values(sf_shift, 4 * i + 1);
          auto yp = row_values(sf_shift, 4 * i + 2), ym = row_values(sf_shift, 4 * i + 3);
          for (std::size_t k = sf.offsets[i]; k < sf.offsets[i + 1]; ++k)
            {
              const unsigned int I  = sf.particle[k];
              const double       fx = (xp[I] - xm[I]) / (2. * h);
              const double       fy = (yp[I] - ym[I]) / (2. * h);
              max_error = std::max({max_error, std::abs(sf.dx[k] - fx), std::abs(sf.dy[k] - fy)});
              max_gradient = std::max({max_gradient, std::abs(sf.dx[k]), std::abs(sf.dy[k])});
            }
        }
      std::printf("[ measured ] %s: max |grad phi - FD| = %.2e (max |grad phi| = %.2e), 1/m\n",
                  with_crack ? "with crack, diffraction" : "no crack", max_error, max_gradient);
      EXPECT_LT(max_error, 1e-7 / R);
      EXPECT_GT(max_gradient, 1e-3 / R); // the comparison is not vacuous
    }
}

// ---------------------------------------------------------------------------
// Diffraction.

TEST(MlsDiffraction, JumpAcrossTheCrackFaces)
{
  // Particles on [-1, 1]^2, spacing d, none on the crack line y = 0; crack
  // from x = -10 to a tip at the origin; u = x + 1 above, x - 1 below.
  const double d = 0.05;
  MlsOptions   options;
  options.support_radius = 8. * d;
  const double R         = options.support_radius;
  const auto   particles = lattice({-1., -1.}, 40, 40, d);
  const auto   cracks    = crack_to_origin();

  // Behind the tip, at least R from it, close to the faces: every node
  // across the crack is hidden (for lambda >= 1 its diffracted distance is
  // at least s1 + s2 > |x - x_c| >= R), so the linear field of each side is
  // reproduced to rounding (tolerance 1e-10, values of order one).
  std::vector<Point2> far_points;
  for (double x = -0.9; x <= -R; x += 0.05)
    for (const double y : {0.1 * d, -0.1 * d, 0.5 * d, -0.5 * d, 2. * d, -2. * d})
      far_points.push_back({x, y});
  for (const double lambda : {1., 2.})
    {
      options.diffraction        = true;
      options.diffraction_lambda = lambda;
      const double error         = jump_error(particles, far_points, cracks, options);
      std::printf("[ measured ] jump field, |x - x_c| >= R: diffraction lambda %g: max error "
                  "%.2e\n",
                  lambda, error);
      EXPECT_LT(error, 1e-10);
    }
  options.diffraction         = false;
  const double visibility_far = jump_error(particles, far_points, cracks, options);
  const double no_crack_far   = jump_error(particles, far_points, {}, options);
  std::printf("[ measured ] jump field, |x - x_c| >= R: visibility %.2e, no crack %.2e\n",
              visibility_far, no_crack_far);
  EXPECT_LT(visibility_far, 1e-10);
  // Without the crack the jump (2) is smeared over the support: an error of
  // a sizeable part of it. This is the contrast the crack treatment removes.
  EXPECT_GT(no_crack_far, 0.5);

  // Closer to the tip (|x - x_c| = t R, t < 1) the diffracted nodes below
  // the ligament ahead of the tip rightly see the upper side (the ligament
  // is intact), and this test field, which jumps ahead of the tip too, is
  // no longer reproduced: the error grows towards the tip. Checked: at
  // every distance, diffraction smears less than no crack treatment, and
  // lambda = 2 (fewer diffracted nodes) less than lambda = 1; the
  // visibility criterion (no node across the faces at all) is printed for
  // comparison.
  std::printf("[ measured ] jump field, max error at |x - x_c| = t R behind the tip, "
              "|y| <= d/2:\n             t    lambda 1   lambda 2  visibility  no crack\n");
  for (int k = 1; k <= 9; ++k)
    {
      const double        t = 0.1 * k;
      std::vector<Point2> points;
      for (const double y : {0.1 * d, -0.1 * d, 0.5 * d, -0.5 * d})
        points.push_back({-t * R, y});
      double errors[4];
      for (int mode = 0; mode < 3; ++mode)
        {
          options.diffraction        = mode < 2;
          options.diffraction_lambda = mode == 0 ? 1. : 2.;
          errors[mode]               = jump_error(particles, points, cracks, options);
        }
      errors[3] = jump_error(particles, points, {}, options);
      std::printf("           %.1f   %.2e   %.2e   %.2e   %.2e\n", t, errors[0], errors[1],
                  errors[2], errors[3]);
      EXPECT_LT(errors[0], errors[3]) << "t = " << t;
      EXPECT_LE(errors[1], errors[0]) << "t = " << t;
    }
}

TEST(MlsDiffraction, JumpWithParticlesOnTheCrackLine)
{
  // Particles at (i d, j d), d = 1/16 (exact in binary), so a row lies
  // exactly on the crack line y = 0 (crack from x = -10 to the tip at the
  // origin, direction +x: its left side is y > 0). By the crack rule
  // (geometry::crack_separates) the particles and evaluation points on the
  // line belong to the upper face. The field: x + 1 on the upper face and
  // the line, x - 1 below. Evaluation points at least R behind the tip, on
  // the line and near it on both sides: each sees exactly the nodes of its
  // face (nodes across are hidden, or diffracted beyond R), so the linear
  // field of its face is reproduced to rounding (tolerance 1e-10, values of
  // order one, as in JumpAcrossTheCrackFaces). Under a rule that hid the
  // line particles from both faces, the points on the line would see no
  // node (Error) and the line particles would carry no weight.
  const double        d = 0.0625;
  std::vector<Point2> particles;
  for (int j = -16; j <= 16; ++j)
    for (int i = -16; i <= 16; ++i)
      particles.push_back({i * d, j * d});
  const std::vector<MlsCrack> cracks = {MlsCrack{{Segment2{{-10., 0.}, {0., 0.}}}, {Point2{0., 0.}}}};
  auto field = [](const Point2 &p) { return p.y >= 0. ? p.x + 1. : p.x - 1. + 0.5 * p.y; };
  std::vector<double> nodal;
  for (const Point2 &p : particles)
    nodal.push_back(field(p));
  MlsOptions options;
  options.support_radius = 5. * d;
  const double        R  = options.support_radius;
  std::vector<Point2> points;
  for (double x = -0.9; x <= -R; x += 0.05)
    for (const double y : {0., 0.1 * d, -0.1 * d, 1e-300, -1e-300, 0.5 * d, -0.5 * d})
      points.push_back({x, y});
  for (int mode = 0; mode < 2; ++mode)
    {
      options.diffraction = mode == 1;
      const ShapeFunctions sf = mls_shape_functions(particles, points, cracks, options);
      std::vector<double>  values;
      interpolate_scalar(sf, nodal, values);
      double error = 0.;
      for (std::size_t i = 0; i < points.size(); ++i)
        {
          error = std::max(error, std::abs(values[i] - field(points[i])));
          // The line particles are in the rows of the points on the line and
          // above it, absent from those below.
          bool has_line_particle = false;
          for (std::size_t k = sf.offsets[i]; k < sf.offsets[i + 1]; ++k)
            has_line_particle = has_line_particle || particles[sf.particle[k]].y == 0.;
          EXPECT_EQ(has_line_particle, points[i].y >= 0.) << points[i].x << " " << points[i].y;
        }
      std::printf("[ measured ] jump field, particles on the crack line, %s: max error %.2e\n",
                  mode == 0 ? "visibility" : "diffraction", error);
      EXPECT_LT(error, 1e-10);
    }
}

TEST(MlsDiffraction, JumpWithParticlesWithinRoundOffOfA45DegreeCrack)
{
  // Case 1's lattice (x = -15 mm + (i + 1/2) d, y = -30 mm + (j + 1/2) d,
  // d = 0.2 mm) near the middle of its crack from (-5, -5) to (5, 5) mm:
  // the lattice points with x = y lie on the crack line up to round-off
  // (exactly on it or about 1e-18 m off). Field: 1 + x/L on the crack's
  // left side (exact orientation >= 0, the crack rule's tie-break), -1 + y/L
  // on its right side, L = 1 mm. Evaluated at the particles near the line
  // (at least R from the tips and from the cloud's edge): each must see the
  // nodes of its own side only, as the exact rule assigns them, so the
  // linear field is reproduced to rounding (tolerance 1e-10, values of order
  // one). Inexact side tests would mix the faces for the on-line particles.
  const double        d = 2e-4, L = 1e-3;
  const Point2        a{-5e-3, -5e-3}, b{5e-3, 5e-3};
  std::vector<Point2> particles;
  for (int j = 135; j < 165; ++j)
    for (int i = 60; i < 90; ++i)
      particles.push_back({-15e-3 + (i + 0.5) * d, -30e-3 + (j + 0.5) * d});
  auto field = [&](const Point2 &p) {
    return geometry::orientation(a, b, p) >= 0 ? 1. + p.x / L : -1. + p.y / L;
  };
  std::vector<double> nodal;
  std::size_t         n_exact = 0, n_near = 0;
  for (const Point2 &p : particles)
    {
      nodal.push_back(field(p));
      n_exact += geometry::orientation(a, b, p) == 0;
      n_near += std::abs(p.x - p.y) < 1e-15;
    }
  std::printf("[ measured ] case-1 lattice patch: %zu particles within 1e-15 m of the crack line, "
              "%zu of them exactly on it\n",
              n_near, n_exact);
  EXPECT_EQ(n_near, 30u); // the situation tested: a full diagonal of the patch
  MlsOptions options;
  options.support_radius = 4. * d;
  const double        R  = options.support_radius;
  std::vector<Point2> points;
  for (const Point2 &p : particles)
    if (std::abs(p.x - p.y) < 2.5 * d && std::abs(p.x) < 3e-3 - R && std::abs(p.y) < 3e-3 - R)
      points.push_back(p);
  ASSERT_GT(points.size(), 50u);
  for (int mode = 0; mode < 2; ++mode)
    {
      options.diffraction = mode == 1;
      const std::vector<MlsCrack> cracks = {MlsCrack{{Segment2{a, b}}, {a, b}}};
      const ShapeFunctions        sf     = mls_shape_functions(particles, points, cracks, options);
      std::vector<double> values;
      interpolate_scalar(sf, nodal, values);
      double error = 0.;
      for (std::size_t i = 0; i < points.size(); ++i)
        error = std::max(error, std::abs(values[i] - field(points[i])));
      std::printf("[ measured ] jump field on the case-1 lattice patch, %s: max error %.2e\n",
                  mode == 0 ? "visibility" : "diffraction", error);
      EXPECT_LT(error, 1e-10);
    }
}

TEST(MlsDiffraction, ContinuityAheadOfTheTip)
{
  // For a node I below the crack, behind the tip, the visibility criterion
  // hides I from points just left of the ray from x_I through the tip and
  // shows it to points just right of it: phi_I jumps across that ray, ahead
  // of the tip. Diffraction makes phi_I continuous (and C1: the weight is
  // C1 on that ray for any lambda).
  const double d = 0.05;
  MlsOptions   options;
  options.support_radius = 8. * d;
  const double R         = options.support_radius;
  const auto   particles = lattice({-1., -1.}, 40, 40, d);
  const auto   cracks    = crack_to_origin();
  // The particle nearest (-0.2 R, -0.1 R).
  unsigned int node = 0;
  for (unsigned int i = 0; i < particles.size(); ++i)
    if ((particles[i] - Point2{-0.2 * R, -0.1 * R}).norm() <
        (particles[node] - Point2{-0.2 * R, -0.1 * R}).norm())
      node = i;
  const Point2 x_I       = particles[node];
  const Point2 direction = (Point2{0., 0.} - x_I) * (1. / x_I.norm());
  const Point2 normal{-direction.y, direction.x};
  const double epsilon = 1e-9 * R;
  std::vector<Point2> points;
  for (const double t : {0.1 * R, 0.3 * R, 0.5 * R})
    {
      const Point2 on_ray = direction * t;
      points.push_back(on_ray + normal * epsilon);
      points.push_back(on_ray - normal * epsilon);
    }
  for (const bool diffraction : {false, true})
    {
      options.diffraction     = diffraction;
      const ShapeFunctions sf = mls_shape_functions(particles, points, cracks, options);
      double max_jump = 0., max_gradient_jump = 0., max_phi = 0., max_gradient = 0.;
      for (std::size_t i = 0; i < points.size(); i += 2)
        {
          // Largest jump over all particles of the row pair.
          std::map<unsigned int, std::array<double, 6>> pair;
          for (int side = 0; side < 2; ++side)
            for (std::size_t k = sf.offsets[i + side]; k < sf.offsets[i + side + 1]; ++k)
              {
                auto &e        = pair[sf.particle[k]];
                e[3 * side]     = sf.value[k];
                e[3 * side + 1] = sf.dx[k];
                e[3 * side + 2] = sf.dy[k];
              }
          for (const auto &[I, e] : pair)
            {
              max_jump = std::max(max_jump, std::abs(e[0] - e[3]));
              max_gradient_jump =
                std::max({max_gradient_jump, std::abs(e[1] - e[4]), std::abs(e[2] - e[5])});
              max_phi = std::max({max_phi, std::abs(e[0]), std::abs(e[3])});
              max_gradient = std::max({max_gradient, std::hypot(e[1], e[2]), std::hypot(e[4], e[5])});
            }
        }
      std::printf("[ measured ] across the ray ahead of the tip (offset 2e-9 R): %s: max jump of "
                  "phi %.2e, of grad phi x R %.2e (max phi %.2e)\n",
                  diffraction ? "diffraction" : "visibility", max_jump, max_gradient_jump * R,
                  max_phi);
      if (diffraction)
        {
          // Continuity: the two points are 2 epsilon apart, so a
          // continuous phi differs by at most about 2 epsilon max|grad phi|
          // (margin 2 for the variation of grad phi between them) plus
          // rounding 1e-13. C1: the gradient differs by about 2 epsilon
          // |grad grad phi| ~ 1e-8 / R, against O(|grad phi|) ~ 0.1 / R for
          // a kink; tolerance 1e-6 / R.
          EXPECT_LT(max_jump, 2. * (2. * epsilon * max_gradient) + 1e-13);
          EXPECT_LT(max_gradient_jump * R, 1e-6);
        }
      else
        {
          // The visibility criterion's jump: a sizeable part of phi.
          EXPECT_GT(max_jump, 1e-3 * max_phi);
        }
    }
}

namespace
{
  /// A crack-tip field, discontinuous across the faces y = 0, x < 0 and
  /// continuous ahead: f = sqrt(r) sin(theta/2), theta in (-pi, pi].
  double tip_field(const Point2 &p)
  {
    return std::sqrt(p.norm()) * std::sin(0.5 * std::atan2(p.y, p.x));
  }
  Point2 tip_field_gradient(const Point2 &p)
  {
    // f = sqrt(r) sin(th/2): f_r = sin(th/2)/(2 sqrt r), f_th/r = cos(th/2)/(2 sqrt r).
    const double r = p.norm(), th = std::atan2(p.y, p.x);
    const double fr = std::sin(0.5 * th) / (2. * std::sqrt(r));
    const double ft = std::cos(0.5 * th) / (2. * std::sqrt(r));
    return {fr * std::cos(th) - ft * std::sin(th), fr * std::sin(th) + ft * std::cos(th)};
  }

  /// RMS errors of the value and gradient of tip_field over @p points.
  void tip_field_errors(const std::vector<Point2> &particles, const std::vector<Point2> &points,
                        const MlsOptions &options, double &value_error, double &gradient_error)
  {
    const ShapeFunctions sf = mls_shape_functions(particles, points, crack_to_origin(), options);
    std::vector<double>  nodal(particles.size()), values;
    std::vector<Point2>  gradients;
    for (std::size_t i = 0; i < particles.size(); ++i)
      nodal[i] = tip_field(particles[i]);
    interpolate_scalar(sf, nodal, values);
    interpolate_scalar_gradient(sf, nodal, gradients);
    value_error = gradient_error = 0.;
    for (std::size_t i = 0; i < points.size(); ++i)
      {
        value_error += std::pow(values[i] - tip_field(points[i]), 2);
        gradient_error += (gradients[i] - tip_field_gradient(points[i])).norm_square();
      }
    value_error    = std::sqrt(value_error / points.size());
    gradient_error = std::sqrt(gradient_error / points.size());
  }
} // namespace

TEST(MlsDiffraction, LambdaChoiceOnCrackTipField)
{
  // The choice of the default lambda, measured: interpolate the sqrt(r)
  // crack-tip field (the shape of the Williams displacements) on irregular
  // particles and compare RMS errors of value and gradient over an annulus
  // R/4 < r < 2R around the tip (where the interaction-integral domains
  // begin), for lambda = 1, 2 and the visibility criterion. The default
  // must be the better of the two lambdas on the gradient (the quantity the
  // interaction integral uses). The visibility criterion is printed for
  // comparison: it is measured more accurate pointwise here, but its shape
  // functions jump ahead of the tip (ContinuityAheadOfTheTip), which is why
  // diffraction is the default.
  const double d = 0.05;
  MlsOptions   options;
  options.support_radius = 8. * d;
  const double R         = options.support_radius;
  const auto   particles = perturbed(lattice({-1., -1.}, 40, 40, d), d, 0.3, 17);
  std::vector<Point2> points;
  for (const Point2 &p : random_points({-2. * R, -2. * R}, {2. * R, 2. * R}, 4000, 21))
    if (p.norm() > 0.25 * R && p.norm() < 2. * R && std::abs(p.y) > 1e-3 * R)
      points.push_back(p);

  const MlsOptions defaults;
  double           value_error[3], gradient_error[3];
  const double     lambdas[2] = {1., 2.};
  for (int k = 0; k < 2; ++k)
    {
      options.diffraction        = true;
      options.diffraction_lambda = lambdas[k];
      tip_field_errors(particles, points, options, value_error[k], gradient_error[k]);
    }
  options.diffraction = false;
  tip_field_errors(particles, points, options, value_error[2], gradient_error[2]);
  std::printf("[ measured ] sqrt(r) tip field, RMS error of value / of gradient x sqrt(R): "
              "lambda 1: %.3e / %.3e, lambda 2: %.3e / %.3e, visibility: %.3e / %.3e\n",
              value_error[0], gradient_error[0] * std::sqrt(R), value_error[1],
              gradient_error[1] * std::sqrt(R), value_error[2], gradient_error[2] * std::sqrt(R));
  const int chosen = defaults.diffraction_lambda == 1. ? 0 : 1;
  ASSERT_TRUE(defaults.diffraction_lambda == 1. || defaults.diffraction_lambda == 2.);
  EXPECT_LE(gradient_error[chosen], gradient_error[1 - chosen]);
  EXPECT_LE(value_error[chosen], value_error[1 - chosen]);
}

// ---------------------------------------------------------------------------
// Errors, determinism, timing.

TEST(MlsErrors, TooFewOrBadlyPlacedParticles)
{
  MlsOptions options;
  options.support_radius = 1.;
  // Five particles: fewer than the six basis functions.
  const std::vector<Point2> five = {{0., 0.}, {0.1, 0.}, {0., 0.1}, {0.1, 0.1}, {0.05, 0.05}};
  EXPECT_THROW(mls_shape_functions(five, {{0.05, 0.05}}, {}, options), Error);

  // Enough particles, but all on one line: A singular. The message names
  // the point.
  std::vector<Point2> line;
  for (int i = 0; i < 50; ++i)
    line.push_back({0.02 * i, 0.});
  try
    {
      mls_shape_functions(line, {{0.5, 0.25}}, {}, options);
      ADD_FAILURE() << "no error for collinear particles";
    }
  catch (const Error &e)
    {
      EXPECT_NE(std::string(e.what()).find("(0.5, 0.25)"), std::string::npos) << e.what();
    }

  // A point outside the cloud's reach.
  const auto cloud = lattice({0., 0.}, 10, 10, 0.1);
  try
    {
      mls_shape_functions(cloud, {{0.5, 0.5}, {5., 5.}}, {}, options);
      ADD_FAILURE() << "no error for a point with no neighbours";
    }
  catch (const Error &e)
    {
      EXPECT_NE(std::string(e.what()).find("(5, 5)"), std::string::npos) << e.what();
    }

  // A point whose support is cut off by a crack with no tip (a wall).
  const std::vector<MlsCrack> wall = {{{Segment2{{0.15, -1.}, {0.15, 2.}}}, {}}};
  options.support_radius           = 0.16;
  EXPECT_THROW(mls_shape_functions(cloud, {{0.14, 0.5}}, wall, options), Error);

  // A point on the crack face is no error: by the crack rule it lies on the
  // crack's left (here upper) face and sees that face's nodes, with the
  // visibility criterion too (values checked in
  // MlsDiffraction.JumpWithParticlesOnTheCrackLine).
  options.support_radius                = 0.3;
  options.diffraction                   = false;
  const std::vector<MlsCrack> to_middle = {{{Segment2{{-1., 0.5}, {0.5, 0.5}}}, {Point2{0.5, 0.5}}}};
  EXPECT_NO_THROW(mls_shape_functions(cloud, {{0.3, 0.5}}, to_middle, options));
  options.diffraction = true;

  // Bad options and bad sizes.
  options.support_radius = -1.;
  EXPECT_THROW(mls_shape_functions(cloud, {{0.5, 0.5}}, {}, options), Error);
  options.support_radius     = 0.3;
  options.diffraction_lambda = 0.;
  EXPECT_THROW(mls_shape_functions(cloud, {{0.5, 0.5}}, {}, options), Error);
  options.diffraction_lambda = 2.;
  EXPECT_THROW(mls_shape_functions(cloud, {{std::nan(""), 0.5}}, {}, options), Error);
  const ShapeFunctions sf = mls_shape_functions(cloud, {{0.5, 0.5}}, {}, options);
  std::vector<double>  values;
  EXPECT_THROW(interpolate_scalar(sf, std::vector<double>(3, 0.), values), Error);
}

TEST(MlsDeterminism, IndependentOfThreadCount)
{
  // Bitwise equality (tolerance 0): the work is split in fixed blocks and
  // each point is computed by one thread in a fixed order.
  const double d = 0.05;
  MlsOptions   options;
  options.support_radius = 8. * d;
  const auto particles   = perturbed(lattice({-1., -1.}, 40, 40, d), d, 0.3, 1);
  const auto points      = random_points({-0.9, -0.9}, {0.9, 0.9}, 2000, 2);
  ShapeFunctions one_thread;
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
    one_thread = mls_shape_functions(particles, points, crack_to_origin(), options);
  }
  const ShapeFunctions many = mls_shape_functions(particles, points, crack_to_origin(), options);
  EXPECT_EQ(one_thread.offsets, many.offsets);
  EXPECT_EQ(one_thread.particle, many.particle);
  EXPECT_EQ(one_thread.value, many.value);
  EXPECT_EQ(one_thread.dx, many.dx);
  EXPECT_EQ(one_thread.dy, many.dy);
}

TEST(MlsTiming, TenThousandPointsTwoHundredNeighbours)
{
  // 100 x 100 irregular particles, R = 8 d (pi 64 ~ 201 neighbours),
  // 10,000 evaluation points inside, a crack through the middle. Prints
  // the time; checks the neighbour count and partition of unity
  // (tolerance 1e-12: rounding of a sum of ~200 terms of order 1e-2).
  const double d = 0.01;
  MlsOptions   options;
  options.support_radius = 8. * d;
  const auto particles   = perturbed(lattice({0., 0.}, 100, 100, d), d, 0.3, 4);
  const auto points      = random_points({0.1, 0.1}, {0.9, 0.9}, 10000, 8);
  const std::vector<MlsCrack> cracks = {{{Segment2{{-1., 0.5}, {0.5, 0.5}}}, {Point2{0.5, 0.5}}}};
  const auto           start = std::chrono::steady_clock::now();
  const ShapeFunctions sf    = mls_shape_functions(particles, points, cracks, options);
  const double         seconds =
    std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const double mean_neighbours = static_cast<double>(sf.particle.size()) / points.size();
  std::printf("[ measured ] %zu points, %.1f neighbours on average: %.3f s\n", points.size(),
              mean_neighbours, seconds);
  // Hidden nodes near the crack lower the mean a little below pi 64.
  EXPECT_GT(mean_neighbours, 180.);
  EXPECT_LT(mean_neighbours, 210.);
  double worst = 0.;
  for (std::size_t i = 0; i < sf.n_points(); ++i)
    {
      double sum = 0.;
      for (std::size_t k = sf.offsets[i]; k < sf.offsets[i + 1]; ++k)
        sum += sf.value[k];
      worst = std::max(worst, std::abs(sum - 1.));
    }
  EXPECT_LT(worst, 1e-12);
}
