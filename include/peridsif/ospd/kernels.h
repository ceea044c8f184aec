#pragma once
/**
 * @file kernels.h
 * The loops over bonds of the OSPD model (formulas in ospd/material.h).
 * Positions, displacements and forces are interleaved per particle (x0 y0
 * x1 y1 ...) at the interface; the two bond passes read the displacement
 * split by component (ux, uy). Every kernel writes
 * only the rows of its own particles (gather form), so results do not depend
 * on the number of threads, and none allocates.
 */
#include <peridsif/base/distribution.h>
#include <peridsif/base/point.h>
#include <peridsif/bonds/bond_list.h>
#include <peridsif/ospd/material.h>

#include <cstdint>
#include <vector>

namespace peridsif::ospd
{
  /// m_i = sum_j omega |xi|^2 V_j beta_j.
  void compute_weighted_volume(const bonds::BondList     &bonds,
                               const std::vector<double> &positions,
                               std::vector<double>       &weighted_volume);

  /// The two bond passes read the positions split by component too
  /// (@p px, @p py: one value per local particle).
  /// theta_i = (2/m_i) sum_j omega V_j beta_j (xi . eta)  (in-plane dilatation),
  /// for the displacement components @p ux, @p uy (one value per particle).
  void compute_dilatation(const bonds::BondList     &bonds,
                          const std::vector<double> &px,
                          const std::vector<double> &py,
                          const std::vector<double> &ux,
                          const std::vector<double> &uy,
                          const std::vector<double> &weighted_volume,
                          std::vector<double>       &dilatation,
                          const std::vector<std::uint32_t> *blocks = nullptr);

  /// Per-particle factors of the force pass: a_i = 2 (lambda*-G) theta_i / m_i
  /// and b_i = 8 G / m_i.
  void compute_force_factors(const Material            &material,
                             const std::vector<double> &weighted_volume,
                             const std::vector<double> &dilatation,
                             std::vector<double>       &a,
                             std::vector<double>       &b);

  /**
   * A screen for overstretched bonds that the force pass applies on the
   * way (growth::BondFailure): it sets @p flagged[block] to 1 when a bond of
   * the block has xi.eta > @p threshold |xi|^2, tested as
   * (xi.eta) c/|xi|^2 > threshold c from the bond's weight, c being
   * (c/|xi|^2) |xi|^2 (no division, a zero weight never passes), and to 0
   * otherwise. Only padded
   * blocks and rows are screened: lattice-stencil blocks share their
   * weights and cannot lose a bond, and get 0. The test is in the weights'
   * single precision, so a caller makes its decision with an exact test on
   * the flagged blocks and a threshold with a margin below it.
   */
  struct StretchScreen
  {
    double                     threshold = 0.;
    std::vector<std::uint8_t> *flagged   = nullptr; ///< one entry per block of 8 particles
  };

  /// Force density f_i (N/m^3 per unit thickness), interleaved, from the
  /// displacement components and the factors of compute_force_factors().
  /// Both passes take an optional list of the aligned blocks of 8 particles
  /// to compute (the others are left as they are); null: every block.
  void compute_force(const bonds::BondList     &bonds,
                     const std::vector<double> &px,
                     const std::vector<double> &py,
                     const std::vector<double> &ux,
                     const std::vector<double> &uy,
                     const std::vector<double> &a,
                     const std::vector<double> &b,
                     std::vector<double>       &force,
                     const std::vector<std::uint32_t> *blocks = nullptr,
                     const StretchScreen              *screen = nullptr);

  /**
   * What one force evaluation (the dilatation pass, the factors and the
   * force pass) must move and compute, by the loops the bond list sends
   * each block to: the bytes that stream from memory (the bond arrays
   * read, the per-particle arrays read and written once per pass; a
   * neighbour's values are taken to come from the caches, as the blocks
   * run in index order) and the floating-point operations (a multiply-add
   * counts 2; empty padded slots count, as they are computed). A model for
   * the benchmark's limits, not a measurement.
   */
  struct BondLoopCost
  {
    double bytes            = 0.;
    double flops            = 0.;
    double bond_evaluations = 0.; ///< 2 per directed bond (one per pass)
  };
  BondLoopCost bond_loop_cost(const bonds::BondList &bonds);

