/**
 * @file test_cross_check.cc
 * The cross-check (issue: paired PD/FEM runs with reports and plots): the
 * metrics and the DSIF-history reader on curves with known answers, the
 * analytic references against THEORY.md sec. 4, the case-file subsection, and
 * coarse versions of the four cases of CASES.md run end to end, checking the
 * files, the metrics (with tolerances stated for the coarse resolution) and
 * the plots.
 */
#include <peridsif/base/exceptions.h>
#include <peridsif/base/parameters.h>
#include <peridsif/crosscheck/comparison.h>
#include <peridsif/crosscheck/run_cross_check.h>
#include <peridsif/geometry/domain.h>

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

using namespace peridsif;
using namespace peridsif::crosscheck;
namespace fs = std::filesystem;

namespace
{
  const std::string header = "time,tip,domain,K_I,K_II,K_I_norm,K_II_norm\n";

  fs::path scratch(const std::string &name)
  {
    const fs::path dir = fs::temp_directory_path() / ("peridsif-test-cross-check-" + name);
    fs::remove_all(dir);
    fs::create_directories(dir);
    return dir;
  }

  std::string write(const fs::path &file, const std::string &text)
  {
    std::ofstream(file) << text;
    return file.string();
  }

  /// A history with two tips and domains A, B: K_I = f(t) (1 + e), K_II = -f(t) / 2,
  /// tip 2 = tip 1, domain B = domain A + db.
  std::string history(const fs::path &file, const double dt, const std::size_t n, const double e,
                      const double db = 0.)
  {
    std::ostringstream s;
    s << header << std::setprecision(17);
    for (std::size_t k = 0; k < n; ++k)
      {
        const double t = k * dt, f = std::sin(1e5 * t) + 2e5 * t;
        for (int tip = 0; tip < 2; ++tip)
          for (const char *d : {"A", "B"})
            {
              const double shift = std::string(d) == "B" ? db : 0.;
              s << t << ',' << tip << ',' << d << ",0,0," << f * (1. + e) + shift << ','
                << -0.5 * f + shift << '\n';
            }
      }
    return write(file, s.str());
  }

  std::string message_of(const std::function<void()> &f)
  {
    try
      {
        f();
      }
    catch (const Error &e)
      {
        return e.what();
      }
    return "";
  }

  bool is_png(const fs::path &file)
  {
    std::ifstream in(file, std::ios::binary);
    char          magic[8] = {};
    in.read(magic, 8);
    return in && std::string(magic + 1, 3) == "PNG" && fs::file_size(file) > 20000;
  }

  std::map<std::string, double> checks_by_name(const Comparison &c)
  {
    std::map<std::string, double> m;
    for (const auto &check : c.checks())
      m[check.what] = check.value;
    return m;
  }
} // namespace

// --------------------------------------------------------------- the metrics

TEST(Metrics, KnownDifferencesPeaksAndSpread)
{
  // a = sin on a uniform axis, b = a + 0.01 on [0.2, 0.8] only.
  std::vector<double> t, a, b;
  for (int k = 0; k <= 100; ++k)
    {
      t.push_back(0.01 * k);
      a.push_back(std::sin(3. * t.back()));
      b.push_back(a.back() + (t.back() >= 0.2 && t.back() <= 0.8 ? 0.01 : 0.));
    }
  const Window window{0.2, 0.8};
  // Round-off only: |a - b| = 0.01 at each of the window's samples.
  const auto d = difference(t, b, a, window, 2.);
  EXPECT_NEAR(d.rms, 0.005, 1e-15);
  EXPECT_NEAR(d.max, 0.005, 1e-15);
  // Over [0, 1] the RMS is 0.01 sqrt(61 / 101) (61 of 101 samples differ).
  EXPECT_NEAR(difference(t, b, a, Window{0., 1.}, 1.).rms, 0.01 * std::sqrt(61. / 101.), 1e-15);
  const auto p = peak(t, a, Window{0., 1.});
  EXPECT_NEAR(p.time, 0.52, 1e-12); // sin(3 t) peaks at pi/6 = 0.5236: the nearest sample
  EXPECT_EQ(p.value, a[52]);
  EXPECT_NEAR(spread(t, {a, b}, Window{0., 1.}, 0.5), 0.02, 1e-15);
  EXPECT_EQ(spread(t, {a}, Window{0., 1.}, 1.), 0.);
  EXPECT_NE(message_of([&] { peak(t, a, Window{2., 3.}); }).find("no sample"), std::string::npos);
  EXPECT_NE(message_of([&] { difference(t, a, b, window, 0.); }).find("positive"),
            std::string::npos);
  EXPECT_NE(message_of([&] {
              difference(t, a, {1., 2.}, window, 1.);
            }).find("samples"),
            std::string::npos);
}

