#include <peridsif/base/exceptions.h>
#include <peridsif/base/parameters.h>
#include <peridsif/crosscheck/comparison.h>
#include <peridsif/fracture/analytic.h>
#include <peridsif/fracture/running_crack.h>
#include <peridsif/geometry/domain.h>
#include <peridsif/growth/crack_growth.h>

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

  bool AnalyticReference::runs(const std::size_t tip) const
  {
    return std::find(running_tips.begin(), running_tips.end(), tip) != running_tips.end();
  }

  double AnalyticReference::transient_K(const unsigned int mode, const double t) const
  {
    if (!has_transient() || t < arrival_time || t > arrival_time + validity)
      return nan;
    return mode == 0 ? coefficient * std::sqrt(t - arrival_time) : 0.;
  }

  double AnalyticReference::transient_K(const unsigned int mode, const double t,
                                        const std::size_t tip) const
  {
    const double stationary = transient_K(mode, t);
    return runs(tip) && t >= start_time ? speed_factor * stationary : stationary;
  }

  AnalyticReference analytic_reference(const CrossCheckParameters &p, const parameters::Case &c,
                                       const geometry::Domain &domain,
                                       const double            normalisation_length,
                                       const double            reference_stress)
  {
    return analytic_reference(p, c, growth::CrackGrowthParameters(), domain, normalisation_length,
                              reference_stress);
  }

  AnalyticReference analytic_reference(const CrossCheckParameters &p, const parameters::Case &c,
                                       const growth::CrackGrowthParameters &growth,
                                       const geometry::Domain              &domain,
                                       const double                         normalisation_length,
                                       const double                         reference_stress)
  {
    AnalyticReference reference;
    const double      K0 = reference_stress * std::sqrt(M_PI * normalisation_length);
    reference.K0         = K0;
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
    const bool speed_table = growth.active() && growth.speed_table.size() > 1;
    if (p.freund_arrival_time > 0. && speed_table)
      reference.transient_note =
          "No Freund reference: Crack growth/Speed is a table ('" + growth.speed_text +
          "'), and Freund's K_I = k(v) K_stat(t - t0) (RUNNING_CRACKS.md sec. 1) holds for a "
          "crack that runs at one constant speed only.";
    if (p.freund_arrival_time > 0. && !speed_table)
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
        const double v = growth.active() ? growth.speed_table.front().second : 0.;
        if (v > 0.)
          {
            const auto material = elastic_constants(c);
            for (const auto tip : growth.tips)
              {
                require(tip < domain.tips().size(),
                        "Crack growth/Tips: the plate has no tip " + std::to_string(tip + 1));
                reference.running_tips.push_back(tip);
              }
            reference.start_time     = growth.start_time;
            reference.speed          = v;
            reference.speed_factor   = fracture::freund_k(v, material, c.material.density);
            reference.rayleigh_speed = fracture::wave_speeds(material, c.material.density).rayleigh;
            label << "; running from " << microseconds(growth.start_time) << " at "
                  << std::setprecision(5) << v << " m/s = " << std::setprecision(3)
                  << v / reference.rayleigh_speed << " c_R, k(v) = " << std::setprecision(4)
                  << reference.speed_factor;
          }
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
      , m_freund_exclusion(parameters.freund_exclusion)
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

    // The tips' positions and speeds.
    m_motion.resize(all.size());
    for (std::size_t m = 0; m < all.size(); ++m)
      {
        m_running = m_running || all[m]->has_running_tip();
        m_motion[m].resize(m_n_tips);
        for (std::size_t tip = 0; tip < m_n_tips; ++tip)
          {
            for (unsigned int axis = 0; axis < 2; ++axis)
              m_motion[m][tip][axis] = all[m]->has_tip_motion()
                                           ? resample(all[m]->tip_position(tip, axis), m_times)
                                           : std::vector<double>(m_times.size(), nan);
            m_motion[m][tip][2] = resample(all[m]->speed(tip), m_times);
          }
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

    // Freund's solution, over its window, for every run and tip: scored
    // against Freund tolerance (0: reported only; the stationary window of
    // cases 2 and 4 is a fraction of a microsecond after a wave front, where
    // the discrete models ring). For a running tip the exclusion after the
    // start of motion is left out, and the drop of K at the start is measured
    // against k(v).
    if (m_analytic.has_transient())
      {
        const Window freund{m_analytic.arrival_time, m_analytic.arrival_time + m_analytic.validity};
        const double tolerance =
            parameters.freund_tolerance > 0. ? parameters.freund_tolerance : nan;
        const double drop_tolerance =
            parameters.drop_tolerance > 0. ? parameters.drop_tolerance : nan;
        const Window excluded{m_analytic.start_time,
                              m_analytic.start_time + parameters.freund_exclusion};
        // Per tip: Freund's curve, its peak and the scored samples (the
        // window, less the exclusion of a running tip).
        struct TipReference
        {
          std::vector<double>      exact;
          double                   top = 0.;
          std::vector<std::size_t> scored;
          std::vector<double>      scored_times;
          std::string              window;
        };
        std::vector<TipReference> references(m_n_tips);
        for (std::size_t tip = 0; tip < m_n_tips; ++tip)
          {
            auto      &r    = references[tip];
            const bool runs = m_analytic.runs(tip);
            r.exact.assign(m_times.size(), 0.);
            for (std::size_t k = 0; k < m_times.size(); ++k)
              r.exact[k] =
                  freund.contains(m_times[k]) ? m_analytic.transient_K(0, m_times[k], tip) : 0.;
            r.top = std::abs(peak(m_times, r.exact, freund).value);
            for (std::size_t k = 0; k < m_times.size(); ++k)
              if (freund.contains(m_times[k]) &&
                  !(runs && parameters.freund_exclusion > 0. && m_times[k] >= excluded.start &&
                    m_times[k] < excluded.end))
                {
                  r.scored.push_back(k);
                  r.scored_times.push_back(m_times[k]);
                }
            r.window = microseconds(freund.start) + " to " + microseconds(freund.end);
            if (runs && parameters.freund_exclusion > 0.)
              r.window +=
                  ", without " + microseconds(excluded.start) + " to " + microseconds(excluded.end);
          }
        for (std::size_t m = 0; m < all.size(); ++m)
          for (std::size_t tip = 0; tip < m_n_tips; ++tip)
            {
              const auto &r = references[tip];
              if (!(r.top > 0.))
                continue;
              auto subset = [&](const std::vector<double> &values) {
                std::vector<double> scored;
                for (const auto k : r.scored)
                  scored.push_back(values[k]);
                return scored;
              };
              FreundMetrics row;
              row.tip        = tip;
              row.method     = m_methods[m];
              row.reference  = r.top;
              row.difference = difference(r.scored_times, subset(curve(m, tip, 0)), subset(r.exact),
                                          freund, r.top);
              m_checks.push_back({"RMS(" + name_of(m) + " - Freund) / Freund's peak, K_I" +
                                      at_tip(tip) + " (" + r.window + ")",
                                  row.difference.rms, tolerance});
              if (m_analytic.runs(tip))
                {
                  try
                    {
                      row.drop =
                          sqrt_drop(m_times, curve(m, tip, 0), freund.start, m_analytic.start_time,
                                    parameters.freund_exclusion, freund.end);
                      row.has_drop = true;
                      m_checks.push_back(
                          {"drop at the start of motion, abs(K after / K before / k(v) - 1), " +
                               name_of(m) + at_tip(tip),
                           std::abs(row.drop.ratio() / m_analytic.speed_factor - 1.),
                           drop_tolerance});
                    }
                  catch (const Error &e)
                    {
                      row.drop_note = "the drop at the start of motion is not measured: " +
                                      std::string(e.what());
                    }
                }
              m_freund.push_back(row);
            }
      }
  }

  const std::vector<double> &Comparison::curve(const std::size_t method, const std::size_t tip,
                                               const unsigned int mode) const
  {
    require(method < m_curves.size() && tip < m_n_tips && mode < 2,
            "Comparison::curve: no such method, tip or mode");
    return m_curves[method][tip][mode].front();
  }

  const std::vector<double> &Comparison::motion(const std::size_t method, const std::size_t tip,
                                                const unsigned int what) const
  {
    require(method < m_motion.size() && tip < m_n_tips && what < 3,
            "Comparison::motion: no such method, tip or quantity");
    return m_motion[method][tip][what];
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
    out << ",K_I_static,K_II_static,K_I_freund";
    if (m_running)
      for (const auto &m : m_methods)
        out << ",tip_x_" << m << ",tip_y_" << m << ",speed_" << m;
    out << '\n';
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
          put(m_analytic.transient_K(0, m_times[k], tip));
          if (m_running)
            for (std::size_t m = 0; m < m_methods.size(); ++m)
              for (unsigned int what = 0; what < 3; ++what)
                put(motion(m, tip, what)[k]);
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
    if (m_running && !m_freund.empty())
      {
        out << "\nfreund,method,tip,rms,max,reference_peak,fit_before,fit_after,ratio,k\n";
        for (const auto &f : m_freund)
          {
            const bool runs = m_analytic.runs(f.tip);
            out << "freund," << f.method << ',' << f.tip << ',' << f.difference.rms << ','
                << f.difference.max << ',' << f.reference << ','
                << (f.has_drop ? f.drop.before : nan) << ',' << (f.has_drop ? f.drop.after : nan)
                << ',' << (f.has_drop ? f.drop.ratio() : nan) << ','
                << (runs ? m_analytic.speed_factor : nan) << '\n';
          }
      }
    internal::write_file(file, out.str());
  }
} // namespace peridsif::crosscheck
