/**
 * @file test_geometry.cc
 * Tests of the geometry module: the exact segment test, Domain queries
 * (against brute force), and the four plates of CASES.md read from meshes/.
 */
#include <peridsif/base/exceptions.h>
#include <peridsif/geometry/domain.h>
#include <peridsif/geometry/mesh_reader.h>

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <ctime>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>

using namespace peridsif;
using namespace peridsif::geometry;

namespace
{
  const std::string mesh_dir = std::string(PERIDSIF_SOURCE_DIR) + "/meshes/";
  const double      mm = 1e-3;
  const double      pi = std::acos(-1.);

  /// Expect that @p f throws peridsif::Error whose message contains @p fragment.
  template <typename F>
  void expect_error(F &&f, const std::string &fragment)
  {
    try
      {
        f();
        ADD_FAILURE() << "no peridsif::Error thrown; expected one containing '" << fragment << "'";
      }
    catch (const Error &e)
      {
        const std::string message = e.what();
        std::cout << "[ message ] " << message << '\n';
        EXPECT_NE(message.find(fragment), std::string::npos) << "message: " << message;
        EXPECT_EQ(message.find('\n'), std::string::npos) << "not one line: " << message;
      }
  }

  /// Wall-clock seconds since @p start.
  double seconds_since(const std::chrono::steady_clock::time_point start)
  {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }

  /// Process CPU seconds (the timings reported use it: robust on a busy machine).
  double cpu_seconds()
  {
    return static_cast<double>(std::clock()) / CLOCKS_PER_SEC;
  }

  /// Reference point-in-polygon by brute force (even-odd over all segments,
  /// floating-point orientation): only used away from the boundary.
  bool brute_force_inside(const Domain &domain, const Point2 &p)
  {
    bool inside = false;
    for (const auto &ring : domain.rings)
      for (std::size_t i = 0; i < ring.size(); ++i)
        {
          const Point2 &a = ring[i], &b = ring[(i + 1) % ring.size()];
          if ((a.y > p.y) != (b.y > p.y))
            {
              const double x = a.x + (p.y - a.y) * (b.x - a.x) / (b.y - a.y);
              if (x > p.x)
                inside = !inside;
            }
        }
    return inside;
  }

  double brute_force_distance(const Domain &domain, const Point2 &p)
  {
    double best = std::numeric_limits<double>::infinity();
    for (const auto &ring : domain.rings)
      for (std::size_t i = 0; i < ring.size(); ++i)
        {
          const Point2 a = ring[i], b = ring[(i + 1) % ring.size()];
          const Point2 ab = b - a;
          const double t = std::clamp(dot(p - a, ab) / ab.norm_square(), 0., 1.);
          best = std::min(best, (p - (a + ab * t)).norm());
        }
    return best;
  }

  /// A rectangle [x0, x1] x [y0, y1] with a square hole [hx0, hx1]^2 (clockwise).
  Domain rectangle_with_hole()
  {
    Domain domain;
    domain.rings = {{{0., 0.}, {4., 0.}, {4., 2.}, {0., 2.}}, {{1., 0.5}, {1., 1.5}, {2., 1.5}, {2., 0.5}}};
    domain.edges["bottom"] = {{{0., 0.}, {4., 0.}}};
    return domain;
  }
} // namespace

// ---------------------------------------------------------------------------
// segments_intersect and orientation
// ---------------------------------------------------------------------------

// Exact predicates: each answer is a boolean decided exactly, no tolerance.
TEST(SegmentsIntersect, Crossing)
{
  EXPECT_TRUE(segments_intersect({0, 0}, {1, 1}, {0, 1}, {1, 0}));
  EXPECT_TRUE(segments_intersect({-1, 0.3}, {1, 0.3}, {0.2, -5}, {0.2, 5}));
}

TEST(SegmentsIntersect, Disjoint)
{
  // Bounding boxes apart.
  EXPECT_FALSE(segments_intersect({0, 0}, {1, 0}, {2, 1}, {3, 2}));
  // Bounding boxes overlap, segments do not (the orientation test decides).
  EXPECT_FALSE(segments_intersect({0, 0}, {1, 1}, {0.6, 0.0}, {1.0, 0.3}));
  // Parallel, offset.
  EXPECT_FALSE(segments_intersect({0, 0}, {1, 1}, {0, 0.1}, {1, 1.1}));
}

TEST(SegmentsIntersect, TouchingCountsAsCrossing)
{
  // Shared endpoint (L contact).
  EXPECT_TRUE(segments_intersect({0, 0}, {1, 0}, {1, 0}, {1, 1}));
  // Endpoint on the interior of the other (T contact), both argument orders.
  EXPECT_TRUE(segments_intersect({0.5, 0}, {0.5, 1}, {0, 0}, {1, 0}));
  EXPECT_TRUE(segments_intersect({0, 0}, {1, 0}, {0.5, 0}, {0.5, 1}));
  // A bond whose end lies exactly on an inclined crack: 0.1 and 0.3 are not
  // representable, but the point (0.25, 0.25) on the diagonal is.
  EXPECT_TRUE(segments_intersect({0.25, 0.25}, {0.25, 3}, {0, 0}, {1, 1}));
  // A zero-length segment (a point) on the other segment.
  EXPECT_TRUE(segments_intersect({0.5, 0.5}, {0.5, 0.5}, {0, 0}, {1, 1}));
  EXPECT_FALSE(segments_intersect({0.5, 0.6}, {0.5, 0.6}, {0, 0}, {1, 1}));
}

TEST(SegmentsIntersect, Collinear)
{
  // Overlapping.
  EXPECT_TRUE(segments_intersect({0, 0}, {2, 2}, {1, 1}, {3, 3}));
  // One inside the other.
  EXPECT_TRUE(segments_intersect({0, 0}, {4, 0}, {1, 0}, {2, 0}));
  // Touching end to end.
  EXPECT_TRUE(segments_intersect({0, 0}, {1, 0}, {1, 0}, {2, 0}));
  // Collinear with a gap (bounding boxes overlap in y only for the diagonal).
  EXPECT_FALSE(segments_intersect({0, 0}, {1, 0}, {1.5, 0}, {2, 0}));
  EXPECT_FALSE(segments_intersect({0, 0}, {1, 1}, {2, 2}, {3, 3}));
}