TEST(Metrics, InterpolationIsExactOnLines)
{
  const Series s{{0., 1., 3.}, {1., 3., 7.}}; // 1 + 2 t
  for (const double t : {0., 0.25, 1., 2.2, 3.})
    EXPECT_NEAR(interpolate(s, t), 1. + 2. * t, 1e-14);
  EXPECT_NE(message_of([&] { interpolate(s, 3.1); }).find("outside"), std::string::npos);
}

// ---------------------------------------------------------------- histories

TEST(DsifHistory, ReadsWhatTheRunsWriteAndRejectsTheRest)
{
  const auto        dir = scratch("history");
  const DsifHistory h(history(dir / "h.csv", 1e-7, 11, 0.));
  EXPECT_EQ(h.n_tips(), 2u);
  EXPECT_EQ(h.domains(), (std::vector<std::string>{"A", "B"}));
  ASSERT_EQ(h.times().size(), 11u);
  const auto s = h.normalised(1, "A", 1);
  EXPECT_NEAR(s.value[4], -0.5 * (std::sin(1e5 * 4e-7) + 2e5 * 4e-7), 1e-15);

  auto error = [&](const std::string &text) {
    return message_of([&] { DsifHistory(write(dir / "bad.csv", text)); });
  };
  EXPECT_NE(error("t,tip\n").find("is not a DSIF history"), std::string::npos);
  EXPECT_NE(error(header + "0,0,A,0,0,1\n").find("line 2: expected 7 fields"), std::string::npos);
  EXPECT_NE(error(header + "0,0,A,0,0,x,1\n").find("line 2: 'x' is not a finite number"),
            std::string::npos);
  EXPECT_NE(error(header + "1,0,A,0,0,1,1\n0,0,A,0,0,1,1\n").find("backwards"), std::string::npos);
  EXPECT_NE(error(header + "0,0,A,0,0,1,1\n0,0,B,0,0,1,1\n1,0,A,0,0,1,1\n2,0,A,0,0,1,1\n")
                .find("lacks some tip/domain pairs"),
            std::string::npos);
  EXPECT_NE(message_of([&] { DsifHistory((dir / "missing.csv").string()); }).find("cannot read"),
            std::string::npos);
  // A run killed half way: the incomplete last time is dropped.
  const DsifHistory cut(write(dir / "cut.csv", header + "0,0,A,0,0,1,1\n0,0,B,0,0,2,2\n"
                                                        "1,0,A,0,0,3,3\n"));
  EXPECT_EQ(cut.times().size(), 1u);
}

TEST(DsifHistory, CommonAxisIsUniformAndShared)
{
  const auto        dir = scratch("axis");
  const DsifHistory a(history(dir / "a.csv", 1e-7, 11, 0.));   // to 1.0 us
  const DsifHistory b(history(dir / "b.csv", 0.95e-7, 9, 0.)); // to 0.76 us
  const auto        axis = common_time_axis({&a, &b}, 1e-7);
  ASSERT_EQ(axis.size(), 8u); // 0, 0.1, ..., 0.7 us
  EXPECT_NEAR(axis.back(), 7e-7, 1e-20);
}

// ---------------------------------------------------------------- comparison

