/**
 * @file test_coupling.cc
 * DSIFs from the particle model (THEORY.md sec. 1-4, seed Sec. 3-4): the
 * DSIF case-file subsection, the skin-effect rule, the volume correction and
 * the whole particle pipeline (MLS with diffraction + interaction integral)
 * on an imposed Williams field, a static inclined crack, Freund's dynamic
 * crack and the path independence on case 1's plate.
 */
#include <peridsif/base/exceptions.h>
#include <peridsif/bonds/bond_list.h>
#include <peridsif/bonds/surface_correction.h>
#include <peridsif/coupling/dsif_parameters.h>
#include <peridsif/coupling/pd_sif_extractor.h>
#include <peridsif/dynamics/boundary_conditions.h>
#include <peridsif/dynamics/integrator.h>
#include <peridsif/fracture/analytic.h>
#include <peridsif/fracture/running_crack.h>
#include <peridsif/fracture/williams.h>
#include <peridsif/growth/crack_growth.h>
#include <peridsif/geometry/domain.h>
#include <peridsif/ospd/kernels.h>
#include <peridsif/particles/seeding.h>
#include <peridsif/solver/pd_solver.h>

#include <deal.II/base/parameter_handler.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <complex>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>

using namespace peridsif;
using coupling::DsifParameters;

namespace
{
  using Clock = std::chrono::steady_clock;
  double seconds_since(const Clock::time_point start)
  {
    return std::chrono::duration<double>(Clock::now() - start).count();
  }

  /// The seed's material (THEORY.md sec. 4), plane strain.
  const double E = 199.992e9, nu = 0.3, rho = 5000.;
  fracture::ElasticConstants elastic()
  {
    return fracture::ElasticConstants(E, nu, fracture::PlaneCondition::strain);
  }

  /// A rectangle [x0, x1] x [y0, y1] with its four edges named.
  geometry::Domain rectangle(double x0, double y0, double x1, double y1)
  {
    geometry::Domain domain;
    domain.rings           = {{{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}}};
    domain.edges["bottom"] = {{{x0, y0}, {x1, y0}}};
    domain.edges["right"]  = {{{x1, y0}, {x1, y1}}};
    domain.edges["top"]    = {{{x1, y1}, {x0, y1}}};
    domain.edges["left"]   = {{{x0, y1}, {x0, y0}}};
    return domain;
  }

  /// A straight crack from @p a to @p b; an end is a tip when @p a_tip / @p b_tip.
  geometry::Crack crack(const Point2 a, const Point2 b, const bool a_tip, const bool b_tip)
  {
    geometry::Crack c;
    c.name     = "crack";
    c.vertices = {a, b};
    const Point2 t = (b - a) * (1. / (b - a).norm());
    if (a_tip)
      {
        c.tips.push_back(a);
        c.tip_directions.push_back(t * -1.);
      }
    if (b_tip)
      {
        c.tips.push_back(b);
        c.tip_directions.push_back(t);
      }
    return c;
  }

  /// Particles, bonds and the force evaluator of a plate.
  struct Plate
  {
    std::vector<double>                   positions, volumes;
    bonds::BondOptions                    bond_options;
    bonds::BondList                       bonds;
    ospd::Material                        material;
    std::unique_ptr<ospd::ForceEvaluator> forces;
    double                                d, horizon;

    Plate(const geometry::Domain &domain, double spacing, particles::Arrangement arrangement,
          bool volume_correction = false)
      : material(E, nu, rho, PlaneCondition::strain)
      , d(spacing)
      , horizon(4. * spacing)
    {
      particles::SeedOptions o;
      o.spacing      = d;
      o.arrangement  = arrangement;
      o.irregularity = 0.3;
      const auto set = particles::seed_particles(domain, o);
      for (std::size_t i = 0; i < set.size(); ++i)
        {
          positions.push_back(set.x[i]);
          positions.push_back(set.y[i]);
          volumes.push_back(set.volume[i]);
        }
      bond_options.spacing = d;
      bond_options.horizon = horizon;
      bonds = bonds::build_bonds(positions, volumes, domain.crack_segments(), bond_options);
      if (volume_correction)
        bonds::apply_volume_correction(bonds,
                                       bonds::family_volumes(bonds, positions, volumes,
                                                             bond_options),
                                       bonds::lattice_family_volume(bond_options));
      forces = std::make_unique<ospd::ForceEvaluator>(bonds, positions, material);
    }
    std::size_t size() const { return volumes.size(); }
  };

  /// The rows of a pd_dsif.csv after its header.
  std::vector<coupling::SifRow> read_rows(std::istream &in)
  {
    std::vector<coupling::SifRow> rows;
    std::string                   line;
    while (std::getline(in, line))
      {
        std::replace(line.begin(), line.end(), ',', ' ');
        std::istringstream fields(line);
        coupling::SifRow   r;
        fields >> r.time >> r.tip >> r.domain >> r.K_I >> r.K_II >> r.K_I_norm >> r.K_II_norm >>
          r.tip_x >> r.tip_y >> r.speed;
        EXPECT_FALSE(fields.fail()) << line;
        rows.push_back(r);
      }
    return rows;
  }

  const char *arrangement_name(const particles::Arrangement a)
  {
    return a == particles::Arrangement::regular ? "regular" : "irregular";
  }
} // namespace

// ------------------------------------------------------------------ parameters

TEST(DsifParameters, DeclareParseAndDomains)
{
  dealii::ParameterHandler prm;
  DsifParameters::declare_parameters(prm);
  DsifParameters p;
  p.parse_parameters(prm);
  // Defaults: the seed's domains B, A, C (CASES.md case 1), MLS support 2 delta.
  ASSERT_EQ(p.domains.size(), 3u);
  EXPECT_EQ(p.domains[0].name, "B");
  EXPECT_EQ(p.domains[0].shape, fracture::QDomain::Shape::circle);
  EXPECT_DOUBLE_EQ(p.domains[0].inner, 1.2e-3);
  EXPECT_DOUBLE_EQ(p.domains[0].outer, 1.4e-3);
  EXPECT_EQ(p.domains[2].shape, fracture::QDomain::Shape::rectangle);
  EXPECT_DOUBLE_EQ(p.domains[2].inner_height, 1.5e-3);
  EXPECT_DOUBLE_EQ(p.domains[2].outer_height, 1.7e-3);
  EXPECT_DOUBLE_EQ(p.mls_support, 2.);
  EXPECT_EQ(p.grid_orders.n_angular, 48u);
  // The defaults chosen by the measurements below (PdStatic, PdDynamic).
  EXPECT_EQ(p.stress, DsifParameters::StressSource::collapsed);
  EXPECT_EQ(p.integration, DsifParameters::Integration::gauss);

  prm.enter_subsection("DSIF");
  prm.set("Domains", "R: rectangle 1e-3 2e-3 3e-3 4e-3");
  prm.set("Stress", "collapsed");
  prm.set("Integration", "particles");
  prm.set("Output interval", "1e-7");
  prm.set("Grid orders", "4, 3, 20, 6");
  prm.leave_subsection();
  p.parse_parameters(prm);
  ASSERT_EQ(p.domains.size(), 1u);
  EXPECT_DOUBLE_EQ(p.domains[0].inner, 1e-3);
  EXPECT_DOUBLE_EQ(p.domains[0].inner_height, 2e-3);
  EXPECT_DOUBLE_EQ(p.domains[0].outer, 3e-3);
  EXPECT_DOUBLE_EQ(p.domains[0].outer_height, 4e-3);
  EXPECT_EQ(p.stress, DsifParameters::StressSource::collapsed);
  EXPECT_EQ(p.integration, DsifParameters::Integration::particles);
  EXPECT_DOUBLE_EQ(p.output_interval, 1e-7);
  EXPECT_EQ(p.grid_orders.n_radial_ring, 3u);

  // Round trip of the domain list.
  const auto domains = DsifParameters::parse_domains(
    DsifParameters::format_domains(DsifParameters().domains));
  ASSERT_EQ(domains.size(), 3u);
  EXPECT_EQ(domains[2].name, "C");
  EXPECT_DOUBLE_EQ(domains[2].outer, 1.7e-3);

  // Bad input: one clear peridsif::Error each.
  for (const char *bad : {"A circle 1 2", "A: circle 2e-3 1e-3", "A: circle 1e-3",
                          "A: ellipse 1e-3 2e-3", "A: circle 1e-3 2e-3; A: circle 1e-3 3e-3",
                          "A: square x 2e-3", "", "A: rectangle 1e-3 1e-3 2e-3"})
    EXPECT_THROW(DsifParameters::parse_domains(bad), Error) << bad;
  prm.enter_subsection("DSIF");
  prm.set("Grid orders", "4, 3, 20");
  prm.leave_subsection();
  EXPECT_THROW(p.parse_parameters(prm), Error);
}

// ------------------------------------------------------------ skin-effect rule

