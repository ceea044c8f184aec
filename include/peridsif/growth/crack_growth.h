#pragma once
/**
 * @file crack_growth.h
 * Cracks that grow along a prescribed path at a prescribed speed (the case
 * file's subsection "Crack growth", Mode = prescribed). Both models use it:
 * the particle model cuts the bonds the running tip passes, the finite
 * element model releases the nodes it passes, and both extract K at the
 * current tip with the moving-crack interaction integral.
 *
 * A running tip starts at its crack's tip at the Start time and moves along
 * its path with the speed history v(t) (constant, or piecewise linear in a
 * table of absolute times, held at its end values outside the table); it
 * has run the arc length s(t) = int_{t_start}^t v dt', which is exact
 * (piecewise quadratic) and has an exact inverse, so that every event along
 * the path (a bond crossing, a node) gets the exact time the tip reaches it.
 * The path is the crack's own direction continued to the plate's boundary
 * ("straight") or a polyline of points given per running tip; the tip stops
 * at the path's end.
 */
#include <peridsif/base/point.h>
#include <peridsif/geometry/domain.h>

#include <limits>
#include <string>
#include <utility>
#include <vector>

namespace dealii
{
  class ParameterHandler;
}

namespace peridsif::growth
{
  /// Subsection "Crack growth".
  struct CrackGrowthParameters
  {
    enum class Mode
    {
      none,       ///< stationary cracks
      prescribed, ///< the listed tips run along their paths at the given speed
      spontaneous ///< the particle model breaks overstretched bonds (bond_failure.h)
    };
    Mode mode = Mode::none;
    /// The running tips, as indices into Domain::tips() (0-based, as the tip
    /// column of the DSIF files; the case file numbers them from 1, as the
    /// cross-check's report and plots do).
    std::vector<unsigned int> tips;
    /// When the tips start to run (s), >= 0.
    double start_time = 0.;
    /// (t, v) points of the speed history (s, m/s), times ascending; one
    /// point = a constant speed.
    std::vector<std::pair<double, double>> speed_table;
    /// One polyline per running tip (the points after the tip, m), or empty
    /// for the straight path of every tip.
    std::vector<std::vector<Point2>> paths;
    /// The entries as written (for messages and the used parameters).
    std::string speed_text, path_text;

    /// Spontaneous fracture: G_c (J/m^2), the criterion, the named edges
    /// whose layer of No-fail layer horizons never breaks, and the tip
    /// tracking's damage threshold and speed window (s).
    double                   fracture_energy = 0.;
    std::string              criterion       = "critical stretch";
    std::vector<std::string> no_fail_zones;
    double                   no_fail_layer    = 1.;
    double                   damage_threshold = 0.25;
    double                   speed_window     = 0.;

    /// Prescribed growth (the tips run along given paths; both models).
    bool active() const { return mode == Mode::prescribed; }
    /// Spontaneous fracture (the particle model alone decides; the finite
    /// element model keeps the crack stationary).
    bool spontaneous() const { return mode == Mode::spontaneous; }
    /// The largest speed of the history (m/s).
    double max_speed() const;

    static void declare_parameters(dealii::ParameterHandler &prm);
    /**
     * Read the subsection.
     * @throws peridsif::Error (one line naming the entry) on a malformed
     *   speed or path, a negative or non-finite speed, times out of order, a
     *   tip listed twice, or no tip with Mode = prescribed
     */
    void parse_parameters(dealii::ParameterHandler &prm);
  };

  /**
   * Throw peridsif::Error (naming Crack growth/Speed) unless @p max_speed <
   * @p rayleigh_speed (m/s): the running-crack fields exist below c_R only.
   */
  void check_below_rayleigh_speed(double max_speed, double rayleigh_speed);

  /// The speed history of a running tip and its exact integral.
  class SpeedHistory
  {
  public:
    SpeedHistory() = default;
    /// @param[in] start_time t_start (s); @param[in] table (t, v) points, see
    /// CrackGrowthParameters::speed_table
    SpeedHistory(double start_time, const std::vector<std::pair<double, double>> &table);
    /// v(t) (m/s): 0 before the start time.
    double speed(double t) const;
    /// s(t) = int_{t_start}^t v dt' (m): 0 before the start time.
    double arc_length(double t) const;
    /// The first time at which s(t) = @p s (s); +inf if it is never reached.
    double time_at(double s) const;
    double start_time() const { return m_start; }

