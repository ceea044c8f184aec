#pragma once
/**
 * @file cross_check_parameters.h
 * The case-file subsection "Cross check": which PD runs pair with the FEM
 * run, the time window of the metrics, their tolerances, the analytic
 * references of THEORY.md sec. 4 that apply to the case (with Freund's
 * running crack of RUNNING_CRACKS.md sec. 1 when the case's Crack growth
 * runs its tips at a constant speed), variants (a sweep, e.g. over crack
 * angles or speeds) and the plots.
 */
#include <string>
#include <vector>

namespace dealii
{
  class ParameterHandler;
}

namespace peridsif::crosscheck
{
  /// One run of a sweep: a label and the overrides it applies.
  struct Variant
  {
    std::string              label;     ///< e.g. "alpha=30"
    std::vector<std::string> overrides; ///< "Subsection/Entry=value", in order
  };

  /// Parameters of subsection "Cross check".
  struct CrossCheckParameters
  {
    /// The static solution drawn beside the dynamic curves.
    enum class StaticReference
    {
      none,
      griffith,   ///< inclined Griffith crack in an infinite plate (one crack, two tips)
      tada_centre ///< centre crack in a strip of the plate's width (Tada)
    };

    /// Particle arrangements of the PD runs ("regular", "irregular"), in order.
    std::vector<std::string> arrangements = {"regular"};
    /// The metrics' time window (s); end 0 = the case's end time.
    double          window_start     = 0.;
    double          window_end       = 0.;
    StaticReference static_reference = StaticReference::none;
    /// Freund's early-time K_I: time at which the crack faces are loaded (s); 0 = none.
    double freund_arrival_time = 0.;
    /// The crack-face pressure of Freund's solution, in units of the reference stress.
    double freund_pressure = 2.;
    /// How long after the arrival Freund's solution holds (s).
    double freund_validity = 0.;
    /// Largest accepted RMS(model - Freund) over Freund's window, as a
    /// fraction of Freund's peak there; 0 = reported only.
    double freund_tolerance = 0.;
    /// For a running crack: how long after the start of motion (s) is left
    /// out of the Freund scores (the discrete crack advances bond by bond and
    /// node by node, and the fields need a few wave transits of the tip
    /// region to become the running-crack field).
    double freund_exclusion = 0.5e-6;
    /// Largest accepted |K(after) / K(before) / k(v) - 1| of the drop at the
    /// start of motion; 0 = reported only.
    double drop_tolerance = 0.03;
    /// Whether the tips are symmetric images (their K must agree).
    bool symmetric_tips = false;
    /// Whether the case is pure mode I (K_II must vanish).
    bool pure_mode_I = false;
    /// Tolerances of the verdicts, as fractions of the peak.
    double difference_tolerance = 0.05;
    double spread_tolerance     = 0.03;
    double mode_II_tolerance    = 0.01;
    /// The sweep; empty = one run of the case as it is.
    std::vector<Variant> variants;
    /// Whether K_I.png and K_II.png are drawn.
    bool plots = true;
    /// The Python interpreter (with matplotlib) that draws them.
    std::string plot_interpreter;

    CrossCheckParameters();

    static void declare_parameters(dealii::ParameterHandler &prm);
    /// @throws peridsif::Error (one line) on an invalid value or variant list
    void parse_parameters(dealii::ParameterHandler &prm);

    /**
     * Parse "label: Sub/Entry=value & Sub/Entry=value; label: ..." (variants
     * separated by ';', overrides by '&').
     * @throws peridsif::Error on a missing label or override, a repeated
     *   label, or an override that is not of the form Sub/Entry=value
     */
    static std::vector<Variant> parse_variants(const std::string &text);
  };

  /// The folder name of a variant label: letters, digits, '.', '-' kept,
  /// '=' and blanks turned into '_'.
  std::string folder_name(const std::string &label);
} // namespace peridsif::crosscheck
