// Tests of the particles module: the particle set, lattice and irregular
// seeding, domain location and Voronoi volumes clipped to the domain.
#include <peridsif/base/exceptions.h>
#include <peridsif/geometry/domain.h>
#include <peridsif/geometry/mesh_reader.h>
#include <peridsif/particles/domain_locator.h>
#include <peridsif/particles/particle_set.h>
#include <peridsif/particles/seeding.h>
#include <peridsif/particles/voronoi.h>

#include <gtest/gtest.h>
#include <tbb/global_control.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numeric>
#include <random>
#include <string>
#include <vector>

using peridsif::Point2;
using peridsif::geometry::Domain;
using namespace peridsif::particles;

namespace
{
  constexpr double pi = 3.14159265358979323846;
  constexpr double mm = 1.e-3;

  /// Counter-clockwise axis-aligned rectangle [x0, x1] x [y0, y1].
  std::vector<Point2> rectangle_ring(double x0, double y0, double x1, double y1)
  {
    return {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}};
  }

  /// A circle of radius r about c as a regular n-gon, clockwise (a hole).
  std::vector<Point2> circle_hole_ring(const Point2 &c, double r, int n)
  {
    std::vector<Point2> ring;
    for (int k = 0; k < n; ++k)
      {
        const double angle = -2. * pi * k / n;
        ring.push_back({c.x + r * std::cos(angle), c.y + r * std::sin(angle)});
      }
    return ring;
  }

  Domain rectangle_domain(double width, double height)
  {
    Domain domain;
    domain.rings = {rectangle_ring(-width / 2, -height / 2, width / 2, height / 2)};
    return domain;
  }

  /// Case 2's plate: 30 x 60 mm with a central hole of radius 2.5 mm (128-gon).
  Domain plate_with_hole()
  {
    Domain domain = rectangle_domain(30 * mm, 60 * mm);
    domain.rings.push_back(circle_hole_ring({0., 0.}, 2.5 * mm, 128));
    return domain;
  }

  /// Case 3's L-shaped plate: arms [0,50]x[0,20] and [0,20]x[0,50] mm, the
  /// re-entrant corner rounded with radius 10 mm about (30, 30) mm (a 32-gon arc).
  Domain l_shaped_domain()
  {
    Domain              domain;
    std::vector<Point2> ring  = {{0., 0.}, {50 * mm, 0.}, {50 * mm, 20 * mm}};
    const int           n_arc = 32;
    for (int k = 0; k <= n_arc; ++k)
      {
        // From angle 270 to 180 degrees, clockwise about (30, 30) mm.
        const double angle = 1.5 * pi - 0.5 * pi * k / n_arc;
        ring.push_back({30 * mm + 10 * mm * std::cos(angle), 30 * mm + 10 * mm * std::sin(angle)});
      }
    ring.push_back({20 * mm, 50 * mm});
    ring.push_back({0., 50 * mm});
    domain.rings = {ring};
    return domain;
  }

  /// Chen's plate: 20 x 40 mm centred at the origin (the crack does not
  /// change volumes, so it is not in the rings).
  Domain chen_plate()
  {
    return rectangle_domain(20 * mm, 40 * mm);
  }

  /// Independent reference: signed shoelace area of a ring.
  double shoelace(const std::vector<Point2> &ring)
  {
    double sum = 0.;
    for (std::size_t k = 0; k < ring.size(); ++k)
      {
        const Point2 &a = ring[k], &b = ring[(k + 1) % ring.size()];
        sum += a.x * b.y - b.x * a.y;
      }
    return 0.5 * sum;
  }

  /// Independent reference: outer area minus hole areas.
  double reference_area(const Domain &domain)
  {
    double area = std::abs(shoelace(domain.rings[0]));
    for (std::size_t r = 1; r < domain.rings.size(); ++r)
      area -= std::abs(shoelace(domain.rings[r]));
    return area;
  }

  /// Independent reference: crossing-number point-in-polygon (points exactly
  /// on the boundary are not used with it).
  bool reference_contains(const Domain &domain, const Point2 &p)
  {
    bool in = false;
    for (const auto &ring : domain.rings)
      for (std::size_t k = 0; k < ring.size(); ++k)
        {
          const Point2 &a = ring[k], &b = ring[(k + 1) % ring.size()];
          if ((a.y > p.y) != (b.y > p.y) && p.x < a.x + (p.y - a.y) * (b.x - a.x) / (b.y - a.y))
            in = !in;
        }
    return in;
  }

  /// Compensated (Neumaier) sum: the check then measures the volumes'
  /// errors, not those of adding 1e5 nearly equal terms.
  double sum(const std::vector<double> &values)
  {
    double total = 0., compensation = 0.;
    for (const double v : values)
      {
        const double t = total + v;
        compensation += (std::abs(total) >= std::abs(v)) ? (total - t) + v : (v - t) + total;
        total = t;
      }
    return total + compensation;
  }

  SeedOptions options(double spacing, Arrangement arrangement, unsigned int seed = 1)
  {
    SeedOptions o;
    o.spacing      = spacing;
    o.arrangement  = arrangement;
    o.irregularity = 0.3;
    o.seed         = seed;
    return o;
  }
} // namespace