TEST(SegmentsIntersect, NearlyParallelAndNearlyTouching)
{
  // Nearly parallel but crossing: the second segment rises by 1e-15 across
  // the first; a naive determinant in double would still get this right or
  // wrong by chance, the exact predicate decides it.
  const double e = 1e-15;
  EXPECT_TRUE(segments_intersect({0, 0}, {1, 0}, {0, -e}, {1, e}));
  EXPECT_FALSE(segments_intersect({0, 0}, {1, 0}, {0, e}, {1, 2 * e}));
  // An endpoint one ulp off the other segment's line: (0.5, 0.5 + ulp) is
  // strictly above the diagonal, (0.5, 0.5 - ulp) strictly below.
  const double up = std::nextafter(0.5, 1.);
  const double down = std::nextafter(0.5, 0.);
  EXPECT_FALSE(segments_intersect({0.5, up}, {0.5, 1}, {0, 0}, {1, 1}));
  EXPECT_TRUE(segments_intersect({0.5, down}, {0.5, 1}, {0, 0}, {1, 1}));
  // Large coordinates (m-scale plate, sub-nanometre offsets).
  const double x = 0.0123456789;
  EXPECT_EQ(orientation({0, 0}, {x, x}, {x / 2, x / 2}), 0);
  EXPECT_EQ(orientation({0, 0}, {1, 0}, {0.5, 1e-300}), 1);
  EXPECT_EQ(orientation({0, 0}, {1, 0}, {0.5, -1e-300}), -1);
}

TEST(SegmentsIntersect, SymmetricAndTimed)
{
  // Random segments: the answer is symmetric in the two segments and in the
  // order of each segment's ends (exactness makes this an identity, not a
  // tolerance), and agrees with a floating-point parametric test wherever
  // that test is far from degenerate (|t - 0.5| < 0.49 etc.).
  std::mt19937                           gen(42);
  std::uniform_real_distribution<double> u(0., 1.);
  unsigned int                           n_checked = 0, n_crossing = 0;
  for (unsigned int k = 0; k < 20000; ++k)
    {
      const Point2 p{u(gen), u(gen)}, q{u(gen), u(gen)}, a{u(gen), u(gen)}, b{u(gen), u(gen)};
      const bool   result = segments_intersect(p, q, a, b);
      ASSERT_EQ(result, segments_intersect(a, b, p, q));
      ASSERT_EQ(result, segments_intersect(q, p, b, a));
      const Point2 r = q - p, s = b - a;
      const double denominator = cross(r, s);
      if (std::abs(denominator) < 1e-3)
        continue;
      const double t = cross(a - p, s) / denominator, v = cross(a - p, r) / denominator;
      const bool   clear = std::abs(t - 0.5) < 0.49 || std::abs(t - 0.5) > 0.51;
      if (!clear || !(std::abs(v - 0.5) < 0.49 || std::abs(v - 0.5) > 0.51))
        continue;
      ++n_checked;
      const bool expected = t >= 0 && t <= 1 && v >= 0 && v <= 1;
      n_crossing += expected;
      ASSERT_EQ(result, expected) << k;
    }
  EXPECT_GT(n_checked, 10000u);
  EXPECT_GT(n_crossing, 1000u);

  // Timing, reported: bonds of length 0.2 against one crack, mostly rejected
  // by the bounding box, as when cutting bonds.
  const unsigned int  n = 5000000;
  std::vector<Point2> points(n);
  for (auto &p : points)
    p = {u(gen), u(gen)};
  const Point2 a{0.3, 0.3}, b{0.7, 0.7};
  const double start = cpu_seconds();
  unsigned int n_cut = 0;
  for (unsigned int i = 0; i < n; ++i)
    n_cut += segments_intersect(points[i], points[i] + Point2{0.2, 0.05}, a, b);
  const double elapsed = cpu_seconds() - start;
  std::cout << "[ timing ] segments_intersect: " << 1e9 * elapsed / n << " ns per call (" << n_cut
            << " of " << n << " cut)\n";
  EXPECT_GT(n_cut, 0u);
}

// ---------------------------------------------------------------------------
// crack_separates: the one crack-crossing rule (exact, no tolerance: every
// answer below is a boolean decided exactly)
// ---------------------------------------------------------------------------

TEST(CrackSeparates, CrossingAndDisjoint)
{
  const Point2 a{0, 0}, b{1, 1};
  // Proper crossing, both orders of p and q and of the crack's ends.
  EXPECT_TRUE(crack_separates({0, 1}, {1, 0}, a, b));
  EXPECT_TRUE(crack_separates({1, 0}, {0, 1}, a, b));
  EXPECT_TRUE(crack_separates({0, 1}, {1, 0}, b, a));
  // Same side.
  EXPECT_FALSE(crack_separates({0, 0.5}, {0.4, 0.9}, a, b));
  // Opposite sides, but the segment passes beyond the tip (line x + y = 3.5).
  EXPECT_FALSE(crack_separates({1.5, 2}, {2, 1.5}, a, b));
  // Bounding boxes apart.
  EXPECT_FALSE(crack_separates({3, 4}, {4, 3}, a, b));
  // Degenerate crack: separates nothing.
  EXPECT_FALSE(crack_separates({0, 1}, {1, 0}, {0.5, 0.5}, {0.5, 0.5}));
}

TEST(CrackSeparates, TipOnTheSegmentCountsAsMeeting)
{
  const Point2 a{0, 0}, b{1, 0};
  // The tip b on the interior of [p, q], p and q on opposite sides.
  EXPECT_TRUE(crack_separates({1, -1}, {1, 1}, a, b));
  EXPECT_TRUE(crack_separates({2, -1}, {0, 1}, a, b));
  EXPECT_TRUE(crack_separates({-1, 1}, {1, -1}, a, b)); // through the tip a
  // Just beyond the tip: not separated (1 + 2^-40 is exact).
  EXPECT_FALSE(crack_separates({1 + 0x1p-40, -1}, {1 + 0x1p-40, 1}, a, b));
}

