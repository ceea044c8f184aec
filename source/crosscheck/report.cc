#include <peridsif/base/exceptions.h>
#include <peridsif/crosscheck/run_cross_check.h>

#include "write_file.h"

#include <chrono>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <cmath>
#include <iomanip>
#include <sstream>

namespace peridsif::crosscheck
{
  namespace fs = std::filesystem;

  namespace
  {
    std::string fixed(const double value, const int digits)
    {
      std::ostringstream s;
      s << std::fixed << std::setprecision(digits) << value;
      return s.str();
    }

    std::string percent(const double fraction)
    {
      return fixed(100. * fraction, 2) + " %";
    }

    std::string us(const double t)
    {
      return fixed(t * 1e6, 2);
    }

    std::string now_utc()
    {
      const std::time_t t = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
      std::tm           tm{};
      gmtime_r(&t, &tm);
      std::ostringstream s;
      s << std::put_time(&tm, "%Y-%m-%d %H:%M UTC");
      return s.str();
    }

    std::string relative(const std::string &file, const std::string &directory)
    {
      return fs::path(file).lexically_relative(directory).string();
    }

    std::string run_title(const std::string &method)
    {
      return method == "fem" ? "FEM" : "PD " + method.substr(method.find('_') + 1);
    }

    /// The drift of a run's energy balance, as a percentage ("-" for none).
    std::string energy_text(const RunRecord &r)
    {
      if (!std::isfinite(r.energy_balance))
        return "-";
      std::ostringstream text;
      text << std::setprecision(2) << 100. * std::abs(r.energy_balance) << " %";
      return text.str();
    }

    /// The runs table, and a warning under it for each run whose energy
    /// balance drifted beyond Output/Energy tolerance.
    void runs_table(std::ostream &out, const VariantOutcome &v)
    {
      out << "| run | resolution | size | time step | steps | wall time | energy balance | status |\n"
          << "|---|---|---|---|---|---|---|---|\n";
      for (const auto &r : v.runs)
        out << "| " << r.title << " | " << r.resolution << " | " << r.size << " | "
            << (r.time_step > 0. ? fixed(r.time_step * 1e9, 2) + " ns" : std::string("-")) << " | "
            << r.n_steps << " | " << fixed(r.wall_seconds, 1) << " s | " << energy_text(r) << " | "
            << (r.completed ? std::string("completed") : "**failed**: " + r.error) << " |\n";
      out << "\nEnergy balance: the largest drift of kinetic + strain + dissipated energy against "
             "the work of the loads, as a fraction of the energy put in (the central-difference "
             "scheme's invariant; round-off for a stationary crack).\n";
      for (const auto &r : v.runs)
        if (r.energy_warning)
          out << "\n**Warning**: the energy balance of the " << r.title << " run drifted by "
              << energy_text(r) << ", beyond Output/Energy tolerance: its numbers may be "
                 "wrong (see its log).\n";
    }

    /// The agreement table of PD against FEM.
    void agreement_table(std::ostream &out, const VariantOutcome &v, const bool with_tips)
    {
      const auto &c = *v.comparison;
      out << "| tip | mode | PD run | RMS(PD - FEM) / peak | max abs(PD - FEM) / peak | PD peak "
             "(us) "
             "| FEM peak (us) | PD q-domain spread | FEM q-domain spread |\n"
          << "|---|---|---|---|---|---|---|---|---|\n";
      for (const auto &m : c.metrics())
        out << "| "
            << (with_tips && m.tip < v.tip_labels.size() ? v.tip_labels[m.tip]
                                                         : std::to_string(m.tip + 1))
            << " | " << mode_name(m.mode) << " | " << run_title(m.method) << " | "
            << percent(m.difference.rms) << " | " << percent(m.difference.max) << " | "
            << fixed(m.pd_peak.value, 4) << " (" << us(m.pd_peak.time) << ") | "
            << fixed(m.fem_peak.value, 4) << " (" << us(m.fem_peak.time) << ") | "
            << (c.domains().size() > 1 ? percent(m.pd_spread) : std::string("-")) << " | "
            << (c.domains().size() > 1 ? percent(m.fem_spread) : std::string("-")) << " |\n";
    }

