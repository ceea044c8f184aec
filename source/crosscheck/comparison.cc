#include <peridsif/base/exceptions.h>
#include <peridsif/base/parameters.h>
#include <peridsif/crosscheck/comparison.h>
#include <peridsif/fracture/analytic.h>
#include <peridsif/geometry/domain.h>

#include "write_file.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>

namespace peridsif::crosscheck
{
  namespace
  {
    const double nan = std::numeric_limits<double>::quiet_NaN();

    std::string microseconds(const double t)
    {
      std::ostringstream s;
      s << std::fixed << std::setprecision(2) << t * 1e6 << " us";
      return s.str();
    }

    fracture::ElasticConstants elastic_constants(const parameters::Case &c)
    {
      return fracture::ElasticConstants(c.material.youngs_modulus, c.material.poissons_ratio,
                                        c.material.plane_condition ==
                                                peridsif::PlaneCondition::strain
                                            ? fracture::PlaneCondition::strain
                                            : fracture::PlaneCondition::stress);
    }
  } // namespace

  double AnalyticReference::static_K(const unsigned int mode) const
  {
    return has_static() ? static_value[mode] : nan;
  }

  double AnalyticReference::transient_K(const unsigned int mode, const double t) const
  {
    if (!has_transient() || t < arrival_time || t > arrival_time + validity)
      return nan;
    return mode == 0 ? coefficient * std::sqrt(t - arrival_time) : 0.;
  }

  AnalyticReference analytic_reference(const CrossCheckParameters &p, const parameters::Case &c,
                                       const geometry::Domain &domain,
                                       const double            normalisation_length,
                                       const double            reference_stress)
  {
    AnalyticReference reference;
    const double      K0 = reference_stress * std::sqrt(M_PI * normalisation_length);
    using Static         = CrossCheckParameters::StaticReference;
    if (p.static_reference != Static::none)
      {
        require(domain.cracks.size() == 1 && domain.cracks[0].tips.size() == 2,
                "Cross check/Static reference: griffith and tada centre need one crack with two "
                "tips");
        const auto  &tips = domain.cracks[0].tips;
        const double dx = tips[1].x - tips[0].x, dy = tips[1].y - tips[0].y;
        const double a = 0.5 * std::hypot(dx, dy);
        if (p.static_reference == Static::griffith)
          {
            // The crack angle from the x axis, in (-pi/2, pi/2].
            double beta = std::atan2(dy, dx);
            if (beta > M_PI / 2.)
              beta -= M_PI;
            if (beta <= -M_PI / 2.)
              beta += M_PI;
            const auto k           = fracture::inclined_griffith_sif(reference_stress, a, beta);
            reference.static_value = {{k.K_I / K0, k.K_II / K0}};
            std::ostringstream label;
            label << "static, inclined Griffith crack in an infinite plate (a = "
                  << std::setprecision(4) << a * 1e3 << " mm, " << std::round(beta * 180. / M_PI)
                  << " deg)";
            reference.static_label = label.str();
          }
        else
          {
            require(std::abs(dy) <= 1e-9 * std::abs(dx),
                    "Cross check/Static reference: tada centre needs a horizontal crack");
            const auto   box       = domain.bounding_box();
            const double b         = 0.5 * (box.second.x - box.first.x);
            const double F         = fracture::tada_centre_crack_factor(a / b);
            reference.static_value = {{F * reference_stress * std::sqrt(M_PI * a) / K0, 0.}};
            std::ostringstream label;
            label << "static, centre crack in a strip (Tada, a/b = " << a / b << ")";
            reference.static_label = label.str();
          }
      }
    if (p.freund_arrival_time > 0.)
      {
        reference.arrival_time = p.freund_arrival_time;
        reference.validity     = p.freund_validity;
        reference.coefficient =
            fracture::freund_mode_I_sif(p.freund_pressure * reference_stress, 1.,
                                        elastic_constants(c), c.material.density) /
            K0;
        std::ostringstream label;
        label << "Freund, semi-infinite crack, faces loaded by " << p.freund_pressure
              << " sigma_0 at " << microseconds(p.freund_arrival_time);
        reference.transient_label = label.str();
      }
    return reference;
  }

