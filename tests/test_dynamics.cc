// Dynamics of the particle model: wave speed, energy, stability, dynamic
// relaxation (THEORY.md sec. 1 and 4).
#include <peridsif/base/exceptions.h>
#include <peridsif/bonds/bond_list.h>
#include <peridsif/dynamics/boundary_conditions.h>
#include <peridsif/dynamics/integrator.h>
#include <peridsif/geometry/domain.h>
#include <peridsif/ospd/kernels.h>
#include <peridsif/particles/seeding.h>

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

using namespace peridsif;

namespace
{
  /// A rectangle [0, L] x [0, H] with its four edges named.
  geometry::Domain rectangle(double L, double H)
  {
    geometry::Domain domain;
    domain.rings = {{{0., 0.}, {L, 0.}, {L, H}, {0., H}}};
    domain.edges["bottom"] = {{{0., 0.}, {L, 0.}}};
    domain.edges["right"]  = {{{L, 0.}, {L, H}}};
    domain.edges["top"]    = {{{L, H}, {0., H}}};
    domain.edges["left"]   = {{{0., H}, {0., 0.}}};
    return domain;
  }

  /// Particles, bonds and force evaluator of a plate.
  struct Plate
  {
    std::vector<double>                   positions, volumes;
    bonds::BondList                       bonds;
    ospd::Material                        material;
    std::unique_ptr<ospd::ForceEvaluator> forces;
    double                                d, horizon;

    Plate(const geometry::Domain &domain, double spacing, PlaneCondition plane = PlaneCondition::strain,
          particles::Arrangement arrangement = particles::Arrangement::regular)
      : material(199.992e9, 0.3, 5000., plane)
      , d(spacing)
      , horizon(4. * spacing)
    {
      particles::SeedOptions o;
      o.spacing     = d;
      o.arrangement = arrangement;
      const auto set = particles::seed_particles(domain, o);
      for (std::size_t i = 0; i < set.size(); ++i)
        {
          positions.push_back(set.x[i]);
          positions.push_back(set.y[i]);
          volumes.push_back(set.volume[i]);
        }
      bonds::BondOptions b;
      b.spacing = d;
      b.horizon = horizon;
      bonds     = bonds::build_bonds(positions, volumes, {}, b);
      forces    = std::make_unique<ospd::ForceEvaluator>(bonds, positions, material);
    }
    std::size_t size() const { return volumes.size(); }
  };
} // namespace

TEST(Dynamics, PWaveFrontArrivesAtDilatationalSpeed)
{
  // A step traction on the left edge of a 20 x 20 mm plate sends a plane
  // P-wave along the centre line; the particle velocity behind the front is
  // v0 = sigma / (rho c_d). The front's arrival at two stations (half of v0,
  // interpolated between steps) gives its speed, free of the start-up delay.
  // Tolerance 2 %: the model's long-wave speed is c_d up to the lattice error
  // of its stiffness (< 0.5 %), the front is smeared by dispersion over a few
  // spacings, and the side edges' release waves reach the centre line later.
  const double     L = 0.02, H = 0.02, d = 1e-4;
  const auto       domain = rectangle(L, H);
  Plate            plate(domain, d);
  parameters::Loads loads;
  const double      sigma = 1e6;
  loads.tractions         = {{"left", sigma, 0.}};
  const auto bc = dynamics::make_boundary_conditions(domain, plate.positions, plate.volumes, d,
                                                     plate.horizon, loads);
  const double lambda = dynamics::estimate_max_eigenvalue(*plate.forces, plate.material.density, bc.fixed);
  const double dt     = 0.7 * dynamics::critical_time_step(lambda);
  dynamics::CentralDifference integrator(*plate.forces, bc, plate.volumes, plate.material.density, dt,
                                         [](double) { return 1.; });
  const double c_d = plate.material.dilatational_wave_speed();
  EXPECT_NEAR(c_d, 7337.8, 0.1); // THEORY.md sec. 4

  // Stations: the particles nearest (x, H/2) for two x.
  auto nearest = [&](double x, double y) {
    std::size_t best = 0;
    double      dmin = 1e300;
    for (std::size_t i = 0; i < plate.size(); ++i)
      {
        const double r = std::hypot(plate.positions[2 * i] - x, plate.positions[2 * i + 1] - y);
        if (r < dmin)
          dmin = r, best = i;
      }
    return best;
  };
  const std::size_t s1 = nearest(0.005, H / 2), s2 = nearest(0.013, H / 2);
  const double      v0 = sigma / (plate.material.density * c_d);
  dynamics::State   state;
  integrator.initialize(state);
  double t1 = -1., t2 = -1., v1_old = 0., v2_old = 0.;
  while (state.time < 2.4e-6 && (t1 < 0. || t2 < 0.))
    {
      integrator.step(state);
      const double v1 = state.velocity[2 * s1], v2 = state.velocity[2 * s2];
      if (t1 < 0. && v1 >= 0.5 * v0)
        t1 = state.time - dt * (v1 - 0.5 * v0) / (v1 - v1_old);
      if (t2 < 0. && v2 >= 0.5 * v0)
        t2 = state.time - dt * (v2 - 0.5 * v0) / (v2 - v2_old);
      v1_old = v1;
      v2_old = v2;
    }
  ASSERT_GT(t1, 0.);
  ASSERT_GT(t2, 0.);
  const double speed = (plate.positions[2 * s2] - plate.positions[2 * s1]) / (t2 - t1);
  std::cout << "P-wave front speed " << speed << " m/s, c_d = " << c_d << " m/s" << std::endl;
  EXPECT_NEAR(speed / c_d, 1., 0.02);
}

