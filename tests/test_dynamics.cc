// Dynamics of the particle model: wave speed, energy, stability, dynamic
// relaxation (THEORY.md sec. 1 and 4).
#include <peridsif/base/exceptions.h>
#include <peridsif/bonds/bond_list.h>
#include <peridsif/dynamics/boundary_conditions.h>
#include <peridsif/dynamics/integrator.h>
#include <peridsif/geometry/domain.h>
#include <peridsif/ospd/kernels.h>
#include <peridsif/particles/seeding.h>

#include <deal.II/base/parameter_handler.h>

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

namespace
{
  /// G(t) of the velocity ramp of duration T, written out independently of
  /// VelocityHistory: t^2 / (2T) on the ramp, t - T/2 after it.
  double ramp_integral(const double t, const double T)
  {
    return t < T ? 0.5 * t * t / T : t - 0.5 * T;
  }
} // namespace

TEST(Dynamics, DrivenEdgeFollowsItsVelocityAndKeepsTheEnergyBalance)
{
  // The left edge of a 4 x 4 mm plate driven at v0 in x (y free), with the
  // ramp (T = 1 us, its kink inside a step) and with the step. The driven
  // components are set to v0 G(t) at every step, not accumulated: they must
  // equal v0 G(t) to round-off of G itself (tolerance 1e-14 relative), and
  // v0 g(t) at whole steps. The work of the driving force F = V (rho a_h - f)
  // closes the balance of the scheme's invariant exactly for the linear
  // model, the step's impulse included: balance_error() within the 1e-10 of
  // the step-load test (round-off over 300 steps).
  const double d      = 2e-4;
  const auto   domain = rectangle(4e-3, 4e-3);
  Plate        plate(domain, d);
  const double v0 = 16.5, T = 1e-6;
  for (const std::string history : {"ramp", "step"})
    {
      parameters::Loads loads;
      loads.tractions              = {};
      loads.velocities             = {{"left", true, false, v0, 0.}};
      loads.velocity_time_function = history;
      loads.velocity_ramp_time     = history == "ramp" ? T : 0.;
      const auto bc = dynamics::make_boundary_conditions(domain, plate.positions, plate.volumes, d,
                                                         plate.horizon, loads);
      // one horizon of columns: x < 4d, 4 of the 20 columns
      EXPECT_EQ(bc.n_driven, 4u * 20u);
      EXPECT_EQ(bc.n_constrained, bc.n_driven);
      std::size_t n_flags = 0;
      for (std::size_t i = 0; i < plate.size(); ++i)
        {
          EXPECT_EQ(bc.driven[2 * i + 1], 0);
          if (bc.driven[2 * i])
            {
              ++n_flags;
              EXPECT_EQ(bc.fixed[2 * i], 1);
              EXPECT_EQ(bc.driven_velocity[2 * i], v0);
              EXPECT_LT(plate.positions[2 * i], plate.horizon);
            }
        }
      EXPECT_EQ(n_flags, bc.n_driven);
      const double lambda =
        dynamics::estimate_max_eigenvalue(*plate.forces, plate.material.density, bc.fixed);
      const double dt = 0.7 * dynamics::critical_time_step(lambda);
      dynamics::CentralDifference integrator(*plate.forces, bc, plate.volumes,
                                             plate.material.density, dt, [](double) { return 1.; });
      dynamics::State state;
      integrator.initialize(state);
      double worst_u = 0., worst_v = 0., worst_balance = 0.;
      for (int s = 0; s < 300; ++s)
        {
          integrator.step(state);
          const double t = state.time;
          const double G = history == "ramp" ? ramp_integral(t, T) : t;
          const double g = history == "ramp" ? std::min(1., t / T) : 1.;
          for (std::size_t i = 0; i < plate.size(); ++i)
            if (bc.driven[2 * i])
              {
                worst_u = std::max(worst_u, std::abs(state.displacement[2 * i] / (v0 * G) - 1.));
                worst_v = std::max(worst_v, std::abs(state.velocity[2 * i] / (v0 * g) - 1.));
              }
          worst_balance = std::max(worst_balance, std::abs(integrator.energy(state).balance_error()));
        }
      const auto e = integrator.energy(state);
      std::cout << history << " velocity over 300 steps (t = " << state.time
                << " s): displacement error " << worst_u << ", velocity error " << worst_v
                << ", work " << e.external_work << " J/m, balance error " << worst_balance
                << std::endl;
      EXPECT_GT(state.time, 1.5 * T);
      EXPECT_GT(e.external_work, 0.);
      EXPECT_LT(worst_u, 1e-14);
      EXPECT_LT(worst_v, 1e-14);
      EXPECT_LT(worst_balance, 1e-10);
    }
}