TEST(CrackSeparates, PointOnTheCrackLineLiesOnTheLeft)
{
  // Crack along +x: its left side is y > 0.
  const Point2 a{0, 0}, b{1, 0}, on{0.5, 0};
  EXPECT_EQ(orientation(a, b, {0.5, 0.1}), 1);
  for (const bool swap : {false, true})
    {
      auto separates = [&](const Point2 &p, const Point2 &q) {
        return swap ? crack_separates(q, p, a, b) : crack_separates(p, q, a, b);
      };
      EXPECT_FALSE(separates(on, {0.5, 0.1}));  // to the left side: kept
      EXPECT_TRUE(separates(on, {0.5, -0.1}));  // to the right side: cut
      EXPECT_TRUE(separates(on, {0.9, -1e-300})); // right by the least amount
      EXPECT_FALSE(separates(on, {0.9, 1e-300}));
      // On the line beyond the tip: the segment to the right side misses the crack.
      EXPECT_FALSE(separates({1.5, 0}, {1.5, -0.1}));
      // On the line at the tip: the closed crack meets the segment at p.
      EXPECT_TRUE(separates({1, 0}, {1, -0.1}));
      EXPECT_FALSE(separates({1, 0}, {1, 0.1}));
    }
  // Reversing the crack's direction moves the line's points to the other side.
  EXPECT_TRUE(crack_separates(on, {0.5, 0.1}, b, a));
  EXPECT_FALSE(crack_separates(on, {0.5, -0.1}, b, a));
}

TEST(CrackSeparates, CollinearSegmentAlongTheCrackIsNotSeparated)
{
  const Point2 a{0, 0}, b{1, 0};
  EXPECT_FALSE(crack_separates({0.2, 0}, {0.8, 0}, a, b)); // inside the crack
  EXPECT_FALSE(crack_separates({-1, 0}, {2, 0}, a, b));    // over all of it
  EXPECT_FALSE(crack_separates({0.5, 0}, {0.5, 0}, a, b)); // a point on it
  // Case 1's crack at 45 degrees, a lattice row on its line: the lattice
  // points with x == y have orientation exactly 0.
  const Point2 c{-5e-3, -5e-3}, e{5e-3, 5e-3};
  const double d = 2e-4, x = -15e-3 + (70 + 0.5) * d;
  ASSERT_EQ(orientation(c, e, {x, x}), 0);
  EXPECT_FALSE(crack_separates({x, x}, {x + d, x + d}, c, e));
  EXPECT_FALSE(crack_separates({x, x}, {x, x + d}, c, e)); // to the upper-left side
  EXPECT_TRUE(crack_separates({x, x}, {x + d, x}, c, e));  // to the lower-right side
}

TEST(CrackSeparates, AgreesWithSegmentsIntersectOffTheLineAndIsSymmetric)
{
  // Where no end lies on the other segment's line, separation is the plain
  // intersection of the closed segments; always symmetric in p and q.
  // Integer coordinates on a small grid make ties frequent: the points on
  // the crack line are checked against the tie-break: p on the line is
  // separated from q iff q is strictly right of the crack and the crack
  // meets [p, q].
  std::mt19937                       gen(7);
  std::uniform_int_distribution<int> u(0, 6);
  unsigned int                       n_ties = 0, n_generic = 0;
  for (unsigned int k = 0; k < 20000; ++k)
    {
      const Point2 p{double(u(gen)), double(u(gen))}, q{double(u(gen)), double(u(gen))};
      const Point2 a{double(u(gen)), double(u(gen))}, b{double(u(gen)), double(u(gen))};
      const bool   result = crack_separates(p, q, a, b);
      ASSERT_EQ(result, crack_separates(q, p, a, b));
      const int op = orientation(a, b, p), oq = orientation(a, b, q);
      if (op != 0 && oq != 0 && orientation(p, q, a) != 0 && orientation(p, q, b) != 0)
        {
          ++n_generic;
          ASSERT_EQ(result, segments_intersect(p, q, a, b)) << k;
        }
      else if (!(a == b) && (op == 0) != (oq == 0))
        {
          ++n_ties;
          const int other = op == 0 ? oq : op;
          ASSERT_EQ(result, other < 0 && segments_intersect(p, q, a, b)) << k;
        }
    }
  EXPECT_GT(n_generic, 5000u);
  EXPECT_GT(n_ties, 1000u);
}

// ---------------------------------------------------------------------------
// Domain on hand-made polygons
// ---------------------------------------------------------------------------

TEST(Domain, HandMadeRectangleWithHole)
{
  const Domain domain = rectangle_with_hole();
  // Area, exact in binary: 8 - 1.
  EXPECT_EQ(domain.area(), 7.);
  const auto [lo, hi] = domain.bounding_box();
  EXPECT_EQ(lo.x, 0.);
  EXPECT_EQ(lo.y, 0.);
  EXPECT_EQ(hi.x, 4.);
  EXPECT_EQ(hi.y, 2.);
  // contains: exact, boundary inside.
  EXPECT_TRUE(domain.contains({3, 1}));
  EXPECT_FALSE(domain.contains({1.5, 1}));  // in the hole
  EXPECT_TRUE(domain.contains({1, 1}));     // on the hole's edge
  EXPECT_TRUE(domain.contains({1, 0.5}));   // at a hole corner
  EXPECT_TRUE(domain.contains({0, 0}));     // outer corner
  EXPECT_TRUE(domain.contains({2, 0}));     // on the bottom edge
  EXPECT_TRUE(domain.contains({4, 1}));     // on the right edge
  EXPECT_FALSE(domain.contains({4 + 1e-15, 1}));
  EXPECT_FALSE(domain.contains({-1, 1}));
  EXPECT_FALSE(domain.contains({2, 2.5}));
  EXPECT_TRUE(domain.contains({4 + 1e-9, 1}, 2e-9));
  EXPECT_FALSE(domain.contains({4 + 1e-9, 1}, 0.5e-9));
  // Distances, exact in binary here.
  EXPECT_EQ(domain.distance_to_boundary({3, 1}), 1.);
  EXPECT_EQ(domain.distance_to_boundary({1.5, 1}), 0.5);
  EXPECT_EQ(domain.distance_to_boundary({5, 1}), 1.);
  EXPECT_EQ(domain.distance_to_boundary({0.25, 1}), 0.25);
  // Named edges.
  EXPECT_EQ(domain.edge_length("bottom"), 4.);
  expect_error([&] { domain.edge("top"); }, "no boundary edge named 'top' (edges present: bottom)");
  // Copies are independent (the index is not shared across different rings).
  Domain copy = domain;
  copy.rings.pop_back();
  EXPECT_TRUE(copy.contains({1.5, 1}));
  EXPECT_FALSE(domain.contains({1.5, 1}));
  // Resizing rings is detected; in-place moves need rebuild_index().
  copy.rings[0] = {{0, 0}, {1, 0}, {1, 1}, {0.5, 1}, {0, 1}};
  EXPECT_FALSE(copy.contains({3, 1}));
  // Same-size reassignment (storage reused) is detected through the first
  // and middle vertices.
  copy.rings[0] = {{0, 0}, {2, 0}, {2, 2}, {0.5, 2}, {0, 2}};
  EXPECT_TRUE(copy.contains({1.5, 1}));
  // Moving other vertices in place needs rebuild_index().
  copy.rings[0][1].x = 5;
  EXPECT_FALSE(copy.contains({3, 0.5})); // stale, as documented
  copy.rebuild_index();
  EXPECT_TRUE(copy.contains({3, 0.5}));
}