TEST(ParticleSet, LayoutAndConsistency)
{
  ParticleSet set;
  set.add_owned_particle({1., 2.}, 0.5, 7);
  set.add_owned_particle({3., 4.}, 0.25, 9);
  EXPECT_EQ(set.size(), 2u);
  EXPECT_EQ(set.n_owned, 2u);
  EXPECT_EQ(set.n_ghost(), 0u);
  EXPECT_EQ(set.position(1), (Point2{3., 4.}));
  EXPECT_EQ(set.positions()[0], (Point2{1., 2.}));
  EXPECT_EQ(set.global_id[1], 9u);
  EXPECT_NO_THROW(set.check_consistency());
  set.volume.pop_back();
  EXPECT_THROW(set.check_consistency(), peridsif::Error);
  set.volume.push_back(0.25);
  set.n_owned = 3;
  EXPECT_THROW(set.check_consistency(), peridsif::Error);
  // A ghost present: appending an owned particle would break the layout.
  set.n_owned = 1;
  EXPECT_THROW(set.add_owned_particle({0., 0.}, 1., 10), peridsif::Error);
}

// Regular lattice on a rectangle whose sides are multiples of d: every cell
// is a d x d square, boundary cells after clipping too. Tolerance 1e-12
// relative: the cell vertices are circumcentres computed in double from
// coordinates of order 3e-2 m, an error of a few 1e-18 m on sides of 5e-4 m.
TEST(Seeding, RegularRectangleHasSquareCells)
{
  const double d         = 0.5 * mm;
  const Domain domain    = rectangle_domain(30 * mm, 60 * mm);
  const auto   particles = seed_particles(domain, options(d, Arrangement::regular));
  ASSERT_EQ(particles.size(), 60u * 120u); // (B/d)(H/d)
  EXPECT_EQ(particles.n_owned, particles.size());
  EXPECT_EQ(particles.spacing, d);
  double worst = 0.;
  for (std::size_t i = 0; i < particles.size(); ++i)
    worst = std::max(worst, std::abs(particles.volume[i] - d * d) / (d * d));
  EXPECT_LT(worst, 1e-12);
  std::printf("  regular 30x60 mm, d = 0.5 mm: max |V - d^2| / d^2 = %.2e\n", worst);
  // Row-major, cell-centred: particle 0 at the lower-left cell centre,
  // particle 60 starts the second row; global ids follow storage order.
  // Tolerance 1e-15 m: one rounding of coordinates of order 1e-2 m.
  EXPECT_NEAR(particles.x[0], -15 * mm + d / 2, 1e-15);
  EXPECT_NEAR(particles.y[0], -30 * mm + d / 2, 1e-15);
  EXPECT_NEAR(particles.x[59], 15 * mm - d / 2, 1e-15);
  EXPECT_EQ(particles.y[59], particles.y[0]);
  EXPECT_NEAR(particles.y[60], -30 * mm + 1.5 * d, 1e-15);
  EXPECT_EQ(particles.x[60], particles.x[0]);
  for (std::size_t i = 0; i < particles.size(); ++i)
    ASSERT_EQ(particles.global_id[i], i);
}

// Volumes sum to the domain area. Reference: the shoelace area of the rings.
// Both the cells and the domain are polygons and Boost.Geometry clips them
// exactly up to round-off, and neighbouring cells share bit-identical
// vertices, so the only error is round-off in ~1e4-1e5 cell areas and their
// sum (taken compensated): tolerance 1e-13 relative (measured: at most
// 3e-16 on every case below), far inside the 0.1 %
// the method needs.
struct AreaCase
{
  std::string name;
  Domain      domain;
  double      spacing;
};