TEST(SkinEffectRule, WarningsAndLeavingThePlate)
{
  // A 10 x 10 mm plate, an edge crack to the tip at (5, 5) mm, delta = 0.4 mm.
  auto domain = rectangle(0., 0., 10e-3, 10e-3);
  domain.cracks.push_back(crack({0., 5e-3}, {5e-3, 5e-3}, false, true));
  const auto frames = coupling::tip_frames(domain);
  ASSERT_EQ(frames.size(), 1u);
  const double delta = 0.4e-3, d = 0.1e-3;
  using fracture::QDomain;
  // r1 >= delta and a ramp of 4 spacings: no warning.
  EXPECT_TRUE(coupling::check_q_domains(domain, frames, {QDomain::make_circle("A", 0.8e-3, 1.2e-3)},
                                        delta, d)
                .empty());
  // r1 < delta: one warning; a thin ramp as well: two.
  EXPECT_EQ(coupling::check_q_domains(domain, frames, {QDomain::make_circle("A", 0.3e-3, 1.2e-3)},
                                      delta, d)
              .size(),
            1u);
  EXPECT_EQ(coupling::check_q_domains(domain, frames,
                                      {QDomain::make_circle("A", 0.3e-3, 0.45e-3)}, delta, d)
              .size(),
            2u);
  // Square: half the inner side 0.3 mm < delta.
  EXPECT_EQ(coupling::check_q_domains(domain, frames, {QDomain::make_square("C", 0.6e-3, 2e-3)},
                                      delta, d)
              .size(),
            1u);
  // Leaving the plate: an error.
  EXPECT_THROW(coupling::check_q_domains(domain, frames,
                                         {QDomain::make_circle("A", 1e-3, 5.5e-3)}, delta, d),
               Error);
  EXPECT_THROW(coupling::check_q_domains(domain, frames,
                                         {QDomain::make_square("C", 2e-3, 10.5e-3)}, delta, d),
               Error);
  EXPECT_NO_THROW(coupling::check_q_domains(domain, frames,
                                            {QDomain::make_square("C", 2e-3, 9.9e-3)}, delta, d));
  // A square whose corner stays inside but which holds a hole's vertex leaves the plate.
  auto holed = domain;
  holed.rings.push_back({{6.0e-3, 5.2e-3}, {6.0e-3, 5.4e-3}, {6.2e-3, 5.4e-3}, {6.2e-3, 5.2e-3}});
  EXPECT_THROW(coupling::check_q_domains(holed, frames, {QDomain::make_square("C", 1e-3, 3e-3)},
                                         delta, d),
               Error);
}

// ---------------------------------------------------------- surface correction

TEST(SurfaceCorrection, FamilyVolumesAndScaledWeights)
{
  // A 4 x 4 mm lattice, d = 0.1 mm, delta = 0.4 mm.
  const auto domain = rectangle(0., 0., 4e-3, 4e-3);
  Plate      plate(domain, 1e-4, particles::Arrangement::regular);
  const double V0 = bonds::lattice_family_volume(plate.bond_options);
  // Partial volumes make the lattice family volume plus the particle's own
  // cell pi delta^2 up to the lattice error (0.31 % measured at delta = 4d;
  // tolerance 0.5 %).
  EXPECT_NEAR((V0 + plate.d * plate.d) / (M_PI * plate.horizon * plate.horizon), 1., 5e-3);
  const auto family =
    bonds::family_volumes(plate.bonds, plate.positions, plate.volumes, plate.bond_options);
  // An interior particle (centre) has the complete family: V_H = V0 to
  // round-off (same lattice, Voronoi volumes d^2). An edge particle, d/2
  // from the edge, keeps half the disc plus a strip d/2 x 2 delta:
  // 1/2 + d/(pi delta) of it; a corner particle 1/4 + d/(pi delta) (tolerance
  // 0.02: the lattice error of these partial discs).
  std::size_t centre = 0, corner = 0, edge = 0;
  for (std::size_t i = 0; i < plate.size(); ++i)
    {
      const double x = plate.positions[2 * i], y = plate.positions[2 * i + 1];
      if (std::hypot(x - 2e-3, y - 2e-3) < 0.8e-4)
        centre = i;
      if (x < 1e-4 && y < 1e-4)
        corner = i;
      if (x < 1e-4 && std::abs(y - 2.05e-3) < 0.1e-4)
        edge = i;
    }
  EXPECT_NEAR(family[centre] / V0, 1., 1e-9);
  const double strip = plate.d / (M_PI * plate.horizon);
  EXPECT_NEAR(family[edge] / V0, 0.5 + strip, 0.02);
  EXPECT_NEAR(family[corner] / V0, 0.25 + strip, 0.02);

  auto corrected = plate.bonds;
  bonds::apply_volume_correction(corrected, family, V0);
  for (std::size_t i : {centre, edge, corner})
    for (auto b = plate.bonds.offsets[i]; b < plate.bonds.offsets[i + 1]; ++b)
      {
        const auto   j      = plate.bonds.neighbours[b];
        const double lambda = 2. * V0 / (family[i] + family[j]);
        // lambda_ij applied to the stored weight (float round-off 1e-7).
        const float before = plate.bonds.weight_over_length2_of(i, b),
                    after  = corrected.weight_over_length2_of(i, b);
        EXPECT_NEAR(after / before, lambda, 1e-6 * lambda);
        if (i == centre)
          {
            EXPECT_NEAR(lambda, 1., 1e-9); // the whole family of the centre is interior
          }
        if (i == corner)
          {
            EXPECT_GT(lambda, 1.5); // the corner family is strongly truncated
          }
      }
  EXPECT_THROW(bonds::apply_volume_correction(corrected, {1., 2.}, V0), Error);
  EXPECT_THROW(bonds::apply_volume_correction(corrected, family, 0.), Error);
}

// ------------------------------------------------------------------- CSV

TEST(SifCsvWriter, HeaderAndRows)
{
  const std::string file = (std::filesystem::temp_directory_path() / "peridsif_test_dsif.csv").string();
  {
    coupling::SifCsvWriter writer(file);
    coupling::SifRow       row;
    row.time = 1e-6, row.tip = 1, row.domain = "B", row.K_I = 2e5, row.K_II = -3e4;
    row.K_I_norm = 1.5, row.K_II_norm = -0.25;
    row.tip_x = 1e-3, row.tip_y = -2e-3, row.speed = 727.5;
    writer.write({row, row});
  }
  std::ifstream in(file);
  std::string   line;
  std::getline(in, line);
  EXPECT_EQ(line, "time,tip,domain,K_I,K_II,K_I_norm,K_II_norm,tip_x,tip_y,speed");
  std::getline(in, line);
  EXPECT_EQ(line, "1e-06,1,B,200000,-30000,1.5,-0.25,0.001,-0.002,727.5");
  std::filesystem::remove(file);
  EXPECT_THROW(coupling::SifCsvWriter("/nonexistent-folder/x/pd_dsif.csv"), Error);
}

// ------------------------------------------------------------- bad input

TEST(PdSifExtractor, BadInputThrows)
{
  auto domain = rectangle(-1e-3, -1e-3, 1e-3, 1e-3);
  domain.cracks.push_back(crack({-2e-3, 0.}, {0., 0.}, false, true));
  Plate          plate(domain, 1e-4, particles::Arrangement::regular);
  DsifParameters p;
  p.domains = DsifParameters::parse_domains("A: circle 0.4e-3 0.6e-3");
  auto make = [&](const geometry::Domain &g, const std::vector<double> &positions,
                  const DsifParameters &q) {
    return coupling::PdSifExtractor(positions, plate.volumes, g, elastic(), rho, plate.horizon, q);
  };
  EXPECT_NO_THROW(make(domain, plate.positions, p));
  // Sizes that disagree, no crack tip, a domain that leaves the plate, no domain.
  EXPECT_THROW(make(domain, std::vector<double>(plate.positions.begin() + 2, plate.positions.end()), p),
               Error);
  EXPECT_THROW(make(rectangle(-1e-3, -1e-3, 1e-3, 1e-3), plate.positions, p), Error);
  DsifParameters big = p;
  big.domains        = DsifParameters::parse_domains("A: circle 0.4e-3 1.2e-3");
  EXPECT_THROW(make(domain, plate.positions, big), Error);
  DsifParameters none = p;
  none.domains.clear();
  EXPECT_THROW(make(domain, plate.positions, none), Error);
  // Fields of the wrong size; the collapsed stress (the default) missing.
  auto                      extractor = make(domain, plate.positions, p);
  const std::vector<double> u(2 * plate.size(), 0.), stress(4 * plate.size(), 0.);
  EXPECT_TRUE(extractor.needs_collapsed_stress());
  EXPECT_FALSE(extractor.stress_particles().empty());
  EXPECT_NO_THROW(extractor.extract(0., u, {}, stress));
  EXPECT_NO_THROW(extractor.extract(0., u, u, stress));
  EXPECT_THROW(extractor.extract(0., std::vector<double>(3, 0.), {}, stress), Error);
  EXPECT_THROW(extractor.extract(0., u, std::vector<double>(3, 0.), stress), Error);
  EXPECT_THROW(extractor.extract(0., u, {}, {}), Error);
  // A zero field gives K = 0 exactly.
  for (const auto &row : extractor.extract(0., u, u, stress))
    {
      EXPECT_EQ(row.K_I, 0.);
      EXPECT_EQ(row.K_II, 0.);
    }
}

// ------------------------------------------------------ imposed Williams field

