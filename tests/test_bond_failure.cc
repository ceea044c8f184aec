// Bond failure of spontaneous fracture (growth/bond_failure.h): the critical
// stretch against G_c, the stretch screen of the force pass, the exact and
// symmetric break decision, no-fail zones and the weighted volumes.
#include <peridsif/base/exceptions.h>
#include <peridsif/bonds/bond_list.h>
#include <peridsif/growth/bond_failure.h>
#include <peridsif/ospd/kernels.h>

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <random>
#include <set>

using namespace peridsif;

namespace
{
  /// A cell-centred lattice of spacing d over [0, nx d] x [0, ny d], volumes
  /// d^2, optionally moved at random by up to @p irregularity d.
  struct Lattice
  {
    std::vector<double> positions, volumes;
    Lattice(const unsigned int nx, const unsigned int ny, const double d,
            const double irregularity = 0.)
    {
      std::mt19937                           engine(7);
      std::uniform_real_distribution<double> move(-irregularity * d, irregularity * d);
      for (unsigned int j = 0; j < ny; ++j)
        for (unsigned int i = 0; i < nx; ++i)
          {
            positions.push_back((i + 0.5) * d + (irregularity > 0. ? move(engine) : 0.));
            positions.push_back((j + 0.5) * d + (irregularity > 0. ? move(engine) : 0.));
            volumes.push_back(d * d);
          }
    }
  };

  bonds::BondOptions options(const double d, const double m = 4.)
  {
    bonds::BondOptions o;
    o.spacing         = d;
    o.horizon         = m * d;
    o.partial_volumes = true;
    o.influence       = bonds::Influence::gaussian;
    return o;
  }

  const ospd::Material steel(190e9, 0.3, 8000., PlaneCondition::strain);

  double bulk_modulus(const ospd::Material &m) { return m.lambda_star() + m.shear_modulus(); }

  /// u = s x: a uniform stretch s.
  std::vector<double> uniform_stretch(const std::vector<double> &positions, const double s)
  {
    std::vector<double> u(positions.size());
    for (std::size_t k = 0; k < u.size(); ++k)
      u[k] = s * positions[k];
    return u;
  }
} // namespace

TEST(BondFailure, InfluenceMomentRatios)
{
  // rho = int omega r^4 / int omega r^3 on [0, 1]: 4/5 and 2/3 exactly; the
  // Gaussian's from mpmath's quadrature (0.758918967903611). Simpson with
  // 2000 intervals errs by h^4 max|f''''| / 180 ~ 1e-14 on each integral
  // (measured: 3e-14 and 1.4e-13 on the ratios), hence 1e-12.
  EXPECT_NEAR(growth::influence_moment_ratio(bonds::Influence::constant), 0.8, 1e-12);
  EXPECT_NEAR(growth::influence_moment_ratio(bonds::Influence::conical), 2. / 3., 1e-12);
  EXPECT_NEAR(growth::influence_moment_ratio(bonds::Influence::gaussian), 0.758918967903611,
              1e-12);
  EXPECT_THROW(growth::critical_stretch(0., 1e11, 1e-3, bonds::Influence::gaussian), Error);
  EXPECT_THROW(growth::critical_stretch(-1., 1e11, 1e-3, bonds::Influence::gaussian), Error);
}

TEST(BondFailure, BondEnergiesSplitTheStrainEnergyExactly)
{
  // sum_j w_ij = W_i for any displacement (the split of bond_failure.h),
  // against ForceEvaluator::strain_energy(): the same sums in another
  // order, 1e-12 relative; and w_ij = 2 kappa s^2 c |xi|^2 / m_i under a
  // uniform stretch (1e-6: the weights c are floats, |xi|^2 is exact).
  const double d = 1e-3;
  Lattice      lattice(24, 24, d, 0.3);
  auto         bonds = bonds::build_bonds(lattice.positions, lattice.volumes, {}, options(d));
  growth::BondFailure  failure(bonds, lattice.positions, 1e-3, {});
  ospd::ForceEvaluator forces(bonds, lattice.positions, steel);
  std::mt19937         engine(3);
  std::uniform_real_distribution<double> random(-1e-6, 1e-6);
  std::vector<double>                    u(lattice.positions.size());
  for (auto &value : u)
    value = random(engine);
  const auto &m = forces.weighted_volume();
  for (std::uint32_t i = 0; i < lattice.volumes.size(); i += 37)
    {
      double sum = 0.;
      growth::for_each_bond_energy(bonds, lattice.positions, u, m, steel, i,
                                   [&](auto, auto, const double w) { sum += w; });
      const double W = forces.strain_energy(u, lattice.volumes, {i}) / lattice.volumes[i];
      EXPECT_NEAR(sum, W, 1e-12 * std::abs(W)) << "particle " << i;
    }
  const double s     = 1e-3;
  const auto   us    = uniform_stretch(lattice.positions, s);
  const double kappa = bulk_modulus(steel);
  for (std::uint32_t i = 0; i < lattice.volumes.size(); i += 53)
    growth::for_each_bond_energy(bonds, lattice.positions, us, m, steel, i,
                                 [&](const std::uint64_t b, const std::uint32_t j, const double w) {
                                   const double ex = lattice.positions[2 * j] - lattice.positions[2 * i];
                                   const double ey =
                                     lattice.positions[2 * j + 1] - lattice.positions[2 * i + 1];
                                   const double c = bonds::bond_weight(
                                     bonds.weight_over_length2_of(i, b), ex, ey);
                                   const double expected =
                                     2. * kappa * s * s * c * (ex * ex + ey * ey) / m[i];
                                   EXPECT_NEAR(w, expected, 1e-6 * expected);
                                 });
}

