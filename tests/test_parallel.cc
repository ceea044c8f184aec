/**
 * @file test_parallel.cc
 * The distributed particle model (module parallel), run under mpirun with
 * 1, 2 and 3 processes (ctest entries test_parallel_np1/2/3, label mpi).
 * Every process also builds the one-process model of the same plate, so
 * each compares its own piece with the reference directly.
 */
#include <peridsif/base/exceptions.h>
#include <peridsif/bonds/bond_list.h>
#include <peridsif/geometry/domain.h>
#include <peridsif/ospd/kernels.h>
#include <peridsif/parallel/communication.h>
#include <peridsif/particles/seeding.h>

#include <deal.II/base/mpi.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>

using namespace peridsif;

namespace
{
  /// A 10 x 6 mm plate with an inclined centre crack from (3, 2) to (7, 4)
  /// mm: with 2 and 3 processes the bisection cuts it at x = 5 mm, and at
  /// x = 3.3 and 6.7 mm, so the crack crosses every rank boundary.
  geometry::Domain cracked_plate()
  {
    geometry::Domain plate;
    plate.rings = {{{0., 0.}, {10e-3, 0.}, {10e-3, 6e-3}, {0., 6e-3}}};
    geometry::Crack crack;
    crack.name           = "crack";
    crack.vertices       = {{3e-3, 2e-3}, {7e-3, 4e-3}};
    crack.tips           = crack.vertices;
    const double l       = std::sqrt(16e-6 + 4e-6);
    crack.tip_directions = {{-4e-3 / l, -2e-3 / l}, {4e-3 / l, 2e-3 / l}};
    plate.cracks.push_back(crack);
    return plate;
  }

  constexpr double spacing = 0.1e-3;

  bonds::BondOptions bond_options()
  {
    bonds::BondOptions o;
    o.horizon         = 4. * spacing;
    o.spacing         = spacing;
    o.influence       = bonds::Influence::gaussian;
    o.partial_volumes = true;
    return o;
  }

  std::vector<double> interleave(const std::vector<Point2> &points)
  {
    std::vector<double> x(2 * points.size());
    for (std::size_t i = 0; i < points.size(); ++i)
      x[2 * i] = points[i].x, x[2 * i + 1] = points[i].y;
    return x;
  }

  /// A displacement with every wavelength from the plate down to d, the
  /// same function of the particle's global id and position on every rank.
  Point2 displacement(const std::uint64_t id, const Point2 &x)
  {
    std::uint64_t z = id * 0x9e3779b97f4a7c15ull + 1;
    z               = (z ^ (z >> 31)) * 0xbf58476d1ce4e5b9ull;
    const double r  = static_cast<double>(z >> 11) * 0x1.0p-53 - 0.5;
    return {1e-6 * std::sin(700. * x.x + 300. * x.y) + 1e-7 * r,
            1e-6 * std::cos(500. * x.x - 200. * x.y) - 2e-7 * r};
  }

