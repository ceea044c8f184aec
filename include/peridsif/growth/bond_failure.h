#pragma once
/**
 * @file bond_failure.h
 * Spontaneous fracture in the particle model (Crack growth/Mode =
 * spontaneous): a bond breaks, for good, when its stretch passes the
 * critical stretch s_c that the fracture energy G_c gives for the model in
 * use; the weighted volumes of its particles then follow (Le, Chan &
 * Schwartz's model normalises the dilatation and the deviatoric part by
 * them).
 *
 * The critical stretch (derivation; RUNNING_CRACKS.md section 4 asks for
 * the model's own). In the OSPD model of ospd/material.h the strain energy
 * density of particle i is
 *   W_i = (kappa - 2 G)/2 theta_i^2 + (4 G/m_i) sum_j c_ij e_ij^2,
 *   theta_i = (2/m_i) sum_j c_ij |xi| e_ij,  c_ij = omega beta V_j,
 * kappa = lambda* + G the 2D bulk modulus. W_i is split over the bonds
 * exactly, W_i = sum_j w_ij, by giving each bond its own deviatoric term
 * and its share theta_ij = (2/m_i) c_ij |xi| e_ij of the dilatation:
 *   w_ij = (kappa - 2 G)/2 theta_i theta_ij + (4 G/m_i) c_ij e_ij^2.
 * At a uniform stretch s (e = s |xi|, theta = 2 s) this is
 *   w_ij = 2 kappa s^2 c_ij |xi|^2 / m_i
 * (G drops out: the dilatational and the deviatoric parts add up to the
 * bulk modulus). The energy to break every bond across a straight line,
 * per unit length, both ends of each bond counted, is then in the
 * continuum
 *   G = 2 int_0^delta dz int_{xi_y < -z} 2 kappa s^2 omega |xi|^2 / m dA
 *     = (4 kappa s^2 / pi) rho delta,   rho = int_0^1 omega r^4 dr / int_0^1 omega r^3 dr
 * (m = 2 pi int omega r^3 dr delta^4, and int_0^delta dz over the bonds
 * below -z gives |xi_y|), so
 *   s_c = sqrt( pi G_c / (4 kappa rho delta) ),
 * rho = 4/5 (constant omega), 2/3 (conical), 0.7589 (Gaussian
 * exp(-|xi|^2/delta^2)). With omega = 1/|xi| (rho = 3/4) it is exactly Ha
 * & Bobaru's bond-based s_0 in both plane theories, where kappa = 2 G.
 * tests/test_bond_failure.cc sums w_ij over the bonds of a lattice that
 * cross a line (partial volumes, the discrete m_i) against G_c. Whether
 * the energy a running crack releases in this model is G_c is a separate
 * question, measured in the same tests and in the README.
 *
 * The stretch tested is the model's own linearised one, xi.eta / |xi|^2,
 * in double precision from the positions and displacements, which is the
 * same number, bit for bit, from both ends of a bond (x_j - x_i and
 * u_j - u_i change sign exactly): both ends break in the same step, also
 * when they lie on two processes, without a message. The force pass
 * screens the bonds on the way (ospd::StretchScreen) at a threshold of
 * screen_fraction s_c; the bonds of the blocks it flags are tested
 * exactly before the next force evaluation, at the new displacement, and
 * a bond found there breaks on both ends at once (a stretch can jump past
 * s_c from below the screen's threshold in one step, so that one end's
 * block is flagged and the other's is not: broken on one end only, the bond
 * would pull on its particle with the other end's factors, 8 G / m_j with
 * m_j no longer holding it, which blew up Kalthoff-Winkler in the first
 * version). A bond therefore breaks at the first step at which its
 * stretch is above s_c after either end's block was flagged one step
 * before (otherwise one step later).
 *
 * Bonds with an end in a no-fail zone (the particles within a layer of
 * named edges, e.g. the loaded ones) never break. The particles that may
 * lose bonds are taken off the lattice stencil at set-up (their weights
 * then live in the bond arrays), once.
 */
#include <peridsif/base/distribution.h>
#include <peridsif/base/point.h>
#include <peridsif/bonds/bond_list.h>
#include <peridsif/ospd/kernels.h>

#include <cstdint>
#include <vector>

namespace peridsif::growth
{
  /// rho = int_0^1 omega r^4 dr / int_0^1 omega r^3 dr of an influence function
  /// (see the file comment).
  double influence_moment_ratio(bonds::Influence influence);

  /**
   * The critical stretch of the file comment, s_c = sqrt(pi G_c / (4 kappa
   * rho delta)).
   * @param[in] fracture_energy G_c (J/m^2), > 0
   * @param[in] bulk_modulus kappa = lambda* + G of the 2D theory in use (Pa)
   * @param[in] horizon delta (m)
   * @param[in] influence the influence function (for rho)
   */
  double critical_stretch(double fracture_energy, double bulk_modulus, double horizon,
                          bonds::Influence influence);

