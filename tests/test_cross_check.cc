/**
 * @file test_cross_check.cc
 * The cross-check (issue: paired PD/FEM runs with reports and plots): the
 * metrics and the DSIF-history reader on curves with known answers, the
 * analytic references against THEORY.md sec. 4, the case-file subsection, and
 * coarse versions of the four cases of CASES.md run end to end, checking the
 * files, the metrics (with tolerances stated for the coarse resolution) and
 * the plots. Running cracks (issue 9): both DSIF headers, Freund's running
 * crack as the reference, the drop at the start of motion, the scores against
 * Freund and the numbers of the running case files, on synthetic histories
 * (no run).
 */
#include <peridsif/base/exceptions.h>
#include <peridsif/base/parameters.h>
#include <peridsif/coupling/dsif_parameters.h>
#include <peridsif/crosscheck/comparison.h>
#include <peridsif/crosscheck/run_cross_check.h>
#include <peridsif/geometry/domain.h>
#include <peridsif/growth/crack_growth.h>

#include <deal.II/base/parameter_handler.h>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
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

// ------------------------------------------------------------ running cracks

namespace
{
  const std::string running_header =
      "time,tip,domain,K_I,K_II,K_I_norm,K_II_norm,tip_x,tip_y,speed\n";

  // The seed material in plane strain, from the formulas of RUNNING_CRACKS.md
  // (independently of fracture::wave_speeds).
  const double E = 199.992e9, nu = 0.3, rho = 5000.;
  const double G   = E / (2. * (1. + nu));
  const double c_d = std::sqrt(E * (1. - nu) / (rho * (1. + nu) * (1. - 2. * nu)));
  const double c_s = std::sqrt(G / rho);

  /// c_R by bisection on (2 - x)^2 - 4 sqrt(1 - x) sqrt(1 - x c_s^2/c_d^2), x = (c_R/c_s)^2.
  double rayleigh_speed()
  {
    const double k = c_s * c_s / (c_d * c_d);
    auto         f = [&](const double x) {
      return (2. - x) * (2. - x) - 4. * std::sqrt(1. - x) * std::sqrt(1. - k * x);
    };
    double lo = 0.5, hi = 0.99;
    for (int i = 0; i < 200; ++i)
      (f(lo) * f(0.5 * (lo + hi)) <= 0. ? hi : lo) = 0.5 * (lo + hi);
    return c_s * std::sqrt(0.5 * (lo + hi));
  }

  /**
   * Freund's k(v) of RUNNING_CRACKS.md sec. 1 by a quadrature of its own: the
   * integral of S split at eta = 1/(sqrt 2 c_s), each half mapped by
   * eta = end + (middle - end) s^2 from its square-root end, 20,000-point
   * midpoint rule on each (error about 1e-9 in k).
   */
  double independent_k(const double v)
  {
    const double a = 1. / c_d, b = 1. / c_s, m = 1. / (std::sqrt(2.) * c_s), c_R = rayleigh_speed();
    auto         theta = [&](const double eta) {
      return std::atan2(4. * eta * eta * std::sqrt(std::max(0., eta * eta - a * a)) *
                                    std::sqrt(std::max(0., b * b - eta * eta)),
                                std::pow(b * b - 2. * eta * eta, 2));
    };
    double    integral = 0.;
    const int n        = 20000;
    for (const double end : {a, b})
      for (int i = 0; i < n; ++i)
        {
          const double s   = (i + 0.5) / n;
          const double eta = end + (m - end) * s * s;
          integral += theta(eta) / (1. / v - eta) * std::abs(2. * (m - end) * s) / n;
        }
    return (1. - v / c_R) / std::sqrt(1. - v / c_d) * std::exp(integral / M_PI);
  }

  /// A plate with an edge crack along y = 0 from x = -80 mm to the tip at the origin.
  geometry::Domain edge_crack_plate()
  {
    geometry::Domain plate;
    plate.rings = {{{-0.08, -0.03}, {0.08, -0.03}, {0.08, 0.03}, {-0.08, 0.03}}};
    geometry::Crack crack;
    crack.vertices       = {{-0.08, 0.}, {0., 0.}};
    crack.tips           = {{0., 0.}};
    crack.tip_directions = {{1., 0.}};
    plate.cracks         = {crack};
    return plate;
  }