TEST(Dynamics, FreeVibrationConservesEnergy)
{
  // No load, no constraint, a smooth initial displacement, dt = 0.7 x the
  // estimated critical step, 1000 steps.
  // (1) The physical energy E = K + U oscillates by O((omega dt)^2) in the
  //     modes the initial field excites (measured: 3.7 %, 0.95 %, 0.23 % at
  //     0.7, 0.35, 0.175 x dt_crit: the dt^2 scaling of an oscillation, not a
  //     drift). Its drift, the change of its mean over the first and the last
  //     100 steps, must stay below 0.5 %.
  // (2) For a linear model the central-difference scheme conserves exactly
  //     E* = 1/2 rho V v^{n-1/2} . v^{n+1/2} + U: it holds to round-off only if
  //     the force operator is symmetric, as it must be for a model derived from
  //     an energy (tolerance 1e-9: accumulated round-off over 1000 steps).
  const double d      = 2e-4;
  const auto   domain = rectangle(6e-3, 6e-3);
  Plate        plate(domain, d, PlaneCondition::stress);
  dynamics::BoundaryConditions bc;
  bc.body_force.assign(2 * plate.size(), 0.);
  bc.fixed.assign(2 * plate.size(), 0);
  const double lambda = dynamics::estimate_max_eigenvalue(*plate.forces, plate.material.density, bc.fixed);
  const double dt     = 0.7 * dynamics::critical_time_step(lambda);
  dynamics::CentralDifference integrator(*plate.forces, bc, plate.volumes, plate.material.density, dt,
                                         [](double) { return 0.; });
  dynamics::State state;
  state.displacement.resize(2 * plate.size());
  for (std::size_t i = 0; i < plate.size(); ++i)
    {
      const double x = plate.positions[2 * i] / 6e-3, y = plate.positions[2 * i + 1] / 6e-3;
      state.displacement[2 * i]     = 1e-7 * std::sin(M_PI * x) * std::cos(2 * M_PI * y);
      state.displacement[2 * i + 1] = 1e-7 * std::cos(M_PI * x) * std::sin(M_PI * y);
    }
  integrator.initialize(state);
  auto invariant = [&]() {
    const auto e  = integrator.energy(state);
    double     ka = 0.;
    for (std::size_t k = 0; k < state.acceleration.size(); ++k)
      ka += plate.volumes[k / 2] * state.acceleration[k] * state.acceleration[k];
    return e.total() - 0.5 * plate.material.density * 0.25 * dt * dt * ka;
  };
  const double e0 = integrator.energy(state).total(), star0 = invariant();
  double       first = 0., last = 0., excursion = 0., star_error = 0.;
  for (int s = 0; s < 1000; ++s)
    {
      integrator.step(state);
      const double e = integrator.energy(state).total();
      if (s < 100)
        first += e / 100.;
      if (s >= 900)
        last += e / 100.;
      excursion  = std::max(excursion, std::abs(e / e0 - 1.));
      star_error = std::max(star_error, std::abs(invariant() / star0 - 1.));
    }
  std::cout << "free vibration over 1000 steps: energy oscillation " << excursion << ", drift of the mean "
            << std::abs(last / first - 1.) << ", discrete invariant error " << star_error << std::endl;
  EXPECT_GT(e0, 0.);
  EXPECT_LT(std::abs(last / first - 1.), 5e-3);
  EXPECT_LT(star_error, 1e-9);
}

