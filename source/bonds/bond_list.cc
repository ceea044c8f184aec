#include <peridsif/base/exceptions.h>
#include <peridsif/bonds/bond_list.h>
#include <peridsif/geometry/domain.h>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#if __has_include(<sys/mman.h>)
#  include <sys/mman.h> // madvise
#endif

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <new>
#include <numeric>
#include <sstream>
#include <utility>

namespace peridsif::bonds
{
  namespace
  {
    constexpr std::size_t huge_page = std::size_t(2) << 20;
    /// Arrays from this size on take huge pages (a few of them at least).
    constexpr std::size_t huge_threshold = 4 * huge_page;
  } // namespace

  void *allocate_bond_memory(const std::size_t bytes)
  {
    if (bytes < huge_threshold)
      return ::operator new(bytes);
    const std::size_t rounded = (bytes + huge_page - 1) / huge_page * huge_page;
    void             *memory  = std::aligned_alloc(huge_page, rounded);
    if (!memory)
      throw std::bad_alloc();
#ifdef MADV_HUGEPAGE
    madvise(memory, rounded, MADV_HUGEPAGE); // a hint: ignored where unsupported
#endif
    return memory;
  }

  void release_bond_memory(void *memory, const std::size_t bytes) noexcept
  {
    if (bytes < huge_threshold)
      ::operator delete(memory);
    else
      std::free(memory);
  }

  Influence influence_from_string(const std::string &name)
  {
    if (name == "gaussian")
      return Influence::gaussian;
    if (name == "constant")
      return Influence::constant;
    if (name == "conical")
      return Influence::conical;
    throw Error("unknown influence function '" + name + "' (gaussian|constant|conical)");
  }

  double influence(const Influence kind, const double length, const double horizon)
  {
    switch (kind)
      {
        case Influence::gaussian:
          return std::exp(-(length * length) / (horizon * horizon));
        case Influence::constant:
          return 1.;
        case Influence::conical:
          return std::max(0., 1. - length / horizon);
      }
    return 0.;
  }

  double partial_volume(const double length, const double horizon, const double spacing)
  {
    if (length <= horizon - 0.5 * spacing)
      return 1.;
    if (length >= horizon + 0.5 * spacing)
      return 0.;
    return 0.5 + (horizon - length) / spacing;
  }

  namespace
  {
    /// omega beta below this makes no bond.
    constexpr double min_weight = 1e-12;

    /// A uniform grid of cells of side >= cutoff over the particles.
    struct CellGrid
    {
      double                     x0, y0, size;
      long                       nx, ny;
      std::vector<std::uint32_t> cell_start; // nx*ny + 1
      std::vector<std::uint32_t> particles;  // sorted by cell

      CellGrid(const std::vector<double> &positions, const double cutoff)
      {
        const std::size_t n = positions.size() / 2;
        double xmin = 1e300, ymin = 1e300, xmax = -1e300, ymax = -1e300;
        for (std::size_t i = 0; i < n; ++i)
          {
            xmin = std::min(xmin, positions[2 * i]);
            xmax = std::max(xmax, positions[2 * i]);
            ymin = std::min(ymin, positions[2 * i + 1]);
            ymax = std::max(ymax, positions[2 * i + 1]);
          }
        size = cutoff;
        x0   = xmin;
        y0   = ymin;
        nx   = std::max<long>(1, static_cast<long>((xmax - xmin) / size) + 1);
        ny   = std::max<long>(1, static_cast<long>((ymax - ymin) / size) + 1);
        std::vector<std::uint32_t> cell_of(n);
        cell_start.assign(nx * ny + 1, 0);
        for (std::size_t i = 0; i < n; ++i)
          {
            cell_of[i] = cell(positions[2 * i], positions[2 * i + 1]);
            ++cell_start[cell_of[i] + 1];
          }
        std::partial_sum(cell_start.begin(), cell_start.end(), cell_start.begin());
        particles.resize(n);
        std::vector<std::uint32_t> fill(cell_start.begin(), cell_start.end() - 1);
        for (std::size_t i = 0; i < n; ++i)
          particles[fill[cell_of[i]]++] = static_cast<std::uint32_t>(i);
      }

