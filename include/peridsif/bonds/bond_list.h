#pragma once
/**
 * @file bond_list.h
 * The bonds of a particle set: neighbour search within the horizon, partial
 * volumes, influence functions and pre-cracks cut by an exact segment test.
 *
 * Layout (compressed rows, as a later MPI decomposition needs): particle i
 * owns the directed bonds [offsets[i], offsets[i+1]); each bond stores the
 * neighbour's local index and one weight, c / |xi|^2 = omega beta V_j /
 * |xi|^2, in single precision (8 bytes per bond in the row layout below;
 * bytes_per_bond() counts every array). The bond vector xi = x_j - x_i is
 * formed in double precision from the positions, and with it the bond's
 * weight c = (c / |xi|^2) |xi|^2 (bond_weight()): one stored weight
 * instead of two leaves the loops less to stream, for a few more flops.
 *
 * Weights live in one of two layouts, per aligned block of 8 particles:
 * - rows: the per-bond array weight_over_length2, bond b of particle i at
 *   index b - weight_shift[i / 8];
 * - padded: the block's slots are the union of its particles' neighbour
 *   index offsets j - i (ascending, the order of a sorted row); slot s
 *   stores c / |xi|^2 of the 8 particles side by side (zero where a
 *   particle has no bond at that offset: beyond the cutoff, cut by a
 *   crack). Particle i0 + l's neighbour in slot s is
 *   i0 + l + slot_offset[s], so a block's neighbours in one slot are 8
 *   consecutive particles and load without gathers. A block is padded when
 *   it is not a contiguous lattice block (below; a stencil particle's slots
 *   then hold the stencil's weights), its slots' lanes number at most
 *   about 1.29 times its bonds (zero lanes cost arithmetic; pad_blocks()
 *   gives the exact rule), and every slot's 8 neighbours are local
 *   particles (the kernels read their data unconditionally; a zero
 *   weight then cancels it).
 * for_each_weight() visits a row's bonds in either layout.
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
#include <memory>
#include <string>
#include <type_traits>
#include <utility>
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
    /// Rows for the first n_rows particles only (a distributed run's owned
    /// ones, ghosts after them); the others get empty rows. All by default.
    std::size_t n_rows = static_cast<std::size_t>(-1);
  };

  /// Memory for an array of @p bytes bytes: from the heap when small; when
  /// large, aligned to 2 MiB and offered to the kernel for transparent huge
  /// pages (Linux's madvise; elsewhere, or with the feature off, ordinary
  /// pages). Freed with release_bond_memory() and the same size.
  void *allocate_bond_memory(std::size_t bytes);
  void  release_bond_memory(void *memory, std::size_t bytes) noexcept;

  /**
   * std::allocator, except that resize() default-initialises new elements
   * (leaves numbers unset) instead of zeroing them, and that large arrays
   * take huge pages where the system offers them (allocate_bond_memory()).
   * The per-bond arrays are then filled by the threads that build the rows,
   * so their hundreds of megabytes are first touched in parallel, not
   * zeroed on one thread, with 512 times fewer page faults; the bond loops
   * then stream them with fewer TLB misses.
   */
  template <typename T>
  struct DefaultInitAllocator : std::allocator<T>
  {
    template <typename U>
    struct rebind
    {
      using other = DefaultInitAllocator<U>;
    };
    DefaultInitAllocator() = default;
    template <typename U>
    DefaultInitAllocator(const DefaultInitAllocator<U> &) noexcept
    {}
    T *allocate(const std::size_t n)
    {
      return static_cast<T *>(allocate_bond_memory(n * sizeof(T)));
    }
    void deallocate(T *p, const std::size_t n) noexcept
    {
      release_bond_memory(p, n * sizeof(T));
    }
    template <typename U>
    void construct(U *p) noexcept(std::is_nothrow_default_constructible_v<U>)
    {
      ::new (static_cast<void *>(p)) U;
    }
    template <typename U, typename... Args>
    void construct(U *p, Args &&...args)
    {
      ::new (static_cast<void *>(p)) U(std::forward<Args>(args)...);
    }
  };
  /// A per-bond array (see DefaultInitAllocator).
  template <typename T>
  using BondArray = std::vector<T, DefaultInitAllocator<T>>;

  /// The directed bonds of every particle.
  class BondList
  {
  public:
    std::vector<std::uint64_t> offsets;    ///< n_particles + 1 row starts
    BondArray<std::uint32_t>   neighbours; ///< neighbour j of each bond
    /// c / |xi|^2 = omega(|xi|) beta V_j / |xi|^2 of each bond outside
    /// padded blocks (dimensionless), bond b of particle i at
    /// b - weight_shift[i / block_size]; zero for a bond cut or broken in
    /// place.
    BondArray<float> weight_over_length2;
    /// Per block: the bonds of the padded blocks before it (absent from
    /// weight_over_length2).
    std::vector<std::uint64_t> weight_shift;

    /// Per block: its index among the padded blocks, or not_padded.
    std::vector<std::uint32_t> padded_index;
    static constexpr std::uint32_t not_padded = 0xffffffffu;
    /// n_padded + 1 starts: padded block p owns slots [padded_slots[p], padded_slots[p + 1]).
    std::vector<std::uint64_t> padded_slots;
    /// Per slot: the neighbour index offset j - i, ascending within a block.
    std::vector<std::int32_t> slot_offset;
    /// Per slot: c / |xi|^2 of the block's 8 particles.
    std::vector<float> slot_weight_over_length2;
    /// Bonds each particle lost to cracks (for the damage field).
    std::vector<std::uint32_t> n_cut;

    /// The complete family of an interior lattice particle (spacing d,
    /// volumes d^2), in the order of a row-major lattice.
    struct Stencil
    {
      std::vector<double> xi;                  ///< interleaved bond vectors (m)
      /// omega beta d^2 / |xi|^2 rounded to single precision like the
      /// per-bond weights, and c = that times |xi|^2 (m^2), as the loops
      /// form it for other particles: a bond between a stencil particle and
      /// another one is then symmetric to round-off.
      std::vector<double> weight;
      std::vector<double> weight_over_length2;
      double              weighted_volume = 0.; ///< m of a stencil particle
      /// The linear form of the interior blocks (see interior_block): c xi
      /// (interleaved x, y per bond) and the three entries xx, xy, yy of
      /// c/|xi|^2 xi (x) xi per bond, with their sums over the stencil.
      std::vector<double> weight_xi;
      std::vector<double> tensor;
      double              tensor_sum[3] = {0., 0., 0.};
      std::size_t         size() const { return weight.size(); }
    } stencil;
    /// 1 for particles whose family is exactly the stencil.
    std::vector<std::uint8_t> on_stencil;
    /// 1 for the blocks [8b, 8b + 8) of stencil particles with contiguous neighbours.
    std::vector<std::uint8_t> contiguous_block;
    /**
     * 1 for the contiguous blocks whose every neighbour is a local stencil
     * particle too: all their bonds have the stencil's weights at both ends
     * and the same weighted volume m at both ends, so the kernels sum them
     * in the linear form (ospd/kernels.cc). Kept by mark_interior_blocks(),
     * which whatever takes particles off the stencil calls.
     */
    std::vector<std::uint8_t> interior_block;
    static constexpr unsigned int block_size = 8;

    std::size_t n_particles() const { return offsets.empty() ? 0 : offsets.size() - 1; }
    std::size_t n_bonds() const { return neighbours.size(); }
    std::size_t n_padded_blocks() const { return padded_slots.empty() ? 0 : padded_slots.size() - 1; }
    /// Bytes held by the bonds: every per-bond, per-slot and per-particle array
    /// (padding included; the stencil table is not counted).
    std::size_t bytes() const;
    /// bytes() / n_bonds().
    double bytes_per_bond() const;

    /// c / |xi|^2 of bond @p b of particle @p i (walks the row: for
    /// set-up and tests, not for loops over bonds).
    float weight_over_length2_of(std::size_t i, std::uint64_t b) const;

    /// Call f(b, j, c / |xi|^2) for the bonds b of particle @p i in row
    /// order, c / |xi|^2 being a reference to the stored float.
    template <typename F>
    void for_each_weight(const std::size_t i, F &&f) { visit(*this, i, f); }
    template <typename F>
    void for_each_weight(const std::size_t i, F &&f) const { visit(*this, i, f); }

  private:
    template <typename Self, typename F>
    static void visit(Self &self, const std::size_t i, F &f)
    {
      const std::size_t block = i / block_size;
      const auto        begin = self.offsets[i], end = self.offsets[i + 1];
      const auto        p =
        block < self.padded_index.size() ? self.padded_index[block] : not_padded;
      if (p == not_padded)
        {
          const auto shift = block < self.weight_shift.size() ? self.weight_shift[block] : 0;
          for (auto b = begin; b < end; ++b)
            f(b, self.neighbours[b], self.weight_over_length2[b - shift]);
          return;
        }
      const std::size_t lane = i % block_size;
      auto              s    = self.padded_slots[p];
      for (auto b = begin; b < end; ++b)
        {
          const auto         j = self.neighbours[b];
          const std::int64_t o = std::int64_t(j) - std::int64_t(i);
          // the block's slots hold every offset of its rows, in row order
          while (self.slot_offset[s] != o)
            ++s;
          f(b, j, self.slot_weight_over_length2[block_size * s + lane]);
          ++s;
        }
    }
  };

  /// The weight c = omega beta V_j (m^2) of a bond from its stored
  /// c / |xi|^2 and its vector (@p ex, @p ey): the one expression every loop
  /// uses, so that the weighted volumes, dilatations and forces agree.
  inline double bond_weight(const float weight_over_length2, const double ex, const double ey)
  {
    return double(weight_over_length2) * (ex * ex + ey * ey);
  }

  /**
   * Store the weights of the blocks that fit in the padded layout (see the
   * file comment); the others stay in the per-bond arrays. @p n_local is
   * the number of local particles (owned and ghosts) whose data the kernels
   * can read. build_bonds() calls it; the weights of @p bonds must be in
   * the row layout (as build_bonds() makes them before calling it).
   */
  void pad_blocks(BondList &bonds, std::size_t n_local);

  /// Move every weight back to the row layout (the kernels then take their
  /// gathered row loops wherever the lattice stencil does not apply).
  void unpad_blocks(BondList &bonds);

  /**
   * Mark the particles whose family equals the lattice stencil of
   * @p options (same neighbours' offsets to 1e-9 d, weights equal to
   * single-precision round-off, 1e-6 relative) and the contiguous blocks. build_bonds() calls it;
   * call it again after changing weights (e.g. a surface correction).
   */
  void classify_families(BondList &bonds, const std::vector<double> &positions,
                         const BondOptions &options);

  /**
   * Mark the interior blocks (BondList::interior_block) from on_stencil
   * and contiguous_block. classify_families() calls it; call it again
   * after taking particles off the stencil (take_off_stencil() does).
   */
  void mark_interior_blocks(BondList &bonds);

  /// Take the particles of the listed blocks of 8 off the lattice stencil
  /// (their bonds then take the per-bond weights) and mark the interior
  /// blocks again.
  void take_off_stencil(BondList &bonds, const std::vector<std::size_t> &blocks);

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

  /**
   * Damage of each particle: the fraction of its bonds cut by cracks, those
   * cut when the list was built (n_cut) and the @p cut_in_place ones (per
   * particle: bonds later given zero weights in their rows, e.g. by a running
   * crack; empty = none).
   */
  std::vector<double> damage(const BondList &bonds, const std::vector<std::uint32_t> &cut_in_place = {});
} // namespace peridsif::bonds