  /**
   * The bond's share w_ij (J/m^3, per unit volume of particle i) of W_i for
   * @p displacement (interleaved), see the file comment: calls
   * f(bond b, neighbour j, w_ij) for every bond of particle @p i. For tests
   * and diagnostics.
   */
  template <typename F>
  void for_each_bond_energy(const bonds::BondList &bonds, const std::vector<double> &positions,
                            const std::vector<double> &displacement,
                            const std::vector<double> &weighted_volume,
                            const ospd::Material &material, std::size_t i, F &&f);

  class BondFailure
  {
  public:
    /**
     * @param[in,out] bonds the bond list (kept by reference): breakable
     *   particles leave the stencil and the blocks are laid out again (its
     *   bonds do not change); broken bonds keep their place with zero weights
     * @param[in] positions reference positions, interleaved (local
     *   particles: owned, then ghosts)
     * @param[in] critical_stretch s_c, > 0
     * @param[in] no_fail one flag per local particle: 1 = in a no-fail zone
     *   (every bond with an end there is kept); empty = none
     * @param[in] screen_fraction the screen's threshold as a fraction of
     *   s_c, in (0, 1]
     * @param[in] n_rows the particles with rows (a distributed run's owned
     *   ones, the ghosts after them); all by default
     */
    BondFailure(bonds::BondList &bonds, const std::vector<double> &positions,
                double critical_stretch, std::vector<std::uint8_t> no_fail,
                double screen_fraction = 0.8,
                std::size_t n_rows = static_cast<std::size_t>(-1));

    double critical_stretch() const { return m_critical_stretch; }
    /// The screen's threshold for ospd::ForceEvaluator::screen_stretch().
    double screen_threshold() const { return m_screen_fraction * m_critical_stretch; }

    /**
     * Find the bonds to break at @p displacement (interleaved, ghosts
     * current): those of the particles in the blocks @p flagged (from the
     * last force pass) whose exact stretch is above s_c, and the other end
     * of each (in a local row, or through @p distribution in the ghost's
     * owner: every process must call this in a distributed run). Returns
     * the particles that would lose a bond (sorted), whose strain energy
     * the break changes; apply() breaks them.
     */
    const std::vector<std::uint32_t> &find(const std::vector<double>        &displacement,
                                           const std::vector<std::uint8_t> &flagged,
                                           const Distribution *distribution = nullptr);
    /// Break the bonds found by find(): zero weights, then the weighted
    /// volumes of their particles. @return the number of directed bonds broken
    std::size_t apply(ospd::ForceEvaluator &forces);

    /**
     * After apply(): the particles whose remaining bonds became too stiff
     * for the time step are detached (all their breakable bonds broken).
     * Le's model divides the bond forces by the weighted volume m_i, so a
     * particle left with its short bonds only, m_i small against sum_j c_ij,
     * gets a stiffness (sum_j c_ij) / m_i = 1 / <|xi|^2> up to (delta/d)^4 / 4
     * times its intact value: the explicit scheme then goes unstable there
     * (measured: Kalthoff-Winkler at delta = 1 mm blew up at 28 us without
     * this). A particle whose (sum_j c_ij) / m_i exceeds detach_factor
     * times its value at set-up (2 by default: the stable step scales as
     * 1 / sqrt(stiffness), and the default Time/Safety factor of 0.7 keeps
     * a margin of 1 / 0.7^2 = 2.04) is such a fragment. A particle on a crack
     * face keeps half its family, whose ratio is its intact one.
     *
     * Finds, among the particles apply() changed, those to detach, and the
     * bonds to break with them (both ends: the neighbours' rows too; a
     * distributed run exchanges the flags with @p distribution, and every
     * process must call this when any does). Returns the rows that would
     * change; apply() breaks them.
     */
    const std::vector<std::uint32_t> &find_weakened(const Distribution *distribution);
    double detach_factor = 2.;
    /**
     * A particle is detached too when its weighted volume falls below
     * detach_fraction of its value at set-up. Breaking a bond changes the
     * normalisation of every remaining bond of its particles (W_i divides by
     * m_i), and where a particle keeps a small remnant of its family the
     * remnant's energy can grow as bonds go: on Kalthoff-Winkler at
     * delta = 1 mm the broken bonds took -42,600 J/m out of the balance
     * (energy created) and the run blew up at 41 us, at particles with m_i
     * down to 0.07 % to 25 % of m_i0 (m_i from the weights: a particle on
     * one face of a straight crack keeps 55.7 % of it, the next row 68.3 %;
     * one cut from two sides about 11 %). 0.4 lies between.
     */
    double detach_fraction = 0.4;
    /// Particles detached so far (this process's rows).
    std::size_t n_detached() const { return m_n_detached; }