TEST(Comparison, RelativeErrorOfAScaledCurve)
{
  // PD = FEM (1 + 2 %) for K_I: RMS(PD - FEM) = 0.02 RMS(f) over the window,
  // exactly; K_II is the same in both; domain B = A + 0.03 (spread 0.03).
  const auto                                       dir = scratch("comparison");
  const DsifHistory                                fem(history(dir / "fem.csv", 1e-7, 161, 0.));
  std::vector<std::pair<std::string, DsifHistory>> pd;
  pd.emplace_back("pd_regular", DsifHistory(history(dir / "pd.csv", 1e-7, 161, 0.02, 0.03)));
  CrossCheckParameters p;
  p.symmetric_tips = true;
  const Window     window{4e-6, 16e-6};
  const Comparison c(fem, pd, p, window, 1e-7, AnalyticReference());
  double           sum = 0., top = 0., largest = 0.;
  int              n = 0;
  for (int k = 40; k <= 160; ++k)
    {
      const double f = std::sin(1e5 * k * 1e-7) + 2e5 * k * 1e-7;
      sum += f * f;
      top     = std::max(top, std::abs(f));
      largest = std::max(largest, std::abs(0.02 * f + 0.03 - 0.));
      ++n;
    }
  ASSERT_EQ(c.metrics().size(), 4u);
  const auto &m = c.metrics()[0]; // tip 1, K_I, but domain A is the main one: no shift
  EXPECT_EQ(m.mode, 0u);
  EXPECT_NEAR(m.difference.rms, 0.02 * std::sqrt(sum / n) / top, 1e-12);
  EXPECT_NEAR(m.fem_peak.value, top, 1e-12);
  EXPECT_NEAR(m.pd_spread, 0.03 / top, 1e-12);
  EXPECT_NEAR(m.fem_spread, 0., 1e-15);
  EXPECT_NEAR(c.metrics()[1].difference.rms, 0., 1e-15); // K_II equal
  const auto checks = checks_by_name(c);
  EXPECT_NEAR(checks.at("max |tip 1 - tip 2| / peak, PD regular, K_I"), 0., 1e-15);
  EXPECT_TRUE(c.all_passed()); // 1.2 % < 5 %, 0.03/peak < 3 %
  c.write_csv((dir / "comparison.csv").string());
  std::ifstream in(dir / "comparison.csv");
  std::string   first;
  std::getline(in, first);
  EXPECT_EQ(first, "time,tip,K_I_fem,K_II_fem,K_I_pd_regular,K_II_pd_regular,K_I_static,"
                   "K_II_static,K_I_freund");
}

// -------------------------------------------------------- analytic references

TEST(Analytic, GriffithTadaAndFreundAsInTheory)
{
  parameters::Case c; // the seed's material, plane strain
  geometry::Domain plate;
  plate.rings = {{{-0.01, -0.02}, {0.01, -0.02}, {0.01, 0.02}, {-0.01, 0.02}}};
  geometry::Crack crack;
  crack.vertices = {{-2.4e-3, 0.}, {2.4e-3, 0.}};
  crack.tips     = crack.vertices;
  plate.cracks   = {crack};
  CrossCheckParameters p;
  p.static_reference    = CrossCheckParameters::StaticReference::tada_centre;
  p.freund_arrival_time = 2.7256e-6;
  p.freund_validity     = 6.54e-7;
  const auto chen       = analytic_reference(p, c, plate, 2.4e-3, 1e6);
  // THEORY.md sec. 4: F = 1.0358 at a/b = 0.24 (4 digits given).
  EXPECT_NEAR(chen.static_K(0), 1.0358, 5e-5);
  EXPECT_EQ(chen.static_K(1), 0.);
  // Freund with p = 2 sigma_0, THEORY.md's formula written out here:
  // K_I = 2 p sqrt(c_d t (1 - 2 nu) / pi) / (1 - nu), c_d = 7337.8 m/s.
  const double tau = 0.5e-6, K0 = 1e6 * std::sqrt(M_PI * 2.4e-3);
  const double freund =
      2. * 2e6 * std::sqrt(7337.8 * tau * (1. - 2. * 0.3) / M_PI) / (1. - 0.3) / K0;
  EXPECT_NEAR(chen.transient_K(0, 2.7256e-6 + tau), freund, 1e-4 * freund); // c_d to 5 digits
  EXPECT_TRUE(std::isnan(chen.transient_K(0, 2.7256e-6 + 7e-7)));           // past its validity
  EXPECT_TRUE(std::isnan(chen.transient_K(0, 2e-6)));

  // The inclined Griffith crack at 45 degrees: K_I = K_II = K_0 / 2.
  plate.cracks[0].vertices = {{-5e-3, -5e-3}, {5e-3, 5e-3}};
  plate.cracks[0].tips     = plate.cracks[0].vertices;
  p                        = CrossCheckParameters();
  p.static_reference       = CrossCheckParameters::StaticReference::griffith;
  const auto inclined      = analytic_reference(p, c, plate, 7.0710678e-3, 1e6);
  EXPECT_NEAR(inclined.static_K(0), 0.5, 1e-8);
  EXPECT_NEAR(inclined.static_K(1), 0.5, 1e-8);
  p.static_reference = CrossCheckParameters::StaticReference::tada_centre;
  EXPECT_NE(message_of([&] { analytic_reference(p, c, plate, 7e-3, 1e6); }).find("horizontal"),
            std::string::npos);
}