class VolumeSum : public ::testing::TestWithParam<Arrangement>
{
};

TEST_P(VolumeSum, EqualsDomainArea)
{
  const std::vector<AreaCase> cases = {
      {"rectangle 30x60 mm", rectangle_domain(30 * mm, 60 * mm), 0.25 * mm},
      {"rectangle with 128-gon hole", plate_with_hole(), 0.25 * mm},
      {"L-shape with rounded corner", l_shaped_domain(), 0.25 * mm},
      {"Chen plate 20x40 mm", chen_plate(), 0.1 * mm}};
  for (const auto &c : cases)
    {
      const auto   particles = seed_particles(c.domain, options(c.spacing, GetParam()));
      const double area      = reference_area(c.domain);
      const double total     = sum(particles.volume);
      EXPECT_LT(std::abs(total - area) / area, 1e-13)
          << c.name << ": sum " << total << " area " << area;
      RecordProperty(c.name + " relative error", std::to_string(std::abs(total - area) / area));
      std::printf("  %-30s %8zu particles, |sum - area| / area = %.2e\n", c.name.c_str(),
                  particles.size(), std::abs(total - area) / area);
      // No particle has a negative or zero volume (all lie inside), and none
      // a volume larger than its neighbourhood allows (4 d^2 is far above the
      // d^2 (1 + 2 beta)^2 = 2.56 d^2 bound of a perturbed lattice cell).
      for (std::size_t i = 0; i < particles.size(); ++i)
        {
          ASSERT_GT(particles.volume[i], 0.) << c.name << " particle " << i;
          ASSERT_LT(particles.volume[i], 4. * c.spacing * c.spacing) << c.name << " particle " << i;
        }
    }
}

INSTANTIATE_TEST_SUITE_P(Arrangements, VolumeSum,
                         ::testing::Values(Arrangement::regular, Arrangement::irregular));

// Irregular arrangement (seed Eq. 31), on the plate with a hole so that the
// boundary redraw is exercised.
TEST(Seeding, IrregularPerturbation)
{
  const Domain domain    = plate_with_hole();
  const double d         = 0.25 * mm;
  const auto   regular   = seed_particles(domain, options(d, Arrangement::regular));
  const auto   irregular = seed_particles(domain, options(d, Arrangement::irregular, 1));
  const auto   again     = seed_particles(domain, options(d, Arrangement::irregular, 1));
  const auto   other     = seed_particles(domain, options(d, Arrangement::irregular, 2));
  ASSERT_EQ(irregular.size(), regular.size());
  ASSERT_EQ(other.size(), regular.size());
  // Each displacement within beta d per coordinate. Tolerance 1e-15 m on
  // top: x + d beta r is rounded once, an error below 1e-17 m here.
  const double bound     = 0.3 * d;
  double       max_shift = 0.;
  std::size_t  n_moved   = 0;
  for (std::size_t i = 0; i < regular.size(); ++i)
    {
      const double dx = irregular.x[i] - regular.x[i], dy = irregular.y[i] - regular.y[i];
      ASSERT_LE(std::abs(dx), bound + 1e-15) << i;
      ASSERT_LE(std::abs(dy), bound + 1e-15) << i;
      max_shift = std::max({max_shift, std::abs(dx), std::abs(dy)});
      n_moved += (dx != 0. || dy != 0.);
      // Inside the domain (independent crossing-number test).
      ASSERT_TRUE(reference_contains(domain, irregular.position(i))) << i;
    }
  // The draws fill [-beta d, beta d): with ~2.9e4 x 2 uniform draws the
  // largest is within 1e-3 of the bound with probability 1 - 1e-25.
  EXPECT_GT(max_shift, 0.999 * bound);
  // Every particle moves: a fallback to the lattice point needs 16 failed
  // draws in a row, which even next to the boundary has probability < 1e-4.
  EXPECT_GE(n_moved, regular.size() - 2);
  // Same seed: bit-identical; another seed: different positions.
  EXPECT_EQ(irregular.x, again.x);
  EXPECT_EQ(irregular.y, again.y);
  EXPECT_EQ(irregular.volume, again.volume);
  std::size_t n_different = 0;
  for (std::size_t i = 0; i < regular.size(); ++i)
    n_different += (other.x[i] != irregular.x[i] || other.y[i] != irregular.y[i]);
  EXPECT_GT(n_different, regular.size() * 99 / 100);
}

