#include <peridsif/base/exceptions.h>
#include <peridsif/base/text.h>
#include <peridsif/growth/crack_growth.h>

#include <deal.II/base/parameter_handler.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <sstream>

namespace peridsif::growth
{
  using dealii::ParameterHandler;

  namespace
  {
    constexpr double infinity = std::numeric_limits<double>::infinity();

    double number(const std::string &word, const std::string &entry)
    {
      const auto value = text::to_double(word);
      require(value && std::isfinite(*value),
              "Crack growth/" + entry + ": cannot read '" + word + "' as a finite number");
      return *value;
    }

    /// "a b" -> two numbers.
    std::vector<double> numbers(const std::string &item, const std::string &entry)
    {
      std::istringstream  words(item);
      std::string         word;
      std::vector<double> values;
      while (words >> word)
        values.push_back(number(word, entry));
      return values;
    }

    std::string point_text(const Point2 &p)
    {
      std::ostringstream s;
      s << '(' << p.x << ", " << p.y << ')';
      return s.str();
    }

    /// Whether tip @p k of @p crack is its polyline's first vertex (the nearer end).
    bool at_front(const geometry::Crack &crack, const std::size_t k)
    {
      const Point2 tip = crack.tips[k];
      return (tip - crack.vertices.front()).norm_square() <
             (tip - crack.vertices.back()).norm_square();
    }
  } // namespace

  // ------------------------------------------------------- CrackGrowthParameters
  double CrackGrowthParameters::max_speed() const
  {
    double v = 0.;
    for (const auto &[t, speed] : speed_table)
      v = std::max(v, speed);
    return v;
  }

  void check_below_rayleigh_speed(const double max_speed, const double rayleigh_speed)
  {
    std::ostringstream message;
    message << "Crack growth/Speed: the largest speed " << max_speed
            << " m/s is not below the Rayleigh speed c_R = " << rayleigh_speed
            << " m/s (the running-crack fields exist below it only)";
    require(max_speed < rayleigh_speed, message.str());
  }

  void CrackGrowthParameters::declare_parameters(ParameterHandler &prm)
  {
    using namespace dealii::Patterns;
    prm.enter_subsection("Crack growth");
    prm.declare_entry("Mode", "none", Selection("none|prescribed|spontaneous"),
                      "none = stationary cracks; prescribed = the tips of 'Tips' run along "
                      "their paths at the given speed from the start time on (both models: "
                      "the particle model cuts the bonds the tip passes at the exact time it "
                      "reaches them, the finite element model releases the path's nodes); "
                      "spontaneous = the particle model breaks every bond stretched beyond the "
                      "critical stretch of 'Fracture energy' and tracks the tips (the finite "
                      "element model keeps the cracks stationary).");
    prm.declare_entry("Tips", "", Anything(),
                      "The running tips, a comma-separated list of tip numbers counted from 1 "
                      "in the order of the cracks and of each crack's tips (the cross-check's "
                      "numbering; the tip column of the DSIF files counts from 0).");
    prm.declare_entry("Start time", "0", Double(0.), "When the tips start to run (s), >= 0.");
    prm.declare_entry("Speed", "0", Anything(),
                      "The tip speed (m/s): a constant, or a table 't0 v0; t1 v1; ...' of "
                      "absolute times (s, ascending) and speeds, linear between its points and "
                      "held at its end values outside them. Speeds >= 0 and below the Rayleigh "
                      "speed. A speed of 0 leaves the results those of the stationary crack.");
    prm.declare_entry("Path", "straight", Anything(),
                      "straight = each tip runs on along its crack's direction to the plate's "
                      "boundary; or one polyline per running tip, ';' between tips, ',' between "
                      "the points 'x y' (m) the tip passes after its start, e.g. "
                      "'0.01 0, 0.02 0.005; -0.01 0'. The tip stops at its path's end.");
    prm.declare_entry("Fracture energy", "0", Double(0.),
                      "Spontaneous: G_c (J/m^2), > 0; the critical stretch follows from it, "
                      "delta, the influence function and the 2D bulk modulus "
                      "(growth/bond_failure.h).");
    prm.declare_entry("Criterion", "critical stretch", Selection("critical stretch"),
                      "Spontaneous: when a bond breaks. critical stretch = its stretch "
                      "xi.eta/|xi|^2 passes s_c = sqrt(pi G_c / (4 kappa rho delta)).");
    prm.declare_entry("No-fail zones", "", Anything(),
                      "Spontaneous: comma-separated named edges whose particle layer (No-fail "
                      "layer horizons thick) keeps all its bonds, e.g. loaded edges.");
    prm.declare_entry("No-fail layer", "1", Double(0.),
                      "Thickness of the no-fail layers, in horizons.");
    prm.declare_entry("Damage threshold", "0.25", Double(0., 1.),
                      "Spontaneous: particles whose new damage (fraction of bonds broken in the "
                      "run) reaches it form the tracked cracks.");
    prm.declare_entry("Speed window", "0", Double(0.),
                      "Spontaneous: the tip speed is the slope of the tip's advance over this "
                      "much of the last output times (s); 0 = the last two outputs.");
    prm.leave_subsection();
  }