TEST(Domain, AgainstBruteForceOnAStarPolygon)
{
  // A star with 300 vertices and a hole: contains() against a brute-force
  // even-odd test at random points further than 1e-9 from the boundary
  // (where the floating-point reference is reliable), distance_to_boundary()
  // against brute force to 1e-15 relative (both evaluate the same formula on
  // the same nearest segment; the grid only selects candidates).
  Domain             domain;
  const unsigned int n = 300;
  std::vector<Point2> outer, hole;
  for (unsigned int i = 0; i < n; ++i)
    {
      const double phi = 2 * pi * i / n;
      const double radius = 1. + 0.3 * std::sin(7 * phi);
      outer.push_back({radius * std::cos(phi), radius * std::sin(phi)});
    }
  for (unsigned int i = 0; i < 40; ++i)
    {
      const double phi = -2 * pi * i / 40;
      hole.push_back({0.2 + 0.15 * std::cos(phi), 0.1 + 0.15 * std::sin(phi)});
    }
  domain.rings = {outer, hole};
  std::mt19937                           gen(7);
  std::uniform_real_distribution<double> u(-1.4, 1.4);
  std::vector<Point2>                    points(1000000);
  for (auto &p : points)
    p = {u(gen), u(gen)};
  for (unsigned int k = 0; k < 20000; ++k)
    {
      const Point2 &p = points[k];
      const double  d = brute_force_distance(domain, p);
      ASSERT_NEAR(domain.distance_to_boundary(p), d, 1e-15 * std::max(d, 1.)) << p.x << ' ' << p.y;
      if (d > 1e-9)
        {
          ASSERT_EQ(domain.contains(p), brute_force_inside(domain, p)) << p.x << ' ' << p.y;
        }
    }
  // Every vertex is on the boundary, so inside.
  for (const auto &ring : domain.rings)
    for (const Point2 &v : ring)
      ASSERT_TRUE(domain.contains(v));

  // Timing of 1e6 queries, reported.
  double       start = cpu_seconds();
  unsigned int n_inside = 0;
  for (const Point2 &p : points)
    n_inside += domain.contains(p);
  const double t_contains = cpu_seconds() - start;
  start = cpu_seconds();
  double sum = 0;
  for (const Point2 &p : points)
    sum += domain.distance_to_boundary(p);
  const double t_distance = cpu_seconds() - start;
  std::cout << "[ timing ] 1e6 queries on a 340-vertex domain (CPU): contains " << t_contains
            << " s, distance_to_boundary " << t_distance << " s\n";
  EXPECT_GT(n_inside, 0u);
  EXPECT_GT(sum, 0.);
}

TEST(Domain, IndexBuildTime)
{
  // Reported, and a check on a fine boundary: a circle of 8000 chords has
  // distance_to_boundary(centre) = r cos(pi/n) (the apothem, round-off only,
  // 1e-15 relative) and contains() the centre but not a point just outside.
  const unsigned int  n = 8000;
  std::vector<Point2> ring;
  for (unsigned int i = 0; i < n; ++i)
    ring.push_back({std::cos(2 * pi * i / n), std::sin(2 * pi * i / n)});
  Domain domain;
  domain.rings = {ring};
  const double start = cpu_seconds();
  domain.rebuild_index();
  std::cout << "[ timing ] index of an 8000-segment ring built in " << cpu_seconds() - start << " s (CPU)\n";
  EXPECT_NEAR(domain.distance_to_boundary({0, 0}), std::cos(pi / n), 1e-15);
  EXPECT_TRUE(domain.contains({0, 0}));
  EXPECT_FALSE(domain.contains({1.0000001, 0}));
  EXPECT_TRUE(domain.contains(ring[17]));
}

TEST(Domain, CracksAndTips)
{
  Domain domain = rectangle_with_hole();
  Crack  crack;
  crack.vertices = {{2.5, 1}, {3, 1}, {3.5, 1.5}};
  crack.tips = {{2.5, 1}, {3.5, 1.5}};
  domain.cracks = {crack, crack};
  EXPECT_EQ(crack.segments().size(), 2u);
  EXPECT_EQ(domain.crack_segments().size(), 4u);
  EXPECT_EQ(domain.tips().size(), 4u);
  EXPECT_EQ(domain.tips()[1].x, 3.5);
}

// ---------------------------------------------------------------------------
// The four plates
// ---------------------------------------------------------------------------

namespace
{
  Domain timed_read(const MeshOptions &options, const std::string &label)
  {
    const auto   start = std::chrono::steady_clock::now();
    const double cpu_start = cpu_seconds();
    Domain       domain = read_domain(options);
    const double elapsed = seconds_since(start), cpu = cpu_seconds() - cpu_start;
    std::size_t  n_boundary = 0;
    for (const auto &ring : domain.rings)
      n_boundary += ring.size();
    std::cout << "[ timing ] mesh + read " << label << ": " << elapsed << " s wall, " << cpu << " s CPU ("
              << n_boundary << " boundary vertices)\n";
    return domain;
  }

  void expect_point_near(const Point2 &p, const Point2 &expected, const double tolerance)
  {
    EXPECT_NEAR(p.x, expected.x, tolerance);
    EXPECT_NEAR(p.y, expected.y, tolerance);
  }
} // namespace

