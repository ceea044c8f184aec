// Prescribed crack growth: exact speed histories, tip paths, and the bonds a
// running tip cuts (growth module).
#include <peridsif/base/exceptions.h>
#include <peridsif/bonds/bond_list.h>
#include <peridsif/geometry/domain.h>
#include <peridsif/growth/bond_cutting.h>
#include <peridsif/growth/crack_growth.h>
#include <peridsif/ospd/kernels.h>

#include <deal.II/base/parameter_handler.h>

#include <gtest/gtest.h>

#include <cmath>
#include <random>

using namespace peridsif;

namespace
{
  /// A rectangle [x0, x1] x [y0, y1] with an edge crack along y = 0 from the
  /// left edge to the tip (tip_x, 0).
  geometry::Domain edge_cracked_plate(double x0, double x1, double y0, double y1, double tip_x)
  {
    geometry::Domain domain;
    domain.rings = {{{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}, {x0, 0.}}};
    geometry::Crack crack;
    crack.name           = "crack";
    crack.vertices       = {{x0, 0.}, {tip_x, 0.}};
    crack.tips           = {{tip_x, 0.}};
    crack.tip_directions = {{1., 0.}};
    domain.cracks.push_back(crack);
    return domain;
  }

  growth::CrackGrowthParameters parse(const std::vector<std::pair<std::string, std::string>> &set)
  {
    dealii::ParameterHandler prm;
    growth::CrackGrowthParameters::declare_parameters(prm);
    prm.enter_subsection("Crack growth");
    for (const auto &[entry, value] : set)
      prm.set(entry, value);
    prm.leave_subsection();
    growth::CrackGrowthParameters p;
    p.parse_parameters(prm);
    return p;
  }

  /// A cell-centred lattice of spacing d over [x0, x1] x [y0, y1], volumes d^2.
  struct Lattice
  {
    std::vector<double> positions, volumes;
    Lattice(double x0, double x1, double y0, double y1, double d)
    {
      for (double y = y0 + 0.5 * d; y < y1; y += d)
        for (double x = x0 + 0.5 * d; x < x1; x += d)
          {
            positions.push_back(x);
            positions.push_back(y);
            volumes.push_back(d * d);
          }
    }
  };

  bonds::BondOptions options(double d)
  {
    bonds::BondOptions o;
    o.spacing         = d;
    o.horizon         = 4. * d;
    o.partial_volumes = true;
    return o;
  }
} // namespace

TEST(Growth, ParsesTheSubsection)
{
  const auto p = parse({{"Mode", "prescribed"},
                        {"Tips", "1, 2"},
                        {"Start time", "6e-6"},
                        {"Speed", "727.5"}});
  EXPECT_TRUE(p.active());
  ASSERT_EQ(p.tips.size(), 2u);
  EXPECT_EQ(p.tips[0], 0u); // counted from 1 in the file
  EXPECT_EQ(p.tips[1], 1u);
  ASSERT_EQ(p.speed_table.size(), 1u);
  EXPECT_EQ(p.speed_table[0].first, 6e-6);
  EXPECT_EQ(p.speed_table[0].second, 727.5);
  EXPECT_TRUE(p.paths.empty());

  const auto q = parse({{"Mode", "prescribed"},
                        {"Tips", "1"},
                        {"Speed", "1e-6 0; 2e-6 1000"},
                        {"Path", "0.01 0, 0.02 0.005"}});
  ASSERT_EQ(q.speed_table.size(), 2u);
  ASSERT_EQ(q.paths.size(), 1u);
  ASSERT_EQ(q.paths[0].size(), 2u);
  EXPECT_EQ(q.paths[0][1].y, 0.005);
  EXPECT_EQ(q.max_speed(), 1000.);

  EXPECT_FALSE(parse({}).active());
  // Bad input: one line naming the entry.
  for (const auto &bad : std::vector<std::pair<std::string, std::string>>{
         {"Speed", "fast"}, {"Speed", "-1"}, {"Speed", "2e-6 1; 1e-6 2"}, {"Speed", "nan"},
         {"Tips", "0"}, {"Tips", "1, 1"}, {"Path", "0.01"}, {"Path", "1 2; 3 4"}})
    {
      try
        {
          parse({{"Mode", "prescribed"}, {"Tips", "1"}, bad});
          ADD_FAILURE() << bad.first << " = " << bad.second << " was accepted";
        }
      catch (const Error &e)
        {
          EXPECT_NE(std::string(e.what()).find("Crack growth/" + bad.first), std::string::npos)
            << e.what();
        }
    }
  EXPECT_THROW(parse({{"Mode", "prescribed"}}), Error); // no tip
}