  growth::CrackGrowthParameters constant_speed(const double start, const double v)
  {
    growth::CrackGrowthParameters g;
    g.mode        = growth::CrackGrowthParameters::Mode::prescribed;
    g.tips        = {0};
    g.start_time  = start;
    g.speed_table = {{start, v}};
    g.speed_text  = std::to_string(v);
    return g;
  }
} // namespace

TEST(DsifHistory, ReadsBothHeadersAndTheTipsMotion)
{
  const auto dir = scratch("motion");
  // Two tips, two domains; tip 2 runs from t = 1 at 2 m/s (positions along x).
  std::ostringstream s;
  s << running_header;
  for (int k = 0; k < 4; ++k)
    for (int tip = 0; tip < 2; ++tip)
      for (const char *d : {"A", "B"})
        {
          const double v = tip == 1 && k >= 1 ? 2. : 0.,
                       x = tip == 1 ? 0.5 + 2. * std::max(0, k - 1) : -0.5;
          s << k << ',' << tip << ',' << d << ",0,0," << k + tip << ",0," << x << ",0.25," << v
            << '\n';
        }
  const DsifHistory h(write(dir / "running.csv", s.str()));
  EXPECT_TRUE(h.has_tip_motion());
  EXPECT_TRUE(h.has_running_tip());
  EXPECT_EQ(h.domains(), (std::vector<std::string>{"A", "B"}));
  EXPECT_EQ(h.normalised(1, "B", 0).value, (std::vector<double>{1., 2., 3., 4.}));
  EXPECT_EQ(h.speed(1).value, (std::vector<double>{0., 2., 2., 2.}));
  EXPECT_EQ(h.speed(0).value, (std::vector<double>{0., 0., 0., 0.}));
  EXPECT_EQ(h.tip_position(1, 0).value, (std::vector<double>{0.5, 0.5, 2.5, 4.5}));
  EXPECT_EQ(h.tip_position(0, 1).value, (std::vector<double>{0.25, 0.25, 0.25, 0.25}));

  // The 7-column header of stationary runs (--compare-only on old results):
  // speed zero, no position.
  const DsifHistory old(history(dir / "old.csv", 1e-7, 5, 0.));
  EXPECT_FALSE(old.has_tip_motion());
  EXPECT_FALSE(old.has_running_tip());
  EXPECT_EQ(old.speed(1).value, std::vector<double>(5, 0.));
  EXPECT_NE(message_of([&] { old.tip_position(0, 0); }).find("7-column header"), std::string::npos);

  auto error = [&](const std::string &text) {
    return message_of([&] { DsifHistory(write(dir / "bad.csv", text)); });
  };
  EXPECT_NE(error(running_header + "0,0,A,0,0,1,1\n").find("line 2: expected 10 fields, found 7"),
            std::string::npos);
  EXPECT_NE(error(header + "0,0,A,0,0,1,1,0,0,0\n").find("line 2: expected 7 fields, found 10"),
            std::string::npos);
  EXPECT_NE(error(running_header + "0,0,A,0,0,1,1,0,0,-3\n").find("negative"), std::string::npos);
  EXPECT_NE(error(running_header + "0,0,A,0,0,1,1,0,x,0\n").find("'x' is not a finite number"),
            std::string::npos);
}

