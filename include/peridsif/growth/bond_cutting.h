#pragma once
/**
 * @file bond_cutting.h
 * The particle side of prescribed crack growth: the bonds a running tip's
 * path crosses, each with the exact time the tip reaches its crossing
 * point, cut (both directed bonds at once) when the solver's time passes
 * that time, with the weighted volumes of their particles updated, so that
 * a crack grown to some length has exactly the bonds and weighted volumes of
 * a pre-crack of that length.
 *
 * A cut bond keeps its place in the bond list with zero weights (the
 * kernels then skip it at no cost); the damage counts it. Particles that own
 * a scheduled bond are taken off the lattice stencil at set-up (the stencil
 * loops read their weights from a shared table) and their blocks are
 * re-laid out, so that their weights can be zeroed one by one. No particle
 * is touched when no bond is scheduled (e.g. a prescribed speed of zero):
 * the run is then the stationary one, bit for bit.
 */
#include <peridsif/bonds/bond_list.h>
#include <peridsif/growth/crack_growth.h>
#include <peridsif/ospd/kernels.h>

#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

namespace peridsif::growth
{
  class BondCutter
  {
  public:
    /**
     * Schedule every bond that a path of @p growth crosses (TipPath::crossing
     * on the bond's segment, its ends taken in ascending particle order so
     * that both directed bonds get the same time), and prepare @p bonds for
     * cutting them (see the file comment).
     * @param[in] growth the running tips' paths
     * @param[in,out] bonds the bond list (its layout may change, not its bonds)
     * @param[in] positions reference positions, interleaved (m)
     * @param[in] reach the bond reach (delta, + d/2 with partial volumes) (m):
     *   particles farther than it from every path own no scheduled bond
     * @param[in] end_time bonds the tips reach only after it are not
     *   scheduled (nor their blocks taken off the stencil)
     */
    BondCutter(const PrescribedGrowth &growth, bonds::BondList &bonds,
               const std::vector<double> &positions, double reach,
               double end_time = std::numeric_limits<double>::infinity());

    /// Number of directed bonds scheduled, and of those cut so far.
    std::size_t n_scheduled() const { return m_events.size(); }
    std::size_t n_cut() const { return m_next; }
    /// The time of the next cut (s); +inf when none is left.
    double next_time() const;
    /// Per particle, the bonds cut so far (kept in the rows with zero weights;
    /// bonds::damage() counts them with this).
    const std::vector<std::uint32_t> &cut_counts() const { return m_cut_count; }

    /**
     * Cut every scheduled bond whose time is <= @p time (zero weights,
     * cut_counts() of the owner incremented), then update the weighted
     * volumes of the particles that lost a bond.
     * @return the number of directed bonds cut by this call
     */
    std::size_t cut_until(double time, bonds::BondList &bonds, ospd::ForceEvaluator &forces);

    /// The particles (sorted, once each) that cut_until(@p time) would take
    /// a bond from: those whose strain energy the cut changes.
    std::vector<std::uint32_t> particles_due(double time) const;

  private:
    struct Event
    {
      double        time;
      std::uint32_t particle;
      std::uint64_t bond;
    };
    std::vector<Event>         m_events; // by time, then particle, then bond
    std::size_t                m_next = 0;
    std::vector<std::uint32_t> m_changed; // scratch
    std::vector<std::uint32_t> m_cut_count;
  };
} // namespace peridsif::growth