TEST(PdPipeline, ImposedWilliamsField)
{
  // A 4 x 4 mm patch of particles (d = 0.05 mm, case 1's resolution:
  // 6400 particles, delta = 4d = 0.2 mm) around a tip at (13, -21) um whose
  // crack runs at 30 degrees to the x axis out of the patch; bonds cut by
  // the crack. The exact Williams displacement for K_I = 2, K_II = 1
  // MPa sqrt(m) is imposed on every particle and K extracted on the seed's
  // domains A (circle 0.8/1.0 mm), B (1.2/1.4) and C (square 1.5/1.7), for
  // both stresses and both quadratures.
  //
  // Tolerances, from what limits each variant:
  //  - Gauss + MLS stress: 0.5 % (the brief's). Only the MLS error on the
  //    sqrt(r) field remains: measured <= 0.05 % on every domain, both
  //    arrangements.
  //  - nodal (particles) + MLS stress: 2.5 %. The cell-centred quadrature of
  //    q_,j, which jumps at r1 and r2 (and along the square's sides), has an
  //    O(d / ramp) error: measured up to 1.2 % (K_I, B, regular) and 2.1 %
  //    (K_II, C, irregular). Too coarse for 0.5 %: hence Integration = gauss
  //    by default.
  //  - collapsed stress: K_I 0.5 % with Gauss points, K_II 3 %. The PD
  //    collapsed stress of a field that is not a PD solution is wrong in the
  //    skin layer (families truncated by the crack faces and cut bonds):
  //    measured K_II +1.0 to +1.8 % with Gauss, up to +2.6 % nodal.
  const double d = 5e-5;
  auto         domain = rectangle(-2e-3, -2e-3, 2e-3, 2e-3);
  const Point2 tip{13e-6, -21e-6};
  const double phi = M_PI / 6.;
  const Point2 direction{std::cos(phi), std::sin(phi)};
  domain.cracks.push_back(crack(tip - direction * 3e-3, tip, false, true));
  const fracture::TipFrame frame(tip, direction);
  const fracture::SifPair  K{2e6, 1e6};
  DsifParameters parameters;
  parameters.domains = DsifParameters::parse_domains(
    "A: circle 0.8e-3 1.0e-3; B: circle 1.2e-3 1.4e-3; C: square 1.5e-3 1.7e-3");

  for (const auto arrangement : {particles::Arrangement::regular, particles::Arrangement::irregular})
    for (const bool correction : {false, true})
      {
        Plate               plate(domain, d, arrangement, correction);
        std::vector<double> u(2 * plate.size());
        for (std::size_t i = 0; i < plate.size(); ++i)
          {
            const auto w = fracture::williams_field(
              {plate.positions[2 * i], plate.positions[2 * i + 1]}, frame, K, elastic());
            u[2 * i]     = w.displacement.x;
            u[2 * i + 1] = w.displacement.y;
          }
        std::vector<double> force, stress;
        const auto          t_force = Clock::now();
        plate.forces->evaluate(u, force);
        const double force_seconds = seconds_since(t_force);
        plate.forces->collapsed_stress(u, stress);
        for (const auto integration :
             {DsifParameters::Integration::gauss, DsifParameters::Integration::particles})
          for (const auto source :
               {DsifParameters::StressSource::mls, DsifParameters::StressSource::collapsed})
            {
              // The volume correction changes the bonds only, hence only the collapsed stress.
              if (correction && source == DsifParameters::StressSource::mls)
                continue;
              parameters.integration = integration;
              parameters.stress      = source;
              coupling::PdSifExtractor extractor(plate.positions, plate.volumes, domain,
                                                 elastic(), rho, plate.horizon, parameters);
              EXPECT_TRUE(extractor.warnings().empty());
              const auto rows = extractor.extract(0., u, {}, stress);
              ASSERT_EQ(rows.size(), 3u);
              const bool gauss = integration == DsifParameters::Integration::gauss;
              const bool mls   = source == DsifParameters::StressSource::mls;
              for (std::size_t k = 0; k < rows.size(); ++k)
                {
                  const auto  &row  = rows[k];
                  const double e_I  = row.K_I / K.K_I - 1., e_II = row.K_II / K.K_II - 1.;
                  std::printf("Williams %-9s %-9s %-9s%s %s: K_I %+.3f %%, K_II %+.3f %% "
                              "(%zu samples)\n",
                              arrangement_name(arrangement), gauss ? "gauss" : "particles",
                              mls ? "mls" : "collapsed", correction ? "+vol.corr." : "",
                              row.domain.c_str(), 100. * e_I, 100. * e_II,
                              extractor.n_samples(0, k));
                  if (mls && gauss)
                    {
                      EXPECT_NEAR(e_I, 0., 5e-3);
                      EXPECT_NEAR(e_II, 0., 5e-3);
                    }
                  else if (mls)
                    {
                      EXPECT_NEAR(e_I, 0., 2.5e-2);
                      EXPECT_NEAR(e_II, 0., 2.5e-2);
                    }
                  else if (!correction)
                    {
                      EXPECT_NEAR(e_I, 0., gauss ? 5e-3 : 2.5e-2);
                      EXPECT_NEAR(e_II, 0., 3e-2);
                    }
                }
              std::printf("  MLS set-up %.3f s, one extraction %.4f s, one force evaluation "
                          "(6400 particles) %.4f s\n",
                          extractor.setup_seconds(), extractor.extraction_seconds(),
                          force_seconds);
            }
      }
}

TEST(PdPipeline, ImposedRunningCrackField)
{
  // The particle pipeline at a running tip: a crack that started at tip0
  // and has run at v along its direction (30 degrees) to the tip at
  // (13, -21) um by t = 0.25 us. The exact steady running-crack fields of
  // RUNNING_CRACKS.md sec. 2 (K_I = 2, K_II = 1 MPa sqrt(m)) are imposed on
  // every particle: displacement, velocity -v u_,1 and acceleration
  // v^2 u_,11. The extractor, told of the growth, rebuilds the samples and
  // the MLS about the current tip with the grown crack (visibility,
  // diffraction) and applies the moving-crack interaction integral with the
  // velocity gradient from the same MLS gradients. Gauss points, MLS stress
  // (the imposed field is not a PD solution, so the collapsed stress would
  // add its skin-layer error, see ImposedWilliamsField).
  // Tolerance 1 % (the issue's): the MLS error on the sqrt(r) fields, as
  // for the stationary field (0.05 % there), now also in the velocity
  // gradient and the acceleration; measured below: within 0.06 %. That needs
  // the near-tip exclusion (DSIF/Near-tip exclusion, 2 horizons): without it
  // the inertia and transient terms, each log-divergent at the tip and
  // cancelling only in their sum, which the MLS fields within a support of
  // the tip do not reproduce, leave K 3 to 4 % high at 0.3 c_R and 17 to 21 %
  // at 0.6 c_R, on every domain alike (measured).
  const double d = 5e-5;
  auto         domain = rectangle(-2e-3, -2e-3, 2e-3, 2e-3);
  const Point2 tip{13e-6, -21e-6};
  const double phi = M_PI / 6.;
  const Point2 direction{std::cos(phi), std::sin(phi)};
  const double c_R  = fracture::wave_speeds(elastic(), rho).rayleigh;
  const double time = 0.25e-6; // the initial tip's q-domains stay in the patch
  DsifParameters parameters;
  parameters.domains = DsifParameters::parse_domains("A: circle 0.8e-3 1.0e-3; C: square 1.5e-3 1.7e-3");
  parameters.stress  = DsifParameters::StressSource::mls;
  const fracture::SifPair K{2e6, 1e6};
  for (const double fraction : {0.3, 0.6})
    {
      const double v    = fraction * c_R;
      const Point2 tip0 = tip - direction * (v * time);
      auto         g    = domain;
      g.cracks.push_back(crack(tip - direction * 3e-3, tip0, false, true));
      growth::CrackGrowthParameters p;
      p.mode        = growth::CrackGrowthParameters::Mode::prescribed;
      p.tips        = {0};
      p.start_time  = 0.;
      p.speed_table = {{0., v}};
      auto growth   = std::make_shared<growth::PrescribedGrowth>(p, g);
      const fracture::TipFrame frame(tip, direction);
      for (const auto arrangement :
           {particles::Arrangement::regular, particles::Arrangement::irregular})
        {
          // the bonds of the grown crack (they do not enter K with the MLS stress)
          Plate               plate(growth->domain_at(time), d, arrangement);
          const std::size_t   n = plate.size();
          std::vector<double> u(2 * n), vel(2 * n), acc(2 * n);
          for (std::size_t i = 0; i < n; ++i)
            {
              const auto f = fracture::running_crack_field(
                {plate.positions[2 * i], plate.positions[2 * i + 1]}, frame, K, v, elastic(), rho);
              u[2 * i] = f.displacement.x, u[2 * i + 1] = f.displacement.y;
              vel[2 * i] = f.velocity.x, vel[2 * i + 1] = f.velocity.y;
              acc[2 * i] = f.acceleration.x, acc[2 * i + 1] = f.acceleration.y;
            }
          coupling::PdSifExtractor extractor(plate.positions, plate.volumes, g, elastic(), rho,
                                             plate.horizon, parameters);
          extractor.set_growth(growth, time);
          const auto rows = extractor.extract(time, u, vel, acc, {});
          EXPECT_EQ(extractor.n_rebuilds(), 1u);
          ASSERT_EQ(rows.size(), 2u);
          for (const auto &row : rows)
            {
              const double e_I = row.K_I / K.K_I - 1., e_II = row.K_II / K.K_II - 1.;
              std::printf("running v = %.1f c_R %-9s %s: K_I %+.3f %%, K_II %+.3f %%\n", fraction,
                          arrangement_name(arrangement), row.domain.c_str(), 100. * e_I,
                          100. * e_II);
              EXPECT_NEAR(e_I, 0., 1e-2);
              EXPECT_NEAR(e_II, 0., 1e-2);
              EXPECT_NEAR(row.tip_x, tip.x, 1e-12);
              EXPECT_NEAR(row.tip_y, tip.y, 1e-12);
              EXPECT_EQ(row.speed, v);
            }
          // Without the velocity a running tip cannot be extracted.
          EXPECT_THROW(extractor.extract(time, u, {}, acc, {}), Error);

          // The shares of a distributed run (3 processes, Gauss points and
          // particles as samples): K is linear in the samples, so the
          // shares' K add up to the whole's. Tolerance 1e-12 of K: the sum
          // of ~1e4 terms in another grouping differs by round-off,
          // ~1e4 x 1e-16 at worst.
          for (const auto integration :
               {DsifParameters::Integration::gauss, DsifParameters::Integration::particles})
            {
              auto whole_parameters        = parameters;
              whole_parameters.integration = integration;
              coupling::PdSifExtractor whole(plate.positions, plate.volumes, g, elastic(), rho,
                                             plate.horizon, whole_parameters);
              whole.set_growth(growth, time);
              const auto               reference = whole.extract(time, u, vel, acc, {});
              std::vector<double>      sum(2 * reference.size(), 0.);
              for (unsigned int part = 0; part < 3; ++part)
                {
                  coupling::PdSifExtractor share(plate.positions, plate.volumes, g, elastic(),
                                                 rho, plate.horizon, whole_parameters, {part, 3});
                  share.set_growth(growth, time);
                  const auto share_rows = share.extract(time, u, vel, acc, {});
                  ASSERT_EQ(share_rows.size(), reference.size());
                  for (std::size_t k = 0; k < reference.size(); ++k)
                    {
                      // a share is a third of the samples, not a third of K
                      EXPECT_GT(std::abs(share_rows[k].K_I - reference[k].K_I / 3.),
                                1e-6 * std::abs(reference[k].K_I));
                      sum[2 * k] += share_rows[k].K_I;
                      sum[2 * k + 1] += share_rows[k].K_II;
                    }
                }
              for (std::size_t k = 0; k < reference.size(); ++k)
                {
                  EXPECT_NEAR(sum[2 * k], reference[k].K_I, 1e-12 * std::abs(reference[k].K_I));
                  EXPECT_NEAR(sum[2 * k + 1], reference[k].K_II,
                              1e-12 * std::abs(reference[k].K_II));
                }
            }
        }
    }
}