TEST(Analytic, FreundRunningCrackWithTheExactK)
{
  parameters::Case     c; // the seed material, plane strain
  const auto           plate = edge_crack_plate();
  CrossCheckParameters p;
  const double         t0 = 0.03 / c_d, start = t0 + 1e-6, K0 = 1e6 * std::sqrt(M_PI * 0.08);
  const double         c_R = rayleigh_speed();
  p.freund_arrival_time    = t0;
  p.freund_validity        = 6.7577656e-6;
  const auto running = analytic_reference(p, c, constant_speed(start, 0.3 * c_R), plate, 0.08, 1e6);
  ASSERT_TRUE(running.has_transient());
  EXPECT_TRUE(running.runs(0));
  EXPECT_NEAR(running.rayleigh_speed, c_R, 1e-9 * c_R); // both bisections, to round-off
  // k(v) from fracture::freund_k against this file's quadrature (1e-9
  // accurate; the fracture side's Gauss-Legendre is better than 1e-12) and
  // against the 4 digits of RUNNING_CRACKS.md's table.
  const double k = running.speed_factor;
  EXPECT_NEAR(k, independent_k(0.3 * c_R), 1e-8);
  EXPECT_NEAR(k, 0.8106, 5e-5);
  // K_stat written out (RUNNING_CRACKS.md sec. 1, plane strain), sigma* = 2 sigma_0.
  auto K_stat = [&](const double t) {
    return 2. * 2e6 * std::sqrt(c_d * t * (1. - 2. * nu) / M_PI) / (1. - nu) / K0;
  };
  // Before the start: the stationary K; from the start on: k(v) times it, t
  // still measured from the arrival (round-off: the same formula in other terms).
  for (const double t : {t0 + 0.3e-6, start - 1e-9})
    EXPECT_NEAR(running.transient_K(0, t, 0), K_stat(t - t0), 1e-12 * K_stat(t - t0)) << t;
  for (const double t : {start, start + 0.2e-6, t0 + 6.7e-6})
    EXPECT_NEAR(running.transient_K(0, t, 0), k * K_stat(t - t0), 1e-12 * K_stat(t - t0)) << t;
  EXPECT_EQ(running.transient_K(1, start + 1e-6, 0), 0.);
  EXPECT_TRUE(std::isnan(running.transient_K(0, t0 + 6.8e-6, 0))); // past its validity
  EXPECT_TRUE(std::isnan(running.transient_K(0, t0 - 1e-9, 0)));
  EXPECT_NE(running.transient_label.find("k(v) = 0.8106"), std::string::npos)
      << running.transient_label;
  // 0.1 and 0.5 c_R, the sweep's other speeds: the table's 4 digits.
  EXPECT_NEAR(
      analytic_reference(p, c, constant_speed(start, 0.1 * c_R), plate, 0.08, 1e6).speed_factor,
      0.9406, 5e-5);
  EXPECT_NEAR(
      analytic_reference(p, c, constant_speed(start, 0.5 * c_R), plate, 0.08, 1e6).speed_factor,
      0.6599, 5e-5);

  // A speed of zero: Freund's stationary crack, as without crack growth.
  const auto zero = analytic_reference(p, c, constant_speed(start, 0.), plate, 0.08, 1e6);
  const auto none = analytic_reference(p, c, plate, 0.08, 1e6);
  EXPECT_FALSE(zero.runs(0));
  EXPECT_EQ(zero.transient_K(0, start + 1e-6, 0), none.transient_K(0, start + 1e-6));
  EXPECT_EQ(zero.transient_label, none.transient_label);

  // A speed table: no Freund reference, and the reason.
  auto table         = constant_speed(start, 500.);
  table.speed_table  = {{start, 500.}, {start + 2e-6, 1500.}};
  table.speed_text   = "5.09e-6 500; 7.09e-6 1500";
  const auto varying = analytic_reference(p, c, table, plate, 0.08, 1e6);
  EXPECT_FALSE(varying.has_transient());
  EXPECT_TRUE(std::isnan(varying.transient_K(0, start, 0)));
  EXPECT_NE(varying.transient_note.find("No Freund reference: Crack growth/Speed is a table"),
            std::string::npos);
  // A running tip the plate does not have.
  auto wrong = constant_speed(start, 500.);
  wrong.tips = {1};
  EXPECT_NE(message_of([&] { analytic_reference(p, c, wrong, plate, 0.08, 1e6); }).find("no tip 2"),
            std::string::npos);
}