// ------------------------------------------------------------- the subsection

TEST(CrossCheckParameters, VariantsAndFolderNames)
{
  const auto v = CrossCheckParameters::parse_variants(
      "alpha=0: Geometry/Mesh parameters=alpha=0 & Cross check/Pure mode I=true; "
      "alpha=30: Geometry/Mesh parameters=alpha=30");
  ASSERT_EQ(v.size(), 2u);
  EXPECT_EQ(v[0].label, "alpha=0");
  EXPECT_EQ(v[0].overrides, (std::vector<std::string>{"Geometry/Mesh parameters=alpha=0",
                                                      "Cross check/Pure mode I=true"}));
  EXPECT_EQ(folder_name("alpha=30"), "alpha_30");
  EXPECT_EQ(folder_name("d = 0.1 mm"), "d_0.1_mm");
  auto error = [](const std::string &text) {
    return message_of([&] { CrossCheckParameters::parse_variants(text); });
  };
  EXPECT_NE(error("Geometry/Mesh parameters=alpha=0").find("not of the form"), std::string::npos);
  EXPECT_NE(error("a: X/Y=1; a: X/Y=2").find("repeated"), std::string::npos);
  EXPECT_NE(error("a: alpha=3").find("Subsection/Entry=value"), std::string::npos);
  EXPECT_NE(error("a: ").find("no override"), std::string::npos);
  EXPECT_NE(error("=: X/Y=1").find("folder name"), std::string::npos);
}

// ---------------------------------------------- the four cases, coarse, end to end

namespace
{
  /// Run a coarse cross-check of @p case_name; the overrides after the case's.
  CrossCheckOutcome run_coarse(const std::string &case_name, std::vector<std::string> overrides)
  {
    overrides.insert(overrides.begin(), {"Output/Write fields=false"});
    CrossCheckOptions o;
    o.case_file        = std::string(PERIDSIF_SOURCE_DIR) + "/cross_check/" + case_name + ".prm";
    o.overrides        = overrides;
    o.output_directory = scratch(case_name).string();
    std::ostringstream log;
    o.log = &log;
    return run_cross_check(o);
  }

  /// The files every cross-check writes into @p dir.
  void expect_files(const fs::path &dir, const std::vector<std::string> &arrangements)
  {
    for (const auto &a : arrangements)
      EXPECT_TRUE(fs::exists(dir / ("pd_dsif_" + a + ".csv"))) << dir << " " << a;
    for (const char *f : {"fem_dsif.csv", "comparison.csv", "metrics.csv", "runs.csv", "report.md"})
      EXPECT_TRUE(fs::exists(dir / f)) << dir / f;
    for (const char *f : {"K_I.png", "K_II.png"})
      EXPECT_TRUE(is_png(dir / f)) << dir / f << " is not a plot";
    std::ifstream      in(dir / "report.md");
    std::ostringstream report;
    report << in.rdbuf();
    for (const char *section : {"## Runs", "## PD against FEM", "## Checks", "## Plots",
                                "## Used parameters", "![K_I](K_I.png)"})
      EXPECT_NE(report.str().find(section), std::string::npos) << section;
  }