// The irregular arrangement on a small plate with a hole (68 particles):
// perturbation bound, boundary redraw, volumes summing to the area. The quick
// form of the two checks above, for the sanitizer run (ctest -L sanitize),
// where CGAL's exact arithmetic makes those take many minutes.
TEST(Seeding, SmallIrregularPlateWithHole)
{
  Domain domain = rectangle_domain(5 * mm, 4 * mm);
  domain.rings.push_back(circle_hole_ring({0., 0.}, 1. * mm, 16));
  const double d         = 0.5 * mm;
  const auto   regular   = seed_particles(domain, options(d, Arrangement::regular));
  const auto   irregular = seed_particles(domain, options(d, Arrangement::irregular, 3));
  ASSERT_EQ(irregular.size(), regular.size());
  ASSERT_GT(irregular.size(), 50u);
  for (std::size_t i = 0; i < regular.size(); ++i)
    {
      ASSERT_LE(std::abs(irregular.x[i] - regular.x[i]), 0.3 * d + 1e-15) << i;
      ASSERT_LE(std::abs(irregular.y[i] - regular.y[i]), 0.3 * d + 1e-15) << i;
      ASSERT_TRUE(reference_contains(domain, irregular.position(i))) << i;
      ASSERT_GT(irregular.volume[i], 0.) << i;
      ASSERT_LT(irregular.volume[i], 4. * d * d) << i;
    }
  const double area = reference_area(domain);
  EXPECT_LT(std::abs(sum(irregular.volume) - area) / area, 1e-13);
  EXPECT_LT(std::abs(sum(regular.volume) - area) / area, 1e-13);
}

// The volumes do not depend on the number of threads (the triangulation's
// circumcentres and the cells are computed in parallel): bitwise equality
// (tolerance 0) on a plate with a hole, whose boundary cells take the exact
// clipping, for both arrangements.
TEST(Voronoi, IndependentOfThreadCount)
{
  Domain domain = rectangle_domain(12 * mm, 10 * mm);
  domain.rings.push_back(circle_hole_ring({0.7 * mm, -0.3 * mm}, 2. * mm, 64));
  const double d = 0.1 * mm;
  for (const auto arrangement : {Arrangement::regular, Arrangement::irregular})
    {
      const std::vector<Point2> positions =
        seed_positions(domain, options(d, arrangement, 5));
      std::vector<double> one_thread;
      {
        tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
        one_thread = voronoi_volumes(positions, domain);
      }
      // more threads than cores too: the work is then split differently
      for (const int threads : {2, 3, 8})
        {
          tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
          tbb::task_arena     arena(threads);
          std::vector<double> volumes;
          arena.execute([&] { volumes = voronoi_volumes(positions, domain); });
          EXPECT_EQ(volumes, one_thread) << threads << " threads";
        }
    }
}

namespace
{
  /// lattice_voronoi_volumes() against voronoi_volumes() on the same points
  /// (tolerance 0: the squares' corners are computed as the triangulation's
  /// are, and the rest is the triangulation); returns how many points were
  /// triangulated.
  std::size_t expect_lattice_volumes_match(const Domain &domain, const double d,
                                           const std::string &name)
  {
    const DomainLocator       locator(domain, 4. * d);
    const SeedOptions         o         = options(d, Arrangement::regular);
    const Lattice             lattice   = lattice_of(locator, o);
    const std::vector<Point2> positions = seed_positions(locator, o);
    std::size_t               n_general = 0;
    const auto fast = lattice_voronoi_volumes(positions, locator, positions.size(), lattice,
                                              &n_general);
    const auto reference = voronoi_volumes(positions, locator);
    EXPECT_EQ(fast.size(), reference.size()) << name;
    std::size_t n_different = 0;
    for (std::size_t i = 0; i < std::min(fast.size(), reference.size()); ++i)
      n_different += fast[i] != reference[i];
    EXPECT_EQ(n_different, 0u) << name << ": " << positions.size() << " particles";
    // the squares were used, and the edges were triangulated
    EXPECT_GT(n_general, 0u) << name;
    EXPECT_LT(n_general, positions.size()) << name;
    std::printf("  %-30s %8zu particles, %8zu triangulated\n", name.c_str(), positions.size(),
                n_general);
    return n_general;
  }
} // namespace