TEST(Metrics, SqrtDropOfAKnownHistory)
{
  // K = 3 sqrt(t - 1) before t = 2, 0.8 x that from 2.5 on, and anything in
  // between (a ringing transition, excluded): the fits are exact to round-off.
  std::vector<double> t, K;
  for (int k = 0; k <= 60; ++k)
    {
      t.push_back(0.1 * k);
      const double s = std::sqrt(std::max(0., t.back() - 1.));
      K.push_back(t.back() < 2.    ? 3. * s
                  : t.back() < 2.5 ? 7. * std::sin(40. * t.back())
                                   : 2.4 * s);
    }
  const auto drop = sqrt_drop(t, K, 1., 2., 0.5, 6.);
  EXPECT_NEAR(drop.before, 3., 1e-13);
  EXPECT_NEAR(drop.after, 2.4, 1e-13);
  EXPECT_NEAR(drop.ratio(), 0.8, 1e-13);
  // Without the exclusion the ringing enters the fit after the change.
  EXPECT_GT(std::abs(sqrt_drop(t, K, 1., 2., 0., 6.).ratio() - 0.8), 1e-3);
  // The fit weighs by sqrt(t - origin): a 1 % error of one sample next to
  // the origin moves it by far less than 1 %.
  auto near = K;
  near[11] *= 1.01; // t = 1.1
  EXPECT_LT(std::abs(sqrt_fit(t, near, 1., Window{1., 1.95}) / 3. - 1.), 2e-3);
  EXPECT_NE(message_of([&] { sqrt_drop(t, K, 1., 2., 5., 6.); }).find("origin < change"),
            std::string::npos);
  EXPECT_NE(message_of([&] {
              sqrt_fit(t, K, 1., Window{0., 0.5});
            }).find("no sample"),
            std::string::npos);
}

namespace
{
  /**
   * A running-crack DSIF history of one tip, domain A: K_I_norm = the
   * reference's running Freund curve times (1 + before) before the start of
   * motion and (1 + after) from the start plus 0.5 us on, an arbitrary bump in
   * between; speed v from the start.
   */
  std::string running_history(const fs::path &file, const AnalyticReference &a, const double v,
                              const double before, const double after)
  {
    std::ostringstream s;
    s << running_header << std::setprecision(17);
    for (int k = 0; k <= 120; ++k)
      {
        const double t     = k * 1e-7;
        const double exact = t < a.arrival_time ? 0.
                             : t < a.start_time
                                 ? a.coefficient * std::sqrt(t - a.arrival_time)
                                 : a.speed_factor * a.coefficient * std::sqrt(t - a.arrival_time);
        const bool   bump  = t >= a.start_time && t < a.start_time + 0.5e-6;
        const double K     = bump ? 0.1 : exact * (t < a.start_time ? 1. + before : 1. + after);
        const double x     = t < a.start_time ? 0. : v * (t - a.start_time);
        s << t << ",0,A,0,0," << K << ",0," << x << ",0," << (t < a.start_time ? 0. : v) << '\n';
      }
    return write(file, s.str());
  }
} // namespace

