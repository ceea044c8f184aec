// Identities of the OSPD bond kernels and of the bond list (THEORY.md sec. 1).
#include <peridsif/base/exceptions.h>
#include <peridsif/bonds/bond_list.h>
#include <peridsif/geometry/domain.h>
#include <peridsif/ospd/kernels.h>

#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include <cmath>
#include <iostream>
#include <limits>
#include <random>
#include <set>

using namespace peridsif;

namespace
{
  /// A square lattice of n x n particles of spacing d, cell-centred, volumes d^2.
  struct Lattice
  {
    std::vector<double> positions, volumes;
    std::size_t         n, centre;
    Lattice(std::size_t n_side, double d, double jitter = 0., unsigned seed = 3)
      : n(n_side)
    {
      std::mt19937_64                        gen(seed);
      std::uniform_real_distribution<double> r(-1., 1.);
      for (std::size_t j = 0; j < n; ++j)
        for (std::size_t i = 0; i < n; ++i)
          {
            positions.push_back((i + 0.5) * d + jitter * d * r(gen));
            positions.push_back((j + 0.5) * d + jitter * d * r(gen));
            volumes.push_back(d * d);
          }
      centre = (n / 2) * n + n / 2;
    }
  };

  bonds::BondOptions options(double d, double factor = 4.,
                             bonds::Influence w = bonds::Influence::gaussian, bool pv = true)
  {
    bonds::BondOptions o;
    o.spacing         = d;
    o.horizon         = factor * d;
    o.influence       = w;
    o.partial_volumes = pv;
    return o;
  }

  const double E = 199.992e9, nu = 0.3, rho = 5000.;

  /// max |f - reference| / max |reference| (infinite when the reference is 0).
  double relative_max_difference(const std::vector<double> &f, const std::vector<double> &reference)
  {
    double max_diff = 0., max_f = 0.;
    for (std::size_t k = 0; k < reference.size(); ++k)
      {
        max_diff = std::max(max_diff, std::abs(f[k] - reference[k]));
        max_f    = std::max(max_f, std::abs(reference[k]));
      }
    return max_f > 0. ? max_diff / max_f : std::numeric_limits<double>::infinity();
  }

  std::vector<double> homogeneous(const std::vector<double> &x, const Tensor2 &grad)
  {
    std::vector<double> u(x.size());
    for (std::size_t i = 0; i < x.size() / 2; ++i)
      {
        u[2 * i]     = grad[0] * x[2 * i] + grad[1] * x[2 * i + 1];
        u[2 * i + 1] = grad[2] * x[2 * i] + grad[3] * x[2 * i + 1];
      }
    return u;
  }
} // namespace

TEST(Ospd, DilatationOfHomogeneousDeformationIsTraceOfStrain)
{
  // Identity: on a complete symmetric family sum_j c xi (x) xi = (m/2) I, so
  // theta = tr(grad u) exactly; only round-off remains (1e-10 relative).
  // The centre particle runs through the lattice-block kernel.
  const double d = 1e-4;
  Lattice      lattice(21, d);
  for (const auto w : {bonds::Influence::gaussian, bonds::Influence::constant,
                       bonds::Influence::conical})
    {
      const auto bonds = bonds::build_bonds(lattice.positions, lattice.volumes, {}, options(d, 4., w));
      const Tensor2 grad = {1.3e-6, 0.4e-6, -0.7e-6, -0.5e-6};
      const auto    u    = homogeneous(lattice.positions, grad);
      const ospd::Material material(E, nu, rho, PlaneCondition::strain);
      ospd::ForceEvaluator forces(bonds, lattice.positions, material);
      std::vector<double>  f;
      forces.evaluate(u, f);
      EXPECT_NEAR(forces.dilatation()[lattice.centre] / (grad[0] + grad[3]), 1., 1e-10);
      EXPECT_EQ(bonds.on_stencil[lattice.centre], 1);
    }
}