      long ix(const double x) const
      {
        return std::clamp<long>(static_cast<long>((x - x0) / size), 0, nx - 1);
      }
      long iy(const double y) const
      {
        return std::clamp<long>(static_cast<long>((y - y0) / size), 0, ny - 1);
      }
      std::uint32_t cell(const double x, const double y) const
      {
        return static_cast<std::uint32_t>(iy(y) * nx + ix(x));
      }
    };

    /// Whether a crack separates @p p from @p q (geometry::crack_separates:
    /// a particle on a crack line belongs to the crack's left side).
    bool crosses_a_crack(const Point2 &p, const Point2 &q, const std::vector<Segment2> &cracks)
    {
      const double bx0 = std::min(p.x, q.x), bx1 = std::max(p.x, q.x);
      const double by0 = std::min(p.y, q.y), by1 = std::max(p.y, q.y);
      for (const auto &s : cracks)
        {
          if (std::max(s.a.x, s.b.x) < bx0 || std::min(s.a.x, s.b.x) > bx1 ||
              std::max(s.a.y, s.b.y) < by0 || std::min(s.a.y, s.b.y) > by1)
            continue;
          if (geometry::crack_separates(p, q, s.a, s.b))
            return true;
        }
      return false;
    }
  } // namespace

  BondList build_bonds(const std::vector<double>   &positions,
                       const std::vector<double>   &volumes,
                       const std::vector<Segment2> &cracks,
                       const BondOptions           &options)
  {
    const std::size_t n = positions.size() / 2;
    require(positions.size() == 2 * n && volumes.size() == n,
            "build_bonds: positions and volumes do not match");
    require(options.horizon > options.spacing && options.spacing > 0.,
            "the horizon must be larger than the particle spacing");
    require(n < std::numeric_limits<std::uint32_t>::max(), "too many particles");
    const std::size_t n_rows = std::min(n, options.n_rows);
    // (a distributed caller checks the whole plate's span)
    if (n_rows == n)
    {
      // A horizon as large as the plate leaves no interior particle (and bonds
      // every particle to every other one).
      double lo[2] = {0., 0.}, hi[2] = {0., 0.};
      for (std::size_t i = 0; i < 2 * n; ++i)
        {
          const double v = positions[i];
          lo[i % 2]      = i < 2 ? v : std::min(lo[i % 2], v);
          hi[i % 2]      = i < 2 ? v : std::max(hi[i % 2], v);
        }
      const double span = std::max(hi[0] - lo[0], hi[1] - lo[1]);
      if (!(options.horizon < span))
        {
          std::ostringstream message;
          message << "Peridynamics/Horizon factor: the horizon " << options.horizon
                  << " m is not smaller than the plate (its particles span " << span << " m)";
          throw Error(message.str());
        }
    }
    const double cutoff =
      options.partial_volumes ? options.horizon + 0.5 * options.spacing : options.horizon;
    const double   cutoff2 = cutoff * cutoff;
    const CellGrid grid(positions, cutoff);

    // The rows in chunks of particles, each chunk's bonds (neighbour and
    // weight) found, sorted by neighbour and weighed in one pass on one
    // thread, in a buffer that the thread reuses (so it rarely grows), then
    // kept at its exact size; then the chunks are copied to their place.
    // Every row is built alone, so nothing depends on the number of threads.
    struct Entry
    {
      std::uint32_t j;
      float         weight_over_length2;
    };
    // (Chunks of 16384 rows hold megabytes: in huge pages, as the bond
    // arrays, since a page fault costs here as much as writing the page.)
    constexpr std::size_t         chunk_rows = 16384;
    const std::size_t             n_chunks   = (n_rows + chunk_rows - 1) / chunk_rows;
    std::vector<BondArray<Entry>> chunks(n_chunks);
    std::vector<std::uint32_t>      n_cut(n, 0);
    BondList                        bonds;
    bonds.offsets.assign(n + 1, 0);
    tbb::parallel_for(
      tbb::blocked_range<std::size_t>(0, n_chunks), [&](const tbb::blocked_range<std::size_t> &range) {
        BondArray<Entry> out;
        for (std::size_t chunk = range.begin(); chunk != range.end(); ++chunk)
          {
            out.clear();
            for (std::size_t i = chunk * chunk_rows; i < std::min(n_rows, (chunk + 1) * chunk_rows);
                 ++i)
              {
                const Point2      xi{positions[2 * i], positions[2 * i + 1]};
                const long        cx = grid.ix(xi.x), cy = grid.iy(xi.y);
                const std::size_t row_start = out.size();
                for (long jy = std::max(0L, cy - 1); jy <= std::min(grid.ny - 1, cy + 1); ++jy)
                  for (long jx = std::max(0L, cx - 1); jx <= std::min(grid.nx - 1, cx + 1); ++jx)
                    {
                      const auto c = jy * grid.nx + jx;
                      for (auto k = grid.cell_start[c]; k < grid.cell_start[c + 1]; ++k)
                        {
                          const auto   j  = grid.particles[k];
                          const double dx = positions[2 * j] - xi.x;
                          const double dy = positions[2 * j + 1] - xi.y;
                          const double r2 = dx * dx + dy * dy;
                          if (j == i || r2 >= cutoff2)
                            continue;
                          const double r = std::sqrt(r2);
                          const double w =
                            influence(options.influence, r, options.horizon) *
                            (options.partial_volumes ?
                               partial_volume(r, options.horizon, options.spacing) :
                               1.);
                          // Negligible weights (e.g. the conical omega at
                          // |xi| = delta up to round-off) make no bond.
                          if (w <= min_weight)
                            continue;
                          if (!cracks.empty() &&
                              crosses_a_crack(xi, {positions[2 * j], positions[2 * j + 1]},
                                              cracks))
                            {
                              ++n_cut[i];
                              continue;
                            }
                          const double weight = w * volumes[j];
                          out.push_back({j, static_cast<float>(weight / (r * r))});
                        }
                    }
                std::sort(out.begin() + row_start, out.end(),
                          [](const Entry &a, const Entry &b) { return a.j < b.j; });
                bonds.offsets[i + 1] = out.size() - row_start;
              }
            chunks[chunk].assign(out.begin(), out.end());
          }
      });
    std::partial_sum(bonds.offsets.begin(), bonds.offsets.end(), bonds.offsets.begin());
    const std::size_t n_bonds = bonds.offsets[n];
    // (not zeroed: the chunks below write every entry, and first touch the pages in parallel)
    bonds.neighbours.resize(n_bonds);
    bonds.weight_over_length2.resize(n_bonds);
    bonds.n_cut = std::move(n_cut);
    tbb::parallel_for(
      tbb::blocked_range<std::size_t>(0, n_chunks), [&](const tbb::blocked_range<std::size_t> &range) {
        for (std::size_t chunk = range.begin(); chunk != range.end(); ++chunk)
          {
            auto b = bonds.offsets[chunk * chunk_rows];
            for (const Entry &e : chunks[chunk])
              {
                bonds.neighbours[b]          = e.j;
                bonds.weight_over_length2[b] = e.weight_over_length2;
                ++b;
              }
            BondArray<Entry>().swap(chunks[chunk]);
          }
      });
    const std::size_t n_blocks = (n + BondList::block_size - 1) / BondList::block_size;
    bonds.weight_shift.assign(n_blocks, 0);
    bonds.padded_index.assign(n_blocks, BondList::not_padded);
    classify_families(bonds, positions, options);
    pad_blocks(bonds, n);
    return bonds;
  }