TEST(Comparison, ScoresTheRunningCrackAgainstFreund)
{
  // FEM: Freund +1 % before and after (RMS 1 %, drop exact); PD: +0 % before,
  // +6 % after (RMS about 4 %, drop 6 % above k(v)). Freund tolerance 2 %,
  // drop tolerance 3 %: FEM within, PD EXCEEDS both; the bump inside the
  // exclusion counts in neither.
  const auto           dir = scratch("running");
  parameters::Case     c;
  const auto           plate = edge_crack_plate();
  const double         t0 = 0.03 / c_d, start = t0 + 1e-6, v = 0.3 * rayleigh_speed();
  CrossCheckParameters p;
  p.freund_arrival_time = t0;
  p.freund_validity     = 6.7577656e-6;
  p.freund_tolerance    = 0.02;
  p.pure_mode_I         = true;
  const auto        a   = analytic_reference(p, c, constant_speed(start, v), plate, 0.08, 1e6);
  const DsifHistory fem(running_history(dir / "fem.csv", a, v, 0.01, 0.01));
  std::vector<std::pair<std::string, DsifHistory>> pd;
  pd.emplace_back("pd_regular", DsifHistory(running_history(dir / "pd.csv", a, v, 0., 0.06)));
  const Comparison comparison(fem, pd, p, Window{4e-6, 12e-6}, 1e-7, a);
  EXPECT_TRUE(comparison.running());
  ASSERT_EQ(comparison.freund_metrics().size(), 2u);

  // FEM's RMS, written out: 0.01 x the RMS of Freund's curve over the scored
  // samples (the window less [start, start + 0.5 us)), over its peak.
  double      sum = 0., top = 0.;
  std::size_t n = 0;
  for (int k = 0; k <= 120; ++k)
    {
      const double t = k * 1e-7, K = a.transient_K(0, t, 0);
      if (std::isnan(K))
        continue;
      top = std::max(top, K);
      if (t >= start && t < start + 0.5e-6)
        continue;
      sum += K * K;
      ++n;
    }
  const auto &f = comparison.freund_metrics()[0];
  EXPECT_EQ(f.method, "fem");
  EXPECT_NEAR(f.reference, top, 1e-14);
  EXPECT_NEAR(f.difference.rms, 0.01 * std::sqrt(sum / n) / top, 1e-12);
  ASSERT_TRUE(f.has_drop);
  EXPECT_NEAR(f.drop.ratio(), a.speed_factor, 1e-12); // +1 % on both sides
  const auto &g = comparison.freund_metrics()[1];
  ASSERT_TRUE(g.has_drop);
  EXPECT_NEAR(g.drop.ratio(), 1.06 * a.speed_factor, 1e-12);

  const std::string window = " (4.09 us to 10.85 us, without 5.09 us to 5.59 us)";
  const std::string drop   = "drop at the start of motion, abs(K after / K before / k(v) - 1), ";
  std::map<std::string, Check> checks;
  for (const auto &check : comparison.checks())
    checks[check.what] = check;
  ASSERT_EQ(checks.count("RMS(FEM - Freund) / Freund's peak, K_I" + window), 1u);
  EXPECT_TRUE(checks.at("RMS(FEM - Freund) / Freund's peak, K_I" + window).passed());
  EXPECT_FALSE(checks.at("RMS(PD regular - Freund) / Freund's peak, K_I" + window).passed());
  EXPECT_TRUE(checks.at(drop + "FEM").passed());
  EXPECT_NEAR(checks.at(drop + "FEM").value, 0., 1e-12);
  EXPECT_FALSE(checks.at(drop + "PD regular").passed());
  EXPECT_NEAR(checks.at(drop + "PD regular").value, 0.06, 1e-12);
  EXPECT_EQ(checks.at(drop + "FEM").tolerance, 0.03);
  EXPECT_FALSE(comparison.all_passed());

  // Tolerances 0: reported, not scored.
  p.freund_tolerance = 0.;
  p.drop_tolerance   = 0.;
  EXPECT_TRUE(Comparison(fem, pd, p, Window{4e-6, 12e-6}, 1e-7, a).all_passed());

  // The files: comparison.csv with Freund's running curve and the tips'
  // motion, metrics.csv with the Freund rows, report.md with EXCEEDS exactly
  // where a check exceeds, and the plot with its speed panel.
  comparison.write_csv((dir / "comparison.csv").string());
  comparison.write_metrics_csv((dir / "metrics.csv").string());
  std::ifstream in(dir / "comparison.csv");
  std::string   first, row;
  std::getline(in, first);
  EXPECT_EQ(first, "time,tip,K_I_fem,K_II_fem,K_I_pd_regular,K_II_pd_regular,K_I_static,"
                   "K_II_static,K_I_freund,tip_x_fem,tip_y_fem,speed_fem,tip_x_pd_regular,"
                   "tip_y_pd_regular,speed_pd_regular");
  for (int k = 0; k <= 100; ++k) // t = 10 us
    std::getline(in, row);
  std::istringstream  fields(row);
  std::vector<double> values;
  for (std::string field; std::getline(fields, field, ',');)
    values.push_back(std::stod(field));
  ASSERT_EQ(values.size(), 15u);
  EXPECT_NEAR(values[8], a.transient_K(0, 1e-5, 0), 1e-9);
  EXPECT_NEAR(values[9], v * (1e-5 - start), 1e-9);
  EXPECT_NEAR(values[11], v, 1e-9 * v); // 10 digits in the file
  std::ifstream      metrics_in(dir / "metrics.csv");
  std::ostringstream metrics;
  metrics << metrics_in.rdbuf();
  EXPECT_NE(metrics.str().find("\nfreund,method,tip,rms,max,reference_peak,fit_before,fit_after,"
                               "ratio,k\nfreund,fem,0,"),
            std::string::npos);

  VariantOutcome variant;
  variant.directory   = dir.string();
  variant.case_title  = "running_crack";
  variant.tip_labels  = {"tip 1 at (0.000, 0.000) mm"};
  variant.main_domain = "A";
  variant.comparison.emplace(comparison);
  write_variant_report(variant, "running_crack.prm", {}, "");
  std::ifstream      report_in(dir / "report.md");
  std::ostringstream report;
  report << report_in.rdbuf();
  for (const auto &check : comparison.checks())
    {
      const auto at = report.str().find("| " + check.what + " |");
      ASSERT_NE(at, std::string::npos) << check.what;
      const auto line = report.str().substr(at, report.str().find('\n', at) - at);
      EXPECT_EQ(line.find("**EXCEEDS**") != std::string::npos, !check.passed()) << line;
    }
  EXPECT_NE(report.str().find("k(v) = 0.8106 (the exact integral"), std::string::npos);
  // PD's row of the Freund table: K / K_stat before 1, after 1.06 k(v), their ratio, k(v), 6 %.
  std::ostringstream pd_row;
  pd_row << std::fixed << std::setprecision(4) << "| PD regular | 4.31 % | 6.00 % | 1.0000 | "
         << 1.06 * a.speed_factor << " | " << 1.06 * a.speed_factor << " | " << a.speed_factor
         << " | 6.00 % |";
  EXPECT_NE(report.str().find(pd_row.str()), std::string::npos) << pd_row.str();

  const std::string command =
      CrossCheckParameters().plot_interpreter + " " + PERIDSIF_SOURCE_DIR +
      "/scripts/plot_dsif.py --output " + dir.string() + " --title running --window 4e-6 12e-6" +
      " --freund " + std::to_string(a.arrival_time) + " " +
      std::to_string(a.arrival_time + a.validity) + " " + std::to_string(a.coefficient) +
      " --freund-running " + std::to_string(a.start_time) + " " + std::to_string(a.speed_factor) +
      " 0 --exclusion 5e-7 --curves '' " + (dir / "comparison.csv").string() + " > " +
      (dir / "plot.log").string() + " 2>&1";
  ASSERT_EQ(std::system(command.c_str()), 0) << command;
  EXPECT_TRUE(is_png(dir / "K_I.png"));
}

