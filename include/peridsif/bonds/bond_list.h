#pragma once
/**
 * @file bond_list.h
 * The bonds of a particle set: neighbour search within the horizon, partial
 * volumes, influence functions and pre-cracks cut by an exact segment test.
 *
 * Layout (compressed rows, as a later MPI decomposition needs): particle i
 * owns the directed bonds [offsets[i], offsets[i+1]); each bond stores the
 * neighbour's local index and its weights omega beta V_j and
 * omega beta V_j / |xi|^2 in single precision: 12 bytes in all. The bond
 * vector xi = x_j - x_i is formed in double precision from the positions.
 *
 * On a regular lattice most families are identical: such a particle is
 * marked `on_stencil`, and the kernels take its bond geometry from the
 * double-precision Stencil table instead of the per-bond arrays. Aligned
 * blocks of 8 stencil particles whose neighbours are 8 consecutive particles
 * for every stencil bond are marked `contiguous_block`: their bonds need no
 * gather at all.
 * Neighbour indices are local indices: with owned particles first and ghosts
 * after them (particles::ParticleSet's convention) the same list serves a
 * distributed run, rows being built for owned particles only.
 */
#include <peridsif/base/point.h>

#include <cstdint>
#include <string>
#include <vector>

namespace peridsif::bonds
{
  /// The influence function omega(|xi|).
  enum class Influence
  {
    gaussian, ///< exp(-|xi|^2 / delta^2)
    constant, ///< 1
    conical   ///< max(0, 1 - |xi| / delta)
  };

  /// Parse "gaussian", "constant" or "conical".
  Influence influence_from_string(const std::string &name);

  /// omega(@p length) for horizon @p horizon.
  double influence(Influence kind, double length, double horizon);

  /// Partial-volume factor of a neighbour at distance @p length:
  /// 1 inside delta - d/2, 1/2 + (delta - |xi|)/d up to delta + d/2, 0 beyond.
  double partial_volume(double length, double horizon, double spacing);

  struct BondOptions
  {
    double    horizon = 0.;      ///< delta (m)
    double    spacing = 0.;      ///< nominal particle spacing d (m)
    Influence influence = Influence::gaussian;
    bool      partial_volumes = true;
  };

  /// The directed bonds of every particle.
  class BondList
  {
  public:
    std::vector<std::uint64_t> offsets;    ///< n_particles + 1 row starts
    std::vector<std::uint32_t> neighbours; ///< neighbour j of each bond
    /// c = omega(|xi|) beta V_j of each bond (m^2).
    std::vector<float> weight;
    /// c / |xi|^2 of each bond (dimensionless).
    std::vector<float> weight_over_length2;
    /// Bonds each particle lost to cracks (for the damage field).
    std::vector<std::uint32_t> n_cut;

    /// The complete family of an interior lattice particle (spacing d,
    /// volumes d^2), in the order of a row-major lattice.
    struct Stencil
    {
      std::vector<double> xi;                  ///< interleaved bond vectors (m)
      /// omega beta d^2 (m^2) and omega beta d^2 / |xi|^2, rounded to single
      /// precision like the per-bond weights, so that a bond between a
      /// stencil particle and another one is symmetric to round-off.
      std::vector<double> weight;
      std::vector<double> weight_over_length2;
      double              weighted_volume = 0.; ///< m of a stencil particle
      std::size_t         size() const { return weight.size(); }
    } stencil;
    /// 1 for particles whose family is exactly the stencil.
    std::vector<std::uint8_t> on_stencil;
    /// 1 for the blocks [8b, 8b + 8) of stencil particles with contiguous neighbours.
    std::vector<std::uint8_t> contiguous_block;
    static constexpr unsigned int block_size = 8;

    std::size_t n_particles() const { return offsets.empty() ? 0 : offsets.size() - 1; }
    std::size_t n_bonds() const { return neighbours.size(); }
    /// Bytes held per bond (all per-bond arrays).
    static constexpr std::size_t bytes_per_bond = 4 + 4 + 4;
  };

  /**
   * Mark the particles whose family equals the lattice stencil of
   * @p options (same neighbours' offsets to 1e-9 d, weights equal to
   * single-precision round-off, 1e-6 relative) and the contiguous blocks. build_bonds() calls it;
   * call it again after changing weights (e.g. a surface correction).
   */
  void classify_families(BondList &bonds, const std::vector<double> &positions,
                         const BondOptions &options);

  /**
   * Build the bonds of the particles at @p positions (interleaved x0 y0 x1
   * y1 ..., m) with cell volumes @p volumes (m^2): every pair closer than the
   * horizon (delta + d/2 with partial volumes) that no crack segment of
   * @p cracks separates (geometry::crack_separates: exact, a particle on a
   * crack line belongs to the crack's left side). Rows are sorted by neighbour index. Runs in parallel;
   * the result does not depend on the number of threads.
   */
  BondList build_bonds(const std::vector<double>   &positions,
                       const std::vector<double>   &volumes,
                       const std::vector<Segment2> &cracks,
                       const BondOptions           &options);

  /// Damage of each particle: the fraction of its bonds cut by cracks.
  std::vector<double> damage(const BondList &bonds);
} // namespace peridsif::bonds