  Comparison::Comparison(const DsifHistory                                      &fem,
                         const std::vector<std::pair<std::string, DsifHistory>> &pd,
                         const CrossCheckParameters &parameters, Window window,
                         const double interval, AnalyticReference analytic)
      : m_n_tips(fem.n_tips())
      , m_domains(fem.domains())
      , m_analytic(std::move(analytic))
  {
    std::vector<const DsifHistory *> all = {&fem};
    m_methods.push_back("fem");
    for (const auto &[name, history] : pd)
      {
        require(history.n_tips() == fem.n_tips() && history.domains() == fem.domains(),
                "cross-check: the " + name +
                    " history and the FEM history differ in their tips or q-domains");
        all.push_back(&history);
        m_methods.push_back(name);
      }
    m_times    = common_time_axis(all, interval);
    window.end = std::min(window.end, m_times.back());
    require(window.start <= window.end, "cross-check: the window [" + microseconds(window.start) +
                                            ", " + microseconds(window.end) +
                                            "] lies outside the common time axis [0, " +
                                            microseconds(m_times.back()) + "]");
    m_window = window;

    m_curves.resize(all.size());
    for (std::size_t m = 0; m < all.size(); ++m)
      {
        m_curves[m].resize(m_n_tips);
        for (std::size_t tip = 0; tip < m_n_tips; ++tip)
          for (unsigned int mode = 0; mode < 2; ++mode)
            for (const auto &d : m_domains)
              m_curves[m][tip][mode].push_back(resample(all[m]->normalised(tip, d, mode), m_times));
      }

    // The reference peak: |FEM| of the mode, or of K_I for K_II of a pure mode I case.
    auto reference_peak = [&](const std::size_t tip, const unsigned int mode) {
      const unsigned int of = parameters.pure_mode_I ? 0 : mode;
      return std::abs(peak(m_times, curve(0, tip, of), m_window).value);
    };
    auto name_of = [&](const std::size_t m) {
      return m == 0 ? std::string("FEM") : "PD " + m_methods[m].substr(m_methods[m].find('_') + 1);
    };
    auto at_tip = [&](const std::size_t tip) {
      return m_n_tips > 1 ? ", tip " + std::to_string(tip + 1) : std::string();
    };

    for (std::size_t tip = 0; tip < m_n_tips; ++tip)
      for (unsigned int mode = 0; mode < 2; ++mode)
        {
          const double reference = reference_peak(tip, mode);
          for (std::size_t m = 1; m < all.size(); ++m)
            {
              ModeMetrics row;
              row.tip        = tip;
              row.mode       = mode;
              row.method     = m_methods[m];
              row.reference  = reference;
              row.difference = difference(m_times, curve(m, tip, mode), curve(0, tip, mode),
                                          m_window, reference);
              row.pd_peak    = peak(m_times, curve(m, tip, mode), m_window);
              row.fem_peak   = peak(m_times, curve(0, tip, mode), m_window);
              row.pd_spread  = spread(m_times, m_curves[m][tip][mode], m_window, reference);
              row.fem_spread = spread(m_times, m_curves[0][tip][mode], m_window, reference);
              m_metrics.push_back(row);
              m_checks.push_back(
                  {"RMS(" + name_of(m) + " - FEM) / peak, " + mode_name(mode) + at_tip(tip),
                   row.difference.rms, parameters.difference_tolerance});
            }
        }

    // Path independence, per run.
    if (m_domains.size() > 1)
      for (std::size_t m = 0; m < all.size(); ++m)
        for (std::size_t tip = 0; tip < m_n_tips; ++tip)
          for (unsigned int mode = 0; mode < 2; ++mode)
            m_checks.push_back(
                {"q-domain spread / peak, " + name_of(m) + ", " + mode_name(mode) + at_tip(tip),
                 spread(m_times, m_curves[m][tip][mode], m_window, reference_peak(tip, mode)),
                 parameters.spread_tolerance});

    // Symmetry: the tips are images of each other.
    if (parameters.symmetric_tips && m_n_tips == 2)
      for (std::size_t m = 0; m < all.size(); ++m)
        for (unsigned int mode = 0; mode < 2; ++mode)
          m_checks.push_back({"max |tip 1 - tip 2| / peak, " + name_of(m) + ", " + mode_name(mode),
                              difference(m_times, curve(m, 0, mode), curve(m, 1, mode), m_window,
                                         reference_peak(0, mode))
                                  .max,
                              parameters.spread_tolerance});

    // Pure mode I: K_II must vanish.
    if (parameters.pure_mode_I)
      {
        const std::vector<double> zero(m_times.size(), 0.);
        for (std::size_t m = 0; m < all.size(); ++m)
          for (std::size_t tip = 0; tip < m_n_tips; ++tip)
            m_checks.push_back(
                {"max |K_II| / peak |K_I|, " + name_of(m) + at_tip(tip),
                 difference(m_times, curve(m, tip, 1), zero, m_window, reference_peak(tip, 0)).max,
                 parameters.mode_II_tolerance});
      }

    // Freund's early-time solution, over its window (reported, not scored:
    // the window is a fraction of a microsecond after a wave front, where the
    // discrete models ring).
    if (m_analytic.has_transient())
      {
        const Window freund{m_analytic.arrival_time, m_analytic.arrival_time + m_analytic.validity};
        std::vector<double> exact(m_times.size(), 0.);
        for (std::size_t k = 0; k < m_times.size(); ++k)
          exact[k] = freund.contains(m_times[k]) ? m_analytic.transient_K(0, m_times[k]) : 0.;
        const double top = std::abs(peak(m_times, exact, freund).value);
        if (top > 0.)
          for (std::size_t m = 0; m < all.size(); ++m)
            for (std::size_t tip = 0; tip < m_n_tips; ++tip)
              m_checks.push_back(
                  {"RMS(" + name_of(m) + " - Freund) / Freund's peak, K_I" + at_tip(tip) + " (" +
                       microseconds(freund.start) + " to " + microseconds(freund.end) + ")",
                   difference(m_times, curve(m, tip, 0), exact, freund, top).rms, nan});
      }
  }