TEST(Growth, SpeedHistoryIsIntegratedAndInvertedExactly)
{
  // Constant speed: s = v (t - t0), and t(s) its inverse (round-off only).
  const growth::SpeedHistory constant(2e-6, {{2e-6, 1000.}});
  EXPECT_EQ(constant.arc_length(1e-6), 0.);
  EXPECT_EQ(constant.speed(1e-6), 0.);
  EXPECT_NEAR(constant.arc_length(5e-6), 3e-3, 1e-18);
  EXPECT_NEAR(constant.time_at(3e-3), 5e-6, 1e-20);

  // A ramp 0 -> 1000 m/s over 1 to 2 us, then constant: s = 500 (t-1us)^2 / 1us
  // on the ramp, piecewise quadratic, inverted by the stable root formula.
  const growth::SpeedHistory ramp(1e-6, {{1e-6, 0.}, {2e-6, 1000.}});
  EXPECT_NEAR(ramp.speed(1.5e-6), 500., 1e-9);
  EXPECT_NEAR(ramp.arc_length(1.5e-6), 500. * 0.25e-12 / 1e-6, 1e-18);
  EXPECT_NEAR(ramp.arc_length(3e-6), 0.5e-3 + 1e-3, 1e-17);
  for (const double t : {1.1e-6, 1.5e-6, 1.99e-6, 2e-6, 2.5e-6, 7e-6})
    EXPECT_NEAR(ramp.time_at(ramp.arc_length(t)), t, 1e-12 * t) << t;
  // A speed that drops to zero never reaches beyond where it stops.
  const growth::SpeedHistory stop(0., {{0., 1000.}, {1e-6, 0.}});
  EXPECT_NEAR(stop.arc_length(5e-6), 0.5e-3, 1e-18);
  EXPECT_TRUE(std::isinf(stop.time_at(0.6e-3)));
  EXPECT_NEAR(stop.time_at(0.5e-3), 1e-6, 1e-15);
}

TEST(Growth, TipPathsAndTheGrownCrack)
{
  const auto domain = edge_cracked_plate(-0.08, 0.08, -0.03, 0.03, 0.);
  const auto p      = parse({{"Mode", "prescribed"}, {"Tips", "1"}, {"Start time", "1e-6"},
                             {"Speed", "1000"}});
  const growth::PrescribedGrowth g(p, domain);
  ASSERT_EQ(g.paths().size(), 1u);
  const auto &path = g.paths()[0];
  // The straight path ends on the right edge.
  EXPECT_NEAR(path.length(), 0.08, 1e-15);
  EXPECT_NEAR(path.crossing({0.002, -1e-4}, {0.002, 1e-4}), 0.002, 1e-15);
  EXPECT_LT(path.crossing({0.002, 1e-4}, {0.003, 2e-4}), 0.); // does not cross
  EXPECT_NEAR(path.time_at(0.002), 3e-6, 1e-18);
  const auto state = path.state(4e-6);
  EXPECT_NEAR(state.position.x, 3e-3, 1e-17);
  EXPECT_EQ(state.position.y, 0.);
  EXPECT_EQ(state.speed, 1000.);
  // Past the path's end the tip stops.
  EXPECT_EQ(path.state(1.).speed, 0.);
  EXPECT_NEAR(path.state(1.).position.x, 0.08, 1e-15);

  const auto grown = g.domain_at(4e-6);
  ASSERT_EQ(grown.cracks[0].vertices.size(), 3u);
  EXPECT_NEAR(grown.cracks[0].tips[0].x, 3e-3, 1e-17);
  EXPECT_EQ(grown.cracks[0].vertices.front().x, -0.08);
  EXPECT_EQ(g.domain_at(0.5e-6).cracks[0].vertices.size(), 2u); // not started
  EXPECT_EQ(g.tips_at(0.5e-6)[0].speed, 0.);

  // A kinked polyline: the tip turns at (2, 0) mm towards (4, 2) mm.
  const auto k = parse({{"Mode", "prescribed"}, {"Tips", "1"}, {"Speed", "1000"},
                        {"Path", "0.002 0, 0.004 0.002"}});
  const growth::PrescribedGrowth kinked(k, domain);
  const auto                     s = kinked.paths()[0].state(3e-6); // s = 3 mm
  EXPECT_NEAR(s.position.x, 0.002 + 1e-3 / std::sqrt(2.), 1e-15);
  EXPECT_NEAR(s.direction.y, 1. / std::sqrt(2.), 1e-15);
  EXPECT_EQ(kinked.domain_at(3e-6).cracks[0].vertices.size(), 4u);

  // Bad paths and tips.
  EXPECT_THROW(growth::PrescribedGrowth(parse({{"Mode", "prescribed"}, {"Tips", "2"}}), domain),
               Error);
  EXPECT_THROW(growth::PrescribedGrowth(parse({{"Mode", "prescribed"}, {"Tips", "1"},
                                               {"Path", "0.1 0"}}),
                                        domain),
               Error);
}

