#include <peridsif/base/exceptions.h>
#include <peridsif/growth/bond_failure.h>

#include <algorithm>
#include <cmath>
#include <map>

namespace peridsif::growth
{
  namespace
  {
    double distance(const Point2 &p, const Segment2 &s)
    {
      const Point2 ab = s.b - s.a;
      const double L2 = ab.norm_square();
      const double t  = L2 > 0. ? std::clamp(dot(p - s.a, ab) / L2, 0., 1.) : 0.;
      return (p - (s.a + ab * t)).norm();
    }
  } // namespace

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
    for (std::size_t i = 0; i < flags.size(); ++i)
      for (const auto &s : segments)
        if (distance({positions[2 * i], positions[2 * i + 1]}, s) < thickness)
          {
            flags[i] = 1;
            break;
          }
    return flags;
  }

  BondFailure::BondFailure(bonds::BondList &bonds, const std::vector<double> &positions,
                           const double critical_stretch, std::vector<std::uint8_t> no_fail,
                           const double screen_fraction)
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
    const std::size_t n = bonds.n_particles();
    m_broken_count.assign(n, 0);
    // Every particle that may lose a bond leaves the lattice stencil (its
    // weights then live in the bond arrays, where they can be zeroed one by
    // one), with its whole block; the blocks are laid out again.
    const unsigned int B       = bonds::BondList::block_size;
    bool               changed = false;
    for (std::size_t i = 0; i < n && i < bonds.on_stencil.size(); ++i)
      if (!m_no_fail[i] && bonds.on_stencil[i])
        {
          const std::size_t block = i / B;
          for (std::size_t k = block * B; k < std::min(n, (block + 1) * B); ++k)
            bonds.on_stencil[k] = 0;
          if (block < bonds.contiguous_block.size())
            bonds.contiguous_block[block] = 0;
          changed = true;
        }
    if (changed)
      {
        bonds::unpad_blocks(bonds);
        bonds::pad_blocks(bonds, n_local);
      }
  }

  const std::vector<std::uint32_t> &
  BondFailure::find(const std::vector<double> &u, const std::vector<std::uint8_t> &flagged)
  {
    m_found.clear();
    m_changed.clear();
    const unsigned int B   = bonds::BondList::block_size;
    const std::size_t  n   = m_broken_count.size();
    const double      *x   = m_positions.data();
    const double       s_c = m_critical_stretch;
    // (the bond list is only read here; apply() writes it)
    for (std::size_t block = 0; block < flagged.size(); ++block)
      if (flagged[block])
        for (std::size_t i = block * B; i < std::min(n, (block + 1) * B); ++i)
          {
            if (m_no_fail[i])
              continue;
            bool lost = false;
            m_bonds.for_each_weight(i, [&](const std::uint64_t b, const std::uint32_t j,
                                           const float c, float) {
              if (c == 0.f || m_no_fail[j])
                return;
              // the same operations from both ends: bit-identical
              const double ex = x[2 * j] - x[2 * i], ey = x[2 * j + 1] - x[2 * i + 1];
              const double xe = ex * (u[2 * j] - u[2 * i]) + ey * (u[2 * j + 1] - u[2 * i + 1]);
              if (xe > s_c * (ex * ex + ey * ey))
                {
                  m_found.push_back({static_cast<std::uint32_t>(i), b});
                  lost = true;
                }
            });
            if (lost)
              m_changed.push_back(static_cast<std::uint32_t>(i));
          }
    return m_changed;
  }

  bool BondFailure::break_bond(const std::uint32_t i, const std::uint64_t bond)
  {
    bool broke = false;
    m_bonds.for_each_weight(i, [&](const std::uint64_t b, std::uint32_t, float &c, float &c2) {
      if (b == bond && c != 0.f)
        {
          c = c2 = 0.f;
          broke  = true;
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
    return count;
  }

  std::vector<double> BondFailure::broken_pairs(const std::vector<std::uint64_t> &ids) const
  {
    // ids up to 2^53 are exact in a double
    std::vector<double> pairs;
    const auto          id = [&](const std::size_t k) {
      return ids.empty() ? double(k) : double(ids[k]);
    };
    const std::size_t n = m_broken_count.size();
    for (std::size_t i = 0; i < n; ++i)
      if (m_broken_count[i] > 0)
        m_bonds.for_each_weight(i, [&](std::uint64_t, const std::uint32_t j, const float c,
                                       float) {
          if (c == 0.f && !m_no_fail[i] && !m_no_fail[j])
            {
              pairs.push_back(id(i));
              pairs.push_back(id(j));
            }
        });
    return pairs;
  }

  std::size_t BondFailure::restore(const std::vector<double>        &pairs,
                                   const std::vector<std::uint64_t> &ids,
                                   ospd::ForceEvaluator             &forces)
  {
    require(pairs.size() % 2 == 0, "the broken bonds of a checkpoint come in pairs");
    const std::size_t n = m_broken_count.size();
    // local index of each id among the local particles (rows or not)
    std::map<double, std::uint32_t> local;
    const std::size_t               n_local = m_positions.size() / 2;
    for (std::size_t k = 0; k < n_local; ++k)
      local.emplace(ids.empty() ? double(k) : double(ids[k]), static_cast<std::uint32_t>(k));
    std::size_t count = 0;
    m_changed.clear();
    for (std::size_t p = 0; p < pairs.size(); p += 2)
      {
        const auto i = local.find(pairs[p]), j = local.find(pairs[p + 1]);
        if (i == local.end() || j == local.end() || i->second >= n)
          continue; // not a row of this process
        std::uint64_t bond = ~std::uint64_t(0);
        m_bonds.for_each_weight(i->second, [&](const std::uint64_t b, const std::uint32_t nb,
                                               float, float) {
          if (nb == j->second)
            bond = b;
        });
        require(bond != ~std::uint64_t(0),
                "the checkpoint names a broken bond that these particles do not have");
        if (break_bond(i->second, bond))
          {
            ++count;
            m_changed.push_back(i->second);
          }
      }
    std::sort(m_changed.begin(), m_changed.end());
    m_changed.erase(std::unique(m_changed.begin(), m_changed.end()), m_changed.end());
    if (count > 0)
      forces.update_weighted_volume(m_changed);
    return count;
  }
} // namespace peridsif::growth