TEST(Plates, InclinedCrack)
{
  dealii::Triangulation<2>                          triangulation;
  std::map<std::string, dealii::types::boundary_id> boundary_ids;
  const auto   start = std::chrono::steady_clock::now();
  const double cpu_start = cpu_seconds();
  const Domain domain = read_domain({mesh_dir + "inclined_crack.geo", {}, 0, {}}, triangulation, boundary_ids);
  std::cout << "[ timing ] mesh + read inclined_crack.geo: " << seconds_since(start) << " s wall, "
            << cpu_seconds() - cpu_start << " s CPU (" << triangulation.n_active_cells() << " cells)\n";
  const double B = 30 * mm, H = 60 * mm;
  // Rectangle: every boundary vertex lies exactly on a straight edge, so the
  // area is exact up to the round-off of the shoelace sum (1e-12 relative).
  EXPECT_NEAR(domain.area(), B * H, 1e-12 * B * H);
  ASSERT_EQ(domain.rings.size(), 1u);
  EXPECT_GT(signed_area(domain.rings[0]), 0.);
  const auto [lo, hi] = domain.bounding_box();
  // Corner coordinates come from B/2, H/2 through the MSH file (16 digits).
  expect_point_near(lo, {-B / 2, -H / 2}, 1e-15);
  expect_point_near(hi, {B / 2, H / 2}, 1e-15);
  // Edge lengths: straight edges, sums of collinear pieces (1e-12 relative).
  EXPECT_NEAR(domain.edge_length("top"), B, 1e-12 * B);
  EXPECT_NEAR(domain.edge_length("bottom"), B, 1e-12 * B);
  EXPECT_NEAR(domain.edge_length("left"), H, 1e-12 * H);
  EXPECT_NEAR(domain.edge_length("right"), H, 1e-12 * H);
  EXPECT_EQ(domain.edges.size(), 4u);
  for (const Segment2 &s : domain.edge("top"))
    EXPECT_NEAR(s.a.y, H / 2, 1e-15); // round-off of the 16-digit MSH output
  // Boundary ids of the triangulation match the named edges.
  EXPECT_EQ(boundary_ids.size(), 4u);
  EXPECT_EQ(boundary_ids.count("crack"), 0u);
  double top_length = 0;
  for (const auto &cell : triangulation.active_cell_iterators())
    for (const unsigned int f : cell->face_indices())
      if (cell->face(f)->at_boundary() && cell->face(f)->boundary_id() == boundary_ids.at("top"))
        top_length += cell->face(f)->measure();
  EXPECT_NEAR(top_length, B, 1e-12 * B);
  for (const auto &cell : triangulation.active_cell_iterators())
    EXPECT_EQ(cell->n_vertices(), 4u); // all quadrilaterals

  // The crack: one segment, both ends tips at (+-5, +-5) mm. The tips are
  // gmsh points computed from a = 5 sqrt(2) mm and alpha = 45 degrees: round-off only (1e-9 is generous).
  ASSERT_EQ(domain.cracks.size(), 1u);
  const Crack &crack = domain.cracks[0];
  EXPECT_EQ(crack.name, "crack");
  ASSERT_EQ(crack.vertices.size(), 2u);
  ASSERT_EQ(crack.tips.size(), 2u);
  expect_point_near(crack.tips[0], {-5 * mm, -5 * mm}, 1e-9 * mm);
  expect_point_near(crack.tips[1], {5 * mm, 5 * mm}, 1e-9 * mm);
  expect_point_near(crack.tip_directions[0], {-std::sqrt(0.5), -std::sqrt(0.5)}, 1e-12);
  expect_point_near(crack.tip_directions[1], {std::sqrt(0.5), std::sqrt(0.5)}, 1e-12);
  EXPECT_EQ(domain.tips().size(), 2u);

  // Point queries: inside, outside, on the edge; distances of a rectangle.
  EXPECT_TRUE(domain.contains({0, 0}));
  EXPECT_TRUE(domain.contains({14 * mm, -29 * mm}));
  EXPECT_FALSE(domain.contains({16 * mm, 0}));
  EXPECT_FALSE(domain.contains({0, -31 * mm}));
  EXPECT_TRUE(domain.contains({B / 2, 0}));
  // Distance to straight edges: the nearest-segment formula, round-off only.
  EXPECT_NEAR(domain.distance_to_boundary({0, 0}), B / 2, 1e-15);
  EXPECT_NEAR(domain.distance_to_boundary({10 * mm, 25 * mm}), 5 * mm, 1e-15);
  EXPECT_NEAR(domain.distance_to_boundary({20 * mm, 0}), 5 * mm, 1e-15);
}