  /// Every metric of @p c for PD run @p method and @p mode: RMS within @p rms.
  void expect_rms(const Comparison &c, const std::string &method, const unsigned int mode,
                  const double rms)
  {
    for (const auto &m : c.metrics())
      {
        if (m.method == method && m.mode == mode)
          {
            EXPECT_LE(m.difference.rms, rms)
                << method << " " << mode_name(m.mode) << " tip " << m.tip + 1;
          }
      }
  }

  /// The report says EXCEEDS exactly for the checks that exceed.
  void expect_honest_verdict(const VariantOutcome &v)
  {
    std::ifstream      in(fs::path(v.directory) / "report.md");
    std::ostringstream report;
    report << in.rdbuf();
    for (const auto &check : v.comparison->checks())
      {
        const auto at = report.str().find("| " + check.what + " |");
        ASSERT_NE(at, std::string::npos) << check.what;
        const auto line = report.str().substr(at, report.str().find('\n', at) - at);
        EXPECT_EQ(line.find("**EXCEEDS**") != std::string::npos, !check.passed()) << line;
      }
  }
} // namespace

// Case 1 at d = 0.2 mm (4 x coarser than the paper; 45,000 particles) against
// Q2 elements of 2 mm (0.2 mm at the tips). Measured: RMS(PD - FEM) <= 1.7 %
// of the peak for both modes and arrangements; the full-resolution
// target is 5 %; 2.5 % here leaves room for the irregular draw only.
TEST(CoarseCases, InclinedCrack)
{
  const auto out =
      run_coarse("inclined_crack", {"Peridynamics/Particle spacing=2e-4", "FEM/Element size=2e-3",
                                    "FEM/Tip element size=2e-4"});
  ASSERT_EQ(out.variants.size(), 1u);
  const auto &v = out.variants[0];
  expect_files(out.directory, {"regular", "irregular"});
  ASSERT_TRUE(v.comparison);
  const auto &c = *v.comparison;
  EXPECT_EQ(c.methods(), (std::vector<std::string>{"fem", "pd_regular", "pd_irregular"}));
  EXPECT_EQ(c.domains(), (std::vector<std::string>{"B", "A", "C"}));
  EXPECT_NEAR(c.window().start, 4e-6, 1e-12);
  EXPECT_NEAR(c.window().end, 16e-6, 1e-12);
  for (const char *m : {"pd_regular", "pd_irregular"})
    for (unsigned int mode = 0; mode < 2; ++mode)
      expect_rms(c, m, mode, 0.025);
  for (const auto &m : c.metrics())
    {
      // The dynamic peaks of case 1 (FEM): K_I 1.32 near 11 us, K_II 1.57 near 9.8 us.
      EXPECT_NEAR(m.fem_peak.value, m.mode == 0 ? 1.32 : 1.57, 0.02);
      EXPECT_NEAR(m.pd_peak.time, m.fem_peak.time, 0.5e-6);
      // The q-domains agree within 5 % at this resolution (the ramp of B, 0.2 mm,
      // is one spacing; C's inner half side, 0.75 mm, is inside the 0.8 mm horizon).
      EXPECT_LE(m.pd_spread, 0.05);
      EXPECT_LE(m.fem_spread, 0.01);
    }
  // Griffith: K_0 / 2 for a = 7.0711 mm; the case normalises by a = 7.07 mm.
  EXPECT_NEAR(c.analytic().static_K(0), 0.5 * std::sqrt(7.0710678 / 7.07), 1e-7);
  expect_honest_verdict(v);
}