// A plate with a slanted edge (partial rows, exact clipping of the cut
// cells), 75 spacings across so that some cells are squares: the same
// volumes, bit for bit. A point moved off the lattice (of a smaller plate)
// sends every point through the triangulation. (The sanitizers' runs take
// 3.2 minutes for it: CGAL's exact clipping of the 1,200 boundary cells of
// each set is slow under UBSan's vptr checks.)
TEST(Voronoi, LatticeCellsMatchTheTriangulation)
{
  Domain domain;
  domain.rings = {{{0., 0.}, {7.5 * mm, 0.}, {7.5 * mm, 7.1 * mm}, {7.1 * mm, 7.5 * mm}, {0., 7.5 * mm}}};
  const double d = 0.1 * mm;
  expect_lattice_volumes_match(domain, d, "plate with a slanted edge");

  domain.rings = {{{0., 0.}, {2. * mm, 0.}, {2. * mm, 1.5 * mm}, {1.5 * mm, 2. * mm}, {0., 2. * mm}}};
  const DomainLocator locator(domain, 4. * d);
  const SeedOptions   o     = options(d, Arrangement::regular);
  std::vector<Point2> moved = seed_positions(locator, o);
  moved[moved.size() / 2].x += 0.01 * d;
  std::size_t n_general = 0;
  const auto  off =
    lattice_voronoi_volumes(moved, locator, moved.size(), lattice_of(locator, o), &n_general);
  EXPECT_EQ(n_general, moved.size());
  EXPECT_EQ(off, voronoi_volumes(moved, locator));
}

// The plates of the cases, and a piece of case 1's plate (rows 40 to 199 of
// 240, as a distributed run's neighbourhood): the same volumes, bit for bit.
// (Too large for the sanitizers' runs.)
TEST(Voronoi, LatticeCellsMatchTheTriangulationOnTheCasePlates)
{
  const Domain rectangle = rectangle_domain(30 * mm, 60 * mm);
  expect_lattice_volumes_match(rectangle, 0.25 * mm, "rectangle 30x60 mm");
  expect_lattice_volumes_match(plate_with_hole(), 0.25 * mm, "rectangle with 128-gon hole");
  expect_lattice_volumes_match(l_shaped_domain(), 0.25 * mm, "L-shape with rounded corner");
  expect_lattice_volumes_match(chen_plate(), 0.1 * mm, "Chen plate 20x40 mm");

  const double              d = 0.25 * mm;
  const DomainLocator       locator(rectangle, 4. * d);
  const SeedOptions         o       = options(d, Arrangement::regular);
  const Lattice             lattice = lattice_of(locator, o);
  const std::vector<Point2> all     = seed_positions(locator, o);
  std::vector<Point2>       piece;
  for (const auto &p : all)
    if (p.y > lattice.lower.y + 40 * d && p.y < lattice.lower.y + 200 * d)
      piece.push_back(p);
  std::size_t n_general = 0;
  const auto  fast = lattice_voronoi_volumes(piece, locator, all.size(), lattice, &n_general);
  EXPECT_EQ(fast, voronoi_volumes(piece, locator, all.size()));
  EXPECT_LT(n_general, piece.size());
}

// Hand-made configurations with exact Voronoi volumes. Tolerance 1e-14
// absolute on volumes of order 1 m^2: round-off of a few operations.
TEST(Voronoi, ThreeByThreeLatticeInSquare)
{
  Domain domain;
  domain.rings = {rectangle_ring(0., 0., 3., 3.)};
  std::vector<Point2> points;
  for (int j = 0; j < 3; ++j)
    for (int i = 0; i < 3; ++i)
      points.push_back({0.5 + i, 0.5 + j});
  const auto volumes = voronoi_volumes(points, domain);
  ASSERT_EQ(volumes.size(), 9u);
  for (double v : volumes)
    EXPECT_NEAR(v, 1., 1e-14);
}