  private:
    double m_start = 0.;
    /// Knots (t_k, v_k, s_k) from the start time on, v linear between them,
    /// constant after the last.
    std::vector<double> m_t, m_v, m_s;
  };

  /// The position, direction of advance and speed of a crack tip.
  struct TipState
  {
    Point2 position;
    Point2 direction; ///< unit
    double speed = 0.; ///< m/s
  };

  /// The path of one running tip.
  class TipPath
  {
  public:
    /**
     * @param[in] tip index of the tip in Domain::tips()
     * @param[in] start the tip's initial position (m)
     * @param[in] direction its direction of advance (unit)
     * @param[in] polyline the points after @p start (m); empty = straight
     *   along @p direction to the first boundary segment of @p domain
     * @param[in] domain the plate (for the straight path's end)
     * @param[in] speed the speed history
     * @param[in] reversed whether the grown crack's polyline runs against the
     *   path (the tip is its crack's first vertex): crossing() then orients
     *   the path's segments as the crack's, so that points on the path's line
     *   fall on the side a pre-crack of the same shape puts them
     * @throws peridsif::Error on a path of zero length, or a polyline with a
     *   point outside the plate or a segment that crosses its boundary
     */
    TipPath(unsigned int tip, const Point2 &start, const Point2 &direction,
            const std::vector<Point2> &polyline, const geometry::Domain &domain,
            const SpeedHistory &speed, bool reversed = false);

    unsigned int tip() const { return m_tip; }
    /// The path's vertices, the start first (m).
    const std::vector<Point2> &vertices() const { return m_vertices; }
    /// The path's total length (m).
    double length() const { return m_cumulative.back(); }
    /// The arc length the tip has run at @p t (m), at most length().
    double advance(double t) const;
    /// The time the tip reaches arc length @p s (s); +inf if it never does
    /// (beyond the path's end, or a speed that stops).
    double time_at(double s) const;
    /// The point at arc length @p s along the path (clamped to the path).
    Point2 point_at(double s) const;
    /// The nearest point of the path to @p p: its arc length and distance (m).
    struct Nearest
    {
      double arc_length = 0.;
      double distance   = 0.;
    };
    Nearest nearest(const Point2 &p) const;
    /// Position, direction of advance and speed at @p t (speed 0 until the
    /// tip has moved, at the start time itself, and once the end is reached).
    TipState state(double t) const;
    /**
     * The arc length at which the segment [@p p, @p q] first meets the path
     * (closed segments, the crack rule geometry::crack_separates() for each
     * path segment, so that a bond is cut by the grown crack exactly when a
     * pre-crack of the same shape would cut it), or a negative value if it
     * meets none.
     */
    double crossing(const Point2 &p, const Point2 &q) const;
    /// The path vertices passed by @p t, and the tip's position at @p t last.
    std::vector<Point2> vertices_to(double t) const;

  private:
    unsigned int        m_tip      = 0;
    bool                m_reversed = false;
    std::vector<Point2> m_vertices;
    std::vector<double> m_cumulative; ///< arc length at each vertex
    SpeedHistory        m_speed;
  };

  /// The prescribed growth of a case: one TipPath per running tip.
  class PrescribedGrowth
  {
  public:
    PrescribedGrowth() = default;
    /**
     * @param[in] parameters the subsection (Mode = prescribed, or none: no path)
     * @param[in] domain the plate with its initial cracks
     * @throws peridsif::Error on a tip index beyond the domain's tips, a
     *   path count that is neither 0 nor the number of running tips, or any
     *   error of TipPath
     */
    PrescribedGrowth(const CrackGrowthParameters &parameters, const geometry::Domain &domain);

    bool active() const { return !m_paths.empty(); }
    const std::vector<TipPath> &paths() const { return m_paths; }
    /// The path of tip @p tip (index in Domain::tips()), or nullptr if it does not run.
    const TipPath *path_of(unsigned int tip) const;
    /// The largest speed of any running tip (m/s).
    double max_speed() const { return m_max_speed; }
    /// The state of every tip of the domain (Domain::tips() order) at @p t;
    /// a tip that does not run keeps its position with speed 0.
    std::vector<TipState> tips_at(double t) const;
    /**
     * The plate with each running tip's crack continued along its path to
     * the tip's position at @p t: the polyline gets the passed path vertices
     * and the current tip, its tip and tip direction follow. Tips keep their
     * order.
     */
    geometry::Domain domain_at(double t) const;

  private:
    geometry::Domain     m_initial;
    std::vector<TipPath> m_paths;
    double               m_max_speed = 0.;
  };
} // namespace peridsif::growth