TEST(Ospd, CollapsedStressMatchesHookeAndTheoryValues)
{
  // THEORY.md sec. 1: Gaussian, delta = 4d, partial volumes, interior
  // particle, eps_xx = 1e-6: plane strain (269.31, 115.29) kPa, plane stress
  // (219.87, 65.84) kPa, pure shear 153.65 kPa (plane strain). These are the
  // lattice values of the discrete model, so they must be met to the 4
  // digits quoted (0.01 kPa); Hooke's law within 1 % (the lattice error).
  const double d = 1e-4;
  Lattice      lattice(21, d);
  const auto   bonds = bonds::build_bonds(lattice.positions, lattice.volumes, {}, options(d));
  struct Case
  {
    PlaneCondition plane;
    Tensor2        grad;
    double         sxx, syy, sxy; // expected from THEORY.md, kPa (nan = not given)
  };
  const double nan = std::nan("");
  for (const Case c : {Case{PlaneCondition::strain, {1e-6, 0., 0., 0.}, 269.31, 115.29, nan},
                       Case{PlaneCondition::stress, {1e-6, 0., 0., 0.}, 219.87, 65.84, nan},
                       Case{PlaneCondition::strain, {0., 1e-6, 1e-6, 0.}, nan, nan, 153.65},
                       Case{PlaneCondition::stress, {0.2e-6, 0.7e-6, 0.1e-6, -0.4e-6}, nan, nan, nan}})
    {
      const ospd::Material material(E, nu, rho, c.plane);
      ospd::ForceEvaluator forces(bonds, lattice.positions, material);
      const auto           u = homogeneous(lattice.positions, c.grad);
      std::vector<double>  f, sigma;
      forces.evaluate(u, f);
      forces.collapsed_stress(u, sigma);
      const double *s = &sigma[4 * lattice.centre];
      // Hooke with the in-plane lambda*
      const double G = material.shear_modulus(), L = material.lambda_star();
      const double exx = c.grad[0], eyy = c.grad[3], exy = 0.5 * (c.grad[1] + c.grad[2]);
      const double hxx = L * (exx + eyy) + 2 * G * exx, hyy = L * (exx + eyy) + 2 * G * eyy,
                   hxy = 2 * G * exy;
      const double scale = std::max({std::abs(hxx), std::abs(hyy), std::abs(hxy)});
      EXPECT_NEAR(s[0], hxx, 0.01 * scale);
      EXPECT_NEAR(s[3], hyy, 0.01 * scale);
      EXPECT_NEAR(s[1], hxy, 0.01 * scale);
      EXPECT_NEAR(s[1], s[2], 1e-12 * scale); // symmetric to round-off
      if (!std::isnan(c.sxx))
        {
          EXPECT_NEAR(s[0] / 1e3, c.sxx, 0.01);
          EXPECT_NEAR(s[3] / 1e3, c.syy, 0.01);
        }
      if (!std::isnan(c.sxy))
        EXPECT_NEAR(s[1] / 1e3, c.sxy, 0.01);
      // Zero interior force under a homogeneous deformation: the family is
      // point-symmetric, so the bond forces cancel to round-off. Scale: one
      // bond's force density ~ sigma / d.
      EXPECT_LT(std::hypot(f[2 * lattice.centre], f[2 * lattice.centre + 1]), 1e-9 * scale / d);
    }
}

TEST(Ospd, WeightedVolumeEqualsBruteForceSum)
{
  // Brute force over all pairs with the influence and partial-volume factors
  // evaluated here; the bond list stores its weights in single precision
  // (relative rounding 6e-8), hence 1e-6.
  const double d = 1e-4;
  Lattice      lattice(15, d, 0.3, 7);
  for (const bool pv : {true, false})
    {
      const auto o     = options(d, 3.5, bonds::Influence::gaussian, pv);
      const auto bonds = bonds::build_bonds(lattice.positions, lattice.volumes, {}, o);
      std::vector<double> m;
      ospd::compute_weighted_volume(bonds, lattice.positions, m);
      const std::size_t n = lattice.volumes.size();
      for (std::size_t i = 0; i < n; i += 7)
        {
          double brute = 0.;
          for (std::size_t j = 0; j < n; ++j)
            {
              if (j == i)
                continue;
              const double r = std::hypot(lattice.positions[2 * j] - lattice.positions[2 * i],
                                          lattice.positions[2 * j + 1] - lattice.positions[2 * i + 1]);
              const double beta = pv ? std::clamp(0.5 + (o.horizon - r) / d, 0., 1.) :
                                       (r < o.horizon ? 1. : 0.);
              brute += std::exp(-r * r / (o.horizon * o.horizon)) * beta * lattice.volumes[j] * r * r;
            }
          EXPECT_NEAR(m[i] / brute, 1., 1e-6) << "particle " << i;
        }
    }
}