TEST(PdPipeline, ParticlesOnTheCrackLine)
{
  // Particles on the crack line, given a side by the crack rule
  // (geometry::crack_separates, the crack's left face, here the upper-left
  // one) in the bonds and the MLS alike, and kept by the extractor at their
  // own positions. Two lattices at d = 0.2 mm with case 1's crack from
  // (-5, -5) to (5, 5) mm: case 1's plate (30 x 60 mm), whose lattice row
  // along the crack lies within about 1e-18 m of its line (x and y are
  // computed from different origins), and a 30 x 30 mm plate whose lattice
  // has x == y exactly on the diagonal, so that row lies exactly on the
  // line. Imposed Williams field of each tip in turn, K_I = K_II = 1 MPa
  // sqrt(m), on each particle's face as the rule assigns it (a particle
  // within 1e-12 m of the line takes the field of its side's face: the
  // displacement is continuous up to the face, and the imposed field must
  // not depend on how the field function rounds the polar angle there).
  // Gauss + MLS stress: tolerance 0.5 %, as in ImposedWilliamsField.
  const Point2 a{-5e-3, -5e-3}, b{5e-3, 5e-3};
  const Point2 left_normal{-std::sqrt(0.5), std::sqrt(0.5)};
  for (const double y0 : {-30e-3, -15e-3})
    {
      auto domain = rectangle(-15e-3, y0, 15e-3, -y0);
      domain.cracks.push_back(crack(a, b, true, true));
      particles::SeedOptions o;
      o.spacing           = 2e-4;
      const auto          set = particles::seed_particles(domain, o);
      std::vector<double> positions, volumes;
      std::size_t         n_near = 0, n_exact = 0;
      for (std::size_t i = 0; i < set.size(); ++i)
        {
          positions.push_back(set.x[i]);
          positions.push_back(set.y[i]);
          volumes.push_back(set.volume[i]);
          if (std::abs(set.x[i] - set.y[i]) < 1e-15 && std::abs(set.x[i]) < 5e-3)
            {
              ++n_near;
              n_exact += geometry::orientation(a, b, {set.x[i], set.y[i]}) == 0;
            }
        }
      std::printf("plate y0 = %g mm: %zu particles within 1e-15 m of the crack, %zu exactly on it\n",
                  1e3 * y0, n_near, n_exact);
      EXPECT_EQ(n_near, 50u); // the row along the crack: the situation tested
      if (y0 == -15e-3)
        EXPECT_EQ(n_exact, 50u);
      const auto     frames = coupling::tip_frames(domain);
      DsifParameters parameters;
      parameters.stress  = DsifParameters::StressSource::mls;
      parameters.domains = DsifParameters::parse_domains(
        "A: circle 1.6e-3 2.4e-3; B: circle 2.4e-3 3.2e-3; C: square 3.2e-3 4.8e-3");
      coupling::PdSifExtractor extractor(positions, volumes, domain, elastic(), rho, 8e-4,
                                         parameters);
      for (std::size_t t = 0; t < 2; ++t)
        {
          std::vector<double> u(positions.size());
          for (std::size_t i = 0; i < volumes.size(); ++i)
            {
              Point2       x{positions[2 * i], positions[2 * i + 1]};
              const double off = cross(b - a, x - a) / (b - a).norm();
              if (std::abs(off) < 1e-12)
                x = x + left_normal * ((geometry::orientation(a, b, x) >= 0 ? 1. : -1.) * 1e-12);
              const auto w = fracture::williams_field(x, frames[t], {1e6, 1e6}, elastic());
              u[2 * i]     = w.displacement.x;
              u[2 * i + 1] = w.displacement.y;
            }
          for (const auto &row : extractor.extract(0., u, {}, {}))
            if (row.tip == t)
              {
                std::printf("  row on the crack: tip %u %s: K_I %+.3f %%, K_II %+.3f %%\n",
                            row.tip, row.domain.c_str(), 100. * (row.K_I / 1e6 - 1.),
                            100. * (row.K_II / 1e6 - 1.));
                EXPECT_NEAR(row.K_I / 1e6, 1., 5e-3);
                EXPECT_NEAR(row.K_II / 1e6, 1., 5e-3);
              }
        }
    }
}

// ------------------------------------------------------- static inclined crack

namespace
{
  /**
   * Stress of a Griffith crack of half-length @p a centred at the origin at
   * angle @p beta to the x axis, in an infinite plate under remote uniaxial
   * tension @p sigma along y (Westergaard). In the crack frame the remote
   * stress is s11 = sigma sin^2 beta, s22 = sigma cos^2 beta,
   * s12 = sigma sin beta cos beta; with Z = z / sqrt(z^2 - a^2),
   * Z' = -a^2 (z^2 - a^2)^(-3/2) (branch cut on the crack):
   *   mode I (biaxial s22): sxx = Re Z - y Im Z', syy = Re Z + y Im Z', sxy = -y Re Z'
   *   mode II (s12):        sxx = 2 Im Z + y Re Z', syy = -y Re Z', sxy = Re Z - y Im Z'
   * plus the uniform s11 - s22 along the crack.
   */
  Tensor2 griffith_stress(const Point2 &x, const double a, const double beta, const double sigma)
  {
    const fracture::TipFrame crack_frame({0., 0.}, {std::cos(beta), std::sin(beta)});
    const Point2             p   = crack_frame.to_local(x);
    const double             s11 = sigma * std::sin(beta) * std::sin(beta);
    const double             s22 = sigma * std::cos(beta) * std::cos(beta);
    const double             s12 = sigma * std::sin(beta) * std::cos(beta);
    const std::complex<double> z(p.x, p.y);
    const std::complex<double> w  = std::sqrt(z - a) * std::sqrt(z + a);
    const std::complex<double> Z  = z / w;
    const std::complex<double> Zp = -a * a / (w * w * w);
    const double               y  = p.y;
    const double sxx = s22 * (Z.real() - y * Zp.imag()) + s12 * (2. * Z.imag() + y * Zp.real()) +
                       (s11 - s22);
    const double syy = s22 * (Z.real() + y * Zp.imag()) - s12 * y * Zp.real();
    const double sxy = -s22 * y * Zp.real() + s12 * (Z.real() - y * Zp.imag());
    return crack_frame.tensor_to_global({{sxx, sxy, sxy, syy}});
  }