TEST(Dynamics, EstimatedStepIsStableAndAboveCriticalIsDetected)
{
  // The power-iteration estimate of lambda_max: for an interior lattice with
  // delta = 4d, Gaussian influence and partial volumes the von Neumann
  // analysis gives dt_crit = 2.93 d / c_d (THEORY.md); a plate's edge
  // particles may lower it a little, and the Rayleigh quotient approaches
  // from below (raising the estimate), so we expect the estimate within
  // [0.8, 1.03] x 2.93 d / c_d. A run at the estimated step (safety 0.95)
  // with random initial displacements (all modes excited) stays stable over
  // 3000 steps; one at 1.2 x the estimate is stopped as unstable.
  const double d      = 1e-4;
  const auto   domain = rectangle(4e-3, 4e-3);
  for (const auto arrangement : {particles::Arrangement::regular, particles::Arrangement::irregular})
    {
      Plate                        plate(domain, d, PlaneCondition::strain, arrangement);
      dynamics::BoundaryConditions bc;
      bc.body_force.assign(2 * plate.size(), 0.);
      bc.fixed.assign(2 * plate.size(), 0);
      const double lambda =
        dynamics::estimate_max_eigenvalue(*plate.forces, plate.material.density, bc.fixed);
      const double dt_crit = dynamics::critical_time_step(lambda);
      const double ratio   = dt_crit / (2.93 * d / plate.material.dilatational_wave_speed());
      std::cout << "estimated critical step = " << ratio << " x 2.93 d/c_d" << std::endl;
      if (arrangement == particles::Arrangement::regular)
        {
          EXPECT_GT(ratio, 0.8);
          EXPECT_LT(ratio, 1.03);
        }
      auto run = [&](double dt, int steps) {
        dynamics::CentralDifference integrator(*plate.forces, bc, plate.volumes,
                                               plate.material.density, dt, [](double) { return 0.; });
        dynamics::State               state;
        std::mt19937_64               gen(1);
        std::uniform_real_distribution<double> r(-1e-9, 1e-9);
        state.displacement.resize(2 * plate.size());
        for (auto &u : state.displacement)
          u = r(gen);
        integrator.initialize(state);
        for (int s = 0; s < steps; ++s)
          integrator.step(state);
      };
      EXPECT_NO_THROW(run(0.95 * dt_crit, 3000));
      EXPECT_THROW(run(1.2 * dt_crit, 3000), InstabilityError);
    }
}

TEST(Dynamics, DynamicRelaxationReachesUniformTension)
{
  // A 10 x 10 mm plate, rollers (u_y = 0 on the bottom row, u_x = 0 on the
  // left column), sigma = 1 MPa on the top: the static solution is uniform
  // uniaxial tension, plane strain: eps_yy = (1 - nu^2) sigma / E,
  // eps_xx = -nu (1 + nu) sigma / E. Measured from displacement differences
  // between interior particles more than 3 horizons from every edge.
  // Tolerance 1 %. The lattice error of the interior stiffness is < 0.1 %
  // (test_ospd), but the PD skin effect stiffens the particle layers along
  // the free side edges, which then carry more than their share of the load
  // and leave the interior slightly under-strained, by O(delta / L):
  // measured 2.2 % at L = 10 delta, 1.4 % at 20 delta and 0.86 % at the
  // L = 40 delta used here.
  const double d = 2.5e-4, L = 4e-2;
  const auto   domain = rectangle(L, L);
  Plate        plate(domain, d);
  parameters::Loads loads;
  const double      sigma = 1e6;
  loads.tractions         = {{"top", 0., sigma}};
  loads.fixed_y_edges     = {"bottom"};
  loads.fixed_x_edges     = {"left"};
  loads.constraint_layer  = 0.25; // one particle row
  const auto bc = dynamics::make_boundary_conditions(domain, plate.positions, plate.volumes, d,
                                                     plate.horizon, loads);
  const double lambda = dynamics::estimate_max_eigenvalue(*plate.forces, plate.material.density, bc.fixed);
  std::vector<double> u;
  const auto result = dynamics::dynamic_relaxation(*plate.forces, bc, plate.material.density, lambda,
                                                   1e-10, 200000, u);
  std::cout << "dynamic relaxation: " << result.iterations << " steps, residual " << result.residual
            << std::endl;
  // least-squares fit of u over the interior particles: u_x = a x + ..., u_y = b y + ...
  double sxx = 0., sx = 0., sxu = 0., su = 0., syy = 0., sy = 0., syv = 0., sv = 0., n = 0.;
  const double margin = 3. * plate.horizon;
  for (std::size_t i = 0; i < plate.size(); ++i)
    {
      const double x = plate.positions[2 * i], y = plate.positions[2 * i + 1];
      if (x < margin || x > L - margin || y < margin || y > L - margin)
        continue;
      sxx += x * x, sx += x, sxu += x * u[2 * i], su += u[2 * i];
      syy += y * y, sy += y, syv += y * u[2 * i + 1], sv += u[2 * i + 1];
      n += 1.;
    }
  const double exx = (n * sxu - sx * su) / (n * sxx - sx * sx);
  const double eyy = (n * syv - sy * sv) / (n * syy - sy * sy);
  const double E = plate.material.youngs_modulus, nu = plate.material.poissons_ratio;
  std::cout << "eps_yy = " << eyy << " (Hooke " << (1 - nu * nu) * sigma / E << "), eps_xx = " << exx
            << " (Hooke " << -nu * (1 + nu) * sigma / E << ")" << std::endl;
  EXPECT_NEAR(eyy / ((1 - nu * nu) * sigma / E), 1., 0.01);
  EXPECT_NEAR(exx / (-nu * (1 + nu) * sigma / E), 1., 0.01);
}