    /// The runs against Freund's running crack (running cases only).
    void freund_table(std::ostream &out, const VariantOutcome &v)
    {
      const auto &c = *v.comparison;
      const auto &a = c.analytic();
      out << "| tip | run | RMS(run - Freund) / Freund's peak | max abs(run - Freund) / peak | "
             "K / K_stat before | K / K_stat after | after / before | k(v) | abs(after / before "
             "/ k(v) - 1) |\n"
          << "|---|---|---|---|---|---|---|---|---|\n";
      for (const auto &f : c.freund_metrics())
        {
          out << "| "
              << (f.tip < v.tip_labels.size() ? v.tip_labels[f.tip] : std::to_string(f.tip + 1))
              << " | " << run_title(f.method) << " | " << percent(f.difference.rms) << " | "
              << percent(f.difference.max) << " | ";
          if (f.has_drop)
            out << fixed(f.drop.before / a.coefficient, 4) << " | "
                << fixed(f.drop.after / a.coefficient, 4) << " | " << fixed(f.drop.ratio(), 4)
                << " | " << fixed(a.speed_factor, 4) << " | "
                << percent(std::abs(f.drop.ratio() / a.speed_factor - 1.)) << " |\n";
          else
            out << "- | - | - | " << (a.runs(f.tip) ? fixed(a.speed_factor, 4) : std::string("-"))
                << " | " << (f.drop_note.empty() ? std::string("-") : f.drop_note) << " |\n";
        }
    }

    std::size_t n_failed(const Comparison &c)
    {
      std::size_t n = 0;
      for (const auto &check : c.checks())
        n += check.passed() ? 0 : 1;
      return n;
    }

    std::size_t n_scored(const Comparison &c)
    {
      std::size_t n = 0;
      for (const auto &check : c.checks())
        n += check.scored() ? 1 : 0;
      return n;
    }

    void verdict(std::ostream &out, const VariantOutcome &v)
    {
      if (!v.comparison)
        {
          out << "**This cross-check did not complete.**";
          for (const auto &r : v.runs)
            if (!r.completed)
              out << " " << r.title << " failed: " << r.error;
          out << " The files written so far are kept.\n";
          return;
        }
      const auto &c = *v.comparison;
      if (c.all_passed())
        out << "**Verdict: all " << n_scored(c)
            << " scored checks are within their tolerances.**\n";
      else
        {
          out << "**Verdict: " << n_failed(c) << " of " << n_scored(c)
              << " scored checks exceed their tolerances:**\n\n";
          for (const auto &check : c.checks())
            if (!check.passed())
              out << "- " << check.what << " = " << percent(check.value) << " (tolerance "
                  << percent(check.tolerance) << ")\n";
        }
    }
  } // namespace