TEST(Dynamics, DrivenEdgeSendsThePlaneWaveOfItsVelocity)
{
  // The left edge of a 60 x 12 mm strip driven at v0 = 16.5 m/s in x (ramp
  // T = 0.5 us, short against the 8 us transit), rollers (u_y = 0 over one
  // horizon) on the long sides: in the continuum a plane wave of uniaxial
  // strain, with sigma_xx = -rho c_d v0 and v_x = v0 behind its front (c_d
  // the plane-strain dilatational speed). At t = 6 us the full-level region
  // reaches x = c_d (t - T) = 40 mm; averaged over 8 < x < 28 mm (past the
  // driven layer and the ramp, behind the front's dispersive smear) and
  // the middle 4 mm of the strip (two horizons from the roller layers).
  // Tolerance 3 %: the interior's long-wave stiffness is c_d^2 rho up to the
  // lattice error (< 0.5 %); the ringing that the lattice's dispersion
  // leaves behind the front averages out over the window but not fully; the
  // softer PD skin layers along the rollers (the skin effect, fewer bonds)
  // carry the wave a little slower and pull on the middle through shear.
  const double L = 0.06, H = 0.012, d = 2e-4;
  const auto   domain = rectangle(L, H);
  Plate        plate(domain, d);
  const double v0 = 16.5, T = 0.5e-6;
  parameters::Loads loads;
  loads.tractions              = {};
  loads.velocities             = {{"left", true, false, v0, 0.}};
  loads.velocity_time_function = "ramp";
  loads.velocity_ramp_time     = T;
  loads.fixed_y_edges          = {"top", "bottom"};
  const auto bc = dynamics::make_boundary_conditions(domain, plate.positions, plate.volumes, d,
                                                     plate.horizon, loads);
  const double lambda =
    dynamics::estimate_max_eigenvalue(*plate.forces, plate.material.density, bc.fixed);
  const double dt = 0.7 * dynamics::critical_time_step(lambda);
  dynamics::CentralDifference integrator(*plate.forces, bc, plate.volumes, plate.material.density,
                                         dt, [](double) { return 1.; });
  dynamics::State state;
  integrator.initialize(state);
  while (state.time < 6e-6)
    integrator.step(state);
  std::vector<double> stress;
  plate.forces->collapsed_stress(state.displacement, stress);
  double sxx = 0., vx = 0., n = 0.;
  for (std::size_t i = 0; i < plate.size(); ++i)
    {
      const double x = plate.positions[2 * i], y = plate.positions[2 * i + 1];
      if (x < 0.008 || x > 0.028 || std::abs(y - 0.5 * H) > 0.002)
        continue;
      sxx += stress[4 * i];
      vx += state.velocity[2 * i];
      n += 1.;
    }
  sxx /= n;
  vx /= n;
  const double rho = plate.material.density, c_d = plate.material.dilatational_wave_speed();
  const auto   e   = integrator.energy(state);
  std::cout << "plane wave of a driven edge at t = " << state.time << " s: sigma_xx = " << sxx
            << " Pa (-rho c_d v0 = " << -rho * c_d * v0 << "), v_x = " << vx << " m/s (v0 = " << v0
            << "), over " << n << " particles; balance error " << e.balance_error() << std::endl;
  EXPECT_NEAR(sxx / (-rho * c_d * v0), 1., 0.03);
  EXPECT_NEAR(vx / v0, 1., 0.03);
  EXPECT_LT(std::abs(e.balance_error()), 1e-10);
}