TEST(Ospd, NativeFormEqualsLeForm)
{
  // Le's (kappa', alpha, e^d) form with theta_Le = c theta_2 and the native
  // 2D form are the same algebra (THEORY.md sec. 1): forces agree on
  // irregular particles with a random field, in plane strain and plane
  // stress. The kernel reads omega V beta / |xi|^2 from its own
  // single-precision array while this reference divides the single-precision
  // omega V beta by |xi|^2: they differ by the float rounding (6e-8 relative
  // per bond), hence 1e-6 rather than round-off.
  const double d = 1e-4;
  Lattice      lattice(16, d, 0.3, 11);
  const auto   bonds = bonds::build_bonds(lattice.positions, lattice.volumes, {}, options(d));
  std::mt19937_64                        gen(5);
  std::uniform_real_distribution<double> r(-1e-9, 1e-9);
  std::vector<double>                    u(lattice.positions.size());
  for (auto &x : u)
    x = r(gen);
  const auto &x = lattice.positions;
  for (const auto plane : {PlaneCondition::strain, PlaneCondition::stress})
    {
      const ospd::Material material(E, nu, rho, plane);
      ospd::ForceEvaluator forces(bonds, x, material);
      std::vector<double>  f;
      forces.evaluate(u, f);

      const double G = material.shear_modulus(), K = material.bulk_modulus();
      const double c = plane == PlaneCondition::strain ? 1. : (1. - 2. * nu) / (1. - nu);
      const double kappa =
        plane == PlaneCondition::strain ?
          K + G / 9. :
          K + G * (nu + 1.) * (nu + 1.) / (9. * (2. * nu - 1.) * (2. * nu - 1.));
      const std::size_t   n = lattice.volumes.size();
      const auto         &m = forces.weighted_volume();
      std::vector<double> theta(n, 0.), sum_ed(n, 0.);
      auto bond = [&](std::size_t i, std::uint64_t b, double &len, double &e, double &w,
                      double &nx, double &ny) {
        const auto j = bonds.neighbours[b];
        const double dx = x[2 * j] - x[2 * i], dy = x[2 * j + 1] - x[2 * i + 1];
        len = std::hypot(dx, dy);
        nx  = dx / len;
        ny  = dy / len;
        e   = nx * (u[2 * j] - u[2 * i]) + ny * (u[2 * j + 1] - u[2 * i + 1]);
        w   = bonds::bond_weight(bonds.weight_over_length2_of(i, b), dx, dy); // omega V beta
      };
      for (std::size_t i = 0; i < n; ++i)
        for (auto b = bonds.offsets[i]; b < bonds.offsets[i + 1]; ++b)
          {
            double len, e, w, nx, ny;
            bond(i, b, len, e, w, nx, ny);
            theta[i] += 2. * c / m[i] * w * len * e;
          }
      for (std::size_t i = 0; i < n; ++i)
        for (auto b = bonds.offsets[i]; b < bonds.offsets[i + 1]; ++b)
          {
            double len, e, w, nx, ny;
            bond(i, b, len, e, w, nx, ny);
            sum_ed[i] += w * (e - theta[i] * len / 3.) * len;
          }
      auto scalar_t = [&](std::size_t i, double len, double e, double w) {
        const double alpha = 8. * G / m[i];
        const double ed    = e - theta[i] * len / 3.;
        return 2. * c * (kappa * theta[i] - alpha / 3. * sum_ed[i]) * len / m[i] + alpha * ed;
      };
      double max_diff = 0., max_f = 0.;
      for (std::size_t i = 0; i < n; ++i)
        {
          double fx = 0., fy = 0.;
          for (auto b = bonds.offsets[i]; b < bonds.offsets[i + 1]; ++b)
            {
              double len, e, w, nx, ny;
              bond(i, b, len, e, w, nx, ny);
              const auto j = bonds.neighbours[b];
              // t_ji needs j's family: find the reverse bond's weight (same omega beta,
              // V_i instead of V_j; the kernel uses V_j for both: the force density
              // integrates over x' with dV_x').
              const double tij = scalar_t(i, len, e, 1.);
              const double tji = scalar_t(j, len, e, 1.);
              fx += (tij + tji) * w * nx;
              fy += (tij + tji) * w * ny;
            }
          max_diff = std::max({max_diff, std::abs(fx - f[2 * i]), std::abs(fy - f[2 * i + 1])});
          max_f    = std::max({max_f, std::abs(fx), std::abs(fy)});
        }
      EXPECT_LT(max_diff, 1e-6 * max_f);
    }
}