// The case files of running cracks: the numbers their comments derive,
// recomputed here from the material (1e-7: they are written to 8 digits).
TEST(CaseFiles, RunningCrackNumbers)
{
  const double c_R = rayleigh_speed(), t0 = 0.03 / c_d;
  auto         read = [](const std::string &name, const std::vector<std::string> &overrides,
                 growth::CrackGrowthParameters &growth, CrossCheckParameters &cross) {
    dealii::ParameterHandler prm;
    declare_case_file(prm);
    const auto c = parameters::read_case(
                prm, std::string(PERIDSIF_SOURCE_DIR) + "/cross_check/" + name, overrides);
    growth.parse_parameters(prm);
    cross.parse_parameters(prm);
    return c;
  };
  growth::CrackGrowthParameters growth;
  CrossCheckParameters          cross;
  const auto                    c = read("running_crack.prm", {}, growth, cross);
  EXPECT_EQ(c.peridynamics.particle_spacing, 5e-5); // full resolution by default
  EXPECT_NEAR(c.time.end_time, 12e-6, 1e-18);
  EXPECT_NEAR(cross.freund_arrival_time, t0, 1e-7 * t0);
  EXPECT_NEAR(growth.start_time, t0 + 1e-6, 1e-7 * t0);
  EXPECT_NEAR(growth.speed_table.at(0).second, 0.3 * c_R, 1e-7 * c_R);
  EXPECT_NEAR(cross.freund_exclusion, 0.5e-6, 1e-18);
  // Every variant: its speed and the validity up to the corner wave, c_d t =
  // |(80 mm, 30 mm) - (x(t), 0)| with x(t) = v (t - start).
  ASSERT_EQ(cross.variants.size(), 3u);
  const double fractions[] = {0.1, 0.3, 0.5};
  for (std::size_t k = 0; k < 3; ++k)
    {
      growth::CrackGrowthParameters g;
      CrossCheckParameters          x;
      read("running_crack.prm", cross.variants[k].overrides, g, x);
      const double v = g.speed_table.at(0).second;
      EXPECT_NEAR(v, fractions[k] * c_R, 1e-7 * c_R) << cross.variants[k].label;
      double lo = g.start_time, hi = 20e-6;
      for (int i = 0; i < 200; ++i)
        {
          const double t                                                        = 0.5 * (lo + hi);
          (c_d * t > std::hypot(0.08 - v * (t - g.start_time), 0.03) ? hi : lo) = t;
        }
      EXPECT_NEAR(x.freund_validity, lo - t0, 1e-7 * lo) << cross.variants[k].label;
      EXPECT_LT(lo, 12e-6); // inside the run
    }
  // The q-domains' inner radius at least the horizon of the coarse runs (d = 0.2 mm).
  dealii::ParameterHandler prm;
  declare_case_file(prm);
  parameters::read_case(prm, std::string(PERIDSIF_SOURCE_DIR) + "/cross_check/running_crack.prm",
                        {});
  coupling::DsifParameters dsif;
  dsif.parse_parameters(prm);
  for (const auto &d : dsif.domains)
    EXPECT_GE(d.inner, 0.8e-3) << d.name; // circles: inner = r1

  // Case 6: both tips from 6 us at 0.2 c_R.
  const auto six = read("inclined_crack_running.prm", {}, growth, cross);
  EXPECT_EQ(growth.tips, (std::vector<unsigned int>{0, 1}));
  EXPECT_NEAR(growth.start_time, 6e-6, 1e-18);
  EXPECT_NEAR(growth.speed_table.at(0).second, 0.2 * c_R, 1e-7 * c_R);
  EXPECT_NEAR(six.time.end_time, 16e-6, 1e-18);
  EXPECT_NEAR(cross.window_start, 6e-6, 1e-18);
  EXPECT_NEAR(cross.window_end, 16e-6, 1e-18);
  EXPECT_EQ(cross.difference_tolerance, 0.05);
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

// Case 5 at d = 0.2 mm (240,000 particles) against Q1 elements of 1 mm
// (0.2 mm along the path), v = 0.3 c_R, one q-domain of r1 = 2.4 mm (three
// horizons: the near-tip exclusion of 2 horizons fits inside it): the whole
// chain of a running case, end to end. The CI tolerances against
// Freund, as RMS over the valid window less the 0.5 us after the start of
// motion (fractions of Freund's peak, as the report scores them): 5 % for PD,
// 3 % for the FEM; measured 1.2 % and 1.5 %. The drop at the start of motion
// (the sqrt(t) fits before and after it) within 5 % of k(v) for both: the
// stationary phase is 1 us long, so the fit before the start rests on ten
// samples; measured 0.8252 (PD, +1.8 %) and 0.8093 (FEM, -0.2 %) for k = 0.8106.
TEST(CoarseCases, RunningCrack)
{
  const auto out = run_coarse("running_crack",
                              {"Cross check/Variants=", "Peridynamics/Particle spacing=2e-4",
                               "FEM/Element size=1e-3", "FEM/Tip element size=2e-4",
                               "DSIF/Domains=A: circle 2.4e-3 3.2e-3",
                               "DSIF/Grid orders=8, 4, 48, 12"});
  const auto &v = out.variants.at(0);
  expect_files(out.directory, {"regular"});
  const auto &c = *v.comparison;
  EXPECT_TRUE(c.running());
  ASSERT_FALSE(c.freund_metrics().empty());
  for (const auto &f : c.freund_metrics())
    {
      const double tolerance = f.method == "fem" ? 0.03 : 0.05;
      std::printf("case 5 coarse, %s: RMS against Freund %.2f %%, max %.2f %%", f.method.c_str(),
                  100. * f.difference.rms, 100. * f.difference.max);
      EXPECT_LE(f.difference.rms, tolerance) << f.method;
      if (f.has_drop)
        {
          const double k = c.analytic().speed_factor;
          std::printf(", drop %.4f (k(v) %.4f)", f.drop.ratio(), k);
          EXPECT_NEAR(f.drop.ratio() / k, 1., 0.05) << f.method;
        }
      std::printf("\n");
      EXPECT_TRUE(f.has_drop) << f.method << ": " << f.drop_note;
    }
  expect_honest_verdict(v);
}