  void write_variant_report(const VariantOutcome &v, const std::string &case_file,
                            const std::vector<std::string> &plots, const std::string &plot_error)
  {
    std::ostringstream out;
    out << "# Cross-check: " << v.case_title << "\n\n"
        << "Case file `" << fs::absolute(case_file).lexically_normal().string() << "`";
    if (v.overrides.empty())
      out << ", no overrides";
    else
      {
        out << ", overrides:";
        for (const auto &o : v.overrides)
          out << " `--set \"" << o << "\"`";
      }
    out << ". Written " << now_utc() << ".\n\n";
    if (v.compared_only)
      out << "Compared again (`--compare-only`) from the DSIF histories of the runs below; the "
             "case file's Cross check and DSIF normalisation as they are now.\n\n";
    verdict(out, v);
    out << "\n## Runs\n\n";
    runs_table(out, v);
    if (v.comparison)
      {
        const auto &c = *v.comparison;
        out << "\n## PD against FEM\n\n"
            << "Main q-domain `" << v.main_domain << "`, window " << us(c.window().start) << " to "
            << us(c.window().end) << " us, " << c.times().size()
            << " common times. Differences and spreads are fractions of the peak of |FEM| of "
               "that tip and mode (of K_I, for K_II in a pure mode I case); K are normalised "
               "by sigma_0 sqrt(pi a).\n\n";
        agreement_table(out, v, true);
        out << "\n## Checks\n\n| check | value | tolerance | verdict |\n|---|---|---|---|\n";
        for (const auto &check : c.checks())
          out << "| " << check.what << " | " << percent(check.value) << " | "
              << (check.scored() ? percent(check.tolerance) : std::string("-")) << " | "
              << (!check.scored()  ? "reported"
                  : check.passed() ? "within"
                                   : "**EXCEEDS**")
              << " |\n";
        const auto &a = c.analytic();
        if (a.has_static() || a.has_transient() || !a.transient_note.empty())
          {
            out << "\n## Analytic references (THEORY.md sec. 4"
                << (a.running_tips.empty() ? "" : ", RUNNING_CRACKS.md sec. 1") << ")\n\n";
            if (a.has_static())
              out << "- " << a.static_label << ": K_I / K_0 = " << fixed(a.static_value[0], 4)
                  << ", K_II / K_0 = " << fixed(a.static_value[1], 4)
                  << ". Drawn, not scored: the dynamic K oscillate about the static values.\n";
            if (a.has_transient())
              out << "- " << a.transient_label << ", valid for " << us(a.validity)
                  << " us (until waves from other features arrive): K_I / K_0 = "
                  << fixed(a.coefficient * 1e-3, 4) << " sqrt((t - " << us(a.arrival_time)
                  << " us) / 1 us); its RMS differences are in the checks.\n";
            if (a.has_transient() && !a.running_tips.empty())
              {
                out << "- Freund's running crack: the running tips' K_I = k(v) K_stat(t - "
                    << us(a.arrival_time) << " us) from the start of motion at " << us(a.start_time)
                    << " us, K_stat before it; v = " << fixed(a.speed, 2)
                    << " m/s = " << fixed(a.speed / a.rayleigh_speed, 4)
                    << " c_R (c_R = " << fixed(a.rayleigh_speed, 1)
                    << " m/s), k(v) = " << fixed(a.speed_factor, 4)
                    << " (the exact integral, fracture::freund_k). The scores leave out "
                    << us(c.freund_exclusion()) << " us after the start of motion (Cross "
                    << "check/Freund exclusion): the discrete crack advances bond by bond (PD) "
                    << "and node by node (FEM), and the fields near the tip need a few wave "
                    << "transits of the tip region to become those of a running crack. The drop "
                    << "is measured as the ratio of least-squares fits of K = c sqrt(t - "
                    << us(a.arrival_time) << " us) after the start (less the exclusion, to the "
                    << "end of Freund's validity) and before it; K_0 = sigma_0 sqrt(pi a) = "
                    << fixed(a.K0 * 1e-6, 4) << " MPa m^0.5.\n\n";
                freund_table(out, v);
              }
            if (!a.transient_note.empty())
              out << "- **" << a.transient_note << "**\n";
          }
      }
    if (v.initiation)
      {
        const auto &a = *v.initiation;
        out << "\n## Initiation (spontaneous fracture)\n\n"
            << "The FEM keeps the cracks stationary; its K_I (q-domain " << v.main_domain
            << ") first reaches K_Ic = sqrt(G_c E*) = " << fixed(a.K_Ic * 1e-6, 4)
            << " MPa m^0.5 at "
            << (a.fem_time < 0. ? std::string("no time") : us(a.fem_time) + " us")
            << ". The comparison above ends there (or where a PD K stops being finite).\n\n"
            << "| run | first bond broken (us) | a tip first seen to move (us) | against the FEM (us) |\n"
            << "|---|---|---|---|\n";
        for (std::size_t k = 0; k < a.runs.size(); ++k)
          out << "| " << a.runs[k] << " | "
              << (a.first_break[k] < 0. ? std::string("never") : us(a.first_break[k])) << " | "
              << (a.growth_seen[k] < 0. ? std::string("never") : us(a.growth_seen[k])) << " | "
              << (a.growth_seen[k] >= 0. && a.fem_time >= 0. ?
                    fixed((a.growth_seen[k] - a.fem_time) * 1e6, 3) :
                    std::string("-"))
              << " |\n";
      }
    out << "\n## Plots\n\n";
    if (!plot_error.empty())
      out << "**The plots were not written:** " << plot_error << "\n";
    else if (plots.empty())
      out << "None (Cross check/Plots = false, or the runs did not complete).\n";
    else
      for (const auto &p : plots)
        out << "![" << fs::path(p).stem().string() << "](" << relative(p, v.directory) << ")\n\n";
    out << "\n## Files\n\n";
    for (const auto &r : v.runs)
      out << "- `" << relative(r.dsif_file, v.directory) << "`: DSIF history of " << r.title
          << " (its fields and used_parameters.prm in `" << relative(r.directory, v.directory)
          << "/`)\n";
    if (v.comparison)
      out << "- `comparison.csv`: the main q-domain's K / K_0 of every run on the common time "
             "axis, with the analytic references\n"
             "- `metrics.csv`, `runs.csv`: the tables above, machine-readable\n";
    out << "\n## Used parameters\n\n"
        << "The case as the first PD run read it (the other runs differ only in "
           "Peridynamics/Arrangement; the FEM run uses the same file):\n\n"
        << "<details><summary>used parameters</summary>\n\n```\n"
        << v.used_parameters << "```\n\n</details>\n";
    internal::write_file(fs::path(v.directory) / "report.md", out.str());
  }

