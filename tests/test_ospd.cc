// Identities of the OSPD bond kernels and of the bond list (THEORY.md sec. 1).
#include <peridsif/base/exceptions.h>
#include <peridsif/bonds/bond_list.h>
#include <peridsif/geometry/domain.h>
#include <peridsif/ospd/kernels.h>

#include <gtest/gtest.h>

#include <cmath>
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
        w   = bonds.weight[b]; // omega V beta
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

TEST(Bonds, EveryBondCrossingACrackIsCutAndNoOther)
{
  // Reference: brute force over all pairs with an independent crossing test
  // in long double (parametric intersection, strict interior crossings; the
  // configuration is generic, no particle lies on a crack line).
  const double d = 1e-4;
  Lattice      lattice(30, d, 0.3, 13);
  const std::vector<Segment2> cracks = {{{0.8e-3, 1.1e-3}, {2.2e-3, 1.9e-3}},
                                        {{0.3e-3, 2.5e-3}, {1.4e-3, 2.5e-3 + 1e-9}}};
  const auto o     = options(d, 3.);
  const auto bonds = bonds::build_bonds(lattice.positions, lattice.volumes, cracks, o);
  auto crosses = [&](std::size_t i, std::size_t j) {
    for (const auto &s : cracks)
      {
        using L = long double;
        const L px = lattice.positions[2 * i], py = lattice.positions[2 * i + 1];
        const L rx = L(lattice.positions[2 * j]) - px, ry = L(lattice.positions[2 * j + 1]) - py;
        const L sx = L(s.b.x) - s.a.x, sy = L(s.b.y) - s.a.y;
        const L den = rx * sy - ry * sx;
        if (den == 0)
          continue;
        const L t = ((L(s.a.x) - px) * sy - (L(s.a.y) - py) * sx) / den;
        const L v = ((L(s.a.x) - px) * ry - (L(s.a.y) - py) * rx) / den;
        if (t >= 0 && t <= 1 && v >= 0 && v <= 1)
          return true;
      }
    return false;
  };
  const std::size_t n      = lattice.volumes.size();
  const double      cutoff = o.horizon + 0.5 * d;
  std::size_t       n_cut  = 0;
  for (std::size_t i = 0; i < n; ++i)
    {
      std::set<std::uint32_t> expected;
      std::uint32_t           cut = 0;
      for (std::size_t j = 0; j < n; ++j)
        {
          const double r = std::hypot(lattice.positions[2 * j] - lattice.positions[2 * i],
                                      lattice.positions[2 * j + 1] - lattice.positions[2 * i + 1]);
          if (j == i || r >= cutoff)
            continue;
          if (crosses(i, j))
            ++cut;
          else
            expected.insert(j);
        }
      const std::set<std::uint32_t> got(bonds.neighbours.begin() + bonds.offsets[i],
                                        bonds.neighbours.begin() + bonds.offsets[i + 1]);
      ASSERT_EQ(got, expected) << "particle " << i;
      ASSERT_EQ(bonds.n_cut[i], cut) << "particle " << i;
      n_cut += cut;
    }
  EXPECT_GT(n_cut, 100u); // the cracks do cut bonds
  const auto damage = bonds::damage(bonds);
  EXPECT_GT(*std::max_element(damage.begin(), damage.end()), 0.3);
}

TEST(Bonds, BadInput)
{
  Lattice lattice(5, 1e-4);
  auto    o = options(1e-4, 1.);
  EXPECT_THROW(bonds::build_bonds(lattice.positions, lattice.volumes, {}, o), Error);
  EXPECT_THROW(bonds::influence_from_string("cubic"), Error);
  EXPECT_THROW(ospd::Material(E, 0.5, rho, PlaneCondition::strain), Error);
}