TEST(Growth, GrownCrackHasTheBondsAndWeightedVolumesOfAPreCrack)
{
  // Identity: once the tip has run from x = 0 to x = L, the bonds with
  // non-zero weight, the weighted volumes and the forces of a random
  // displacement are those of a plate pre-cracked to x = L. The cut is the
  // same exact segment test, so the bond sets agree exactly; the weighted
  // volumes are the same sums in the same order (the stencil table and the
  // per-bond floats hold equal values), so they agree to round-off of the
  // bond vectors (1e-12 relative); the forces to 1e-12 of max |f|.
  const double d = 1e-4, L = 1.0e-3, v = 1000.; // L between two particle columns
  const Lattice lattice(-2e-3, 2e-3, -1e-3, 1e-3, d);
  const auto    plate = edge_cracked_plate(-2e-3, 2e-3, -1e-3, 1e-3, 0.);
  const auto    o     = options(d);
  const double  reach = o.horizon + 0.5 * d;
  auto cut = [&](const double x_tip) {
    return std::vector<Segment2>{{{-2e-3 - reach, 0.}, {x_tip, 0.}}};
  };
  auto       running = bonds::build_bonds(lattice.positions, lattice.volumes, cut(0.), o);
  const auto precut  = bonds::build_bonds(lattice.positions, lattice.volumes, cut(L), o);
  const auto p = parse({{"Mode", "prescribed"}, {"Tips", "1"}, {"Speed", std::to_string(v)}});
  const growth::PrescribedGrowth g(p, plate);
  growth::BondCutter             cutter(g, running, lattice.positions, reach);
  EXPECT_GT(cutter.n_scheduled(), 0u);
  const ospd::Material material(199.992e9, 0.3, 5000., PlaneCondition::strain);
  ospd::ForceEvaluator forces(running, lattice.positions, material);

  // Cut in many small steps, as a run does; each bond at the first time
  // >= the exact time the tip reaches its crossing point.
  const double t_end = L / v;
  for (int k = 1; k <= 50; ++k)
    {
      const double t = t_end * k / 50.;
      cutter.cut_until(t, running, forces);
      EXPECT_GT(cutter.next_time(), t); // nothing due is left behind
    }
  const std::size_t n = lattice.volumes.size();
  std::size_t       n_differ = 0, n_live = 0;
  for (std::size_t i = 0; i < n; ++i)
    {
      std::vector<std::uint32_t> live, expected;
      running.for_each_weight(i, [&](auto, std::uint32_t j, float c2) {
        if (c2 != 0.f)
          live.push_back(j);
      });
      precut.for_each_weight(i, [&](auto, std::uint32_t j, float) {
        expected.push_back(j);
      });
      n_differ += live != expected;
      n_live += live.size();
      EXPECT_EQ(running.n_cut[i] + cutter.cut_counts()[i], precut.n_cut[i]) << i;
    }
  EXPECT_EQ(n_differ, 0u);
  EXPECT_EQ(n_live, precut.n_bonds());
  // the damage counts the bonds cut in place: the pre-crack's, exactly
  EXPECT_EQ(bonds::damage(running, cutter.cut_counts()), bonds::damage(precut));

  ospd::ForceEvaluator reference(precut, lattice.positions, material);
  for (std::size_t i = 0; i < n; ++i)
    EXPECT_NEAR(forces.weighted_volume()[i], reference.weighted_volume()[i],
                1e-12 * reference.weighted_volume()[i]);
  std::mt19937_64                        gen(7);
  std::uniform_real_distribution<double> r(-1e-7, 1e-7);
  std::vector<double>                    u(2 * n), f, f_ref;
  for (auto &x : u)
    x = r(gen);
  forces.evaluate(u, f);
  reference.evaluate(u, f_ref);
  double max_f = 0., max_diff = 0.;
  for (std::size_t k = 0; k < f.size(); ++k)
    {
      max_f    = std::max(max_f, std::abs(f_ref[k]));
      max_diff = std::max(max_diff, std::abs(f[k] - f_ref[k]));
    }
  EXPECT_LT(max_diff, 1e-12 * max_f);
}