  void write_sweep_report(const CrossCheckOutcome &outcome, const std::vector<std::string> &plots)
  {
    std::ostringstream out;
    out << "# Cross-check sweep: " << fs::path(outcome.case_file).stem().string() << "\n\n"
        << "Case file `" << fs::absolute(outcome.case_file).lexically_normal().string() << "`, "
        << outcome.variants.size() << " variants. Written " << now_utc() << ".\n\n";
    if (!outcome.failure.empty())
      out << "**The sweep did not complete: variant " << outcome.failure << "**\n\n";
    for (const auto &v : outcome.variants)
      {
        out << "## " << v.label << "\n\n";
        verdict(out, v);
        out << "\nFull report: [" << relative(v.directory, outcome.directory) << "/report.md]("
            << relative(v.directory, outcome.directory) << "/report.md)\n\n";
        runs_table(out, v);
        out << "\n";
        if (v.comparison)
          {
            agreement_table(out, v, true);
            out << "\n";
            if (v.comparison->running() && !v.comparison->freund_metrics().empty())
              {
                freund_table(out, v);
                out << "\n";
              }
            if (!v.comparison->analytic().transient_note.empty())
              out << "**" << v.comparison->analytic().transient_note << "**\n\n";
          }
      }
    out << "## Overlaid plots\n\n";
    if (!outcome.plot_error.empty())
      out << "**The plots were not written:** " << outcome.plot_error << "\n";
    for (const auto &p : plots)
      out << "![" << fs::path(p).stem().string() << "](" << relative(p, outcome.directory)
          << ")\n\n";
    internal::write_file(fs::path(outcome.directory) / "report.md", out.str());
  }