  void CrackGrowthParameters::parse_parameters(ParameterHandler &prm)
  {
    prm.enter_subsection("Crack growth");
    const std::string mode_text = prm.get("Mode");
    const std::string tips_text = prm.get("Tips");
    start_time                  = prm.get_double("Start time");
    speed_text                  = text::trim(prm.get("Speed"));
    path_text                   = text::trim(prm.get("Path"));
    fracture_energy             = prm.get_double("Fracture energy");
    criterion                   = prm.get("Criterion");
    no_fail_zones               = text::split_list(prm.get("No-fail zones"), ',');
    no_fail_layer               = prm.get_double("No-fail layer");
    damage_threshold            = prm.get_double("Damage threshold");
    speed_window                = prm.get_double("Speed window");
    prm.leave_subsection();

    mode = mode_text == "prescribed"  ? Mode::prescribed :
           mode_text == "spontaneous" ? Mode::spontaneous :
                                        Mode::none;
    if (mode == Mode::spontaneous)
      {
        require(fracture_energy > 0.,
                "Crack growth/Fracture energy: Mode = spontaneous needs G_c > 0 (J/m^2)");
        require(damage_threshold > 0.,
                "Crack growth/Damage threshold must be > 0 with Mode = spontaneous");
      }

    tips.clear();
    std::set<unsigned int> seen;
    for (const auto &item : text::split_list(tips_text, ','))
      {
        const double n = number(item, "Tips");
        require(n >= 1. && n == std::floor(n) && n < 1e6,
                "Crack growth/Tips: '" + item + "' is not a tip number (1, 2, ...)");
        const auto tip = static_cast<unsigned int>(n) - 1;
        require(seen.insert(tip).second, "Crack growth/Tips: tip " + item + " is listed twice");
        tips.push_back(tip);
      }

    speed_table.clear();
    const auto items = text::split_list(speed_text, ';');
    require(!items.empty(), "Crack growth/Speed is empty (a speed in m/s, or 't0 v0; t1 v1')");
    if (items.size() == 1 && numbers(items[0], "Speed").size() == 1)
      speed_table.emplace_back(start_time, number(items[0], "Speed"));
    else
      for (const auto &item : items)
        {
          const auto tv = numbers(item, "Speed");
          require(tv.size() == 2, "Crack growth/Speed: '" + item +
                                    "' is not a pair 't v' (a table is 't0 v0; t1 v1; ...')");
          require(speed_table.empty() || tv[0] > speed_table.back().first,
                  "Crack growth/Speed: the table's times must increase ('" + speed_text + "')");
          speed_table.emplace_back(tv[0], tv[1]);
        }
    for (const auto &[t, v] : speed_table)
      require(v >= 0., "Crack growth/Speed: speeds must be >= 0 m/s ('" + speed_text + "')");

    paths.clear();
    if (path_text != "straight")
      for (const auto &polyline : text::split_list(path_text, ';'))
        {
          std::vector<Point2> points;
          for (const auto &item : text::split_list(polyline, ','))
            {
              const auto xy = numbers(item, "Path");
              require(xy.size() == 2, "Crack growth/Path: '" + item +
                                        "' is not a point 'x y' (m); write 'straight' or "
                                        "polylines 'x y, x y; x y'");
              points.push_back({xy[0], xy[1]});
            }
          require(!points.empty(), "Crack growth/Path: an empty polyline in '" + path_text + "'");
          paths.push_back(points);
        }

    if (mode == Mode::prescribed)
      {
        require(!tips.empty(), "Crack growth/Tips: Mode = prescribed needs at least one tip");
        require(paths.empty() || paths.size() == tips.size(),
                "Crack growth/Path: " + std::to_string(paths.size()) + " polylines for " +
                  std::to_string(tips.size()) + " running tips (one each, or 'straight')");
      }
  }