  /// Scratch space and the two passes together.
  class ForceEvaluator
  {
  public:
    ForceEvaluator(const bonds::BondList &bonds, const std::vector<double> &positions,
                   const Material &material);
    ForceEvaluator(const ForceEvaluator &)            = delete;
    ForceEvaluator &operator=(const ForceEvaluator &) = delete;

    /// Dilatation then force for @p displacement; results in force().
    /// Distributed (set_distribution()): the ghosts' displacements are taken
    /// from their owners, not from @p displacement, and so are their force
    /// factors; the ghosts' forces are 0 (their rows live elsewhere).
    void evaluate(const std::vector<double> &displacement, std::vector<double> &force);

    /// A distributed run: the ghosts lie after the owned particles, the bond
    /// list has rows for the owned ones only, and evaluate() exchanges the
    /// displacements and the force factors with the ghosts' owners; with
    /// Distribution::start_ghost_update, while the blocks that read no ghost
    /// compute (the same sums, so the same forces).
    /// @p distribution must outlive the evaluator; nullptr: one process.
    void set_distribution(const Distribution *distribution);
    const Distribution *distribution() const { return m_distribution; }
    /// Fill the ghost entries of @p displacement (interleaved) from their
    /// owners (one exchange; nothing on one process). collapsed_stress() and
    /// strain_energy() read the neighbours' displacements from their
    /// argument, so a distributed caller updates it first.
    void update_ghosts(std::vector<double> &displacement);

    /**
     * Screen the bonds for a stretch xi.eta / |xi|^2 above @p threshold in
     * every evaluate() from now on (see StretchScreen); a threshold <= 0
     * switches it off. The flags of the last evaluate() are in
     * screened_blocks().
     */
    void screen_stretch(double threshold);
    const std::vector<std::uint8_t> &screened_blocks() const { return m_flagged; }

    const std::vector<double> &weighted_volume() const { return m_weighted_volume; }
    /// Recompute the weighted volume of the listed @p particles from their
    /// current bond weights (after bonds were cut during a run).
    void update_weighted_volume(const std::vector<std::uint32_t> &particles);
    const std::vector<double> &dilatation() const { return m_dilatation; }

    /**
     * The strain energy sum_i V_i W_i (J/m, per unit thickness) of the listed
     * @p particles for @p displacement, with the bonds' current weights c
     * and weighted volumes m_i:
     *   W_i = (lambda* - G)/2 theta_i^2 + (4 G/m_i) sum_j c (xi.eta)^2/|xi|^2,
     * theta_i = (2/m_i) sum_j c (xi.eta). The force state of material.h is
     * dW_i/de (e = xi.eta/|xi|, linearised), so over all particles this is
     * -1/2 sum_i V_i f_i.u_i; on the particles at the ends of bonds about
     * to be cut, before and after the cut, it gives the energy the cut
     * dissipates (the rest of the plate's W_i does not change).
     */
    double strain_energy(const std::vector<double>        &displacement,
                         const std::vector<double>        &volumes,
                         const std::vector<std::uint32_t> &particles) const;

    /// The collapsed stress sigma_i = 1/2 sum_j (T_ij - T_ji) (x) xi V_j beta_j
    /// (seed Eq. 12 in its symmetric form), row-major 2x2 per particle, for
    /// @p displacement (evaluate() must have been called with it).
    void collapsed_stress(const std::vector<double> &displacement,
                          std::vector<double>       &stress) const;

    /// The same for the listed @p particles only (the other entries of
    /// @p stress, sized 4 per particle, are left as they are).
    void collapsed_stress(const std::vector<double>       &displacement,
                          const std::vector<unsigned int> &particles,
                          std::vector<double>             &stress) const;

  private:
    const bonds::BondList     &m_bonds;
    const std::vector<double> &m_positions;
    Material                   m_material;
    std::vector<double>        m_weighted_volume;
    std::vector<double>        m_dilatation;
    // the displacement split by component, and the force factors, so that
    // the lattice blocks load them with plain vector loads
    std::vector<double> m_px, m_py, m_ux, m_uy, m_a, m_b;
    const Distribution *m_distribution = nullptr;
    // the blocks that read no ghost, and the others (distributed)
    std::vector<std::uint32_t> m_interior_blocks, m_boundary_blocks;
    // the stretch screen (off while m_screen.threshold <= 0)
    StretchScreen             m_screen;
    std::vector<std::uint8_t> m_flagged;
  };
} // namespace peridsif::ospd