TEST(Dynamics, BoundaryConditionErrors)
{
  const auto        domain = rectangle(1e-3, 1e-3);
  Plate             plate(domain, 1e-4);
  parameters::Loads loads;
  loads.tractions = {{"nowhere", 0., 1.}};
  EXPECT_THROW(dynamics::make_boundary_conditions(domain, plate.positions, plate.volumes, 1e-4,
                                                  4e-4, loads),
               Error);
  loads.tractions     = {};
  loads.clamped_edges = {"missing"};
  EXPECT_THROW(dynamics::make_boundary_conditions(domain, plate.positions, plate.volumes, 1e-4,
                                                  4e-4, loads),
               Error);
}

TEST(Dynamics, StepLoadKeepsTheEnergyBalanceToRoundOff)
{
  // A step load on one edge, the other fixed: kinetic + strain energy
  // against the work of the load. The plain energy at whole steps misses the
  // scheme's invariant by (dt^2/8) rho V |a|^2, most of all at t = 0 where a
  // step load accelerates the loaded particles only; Energy::balance_error()
  // uses the invariant (with its initial value), which the scheme keeps
  // exactly for the linear model: round-off (1e-10 over 300 steps). The
  // plain energy misses the work by up to 16 % here (checked > 0.1 %, so that
  // the test tells the two apart).
  const double d      = 2e-4;
  const auto   domain = rectangle(4e-3, 8e-3);
  Plate        plate(domain, d);
  const auto bc = [&] {
    dynamics::BoundaryConditions b;
    b.body_force.assign(2 * plate.size(), 0.);
    b.fixed.assign(2 * plate.size(), 0);
    for (std::size_t i = 0; i < plate.size(); ++i)
      {
        const double y = plate.positions[2 * i + 1];
        if (y > 8e-3 - d)
          b.body_force[2 * i + 1] = 1e6 / d; // 1 MPa over one particle row
        if (y < d)
          b.fixed[2 * i] = b.fixed[2 * i + 1] = 1;
      }
    return b;
  }();
  const double lambda = dynamics::estimate_max_eigenvalue(*plate.forces, plate.material.density, bc.fixed);
  const double dt     = 0.7 * dynamics::critical_time_step(lambda);
  dynamics::CentralDifference integrator(*plate.forces, bc, plate.volumes, plate.material.density, dt,
                                         [](double) { return 1.; });
  dynamics::State state;
  integrator.initialize(state);
  double worst = 0., worst_plain = 0.;
  for (int s = 0; s < 300; ++s)
    {
      integrator.step(state);
      const auto e = integrator.energy(state);
      worst        = std::max(worst, std::abs(e.balance_error()));
      worst_plain  = std::max(worst_plain, std::abs(e.total() / e.external_work - 1.));
    }
  std::cout << "step load over 300 steps: balance error " << worst << " (plain energy " << worst_plain
            << ")" << std::endl;
  EXPECT_GT(integrator.energy(state).external_work, 0.);
  EXPECT_LT(worst, 1e-10);
  EXPECT_GT(worst_plain, 1e-3);
}

TEST(Dynamics, NonFiniteValueStopsTheRunAtItsStep)
{
  // A NaN must not spread silently: the step that produces one throws
  // InstabilityError naming that step (the check is every step, not every
  // check_interval).
  const double d      = 2e-4;
  const auto   domain = rectangle(2e-3, 2e-3);
  Plate        plate(domain, d);
  dynamics::BoundaryConditions bc;
  bc.body_force.assign(2 * plate.size(), 0.);
  bc.fixed.assign(2 * plate.size(), 0);
  const double lambda = dynamics::estimate_max_eigenvalue(*plate.forces, plate.material.density, bc.fixed);
  dynamics::CentralDifference integrator(*plate.forces, bc, plate.volumes, plate.material.density,
                                         0.5 * dynamics::critical_time_step(lambda),
                                         [](double) { return 0.; });
  integrator.check_interval = 1000;
  dynamics::State state;
  integrator.initialize(state);
  for (int s = 0; s < 3; ++s)
    integrator.step(state);
  state.velocity[7] = std::numeric_limits<double>::quiet_NaN();
  try
    {
      integrator.step(state);
      FAIL() << "a NaN velocity went through a step";
    }
  catch (const InstabilityError &e)
    {
      EXPECT_NE(std::string(e.what()).find("step 4 "), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("not finite"), std::string::npos) << e.what();
    }
}