TEST(BondFailure, CriticalStretchReleasesTheFractureEnergyAcrossALine)
{
  // The energy to break every bond across a straight line, per unit length,
  // at the critical stretch: sum over the particles near the line of V_i
  // w_ij over their bonds that cross it (both ends of each bond), on a
  // lattice with partial volumes and the discrete weighted volumes. The
  // continuum formula of s_c ignores the lattice; the issue asks for 3 %.
  // Measured: 0.27 % at m = 4 and 0.10 % at m = 6 (Gaussian influence; the
  // lattice sum converges to the integral as m grows).
  for (const double m : {4., 6.})
    {
      const double d = 1e-4, G_c = 2.213e4;
      const unsigned int n = 80;
      Lattice            lattice(n, n, d);
      auto o     = options(d, m);
      auto bonds = bonds::build_bonds(lattice.positions, lattice.volumes, {}, o);
      ospd::ForceEvaluator forces(bonds, lattice.positions, steel);
      const double s_c = growth::critical_stretch(G_c, bulk_modulus(steel), o.horizon, o.influence);
      growth::BondFailure failure(bonds, lattice.positions, s_c, {});
      const auto u     = uniform_stretch(lattice.positions, s_c);
      const double y_line = 0.5 * n * d;              // between two rows
      const double x0 = 20 * d, x1 = (n - 20) * d; // far from the sides (> delta + d)
      double       energy = 0.;
      for (std::uint32_t i = 0; i < lattice.volumes.size(); ++i)
        {
          const double xi = lattice.positions[2 * i], yi = lattice.positions[2 * i + 1];
          if (xi < x0 || xi > x1)
            continue;
          growth::for_each_bond_energy(
            bonds, lattice.positions, u, forces.weighted_volume(), steel, i,
            [&](auto, const std::uint32_t j, const double w) {
              const double yj = lattice.positions[2 * j + 1];
              if ((yi - y_line) * (yj - y_line) < 0.)
                energy += lattice.volumes[i] * w;
            });
        }
      // the columns in [x0, x1] (x = (k + 1/2) d, k = 20 .. n - 21): each
      // stands for a length d of the line
      const double length = x1 - x0;
      EXPECT_NEAR(energy / length, G_c, 0.03 * G_c) << "m = " << m;
      EXPECT_NEAR(energy / length, G_c, (m == 4. ? 0.004 : 0.002) * G_c) << "m = " << m;
    }
}

