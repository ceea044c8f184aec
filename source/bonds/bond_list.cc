#include <peridsif/base/exceptions.h>
#include <peridsif/bonds/bond_list.h>
#include <peridsif/geometry/domain.h>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <numeric>

namespace peridsif::bonds
{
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
    const double cutoff =
      options.partial_volumes ? options.horizon + 0.5 * options.spacing : options.horizon;
    const double   cutoff2 = cutoff * cutoff;
    const CellGrid grid(positions, cutoff);

    // Per-particle candidate rows, built in parallel, then concatenated.
    std::vector<std::vector<std::uint32_t>> rows(n);
    std::vector<std::uint32_t>              n_cut(n, 0);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 1024),
                      [&](const tbb::blocked_range<std::size_t> &range) {
                        for (std::size_t i = range.begin(); i != range.end(); ++i)
                          {
                            const Point2 xi{positions[2 * i], positions[2 * i + 1]};
                            const long   cx = grid.ix(xi.x), cy = grid.iy(xi.y);
                            auto        &row = rows[i];
                            for (long jy = std::max(0L, cy - 1);
                                 jy <= std::min(grid.ny - 1, cy + 1); ++jy)
                              for (long jx = std::max(0L, cx - 1);
                                   jx <= std::min(grid.nx - 1, cx + 1); ++jx)
                                {
                                  const auto c = jy * grid.nx + jx;
                                  for (auto k = grid.cell_start[c]; k < grid.cell_start[c + 1];
                                       ++k)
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
                                          crosses_a_crack(xi,
                                                          {positions[2 * j],
                                                           positions[2 * j + 1]},
                                                          cracks))
                                        {
                                          ++n_cut[i];
                                          continue;
                                        }
                                      row.push_back(j);
                                    }
                                }
                            std::sort(row.begin(), row.end());
                          }
                      });

    BondList bonds;
    bonds.offsets.assign(n + 1, 0);
    for (std::size_t i = 0; i < n; ++i)
      bonds.offsets[i + 1] = bonds.offsets[i] + rows[i].size();
    const std::size_t n_bonds = bonds.offsets[n];
    bonds.neighbours.resize(n_bonds);
    bonds.weight.resize(n_bonds);
    bonds.weight_over_length2.resize(n_bonds);
    bonds.n_cut = std::move(n_cut);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 1024),
                      [&](const tbb::blocked_range<std::size_t> &range) {
                        for (std::size_t i = range.begin(); i != range.end(); ++i)
                          {
                            auto b = bonds.offsets[i];
                            for (const auto j : rows[i])
                              {
                                const double dx = positions[2 * j] - positions[2 * i];
                                const double dy = positions[2 * j + 1] - positions[2 * i + 1];
                                const double r = std::sqrt(dx * dx + dy * dy);
                                const double c =
                                  influence(options.influence, r, options.horizon) *
                                  (options.partial_volumes ?
                                     partial_volume(r, options.horizon, options.spacing) :
                                     1.) *
                                  volumes[j];
                                bonds.neighbours[b]          = j;
                                bonds.weight[b]              = static_cast<float>(c);
                                bonds.weight_over_length2[b] = static_cast<float>(c / (r * r));
                                ++b;
                              }
                            std::vector<std::uint32_t>().swap(rows[i]);
                          }
                      });
    classify_families(bonds, positions, options);
    return bonds;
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
          st.weight.push_back(static_cast<float>(c));
          st.weight_over_length2.push_back(static_cast<float>(c / r2));
          st.weighted_volume += st.weight.back() * r2;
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
                            for (std::size_t k = 0; k < K && same; ++k)
                              {
                                const auto j = bonds.neighbours[b0 + k];
                                same = std::abs(positions[2 * j] - positions[2 * i] - st.xi[2 * k]) <= tol &&
                                       std::abs(positions[2 * j + 1] - positions[2 * i + 1] -
                                                st.xi[2 * k + 1]) <= tol &&
                                       std::abs(bonds.weight[b0 + k] - st.weight[k]) <=
                                         1e-6 * st.weight[k] &&
                                       std::abs(bonds.weight_over_length2[b0 + k] -
                                                st.weight_over_length2[k]) <=
                                         1e-6 * st.weight_over_length2[k];
                              }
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
  }

  std::vector<double> damage(const BondList &bonds)
  {
    const std::size_t   n = bonds.n_particles();
    std::vector<double> d(n, 0.);
    for (std::size_t i = 0; i < n; ++i)
      {
        const double kept  = static_cast<double>(bonds.offsets[i + 1] - bonds.offsets[i]);
        const double total = kept + bonds.n_cut[i];
        d[i]               = total > 0. ? bonds.n_cut[i] / total : 0.;
      }
    return d;
  }
} // namespace peridsif::bonds