  /**
   * Body forces that apply the traction sigma n of @p stress on the four
   * edges of the square [-L/2, L/2]^2: b = t(x_edge) L / sum_layer V on the
   * particles of the outermost layer (thickness d) of each edge, as
   * dynamics::make_boundary_conditions does for uniform tractions; then a
   * uniform force and a rigid-rotation field remove the net force and
   * moment that the discretisation leaves (relative size ~1e-4), so that
   * the free plate has a static solution.
   */
  dynamics::BoundaryConditions traction_loads(const Plate &plate, const double L,
                                              const std::function<Tensor2(const Point2 &)> &stress)
  {
    const std::size_t            n = plate.size();
    dynamics::BoundaryConditions bc;
    bc.body_force.assign(2 * n, 0.);
    bc.fixed.assign(2 * n, 0);
    const double h = 0.5 * L;
    for (const Point2 normal : {Point2{1., 0.}, Point2{-1., 0.}, Point2{0., 1.}, Point2{0., -1.}})
      {
        std::vector<std::size_t> layer;
        double                   layer_volume = 0.;
        for (std::size_t i = 0; i < n; ++i)
          {
            const Point2 x{plate.positions[2 * i], plate.positions[2 * i + 1]};
            if (h - dot(x, normal) < plate.d)
              {
                layer.push_back(i);
                layer_volume += plate.volumes[i];
              }
          }
        for (const auto i : layer)
          {
            Point2 x{plate.positions[2 * i], plate.positions[2 * i + 1]};
            x = x + normal * (h - dot(x, normal)); // onto the edge
            const Tensor2 s = stress(x);
            const Point2  t{s[0] * normal.x + s[1] * normal.y, s[2] * normal.x + s[3] * normal.y};
            bc.body_force[2 * i] += t.x * L / layer_volume;
            bc.body_force[2 * i + 1] += t.y * L / layer_volume;
            ++bc.n_loaded;
          }
      }
    // Remove the net force and moment about the centroid of the loaded particles.
    double F[2] = {0., 0.}, volume = 0., cx = 0., cy = 0.;
    for (std::size_t i = 0; i < n; ++i)
      if (bc.body_force[2 * i] != 0. || bc.body_force[2 * i + 1] != 0.)
        {
          const double V = plate.volumes[i];
          F[0] += bc.body_force[2 * i] * V, F[1] += bc.body_force[2 * i + 1] * V;
          volume += V, cx += plate.positions[2 * i] * V, cy += plate.positions[2 * i + 1] * V;
        }
    cx /= volume, cy /= volume;
    double M = 0., J = 0.;
    for (std::size_t i = 0; i < n; ++i)
      if (bc.body_force[2 * i] != 0. || bc.body_force[2 * i + 1] != 0.)
        {
          const double V = plate.volumes[i];
          bc.body_force[2 * i] -= F[0] / volume, bc.body_force[2 * i + 1] -= F[1] / volume;
          const double rx = plate.positions[2 * i] - cx, ry = plate.positions[2 * i + 1] - cy;
          M += (rx * bc.body_force[2 * i + 1] - ry * bc.body_force[2 * i]) * V;
          J += (rx * rx + ry * ry) * V;
        }
    for (std::size_t i = 0; i < n; ++i)
      if (bc.body_force[2 * i] != 0. || bc.body_force[2 * i + 1] != 0.)
        {
          const double rx = plate.positions[2 * i] - cx, ry = plate.positions[2 * i + 1] - cy;
          bc.body_force[2 * i] -= -ry * M / J, bc.body_force[2 * i + 1] -= rx * M / J;
        }
    return bc;
  }
} // namespace

TEST(Westergaard, ReferenceFieldOfTheStaticTest)
{
  // The analytic field that loads the static test: remote stress far away,
  // traction-free crack faces, and the Griffith K near the tip. Tolerances:
  // far field 1e-4 sigma at 1000 a (the perturbation decays as (a/r)^2);
  // faces 1e-9 sigma at 1e-9 a off the face; tip: the leading term at
  // r = 1e-6 a, where the next term is O(sqrt(r/a)) ~ 1e-3 relative.
  const double a = 2e-3, beta = M_PI / 6., sigma = 1e6;
  const auto   far = griffith_stress({0., 1000. * a}, a, beta, sigma);
  EXPECT_NEAR(far[0], 0., 1e-4 * sigma);
  EXPECT_NEAR(far[1], 0., 1e-4 * sigma);
  EXPECT_NEAR(far[3], sigma, 1e-4 * sigma);
  const fracture::TipFrame right({a * std::cos(beta), a * std::sin(beta)},
                                 {std::cos(beta), std::sin(beta)});
  for (const double side : {1., -1.})
    {
      const auto s = right.tensor_to_local(
        griffith_stress(right.to_global({-0.5 * a, side * 1e-9 * a}), a, beta, sigma));
      EXPECT_NEAR(s[3], 0., 1e-6 * sigma);
      EXPECT_NEAR(s[1], 0., 1e-6 * sigma);
    }
  const double r = 1e-6 * a;
  const auto   s = right.tensor_to_local(griffith_stress(right.to_global({r, 0.}), a, beta, sigma));
  const auto   K = fracture::inclined_griffith_sif(sigma, a, beta);
  EXPECT_NEAR(s[3] * std::sqrt(2. * M_PI * r) / K.K_I, 1., 1e-3);
  EXPECT_NEAR(s[1] * std::sqrt(2. * M_PI * r) / K.K_II, 1., 1e-3);
}

namespace
{
  const char *variant_name(const DsifParameters &p)
  {
    const bool gauss = p.integration == DsifParameters::Integration::gauss;
    const bool mls   = p.stress == DsifParameters::StressSource::mls;
    return gauss ? (mls ? "gauss/mls" : "gauss/collapsed") :
                   (mls ? "particles/mls" : "particles/collapsed");
  }

  /// The four combinations of Stress and Integration, the default first.
  std::vector<DsifParameters> all_variants(const DsifParameters &base)
  {
    std::vector<DsifParameters> variants;
    for (const auto integration :
         {DsifParameters::Integration::gauss, DsifParameters::Integration::particles})
      for (const auto source :
           {DsifParameters::StressSource::collapsed, DsifParameters::StressSource::mls})
        {
          DsifParameters p = base;
          p.integration    = integration;
          p.stress         = source;
          variants.push_back(p);
        }
    return variants;
  }
} // namespace

TEST(PdStatic, InclinedGriffithCrack)
{
  // A Griffith crack, a = 2 mm, at beta = 30 degrees in a 12 x 12 mm plate,
  // d = 0.1 mm, delta = 0.4 mm (14 400 particles), static PD solution by
  // dynamic relaxation (residual 1e-6). Finite size: the plate edges carry
  // the exact traction sigma n of the infinite-plate Westergaard field
  // (remote sigma = 1 MPa along y), so the continuum solution of this plate
  // IS the infinite-plate one, K_I = sigma sqrt(pi a) cos^2 beta,
  // K_II = sigma sqrt(pi a) sin beta cos beta, with no correction factor to
  // estimate (a Tada factor on a projected length would itself be uncertain
  // to ~0.5 % at a/b = 0.3). Domains A circle 0.8/1.0 mm (r1 = 2 delta),
  // B circle 1.0/1.4 mm; both tips.
  //
  // Tolerance 2 % (the brief's) on the default (Gauss points, collapsed
  // stress), with and without the volume correction: the PD discretisation
  // error of K at 20 spacings per crack half-length (measured <= 0.4 %).
  // The MLS-stress variant is guarded at 3 %: its K_II is measured 2.6 %
  // low on A (1.0 % on B), the PD displacement near the crack faces
  // differing from the continuum one that C : grad u assumes.
  const double a = 2e-3, beta = M_PI / 6., sigma = 1e6, d = 1e-4, L = 12e-3;
  auto         domain = rectangle(-0.5 * L, -0.5 * L, 0.5 * L, 0.5 * L);
  const Point2 end{a * std::cos(beta), a * std::sin(beta)};
  domain.cracks.push_back(crack(end * -1., end, true, true));
  const auto     K = fracture::inclined_griffith_sif(sigma, a, beta);
  DsifParameters base;
  base.domains = DsifParameters::parse_domains("A: circle 0.8e-3 1.0e-3; B: circle 1.0e-3 1.4e-3");
  base.normalisation_length = a;
  base.reference_stress     = sigma;
  for (const bool correction : {false, true})
    {
      Plate      plate(domain, d, particles::Arrangement::regular, correction);
      const auto bc = traction_loads(plate, L, [&](const Point2 &x) {
        return griffith_stress(x, a, beta, sigma);
      });
      const double        lambda = dynamics::estimate_max_eigenvalue(*plate.forces, rho, bc.fixed);
      std::vector<double> u;
      const auto          t_dr = Clock::now();
      const auto result = dynamics::dynamic_relaxation(*plate.forces, bc, rho, lambda, 1e-6, 20000, u);
      std::printf("static%s: %zu particles, dynamic relaxation %zu iterations (residual %.1e) in "
                  "%.2f s\n",
                  correction ? " (volume correction)" : "", plate.size(), result.iterations,
                  result.residual, seconds_since(t_dr));
      std::vector<double> force, stress;
      plate.forces->evaluate(u, force);
      plate.forces->collapsed_stress(u, stress);
      for (const auto &parameters : all_variants(base))
        {
          coupling::PdSifExtractor extractor(plate.positions, plate.volumes, domain, elastic(), rho,
                                             plate.horizon, parameters);
          EXPECT_TRUE(extractor.warnings().empty());
          const bool gauss = parameters.integration == DsifParameters::Integration::gauss;
          const bool mls   = parameters.stress == DsifParameters::StressSource::mls;
          for (const auto &row : extractor.extract(0., u, {}, stress))
            {
              std::printf("  %-19s tip %u %s: K_I/K_ref %.4f, K_II/K_ref %.4f (K_I_norm %.4f)\n",
                          variant_name(parameters), row.tip, row.domain.c_str(), row.K_I / K.K_I,
                          row.K_II / K.K_II, row.K_I_norm);
              EXPECT_NEAR(row.K_I_norm, row.K_I / (sigma * std::sqrt(M_PI * a)), 1e-12);
              if (gauss)
                {
                  EXPECT_NEAR(row.K_I / K.K_I, 1., 0.02);
                  EXPECT_NEAR(row.K_II / K.K_II, 1., mls ? 0.03 : 0.02);
                }
            }
        }
    }
}

// ------------------------------------------------------------- Freund's crack