  // ---------------------------------------------------------------- SpeedHistory
  SpeedHistory::SpeedHistory(const double start_time,
                             const std::vector<std::pair<double, double>> &table)
    : m_start(start_time)
  {
    require(!table.empty(), "a speed history needs at least one point");
    // v at the start time, then the table's knots after it.
    auto speed_of = [&table](const double t) {
      if (t <= table.front().first)
        return table.front().second;
      for (std::size_t k = 1; k < table.size(); ++k)
        if (t <= table[k].first)
          {
            const double f = (t - table[k - 1].first) / (table[k].first - table[k - 1].first);
            return table[k - 1].second + f * (table[k].second - table[k - 1].second);
          }
      return table.back().second;
    };
    m_t.push_back(start_time);
    m_v.push_back(speed_of(start_time));
    m_s.push_back(0.);
    for (const auto &[t, v] : table)
      if (t > start_time)
        {
          const double dt = t - m_t.back();
          m_s.push_back(m_s.back() + 0.5 * (m_v.back() + v) * dt);
          m_t.push_back(t);
          m_v.push_back(v);
        }
  }

  double SpeedHistory::speed(const double t) const
  {
    if (m_t.empty() || t < m_start)
      return 0.;
    for (std::size_t k = 1; k < m_t.size(); ++k)
      if (t <= m_t[k])
        return m_v[k - 1] + (t - m_t[k - 1]) / (m_t[k] - m_t[k - 1]) * (m_v[k] - m_v[k - 1]);
    return m_v.back();
  }

  double SpeedHistory::arc_length(const double t) const
  {
    if (m_t.empty() || t <= m_start)
      return 0.;
    std::size_t k = 0;
    while (k + 1 < m_t.size() && t > m_t[k + 1])
      ++k;
    const double tau = t - m_t[k];
    if (k + 1 == m_t.size())
      return m_s[k] + m_v[k] * tau;
    const double a = (m_v[k + 1] - m_v[k]) / (m_t[k + 1] - m_t[k]);
    return m_s[k] + m_v[k] * tau + 0.5 * a * tau * tau;
  }

  double SpeedHistory::time_at(const double s) const
  {
    if (m_t.empty())
      return infinity;
    if (s <= 0.)
      return m_start;
    for (std::size_t k = 0; k < m_t.size(); ++k)
      {
        const bool last = k + 1 == m_t.size();
        if (!last && s > m_s[k + 1])
          continue;
        const double ds = s - m_s[k];
        if (last)
          return m_v[k] > 0. ? m_t[k] + ds / m_v[k] : infinity;
        // s_k + v_k tau + a tau^2 / 2 = s on [0, t_{k+1} - t_k]: the smallest
        // non-negative root, in the form that does not cancel.
        const double a = (m_v[k + 1] - m_v[k]) / (m_t[k + 1] - m_t[k]);
        const double disc = std::max(0., m_v[k] * m_v[k] + 2. * a * ds);
        const double q    = m_v[k] + std::sqrt(disc);
        if (q <= 0.)
          return infinity;
        return m_t[k] + 2. * ds / q;
      }
    return infinity;
  }