namespace
{
  /**
   * Reference of the crack rule (geometry::crack_separates), written
   * independently: sides from long double cross products, a point on the
   * crack line counting as left (cross > 0), then the parametric
   * intersection of [p, q] with the closed crack [a, b], compared without
   * division. Exact where the coordinates are small multiples of 1/2 (the
   * products are then exact in long double); elsewhere it is used only on
   * generic configurations, far from every tie.
   */
  bool separated_reference(const Point2 &p, const Point2 &q, const Segment2 &crack)
  {
    using L      = long double;
    const L sx   = L(crack.b.x) - crack.a.x, sy = L(crack.b.y) - crack.a.y;
    auto    side = [&](const Point2 &z) {
      const L c = sx * (L(z.y) - crack.a.y) - sy * (L(z.x) - crack.a.x);
      return c < 0 ? -1 : 1;
    };
    if (side(p) == side(q))
      return false;
    const L rx = L(q.x) - p.x, ry = L(q.y) - p.y;
    L       den = rx * sy - ry * sx; // nonzero: q is off the crack line or p is
    L       t   = (L(crack.a.x) - p.x) * sy - (L(crack.a.y) - p.y) * sx; // t den
    L       v   = (L(crack.a.x) - p.x) * ry - (L(crack.a.y) - p.y) * rx; // v den
    if (den < 0)
      {
        den = -den;
        t   = -t;
        v   = -v;
      }
    return t >= 0 && t <= den && v >= 0 && v <= den;
  }

  /**
   * Check build_bonds() against brute force over all pairs with
   * separated_reference(): the kept neighbours and n_cut of every particle.
   * Returns the total number of cut bonds.
   */
  std::size_t check_cut_bonds(const Lattice &lattice, const std::vector<Segment2> &cracks,
                              const bonds::BondOptions &o, const bonds::BondList &bonds)
  {
    const std::size_t n      = lattice.volumes.size();
    const double      cutoff = o.horizon + 0.5 * o.spacing;
    std::size_t       n_cut  = 0;
    for (std::size_t i = 0; i < n; ++i)
      {
        const Point2            xi{lattice.positions[2 * i], lattice.positions[2 * i + 1]};
        std::set<std::uint32_t> expected;
        std::uint32_t           cut = 0;
        for (std::size_t j = 0; j < n; ++j)
          {
            const Point2 xj{lattice.positions[2 * j], lattice.positions[2 * j + 1]};
            const double r = std::hypot(xj.x - xi.x, xj.y - xi.y);
            if (j == i || r >= cutoff)
              continue;
            bool separated = false;
            for (const auto &s : cracks)
              separated = separated || separated_reference(xi, xj, s);
            if (separated)
              ++cut;
            else
              expected.insert(j);
          }
        const std::set<std::uint32_t> got(bonds.neighbours.begin() + bonds.offsets[i],
                                          bonds.neighbours.begin() + bonds.offsets[i + 1]);
        EXPECT_EQ(got, expected) << "particle " << i;
        EXPECT_EQ(bonds.n_cut[i], cut) << "particle " << i;
        if (got != expected || bonds.n_cut[i] != cut)
          return n_cut;
        n_cut += cut;
      }
    return n_cut;
  }
} // namespace

