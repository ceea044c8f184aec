#pragma once
/**
 * @file metrics.h
 * The agreement measures of a cross-check, on curves sampled at one common,
 * uniform time axis: peaks, RMS and largest differences, the spread between
 * q-domains. Differences are divided by a reference peak (the peak of |FEM|),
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
} // namespace peridsif::crosscheck