    /// Directed bonds broken so far (on this process's rows).
    std::size_t n_broken() const { return m_n_broken; }
    /// Per particle, the bonds broken so far (for the damage field).
    const std::vector<std::uint32_t> &broken_counts() const { return m_broken_count; }
    /// Per particle, whether it is in a no-fail zone.
    const std::vector<std::uint8_t> &no_fail() const { return m_no_fail; }

    /// Components per particle of checkpoint_record().
    static constexpr unsigned int record_components = 5;
    /**
     * The broken bonds and detached flags for a checkpoint, record_components
     * values per local particle (ghosts 0): four words of 32 bits, bit k set
     * when the k-th bond of the particle's row in the order of the
     * neighbours' @p ids (global ids; local indices when empty) is broken,
     * and the detached flag. The order of the ids makes the record the same
     * on any number of processes.
     * @throws peridsif::Error for a family of more than 128 bonds
     */
    std::vector<double> checkpoint_record(const std::vector<std::uint64_t> &ids = {}) const;
    /**
     * Break the bonds of a checkpoint_record() (this process's rows, with the
     * same @p ids) and update the weighted volumes.
     * @return the number of directed bonds broken
     */
    std::size_t restore(const std::vector<double> &record, const std::vector<std::uint64_t> &ids,
                        ospd::ForceEvaluator &forces);

  private:
    bonds::BondList           &m_bonds;
    const std::vector<double> &m_positions;
    double                     m_critical_stretch;
    double                     m_screen_fraction;
    std::vector<std::uint8_t>  m_no_fail;
    std::vector<std::uint32_t> m_broken_count;
    std::size_t                m_n_broken = 0;
    struct Break
    {
      std::uint32_t particle;
      std::uint64_t bond;
    };
    std::vector<Break>         m_found;
    std::vector<std::uint32_t> m_changed, m_last_applied;
    // per row, (sum_j c_ij) / m_i at set-up; per local particle, a detach flag
    std::vector<double>        m_initial_stiffness, m_detached, m_ghost_break;
    // per ghost (index - n_rows), the rows with a bond to it
    std::vector<std::vector<std::uint32_t>> m_ghost_rows;
    std::size_t                m_n_detached = 0;
    std::size_t                m_n_rows     = 0;
    /// (sum_j c_ij) / m_i and m_i of row @p i with its current weights.
    std::pair<double, double> family(std::size_t i) const;
    std::vector<double> m_initial_volume;
    /// m_found sorted and without repeats; m_changed its particles.
    const std::vector<std::uint32_t> &sort_found();
    /// Zero the weights of bond @p b of particle @p i (once).
    bool break_bond(std::uint32_t i, std::uint64_t b);
  };

  /**
   * The no-fail flags of the particles at @p positions (interleaved): 1
   * within @p thickness of one of the segments @p segments and beside it
   * (the closest point of the segment not an end of it).
   */
  std::vector<std::uint8_t> no_fail_flags(const std::vector<double>   &positions,
                                          const std::vector<Segment2> &segments,
                                          double                       thickness);

  // ------------------------------------------------------------- implementation
  template <typename F>
  void for_each_bond_energy(const bonds::BondList &bonds, const std::vector<double> &positions,
                            const std::vector<double> &displacement,
                            const std::vector<double> &weighted_volume,
                            const ospd::Material &material, const std::size_t i, F &&f)
  {
    // the terms of ForceEvaluator::strain_energy(): with xe = xi.eta = |xi| e,
    // theta = (2/m) sum c xe and c e^2 = (c/|xi|^2) xe^2
    const double G  = material.shear_modulus();
    const double lg = material.lambda_star() - G; // kappa - 2 G
    const double m  = weighted_volume[i];
    if (!(m > 0.))
      return;
    const auto *x = positions.data(), *u = displacement.data();
    const auto  xe = [&](const std::uint32_t j) {
      return (x[2 * j] - x[2 * i]) * (u[2 * j] - u[2 * i]) +
             (x[2 * j + 1] - x[2 * i + 1]) * (u[2 * j + 1] - u[2 * i + 1]);
    };
    const auto c = [&](const std::uint32_t j, const float c2) {
      return bonds::bond_weight(c2, x[2 * j] - x[2 * i], x[2 * j + 1] - x[2 * i + 1]);
    };
    double sum = 0.;
    bonds.for_each_weight(i, [&](auto, const std::uint32_t j, const float c2) {
      sum += c(j, c2) * xe(j);
    });
    const double theta = 2. * sum / m;
    bonds.for_each_weight(i, [&](const std::uint64_t b, const std::uint32_t j, const float c2) {
      const double e = xe(j);
      f(b, j, 0.5 * lg * theta * (2. * c(j, c2) * e / m) + 4. * G / m * c2 * e * e);
    });
  }
} // namespace peridsif::growth