  void check_forces(const particles::Arrangement arrangement)
  {
    const auto              plate = cracked_plate();
    particles::SeedOptions  seed;
    seed.spacing     = spacing;
    seed.arrangement = arrangement;
    const auto all   = particles::seed_positions(plate, seed);
    const auto set   = particles::seed_particles(plate, seed); // the one-process reference
    ASSERT_EQ(set.size(), all.size());
    const auto options = bond_options();
    const auto x_all   = interleave(all);
    const auto cracks  = plate.crack_segments();
    const auto bonds   = bonds::build_bonds(x_all, set.volume, cracks, options);
    const ospd::Material material(191e9, 0.3, 8000., PlaneCondition::stress);
    ospd::ForceEvaluator reference(bonds, x_all, material);
    std::vector<double>  u_all(x_all.size()), f_all;
    for (std::size_t i = 0; i < all.size(); ++i)
      {
        const Point2 u   = displacement(i, all[i]);
        u_all[2 * i]     = u.x;
        u_all[2 * i + 1] = u.y;
      }
    reference.evaluate(u_all, f_all);

    // each rank seeds its band of rows (the irregular moves relayed from
    // band to band): the positions are the one-process positions, bit for bit
    const auto local = parallel::seed_and_distribute(plate, seed, options.horizon + 0.5 * spacing);
    const std::size_t n_local = local->global_id.size();
    ASSERT_EQ(local->positions.size(), 2 * n_local);
    ASSERT_EQ(local->volumes.size(), n_local);
    ASSERT_EQ(local->n_global, all.size());

    // Volumes: each particle's Voronoi cell from its neighbourhood alone is
    // the cell of the whole set, bit for bit (the same points around it,
    // the same tiles), ghosts included; so are the sums over the ranks.
    for (std::size_t k = 0; k < n_local; ++k)
      {
        ASSERT_EQ(local->positions[2 * k], x_all[2 * local->global_id[k]]);
        ASSERT_EQ(local->positions[2 * k + 1], x_all[2 * local->global_id[k] + 1]);
        EXPECT_EQ(local->volumes[k], set.volume[local->global_id[k]]) << "particle " << k;
      }
    std::vector<std::uint32_t> owned(local->n_owned);
    std::iota(owned.begin(), owned.end(), 0u);
    const parallel::Gather gather(owned, local->global_id);
    const auto             volumes = gather.gather(local->volumes, 1);
    if (parallel::rank() == 0)
      {
        ASSERT_EQ(volumes.size(), all.size()); // every particle owned once
        EXPECT_EQ(std::accumulate(volumes.begin(), volumes.end(), 0.),
                  std::accumulate(set.volume.begin(), set.volume.end(), 0.));
      }

    // Bonds: rows for the owned particles; their count summed over the
    // ranks is the one-process count.
    auto local_options   = options;
    local_options.n_rows = local->n_owned;
    const auto local_bonds =
      bonds::build_bonds(local->positions, local->volumes, cracks, local_options);
    EXPECT_EQ(parallel::sum(double(local_bonds.n_bonds())), double(bonds.n_bonds()));
    for (std::size_t k = local->n_owned; k < n_local; ++k)
      ASSERT_EQ(local_bonds.offsets[k + 1], local_bonds.offsets[k]) << "a ghost has a row";

    // Forces: the ghosts' displacements and force factors come from their
    // owners; every owned force equals the one-process force to round-off
    // (the ghosts' place in a row changes the order of its sum): 1e-12 of
    // the largest force is 1e4 times the round-off of sums of ~50 terms.
    ospd::ForceEvaluator forces(local_bonds, local->positions, material);
    forces.set_distribution(&local->distribution);
    std::vector<double> u(2 * n_local, 0.), f;
    for (std::size_t k = 0; k < local->n_owned; ++k) // ghosts: left 0, filled by the exchange
      {
        const Point2 p{local->positions[2 * k], local->positions[2 * k + 1]};
        const Point2 d = displacement(local->global_id[k], p);
        u[2 * k]       = d.x;
        u[2 * k + 1]   = d.y;
      }
    forces.evaluate(u, f);
    double f_max = 0., error = 0.;
    for (const double v : f_all)
      f_max = std::max(f_max, std::abs(v));
    for (std::size_t k = 0; k < local->n_owned; ++k)
      for (int c = 0; c < 2; ++c)
        error = std::max(error, std::abs(f[2 * k + c] - f_all[2 * local->global_id[k] + c]));
    error = parallel::max(error);
    EXPECT_LT(error, 1e-12 * f_max) << "largest force " << f_max;
    // The exchange overlapped with the blocks that read no ghost gives the
    // forces of the plain exchange, bit for bit.
    {
      Distribution plain        = local->distribution;
      plain.start_ghost_update  = {};
      plain.finish_ghost_update = {};
      ospd::ForceEvaluator serial_exchange(local_bonds, local->positions, material);
      serial_exchange.set_distribution(&plain);
      std::vector<double> g;
      serial_exchange.evaluate(u, g);
      ASSERT_TRUE(static_cast<bool>(local->distribution.start_ghost_update));
      for (std::size_t k = 0; k < 2 * local->n_owned; ++k)
        ASSERT_EQ(f[k], g[k]) << "component " << k;
    }
    // the crack crosses the rank boundaries: some ghosts are across it
    if (parallel::n_ranks() > 1)
      EXPECT_GT(local->halo.n_received(), 0u);

    // The exchanged displacement is the owners' (ghost entries were 0).
    forces.update_ghosts(u);
    for (std::size_t k = local->n_owned; k < n_local; ++k)
      {
        const Point2 p{local->positions[2 * k], local->positions[2 * k + 1]};
        const Point2 d = displacement(local->global_id[k], p);
        ASSERT_EQ(u[2 * k], d.x);
        ASSERT_EQ(u[2 * k + 1], d.y);
      }
  }
} // namespace