TEST(Plates, HoleCracks)
{
  const double B = 30 * mm, H = 60 * mm, r = 2.5 * mm, a = 7.5 * mm;
  for (const double alpha : {30., 0., 60.})
    {
      SCOPED_TRACE("alpha = " + std::to_string(alpha));
      const Domain domain = timed_read({mesh_dir + "hole_cracks.geo", {{"alpha", alpha}}, 0, {}},
                                       "hole_cracks.geo alpha = " + std::to_string(int(alpha)));
      ASSERT_EQ(domain.rings.size(), 2u);
      EXPECT_GT(signed_area(domain.rings[0]), 0.);
      EXPECT_LT(signed_area(domain.rings[1]), 0.);
      // The hole is a polygon of n equal chords with its vertices on the circle
      // (four equal quarter arcs, uniform size, midpoints of the subdivision
      // projected on the circle): its area is (n/2) r^2 sin(2 pi/n), exactly
      // up to the round-off of the vertex coordinates (1e-12 relative).
      const std::size_t n = domain.edge("hole").size();
      EXPECT_EQ(n % 4, 0u);
      EXPECT_GE(n, 32u);
      const double polygon_hole = 0.5 * n * r * r * std::sin(2 * pi / n);
      EXPECT_NEAR(domain.area(), B * H - polygon_hole, 1e-12 * B * H);
      // Against the analytic area B H - pi r^2: off by exactly the
      // polygonal-approximation error pi r^2 - polygon_hole, which is below
      // pi r^2 (2 pi/n)^2 / 6 (from sin x >= x - x^3/6).
      const double approximation_error = pi * r * r - polygon_hole;
      EXPECT_GT(approximation_error, 0.);
      EXPECT_LT(approximation_error, pi * r * r * std::pow(2 * pi / n, 2) / 6);
      EXPECT_NEAR(domain.area(), B * H - pi * r * r, approximation_error * (1 + 1e-6));
      for (const Segment2 &s : domain.edge("hole"))
        EXPECT_NEAR(s.a.norm(), r, 1e-15); // vertices on the circle (16-digit output)
      EXPECT_NEAR(domain.edge_length("top"), B, 1e-12 * B);
      EXPECT_NEAR(domain.edge_length("left"), H, 1e-12 * H);
      EXPECT_EQ(domain.edges.size(), 5u);

      // Two cracks, in name order, one tip each at +-a (cos alpha, sin alpha);
      // tips are gmsh points: round-off only (1e-15 m).
      ASSERT_EQ(domain.cracks.size(), 2u);
      EXPECT_EQ(domain.cracks[0].name, "crack_1");
      EXPECT_EQ(domain.cracks[1].name, "crack_2");
      const double c = std::cos(alpha * pi / 180), s = std::sin(alpha * pi / 180);
      for (unsigned int k = 0; k < 2; ++k)
        {
          const Crack &crack = domain.cracks[k];
          const double sign = k == 0 ? 1. : -1.;
          ASSERT_EQ(crack.vertices.size(), 2u);
          expect_point_near(crack.vertices[0], {sign * r * c, sign * r * s}, 1e-15);
          ASSERT_EQ(crack.tips.size(), 1u);
          expect_point_near(crack.tips[0], {sign * a * c, sign * a * s}, 1e-15);
          expect_point_near(crack.tip_directions[0], {sign * c, sign * s}, 1e-12);
        }
      EXPECT_GT(domain.tips()[0].x, 0.);

      // Point queries: plate, hole, outside; distance to the polygonal hole.
      EXPECT_TRUE(domain.contains({0, 5 * mm}));
      EXPECT_FALSE(domain.contains({0, 0}));
      EXPECT_FALSE(domain.contains({1 * mm, 1 * mm}));
      EXPECT_FALSE(domain.contains({0, 40 * mm}));
      // From the hole centre, the nearest boundary point is a chord midpoint
      // at r cos(pi/n) (the regular polygon's apothem). gmsh's 1D mesher
      // spaces the arc vertices equally only up to its numerical integration
      // of the arc length (measured: apothems off by 4e-11 relative), hence
      // 1e-9 relative.
      EXPECT_NEAR(domain.distance_to_boundary({0, 0}), r * std::cos(pi / n), 1e-9 * r);

      // The bond-cutting segments: the two cracks, and each crack mouth (on the
      // hole) carried on into the hole by the reach, along the crack.
      const double reach    = 0.9 * mm;
      const auto   cutting  = domain.bond_cutting_segments(reach);
      ASSERT_EQ(cutting.size(), 4u);
      for (unsigned int k = 0; k < 2; ++k)
        {
          const Segment2 &e    = cutting[2 + k];
          const double    sign = k == 0 ? 1. : -1.;
          expect_point_near(e.b, domain.cracks[k].vertices[0], 0.);
          expect_point_near(e.a, {sign * (r - reach) * c, sign * (r - reach) * s}, 1e-15);
          EXPECT_FALSE(domain.contains({0.5 * (e.a.x + e.b.x), 0.5 * (e.a.y + e.b.y)}));
        }
      // A bond through the hole next to the mouth, from face to face: it meets
      // no crack segment, but it meets the extension.
      const Point2 p{(r - 0.03 * mm) * c - 0.5 * mm * s, (r - 0.03 * mm) * s + 0.5 * mm * c};
      const Point2 q{(r - 0.03 * mm) * c + 0.5 * mm * s, (r - 0.03 * mm) * s - 0.5 * mm * c};
      EXPECT_TRUE(domain.contains(p) && domain.contains(q));
      EXPECT_FALSE(crack_separates(p, q, domain.crack_segments()[0].a,
                                   domain.crack_segments()[0].b));
      EXPECT_TRUE(crack_separates(p, q, cutting[2].a, cutting[2].b));
      // A reach longer than the hole is wide is halved until the extension stays
      // in the hole (2 r = 5 mm; 8 mm -> 4 mm).
      const auto long_reach = domain.bond_cutting_segments(8 * mm);
      ASSERT_EQ(long_reach.size(), 4u);
      const Segment2 &e = long_reach[2];
      EXPECT_NEAR(std::hypot(e.a.x - e.b.x, e.a.y - e.b.y), 4 * mm, 1e-15);
    }
}

TEST(Plates, LPlate)
{
  const Domain domain = timed_read({mesh_dir + "l_plate.geo", {}, 0, {}}, "l_plate.geo");
  const double B = 50 * mm, H = 20 * mm, R = 10 * mm, c = H + R;
  ASSERT_EQ(domain.rings.size(), 1u);
  // The arc is m equal chords with vertices on the circle (two equal 45-degree
  // arcs, uniform size): the polygonal corner adds R^2 - (m/2) R^2 sin(pi/(2m))
  // instead of the analytic R^2 - pi R^2/4; the area equals the polygon value
  // to round-off (1e-12 relative) and the analytic value within the
  // chord error pi R^2/4 - (m/2) R^2 sin(pi/(2m)).
  unsigned int m = 0;
  for (const Segment2 &s : domain.edge("free"))
    if (std::abs((s.a - Point2{c, c}).norm() - R) < 1e-12 && std::abs((s.b - Point2{c, c}).norm() - R) < 1e-12)
      ++m;
  EXPECT_GE(m, 16u);
  EXPECT_EQ(m % 2, 0u);
  const double polygon_fan = 0.5 * m * R * R * std::sin(pi / (2 * m));
  const double l_area = B * H + H * (B - H);
  EXPECT_NEAR(domain.area(), l_area + R * R - polygon_fan, 1e-12 * l_area);
  const double chord_error = pi * R * R / 4 - polygon_fan;
  EXPECT_GT(chord_error, 0.);
  EXPECT_NEAR(domain.area(), l_area + R * R - pi * R * R / 4, chord_error * (1 + 1e-6));
  const auto [lo, hi] = domain.bounding_box();
  expect_point_near(lo, {0, 0}, 1e-15);
  expect_point_near(hi, {B, B}, 1e-15);
  // Edges: clamp (y = B, length H), load (x = B, length H), free (the rest:
  // 50 + 20 + 20 + 50 mm of straight edges plus m chords of 2 R sin(pi/(4m))).
  EXPECT_EQ(domain.edges.size(), 3u);
  EXPECT_NEAR(domain.edge_length("clamp"), H, 1e-12 * H);
  EXPECT_NEAR(domain.edge_length("load"), H, 1e-12 * H);
  EXPECT_NEAR(domain.edge_length("free"), 2 * B + 2 * (B - c) + m * 2 * R * std::sin(pi / (4 * m)), 1e-12 * B);
  for (const Segment2 &s : domain.edge("clamp"))
    EXPECT_NEAR(s.a.y, B, 1e-15);
  for (const Segment2 &s : domain.edge("load"))
    EXPECT_NEAR(s.a.x, B, 1e-15);
  // Crack from the arc midpoint, one tip at (15.858, 15.858) mm: both are gmsh
  // points, so round-off only (1e-15 m); CASES.md gives 3 decimals in mm.
  ASSERT_EQ(domain.cracks.size(), 1u);
  const Crack &crack = domain.cracks[0];
  const double root = c - R / std::sqrt(2.), tip = root - 10 * mm / std::sqrt(2.);
  expect_point_near(crack.vertices.front(), {root, root}, 1e-15);
  ASSERT_EQ(crack.tips.size(), 1u);
  expect_point_near(crack.tips[0], {tip, tip}, 1e-15);
  expect_point_near(crack.tips[0], {15.858 * mm, 15.858 * mm}, 0.0005 * mm);
  expect_point_near(crack.tip_directions[0], {-std::sqrt(0.5), -std::sqrt(0.5)}, 1e-12);
  // Point queries.
  EXPECT_TRUE(domain.contains({10 * mm, 10 * mm}));
  EXPECT_TRUE(domain.contains({40 * mm, 10 * mm}));
  EXPECT_TRUE(domain.contains({10 * mm, 40 * mm}));
  EXPECT_FALSE(domain.contains({40 * mm, 40 * mm}));
  EXPECT_FALSE(domain.contains({25 * mm, 25 * mm})); // beyond the arc
  EXPECT_TRUE(domain.contains({21 * mm, 21 * mm}));  // in the rounded corner
  EXPECT_NEAR(domain.distance_to_boundary({10 * mm, 40 * mm}), 10 * mm, 1e-15);
}

