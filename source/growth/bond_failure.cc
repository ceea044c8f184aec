#include <peridsif/base/exceptions.h>
#include <peridsif/geometry/domain.h>
#include <peridsif/growth/bond_failure.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <tuple>

namespace peridsif::growth
{
  double influence_moment_ratio(const bonds::Influence influence)
  {
    // composite Simpson on [0, 1]: omega is smooth there, 2000 intervals
    // give the ratio to round-off
    const unsigned int n = 2000;
    double             num = 0., den = 0.;
    for (unsigned int k = 0; k <= n; ++k)
      {
        const double r = double(k) / n;
        const double w = (k == 0 || k == n) ? 1. : (k % 2 ? 4. : 2.);
        // omega(r delta) for delta = 1
        const double omega = bonds::influence(influence, r, 1.);
        num += w * omega * r * r * r * r;
        den += w * omega * r * r * r;
      }
    return num / den;
  }

  double critical_stretch(const double fracture_energy, const double bulk_modulus,
                          const double horizon, const bonds::Influence influence)
  {
    require(std::isfinite(fracture_energy) && fracture_energy > 0.,
            "Crack growth/Fracture energy must be > 0 (J/m^2)");
    require(bulk_modulus > 0. && horizon > 0., "the critical stretch needs kappa > 0 and delta > 0");
    const double pi = 3.14159265358979323846;
    return std::sqrt(pi * fracture_energy /
                     (4. * bulk_modulus * influence_moment_ratio(influence) * horizon));
  }

  std::vector<std::uint8_t> no_fail_flags(const std::vector<double>   &positions,
                                          const std::vector<Segment2> &segments,
                                          const double                 thickness)
  {
    std::vector<std::uint8_t> flags(positions.size() / 2, 0);
    if (segments.empty())
      return flags;
    // the strip beside each segment (as the driven layers of
    // dynamics::make_boundary_conditions): a zone that ends at a crack mouth
    // does not reach across the crack
    for (std::size_t i = 0; i < flags.size(); ++i)
      {
        const Point2 p{positions[2 * i], positions[2 * i + 1]};
        flags[i] = std::any_of(segments.begin(), segments.end(), [&](const Segment2 &s) {
          return geometry::beside_segment(p, s, thickness);
        });
      }
    return flags;
  }

  BondFailure::BondFailure(bonds::BondList &bonds, const std::vector<double> &positions,
                           const double critical_stretch, std::vector<std::uint8_t> no_fail,
                           const double screen_fraction, const std::size_t n_rows)
    : m_bonds(bonds)
    , m_positions(positions)
    , m_critical_stretch(critical_stretch)
    , m_screen_fraction(screen_fraction)
    , m_no_fail(std::move(no_fail))
  {
    require(std::isfinite(critical_stretch) && critical_stretch > 0.,
            "the critical stretch must be > 0");
    require(screen_fraction > 0. && screen_fraction <= 1.,
            "the stretch screen's fraction must be in (0, 1]");
    const std::size_t n_local = positions.size() / 2;
    if (m_no_fail.empty())
      m_no_fail.assign(n_local, 0);
    require(m_no_fail.size() == n_local, "BondFailure: one no-fail flag per particle expected");
    // the rows: a distributed run's owned particles (the ghosts after them
    // have empty rows)
    const std::size_t n = std::min(n_rows, bonds.n_particles());
    m_n_rows            = n;
    m_broken_count.assign(bonds.n_particles(), 0);
    // Every particle that may lose a bond leaves the lattice stencil (its
    // weights then live in the bond arrays, where they can be zeroed one by
    // one), with its whole block; the blocks are laid out again.
    const unsigned int       B = bonds::BondList::block_size;
    std::vector<std::size_t> leaving;
    for (std::size_t i = 0; i < n && i < bonds.on_stencil.size(); ++i)
      if (!m_no_fail[i] && bonds.on_stencil[i] && (leaving.empty() || leaving.back() != i / B))
        leaving.push_back(i / B);
    const bool changed = !leaving.empty();
    if (changed)
      {
        bonds::take_off_stencil(bonds, leaving);
        bonds::unpad_blocks(bonds);
        bonds::pad_blocks(bonds, n_local);
      }
    m_initial_stiffness.resize(n);
    m_initial_volume.resize(n);
    for (std::size_t i = 0; i < n; ++i)
      std::tie(m_initial_stiffness[i], m_initial_volume[i]) = family(i);
    m_detached.assign(n_local, 0.);
    if (n_local > n)
      m_ghost_break.assign(n_local, 0.);
    if (n_local > n)
      {
        m_ghost_rows.resize(n_local - n);
        for (std::size_t i = 0; i < n; ++i)
          for (auto b = bonds.offsets[i]; b < bonds.offsets[i + 1]; ++b)
            if (bonds.neighbours[b] >= n)
              m_ghost_rows[bonds.neighbours[b] - n].push_back(static_cast<std::uint32_t>(i));
      }
  }