TEST(Voronoi, ThreePointsInUnitSquare)
{
  // Cells: x = 1/2 between the lower two; the bisector of (1/4, 1/4) and
  // (1/2, 3/4) is y = 1/2 - (x - 3/8)/2, so the lower-left cell is the
  // trapezoid (0,0), (1/2,0), (1/2,7/16), (0,11/16): area 9/32.
  Domain domain;
  domain.rings = {rectangle_ring(0., 0., 1., 1.)};
  const auto volumes =
      voronoi_volumes(std::vector<Point2>{{0.25, 0.25}, {0.75, 0.25}, {0.5, 0.75}}, domain);
  EXPECT_NEAR(volumes[0], 9. / 32., 1e-14);
  EXPECT_NEAR(volumes[1], 9. / 32., 1e-14);
  EXPECT_NEAR(volumes[2], 14. / 32., 1e-14);
}

TEST(Voronoi, CellsClippedByHole)
{
  // Unit square with a square hole [0.4, 0.6]^2 (clockwise); two points split
  // it at x = 1/2, so each keeps half the square minus half the hole: 0.48.
  Domain domain;
  domain.rings = {rectangle_ring(0., 0., 1., 1.), {{0.4, 0.4}, {0.4, 0.6}, {0.6, 0.6}, {0.6, 0.4}}};
  const auto volumes = voronoi_volumes(std::vector<Point2>{{0.25, 0.5}, {0.75, 0.5}}, domain);
  EXPECT_NEAR(volumes[0], 0.48, 1e-14);
  EXPECT_NEAR(volumes[1], 0.48, 1e-14);
  // A point inside the hole gets only the part of its cell in the domain:
  // with (0.5, 0.5) added its cell is the band 3/8 < x < 5/8, whose part in
  // the domain is 0.25 - 0.2 * 0.2 = 0.21; the others keep 3/8 each.
  const auto with_hole_point =
      voronoi_volumes(std::vector<Point2>{{0.25, 0.5}, {0.75, 0.5}, {0.5, 0.5}}, domain);
  EXPECT_NEAR(with_hole_point[2], 0.25 - 0.04, 1e-14);
  EXPECT_NEAR(with_hole_point[0], 0.375, 1e-14);
  EXPECT_NEAR(with_hole_point[1], 0.375, 1e-14);
}

TEST(Voronoi, ClockwiseOuterRingIsCorrected)
{
  // rings[0] should be counter-clockwise; a clockwise one is reoriented
  // (boost::geometry::correct), giving the same volumes (same tolerance as
  // above).
  Domain domain;
  domain.rings = {{{0., 0.}, {0., 1.}, {1., 1.}, {1., 0.}}};
  const auto volumes =
      voronoi_volumes(std::vector<Point2>{{0.25, 0.25}, {0.75, 0.25}, {0.5, 0.75}}, domain);
  EXPECT_NEAR(volumes[2], 14. / 32., 1e-14);
}

TEST(Voronoi, ParticleSetOverloadMatches)
{
  const Domain domain    = l_shaped_domain();
  const auto   particles = seed_particles(domain, options(1. * mm, Arrangement::irregular, 5));
  // The stand-alone call picks its own tiles (from the mean spacing), so
  // clipping splits cells differently: tolerance 1e-12 relative, round-off.
  const auto volumes = voronoi_volumes(particles, domain);
  ASSERT_EQ(volumes.size(), particles.size());
  for (std::size_t i = 0; i < volumes.size(); ++i)
    ASSERT_NEAR(volumes[i], particles.volume[i], 1e-12 * particles.volume[i]) << i;
}

// DomainLocator::contains against an independent crossing-number test on
// random points (none falls on the boundary with probability 1): exact
// agreement expected.
TEST(DomainLocator, ContainsMatchesReference)
{
  for (const Domain &domain : {plate_with_hole(), l_shaped_domain()})
    {
      const DomainLocator locator(domain, 1. * mm);
      const auto [lower, upper] = locator.bounding_box();
      EXPECT_NEAR(locator.area(), reference_area(domain), 1e-12 * reference_area(domain));
      std::mt19937_64                        engine(3);
      std::uniform_real_distribution<double> u(0., 1.);
      for (int k = 0; k < 20000; ++k)
        {
          const Point2 p{lower.x - 1 * mm + (upper.x - lower.x + 2 * mm) * u(engine),
                         lower.y - 1 * mm + (upper.y - lower.y + 2 * mm) * u(engine)};
          ASSERT_EQ(locator.contains(p), reference_contains(domain, p)) << p.x << " " << p.y;
        }
      // Boundary points count as inside.
      EXPECT_TRUE(locator.contains(domain.rings[0][0]));
      EXPECT_TRUE(locator.contains((domain.rings[0][0] + domain.rings[0][1]) * 0.5));
    }
}