TEST(PdDynamic, StepWaveOnSemiInfiniteCrack)
{
  // A 24 x 24 mm plate, d = 0.1 mm, delta = 0.4 mm (57 600 particles), an
  // edge crack along y = 12 mm from the left edge to the tip at x = 12 mm;
  // sigma_0 H(t) on the top and bottom edges; rollers (u_x = 0) on both
  // sides, so that the incident wave is an exact plane wave and the side
  // edges act as symmetry planes. The two waves meet at the crack plane at
  // t0 = (H/2 - d/2) / c_d (the load layer's centre is d/2 inside), from
  // when the tip sees a semi-infinite crack whose faces carry the pressure
  // p = 2 sigma_0 (THEORY.md sec. 4): Freund's K_I(t - t0).
  //
  // Valid window, per q-domain with outer radius R (A: circle 0.8/1.2 mm,
  // R = 1.2 mm; C: square 1.6/2.4 mm, R = 1.7 mm):
  //  - end t0 + (24 mm - R)/c_d: the first waves from other features (the
  //    mirror tip of the left symmetry plane at 2a = 24 mm, the right
  //    symmetry plane 2 (W - a) = 24 mm, the top and bottom edges H = 24 mm
  //    there and back) reach the domain's outer boundary;
  //  - start t0 + 3 R/c_d: the PD step front is dispersive; its ringing
  //    (wavelength ~ (delta^2 L)^(1/3) ~ 1.2 mm after L = 12 mm of travel,
  //    i.e. ~ R) makes K oscillate about Freund's curve by 5 % while the
  //    first oscillations cross the domain (measured 0.955 at t - t0 =
  //    0.32 us on C); by three domain transits it is within 2 %.
  // Tolerance 3 % (the brief's) on the Gauss variants (both stresses);
  // measured max 1.9 %. Nodal integration is only reported: on A (ramp 4
  // spacings) it runs 5-6 % low.
  const double d = 1e-4, W = 24e-3, H = 24e-3, a = 12e-3, sigma = 1e6;
  auto         domain = rectangle(0., 0., W, H);
  domain.cracks.push_back(crack({0., 0.5 * H}, {a, 0.5 * H}, false, true));
  Plate             plate(domain, d, particles::Arrangement::regular);
  parameters::Loads loads;
  loads.tractions        = {{"top", 0., sigma}, {"bottom", 0., -sigma}};
  loads.fixed_x_edges    = {"left", "right"};
  loads.constraint_layer = 0.25; // one particle column
  const auto bc = dynamics::make_boundary_conditions(domain, plate.positions, plate.volumes, d,
                                                     plate.horizon, loads);
  const double lambda = dynamics::estimate_max_eigenvalue(*plate.forces, rho, bc.fixed);
  const double dt     = 0.7 * dynamics::critical_time_step(lambda);
  dynamics::CentralDifference integrator(*plate.forces, bc, plate.volumes, rho, dt,
                                         [](double) { return 1.; });
  DsifParameters base;
  base.domains = DsifParameters::parse_domains("A: circle 0.8e-3 1.2e-3; C: square 1.6e-3 2.4e-3");
  const auto variants = all_variants(base);
  std::vector<std::unique_ptr<coupling::PdSifExtractor>> extractors;
  for (const auto &p : variants)
    extractors.push_back(std::make_unique<coupling::PdSifExtractor>(
      plate.positions, plate.volumes, domain, elastic(), rho, plate.horizon, p));
  const double c_d   = fracture::wave_speeds(elastic(), rho).dilatational;
  const double t0    = (0.5 * H - 0.5 * d) / c_d;
  const double t_end = t0 + (24e-3 - base.domains[0].support_radius()) / c_d;
  // Largest |K/K_Freund - 1| per variant and domain over its window.
  std::vector<std::vector<double>> worst(variants.size(), std::vector<double>(2, 0.));
  std::vector<std::vector<double>> worst_time(variants.size(), std::vector<double>(2, 0.));
  std::vector<std::size_t>         n_checked(2, 0);
  dynamics::State state;
  integrator.initialize(state);
  std::vector<double> stress;
  double              force_seconds = 0., stress_seconds = 0.;
  while (state.time < t_end)
    {
      const auto t_step = Clock::now();
      integrator.step(state);
      force_seconds += seconds_since(t_step);
      const auto t_stress = Clock::now();
      plate.forces->collapsed_stress(state.displacement, stress);
      stress_seconds += seconds_since(t_stress);
      const double K_ref = fracture::freund_mode_I_sif(2. * sigma, state.time - t0, elastic(), rho);
      for (std::size_t v = 0; v < variants.size(); ++v)
        {
          const auto rows =
            extractors[v]->extract(state.time, state.displacement, state.acceleration, stress);
          for (std::size_t k = 0; k < rows.size(); ++k)
            {
              const double R = base.domains[k].support_radius();
              if (state.time < t0 + 3. * R / c_d || state.time > t0 + (24e-3 - R) / c_d)
                continue;
              const double e = std::abs(rows[k].K_I / K_ref - 1.);
              if (v == 0)
                ++n_checked[k];
              if (e > worst[v][k])
                worst[v][k] = e, worst_time[v][k] = state.time - t0;
            }
        }
    }
  for (std::size_t v = 0; v < variants.size(); ++v)
    for (std::size_t k = 0; k < 2; ++k)
      {
        std::printf("Freund %-19s %s: max |K_I/K_Freund - 1| = %.2f %% (at t - t0 = %.3f us, %zu "
                    "steps checked)\n",
                    variant_name(variants[v]), base.domains[k].name.c_str(), 100. * worst[v][k],
                    1e6 * worst_time[v][k], n_checked[k]);
        if (variants[v].integration == DsifParameters::Integration::gauss)
          {
            EXPECT_LT(worst[v][k], 0.03);
          }
      }
  EXPECT_GT(n_checked[0], 80u); // the window holds many steps
  EXPECT_GT(n_checked[1], 80u);
  std::printf("Freund: %zu particles, %zu steps; force loop %.2f s, collapsed stress %.2f s, "
              "extraction (2 domains) %.3f s per variant\n",
              plate.size(), state.step, force_seconds, stress_seconds,
              extractors[0]->extraction_seconds());
}

// ------------------------------------------------- path independence, case 1

TEST(PdDynamic, PathIndependenceCaseOne)
{
  // Case 1's plate (30 x 60 mm, crack tips (+-5, +-5) mm, sigma_0 H(t) on
  // top and bottom, sides free) at d = 0.2 mm, delta = 0.8 mm (45 000
  // particles), regular and irregular (beta_irr = 0.3), 0 to 16 us.
  // The seed's domains scaled to this horizon, each with its ramp at least
  // 2 delta from the tip and 4 spacings wide: A circle 1.6/2.4 mm, B circle
  // 2.4/3.2 mm, C square 3.2/4.8 mm (full sides). K sampled every 5 steps.
  // Tolerances: the three domains agree within 3 % of the peak (the
  // brief's) at both tips, for both stresses (measured: 0.6 % collapsed,
  // 1.6 % MLS); the two tips, equal by symmetry in the continuum, agree
  // within 3.5 % of the peak (measured 2.6 %: they see different particle
  // arrangements, the regular lattice's row of particles on the crack line
  // lies on the upper face of one tip and the lower face of the other).
  const double d = 2e-4, sigma = 1e6;
  auto         domain = rectangle(-15e-3, -30e-3, 15e-3, 30e-3);
  domain.cracks.push_back(crack({-5e-3, -5e-3}, {5e-3, 5e-3}, true, true));
  DsifParameters base;
  base.domains = DsifParameters::parse_domains(
    "A: circle 1.6e-3 2.4e-3; B: circle 2.4e-3 3.2e-3; C: square 3.2e-3 4.8e-3");
  base.normalisation_length = 7.07e-3;
  for (const auto arrangement : {particles::Arrangement::regular, particles::Arrangement::irregular})
    {
      Plate             plate(domain, d, arrangement);
      parameters::Loads loads;
      loads.tractions = {{"top", 0., sigma}, {"bottom", 0., -sigma}};
      const auto bc = dynamics::make_boundary_conditions(domain, plate.positions, plate.volumes, d,
                                                         plate.horizon, loads);
      const double lambda = dynamics::estimate_max_eigenvalue(*plate.forces, rho, bc.fixed);
      const double dt     = 0.7 * dynamics::critical_time_step(lambda);
      dynamics::CentralDifference integrator(*plate.forces, bc, plate.volumes, rho, dt,
                                             [](double) { return 1.; });
      std::vector<DsifParameters> variants(2, base);
      variants[0].stress = DsifParameters::StressSource::collapsed;
      variants[1].stress = DsifParameters::StressSource::mls;
      std::vector<std::unique_ptr<coupling::PdSifExtractor>> extractors;
      for (const auto &p : variants)
        extractors.push_back(std::make_unique<coupling::PdSifExtractor>(
          plate.positions, plate.volumes, domain, elastic(), rho, plate.horizon, p));
      // history[v][time] = rows
      std::vector<std::vector<std::vector<coupling::SifRow>>> history(variants.size());
      dynamics::State                                         state;
      integrator.initialize(state);
      std::vector<double> stress;
      double              force_seconds = 0.;
      while (state.time < 16e-6)
        {
          const auto t_step = Clock::now();
          integrator.step(state);
          force_seconds += seconds_since(t_step);
          if (state.step % 5 != 0)
            continue;
          plate.forces->collapsed_stress(state.displacement, stress);
          for (std::size_t v = 0; v < variants.size(); ++v)
            history[v].push_back(
              extractors[v]->extract(state.time, state.displacement, state.acceleration, stress));
        }
      for (std::size_t v = 0; v < variants.size(); ++v)
        {
          const auto &h = history[v];
          double      peak[2] = {0., 0.}, spread[2][2] = {{0., 0.}, {0., 0.}}, tips[2] = {0., 0.};
          for (const auto &rows : h)
            for (const auto &r : rows)
              peak[0] = std::max(peak[0], std::abs(r.K_I_norm)),
              peak[1] = std::max(peak[1], std::abs(r.K_II_norm));
          for (const auto &rows : h)
            {
              ASSERT_EQ(rows.size(), 6u); // 2 tips x 3 domains
              for (unsigned int tip = 0; tip < 2; ++tip)
                for (int mode = 0; mode < 2; ++mode)
                  {
                    double lo = 1e300, hi = -1e300;
                    for (std::size_t k = 0; k < 3; ++k)
                      {
                        const auto  &r = rows[3 * tip + k];
                        const double K = mode == 0 ? r.K_I_norm : r.K_II_norm;
                        lo = std::min(lo, K), hi = std::max(hi, K);
                        const auto  &o = rows[3 * (1 - tip) + k];
                        tips[mode]     = std::max(tips[mode],
                                              std::abs(K - (mode == 0 ? o.K_I_norm : o.K_II_norm)));
                      }
                    spread[tip][mode] = std::max(spread[tip][mode], hi - lo);
                  }
            }
          std::printf("case 1 %-9s %-19s: peak K_I_norm %.3f, K_II_norm %.3f; domain spread / peak: "
                      "tip 0 %.2f %% / %.2f %%, tip 1 %.2f %% / %.2f %%; tips differ %.2f %% / "
                      "%.2f %%\n",
                      arrangement_name(arrangement), variant_name(variants[v]), peak[0], peak[1],
                      100. * spread[0][0] / peak[0], 100. * spread[0][1] / peak[1],
                      100. * spread[1][0] / peak[0], 100. * spread[1][1] / peak[1],
                      100. * tips[0] / peak[0], 100. * tips[1] / peak[1]);
          EXPECT_GT(peak[0], 1.); // the load did reach the tips
          for (int tip = 0; tip < 2; ++tip)
            for (int mode = 0; mode < 2; ++mode)
              EXPECT_LT(spread[tip][mode] / peak[mode], 0.03);
          EXPECT_LT(tips[0] / peak[0], 0.035);
          EXPECT_LT(tips[1] / peak[1], 0.035);
        }
      std::printf("case 1 %s: %zu particles, %zu steps, force loop %.2f s; %zu extractions "
                  "(6 tip-domains) %.2f s collapsed / %.2f s mls\n",
                  arrangement_name(arrangement), plate.size(), state.step, force_seconds,
                  extractors[0]->n_extractions(), extractors[0]->extraction_seconds(),
                  extractors[1]->extraction_seconds());
    }
}