  std::string summary_text(const CrossCheckOutcome &outcome)
  {
    std::ostringstream out;
    for (const auto &v : outcome.variants)
      {
        out << "\n== " << v.case_title << " ==\n";
        for (const auto &r : v.runs)
          {
            out << "  " << std::left << std::setw(24) << r.title << r.resolution << "; " << r.size
                << "; " << fixed(r.wall_seconds, 1) << " s\n";
            if (r.energy_warning)
              out << "  WARNING: the energy balance of this run drifted by " << energy_text(r)
                  << ", beyond Output/Energy tolerance\n";
          }
        if (v.initiation)
          {
            const auto &a = *v.initiation;
            out << "  initiation: the FEM's K_I (crack stationary) reaches K_Ic = "
                << fixed(a.K_Ic * 1e-6, 4) << " MPa m^0.5 at "
                << (a.fem_time < 0. ? std::string("no time (never)") : us(a.fem_time) + " us")
                << "\n";
            for (std::size_t k = 0; k < a.runs.size(); ++k)
              {
                out << "  " << std::left << std::setw(24) << a.runs[k] << std::right
                    << "first bond broken "
                    << (a.first_break[k] < 0. ? std::string("never") : us(a.first_break[k]) + " us")
                    << ", a tip first seen to move "
                    << (a.growth_seen[k] < 0. ? std::string("never") : us(a.growth_seen[k]) + " us");
                if (a.growth_seen[k] >= 0. && a.fem_time >= 0.)
                  out << " (" << (a.growth_seen[k] >= a.fem_time ? "+" : "")
                      << fixed((a.growth_seen[k] - a.fem_time) * 1e6, 3) << " us against the FEM)";
                out << "\n";
              }
          }
        if (!v.comparison)
          continue;
        const auto &c = *v.comparison;
        out << "  PD against FEM, q-domain " << v.main_domain << ", " << us(c.window().start)
            << " to " << us(c.window().end) << " us (fractions of the FEM peak):\n"
            << "  tip mode run          RMS diff  max diff   PD peak (us)      FEM peak (us)\n";
        for (const auto &m : c.metrics())
          out << "  " << std::left << std::setw(4) << m.tip + 1 << std::setw(5) << mode_name(m.mode)
              << std::setw(13) << run_title(m.method) << std::right << std::setw(8)
              << percent(m.difference.rms) << std::setw(10) << percent(m.difference.max) << "   "
              << std::setw(7) << fixed(m.pd_peak.value, 4) << " (" << std::setw(5)
              << us(m.pd_peak.time) << ")   " << std::setw(7) << fixed(m.fem_peak.value, 4) << " ("
              << std::setw(5) << us(m.fem_peak.time) << ")\n";
        if (c.running())
          for (const auto &f : c.freund_metrics())
            out << "  against Freund, tip " << f.tip + 1 << ", " << std::left << std::setw(13)
                << run_title(f.method) << std::right << "RMS " << percent(f.difference.rms)
                << (f.has_drop ? ", drop " + fixed(f.drop.ratio(), 4) +
                                     " against k(v) = " + fixed(c.analytic().speed_factor, 4)
                               : std::string())
                << "\n";
        if (!c.analytic().transient_note.empty())
          out << "  " << c.analytic().transient_note << "\n";
        const std::size_t failed = n_failed(c);
        out << "  "
            << (failed == 0 ? "all " + std::to_string(n_scored(c)) +
                                  " scored checks within their tolerances"
                            : std::to_string(failed) + " of " + std::to_string(n_scored(c)) +
                                  " scored checks EXCEED their tolerances (see the report)")
            << "\n  report: " << (fs::path(v.directory) / "report.md").string() << "\n";
      }
    if (outcome.variants.size() > 1)
      out << "\nsweep report: " << outcome.report_file << "\n";
    for (const auto &p : outcome.plots)
      out << "plot: " << p << "\n";
    if (!outcome.plot_error.empty())
      out << "plots NOT written: " << outcome.plot_error << "\n";
    return out.str();
  }
} // namespace peridsif::crosscheck
