#pragma once
/**
 * @file comparison.h
 * PD and FEM DSIF histories of one case on a common time axis, the analytic
 * references that apply to the case (Freund's stationary or running crack
 * among them), and every metric and verdict of the cross-check (the content
 * of comparison.csv and of report.md's tables).
 */
#include <peridsif/crosscheck/cross_check_parameters.h>
#include <peridsif/crosscheck/dsif_history.h>
#include <peridsif/crosscheck/metrics.h>

#include <array>
#include <cmath>
#include <limits>
#include <string>
#include <utility>
#include <vector>

namespace peridsif::parameters
{
  struct Case;
}
namespace peridsif::geometry
{
  class Domain;
}
namespace peridsif::growth
{
  struct CrackGrowthParameters;
}

namespace peridsif::crosscheck
{
  /// The analytic K / K_0 of THEORY.md sec. 4 and RUNNING_CRACKS.md sec. 1 that apply to a case.
  struct AnalyticReference
  {
    /// Static solution: its name (empty = none) and K_I / K_0, K_II / K_0.
    std::string           static_label;
    std::array<double, 2> static_value = {{0., 0.}};
    /// Freund's early-time K_I / K_0 = coefficient sqrt(t - arrival) on
    /// [arrival, arrival + validity] (name empty = none); K_II = 0 there.
    std::string transient_label;
    double      arrival_time = 0.;
    double      validity     = 0.;
    double      coefficient  = 0.;
    /**
     * Freund's running crack: the tips listed (indices in Domain::tips())
     * start to run at @p start_time (absolute, s) at the constant @p speed
     * (m/s); from then on their K_I / K_0 is speed_factor = k(v)
     * (fracture::freund_k) times coefficient sqrt(t - arrival), t still
     * measured from the arrival. Empty: every tip is stationary.
     */
    std::vector<std::size_t> running_tips;
    double                   start_time     = 0.;
    double                   speed          = 0.;
    double                   speed_factor   = 1.;
    double                   rayleigh_speed = 0.; ///< c_R of the case (m/s), for the labels
    /// K_0 = sigma_0 sqrt(pi a), the K every value here is divided by (Pa m^0.5).
    double K0 = 0.;
    /// Why the case has no Freund reference although it sets Freund arrival
    /// time (e.g. a speed table: k(v) holds for a constant speed only); empty otherwise.
    std::string transient_note;

    bool has_static() const { return !static_label.empty(); }
    bool has_transient() const { return !transient_label.empty(); }
    /// Whether Freund's reference of @p tip is that of a running crack.
    bool runs(std::size_t tip) const;
    /// The static K of @p mode, NaN if none.
    double static_K(unsigned int mode) const;
    /// Freund's K of @p mode at @p t for a tip that does not run, NaN outside
    /// its window or if none.
    double transient_K(unsigned int mode, double t) const;
    /// Freund's K of @p mode at @p t for @p tip: k(v) times the stationary
    /// value from the start time on if the tip runs (RUNNING_CRACKS.md sec.
    /// 1); NaN outside the window or if none.
    double transient_K(unsigned int mode, double t, std::size_t tip) const;
  };

  /**
   * The references @p parameters asks for, for the plate @p domain of
   * @p case_parameters, normalised by @p reference_stress sqrt(pi
   * @p normalisation_length); every crack stationary.
   * @throws peridsif::Error if griffith is asked for a plate without exactly one
   *   crack with two tips, or tada centre for a crack that is not horizontal
   */
  AnalyticReference analytic_reference(const CrossCheckParameters &parameters,
                                       const parameters::Case     &case_parameters,
                                       const geometry::Domain &domain, double normalisation_length,
                                       double reference_stress);

  /**
   * The same with the case's crack growth @p growth: with Mode = prescribed,
   * a constant speed v and Freund arrival time set, Freund's reference of the
   * running tips is that of a crack that starts to run at the Start time,
   * with k(v) from fracture::freund_k (the exact function, not the crude
   * approximation). With a speed table there is no Freund reference
   * (transient_note says why); the static references stay.
   * @throws peridsif::Error as above, on a running tip the plate does not
   *   have, or a speed fracture::freund_k refuses (>= c_R)
   */
  AnalyticReference analytic_reference(const CrossCheckParameters          &parameters,
                                       const parameters::Case              &case_parameters,
                                       const growth::CrackGrowthParameters &growth,
                                       const geometry::Domain &domain, double normalisation_length,
                                       double reference_stress);

  /// One verdict: a measured fraction against its tolerance.
  struct Check
  {
    std::string what;
    double      value     = 0.;
    double      tolerance = std::numeric_limits<double>::quiet_NaN(); ///< NaN: reported only
    bool        scored() const { return !std::isnan(tolerance); }
    bool        passed() const { return !scored() || value <= tolerance; }
  };