  // --------------------------------------------------------------------- TipPath
  TipPath::TipPath(const unsigned int tip, const Point2 &start, const Point2 &direction,
                   const std::vector<Point2> &polyline, const geometry::Domain &domain,
                   const SpeedHistory &speed, const bool reversed)
    : m_tip(tip)
    , m_reversed(reversed)
    , m_speed(speed)
  {
    m_vertices.push_back(start);
    const std::string where = "Crack growth/Path of tip " + std::to_string(tip + 1);
    if (polyline.empty())
      {
        // The first boundary segment the ray start + l direction meets.
        const double norm = direction.norm();
        require(norm > 0., where + ": the crack has no direction at its tip");
        const Point2 d      = direction * (1. / norm);
        double       length = infinity;
        for (const auto &ring : domain.rings)
          for (std::size_t k = 0; k < ring.size(); ++k)
            {
              const Point2 a = ring[k], b = ring[(k + 1) % ring.size()];
              const Point2 e = b - a;
              const double den = cross(d, e);
              if (den == 0.)
                continue;
              const Point2 w = a - start;
              const double l = cross(w, e) / den; // along the ray
              const double u = cross(w, d) / den; // along the boundary segment
              if (l > 0. && u >= 0. && u <= 1.)
                length = std::min(length, l);
            }
        require(std::isfinite(length), where + ": the straight path from " + point_text(start) +
                                         " meets no boundary");
        m_vertices.push_back(start + d * length);
      }
    else
      for (const auto &p : polyline)
        {
          require(domain.contains(p, 1e-9 * std::max(1., p.norm())),
                  where + ": the point " + point_text(p) + " lies outside the plate");
          m_vertices.push_back(p);
        }
    m_cumulative.push_back(0.);
    for (std::size_t k = 1; k < m_vertices.size(); ++k)
      {
        const Point2 a = m_vertices[k - 1], b = m_vertices[k];
        const double l = (b - a).norm();
        require(l > 0., where + ": two consecutive points coincide at " + point_text(b));
        m_cumulative.push_back(m_cumulative.back() + l);
        if (polyline.empty())
          continue;
        // A polyline segment must not leave the plate between its points
        // (through a hole or across a re-entrant corner): it may touch the
        // boundary only where the path ends.
        for (const auto &ring : domain.rings)
          for (std::size_t v = 0; v < ring.size(); ++v)
            {
              const Point2 c = ring[v], e = ring[(v + 1) % ring.size()];
              if (!geometry::segments_intersect(a, b, c, e))
                continue;
              const bool at_end = k + 1 == m_vertices.size() &&
                                  geometry::orientation(c, e, b) == 0 &&
                                  !geometry::segments_intersect(a, a + (b - a) * (1. - 1e-9), c, e);
              require(at_end, where + ": the segment from " + point_text(a) + " to " +
                                point_text(b) + " crosses the plate's boundary");
            }
        // Nor may it run into a crack (leaving its own tip aside) or cross or
        // fold back over itself.
        const Point2 from = k == 1 ? a + (b - a) * 1e-9 : a;
        for (const auto &crack : domain.cracks)
          for (const auto &segment : crack.segments())
            require(!geometry::segments_intersect(from, b, segment.a, segment.b),
                    where + ": the segment from " + point_text(a) + " to " + point_text(b) +
                      " runs into the crack '" + crack.name + "'");
        for (std::size_t j = 1; j < k; ++j)
          {
            const Point2 c = m_vertices[j - 1], e = m_vertices[j];
            const bool   meets =
              j + 1 == k ? std::abs(cross(e - c, b - a)) <= 1e-10 * (e - c).norm() * l &&
                             dot(e - c, b - a) < 0. :
                           geometry::segments_intersect(a, b, c, e);
            require(!meets, where + ": the segment from " + point_text(a) + " to " +
                              point_text(b) + " crosses or folds back over the path");
          }
      }
  }

  double TipPath::advance(const double t) const
  {
    return std::min(m_speed.arc_length(t), length());
  }

  double TipPath::time_at(const double s) const
  {
    return s > length() ? infinity : m_speed.time_at(s);
  }

  Point2 TipPath::point_at(const double s) const
  {
    if (s <= 0.)
      return m_vertices.front();
    for (std::size_t k = 1; k < m_vertices.size(); ++k)
      if (s <= m_cumulative[k])
        {
          const double f = (s - m_cumulative[k - 1]) / (m_cumulative[k] - m_cumulative[k - 1]);
          return m_vertices[k - 1] + (m_vertices[k] - m_vertices[k - 1]) * f;
        }
    return m_vertices.back();
  }

  TipPath::Nearest TipPath::nearest(const Point2 &p) const
  {
    Nearest best{0., (p - m_vertices.front()).norm()};
    for (std::size_t k = 1; k < m_vertices.size(); ++k)
      {
        const Point2 a = m_vertices[k - 1], e = m_vertices[k] - a;
        const double f = std::clamp(dot(p - a, e) / e.norm_square(), 0., 1.);
        const double d = (p - (a + e * f)).norm();
        if (d < best.distance)
          best = {m_cumulative[k - 1] + f * e.norm(), d};
      }
    return best;
  }

  TipState TipPath::state(const double t) const
  {
    const double s = advance(t);
    std::size_t  k = 1;
    while (k + 1 < m_vertices.size() && s >= m_cumulative[k])
      ++k;
    const Point2 e = m_vertices[k] - m_vertices[k - 1];
    TipState     state;
    state.position  = point_at(s);
    state.direction = e * (1. / e.norm());
    // at rest until it has moved (the start itself included), and at the end
    state.speed = s > 0. && s < length() ? m_speed.speed(t) : 0.;
    return state;
  }