// ------------------------------------------------------- wiring into PdSolver

TEST(PdSolverCoupling, ChenProblemWritesTheCsv)
{
  // Chen's plate (CASES.md case 4: 20 x 40 mm, 2a = 4.8 mm, sigma_0 H(t) on
  // top and bottom) from its gmsh file, d = 0.2 mm, delta = 0.8 mm (20 000
  // particles), 0 to 6 us, K every 0.5 us through attach_to_solver().
  // Checks, exact unless said: the header; one row per output time, tip and
  // domain; output times at t = 0 and at the first step past each multiple
  // of 0.5 us; K = 0 (|K| < 1e-3 of the final K_I) before the first wave
  // reaches the crack at 20 mm / c_d = 2.73 us (explicit steps let a
  // numerical precursor through, hence not exactly 0); then pure mode I:
  // |K_II| < 2 % of K_I and the two tips equal within 2 % (the plate and
  // the lattice are symmetric; 2 % covers the domain-to-domain discretisation
  // differences measured in PathIndependenceCaseOne).
  parameters::Case c;
  c.geometry.mesh_file            = std::string(PERIDSIF_SOURCE_DIR) + "/meshes/chen.geo";
  c.geometry.crack_groups         = {"crack"};
  c.peridynamics.particle_spacing = 2e-4;
  c.loads.tractions               = {{"top", 0., 1e6}, {"bottom", 0., -1e6}};
  c.time.end_time                 = 6e-6;
  c.output.write_fields           = false;
  c.output.progress_interval      = 0.;
  const std::string directory =
    (std::filesystem::temp_directory_path() / "peridsif_test_coupling_chen").string();
  std::filesystem::remove_all(directory);
  solver::PdSolver solver(c, directory);
  DsifParameters   p;
  p.domains = DsifParameters::parse_domains("A: circle 0.8e-3 1.2e-3; C: square 1.6e-3 2.4e-3");
  p.output_interval      = 0.5e-6;
  p.normalisation_length = 2.4e-3;
  const auto extractor = coupling::attach_to_solver(solver, p, c.peridynamics.horizon(), directory);
  ASSERT_EQ(extractor->frames().size(), 2u);
  solver.run();

  std::ifstream in(directory + "/pd_dsif.csv");
  ASSERT_TRUE(in.good());
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "time,tip,domain,K_I,K_II,K_I_norm,K_II_norm,tip_x,tip_y,speed");
  const auto rows = read_rows(in);
  const double dt = solver.time_step();
  ASSERT_EQ(rows.size(), 13u * 4u); // t = 0, 0.5, ..., 6 us; 2 tips x 2 domains
  EXPECT_EQ(extractor->n_extractions(), 13u);
  const double K_final = rows.back().K_I;
  EXPECT_GT(K_final, 0.);
  for (std::size_t n = 0; n < 13; ++n)
    for (std::size_t k = 0; k < 4; ++k)
      {
        const auto &r = rows[4 * n + k];
        EXPECT_EQ(r.tip, k / 2);
        EXPECT_EQ(r.domain, k % 2 == 0 ? "A" : "C");
        EXPECT_GE(r.time, n * 0.5e-6 - 1e-3 * dt);
        EXPECT_LT(r.time, n * 0.5e-6 + dt);
        EXPECT_NEAR(r.K_I_norm, r.K_I / (1e6 * std::sqrt(M_PI * 2.4e-3)), 1e-9 * std::abs(r.K_I_norm));
        // stationary tips: where the crack ends, speed 0
        EXPECT_NEAR(r.tip_x, (k / 2 == 0 ? -1. : 1.) * 2.4e-3, 1e-12);
        EXPECT_EQ(r.tip_y, 0.);
        EXPECT_EQ(r.speed, 0.);
        if (r.time < 2.5e-6)
          {
            EXPECT_LT(std::abs(r.K_I), 1e-3 * K_final);
            EXPECT_LT(std::abs(r.K_II), 1e-3 * K_final);
          }
        if (r.time > 4e-6)
          {
            EXPECT_LT(std::abs(r.K_II), 0.02 * r.K_I);
            const auto &other = rows[4 * n + (k + 2) % 4];
            EXPECT_NEAR(r.K_I / other.K_I, 1., 0.02);
          }
      }
  std::printf("Chen via PdSolver: K_I_norm at 6 us = %.3f; %zu extractions in %.3f s (MLS set-up "
              "%.2f s)\n",
              rows.back().K_I_norm, extractor->n_extractions(), extractor->extraction_seconds(),
              extractor->setup_seconds());
  std::filesystem::remove_all(directory);
}

TEST(PdSolverCoupling, ZeroSpeedGivesTheStationaryRunBitForBit)
{
  // Chen's plate at d = 0.2 mm to 4 us, once with stationary cracks and once
  // with both tips "running" at 0 m/s from t = 0: no bond is scheduled, no
  // layout changes, so every K is the same double (EXPECT_EQ).
  parameters::Case c;
  c.geometry.mesh_file            = std::string(PERIDSIF_SOURCE_DIR) + "/meshes/chen.geo";
  c.geometry.crack_groups         = {"crack"};
  c.peridynamics.particle_spacing = 2e-4;
  c.loads.tractions               = {{"top", 0., 1e6}, {"bottom", 0., -1e6}};
  c.time.end_time                 = 4e-6;
  c.output.write_fields           = false;
  c.output.progress_interval      = 0.;
  DsifParameters p;
  p.domains         = DsifParameters::parse_domains("A: circle 0.8e-3 1.2e-3");
  p.output_interval = 0.5e-6;
  std::vector<std::vector<coupling::SifRow>> runs;
  for (const bool prescribed : {false, true})
    {
      const std::string directory =
        (std::filesystem::temp_directory_path() / "peridsif_test_zero_speed").string();
      std::filesystem::remove_all(directory);
      solver::PdSolver solver(c, directory);
      growth::CrackGrowthParameters g;
      if (prescribed)
        {
          g.mode        = growth::CrackGrowthParameters::Mode::prescribed;
          g.tips        = {0, 1};
          g.speed_table = {{0., 0.}};
        }
      solver.set_crack_growth(g);
      coupling::attach_to_solver(solver, p, c.peridynamics.horizon(), directory);
      solver.run();
      EXPECT_EQ(solver.bond_cutter() != nullptr, prescribed);
      if (prescribed)
        EXPECT_EQ(solver.bond_cutter()->n_scheduled(), 0u);
      std::ifstream in(directory + "/pd_dsif.csv");
      std::string   header;
      std::getline(in, header);
      runs.push_back(read_rows(in));
      std::filesystem::remove_all(directory);
    }
  ASSERT_EQ(runs[0].size(), runs[1].size());
  ASSERT_GT(runs[0].size(), 0u);
  for (std::size_t k = 0; k < runs[0].size(); ++k)
    {
      EXPECT_EQ(runs[0][k].K_I, runs[1][k].K_I);
      EXPECT_EQ(runs[0][k].K_II, runs[1][k].K_II);
    }
}