  /// The metrics of one PD run against the FEM run, for one tip and mode.
  struct ModeMetrics
  {
    std::size_t  tip  = 0;
    unsigned int mode = 0;
    std::string  method;         ///< the PD run's name, e.g. "pd_regular"
    double       reference = 0.; ///< the peak |K| the fractions are relative to
    Difference   difference;     ///< (PD - FEM) / reference over the window
    Peak         pd_peak, fem_peak;
    double       pd_spread = 0., fem_spread = 0.; ///< between the q-domains, / reference
  };

  /// One run against Freund's solution, for one tip (K_I).
  struct FreundMetrics
  {
    std::size_t tip = 0;
    std::string method;         ///< "fem", "pd_regular", ...
    double      reference = 0.; ///< Freund's peak |K_I / K_0| over its window
    Difference  difference;     ///< (run - Freund) / reference over the scored samples
    /// Running tips: the sqrt(t - arrival) fits before and after the start of
    /// motion (K / K_0 per sqrt(s)), their ratio against k(v), and whether
    /// they could be measured (why not: drop_note).
    bool        has_drop = false;
    Drop        drop;
    std::string drop_note;
  };

  /// Every curve and metric of one cross-check.
  class Comparison
  {
  public:
    /**
     * Compare the PD histories @p pd (name, history: e.g. "pd_regular") with
     * @p fem on the axis common_time_axis(all, @p interval) over @p window
     * (clipped to the axis).
     * @throws peridsif::Error if the histories differ in tips or q-domains or
     *   the window holds no sample
     */
    Comparison(const DsifHistory &fem, const std::vector<std::pair<std::string, DsifHistory>> &pd,
               const CrossCheckParameters &parameters, Window window, double interval,
               AnalyticReference analytic);

    const std::vector<double>      &times() const { return m_times; }
    const Window                   &window() const { return m_window; }
    std::size_t                     n_tips() const { return m_n_tips; }
    const std::vector<std::string> &domains() const { return m_domains; }
    /// "fem" first, then the PD runs in the order given.
    const std::vector<std::string> &methods() const { return m_methods; }
    /// Main-domain K / K_0 of @p method at @p tip for @p mode on times().
    const std::vector<double> &curve(std::size_t method, std::size_t tip, unsigned int mode) const;
    const AnalyticReference   &analytic() const { return m_analytic; }
    const std::vector<ModeMetrics> &metrics() const { return m_metrics; }
    /// Every run against Freund (empty without a Freund reference).
    const std::vector<FreundMetrics> &freund_metrics() const { return m_freund; }
    /// The time after the start of motion left out of the Freund scores (s).
    double freund_exclusion() const { return m_freund_exclusion; }
    /// Whether any run has a tip with a nonzero speed.
    bool running() const { return m_running; }
    /// The tip's x (@p what 0), y (1) (m) or speed (2, m/s) of @p method on
    /// times(); NaN for the position of a history without the tip columns.
    const std::vector<double> &motion(std::size_t method, std::size_t tip, unsigned int what) const;
    const std::vector<Check>  &checks() const { return m_checks; }
    /// Whether every scored check passed.
    bool all_passed() const;

    /**
     * comparison.csv: one row per time and tip, columns time (s), tip, then
     * K_I_<method>, K_II_<method> for each method (main q-domain), then
     * K_I_static, K_II_static, K_I_freund ("nan" where there is none; Freund's
     * running curve for a running tip); if running(), then tip_x_<method>,
     * tip_y_<method> (m), speed_<method> (m/s) for each method.
     */
    void write_csv(const std::string &file) const;

    /**
     * metrics.csv: one row per PD run, tip and mode: method,tip,mode,
     * rms_difference,max_difference (fractions of reference_peak),
     * reference_peak,pd_peak,pd_peak_time,fem_peak,fem_peak_time,pd_spread,
     * fem_spread, then one row per check ("check",what,value,tolerance); if
     * running() and there is a Freund reference, then one row per run and tip
     * against Freund: freund,method,tip,rms,max,reference_peak,fit_before,
     * fit_after,ratio,k (fits in K / K_0 per sqrt(s); nan where not measured).
     */
    void write_metrics_csv(const std::string &file) const;

  private:
    std::vector<double>      m_times;
    Window                   m_window;
    std::size_t              m_n_tips = 0;
    std::vector<std::string> m_domains;
    std::vector<std::string> m_methods;
    // m_curves[method][tip][mode][domain]
    std::vector<std::vector<std::array<std::vector<std::vector<double>>, 2>>> m_curves;
    AnalyticReference                                                         m_analytic;
    std::vector<ModeMetrics>                                                  m_metrics;
    std::vector<Check>                                                        m_checks;
    std::vector<FreundMetrics>                                                m_freund;
    bool                                                                      m_running = false;
    double m_freund_exclusion                                                           = 0.;
    // m_motion[method][tip][x, y, speed]
    std::vector<std::vector<std::array<std::vector<double>, 3>>> m_motion;
  };

  /// "K_I" or "K_II".
  inline const char *mode_name(const unsigned int mode)
  {
    return mode == 0 ? "K_I" : "K_II";
  }
} // namespace peridsif::crosscheck