TEST(Bonds, EveryBondCrossingACrackIsCutAndNoOther)
{
  // Reference: brute force over all pairs with an independent
  // implementation of the crack rule (separated_reference). The
  // configuration is generic (jittered lattice): no particle lies on a crack
  // line, so the long double reference is far from every tie.
  const double d = 1e-4;
  Lattice      lattice(30, d, 0.3, 13);
  const std::vector<Segment2> cracks = {{{0.8e-3, 1.1e-3}, {2.2e-3, 1.9e-3}},
                                        {{0.3e-3, 2.5e-3}, {1.4e-3, 2.5e-3 + 1e-9}}};
  const auto o     = options(d, 3.);
  const auto bonds = bonds::build_bonds(lattice.positions, lattice.volumes, cracks, o);
  EXPECT_GT(check_cut_bonds(lattice, cracks, o, bonds), 100u); // the cracks do cut bonds
  const auto damage = bonds::damage(bonds);
  EXPECT_GT(*std::max_element(damage.begin(), damage.end()), 0.3);
}

TEST(Bonds, ParticlesOnACrackLineKeepTheBondsToTheirSide)
{
  // A regular lattice (spacing 1, coordinates k + 1/2, so every cross
  // product is exact and the reference decides the ties exactly) with cracks
  // through lattice points: along the diagonal y = x (particles on it,
  // tips on particles), along the row y = 12.5 (left side: below, since it
  // runs towards -x), and one along the column x = 20.5 ending between
  // particles. Checks: (1) brute force against the reference rule; (2) no
  // particle is isolated; (3) a particle on a crack (inside its segment)
  // keeps every bond to the crack's left side and to the crack line, and
  // loses every bond to the right side that meets the crack (for the
  // particles at a tip, where the crack ends on them, that is every bond to
  // the right side: the crack segment is closed).
  const double d = 1.;
  Lattice      lattice(26, d);
  const std::vector<Segment2> cracks = {{{3.5, 3.5}, {11.5, 11.5}},
                                        {{22.5, 12.5}, {14.5, 12.5}},
                                        {{20.5, 16.}, {20.5, 23.}}};
  const auto o     = options(d, 3.);
  const auto bonds = bonds::build_bonds(lattice.positions, lattice.volumes, cracks, o);
  EXPECT_GT(check_cut_bonds(lattice, cracks, o, bonds), 300u);

  const std::size_t n           = lattice.volumes.size();
  const double      cutoff      = o.horizon + 0.5 * d;
  std::size_t       n_on_crack  = 0;
  for (std::size_t i = 0; i < n; ++i)
    {
      const Point2 xi{lattice.positions[2 * i], lattice.positions[2 * i + 1]};
      ASSERT_GT(bonds.offsets[i + 1], bonds.offsets[i]) << "particle " << i << " isolated";
      for (std::size_t c = 0; c < cracks.size(); ++c)
        {
          const auto &s = cracks[c];
          if (geometry::orientation(s.a, s.b, xi) != 0 ||
              dot(xi - s.a, s.b - s.a) < 0. || dot(xi - s.b, s.a - s.b) < 0.)
            continue; // not on this crack segment
          ++n_on_crack;
          const std::set<std::uint32_t> kept(bonds.neighbours.begin() + bonds.offsets[i],
                                             bonds.neighbours.begin() + bonds.offsets[i + 1]);
          std::size_t n_left = 0, n_right = 0;
          for (std::size_t j = 0; j < n; ++j)
            {
              const Point2 xj{lattice.positions[2 * j], lattice.positions[2 * j + 1]};
              if (j == i || (xj - xi).norm() >= cutoff)
                continue;
              bool other_crack = false; // another crack between them decides otherwise
              for (std::size_t k = 0; k < cracks.size(); ++k)
                other_crack = other_crack ||
                              (k != c && geometry::segments_intersect(xi, xj, cracks[k].a, cracks[k].b));
              if (other_crack)
                continue;
              if (geometry::orientation(s.a, s.b, xj) >= 0)
                {
                  EXPECT_EQ(kept.count(j), 1u) << "particle " << i << " lost its bond to " << j;
                  ++n_left;
                }
              else if (geometry::segments_intersect(xi, xj, s.a, s.b))
                {
                  EXPECT_EQ(kept.count(j), 0u) << "particle " << i << " kept its bond to " << j;
                  ++n_right;
                }
            }
          EXPECT_GT(n_left, 10u);
          EXPECT_GT(n_right, 3u);
        }
    }
  // 9 particles on the diagonal crack (3.5 ... 11.5), 9 on the row crack
  // (x = 14.5 ... 22.5) and 7 on the column crack (y = 16.5 ... 22.5).
  EXPECT_EQ(n_on_crack, 9u + 9u + 7u);
}