TEST(PdSolverCoupling, RunningCrackCaseFive)
{
  // CASES.md case 5 at d = 0.2 mm (delta = 0.8 mm, 240 000 particles): the
  // edge crack's tip at the origin starts to run along +x at v = 0.3 c_R at
  // t_s = t0 + 1 us, t0 = 30 mm / c_d the arrival of the two step waves.
  // Reference: Freund's K_I = K_stat(t - t0) before t_s and
  // k(v) K_stat(t - t0) after (sigma* = 2 sigma_0, k exact), valid until
  // the waves diffracted at the right-hand corners of the loaded edges reach
  // the running tip (10.8 us; computed below).
  // Tolerance 5 % (the issue's) on every output time of the window
  // t0 + 0.5 us to 10.8 us, except the 0.5 us after the start of motion: the
  // first 0.5 us of the wave front (the PD front is smeared over a few
  // horizons, 0.8 mm = 0.11 us here, and the field near the tip takes a few
  // transits of the q-domain to reach Freund's sqrt(t) form), and the 0.5 us
  // after t_s, in which the discrete crack, cut bond by bond, and the near-tip
  // field pass from the stationary to the running form (the q-domain's outer
  // radius, 3.2 mm, is crossed by shear waves in 1 us; the fields inside it
  // change first). Measured deviations are printed.
  const fracture::ElasticConstants material = elastic();
  const auto   speeds = fracture::wave_speeds(material, rho);
  const double t0     = 0.03 / speeds.dilatational;
  const double t_s    = t0 + 1e-6;
  const double v      = 0.3 * speeds.rayleigh;
  // The corner (80, 30) mm radiates from t = 0; it reaches the tip at
  // x(t) = v (t - t_s) when c_d t = |(80 mm - x(t), 30 mm)|.
  double t_valid = t_s;
  while (speeds.dilatational * t_valid <
         std::hypot(0.08 - v * (t_valid - t_s), 0.03))
    t_valid += 1e-9;
  parameters::Case c;
  c.geometry.mesh_file            = std::string(PERIDSIF_SOURCE_DIR) + "/meshes/running_crack.geo";
  c.geometry.crack_groups         = {"crack"};
  c.peridynamics.particle_spacing = 2e-4;
  c.loads.tractions               = {{"top", 0., 1e6}, {"bottom", 0., -1e6}};
  c.time.end_time                 = t_valid;
  c.output.write_fields           = false;
  c.output.progress_interval      = 0.;
  const std::string directory =
    (std::filesystem::temp_directory_path() / "peridsif_test_running_crack").string();
  std::filesystem::remove_all(directory);
  solver::PdSolver solver(c, directory);
  growth::CrackGrowthParameters g;
  g.mode        = growth::CrackGrowthParameters::Mode::prescribed;
  g.tips        = {0};
  g.start_time  = t_s;
  g.speed_table = {{t_s, v}};
  solver.set_crack_growth(g);
  DsifParameters p;
  p.domains              = DsifParameters::parse_domains("B: circle 2.4e-3 3.2e-3");
  p.output_interval      = 1e-7;
  p.normalisation_length = 0.08;
  const auto extractor   = coupling::attach_to_solver(solver, p, c.peridynamics.horizon(), directory);
  solver.run();
  {
    // The energy balance with the strain energy of the cut bonds booked as
    // dissipated: round-off, 1e-10 as for a stationary crack. The cut's
    // energy is the bilinear form between the two steps' displacements
    // (PdSolver::step_energy), which is what the cut takes out of the
    // central-difference invariant; booked at the new displacement alone it
    // was first order in dt (0.79 % at the default step, 0.35 % at half of
    // it). The dissipated energy itself is a few % of the work (so a cut
    // whose energy was not booked would fail by far).
    const auto  &e     = solver.final_energy();
    const double input = e.initial + e.external_work;
    std::cout << "energy balance " << solver.worst_energy_balance() << ", dissipated "
              << e.dissipated / input << " of the work" << std::endl;
    EXPECT_LT(std::abs(solver.worst_energy_balance()), 1e-10);
    EXPECT_GT(e.dissipated / input, 0.02);
    EXPECT_FALSE(solver.energy_balance_exceeded());
  }
  std::ifstream in(directory + "/pd_dsif.csv");
  std::string   header;
  std::getline(in, header);
  const auto   rows = read_rows(in);
  const double k    = fracture::freund_k(v, material, rho);
  double       worst = 0., sum2 = 0.;
  std::size_t  n     = 0;
  for (const auto &r : rows)
    {
      // the tip is where the path says, with the speed it has
      const double x = r.time > t_s ? v * (r.time - t_s) : 0.;
      EXPECT_NEAR(r.tip_x, x, 1e-9);                        // the CSV's 10 digits
      EXPECT_NEAR(r.speed, r.time > t_s ? v : 0., 1e-9 * v);
      if (r.time < t0 + 0.5e-6 || (r.time > t_s && r.time < t_s + 0.5e-6))
        continue;
      const double K_stat = fracture::freund_mode_I_sif(2e6, r.time - t0, material, rho);
      const double ref    = r.time > t_s ? k * K_stat : K_stat;
      const double e      = r.K_I / ref - 1.;
      worst               = std::max(worst, std::abs(e));
      sum2 += e * e;
      ++n;
      EXPECT_NEAR(e, 0., 0.05) << "t = " << r.time;
      EXPECT_LT(std::abs(r.K_II), 0.01 * ref); // pure mode I
    }
  EXPECT_GT(n, 40u);
  std::printf("case 5, d = 0.2 mm, v = 0.3 c_R: K_I against Freund (k = %.4f) over %.2f to %.2f us: "
              "RMS %.2f %%, max %.2f %% (%zu times); %zu of %zu bonds cut; DSIF %.2f s\n",
              k, (t0 + 0.5e-6) * 1e6, t_valid * 1e6, 100. * std::sqrt(sum2 / n), 100. * worst, n,
              solver.bond_cutter()->n_cut(), solver.bond_cutter()->n_scheduled(),
              extractor->extraction_seconds());
  std::filesystem::remove_all(directory);
}

TEST(PdSolverCoupling, RestartAfterAFailureGivesTheSameCsv)
{
  // In one process (so that the sanitizers see the solver, the checkpoint
  // and the output code): case 5's geometry at d = 2 mm with its tip
  // running from 3 us, checkpoints every 1 us. A run that fails at 5.5 us
  // (an exception from its per-step callback, after the checkpoint at
  // 5 us), restarted into a new solver, writes the pd_dsif.csv of a run that
  // went through, byte for byte; its energy balance is that run's too.
  parameters::Case c;
  c.geometry.mesh_file            = std::string(PERIDSIF_SOURCE_DIR) + "/meshes/running_crack.geo";
  c.geometry.crack_groups         = {"crack"};
  c.peridynamics.particle_spacing = 2e-3;
  c.loads.tractions               = {{"top", 0., 1e6}, {"bottom", 0., -1e6}};
  c.time.end_time                 = 8e-6;
  c.output.field_interval         = 2e-6;
  c.output.progress_interval      = 0.;
  growth::CrackGrowthParameters g;
  g.mode        = growth::CrackGrowthParameters::Mode::prescribed;
  g.tips        = {0};
  g.start_time  = 3e-6;
  g.speed_table = {{3e-6, 1000.}};
  DsifParameters p;
  p.domains              = DsifParameters::parse_domains("B: circle 1.6e-2 2.4e-2");
  p.output_interval      = 5e-7;
  p.normalisation_length = 0.08;
  const auto root        = std::filesystem::temp_directory_path() / "peridsif_test_restart_solver";
  std::filesystem::remove_all(root);
  const auto run = [&](const std::string &name, const bool restart, const double fail_at) {
    const std::string directory = (root / name).string();
    solver::PdSolver  solver(c, directory);
    solver.set_crack_growth(g);
    solver.set_checkpointing({1e-6, "case 5 at d = 2 mm", restart});
    const auto extractor = coupling::attach_to_solver(solver, p, c.peridynamics.horizon(), directory);
    solver.on_step       = [fail_at, previous = solver.on_step](const dynamics::State &state) {
      previous(state);
      if (state.time > fail_at)
        throw Error("a failure at 5.5 us");
    };
    solver.run();
    return solver.worst_energy_balance();
  };
  const double never   = 1.;
  const double balance = run("through", false, never);
  EXPECT_THROW(run("cut", false, 5.5e-6), Error);
  EXPECT_EQ(run("cut", true, never), balance);
  std::ifstream through(root / "through" / "pd_dsif.csv"), cut(root / "cut" / "pd_dsif.csv");
  std::ostringstream a, b;
  a << through.rdbuf();
  b << cut.rdbuf();
  EXPECT_GT(a.str().size(), 1000u);
  EXPECT_EQ(a.str(), b.str());
  // a checkpoint of another case is refused
  solver::PdSolver other(c, (root / "cut").string());
  other.set_crack_growth(g);
  other.set_checkpointing({1e-6, "another case", true});
  EXPECT_THROW(other.run(), Error);
}