  std::pair<double, double> BondFailure::family(const std::size_t i) const
  {
    double sum = 0., m = 0.;
    const double *x = m_positions.data();
    m_bonds.for_each_weight(i, [&](auto, const std::uint32_t j, const float c2) {
      const double ex = x[2 * j] - x[2 * i], ey = x[2 * j + 1] - x[2 * i + 1];
      const double c  = bonds::bond_weight(c2, ex, ey);
      sum += c;
      m += c * (ex * ex + ey * ey);
    });
    return {m > 0. ? sum / m : 0., m};
  }

  const std::vector<std::uint32_t> &BondFailure::find_weakened(const Distribution *distribution)
  {
    m_found.clear();
    m_changed.clear();
    const std::size_t n = m_n_rows;
    std::vector<std::uint32_t> detached;
    for (const auto i : m_last_applied)
      if (i < n && !m_no_fail[i] && m_detached[i] == 0.)
        {
          const auto [k, m] = family(i);
          if (!(k > detach_factor * m_initial_stiffness[i] ||
                m < detach_fraction * m_initial_volume[i]))
            continue;
          m_detached[i] = 1.;
          detached.push_back(i);
          ++m_n_detached;
        }
    m_last_applied.clear();
    if (distribution && distribution->update_ghosts)
      distribution->update_ghosts({&m_detached});
    // the bonds to break: every breakable bond of a detached row, and the
    // other end of each (local rows; a ghost's rows on its owner do the same
    // from the flag)
    const auto breakable = [&](const std::uint32_t i, const std::uint32_t j,
                               const float c2) { return c2 != 0.f && !m_no_fail[i] && !m_no_fail[j]; };
    for (const auto i : detached)
      m_bonds.for_each_weight(i, [&](const std::uint64_t b, const std::uint32_t j, const float c2) {
        if (!breakable(i, j, c2))
          return;
        m_found.push_back({i, b});
        m_changed.push_back(i);
        if (j < n && !m_detached[j]) // j's row: its bond to i
          m_bonds.for_each_weight(j, [&](const std::uint64_t b2, const std::uint32_t k,
                                         const float w2) {
            if (k == i && w2 != 0.f)
              {
                m_found.push_back({j, b2});
                m_changed.push_back(j);
              }
          });
      });
    for (std::size_t g = 0; g < m_ghost_rows.size(); ++g)
      if (m_detached[n + g] != 0. && !m_ghost_rows[g].empty())
        {
          const auto ghost = static_cast<std::uint32_t>(n + g);
          for (const auto j : m_ghost_rows[g])
            m_bonds.for_each_weight(j, [&](const std::uint64_t b, const std::uint32_t k,
                                           const float c2) {
              if (k == ghost && breakable(j, k, c2))
                {
                  m_found.push_back({j, b});
                  m_changed.push_back(j);
                }
            });
        }
    return sort_found();
  }