TEST(BondFailure, BreaksBothEndsExactlyAboveTheCriticalStretch)
{
  // Irregular particles (the weights differ between the two directions of a
  // bond): below s_c nothing breaks although the screen flags blocks; above
  // it every bond breaks on both ends, except those with an end in the
  // no-fail zone; the weighted volumes follow.
  const double d = 1e-3, s_c = 1e-3;
  Lattice      lattice(32, 20, d, 0.3);
  auto         bonds = bonds::build_bonds(lattice.positions, lattice.volumes, {}, options(d));
  const std::size_t n = lattice.volumes.size();
  // no-fail: the bottom edge's layer of one horizon
  const auto no_fail =
    growth::no_fail_flags(lattice.positions, {{{0., 0.}, {32 * d, 0.}}}, 4. * d);
  std::size_t n_no_fail = 0;
  for (const auto f : no_fail)
    n_no_fail += f;
  ASSERT_GT(n_no_fail, 0u);
  growth::BondFailure  failure(bonds, lattice.positions, s_c, no_fail);
  ospd::ForceEvaluator forces(bonds, lattice.positions, steel);
  forces.screen_stretch(failure.screen_threshold());
  std::vector<double> f;

  // 0.9 s_c: above the screen's 0.8 s_c, below s_c
  auto u = uniform_stretch(lattice.positions, 0.9 * s_c);
  forces.evaluate(u, f);
  std::size_t n_flagged = 0;
  for (const auto flag : forces.screened_blocks())
    n_flagged += flag;
  EXPECT_EQ(n_flagged, forces.screened_blocks().size()); // every block has bonds at 0.9 s_c
  EXPECT_TRUE(failure.find(u, forces.screened_blocks()).empty());
  EXPECT_EQ(failure.apply(forces), 0u);

  // 0.7 s_c: the screen flags nothing
  u = uniform_stretch(lattice.positions, 0.7 * s_c);
  forces.evaluate(u, f);
  for (const auto flag : forces.screened_blocks())
    EXPECT_EQ(flag, 0);

  // 1.001 s_c after a screen at 0.9 s_c: everything breakable breaks
  u = uniform_stretch(lattice.positions, 0.9 * s_c);
  forces.evaluate(u, f);
  u                  = uniform_stretch(lattice.positions, 1.001 * s_c);
  const auto changed = failure.find(u, forces.screened_blocks());
  EXPECT_FALSE(changed.empty());
  const std::size_t broken = failure.apply(forces);
  EXPECT_EQ(broken, failure.n_broken());
  std::set<std::pair<std::uint32_t, std::uint32_t>> gone;
  std::size_t                                       kept_breakable = 0;
  for (std::uint32_t i = 0; i < n; ++i)
    bonds.for_each_weight(i, [&](auto, const std::uint32_t j, const float c2) {
      if (c2 == 0.f)
        gone.insert({i, j});
      else if (!no_fail[i] && !no_fail[j])
        ++kept_breakable;
    });
  EXPECT_EQ(kept_breakable, 0u);
  EXPECT_EQ(gone.size(), broken);
  for (const auto &[i, j] : gone)
    {
      EXPECT_TRUE(gone.count({j, i})) << "bond " << i << "-" << j << " broke on one end only";
      EXPECT_FALSE(no_fail[i] || no_fail[j]);
    }
  // the weighted volumes follow: a fresh evaluator on the same bonds agrees
  ospd::ForceEvaluator fresh(bonds, lattice.positions, steel);
  for (std::size_t i = 0; i < n; ++i)
    EXPECT_EQ(fresh.weighted_volume()[i], forces.weighted_volume()[i]) << i;
  // a broken bond stays broken: nothing more to find at any stretch
  forces.evaluate(u, f);
  EXPECT_TRUE(failure.find(uniform_stretch(lattice.positions, 10. * s_c),
                           forces.screened_blocks())
                .empty());
  // the checkpoint record restores the same bonds, in any labelling of the
  // particles (here reversed: the bits follow the neighbours' ids)
  auto bonds2 = bonds::build_bonds(lattice.positions, lattice.volumes, {}, options(d));
  growth::BondFailure  failure2(bonds2, lattice.positions, s_c, no_fail);
  ospd::ForceEvaluator forces2(bonds2, lattice.positions, steel);
  std::vector<std::uint64_t> ids(n);
  for (std::size_t i = 0; i < n; ++i)
    ids[i] = n - 1 - i;
  EXPECT_EQ(failure2.restore(failure.checkpoint_record(ids), ids, forces2), broken);
  EXPECT_EQ(failure2.checkpoint_record(), failure.checkpoint_record());
  for (std::size_t i = 0; i < n; ++i)
    EXPECT_EQ(forces2.weighted_volume()[i], forces.weighted_volume()[i]) << i;
  std::vector<double> f2;
  forces2.evaluate(u, f2);
  forces.evaluate(u, f);
  EXPECT_EQ(f, f2);
}

TEST(BondFailure, ScreenLeavesTheForcesUnchanged)
{
  // The screen rides on the force pass: the forces are bit for bit those of
  // an unscreened pass (regular lattice off the stencil, and irregular).
  for (const double irregularity : {0., 0.3})
    {
      const double d = 1e-3;
      Lattice      lattice(30, 17, d, irregularity);
      auto bonds = bonds::build_bonds(lattice.positions, lattice.volumes, {}, options(d));
      growth::BondFailure  failure(bonds, lattice.positions, 1e-3, {});
      ospd::ForceEvaluator plain(bonds, lattice.positions, steel);
      ospd::ForceEvaluator screened(bonds, lattice.positions, steel);
      screened.screen_stretch(failure.screen_threshold());
      std::mt19937                           engine(5);
      std::uniform_real_distribution<double> random(-1e-6, 1e-6);
      std::vector<double>                    u(lattice.positions.size()), f1, f2;
      for (auto &value : u)
        value = random(engine);
      plain.evaluate(u, f1);
      screened.evaluate(u, f2);
      EXPECT_EQ(f1, f2);
    }
}