TEST(Bonds, BadInput)
{
  Lattice lattice(5, 1e-4);
  auto    o = options(1e-4, 1.);
  EXPECT_THROW(bonds::build_bonds(lattice.positions, lattice.volumes, {}, o), Error);
  EXPECT_THROW(bonds::influence_from_string("cubic"), Error);
  EXPECT_THROW(ospd::Material(E, 0.5, rho, PlaneCondition::strain), Error);
}

TEST(Ospd, PaddedBlocksGiveTheForcesOfTheRowLoops)
{
  // An irregular plate (beta = 0.3) with a crack: most blocks of 8 take the
  // padded layout, slots cut by the crack or beyond the cutoff carrying zero
  // weights. The same bond list moved back to the row layout runs the
  // gathered row loops. The padded loop adds the same terms per particle,
  // the empty slots adding exact zeros, in four partial sums (slot mod 4)
  // where the row loop keeps one, so the two differ by the round-off of
  // the largest terms: 1e-12 of max |f| for ~60 terms. Results for 1 and 2
  // threads are identical.
  const double d = 1e-4;
  Lattice      lattice(48, d, 0.3, 17);
  const std::vector<Segment2> cracks = {{{1.2e-3, 2.0e-3}, {3.4e-3, 2.9e-3}}};
  const auto padded = bonds::build_bonds(lattice.positions, lattice.volumes, cracks, options(d));
  auto       rows   = padded;
  bonds::unpad_blocks(rows);
  ASSERT_EQ(rows.n_padded_blocks(), 0u);
  const std::size_t n = lattice.volumes.size();
  // most blocks are padded, among them blocks with bonds cut by the crack
  EXPECT_GT(padded.n_padded_blocks() * bonds::BondList::block_size, n / 2);
  std::size_t n_cut_in_padded = 0;
  for (std::size_t i = 0; i < n; ++i)
    if (padded.padded_index[i / bonds::BondList::block_size] != bonds::BondList::not_padded)
      n_cut_in_padded += padded.n_cut[i];
  EXPECT_GT(n_cut_in_padded, 100u);
  // the padding rule keeps a padded block within 4 + 36 (11/68) = 9.82 bytes
  // per bond (neighbours, one weight per slot-lane and an offset per slot),
  // and the per-particle arrays add about 16 bytes per particle, some 0.5
  // per bond here
  EXPECT_LE(padded.bytes_per_bond(), 10.4);
  std::cout << "padded bond arrays: " << padded.bytes_per_bond() << " bytes per bond\n";
  for (std::size_t i = 0; i < n; ++i)
    for (auto b = padded.offsets[i]; b < padded.offsets[i + 1]; ++b)
      ASSERT_EQ(padded.weight_over_length2_of(i, b), rows.weight_over_length2_of(i, b));

  std::mt19937_64                        gen(7);
  std::uniform_real_distribution<double> r(-1e-9, 1e-9);
  std::vector<double>                    u(lattice.positions.size());
  for (auto &x : u)
    x = r(gen);
  const ospd::Material material(E, nu, rho, PlaneCondition::strain);
  ospd::ForceEvaluator padded_forces(padded, lattice.positions, material);
  ospd::ForceEvaluator row_forces(rows, lattice.positions, material);
  std::vector<double>  f_padded, f_rows, f_one, f_two;
  padded_forces.evaluate(u, f_padded);
  row_forces.evaluate(u, f_rows);
  EXPECT_LE(relative_max_difference(f_padded, f_rows), 1e-12);
  for (std::size_t i = 0; i < n; ++i)
    EXPECT_EQ(padded_forces.weighted_volume()[i], row_forces.weighted_volume()[i]);

  tbb::task_arena(1).execute([&] { padded_forces.evaluate(u, f_one); });
  tbb::task_arena(2).execute([&] { padded_forces.evaluate(u, f_two); });
  EXPECT_EQ(f_one, f_two);
  EXPECT_EQ(f_one, f_padded);
}