TEST(Parallel, PartitionGivesBalancedCompactPieces)
{
  // a 50 x 30 lattice, each rank passing a band of rows
  const unsigned int  n = parallel::n_ranks(), r = parallel::rank();
  const int           row_begin = 30 * r / n, row_end = 30 * (r + 1) / n;
  std::vector<Point2> band;
  for (int j = row_begin; j < row_end; ++j)
    for (int i = 0; i < 50; ++i)
      band.push_back({i * 1., j * 1.});
  const auto part = parallel::partition(band, 50 * row_begin);
  ASSERT_EQ(part.size(), band.size());
  std::vector<double> count(n, 0.), box(4 * n, -1e300);
  for (std::size_t k = 0; k < band.size(); ++k)
    {
      ASSERT_LT(part[k], n);
      count[part[k]] += 1.;
      double *b = box.data() + 4 * part[k];
      b[0] = std::max(b[0], -band[k].x), b[1] = std::max(b[1], band[k].x);
      b[2] = std::max(b[2], -band[k].y), b[3] = std::max(b[3], band[k].y);
    }
  parallel::sum(count);
  for (unsigned int p = 0; p < n; ++p)
    {
      std::vector<double> b(box.begin() + 4 * p, box.begin() + 4 * p + 4);
      b = {parallel::max(b[0]), parallel::max(b[1]), parallel::max(b[2]), parallel::max(b[3])};
      // balanced: Zoltan's tolerance 1.001 of 1500 / n points, plus a line
      // of points on a cut (one lattice column or row: 30 points)
      EXPECT_NEAR(count[p], 1500. / n, 1.5 + 30.) << p << " of " << n << " parts";
      // compact: the piece fills its bounding box (an RCB piece is a box,
      // with at most a partial lattice line on one side)
      const double area = (b[0] + b[1] + 1.) * (b[2] + b[3] + 1.);
      EXPECT_LE(area, count[p] + 2. * 50.) << p << " of " << n << " parts";
    }
  EXPECT_EQ(parallel::partition(band, 50 * row_begin), part); // deterministic
}

TEST(Parallel, GhostForcesEqualTheOneProcessForcesRegular)
{
  check_forces(particles::Arrangement::regular);
}

TEST(Parallel, GhostForcesEqualTheOneProcessForcesIrregular)
{
  check_forces(particles::Arrangement::irregular);
}

TEST(Parallel, GatherOrdersByGlobalId)
{
  // each rank owns the ids r, r + N, r + 2N, ... listed backwards
  const unsigned int         n = parallel::n_ranks(), r = parallel::rank();
  std::vector<std::uint64_t> ids;
  for (int k = 9; k >= 0; --k)
    ids.push_back(r + k * n);
  std::vector<std::uint32_t> selection(ids.size());
  std::iota(selection.begin(), selection.end(), 0u);
  std::vector<double> values;
  for (const auto id : ids)
    values.insert(values.end(), {double(id), -double(id)});
  const parallel::Gather g(selection, ids);
  const auto             gathered = g.gather(values, 2);
  if (r == 0)
    {
      ASSERT_EQ(gathered.size(), 20u * n);
      for (std::size_t k = 0; k < 10 * n; ++k)
        {
          EXPECT_EQ(gathered[2 * k], double(k));
          EXPECT_EQ(gathered[2 * k + 1], -double(k));
        }
    }
  else
    EXPECT_TRUE(gathered.empty());
}

TEST(Parallel, ErrorsReachEveryProcess)
{
  // a check that fails on the last rank only throws its message everywhere
  const unsigned int last = parallel::n_ranks() - 1;
  try
    {
      parallel::require_everywhere(parallel::rank() != last, "rank " + std::to_string(last));
      FAIL() << "no error";
    }
  catch (const Error &e)
    {
      EXPECT_EQ(std::string(e.what()), "rank " + std::to_string(last));
    }
  EXPECT_NO_THROW(parallel::require_everywhere(true, "never"));
  // fewer particles than processes: every process refuses
  const auto plate = cracked_plate();
  std::vector<Point2> few(parallel::n_ranks() - 1, Point2{5e-3, 1e-3});
  if (!few.empty())
    EXPECT_THROW(parallel::distribute(few, plate, 4e-4, 1e-4), Error);
}

int main(int argc, char **argv)
{
  dealii::Utilities::MPI::MPI_InitFinalize mpi(argc, argv, 1);
  parallel::start();
  ::testing::InitGoogleTest(&argc, argv);
  // one process reports (the others' results enter through the reductions)
  if (parallel::rank() != 0)
    {
      auto &listeners = ::testing::UnitTest::GetInstance()->listeners();
      delete listeners.Release(listeners.default_result_printer());
    }
  const int failed = RUN_ALL_TESTS();
  // a failure on any rank fails the test
  return parallel::all(failed == 0) ? 0 : 1;
}
