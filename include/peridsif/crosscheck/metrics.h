#pragma once
/**
 * @file metrics.h
 * The agreement measures of a cross-check, on curves sampled at one common,
 * uniform time axis: peaks, RMS and largest differences, the spread between
 * q-domains; the sqrt(t) fits behind the drop of K at the start of a crack's
 * motion. Differences are divided by a reference peak (the peak of |FEM|),
 * so they read as fractions of the quantity's size.
 */
#include <vector>

namespace peridsif::crosscheck
{
  /// A closed time interval [start, end] (s).
  struct Window
  {
    double start = 0.;
    double end   = 0.;
    bool   contains(const double t) const { return t >= start && t <= end; }
  };

  /// The sample of largest magnitude: its value (with its sign) and time.
  struct Peak
  {
    double value = 0.;
    double time  = 0.;
  };

  /// RMS and largest |a - b| over a window, divided by a reference peak.
  struct Difference
  {
    double rms = 0.;
    double max = 0.;
  };

  /**
   * The sample of largest |value| among those whose time lies in @p window.
   * @throws peridsif::Error if the sizes differ or no sample lies in the window
   */
  Peak peak(const std::vector<double> &times, const std::vector<double> &values,
            const Window &window);

  /**
   * sqrt(mean (a - b)^2) / @p reference and max |a - b| / @p reference over the
   * samples in @p window (the axis is uniform, so the mean is the time average).
   * @throws peridsif::Error if the sizes differ, no sample lies in the window
   *   or @p reference <= 0
   */
  Difference difference(const std::vector<double> &times, const std::vector<double> &a,
                        const std::vector<double> &b, const Window &window, double reference);

  /**
   * The spread of several curves: max over the window of (max_k c_k(t) -
   * min_k c_k(t)) / @p reference. Zero for one curve.
   * @throws peridsif::Error if the sizes differ, no sample lies in the window
   *   or @p reference <= 0
   */
  double spread(const std::vector<double> &times, const std::vector<std::vector<double>> &curves,
                const Window &window, double reference);

  /**
   * The least-squares factor c of values ~ c sqrt(t - @p origin) over the
   * samples in @p window after @p origin: c = sum v_k s_k / sum s_k^2,
   * s_k = sqrt(t_k - origin) (the samples near the origin, where the discrete
   * models still ring after the wave front, weigh little).
   * @throws peridsif::Error if the sizes differ or no sample lies in the
   *   window after the origin
   */
  double sqrt_fit(const std::vector<double> &times, const std::vector<double> &values,
                  double origin, const Window &window);

  /// A K that grows as c sqrt(t - origin) with one factor before a time and another after it.
  struct Drop
  {
    double before = 0.; ///< c before the change (units of the values per sqrt(s))
    double after  = 0.; ///< c after it
    double ratio() const { return after / before; }
  };

  /**
   * The drop of a K ~ c sqrt(t - @p origin) at the time @p change (Freund's
   * running crack: K = K_stat before the start of motion, k(v) K_stat after):
   * sqrt_fit() over [@p origin, @p change) (the sample at the change itself
   * left out) and over [@p change + @p exclusion, @p end].
   * @throws peridsif::Error if @p origin < @p change < @p change + @p
   *   exclusion < @p end does not hold, either interval holds no sample, or the
   *   fit before the change is zero
   */
  Drop sqrt_drop(const std::vector<double> &times, const std::vector<double> &values, double origin,
                 double change, double exclusion, double end);
} // namespace peridsif::crosscheck