  const std::vector<std::uint32_t> &BondFailure::find(const std::vector<double>        &u,
                                                      const std::vector<std::uint8_t> &flagged,
                                                      const Distribution *distribution)
  {
    m_found.clear();
    m_changed.clear();
    const unsigned int B   = bonds::BondList::block_size;
    const std::size_t  n   = m_n_rows;
    const double      *x   = m_positions.data();
    const double       s_c = m_critical_stretch;
    // xi.eta > s_c |xi|^2, the same operations from both ends: bit-identical
    const auto over = [&](const std::size_t i, const std::size_t j) {
      const double ex = x[2 * j] - x[2 * i], ey = x[2 * j + 1] - x[2 * i + 1];
      const double xe = ex * (u[2 * j] - u[2 * i]) + ey * (u[2 * j + 1] - u[2 * i + 1]);
      return xe > s_c * (ex * ex + ey * ey);
    };
    // the other end's row of bond (i, j), if it is a local row
    const auto add_reverse = [&](const std::uint32_t i, const std::uint32_t j) {
      m_bonds.for_each_weight(j, [&](const std::uint64_t b, const std::uint32_t k, const float c2) {
        if (k == i && c2 != 0.f)
          m_found.push_back({j, b});
      });
    };
    if (distribution && distribution->update_ghosts)
      std::fill(m_ghost_break.begin(), m_ghost_break.end(), 0.);
    // (the bond list is only read here; apply() writes it)
    for (std::size_t block = 0; block < flagged.size(); ++block)
      if (flagged[block])
        for (std::size_t i = block * B; i < std::min(n, (block + 1) * B); ++i)
          {
            if (m_no_fail[i])
              continue;
            m_bonds.for_each_weight(i, [&](const std::uint64_t b, const std::uint32_t j,
                                           const float c2) {
              if (c2 == 0.f || m_no_fail[j] || !over(i, j))
                return;
              m_found.push_back({static_cast<std::uint32_t>(i), b});
              // Both ends now, whether or not the screen flagged the other
              // end's block (a stretch that jumps past s_c from below the
              // screen's threshold in one step is seen from one end only).
              if (j < n)
                add_reverse(static_cast<std::uint32_t>(i), j);
              else if (!m_ghost_break.empty())
                m_ghost_break[i] = 1.;
            });
          }
    // Distributed: the owner of a ghost end learns from the flag of its
    // partner that a bond across the two pieces broke, and tests the same
    // bonds with the same numbers.
    if (distribution && distribution->update_ghosts)
      {
        distribution->update_ghosts({&m_ghost_break});
        for (std::size_t g = 0; g < m_ghost_rows.size(); ++g)
          if (m_ghost_break[n + g] != 0.)
            {
              const auto ghost = static_cast<std::uint32_t>(n + g);
              for (const auto j : m_ghost_rows[g])
                m_bonds.for_each_weight(j, [&](const std::uint64_t b, const std::uint32_t k,
                                               const float c2) {
                  if (k == ghost && c2 != 0.f && !m_no_fail[j] && !m_no_fail[k] && over(j, k))
                    m_found.push_back({j, b});
                });
            }
      }
    return sort_found();
  }

  const std::vector<std::uint32_t> &BondFailure::sort_found()
  {
    std::sort(m_found.begin(), m_found.end(), [](const Break &a, const Break &b) {
      return a.particle != b.particle ? a.particle < b.particle : a.bond < b.bond;
    });
    m_found.erase(std::unique(m_found.begin(), m_found.end(),
                              [](const Break &a, const Break &b) {
                                return a.particle == b.particle && a.bond == b.bond;
                              }),
                  m_found.end());
    m_changed.clear();
    for (const auto &f : m_found)
      if (m_changed.empty() || m_changed.back() != f.particle)
        m_changed.push_back(f.particle);
    return m_changed;
  }

