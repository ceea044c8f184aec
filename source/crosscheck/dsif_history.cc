#include <peridsif/base/exceptions.h>
#include <peridsif/base/text.h>
#include <peridsif/crosscheck/dsif_history.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>

namespace peridsif::crosscheck
{
  namespace
  {
    /// The header of stationary runs before running cracks, and the current one.
    const std::string stationary_header = "time,tip,domain,K_I,K_II,K_I_norm,K_II_norm";
    const std::string expected_header   = stationary_header + ",tip_x,tip_y,speed";
  } // namespace

  double interpolate(const Series &series, const double t)
  {
    require(!series.time.empty() && series.time.size() == series.value.size(),
            "interpolate: an empty or inconsistent series");
    const double span      = series.time.back() - series.time.front();
    const double tolerance = 1e-9 * std::max(span, 1e-300);
    require(t >= series.time.front() - tolerance && t <= series.time.back() + tolerance,
            "interpolate: time " + std::to_string(t) + " s lies outside the series [" +
                std::to_string(series.time.front()) + ", " + std::to_string(series.time.back()) +
                "] s");
    if (series.time.size() == 1 || t <= series.time.front())
      return series.value.front();
    if (t >= series.time.back())
      return series.value.back();
    const auto   upper = std::upper_bound(series.time.begin(), series.time.end(), t);
    const auto   k     = std::size_t(upper - series.time.begin());
    const double t0 = series.time[k - 1], t1 = series.time[k];
    if (t1 == t0)
      return series.value[k];
    const double s = (t - t0) / (t1 - t0);
    return (1. - s) * series.value[k - 1] + s * series.value[k];
  }

  DsifHistory::DsifHistory(const std::string &csv_file)
      : m_file(csv_file)
  {
    std::ifstream in(csv_file);
    require(static_cast<bool>(in), "cannot read the DSIF history '" + csv_file + "'");
    std::string line;
    const bool  has_header = static_cast<bool>(std::getline(in, line));
    const auto  header     = text::trim(line);
    require(has_header && (header == expected_header || header == stationary_header),
            "'" + csv_file + "' is not a DSIF history (its first line must be '" + expected_header +
                "', or '" + stationary_header + "' from a stationary run)");
    m_has_tip_motion           = header == expected_header;
    const std::size_t n_fields = m_has_tip_motion ? 10 : 7;

    // Rows come grouped by time; within one time, tips outer and domains inner.
    struct Row
    {
      double      time;
      std::size_t tip;
      std::string domain;
      double      k_i, k_ii;
      double      tip_x, tip_y, speed;
    };
    std::vector<Row> rows;
    std::size_t      line_number = 1;
    while (std::getline(in, line))
      {
        ++line_number;
        if (text::trim(line).empty())
          continue;
        const auto               where = "'" + csv_file + "' line " + std::to_string(line_number);
        std::vector<std::string> fields;
        std::size_t              begin = 0;
        for (std::size_t end; (end = line.find(',', begin)) != std::string::npos; begin = end + 1)
          fields.push_back(text::trim(line.substr(begin, end - begin)));
        fields.push_back(text::trim(line.substr(begin)));
        require(fields.size() == n_fields, where + ": expected " + std::to_string(n_fields) +
                                               " fields, found " + std::to_string(fields.size()));
        auto number = [&](const std::size_t k) {
          const auto v = text::to_double(fields[k]);
          require(v.has_value() && std::isfinite(*v),
                  where + ": '" + fields[k] + "' is not a finite number");
          return *v;
        };
        const double tip = number(1);
        require(tip >= 0. && tip == std::floor(tip), where + ": the tip must be an index");
        require(!fields[2].empty(), where + ": empty domain name");
        number(3), number(4); // K_I, K_II: unused here, but a history with a broken one is broken
        Row row{number(0), std::size_t(tip), fields[2], number(5), number(6), 0., 0., 0.};
        if (m_has_tip_motion)
          {
            row.tip_x = number(7);
            row.tip_y = number(8);
            row.speed = number(9);
            require(row.speed >= 0., where + ": the speed " + fields[9] + " is negative");
          }
        rows.push_back(row);
      }
    require(!rows.empty(), "'" + csv_file + "' holds no rows");

    // Tips and domains, in the order of the first output time.
    for (const auto &r : rows)
      {
        if (r.time != rows.front().time)
          break;
        m_n_tips = std::max(m_n_tips, r.tip + 1);
        if (std::find(m_domains.begin(), m_domains.end(), r.domain) == m_domains.end())
          m_domains.push_back(r.domain);
      }
    const std::size_t                  per_time = m_n_tips * m_domains.size();
    std::map<std::string, std::size_t> domain_index;
    for (std::size_t d = 0; d < m_domains.size(); ++d)
      domain_index[m_domains[d]] = d;

    std::vector<bool> seen;
    for (std::size_t k = 0; k < rows.size(); ++k)
      {
        const auto &r = rows[k];
        if (m_times.empty() || r.time != m_times.back())
          {
            if (!m_times.empty())
              {
                require(std::all_of(seen.begin(), seen.end(), [](bool b) { return b; }),
                        "'" + csv_file + "': time " + std::to_string(m_times.back()) +
                            " s lacks some tip/domain pairs");
                require(r.time > m_times.back(), "'" + csv_file +
                                                     "': the times go backwards at time " +
                                                     std::to_string(r.time) + " s");
              }
            m_times.push_back(r.time);
            m_values.resize(2 * per_time * m_times.size(), 0.);
            m_motion.resize(m_n_tips * m_times.size(), {{0., 0., 0.}});
            seen.assign(per_time, false);
          }
        const auto d = domain_index.find(r.domain);
        require(d != domain_index.end() && r.tip < m_n_tips,
                "'" + csv_file + "': tip " + std::to_string(r.tip) + ", domain '" + r.domain +
                    "' at time " + std::to_string(r.time) +
                    " s does not appear at the first output time");
        const std::size_t slot = r.tip * m_domains.size() + d->second;
        require(!seen[slot], "'" + csv_file + "': tip " + std::to_string(r.tip) + ", domain '" +
                                 r.domain + "' twice at time " + std::to_string(r.time) + " s");
        seen[slot]           = true;
        const std::size_t at = (m_times.size() - 1) * per_time + slot;
        m_values[2 * at]     = r.k_i;
        m_values[2 * at + 1] = r.k_ii;
        if (d->second == 0)
          m_motion[(m_times.size() - 1) * m_n_tips + r.tip] = {{r.tip_x, r.tip_y, r.speed}};
      }
    // A run killed half way may leave its last output time incomplete: drop it.
    if (!std::all_of(seen.begin(), seen.end(), [](bool b) { return b; }))
      {
        m_times.pop_back();
        m_values.resize(2 * per_time * m_times.size());
        m_motion.resize(m_n_tips * m_times.size());
        require(!m_times.empty(), "'" + csv_file + "' holds no complete output time");
      }
  }