TEST(Dynamics, VelocityEntriesAndTheirErrors)
{
  // The entries' defaults leave every existing case as it was; each bad
  // entry is one Error naming it.
  const auto parse = [](const std::vector<std::pair<std::string, std::string>> &entries) {
    dealii::ParameterHandler prm;
    parameters::Loads::declare_parameters(prm);
    prm.enter_subsection("Loads");
    for (const auto &[entry, value] : entries)
      prm.set(entry, value);
    prm.leave_subsection();
    parameters::Loads loads;
    loads.parse_parameters(prm);
    return loads;
  };
  const auto error = [&](const std::vector<std::pair<std::string, std::string>> &entries) {
    try
      {
        parse(entries);
      }
    catch (const Error &e)
      {
        return std::string(e.what());
      }
    return std::string("no error");
  };
  const auto defaults = parse({});
  EXPECT_TRUE(defaults.velocities.empty());
  EXPECT_EQ(defaults.velocity_time_function, "step");
  ASSERT_EQ(defaults.tractions.size(), 2u);
  EXPECT_EQ(defaults.tractions[0].edge, "top");

  const auto kalthoff = parse({{"Tractions", ""},
                               {"Velocities", "impact: 16.5 free; back: free -1"},
                               {"Velocity time function", "ramp"},
                               {"Velocity ramp time", "1e-6"}});
  ASSERT_EQ(kalthoff.velocities.size(), 2u);
  EXPECT_EQ(kalthoff.velocities[0].edge, "impact");
  EXPECT_TRUE(kalthoff.velocities[0].drive_x);
  EXPECT_FALSE(kalthoff.velocities[0].drive_y);
  EXPECT_EQ(kalthoff.velocities[0].vx, 16.5);
  EXPECT_FALSE(kalthoff.velocities[1].drive_x);
  EXPECT_EQ(kalthoff.velocities[1].vy, -1.);
  EXPECT_EQ(kalthoff.velocity_ramp_time, 1e-6);
  // a traction or a roller in the other component of a driven edge is fine
  EXPECT_EQ(error({{"Velocities", "top: 16.5 free"}, {"Fixed y edges", "top"}}), "no error");

  for (const auto &[entries, expected] :
       std::vector<std::pair<std::vector<std::pair<std::string, std::string>>, std::string>>{
         {{{"Velocities", "left 16.5 0"}}, "Loads/Velocities: 'left 16.5 0' is not of the form"},
         {{{"Velocities", "left: 16.5"}}, "Loads/Velocities: 'left: 16.5' needs two components"},
         {{{"Velocities", "left: 16.5 0 1"}}, "needs two components"},
         {{{"Velocities", "left: fast 0"}}, "'fast' is neither a finite velocity"},
         {{{"Velocities", "left: inf 0"}}, "'inf' is neither a finite velocity"},
         {{{"Velocities", "left: free free"}}, "drives no component"},
         {{{"Velocities", "left: 1 0; left: 2 0"}}, "the edge 'left' is given more than once"},
         {{{"Velocities", "left: 1 0"}, {"Velocity time function", "ramp"}},
          "Loads/Velocity ramp time must be > 0"},
         {{{"Velocities", "top: free 1"}}, "the edge 'top' is driven in a component that "
                                           "Loads/Tractions also loads"},
         {{{"Velocities", "left: 1 free"}, {"Clamped edges", "left"}},
          "the edge 'left' is driven and in Loads/Clamped edges"},
         {{{"Velocities", "left: 1 free"}, {"Fixed x edges", "right, left"}},
          "driven in x and in Loads/Fixed x edges"},
         {{{"Velocities", "left: free 0"}, {"Fixed y edges", "left"}},
          "driven in y and in Loads/Fixed y edges"}})
    {
      const std::string message = error(entries);
      EXPECT_NE(message.find(expected), std::string::npos) << message;
      EXPECT_EQ(message.find('\n'), std::string::npos) << message;
    }

  // The whole case: a prescribed velocity has no static meaning.
  {
    dealii::ParameterHandler prm;
    parameters::Case::declare_parameters(prm);
    parameters::apply_override(prm, "Loads/Velocities=left: 1 free");
    parameters::apply_override(prm, "Time/Analysis=quasi-static");
    parameters::Case c;
    try
      {
        c.parse_parameters(prm, "");
        FAIL() << "a quasi-static case with Loads/Velocities was accepted";
      }
    catch (const Error &e)
      {
        EXPECT_NE(std::string(e.what()).find("Loads/Velocities: a prescribed velocity has no "
                                             "static meaning"),
                  std::string::npos)
          << e.what();
      }
  }
}