TEST(Ospd, StrainEnergyIsMinusHalfTheForcesWork)
{
  // ForceEvaluator::strain_energy() sums V_i W_i with the W_i whose
  // derivative is the force state (material.h); for the linear model the
  // total is then -1/2 sum_i V_i f_i.u_i exactly. Irregular particles, a
  // crack cutting bonds, a random field, both plane conditions: equal to
  // round-off (1e-12 relative, sums of ~10^5 terms of both signs).
  const double d = 1e-4;
  Lattice      lattice(24, d, 0.3, 17);
  const std::vector<Segment2> cracks = {{{0.7e-3, 1.0e-3}, {1.7e-3, 1.5e-3}}};
  const auto   bonds = bonds::build_bonds(lattice.positions, lattice.volumes, cracks, options(d));
  std::mt19937_64                        gen(23);
  std::uniform_real_distribution<double> r(-1e-9, 1e-9);
  std::vector<double>                    u(lattice.positions.size());
  for (auto &x : u)
    x = r(gen);
  std::vector<std::uint32_t> all(lattice.volumes.size());
  for (std::size_t i = 0; i < all.size(); ++i)
    all[i] = std::uint32_t(i);
  for (const auto plane : {PlaneCondition::strain, PlaneCondition::stress})
    {
      const ospd::Material material(E, nu, rho, plane);
      ospd::ForceEvaluator forces(bonds, lattice.positions, material);
      std::vector<double>  f;
      forces.evaluate(u, f);
      double work = 0.;
      for (std::size_t k = 0; k < u.size(); ++k)
        work -= 0.5 * lattice.volumes[k / 2] * f[k] * u[k];
      const double energy = forces.strain_energy(u, lattice.volumes, all);
      EXPECT_GT(energy, 0.);
      EXPECT_NEAR(energy / work, 1., 1e-12);
      // the energy of a part is the sum over its particles
      const std::vector<std::uint32_t> half(all.begin(), all.begin() + all.size() / 2),
        rest(all.begin() + all.size() / 2, all.end());
      EXPECT_NEAR((forces.strain_energy(u, lattice.volumes, half) +
                   forces.strain_energy(u, lattice.volumes, rest)) / energy, 1., 1e-13);
    }
}