TEST(Plates, Chen)
{
  const Domain domain = timed_read({mesh_dir + "chen.geo", {}, 0, {}}, "chen.geo");
  const double B = 20 * mm, H = 40 * mm, a = 2.4 * mm;
  EXPECT_NEAR(domain.area(), B * H, 1e-12 * B * H); // straight edges, round-off only
  EXPECT_NEAR(domain.edge_length("top"), B, 1e-12 * B);
  EXPECT_NEAR(domain.edge_length("right"), H, 1e-12 * H);
  ASSERT_EQ(domain.cracks.size(), 1u);
  ASSERT_EQ(domain.tips().size(), 2u);
  expect_point_near(domain.tips()[0], {-a, 0}, 1e-15); // gmsh points, round-off only
  expect_point_near(domain.tips()[1], {a, 0}, 1e-15);

  // The same plate meshed by the gmsh binary (MSH 4.1) and read as a .msh:
  // the same boundary up to the 16-digit output and the same crack.
  const std::string msh = (std::filesystem::temp_directory_path() / "peridsif_test_chen.msh").string();
  const std::string command = "gmsh -2 " + mesh_dir + "chen.geo -o " + msh + " > /dev/null 2>&1";
  ASSERT_EQ(std::system(command.c_str()), 0) << command;
  const Domain from_msh = timed_read({msh, {}, 0, {}}, "chen.msh (written by the gmsh binary)");
  std::filesystem::remove(msh);
  EXPECT_NEAR(from_msh.area(), domain.area(), 1e-12 * B * H);
  ASSERT_EQ(from_msh.rings.size(), 1u);
  EXPECT_EQ(from_msh.rings[0].size(), domain.rings[0].size());
  EXPECT_NEAR(from_msh.edge_length("top"), B, 1e-12 * B);
  ASSERT_EQ(from_msh.tips().size(), 2u);
  expect_point_near(from_msh.tips()[0], domain.tips()[0], 1e-15);
  expect_point_near(from_msh.tips()[1], domain.tips()[1], 1e-15);
}

TEST(Plates, OverridesAndMeshSize)
{
  // alpha = 60 moves the tips of hole_cracks.geo (defaults 0); the next read
  // without overrides is back to alpha = 0 (no state leaks between reads).
  const double a = 7.5 * mm;
  const Domain d60 = read_domain({mesh_dir + "hole_cracks.geo", {{"alpha", 60}}, 1e-3, {}});
  expect_point_near(d60.tips()[0], {a * 0.5, a * std::sqrt(0.75)}, 1e-15);
  const Domain d0 = read_domain({mesh_dir + "hole_cracks.geo", {}, 1e-3, {}});
  expect_point_near(d0.tips()[0], {a, 0}, 1e-15);
  // Several constants at once: a longer crack and a narrower plate.
  const Domain wide =
    read_domain({mesh_dir + "chen.geo", {{"a", 0.005}, {"B", 0.03}}, 0, {}});
  expect_point_near(wide.tips()[1], {0.005, 0}, 1e-15);
  EXPECT_NEAR(wide.edge_length("top"), 0.03, 1e-12 * 0.03);
  // mesh_size overrides lc: twice the size, about half the boundary vertices
  // (each edge gets ceil(L / lc) pieces, doubled by the subdivision).
  const Domain coarse = read_domain({mesh_dir + "chen.geo", {}, 2e-3, {}});
  const Domain fine = read_domain({mesh_dir + "chen.geo", {}, 1e-3, {}});
  EXPECT_EQ(coarse.edge("top").size(), 2u * 10u);
  EXPECT_EQ(fine.edge("top").size(), 2u * 20u);
  // crack_groups selects and orders the cracks.
  const Domain only_2 = read_domain({mesh_dir + "hole_cracks.geo", {}, 1e-3, {"crack_2"}});
  ASSERT_EQ(only_2.cracks.size(), 1u);
  EXPECT_EQ(only_2.cracks[0].name, "crack_2");
  const Domain reversed = read_domain({mesh_dir + "hole_cracks.geo", {}, 1e-3, {"crack_2", "crack_1"}});
  ASSERT_EQ(reversed.cracks.size(), 2u);
  EXPECT_EQ(reversed.cracks[0].name, "crack_2");
  EXPECT_LT(reversed.tips()[0].x, 0.);
}