TEST(Dynamics, DrivenEdgeConflictsAndQuasiStaticAreRefused)
{
  const double      d      = 1e-4;
  const auto        domain = rectangle(1e-3, 1e-3);
  Plate             plate(domain, d);
  parameters::Loads loads;
  loads.tractions = {};
  const auto message = [&]() {
    try
      {
        dynamics::make_boundary_conditions(domain, plate.positions, plate.volumes, d,
                                           plate.horizon, loads);
      }
    catch (const Error &e)
      {
        return std::string(e.what());
      }
    return std::string("no error");
  };
  loads.velocities = {{"nowhere", true, false, 1., 0.}};
  EXPECT_NE(message().find("nowhere"), std::string::npos) << message();
  // at the corner the left edge's layer meets the top's rollers: driving
  // y there is refused, driving x only is not
  loads.velocities    = {{"left", true, true, 1., 0.}};
  loads.fixed_y_edges = {"top"};
  EXPECT_NE(message().find("Loads/Velocities: 16 driven component(s) of the edge 'left' lie also "
                           "in the layer of another edge"),
            std::string::npos)
    << message();
  loads.velocities = {{"left", true, false, 1., 0.}};
  EXPECT_EQ(message(), "no error");
  // a traction layer at the corner (the bottom's) in a driven component
  loads.tractions = {{"bottom", 1e6, 0.}};
  EXPECT_NE(message().find("Loads/Velocities: 4 driven component(s)"), std::string::npos)
    << message();
  // two driven edges meeting at a corner at different velocities
  loads.tractions  = {};
  loads.velocities = {{"left", true, false, 1., 0.}, {"bottom", true, false, 2., 0.}};
  EXPECT_NE(message().find("of the edge 'bottom'"), std::string::npos) << message();
  loads.velocities = {{"left", true, false, 1., 0.}, {"bottom", true, false, 1., 0.}};
  EXPECT_EQ(message(), "no error");

  // dynamic relaxation: no static meaning
  loads.velocities = {{"left", true, false, 1., 0.}};
  loads.tractions  = {{"right", 1e6, 0.}};
  const auto bc = dynamics::make_boundary_conditions(domain, plate.positions, plate.volumes, d,
                                                     plate.horizon, loads);
  const double lambda =
    dynamics::estimate_max_eigenvalue(*plate.forces, plate.material.density, bc.fixed);
  std::vector<double> u;
  try
    {
      dynamics::dynamic_relaxation(*plate.forces, bc, plate.material.density, lambda, 1e-6, 100, u);
      FAIL() << "dynamic relaxation with a driven edge";
    }
  catch (const Error &e)
    {
      EXPECT_NE(std::string(e.what()).find("no static meaning"), std::string::npos) << e.what();
    }
}