// Case 2, the sweep with two of its angles at d = 0.2 mm: alpha = 0 is pure
// mode I (|K_II| below 1 % of K_I's peak in both models) and carries Freund's
// reference; the overlay plots are written at the top.
TEST(CoarseCases, HoleCracksSweep)
{
  const auto out = run_coarse(
      "hole_cracks",
      {"Peridynamics/Particle spacing=2e-4", "FEM/Element size=2e-3", "FEM/Tip element size=2e-4",
       "Cross check/Variants=alpha=0: Geometry/Mesh parameters=alpha=0 & Cross check/Pure mode "
       "I=true & Cross check/Freund arrival time=4.088e-6 & Cross check/Freund validity=1.26e-7; "
       "alpha=60: Geometry/Mesh parameters=alpha=60"});
  ASSERT_EQ(out.variants.size(), 2u);
  for (const auto &v : out.variants)
    {
      expect_files(v.directory, {"regular"});
      expect_honest_verdict(v);
    }
  for (const char *f : {"K_I.png", "K_II.png"})
    EXPECT_TRUE(is_png(fs::path(out.directory) / f)) << f;
  EXPECT_TRUE(fs::exists(fs::path(out.directory) / "report.md"));
  const auto &zero   = *out.variants[0].comparison;
  const auto  checks = checks_by_name(zero);
  for (const char *run : {"FEM", "PD regular"})
    for (const char *tip : {", tip 1", ", tip 2"})
      EXPECT_LE(checks.at(std::string("max |K_II| / peak |K_I|, ") + run + tip), 0.01);
  EXPECT_TRUE(zero.analytic().has_transient());
  // Measured at d = 0.2 mm: 1.4 % (alpha = 0; 7 to 11 % before the crack mouths
  // were carried into the hole), 2.8 % (alpha = 60, K_I, whose peak is small).
  expect_rms(zero, "pd_regular", 0, 0.025);
  expect_rms(*out.variants[1].comparison, "pd_regular", 0, 0.04);
  expect_rms(*out.variants[1].comparison, "pd_regular", 1, 0.03);
  // The tips are images under the half turn: the PD lattice is symmetric too
  // (measured 0.6 %), the unstructured 2 mm FEM mesh is not (1.3 %).
  EXPECT_LE(checks.at("max |tip 1 - tip 2| / peak, PD regular, K_I"), 0.01);
  EXPECT_LE(checks.at("max |tip 1 - tip 2| / peak, FEM, K_I"), 0.02);
}

// Case 3 at d = 0.2 mm, 40 us. K_II is small (a third of K_I) and its
// difference, as a fraction of its own peak, is the larger.
TEST(CoarseCases, LPlate)
{
  const auto  out = run_coarse("l_plate", {"Peridynamics/Particle spacing=2e-4",
                                           "FEM/Element size=2e-3", "FEM/Tip element size=2e-4"});
  const auto &v   = out.variants.at(0);
  expect_files(out.directory, {"regular"});
  ASSERT_TRUE(v.comparison);
  EXPECT_EQ(v.comparison->n_tips(), 1u);
  expect_rms(*v.comparison, "pd_regular", 0, 0.03);
  expect_rms(*v.comparison, "pd_regular", 1, 0.06);
  expect_honest_verdict(v);
}

// Case 4 (Chen) at d = 0.2 mm: pure mode I, symmetric tips, Tada's static value
// and Freund's early-time K_I drawn; RMS(PD - FEM) measured 2.0 %. FEM with
// 1 mm elements: on 2 mm ones (an unstructured, unsymmetric mesh of 10 x 20
// cells) its K_II reached 1.5 % of K_I.
TEST(CoarseCases, Chen)
{
  const auto  out = run_coarse("chen", {"Peridynamics/Particle spacing=2e-4",
                                        "FEM/Element size=1e-3", "FEM/Tip element size=1e-4"});
  const auto &v   = out.variants.at(0);
  expect_files(out.directory, {"regular"});
  const auto &c = *v.comparison;
  expect_rms(c, "pd_regular", 0, 0.03);
  const auto checks = checks_by_name(c);
  for (const char *run : {"FEM", "PD regular"})
    for (const char *tip : {", tip 1", ", tip 2"})
      EXPECT_LE(checks.at(std::string("max |K_II| / peak |K_I|, ") + run + tip), 0.01);
  EXPECT_NEAR(c.analytic().static_K(0), 1.0358, 5e-5);
  expect_honest_verdict(v);
}