namespace
{
  /// Distance from @p p to the nearest of @p segments.
  double distance_to_edge(const Point2 &p, const std::vector<peridsif::Segment2> &segments)
  {
    double d2 = std::numeric_limits<double>::infinity();
    for (const auto &s : segments)
      {
        const Point2 ab = s.b - s.a, ap = p - s.a;
        const double t = std::clamp(peridsif::dot(ap, ab) / ab.norm_square(), 0., 1.);
        d2             = std::min(d2, (ap - ab * t).norm_square());
      }
    return std::sqrt(d2);
  }

  const std::string mesh_dir = std::string(PERIDSIF_SOURCE_DIR) + "/meshes/";
} // namespace

TEST(DomainLocator, LatticePointsOnTileEdgesAreInside)
{
  // Chen's plate as gmsh gives it (20 x 40 mm; 240 boundary vertices, those
  // along each side off the exact subdivision by round-off), lattices of
  // d = 0.2 and 1 mm, tiles of 3 ... 15 spacings: the tile edges, at a fixed
  // fraction of a tile from the bounding box, fall on lattice points (cell
  // centres) for some of these sizes, and such a point, on the boundary of
  // two tiles' pieces, must not be dropped by the tile that floor() gives
  // it (before the fix: 3 of 20 000 points dropped with 4 d tiles; with the
  // present tile offset and no edge test, 2 of 800 with 5 d tiles at d = 1 mm,
  // 11 with 15 d). Every cell centre lies d/2 or more inside the plate, so
  // all (20/d) (40/d) must be inside (an exact count: no tolerance).
  const Domain domain = peridsif::geometry::read_domain({mesh_dir + "chen.geo", {}, 0, {}});
  for (const double d : {0.2 * mm, 1. * mm})
    for (const double tiles : {3., 4., 5., 6., 8., 10., 15.})
      {
        const DomainLocator locator(domain, tiles * d);
        const auto [lower, upper] = locator.bounding_box();
        const long  n_x = std::lround(20 * mm / d), n_y = std::lround(40 * mm / d);
        std::size_t n_inside = 0;
        for (long j = 0; j < n_y; ++j)
          for (long i = 0; i < n_x; ++i)
            n_inside += locator.contains({lower.x + (i + 0.5) * d, lower.y + (j + 0.5) * d});
        EXPECT_EQ(n_inside, static_cast<std::size_t>(n_x * n_y))
            << "d " << d << ", tiles of " << tiles << " spacings";
      }
}

TEST(Seeding, CaseRectanglesGetFullLattices)
{
  // The rectangular plates of CASES.md, read from their .geo files (cases 1
  // and 4; the boundary comes from the gmsh mesh, so its vertices carry
  // gmsh's round-off), seeded on lattices whose spacing divides both sides:
  // exactly (B/d)(H/d) particles, regular and irregular (same particles), and
  // the layer within d of each named edge (the loaded layer of a traction)
  // holds exactly one full row or column. Exact counts: no tolerance.
  struct Case
  {
    std::string         file;
    double              width, height, mesh_size;
    std::vector<double> spacings;
  };
  const std::vector<Case> cases = {
      {"inclined_crack.geo", 30 * mm, 60 * mm, 0., {0.2 * mm, 0.25 * mm, 0.5 * mm}},
      {"chen.geo", 20 * mm, 40 * mm, 0., {0.1 * mm, 0.2 * mm, 0.25 * mm, 0.5 * mm}},
      {"chen.geo", 20 * mm, 40 * mm, 0.7 * mm, {0.2 * mm}}};
  for (const Case &c : cases)
    {
      const Domain domain =
          peridsif::geometry::read_domain({mesh_dir + c.file, {}, c.mesh_size, {}});
      for (const double d : c.spacings)
        {
          const long n_x = std::lround(c.width / d), n_y = std::lround(c.height / d);
          SCOPED_TRACE(c.file + " lc " + std::to_string(c.mesh_size) + " d " + std::to_string(d));
          SeedOptions options;
          options.spacing = d;
          for (const Arrangement arrangement : {Arrangement::regular, Arrangement::irregular})
            {
              options.arrangement   = arrangement;
              const ParticleSet set = seed_particles(domain, options);
              EXPECT_EQ(set.size(), static_cast<std::size_t>(n_x * n_y));
              if (arrangement == Arrangement::irregular)
                continue;
              for (const auto &[name, count] : std::vector<std::pair<std::string, long>>{
                       {"top", n_x}, {"bottom", n_x}, {"left", n_y}, {"right", n_y}})
                {
                  long n_layer = 0;
                  for (std::size_t i = 0; i < set.size(); ++i)
                    n_layer += distance_to_edge({set.x[i], set.y[i]}, domain.edge(name)) < d;
                  EXPECT_EQ(n_layer, count) << name;
                }
            }
        }
    }
}