  double TipPath::crossing(const Point2 &p, const Point2 &q) const
  {
    for (std::size_t k = 1; k < m_vertices.size(); ++k)
      {
        const Point2 a = m_vertices[k - 1], b = m_vertices[k];
        if (m_reversed ? !geometry::crack_separates(p, q, b, a) :
                         !geometry::crack_separates(p, q, a, b))
          continue;
        // Where [p, q] meets the line (a, b), as a fraction of [a, b];
        // collinear or parallel within round-off: its nearest end.
        const Point2 e = b - a, r = q - p;
        const double den = cross(e, r);
        double       f   = 0.;
        if (den != 0.)
          f = cross(p - a, r) / den;
        else
          f = std::min(dot(p - a, e), dot(q - a, e)) / e.norm_square();
        f = std::clamp(f, 0., 1.);
        return m_cumulative[k - 1] + f * (m_cumulative[k] - m_cumulative[k - 1]);
      }
    return -1.;
  }

  std::vector<Point2> TipPath::vertices_to(const double t) const
  {
    const double        s = advance(t);
    std::vector<Point2> result;
    for (std::size_t k = 1; k < m_vertices.size(); ++k)
      if (m_cumulative[k] < s)
        result.push_back(m_vertices[k]);
    const Point2 tip = point_at(s);
    if (s > 0. && !(result.size() > 0 && result.back() == tip))
      result.push_back(tip);
    return result;
  }

  // ------------------------------------------------------------ PrescribedGrowth
  PrescribedGrowth::PrescribedGrowth(const CrackGrowthParameters &parameters,
                                     const geometry::Domain      &domain)
    : m_initial(domain)
  {
    if (!parameters.active())
      return;
    std::vector<Point2> tips, directions;
    std::vector<bool>   front;
    for (const auto &crack : domain.cracks)
      for (std::size_t k = 0; k < crack.tips.size(); ++k)
        {
          tips.push_back(crack.tips[k]);
          directions.push_back(crack.tip_directions[k]);
          front.push_back(at_front(crack, k));
        }
    const SpeedHistory speed(parameters.start_time, parameters.speed_table);
    for (std::size_t k = 0; k < parameters.tips.size(); ++k)
      {
        const unsigned int tip = parameters.tips[k];
        require(tip < tips.size(), "Crack growth/Tips: tip " + std::to_string(tip + 1) +
                                     " does not exist (the plate has " +
                                     std::to_string(tips.size()) + " crack tips)");
        m_paths.emplace_back(tip, tips[tip], directions[tip],
                             parameters.paths.empty() ? std::vector<Point2>() : parameters.paths[k],
                             domain, speed, front[tip]);
      }
    m_max_speed = parameters.max_speed();
  }

  const TipPath *PrescribedGrowth::path_of(const unsigned int tip) const
  {
    for (const auto &p : m_paths)
      if (p.tip() == tip)
        return &p;
    return nullptr;
  }

  std::vector<TipState> PrescribedGrowth::tips_at(const double t) const
  {
    std::vector<TipState> result;
    unsigned int          index = 0;
    for (const auto &crack : m_initial.cracks)
      for (std::size_t k = 0; k < crack.tips.size(); ++k, ++index)
        {
          if (const auto *path = path_of(index))
            result.push_back(path->state(t));
          else
            result.push_back({crack.tips[k], crack.tip_directions[k], 0.});
        }
    return result;
  }

  geometry::Domain PrescribedGrowth::domain_at(const double t) const
  {
    geometry::Domain result = m_initial;
    unsigned int     index  = 0;
    for (auto &crack : result.cracks)
      {
        const auto original = crack.vertices;
        for (std::size_t k = 0; k < crack.tips.size(); ++k, ++index)
          {
            const auto *path = path_of(index);
            if (path == nullptr)
              continue;
            const auto passed = path->vertices_to(t);
            if (passed.empty())
              continue;
            const TipState state = path->state(t);
            // The tip is an end of the polyline: extend that end.
            geometry::Crack initial = crack;
            initial.vertices        = original;
            if (!at_front(initial, k))
              crack.vertices.insert(crack.vertices.end(), passed.begin(), passed.end());
            else
              crack.vertices.insert(crack.vertices.begin(), passed.rbegin(), passed.rend());
            crack.tips[k]           = state.position;
            crack.tip_directions[k] = state.direction;
          }
      }
    return result;
  }
} // namespace peridsif::growth