  void pad_blocks(BondList &bonds, const std::size_t n_local)
  {
    const std::size_t  n = bonds.n_particles(), n_bonds = bonds.n_bonds();
    const unsigned int B = BondList::block_size;
    const std::size_t  n_blocks = (n + B - 1) / B;
    require(bonds.padded_slots.empty() && bonds.weight_over_length2.size() == n_bonds,
            "pad_blocks: the weights must be in the row layout");
    require(n_local >= n, "pad_blocks: fewer local particles than rows");
    // The slots of each full block: the union of its rows' offsets j - i.
    // A block is padded when it is not a contiguous lattice block
    // (classify_families() must have run), its 8 neighbours in every slot are local
    // particles and its slots do not hold too many zero lanes, which cost
    // arithmetic: 68 n_slots <= 11 n_bonds - 8. (That is the rule of the
    // earlier layout with two weights per lane, 4 bytes per bond and 68 per
    // slot and 8 per block within 15 bytes per bond, kept so that the same
    // blocks are padded: at most about 1.29 lanes per bond.)
    std::vector<std::vector<std::int32_t>> slots(n_blocks);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n_blocks, 256),
                      [&](const tbb::blocked_range<std::size_t> &range) {
                        std::vector<std::int64_t> all;
                        for (std::size_t block = range.begin(); block != range.end(); ++block)
                          {
                            const std::size_t i0 = block * B;
                            if (i0 + B > n)
                              continue;
                            // contiguous blocks keep their lattice loops
                            if (block < bonds.contiguous_block.size() &&
                                bonds.contiguous_block[block])
                              continue;
                            all.clear();
                            for (std::size_t i = i0; i < i0 + B; ++i)
                              for (auto b = bonds.offsets[i]; b < bonds.offsets[i + 1]; ++b)
                                all.push_back(std::int64_t(bonds.neighbours[b]) - std::int64_t(i));
                            if (all.empty())
                              continue;
                            std::sort(all.begin(), all.end());
                            all.erase(std::unique(all.begin(), all.end()), all.end());
                            const std::size_t n_block_bonds =
                              bonds.offsets[i0 + B] - bonds.offsets[i0];
                            if (std::int64_t(i0) + all.front() < 0 ||
                                std::int64_t(i0 + B - 1) + all.back() >= std::int64_t(n_local) ||
                                68 * all.size() + 8 > 11 * n_block_bonds)
                              continue;
                            slots[block].assign(all.begin(), all.end());
                          }
                      });

    // Indices, slot starts and the shifts of the row-layout weights.
    bonds.padded_index.assign(n_blocks, BondList::not_padded);
    bonds.weight_shift.assign(n_blocks, 0);
    bonds.padded_slots.assign(1, 0);
    std::uint64_t shift = 0;
    for (std::size_t block = 0; block < n_blocks; ++block)
      {
        bonds.weight_shift[block] = shift;
        if (slots[block].empty())
          continue;
        bonds.padded_index[block] = static_cast<std::uint32_t>(bonds.padded_slots.size() - 1);
        bonds.padded_slots.push_back(bonds.padded_slots.back() + slots[block].size());
        shift += bonds.offsets[(block + 1) * B] - bonds.offsets[block * B];
      }
    const std::size_t n_slots = bonds.padded_slots.back();
    bonds.slot_offset.resize(n_slots);
    bonds.slot_weight_over_length2.assign(B * n_slots, 0.f);
    if (shift == 0)
      return; // no padded block: the row layout stays as it is
    // (every entry is written below: no zeroing)
    BondArray<float> weight_over_length2(n_bonds - shift);
    tbb::parallel_for(
      tbb::blocked_range<std::size_t>(0, n_blocks, 256),
      [&](const tbb::blocked_range<std::size_t> &range) {
        for (std::size_t block = range.begin(); block != range.end(); ++block)
          {
            const std::size_t i0 = block * B, i1 = std::min(n, i0 + B);
            const auto        p  = bonds.padded_index[block];
            if (p == BondList::not_padded)
              {
                const auto s = bonds.weight_shift[block];
                for (auto b = bonds.offsets[i0]; b < bonds.offsets[i1]; ++b)
                  weight_over_length2[b - s] = bonds.weight_over_length2[b];
                continue;
              }
            const auto s0 = bonds.padded_slots[p];
            std::copy(slots[block].begin(), slots[block].end(), bonds.slot_offset.begin() + s0);
            for (unsigned int l = 0; l < B; ++l)
              {
                const std::size_t i = i0 + l;
                // a stencil particle's weights are the stencil's (its other
                // loops take them from there)
                const bool stencil = i < bonds.on_stencil.size() && bonds.on_stencil[i];
                auto       s       = s0;
                for (auto b = bonds.offsets[i]; b < bonds.offsets[i + 1]; ++b)
                  {
                    const std::int64_t o = std::int64_t(bonds.neighbours[b]) - std::int64_t(i);
                    while (bonds.slot_offset[s] != o)
                      ++s;
                    const auto k = b - bonds.offsets[i];
                    bonds.slot_weight_over_length2[B * s + l] =
                      stencil ? static_cast<float>(bonds.stencil.weight_over_length2[k]) :
                                bonds.weight_over_length2[b];
                    ++s;
                  }
              }
            std::vector<std::int32_t>().swap(slots[block]);
          }
      });
    bonds.weight_over_length2 = std::move(weight_over_length2);
  }

  void unpad_blocks(BondList &bonds)
  {
    const std::size_t n = bonds.n_particles(), n_bonds = bonds.n_bonds();
    BondArray<float>  weight_over_length2(n_bonds); // every entry written
    for (std::size_t i = 0; i < n; ++i)
      std::as_const(bonds).for_each_weight(
        i, [&](const std::uint64_t b, std::uint32_t, const float c2) { weight_over_length2[b] = c2; });
    bonds.weight_over_length2 = std::move(weight_over_length2);
    const std::size_t n_blocks = (n + BondList::block_size - 1) / BondList::block_size;
    bonds.weight_shift.assign(n_blocks, 0);
    bonds.padded_index.assign(n_blocks, BondList::not_padded);
    bonds.padded_slots.clear();
    bonds.slot_offset.clear();
    bonds.slot_weight_over_length2.clear();
  }

  float BondList::weight_over_length2_of(const std::size_t i, const std::uint64_t b) const
  {
    require(i < n_particles() && b >= offsets[i] && b < offsets[i + 1],
            "BondList::weight_over_length2_of: bond " + std::to_string(b) +
              " is not one of particle " + std::to_string(i));
    float w = 0.f;
    for_each_weight(i, [&](const std::uint64_t bond, std::uint32_t, const float c2) {
      if (bond == b)
        w = c2;
    });
    return w;
  }

  std::size_t BondList::bytes() const
  {
    return offsets.size() * 8 + neighbours.size() * 4 + weight_over_length2.size() * 4 +
           weight_shift.size() * 8 + padded_index.size() * 4 + padded_slots.size() * 8 +
           slot_offset.size() * 4 + slot_weight_over_length2.size() * 4 +
           n_cut.size() * 4 + on_stencil.size() + contiguous_block.size() + interior_block.size();
  }

  double BondList::bytes_per_bond() const
  {
    return n_bonds() > 0 ? double(bytes()) / double(n_bonds()) : 0.;
  }

  void classify_families(BondList &bonds, const std::vector<double> &positions,
                         const BondOptions &options)
  {
    // The stencil: lattice offsets (kx, ky) within the cutoff, in row-major
    // order (by ky, then kx), which is the order of a sorted row when the
    // particles are numbered row by row.
    const double d      = options.spacing;
    const double cutoff = options.partial_volumes ? options.horizon + 0.5 * d : options.horizon;
    auto        &st     = bonds.stencil;
    st              = BondList::Stencil();
    const long reach = static_cast<long>(std::ceil(cutoff / d));
    for (long ky = -reach; ky <= reach; ++ky)
      for (long kx = -reach; kx <= reach; ++kx)
        {
          const double dx = kx * d, dy = ky * d, r2 = dx * dx + dy * dy, r = std::sqrt(r2);
          if ((kx == 0 && ky == 0) || r >= cutoff)
            continue;
          const double c = influence(options.influence, r, options.horizon) *
                           (options.partial_volumes ? partial_volume(r, options.horizon, d) : 1.) *
                           d * d;
          if (c <= min_weight * d * d)
            continue;
          st.xi.push_back(dx);
          st.xi.push_back(dy);
          st.weight_over_length2.push_back(static_cast<float>(c / r2));
          st.weight.push_back(bond_weight(static_cast<float>(c / r2), dx, dy));
          st.weighted_volume += st.weight.back() * r2;
        }
    for (std::size_t k = 0; k < st.size(); ++k)
      {
        const double ex = st.xi[2 * k], ey = st.xi[2 * k + 1], c2 = st.weight_over_length2[k];
        st.weight_xi.push_back(st.weight[k] * ex);
        st.weight_xi.push_back(st.weight[k] * ey);
        const double t[3] = {c2 * ex * ex, c2 * ex * ey, c2 * ey * ey};
        for (unsigned int e = 0; e < 3; ++e)
          {
            st.tensor.push_back(t[e]);
            st.tensor_sum[e] += t[e];
          }
      }
    const std::size_t n = bonds.n_particles(), K = st.size();
    bonds.on_stencil.assign(n, 0);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096),
                      [&](const tbb::blocked_range<std::size_t> &range) {
                        for (std::size_t i = range.begin(); i != range.end(); ++i)
                          {
                            const auto b0 = bonds.offsets[i];
                            if (bonds.offsets[i + 1] - b0 != K)
                              continue;
                            bool         same = true;
                            const double tol  = 1e-9 * d;
                            std::size_t  k    = 0;
                            std::as_const(bonds).for_each_weight(
                              i, [&](auto, const std::uint32_t j, const float c2) {
                                same = same &&
                                       std::abs(positions[2 * j] - positions[2 * i] - st.xi[2 * k]) <= tol &&
                                       std::abs(positions[2 * j + 1] - positions[2 * i + 1] -
                                                st.xi[2 * k + 1]) <= tol &&
                                       std::abs(c2 - st.weight_over_length2[k]) <=
                                         1e-6 * st.weight_over_length2[k];
                                ++k;
                              });
                            bonds.on_stencil[i] = same ? 1 : 0;
                          }
                      });
    const unsigned int B        = BondList::block_size;
    const std::size_t  n_blocks = n / B;
    bonds.contiguous_block.assign(n_blocks, 0);
    for (std::size_t block = 0; block < n_blocks; ++block)
      {
        const std::size_t i0 = block * B;
        bool              ok = true;
        for (unsigned int l = 0; l < B && ok; ++l)
          ok = bonds.on_stencil[i0 + l] == 1;
        for (std::size_t k = 0; k < K && ok; ++k)
          {
            const auto j0 = bonds.neighbours[bonds.offsets[i0] + k];
            for (unsigned int l = 1; l < B && ok; ++l)
              ok = bonds.neighbours[bonds.offsets[i0 + l] + k] == j0 + l;
          }
        bonds.contiguous_block[block] = ok ? 1 : 0;
      }
    mark_interior_blocks(bonds);
  }

  void mark_interior_blocks(BondList &bonds)
  {
    const unsigned int B        = BondList::block_size;
    const std::size_t  n_blocks = bonds.contiguous_block.size(), K = bonds.stencil.size();
    const std::size_t  n_stencil = bonds.on_stencil.size();
    bonds.interior_block.assign(n_blocks, 0);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n_blocks, 512),
                      [&](const tbb::blocked_range<std::size_t> &range) {
                        for (std::size_t block = range.begin(); block != range.end(); ++block)
                          {
                            if (!bonds.contiguous_block[block])
                              continue;
                            // the block's neighbours in bond k are j0 .. j0 + 7
                            const auto b0 = bonds.offsets[block * B];
                            bool       ok = true;
                            for (std::size_t k = 0; k < K && ok; ++k)
                              {
                                const std::size_t j0 = bonds.neighbours[b0 + k];
                                for (unsigned int l = 0; l < B && ok; ++l)
                                  ok = j0 + l < n_stencil && bonds.on_stencil[j0 + l] == 1;
                              }
                            bonds.interior_block[block] = ok ? 1 : 0;
                          }
                      });
  }

  void take_off_stencil(BondList &bonds, const std::vector<std::size_t> &blocks)
  {
    const unsigned int B = BondList::block_size;
    for (const auto block : blocks)
      {
        for (std::size_t i = block * B; i < (block + 1) * B && i < bonds.on_stencil.size(); ++i)
          bonds.on_stencil[i] = 0;
        if (block < bonds.contiguous_block.size())
          bonds.contiguous_block[block] = 0;
      }
    mark_interior_blocks(bonds);
  }

  std::vector<double> damage(const BondList &bonds, const std::vector<std::uint32_t> &cut_in_place)
  {
    const std::size_t   n = bonds.n_particles();
    std::vector<double> d(n, 0.);
    for (std::size_t i = 0; i < n; ++i)
      {
        // the bonds cut in place are still in the row (with zero weights)
        const double row   = static_cast<double>(bonds.offsets[i + 1] - bonds.offsets[i]);
        const double later = i < cut_in_place.size() ? cut_in_place[i] : 0.;
        const double total = row + bonds.n_cut[i];
        d[i]               = total > 0. ? (bonds.n_cut[i] + later) / total : 0.;
      }
    return d;
  }
} // namespace peridsif::bonds