  const std::vector<double> &Comparison::curve(const std::size_t method, const std::size_t tip,
                                               const unsigned int mode) const
  {
    require(method < m_curves.size() && tip < m_n_tips && mode < 2,
            "Comparison::curve: no such method, tip or mode");
    return m_curves[method][tip][mode].front();
  }

  bool Comparison::all_passed() const
  {
    return std::all_of(m_checks.begin(), m_checks.end(), [](const Check &c) { return c.passed(); });
  }

  void Comparison::write_csv(const std::string &file) const
  {
    std::ostringstream out;
    out << "time,tip";
    for (const auto &m : m_methods)
      out << ",K_I_" << m << ",K_II_" << m;
    out << ",K_I_static,K_II_static,K_I_freund\n";
    out << std::setprecision(10);
    for (std::size_t k = 0; k < m_times.size(); ++k)
      for (std::size_t tip = 0; tip < m_n_tips; ++tip)
        {
          out << m_times[k] << ',' << tip;
          for (std::size_t m = 0; m < m_methods.size(); ++m)
            out << ',' << curve(m, tip, 0)[k] << ',' << curve(m, tip, 1)[k];
          auto put = [&](const double v) {
            if (std::isnan(v))
              out << ",nan";
            else
              out << ',' << v;
          };
          put(m_analytic.static_K(0));
          put(m_analytic.static_K(1));
          put(m_analytic.transient_K(0, m_times[k]));
          out << '\n';
        }
    internal::write_file(file, out.str());
  }

  void Comparison::write_metrics_csv(const std::string &file) const
  {
    std::ostringstream out;
    out << std::setprecision(8)
        << "method,tip,mode,rms_difference,max_difference,reference_peak,pd_peak,pd_peak_time,"
           "fem_peak,fem_peak_time,pd_spread,fem_spread\n";
    for (const auto &m : m_metrics)
      out << m.method << ',' << m.tip << ',' << mode_name(m.mode) << ',' << m.difference.rms << ','
          << m.difference.max << ',' << m.reference << ',' << m.pd_peak.value << ','
          << m.pd_peak.time << ',' << m.fem_peak.value << ',' << m.fem_peak.time << ','
          << m.pd_spread << ',' << m.fem_spread << '\n';
    out << "\ncheck,what,value,tolerance\n";
    for (const auto &c : m_checks)
      out << "check,\"" << c.what << "\"," << c.value << ',' << c.tolerance << '\n';
    internal::write_file(file, out.str());
  }
} // namespace peridsif::crosscheck