  bool BondFailure::break_bond(const std::uint32_t i, const std::uint64_t bond)
  {
    bool broke = false;
    m_bonds.for_each_weight(i, [&](const std::uint64_t b, std::uint32_t, float &c2) {
      if (b == bond && c2 != 0.f)
        {
          c2    = 0.f;
          broke = true;
        }
    });
    if (broke)
      {
        ++m_broken_count[i];
        ++m_n_broken;
      }
    return broke;
  }

  std::size_t BondFailure::apply(ospd::ForceEvaluator &forces)
  {
    std::size_t count = 0;
    for (const auto &f : m_found)
      count += break_bond(f.particle, f.bond);
    if (count > 0)
      forces.update_weighted_volume(m_changed);
    m_found.clear();
    m_last_applied.insert(m_last_applied.end(), m_changed.begin(), m_changed.end());
    return count;
  }

  namespace
  {
    /// The bonds of row @p i in the order of their neighbours' ids: (id, bond).
    std::vector<std::pair<std::uint64_t, std::uint64_t>>
    row_by_id(const bonds::BondList &bonds, const std::size_t i,
              const std::vector<std::uint64_t> &ids)
    {
      std::vector<std::pair<std::uint64_t, std::uint64_t>> row;
      bonds.for_each_weight(i, [&](const std::uint64_t b, const std::uint32_t j, float) {
        row.emplace_back(ids.empty() ? std::uint64_t(j) : ids[j], b);
      });
      std::sort(row.begin(), row.end());
      return row;
    }
  } // namespace

  std::vector<double> BondFailure::checkpoint_record(const std::vector<std::uint64_t> &ids) const
  {
    constexpr unsigned int C = record_components;
    std::vector<double>    record(C * (m_positions.size() / 2), 0.);
    for (std::size_t i = 0; i < m_n_rows; ++i)
      {
        record[C * i + 4] = m_detached[i];
        if (m_broken_count[i] == 0)
          continue;
        const auto row = row_by_id(m_bonds, i, ids);
        require(row.size() <= 128, "checkpoints of spontaneous fracture hold families of up to "
                                   "128 bonds; a particle has " + std::to_string(row.size()));
        std::uint32_t words[4] = {0, 0, 0, 0};
        for (std::size_t k = 0; k < row.size(); ++k)
          {
            if (m_bonds.weight_over_length2_of(i, row[k].second) == 0.f && m_broken_count[i] > 0)
              words[k / 32] |= std::uint32_t(1) << (k % 32);
          }
        for (unsigned int w = 0; w < 4; ++w)
          record[C * i + w] = words[w]; // exact in a double
      }
    return record;
  }

  std::size_t BondFailure::restore(const std::vector<double>        &record,
                                   const std::vector<std::uint64_t> &ids,
                                   ospd::ForceEvaluator             &forces)
  {
    constexpr unsigned int C = record_components;
    require(record.size() == C * (m_positions.size() / 2),
            "the checkpoint's broken bonds do not fit these particles");
    std::size_t count = 0;
    m_changed.clear();
    for (std::size_t i = 0; i < m_n_rows; ++i)
      {
        m_detached[i] = record[C * i + 4];
        if (record[C * i] == 0. && record[C * i + 1] == 0. && record[C * i + 2] == 0. &&
            record[C * i + 3] == 0.)
          continue;
        const auto row  = row_by_id(m_bonds, i, ids);
        bool       lost = false;
        for (std::size_t k = 0; k < row.size() && k < 128; ++k)
          {
            const auto word = static_cast<std::uint32_t>(record[C * i + k / 32]);
            if ((word >> (k % 32)) & 1u)
              if (break_bond(static_cast<std::uint32_t>(i), row[k].second))
                ++count, lost = true;
          }
        if (lost)
          m_changed.push_back(static_cast<std::uint32_t>(i));
      }
    if (count > 0)
      forces.update_weighted_volume(m_changed);
    return count;
  }
} // namespace peridsif::growth
