#pragma once
/**
 * @file dsif_history.h
 * A DSIF history as pd_dsif.csv and fem_dsif.csv hold it (header
 * `time,tip,domain,K_I,K_II,K_I_norm,K_II_norm,tip_x,tip_y,speed`, or the
 * 7-column header without the tip's position and speed that stationary runs
 * wrote before running cracks), read back for comparison, and the
 * resampling of its curves onto a common time axis.
 */
#include <array>
#include <cstddef>
#include <string>
#include <vector>

namespace peridsif::crosscheck
{
  /// One curve: times (s, increasing) and values.
  struct Series
  {
    std::vector<double> time;
    std::vector<double> value;
  };

  /**
   * The linear interpolant of @p series at @p t.
   * @throws peridsif::Error if @p t lies outside [time.front(), time.back()]
   *   (beyond a relative 1e-9 of the span) or the series is empty
   */
  double interpolate(const Series &series, double t);

  /// Every normalised K of one run: per tip, per q-domain, per mode; and
  /// per tip its position and speed.
  class DsifHistory
  {
  public:
    /**
     * Read @p csv_file, with either header. The tip position and speed are
     * those of the tip's first q-domain row at each time (every domain of a
     * tip shares them).
     * @throws peridsif::Error (one line naming the file and line) on a missing
     *   file, another header, a malformed row (as many fields as the header
     *   names), a time that goes backwards, a negative speed, or a
     *   tip/domain pair missing at some output time
     */
    explicit DsifHistory(const std::string &csv_file);

    std::size_t n_tips() const { return m_n_tips; }
    /// The q-domain names in the order of the file (the first is the main one).
    const std::vector<std::string> &domains() const { return m_domains; }
    /// The output times (s).
    const std::vector<double> &times() const { return m_times; }

    /**
     * K_I / K_0 (@p mode 0) or K_II / K_0 (@p mode 1) of @p tip on the q-domain
     * @p domain.
     * @throws peridsif::Error on an unknown tip, domain or mode
     */
    Series normalised(std::size_t tip, const std::string &domain, unsigned int mode) const;

    /// Whether the file has the columns tip_x, tip_y, speed (false for the
    /// 7-column header of stationary runs).
    bool has_tip_motion() const { return m_has_tip_motion; }
    /**
     * The position of @p tip along x (@p axis 0) or y (@p axis 1) (m).
     * @throws peridsif::Error on an unknown tip or axis, or a file with the
     *   7-column header (it does not say where the tips are)
     */
    Series tip_position(std::size_t tip, unsigned int axis) const;
    /**
     * The speed of @p tip (m/s): zero throughout for a file with the
     * 7-column header (only stationary runs wrote it).
     * @throws peridsif::Error on an unknown tip
     */
    Series speed(std::size_t tip) const;
    /// Whether any tip has a nonzero speed at any time.
    bool has_running_tip() const;

  private:
    std::string              m_file;
    std::size_t              m_n_tips = 0;
    std::vector<std::string> m_domains;
    std::vector<double>      m_times;
    // m_values[(time * n_tips + tip) * n_domains + domain][mode]
    std::vector<double> m_values;
    bool                m_has_tip_motion = false;
    // m_motion[time * n_tips + tip] = {tip_x, tip_y, speed}
    std::vector<std::array<double, 3>> m_motion;
  };

  /**
   * The common time axis t_k = k @p interval, k = 0, 1, ..., up to the last
   * time that every history in @p histories reaches (within 1e-9 of the
   * interval).
   * @throws peridsif::Error if @p interval <= 0 or a history is empty
   */
  std::vector<double> common_time_axis(const std::vector<const DsifHistory *> &histories,
                                       double                                  interval);

  /// @p series resampled at @p times by interpolate().
  std::vector<double> resample(const Series &series, const std::vector<double> &times);
} // namespace peridsif::crosscheck