TEST(Plates, EmbeddedCrackSwitch)
{
  // embed_crack = 1 makes the mesh conform to the crack; the domain (read
  // without the crack lines) is the same plate with the same tips.
  for (const std::string file : {"inclined_crack.geo", "hole_cracks.geo", "l_plate.geo", "chen.geo"})
    {
      SCOPED_TRACE(file);
      // 1 mm mesh: the comparison does not depend on the size.
      const Domain plain = read_domain({mesh_dir + file, {}, 1e-3, {}});
      const Domain embedded = read_domain({mesh_dir + file, {{"embed_crack", 1}}, 1e-3, {}});
      EXPECT_NEAR(embedded.area(), plain.area(), 1e-12 * plain.area()); // same boundary polygon
      ASSERT_EQ(embedded.tips().size(), plain.tips().size());
      for (std::size_t k = 0; k < plain.tips().size(); ++k)
        expect_point_near(embedded.tips()[k], plain.tips()[k], 1e-15);
      // Embedded, the crack ends are vertices of the triangulation (gmsh
      // points written with 16 digits: 1e-15 m).
      dealii::Triangulation<2>                          triangulation;
      std::map<std::string, dealii::types::boundary_id> boundary_ids;
      const Domain with_mesh =
        read_domain({mesh_dir + file, {{"embed_crack", 1}}, 1e-3, {}}, triangulation, boundary_ids);
      for (const Crack &crack : with_mesh.cracks)
        for (const Point2 &end : {crack.vertices.front(), crack.vertices.back()})
          {
            double      nearest = std::numeric_limits<double>::infinity();
            const auto &used = triangulation.get_used_vertices();
            for (std::size_t v = 0; v < used.size(); ++v)
              if (used[v])
                {
                  const auto &x = triangulation.get_vertices()[v];
                  nearest = std::min(nearest, std::hypot(x[0] - end.x, x[1] - end.y));
                }
            EXPECT_LT(nearest, 1e-15);
          }
    }
}

TEST(Plates, BadInput)
{
  const std::string tmp = std::filesystem::temp_directory_path().string();
  expect_error([&] { read_domain({mesh_dir + "no_such_plate.geo", {}, 0, {}}); }, "does not exist");
  expect_error([&] { read_domain({mesh_dir, {}, 0, {}}); }, "is not a regular file");
  {
    const std::string txt = tmp + "/peridsif_test_plate.txt";
    std::ofstream(txt) << "hello\n";
    expect_error([&] { read_domain({txt, {}, 0, {}}); }, "expected .geo");
    std::filesystem::remove(txt);
  }
  expect_error([&] { read_domain({mesh_dir + "chen.geo", {{"alpah", 30}}, 0, {}}); },
               "constant 'alpah' is not declared with DefineConstant");
  expect_error([&] { read_domain({mesh_dir + "chen.geo", {}, -1, {}}); }, "mesh size must be >= 0");
  expect_error([&] { read_domain({mesh_dir + "chen.geo", {}, 0, {"crack_9"}}); },
               "crack group 'crack_9' is not a physical curve");
  // A crack longer than the plate: its tips lie outside.
  expect_error([&] { read_domain({mesh_dir + "chen.geo", {{"a", 0.02}}, 0, {}}); }, "outside the domain");
  // A gmsh error (syntax error) and a geometry error.
  {
    const std::string geo = tmp + "/peridsif_test_bad.geo";
    std::ofstream(geo) << "Point(1) = {0, 0, 0};\nLine(1) = {1, 2};\n";
    expect_error([&] { read_domain({geo, {}, 0, {}}); }, "gmsh failed to open");
    // A syntax error in the middle of a line (gmsh would keep the rest of the
    // line for the next parse if it aborted there: the read after this block
    // checks that it does not).
    std::ofstream(geo) << "Point(1) = {0, 0, 0} oops and more\nPoint(2) = {1, 0, 0};\n";
    expect_error([&] { read_domain({geo, {}, 0, {}}); }, "syntax error (oops)");
    // No "plate" group, then a "plate" without 2D elements.
    std::ofstream(geo) << "Point(1) = {0,0,0,0.1}; Point(2) = {1,0,0,0.1}; Point(3) = {0,1,0,0.1};\n"
                          "Line(1) = {1,2}; Line(2) = {2,3}; Line(3) = {3,1};\n"
                          "Curve Loop(1) = {1,2,3}; Plane Surface(1) = {1};\n"
                          "Physical Surface(\"body\") = {1};\n";
    expect_error([&] { read_domain({geo, {}, 0, {}}); }, "no physical surface named \"plate\" (physical surfaces: body)");
    // A "plate" with no 2D elements: the 1D mesh of a plate, written by the
    // gmsh binary (MSH 4.1 keeps the empty surface entity and its group).
    std::ofstream(geo) << "Point(1) = {0,0,0,0.1}; Point(2) = {1,0,0,0.1}; Point(3) = {0,1,0,0.1};\n"
                          "Line(1) = {1,2}; Line(2) = {2,3}; Line(3) = {3,1};\n"
                          "Curve Loop(1) = {1,2,3}; Plane Surface(1) = {1};\n"
                          "Physical Surface(\"plate\") = {1};\n";
    const std::string msh = tmp + "/peridsif_test_1d.msh";
    const std::string command = "gmsh -1 " + geo + " -o " + msh + " > /dev/null 2>&1";
    ASSERT_EQ(std::system(command.c_str()), 0) << command;
    expect_error([&] { read_domain({msh, {}, 0, {}}); }, "the physical surface \"plate\" of '" + msh + "' has no 2D elements");
    std::filesystem::remove(msh);
    std::filesystem::remove(geo);
  }
  // Overrides are refused for a .msh, and a garbage .msh fails cleanly.
  {
    const std::string msh = tmp + "/peridsif_test_bad.msh";
    std::ofstream(msh) << "this is not a mesh\n";
    expect_error([&] { read_domain({msh, {{"alpha", 1}}, 0, {}}); }, "apply to .geo files only");
    expect_error([&] { read_domain({msh, {}, 0, {}}); }, "is not a gmsh mesh file");
    std::filesystem::remove(msh);
  }
  // After all these failures, gmsh still works.
  EXPECT_EQ(read_domain({mesh_dir + "chen.geo", {}, 0, {}}).tips().size(), 2u);
}