TEST(Growth, BondsAreCutAtTheExactTimeTheTipReachesThem)
{
  // Every directed bond is cut by the first call at a time >= x_c / v
  // (x_c its crossing with y = 0), never before, and both directions of a
  // bond at the same call.
  const double  d = 1e-4, v = 2000.;
  const Lattice lattice(-1e-3, 1.5e-3, -0.6e-3, 0.6e-3, d);
  const auto    plate = edge_cracked_plate(-1e-3, 1.5e-3, -0.6e-3, 0.6e-3, 0.);
  const auto    o     = options(d);
  const double  reach = o.horizon + 0.5 * d;
  auto bonds = bonds::build_bonds(lattice.positions, lattice.volumes,
                                  {{{-1e-3 - reach, 0.}, {0., 0.}}}, o);
  const auto p = parse({{"Mode", "prescribed"}, {"Tips", "1"}, {"Speed", std::to_string(v)}});
  const growth::PrescribedGrowth g(p, plate);
  growth::BondCutter             cutter(g, bonds, lattice.positions, reach);
  const ospd::Material           material(199.992e9, 0.3, 5000., PlaneCondition::strain);
  ospd::ForceEvaluator           forces(bonds, lattice.positions, material);
  const std::size_t              n = lattice.volumes.size();
  auto x = [&](std::size_t i) { return Point2{lattice.positions[2 * i], lattice.positions[2 * i + 1]}; };
  const double dt = 1e-8;
  for (int step = 0; step <= 80; ++step)
    {
      const double t = step * dt;
      cutter.cut_until(t, bonds, forces);
      for (std::size_t i = 0; i < n; ++i)
        bonds.for_each_weight(i, [&](auto, std::uint32_t j, float c2) {
          const Point2 a = x(std::min<std::size_t>(i, j)), b = x(std::max<std::size_t>(i, j));
          if ((a.y < 0.) == (b.y < 0.))
            return; // on one side of y = 0 (no particle lies on it)
          const double xc = a.x + (b.x - a.x) * (0. - a.y) / (b.y - a.y);
          if (xc > 1.5e-3)
            return;
          // the crossing point, computed here independently: within 1e-12
          // of the time, round-off decides
          const double t_cross = xc / v;
          if (t_cross <= t * (1. - 1e-12))
            EXPECT_EQ(c2, 0.f) << i << " " << j << " t " << t;
          else if (t_cross > t * (1. + 1e-12))
            EXPECT_NE(c2, 0.f) << i << " " << j << " t " << t;
        });
    }
  EXPECT_EQ(cutter.n_cut(), cutter.n_scheduled());
}

