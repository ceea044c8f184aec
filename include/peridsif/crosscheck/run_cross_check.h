#pragma once
/**
 * @file run_cross_check.h
 * `peridsif cross-check`: the PD runs (one per arrangement) and the FEM run of
 * one case file, their DSIF histories on a common time axis, the metrics, the
 * plots and report.md; a sweep of variants with overlaid plots.
 */
#include <peridsif/crosscheck/comparison.h>

#include <iosfwd>
#include <memory>
#include <optional>
#include <limits>
#include <string>
#include <vector>

namespace dealii
{
  class ParameterHandler;
}

namespace peridsif::crosscheck
{
  /// Declare every subsection a case file may hold (the case, DSIF, FEM, Cross check).
  void declare_case_file(dealii::ParameterHandler &prm);

  /// What one run did.
  struct RunRecord
  {
    std::string name;       ///< "pd_regular", "pd_irregular", "fem"
    std::string title;      ///< "PD, regular particles", "FEM"
    std::string directory;  ///< its own output folder
    std::string dsif_file;  ///< the DSIF history in the cross-check's folder
    std::string resolution; ///< e.g. "d = 0.1 mm, delta = 0.4 mm"
    std::string size;       ///< e.g. "180000 particles, 12.3 M bonds"
    double      time_step    = 0.;
    std::size_t n_steps      = 0;
    double      wall_seconds = 0.;
    bool        completed    = false;
    /// PD: the largest drift of the energy balance (Energy::balance_error());
    /// the FEM: the same for Newmark (NaN with running tips, where it is not
    /// kept). energy_warning: beyond Output/Energy tolerance.
    double      energy_balance = std::numeric_limits<double>::quiet_NaN();
    bool        energy_warning = false;
    std::string error; ///< why it stopped, if it did not complete
  };

  /// One variant (or the single run) of a cross-check.
  struct VariantOutcome
  {
    std::string               label;     ///< empty for a single run
    std::string               directory; ///< where its files are
    std::vector<std::string>  overrides; ///< all overrides it ran with
    std::vector<RunRecord>    runs;
    std::vector<std::string>  tip_labels;      ///< "tip 1 at (5.000, 5.000) mm", ...
    std::optional<Comparison> comparison;      ///< absent if a run failed
    /// Spontaneous fracture (Crack growth/Mode = spontaneous; the FEM keeps
    /// the cracks stationary): when the FEM's K_I (main q-domain, any tip)
    /// first reaches K_Ic = sqrt(G_c E*), and when each PD run broke its first
    /// bond and first saw a tip move (s; -1: never).
    struct Initiation
    {
      double                   K_Ic     = 0.;
      double                   fem_time = -1.;
      std::vector<std::string> runs; ///< the PD runs' titles
      std::vector<double>      first_break, growth_seen;
    };
    std::optional<Initiation> initiation;
    std::string               used_parameters; ///< the PD case as run (ShortPRM)
    std::string               main_domain;
    bool                      compared_only = false; ///< the runs are an earlier cross-check's
    std::string               case_title;
  };

  /// Everything a cross-check wrote.
  struct CrossCheckOutcome
  {
    std::string                 directory;
    std::string                 case_file;
    std::vector<VariantOutcome> variants;
    std::string                 report_file;
    std::vector<std::string>    plots;      ///< the PNG files written
    std::string                 plot_error; ///< why plots are missing, if they are
    std::string                 failure;    ///< the variant that failed and why, if one did
    bool                        all_passed() const;
  };

  /// The arguments of run_cross_check().
  struct CrossCheckOptions
  {
    std::string              case_file;
    std::vector<std::string> overrides;        ///< "Subsection/Entry=value", in order
    std::string              output_directory; ///< empty: Output/Directory of the case
    std::ostream            *log = nullptr;    ///< progress lines (nullptr: std::cout)
    /**
     * Run nothing: compare, plot and report the DSIF histories an earlier
     * cross-check left in the output folder (e.g. after changing the window,
     * a tolerance or a reference). The run records come from its runs.csv.
     */
    bool compare_only = false;
    /**
     * Continue a cross-check that was cut (killed) in its output folder:
     * runs that completed are kept, the run that was cut continues from
     * its checkpoint (Output/Checkpoint interval; from the start if it has
     * none), the rest run.
     */
    bool restart = false;
  };

  /**
   * Run the cross-check of @p options.case_file.
   *
   * Into the output folder (per variant: its subfolder): pd_<arrangement>/ and
   * fem/ (each run's own output and used_parameters.prm), pd_dsif_<arrangement>.csv,
   * fem_dsif.csv, comparison.csv, K_I.png, K_II.png, report.md; with variants
   * also the overlaid K_I.png, K_II.png and a report.md over all of them at the
   * top. If a run fails, report.md states which and why, every file written so
   * far is kept, and the error is rethrown. If the plots fail, everything else
   * is written and plot_error says why.
   *
   * @throws peridsif::Error on invalid input or a failed run
   *   (peridsif::InstabilityError for an unstable PD run)
   */
  CrossCheckOutcome run_cross_check(const CrossCheckOptions &options);

  /// The report's summary (runs, agreement table, verdicts, files) as text for a terminal.
  std::string summary_text(const CrossCheckOutcome &outcome);

  /**
   * Write report.md of @p variant into its folder (also used for a partial
   * report after a failed run).
   */
  void write_variant_report(const VariantOutcome &variant, const std::string &case_file,
                            const std::vector<std::string> &plots, const std::string &plot_error);

  /// Write report.md of a sweep into its top folder: each variant's
  /// agreement table, its report, and the overlaid @p plots.
  void write_sweep_report(const CrossCheckOutcome &outcome, const std::vector<std::string> &plots);
} // namespace peridsif::crosscheck