TEST(Ospd, InteriorAndMixedLatticeBlocksGiveTheForcesOfTheLatticeLoops)
{
  // A regular lattice with a crack. Interior blocks (every neighbour a
  // stencil particle) take the linear form of the passes (sums of c xi u_j
  // and c/|xi|^2 xi (x) xi u_j, the terms in u_i and a_i cancelling by the
  // stencil's symmetry); blocks mixing stencil and other particles take the
  // padded layout. The reference is the same list with neither: interior
  // blocks cleared (the contiguous lattice loop, with differences u_j -
  // u_i) and every block unpadded (the row loops). Same weights, other sums:
  //  - a random field: the terms do not cancel, so the two agree to the
  //    round-off of ~60 terms of up to max |f| (60 x 1.1e-16 = 7e-15):
  //    1e-13 of max |f| (measured 1.6e-15);
  //  - a translation of 1e-6 m plus a strain of 1e-4 and noise: the linear
  //    form cancels u_i's share, which multiplies the round-off by |u| / |du|
  //    over a bond (about 40 here): 1e-12 of max |f| (measured 1.9e-14).
  const double d = 1e-4;
  Lattice      lattice(48, d);
  const std::vector<Segment2> cracks = {{{1.2e-3, 2.0e-3}, {3.4e-3, 2.9e-3}}};
  auto         bonds = bonds::build_bonds(lattice.positions, lattice.volumes, cracks, options(d));
  const std::size_t  n = lattice.volumes.size();
  const unsigned int B = bonds::BondList::block_size;

  const auto check = [&](const bonds::BondList &list, const std::string &what) {
    SCOPED_TRACE(what);
    // every interior block is contiguous, and its neighbours are stencil particles
    std::size_t n_interior = 0, n_mixed_padded = 0;
    for (std::size_t block = 0; block < list.interior_block.size(); ++block)
      {
        if (list.padded_index[block] != bonds::BondList::not_padded)
          for (std::size_t i = block * B; i < (block + 1) * B; ++i)
            n_mixed_padded += list.on_stencil[i];
        if (!list.interior_block[block])
          continue;
        ++n_interior;
        EXPECT_TRUE(list.contiguous_block[block]);
        for (std::size_t i = block * B; i < (block + 1) * B; ++i)
          for (auto b = list.offsets[i]; b < list.offsets[i + 1]; ++b)
            ASSERT_TRUE(list.on_stencil[list.neighbours[b]]) << "block " << block;
      }
    EXPECT_GT(n_interior, 20u);
    EXPECT_GT(n_mixed_padded, 50u);

    auto reference = list;
    std::fill(reference.interior_block.begin(), reference.interior_block.end(), 0);
    bonds::unpad_blocks(reference);
    const ospd::Material material(E, nu, rho, PlaneCondition::strain);
    ospd::ForceEvaluator forces(list, lattice.positions, material);
    ospd::ForceEvaluator reference_forces(reference, lattice.positions, material);

    std::mt19937_64                        gen(29);
    std::uniform_real_distribution<double> r(-1., 1.);
    std::vector<double>                    random(2 * n), smooth(2 * n);
    for (std::size_t i = 0; i < n; ++i)
      {
        const double x = lattice.positions[2 * i], y = lattice.positions[2 * i + 1];
        random[2 * i]     = 1e-9 * r(gen);
        random[2 * i + 1] = 1e-9 * r(gen);
        smooth[2 * i]     = 1e-6 + 1e-4 * x + 1e-11 * r(gen);
        smooth[2 * i + 1] = -0.5e-6 + 0.3e-4 * y + 1e-11 * r(gen);
      }
    for (const auto &[u, tolerance] :
         {std::pair{random, 1e-13}, std::pair{smooth, 1e-12}})
      {
        std::vector<double> f, f_reference, f_one, f_two;
        forces.evaluate(u, f);
        reference_forces.evaluate(u, f_reference);
        EXPECT_LE(relative_max_difference(f, f_reference), tolerance);
        for (std::size_t i = 0; i < n; ++i)
          EXPECT_NEAR(forces.dilatation()[i], reference_forces.dilatation()[i],
                      tolerance * 1e-4 + 1e-12 * std::abs(reference_forces.dilatation()[i]));
        tbb::task_arena(1).execute([&] { forces.evaluate(u, f_one); });
        tbb::task_arena(2).execute([&] { forces.evaluate(u, f_two); });
        EXPECT_EQ(f_one, f_two);
        EXPECT_EQ(f_one, f);
      }
  };
  check(bonds, "as built");

  // Blocks taken off the stencil (as bond failure and prescribed growth do)
  // take their neighbours' blocks out of the interior ones.
  std::vector<std::size_t> leaving;
  for (std::size_t row = 20; row < 24; ++row)
    leaving.push_back(row * 48 / B + 3);
  bonds::take_off_stencil(bonds, leaving);
  bonds::unpad_blocks(bonds);
  bonds::pad_blocks(bonds, n);
  for (const auto block : leaving)
    for (std::size_t i = block * B; i < (block + 1) * B; ++i)
      {
        EXPECT_FALSE(bonds.on_stencil[i]);
        for (auto b = bonds.offsets[i]; b < bonds.offsets[i + 1]; ++b)
          EXPECT_FALSE(bonds.interior_block[bonds.neighbours[b] / B]);
      }
  check(bonds, "after take_off_stencil");
}