  Series DsifHistory::normalised(const std::size_t tip, const std::string &domain,
                                 const unsigned int mode) const
  {
    require(tip < m_n_tips, "'" + m_file + "' has no tip " + std::to_string(tip));
    require(mode < 2, "normalised: mode must be 0 (K_I) or 1 (K_II)");
    const auto d = std::find(m_domains.begin(), m_domains.end(), domain);
    require(d != m_domains.end(), "'" + m_file + "' has no q-domain '" + domain + "'");
    const std::size_t per_time = m_n_tips * m_domains.size();
    const std::size_t slot     = tip * m_domains.size() + std::size_t(d - m_domains.begin());
    Series            s;
    s.time = m_times;
    s.value.resize(m_times.size());
    for (std::size_t k = 0; k < m_times.size(); ++k)
      s.value[k] = m_values[2 * (k * per_time + slot) + mode];
    return s;
  }

  Series DsifHistory::tip_position(const std::size_t tip, const unsigned int axis) const
  {
    require(tip < m_n_tips, "'" + m_file + "' has no tip " + std::to_string(tip));
    require(axis < 2, "tip_position: axis must be 0 (x) or 1 (y)");
    require(m_has_tip_motion, "'" + m_file +
                                  "' has the 7-column header of a stationary run: it does not "
                                  "say where the tips are");
    Series s;
    s.time = m_times;
    s.value.resize(m_times.size());
    for (std::size_t k = 0; k < m_times.size(); ++k)
      s.value[k] = m_motion[k * m_n_tips + tip][axis];
    return s;
  }

  Series DsifHistory::speed(const std::size_t tip) const
  {
    require(tip < m_n_tips, "'" + m_file + "' has no tip " + std::to_string(tip));
    Series s;
    s.time = m_times;
    s.value.resize(m_times.size());
    for (std::size_t k = 0; k < m_times.size(); ++k)
      s.value[k] = m_motion[k * m_n_tips + tip][2];
    return s;
  }

  bool DsifHistory::has_running_tip() const
  {
    return std::any_of(m_motion.begin(), m_motion.end(),
                       [](const std::array<double, 3> &m) { return m[2] > 0.; });
  }

  std::vector<double> common_time_axis(const std::vector<const DsifHistory *> &histories,
                                       const double                            interval)
  {
    require(interval > 0. && std::isfinite(interval),
            "common_time_axis: the interval must be positive");
    require(!histories.empty(), "common_time_axis: no history");
    double start = -1e300, end = 1e300;
    for (const auto *h : histories)
      {
        require(!h->times().empty(), "common_time_axis: an empty history");
        start = std::max(start, h->times().front());
        end   = std::min(end, h->times().back());
      }
    std::vector<double> axis;
    const auto          first = std::size_t(std::max(0., std::ceil(start / interval - 1e-9)));
    for (std::size_t k = first; double(k) * interval <= end + 1e-9 * interval; ++k)
      axis.push_back(double(k) * interval);
    require(!axis.empty(), "common_time_axis: the histories share no time");
    return axis;
  }

  std::vector<double> resample(const Series &series, const std::vector<double> &times)
  {
    std::vector<double> values(times.size());
    for (std::size_t k = 0; k < times.size(); ++k)
      values[k] = interpolate(series, times[k]);
    return values;
  }
} // namespace peridsif::crosscheck