TEST(Growth, ZeroSpeedTouchesNothing)
{
  // A prescribed speed of zero schedules no bond and leaves the layout (the
  // stencil flags, the padded blocks, the weights) as it was: the run is the
  // stationary one bit for bit.
  const double  d = 1e-4;
  const Lattice lattice(-1e-3, 1e-3, -1e-3, 1e-3, d);
  const auto    plate = edge_cracked_plate(-1e-3, 1e-3, -1e-3, 1e-3, 0.);
  const auto    o     = options(d);
  const double  reach = o.horizon + 0.5 * d;
  auto bonds = bonds::build_bonds(lattice.positions, lattice.volumes,
                                  {{{-1e-3 - reach, 0.}, {0., 0.}}}, o);
  const auto before = bonds;
  const auto p = parse({{"Mode", "prescribed"}, {"Tips", "1"}, {"Speed", "0"}});
  const growth::PrescribedGrowth g(p, plate);
  growth::BondCutter             cutter(g, bonds, lattice.positions, reach);
  EXPECT_EQ(cutter.n_scheduled(), 0u);
  EXPECT_EQ(bonds.on_stencil, before.on_stencil);
  EXPECT_EQ(bonds.padded_index, before.padded_index);
  EXPECT_EQ(bonds.weight_over_length2, before.weight_over_length2);
  EXPECT_EQ(bonds.slot_weight_over_length2, before.slot_weight_over_length2);
}

TEST(Growth, BothTipsOfACentreCrackOnAParticleRow)
{
  // A centre crack lying exactly on a row of particles, both tips running
  // outward: the crack rule puts the particles on the crack's line on its left
  // side, for the segments as the crack's polyline orders them. The front tip
  // runs against that order, so its path must test its segments reversed; then
  // the grown crack has exactly the bonds of a pre-crack of the final length
  // (the identity of GrownCrackHasTheBondsAndWeightedVolumesOfAPreCrack, here
  // with particles on the line, where a wrong side would show at once).
  const double  d = 1e-4, v = 1000.;
  const Lattice lattice(-1e-3, 1e-3, -1e-3, 1e-3, d);
  // a particle row's y, exactly as stored (the lattice's sums round)
  double y = lattice.positions[1];
  for (std::size_t i = 0; i < lattice.volumes.size(); ++i)
    if (std::abs(lattice.positions[2 * i + 1] - 0.5e-4) < std::abs(y - 0.5e-4))
      y = lattice.positions[2 * i + 1];
  geometry::Domain plate;
  plate.rings = {{{-1e-3, -1e-3}, {1e-3, -1e-3}, {1e-3, 1e-3}, {-1e-3, 1e-3}}};
  geometry::Crack crack;
  crack.name           = "crack";
  crack.vertices       = {{-2e-4, y}, {2e-4, y}};
  crack.tips           = crack.vertices;
  crack.tip_directions = {{-1., 0.}, {1., 0.}};
  plate.cracks.push_back(crack);
  const auto o = options(d);
  auto running = bonds::build_bonds(lattice.positions, lattice.volumes, {{{-2e-4, y}, {2e-4, y}}}, o);
  const auto precut =
    bonds::build_bonds(lattice.positions, lattice.volumes, {{{-6e-4, y}, {6e-4, y}}}, o);
  const auto p = parse({{"Mode", "prescribed"}, {"Tips", "1, 2"}, {"Speed", std::to_string(v)}});
  const growth::PrescribedGrowth g(p, plate);
  growth::BondCutter             cutter(g, running, lattice.positions, o.horizon + 0.5 * d);
  const ospd::Material           material(199.992e9, 0.3, 5000., PlaneCondition::strain);
  ospd::ForceEvaluator           forces(running, lattice.positions, material);
  cutter.cut_until(4e-4 / v, running, forces); // both tips at +-0.6 mm
  std::size_t n_differ = 0;
  for (std::size_t i = 0; i < lattice.volumes.size(); ++i)
    {
      std::vector<std::uint32_t> live, expected;
      running.for_each_weight(i, [&](auto, std::uint32_t j, float c2) {
        if (c2 != 0.f)
          live.push_back(j);
      });
      precut.for_each_weight(i, [&](auto, std::uint32_t j, float) { expected.push_back(j); });
      n_differ += live != expected;
    }
  EXPECT_EQ(n_differ, 0u);
  EXPECT_GT(cutter.n_cut(), 0u);
  const auto grown = g.domain_at(4e-4 / v);
  EXPECT_NEAR(grown.cracks[0].vertices.front().x, -6e-4, 1e-15);
  EXPECT_NEAR(grown.cracks[0].vertices.back().x, 6e-4, 1e-15);
}
