#include <peridsif/growth/bond_cutting.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace peridsif::growth
{
  BondCutter::BondCutter(const PrescribedGrowth &growth, bonds::BondList &bonds,
                         const std::vector<double> &positions, const double reach,
                         const double end_time)
  {
    const std::size_t n = bonds.n_particles();
    m_cut_count.assign(n, 0);
    auto position = [&positions](const std::size_t i) {
      return Point2{positions[2 * i], positions[2 * i + 1]};
    };
    for (const auto &path : growth.paths())
      for (std::size_t i = 0; i < n; ++i)
        {
          const Point2 xi = position(i);
          if (path.nearest(xi).distance > reach)
            continue;
          for (auto b = bonds.offsets[i]; b < bonds.offsets[i + 1]; ++b)
            {
              const std::size_t j = bonds.neighbours[b];
              // the same segment, in the same order, from both ends
              const double s = i < j ? path.crossing(xi, position(j)) :
                                       path.crossing(position(j), xi);
              if (s < 0.)
                continue;
              const double t = path.time_at(s);
              if (std::isfinite(t) && t <= end_time)
                m_events.push_back({t, static_cast<std::uint32_t>(i), b});
            }
        }
    // A bond crossed by two paths is cut at the earlier time.
    std::sort(m_events.begin(), m_events.end(), [](const Event &a, const Event &b) {
      return a.particle != b.particle ? a.particle < b.particle :
             a.bond != b.bond         ? a.bond < b.bond :
                                        a.time < b.time;
    });
    m_events.erase(std::unique(m_events.begin(), m_events.end(),
                               [](const Event &a, const Event &b) {
                                 return a.particle == b.particle && a.bond == b.bond;
                               }),
                   m_events.end());
    std::sort(m_events.begin(), m_events.end(), [](const Event &a, const Event &b) {
      return a.time != b.time ? a.time < b.time :
             a.particle != b.particle ? a.particle < b.particle : a.bond < b.bond;
    });
    if (m_events.empty())
      return;

    // Take the blocks of the particles that will lose bonds off the lattice
    // stencil (their weights then live in the bond arrays) and lay the
    // weights out again: such blocks may now be padded.
    const unsigned int       B = bonds::BondList::block_size;
    std::vector<std::size_t> leaving;
    for (const auto &e : m_events)
      leaving.push_back(e.particle / B);
    std::sort(leaving.begin(), leaving.end());
    leaving.erase(std::unique(leaving.begin(), leaving.end()), leaving.end());
    bonds::take_off_stencil(bonds, leaving);
    bonds::unpad_blocks(bonds);
    bonds::pad_blocks(bonds, positions.size() / 2);
  }

  double BondCutter::next_time() const
  {
    return m_next < m_events.size() ? m_events[m_next].time :
                                      std::numeric_limits<double>::infinity();
  }

  std::size_t BondCutter::cut_until(const double time, bonds::BondList &bonds,
                                    ospd::ForceEvaluator &forces)
  {
    const std::size_t first = m_next;
    m_changed.clear();
    for (; m_next < m_events.size() && m_events[m_next].time <= time; ++m_next)
      {
        const auto &e = m_events[m_next];
        bonds.for_each_weight(e.particle, [&](const std::uint64_t b, std::uint32_t, float &c2) {
          if (b == e.bond)
            c2 = 0.f;
        });
        ++m_cut_count[e.particle];
        m_changed.push_back(e.particle);
      }
    if (m_next > first)
      {
        std::sort(m_changed.begin(), m_changed.end());
        m_changed.erase(std::unique(m_changed.begin(), m_changed.end()), m_changed.end());
        forces.update_weighted_volume(m_changed);
      }
    return m_next - first;
  }

  std::vector<std::uint32_t> BondCutter::particles_due(const double time) const
  {
    std::vector<std::uint32_t> particles;
    for (std::size_t k = m_next; k < m_events.size() && m_events[k].time <= time; ++k)
      particles.push_back(m_events[k].particle);
    std::sort(particles.begin(), particles.end());
    particles.erase(std::unique(particles.begin(), particles.end()), particles.end());
    return particles;
  }
} // namespace peridsif::growth