TEST(Seeding, BadInputThrows)
{
  const Domain domain = rectangle_domain(30 * mm, 60 * mm);
  const double nan    = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(seed_particles(domain, options(0., Arrangement::regular)), peridsif::Error);
  EXPECT_THROW(seed_particles(domain, options(-1 * mm, Arrangement::regular)), peridsif::Error);
  EXPECT_THROW(seed_particles(domain, options(nan, Arrangement::regular)), peridsif::Error);
  // d larger than the plate: no lattice centre inside.
  EXPECT_THROW(seed_particles(domain, options(1., Arrangement::regular)), peridsif::Error);
  // d so small that the lattice would exceed 2e8 points.
  EXPECT_THROW(seed_particles(domain, options(1e-9, Arrangement::regular)), peridsif::Error);
  SeedOptions bad  = options(1 * mm, Arrangement::irregular);
  bad.irregularity = 0.5;
  EXPECT_THROW(seed_particles(domain, bad), peridsif::Error);
  bad.irregularity = -0.1;
  EXPECT_THROW(seed_particles(domain, bad), peridsif::Error);
  bad.arrangement  = static_cast<Arrangement>(7);
  bad.irregularity = 0.3;
  EXPECT_THROW(seed_particles(domain, bad), peridsif::Error);

  // Invalid domains.
  Domain empty;
  EXPECT_THROW(seed_particles(empty, options(1 * mm, Arrangement::regular)), peridsif::Error);
  Domain two_vertices;
  two_vertices.rings = {{{0., 0.}, {1., 0.}}};
  EXPECT_THROW(seed_particles(two_vertices, options(0.1, Arrangement::regular)), peridsif::Error);
  Domain bow_tie;
  bow_tie.rings = {{{0., 0.}, {1., 1.}, {1., 0.}, {0., 1.}}};
  EXPECT_THROW(seed_particles(bow_tie, options(0.1, Arrangement::regular)), peridsif::Error);
  Domain hole_outside;
  hole_outside.rings = {rectangle_ring(0., 0., 1., 1.), {{2., 2.}, {2., 3.}, {3., 3.}, {3., 2.}}};
  EXPECT_THROW(seed_particles(hole_outside, options(0.1, Arrangement::regular)), peridsif::Error);
  Domain non_finite;
  non_finite.rings = {{{0., 0.}, {nan, 0.}, {1., 1.}}};
  EXPECT_THROW(seed_particles(non_finite, options(0.1, Arrangement::regular)), peridsif::Error);
}

TEST(Voronoi, BadInputThrows)
{
  Domain domain;
  domain.rings = {rectangle_ring(0., 0., 1., 1.)};
  EXPECT_THROW(voronoi_volumes(std::vector<Point2>{}, domain), peridsif::Error);
  EXPECT_THROW(voronoi_volumes(std::vector<Point2>{{0.2, 0.2}, {0.5, 0.5}, {0.2, 0.2}}, domain),
               peridsif::Error);
  EXPECT_THROW(
      voronoi_volumes(
          std::vector<Point2>{{0.2, 0.2}, {std::numeric_limits<double>::infinity(), 0.5}}, domain),
      peridsif::Error);
  try
    {
      voronoi_volumes(std::vector<Point2>{{0.2, 0.2}, {0.5, 0.5}, {0.2, 0.2}}, domain);
    }
  catch (const peridsif::Error &error)
    {
      EXPECT_NE(std::string(error.what()).find("particles 0 and 2 coincide"), std::string::npos)
          << error.what();
    }
  EXPECT_THROW(DomainLocator(domain, 0.), peridsif::Error);
}
