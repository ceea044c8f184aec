#include <peridsif/base/exceptions.h>
#include <peridsif/crosscheck/metrics.h>

#include <algorithm>
#include <cmath>

namespace peridsif::crosscheck
{
  namespace
  {
    void check_sizes(const std::vector<double> &times, const std::vector<double> &values)
    {
      require(times.size() == values.size(), "cross-check metrics: a curve has " +
                                                 std::to_string(values.size()) + " samples for " +
                                                 std::to_string(times.size()) + " times");
    }

    void check_reference(const double reference)
    {
      require(std::isfinite(reference) && reference > 0.,
              "cross-check metrics: the reference peak must be positive (is every K zero "
              "in the window?)");
    }

    [[noreturn]] void empty_window(const Window &window)
    {
      throw Error("cross-check metrics: no sample lies in the window [" +
                  std::to_string(window.start) + ", " + std::to_string(window.end) + "] s");
    }
  } // namespace

  Peak peak(const std::vector<double> &times, const std::vector<double> &values,
            const Window &window)
  {
    check_sizes(times, values);
    Peak result;
    bool found = false;
    for (std::size_t k = 0; k < times.size(); ++k)
      if (window.contains(times[k]) && (!found || std::abs(values[k]) > std::abs(result.value)))
        {
          result = {values[k], times[k]};
          found  = true;
        }
    if (!found)
      empty_window(window);
    return result;
  }

  Difference difference(const std::vector<double> &times, const std::vector<double> &a,
                        const std::vector<double> &b, const Window &window, const double reference)
  {
    check_sizes(times, a);
    check_sizes(times, b);
    check_reference(reference);
    double      sum_of_squares = 0., largest = 0.;
    std::size_t n = 0;
    for (std::size_t k = 0; k < times.size(); ++k)
      if (window.contains(times[k]))
        {
          const double d = std::abs(a[k] - b[k]);
          sum_of_squares += d * d;
          largest = std::max(largest, d);
          ++n;
        }
    if (n == 0)
      empty_window(window);
    return {std::sqrt(sum_of_squares / double(n)) / reference, largest / reference};
  }

  double spread(const std::vector<double> &times, const std::vector<std::vector<double>> &curves,
                const Window &window, const double reference)
  {
    check_reference(reference);
    for (const auto &c : curves)
      check_sizes(times, c);
    double largest = 0.;
    bool   found   = false;
    for (std::size_t k = 0; k < times.size(); ++k)
      if (window.contains(times[k]))
        {
          found = true;
          if (curves.empty())
            continue;
          double lo = curves.front()[k], hi = lo;
          for (const auto &c : curves)
            {
              lo = std::min(lo, c[k]);
              hi = std::max(hi, c[k]);
            }
          largest = std::max(largest, hi - lo);
        }
    if (!found)
      empty_window(window);
    return largest / reference;
  }

  double sqrt_fit(const std::vector<double> &times, const std::vector<double> &values,
                  const double origin, const Window &window)
  {
    check_sizes(times, values);
    double      sum_vs = 0., sum_ss = 0.;
    std::size_t n = 0;
    for (std::size_t k = 0; k < times.size(); ++k)
      if (window.contains(times[k]) && times[k] > origin)
        {
          const double s2 = times[k] - origin;
          sum_vs += values[k] * std::sqrt(s2);
          sum_ss += s2;
          ++n;
        }
    if (n == 0)
      empty_window(Window{std::max(window.start, origin), window.end});
    return sum_vs / sum_ss;
  }

  Drop sqrt_drop(const std::vector<double> &times, const std::vector<double> &values,
                 const double origin, const double change, const double exclusion, const double end)
  {
    require(origin < change && exclusion >= 0. && change + exclusion < end,
            "cross-check metrics: the drop at " + std::to_string(change) +
                " s needs origin < change < change + exclusion < end (origin " +
                std::to_string(origin) + " s, exclusion " + std::to_string(exclusion) + " s, end " +
                std::to_string(end) + " s)");
    Drop drop;
    drop.before =
        sqrt_fit(times, values, origin, Window{origin, std::nextafter(change, -HUGE_VAL)});
    drop.after = sqrt_fit(times, values, origin, Window{change + exclusion, end});
    require(drop.before != 0.,
            "cross-check metrics: K is zero before the change at " + std::to_string(change) + " s");
    return drop;
  }
} // namespace peridsif::crosscheck
