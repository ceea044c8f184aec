#include <peridsif/ospd/kernels.h>

#include <tbb/blocked_range.h>
#include <cstdint>
#include <cstring>
#if defined(__AVX512F__)
#include <immintrin.h>
#endif
#include <algorithm>
#include <numeric>
#include <type_traits>
#include <tbb/parallel_for.h>

namespace peridsif::ospd
{
  namespace
  {
    constexpr unsigned int B = bonds::BondList::block_size;

    /// Run body(block) over the aligned blocks of 8 particles, in parallel.
    template <typename Body>
    void for_each_block(const std::size_t n, const Body &body)
    {
      const std::size_t n_blocks = (n + B - 1) / B;
      tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n_blocks, 64),
                        [&](const tbb::blocked_range<std::size_t> &range) {
                          for (std::size_t b = range.begin(); b != range.end(); ++b)
                            body(b);
                        });
    }

    /// The same over the listed @p blocks only (all when null).
    template <typename Body>
    void for_each_block(const std::size_t n, const std::vector<std::uint32_t> *blocks,
                        const Body &body)
    {
      if (!blocks)
        return for_each_block(n, body);
      tbb::parallel_for(tbb::blocked_range<std::size_t>(0, blocks->size(), 64),
                        [&](const tbb::blocked_range<std::size_t> &range) {
                          for (std::size_t k = range.begin(); k != range.end(); ++k)
                            body((*blocks)[k]);
                        });
    }

    bool contiguous(const bonds::BondList &bonds, const std::size_t block)
    {
      return block < bonds.contiguous_block.size() && bonds.contiguous_block[block];
    }

    bool interior(const bonds::BondList &bonds, const std::size_t block)
    {
      return block < bonds.interior_block.size() && bonds.interior_block[block];
    }

    /// The bond geometry of particle i: from the stencil table or from the
    /// positions and per-bond weights. Calls f(j, xi_x, xi_y, c, c / |xi|^2)
    /// per bond (c = bonds::bond_weight()).
    template <typename F>
    inline void for_each_bond(const bonds::BondList &bonds, const double *__restrict x,
                              const std::size_t i, const F &f)
    {
      if (bonds.on_stencil[i])
        {
          const auto  begin = bonds.offsets[i], end = bonds.offsets[i + 1];
          const auto &st    = bonds.stencil;
          for (auto b = begin; b < end; ++b)
            {
              const auto k = b - begin;
              f(bonds.neighbours[b], st.xi[2 * k], st.xi[2 * k + 1], st.weight[k],
                st.weight_over_length2[k]);
            }
        }
      else
        {
          const double xi = x[2 * i], yi = x[2 * i + 1];
          bonds.for_each_weight(i, [&](auto, const std::uint32_t j, const float c2) {
            const double ex = x[2 * j] - xi, ey = x[2 * j + 1] - yi;
            f(j, ex, ey, bonds::bond_weight(c2, ex, ey), c2);
          });
        }
    }

    /// m_i = sum_j c |xi|^2 over the bonds of particle @p i (compute_weighted_volume()
    /// and ForceEvaluator::update_weighted_volume(): one sum, in one order).
    inline double weighted_volume_of(const bonds::BondList &bonds, const double *__restrict x,
                                     const std::size_t i)
    {
      double m = 0.;
      for_each_bond(bonds, x, i, [&](auto, double ex, double ey, double c, double) {
        m += c * (ex * ex + ey * ey);
      });
      return m;
    }

    /// 8 lanes of doubles (a GNU vector: one AVX-512 register, or two or
    /// four narrower ones), and its loads from doubles and from floats.
    typedef double Lanes __attribute__((vector_size(B * sizeof(double))));
    typedef float  FloatLanes __attribute__((vector_size(B * sizeof(float))));
    /// The result of comparing two Lanes: all bits set where true.
    typedef long long Mask __attribute__((vector_size(B * sizeof(long long))));
    inline Lanes   load(const double *p)
    {
      Lanes v;
      std::memcpy(&v, p, sizeof v);
      return v;
    }
    inline Lanes load(const float *p)
    {
#if defined(__AVX512F__)
      // one conversion instruction (the generic form splits it in halves)
      return reinterpret_cast<Lanes>(_mm512_cvtps_pd(_mm256_loadu_ps(p)));
#else
      FloatLanes v;
      std::memcpy(&v, p, sizeof v);
      return __builtin_convertvector(v, Lanes);
#endif
    }

    /**
     * sum_{k in [k0, k1)} term(k) over 8 lanes, in four partial sums
     * (k mod 4, then (s0 + s1) + (s2 + s3)): one running sum would wait
     * for each add's latency, four keep the adders busy. The order is
     * fixed, so the result is too.
     */
    template <unsigned int N, typename Term>
    inline void sum_in_four(const std::size_t k0, const std::size_t k1, Lanes (&sum)[N],
                            const Term &term)
    {
      Lanes       s[4][N] = {};
      std::size_t k       = k0;
      for (; k + 4 <= k1; k += 4)
        for (unsigned int r = 0; r < 4; ++r)
          term(k + r, s[r]);
      for (unsigned int r = 0; k < k1; ++k, ++r)
        term(k, s[r]);
      for (unsigned int c = 0; c < N; ++c)
        sum[c] = (s[0][c] + s[1][c]) + (s[2][c] + s[3][c]);
    }

    /// Ask for the weights 2 KiB ahead of @p p in a padded weight stream:
    /// the padded loops are bound by these streams, and the hardware
    /// prefetcher alone leaves them short (measured on case 1 irregular:
    /// 1.1 to 1.4 times the single-thread rate). Integer arithmetic: the
    /// address may lie past the array's end, which a prefetch ignores.
    inline void prefetch_ahead(const float *p)
    {
      __builtin_prefetch(reinterpret_cast<const void *>(reinterpret_cast<std::uintptr_t>(p) + 2048));
    }

    /// The padded block of @p block, or not_padded.
    std::uint32_t padded(const bonds::BondList &bonds, const std::size_t block)
    {
      return block < bonds.padded_index.size() ? bonds.padded_index[block] :
                                                 bonds::BondList::not_padded;
    }

  } // namespace

  void compute_weighted_volume(const bonds::BondList     &bonds,
                               const std::vector<double> &positions,
                               std::vector<double>       &weighted_volume)
  {
    const double *x = positions.data();
    const std::size_t n = bonds.n_particles();
    weighted_volume.resize(n);
    for_each_block(n, [&](const std::size_t block) {
      for (std::size_t i = block * B; i < std::min(n, (block + 1) * B); ++i)
        weighted_volume[i] = weighted_volume_of(bonds, x, i);
    });
  }

  void compute_dilatation(const bonds::BondList     &bonds,
                          const std::vector<double> &px,
                          const std::vector<double> &py,
                          const std::vector<double> &ux,
                          const std::vector<double> &uy,
                          const std::vector<double> &weighted_volume,
                          std::vector<double>       &dilatation,
                          const std::vector<std::uint32_t> *blocks)
  {
    const std::size_t n = bonds.n_particles();
    dilatation.resize(n);
    const double *__restrict x         = px.data();
    const double *__restrict y         = py.data();
    const double *__restrict u         = ux.data();
    const double *__restrict v         = uy.data();
    const std::uint32_t *__restrict nb = bonds.neighbours.data();
    const auto  &st                    = bonds.stencil;
    const std::size_t K                = st.size();
    const double *__restrict sxi       = st.xi.data();
    const double *__restrict sc        = st.weight.data();

    const double *__restrict scx       = st.weight_xi.data();

    for_each_block(n, blocks, [&](const std::size_t block) {
      const std::size_t i0 = block * B;
      if (interior(bonds, block))
        {
          // The linear form: the stencil is symmetric (bond -k has the
          // weight of bond k and the opposite xi), so sum_k c_k xi_k = 0 and
          // theta_i = (2/m) sum_k c_k xi_k . u_{j_k}: two multiply-adds per bond.
          const auto b0 = bonds.offsets[i0];
          Lanes      s[1];
          sum_in_four(0, K, s, [&](const std::size_t k, Lanes(&acc)[1]) {
            const std::size_t j0 = nb[b0 + k];
            acc[0] += scx[2 * k] * load(u + j0) + scx[2 * k + 1] * load(v + j0);
          });
          for (unsigned int l = 0; l < B; ++l)
            dilatation[i0 + l] = 2. * s[0][l] / weighted_volume[i0 + l];
          return;
        }
      if (contiguous(bonds, block))
        {
          // theta_i = (2/m) sum_k c_k xi_k . (u_{j_k + l} - u_{i0 + l}), 8 lanes l
          const Lanes ui = load(u + i0), vi = load(v + i0);
          const auto  b0 = bonds.offsets[i0];
          Lanes       s[1];
          sum_in_four(0, K, s, [&](const std::size_t k, Lanes(&acc)[1]) {
            const std::size_t j0 = nb[b0 + k];
            acc[0] += sc[k] * (sxi[2 * k] * (load(u + j0) - ui) + sxi[2 * k + 1] * (load(v + j0) - vi));
          });
          for (unsigned int l = 0; l < B; ++l)
            dilatation[i0 + l] = 2. * s[0][l] / weighted_volume[i0 + l];
          return;
        }
      if (const auto p = padded(bonds, block); p != bonds::BondList::not_padded)
        {
          // slot k: neighbours i0 + l + offset_k of the 8 lanes l, weights
          // side by side (zero for no bond); the same terms in the same
          // order as the row loop below
          const Lanes   xi = load(x + i0), yi = load(y + i0), ui = load(u + i0), vi = load(v + i0);
          const auto    k1 = bonds.padded_slots[p + 1];
          const float  *w2 = bonds.slot_weight_over_length2.data();
          const std::int32_t *so = bonds.slot_offset.data();
          Lanes s[1];
          sum_in_four(bonds.padded_slots[p], k1, s, [&](const std::size_t k, Lanes(&acc)[1]) {
            const std::size_t j0 = i0 + so[k];
            prefetch_ahead(w2 + B * k);
            const Lanes ex = load(x + j0) - xi, ey = load(y + j0) - yi;
            const Lanes c  = load(w2 + B * k) * (ex * ex + ey * ey); // bonds::bond_weight()
            acc[0] += c * (ex * (load(u + j0) - ui) + ey * (load(v + j0) - vi));
          });
          for (unsigned int l = 0; l < B; ++l)
            {
              const double m     = weighted_volume[i0 + l];
              dilatation[i0 + l] = m > 0. ? 2. * s[0][l] / m : 0.;
            }
          return;
        }
      const float *__restrict w2 = bonds.weight_over_length2.data() - bonds.weight_shift[block];
      for (std::size_t i = i0; i < std::min(n, i0 + B); ++i)
        {
          const double ui = u[i], vi = v[i];
          double       s  = 0.;
          const auto   begin = bonds.offsets[i], end = bonds.offsets[i + 1];
          if (bonds.on_stencil[i])
            for (auto b = begin; b < end; ++b)
              {
                const auto        k = b - begin;
                const std::size_t j = nb[b];
                s += sc[k] * (sxi[2 * k] * (u[j] - ui) + sxi[2 * k + 1] * (v[j] - vi));
              }
          else
            {
              // general family: neighbours gathered one by one
              const double xi = x[i], yi = y[i];
              // (scalar: measured faster here than an omp simd loop with gathers)
              for (auto b = begin; b < end; ++b)
                {
                  const std::size_t j  = nb[b];
                  const double      ex = x[j] - xi, ey = y[j] - yi;
                  s += bonds::bond_weight(w2[b], ex, ey) * (ex * (u[j] - ui) + ey * (v[j] - vi));
                }
            }
          const double m = weighted_volume[i];
          dilatation[i]  = m > 0. ? 2. * s / m : 0.;
        }
    });
  }

  void compute_force_factors(const Material            &material,
                             const std::vector<double> &weighted_volume,
                             const std::vector<double> &dilatation,
                             std::vector<double>       &a,
                             std::vector<double>       &b)
  {
    const std::size_t n = weighted_volume.size();
    a.resize(n);
    b.resize(n);
    const double G  = material.shear_modulus();
    const double lg = material.lambda_star() - G;
    for_each_block(n, [&](const std::size_t block) {
      for (std::size_t i = block * B; i < std::min(n, (block + 1) * B); ++i)
        {
          const double m = weighted_volume[i];
          a[i]           = m > 0. ? 2. * lg * dilatation[i] / m : 0.;
          b[i]           = m > 0. ? 8. * G / m : 0.;
        }
    });
  }

  void compute_force(const bonds::BondList     &bonds,
                     const std::vector<double> &px,
                     const std::vector<double> &py,
                     const std::vector<double> &ux,
                     const std::vector<double> &uy,
                     const std::vector<double> &a,
                     const std::vector<double> &b,
                     std::vector<double>       &force,
                     const std::vector<std::uint32_t> *blocks,
                     const StretchScreen              *screen)
  {
    const std::size_t n = bonds.n_particles();
    force.resize(2 * n);
    std::uint8_t *__restrict flagged = screen ? screen->flagged->data() : nullptr;
    const double threshold           = screen ? screen->threshold : 0.;
    const double *__restrict x         = px.data();
    const double *__restrict y         = py.data();
    const double *__restrict u         = ux.data();
    const double *__restrict v         = uy.data();
    const double *__restrict pa        = a.data();
    const double *__restrict pb        = b.data();
    const std::uint32_t *__restrict nb = bonds.neighbours.data();
    double *__restrict f               = force.data();
    const auto  &st                    = bonds.stencil;
    const std::size_t K                = st.size();
    const double *__restrict sxi       = st.xi.data();
    const double *__restrict sc        = st.weight.data();
    const double *__restrict sc2       = st.weight_over_length2.data();

    const double *__restrict scx       = st.weight_xi.data();
    const double *__restrict sh        = st.tensor.data();
    const double hxx = st.tensor_sum[0], hxy = st.tensor_sum[1], hyy = st.tensor_sum[2];

    const auto body = [&](const std::size_t block, auto screened) {
      constexpr bool    screening = decltype(screened)::value;
      const std::size_t i0        = block * B;
      if (interior(bonds, block))
        {
          // The linear form. Every bond has b_j = b_i (the same m at both
          // ends) and the stencil is symmetric (sum_k c_k xi_k = 0), so
          //   f_i = sum_k c_k a_j xi_k + 2 b_i (sum_k H_k u_j - (sum_k H_k) u_i),
          // H_k = c_k/|xi_k|^2 xi_k (x) xi_k: six multiply-adds per bond.
          // Where u varies little over the horizon the two H sums nearly
          // cancel; the force's relative round-off then grows by |u| / |du|
          // (case 1's K moved by 2.4e-12 of its peak).
          const Lanes ui = load(u + i0), vi = load(v + i0), bi = load(pb + i0);
          const auto  b0 = bonds.offsets[i0];
          Lanes       sum[4];
          sum_in_four(0, K, sum, [&](const std::size_t k, Lanes(&acc)[4]) {
            const std::size_t j0 = nb[b0 + k];
            const Lanes       aj = load(pa + j0), uj = load(u + j0), vj = load(v + j0);
            acc[0] += scx[2 * k] * aj;
            acc[1] += scx[2 * k + 1] * aj;
            acc[2] += sh[3 * k] * uj + sh[3 * k + 1] * vj;
            acc[3] += sh[3 * k + 1] * uj + sh[3 * k + 2] * vj;
          });
          const Lanes fx = sum[0] + 2. * bi * (sum[2] - (hxx * ui + hxy * vi));
          const Lanes fy = sum[1] + 2. * bi * (sum[3] - (hxy * ui + hyy * vi));
          for (unsigned int l = 0; l < B; ++l)
            {
              f[2 * (i0 + l)]     = fx[l];
              f[2 * (i0 + l) + 1] = fy[l];
            }
          if constexpr (screening)
            flagged[block] = 0;
          return;
        }
      if (contiguous(bonds, block))
        {
          // (t_ij + t_ji) n V beta = c (a_i + a_j) xi + c/|xi|^2 (b_i + b_j) (xi.eta) xi
          const Lanes ui = load(u + i0), vi = load(v + i0), ai = load(pa + i0), bi = load(pb + i0);
          const auto  b0 = bonds.offsets[i0];
          Lanes       sum[2];
          sum_in_four(0, K, sum, [&](const std::size_t k, Lanes(&acc)[2]) {
            const std::size_t j0 = nb[b0 + k];
            const double      ex = sxi[2 * k], ey = sxi[2 * k + 1];
            const Lanes       xe = ex * (load(u + j0) - ui) + ey * (load(v + j0) - vi);
            const Lanes t = sc[k] * (ai + load(pa + j0)) + sc2[k] * (bi + load(pb + j0)) * xe;
            acc[0] += t * ex;
            acc[1] += t * ey;
          });
          for (unsigned int l = 0; l < B; ++l)
            {
              f[2 * (i0 + l)]     = sum[0][l];
              f[2 * (i0 + l) + 1] = sum[1][l];
            }
          if constexpr (screening)
            flagged[block] = 0;
          return;
        }
      if (const auto p = padded(bonds, block); p != bonds::BondList::not_padded)
        {
          // as the row loop below, slot by slot over 8 lanes (see compute_dilatation)
          const Lanes xi = load(x + i0), yi = load(y + i0), ui = load(u + i0), vi = load(v + i0),
                      ai = load(pa + i0), bi = load(pb + i0);
          const auto          k1 = bonds.padded_slots[p + 1];
          const float        *w2 = bonds.slot_weight_over_length2.data();
          const std::int32_t *so = bonds.slot_offset.data();
          Lanes               sum[2];
          Mask                over = {};
          sum_in_four(bonds.padded_slots[p], k1, sum, [&](const std::size_t k, Lanes(&acc)[2]) {
            const std::size_t j0 = i0 + so[k];
            const Lanes       c2 = load(w2 + B * k);
            prefetch_ahead(w2 + B * k);
            const Lanes ex = load(x + j0) - xi, ey = load(y + j0) - yi;
            const Lanes c  = c2 * (ex * ex + ey * ey); // bonds::bond_weight()
            const Lanes xe = ex * (load(u + j0) - ui) + ey * (load(v + j0) - vi);
            const Lanes t  = c * (ai + load(pa + j0)) + c2 * (bi + load(pb + j0)) * xe;
            acc[0] += t * ex;
            acc[1] += t * ey;
            // xi.eta > threshold |xi|^2, as (xi.eta) c/|xi|^2 > threshold c
            // (0 > 0 for no bond)
            if constexpr (screening)
              over |= xe * c2 > threshold * c;
          });
          for (unsigned int l = 0; l < B; ++l)
            {
              f[2 * (i0 + l)]     = sum[0][l];
              f[2 * (i0 + l) + 1] = sum[1][l];
            }
          if constexpr (screening)
            {
              long long any = 0;
              for (unsigned int l = 0; l < B; ++l)
                any |= over[l];
              flagged[block] = any != 0;
            }
          return;
        }
      const float *__restrict w2 = bonds.weight_over_length2.data() - bonds.weight_shift[block];
      bool over = false;
      for (std::size_t i = i0; i < std::min(n, i0 + B); ++i)
        {
          const double ui = u[i], vi = v[i], ai = pa[i], bi = pb[i];
          double       fx = 0., fy = 0.;
          const auto   begin = bonds.offsets[i], end = bonds.offsets[i + 1];
          if (bonds.on_stencil[i])
            for (auto b = begin; b < end; ++b)
              {
                const auto        k  = b - begin;
                const std::size_t j  = nb[b];
                const double      ex = sxi[2 * k], ey = sxi[2 * k + 1];
                const double      xe = ex * (u[j] - ui) + ey * (v[j] - vi);
                const double      t  = sc[k] * (ai + pa[j]) + sc2[k] * (bi + pb[j]) * xe;
                fx += t * ex;
                fy += t * ey;
              }
          else
            {
              // general family: neighbours gathered one by one
              const double xi = x[i], yi = y[i];
              // (scalar: measured faster here than an omp simd loop with gathers)
              for (auto b = begin; b < end; ++b)
                {
                  const std::size_t j  = nb[b];
                  const double      ex = x[j] - xi, ey = y[j] - yi;
                  const double      c  = bonds::bond_weight(w2[b], ex, ey);
                  const double      xe = ex * (u[j] - ui) + ey * (v[j] - vi);
                  const double      t  = c * (ai + pa[j]) + w2[b] * (bi + pb[j]) * xe;
                  fx += t * ex;
                  fy += t * ey;
                  if constexpr (screening)
                    over |= xe * w2[b] > threshold * c;
                }
            }
          f[2 * i]     = fx;
          f[2 * i + 1] = fy;
        }
      if constexpr (screening)
        flagged[block] = over;
    };
    // the lattice-stencil blocks share their weights and cannot lose a bond
    // (growth::BondFailure takes breakable particles off the stencil), so
    // the screen looks at padded blocks and rows only
    if (screen)
      for_each_block(n, blocks, [&](const std::size_t block) { body(block, std::true_type()); });
    else
      for_each_block(n, blocks, [&](const std::size_t block) { body(block, std::false_type()); });
  }

  BondLoopCost bond_loop_cost(const bonds::BondList &bonds)
  {
    // flops per bond and pass, by loop (see the loops above): the lattice
    // loops take xi from the stencil, the others form it from positions
    constexpr double lattice_dilatation = 7., lattice_force = 15.;
    constexpr double interior_dilatation = 4., interior_force = 12.;
    // xi = x_j - x_i (2) and c = (c/|xi|^2) |xi|^2 (4)
    constexpr double gathered_extra     = 6.;
    // bytes per particle and evaluation: displacement in and split (32),
    // dilatation (u, v, m in, theta out: 32), factors (m, theta in, a, b
    // out: 32), force (u, v, a, b in, f out: 48); positions in both passes
    // where xi is formed (32)
    constexpr double particle_bytes = 144., position_bytes = 32.;
    const std::size_t n = bonds.n_particles(), n_blocks = (n + B - 1) / B;
    BondLoopCost      cost;
    cost.bond_evaluations = 2. * double(bonds.n_bonds());
    for (std::size_t block = 0; block < n_blocks; ++block)
      {
        const std::size_t i0 = block * B, i1 = std::min(n, i0 + B);
        const double      n_bonds = double(bonds.offsets[i1] - bonds.offsets[i0]);
        cost.bytes += particle_bytes * double(i1 - i0);
        if (interior(bonds, block))
          {
            cost.flops += n_bonds * (interior_dilatation + interior_force);
            continue;
          }
        if (contiguous(bonds, block))
          {
            cost.flops += n_bonds * (lattice_dilatation + lattice_force);
            continue;
          }
        cost.bytes += position_bytes * double(i1 - i0);
        if (const auto p = padded(bonds, block); p != bonds::BondList::not_padded)
          {
            const double slots = double(bonds.padded_slots[p + 1] - bonds.padded_slots[p]);
            // per slot: its offset and c/|xi|^2 in both passes
            cost.bytes += slots * (2. * 4. + 2. * 4. * B);
            cost.flops += slots * B *
                          (lattice_dilatation + lattice_force + 2. * gathered_extra);
            continue;
          }
        for (std::size_t i = i0; i < i1; ++i)
          {
            const double row = double(bonds.offsets[i + 1] - bonds.offsets[i]);
            if (bonds.on_stencil[i])
              {
                cost.bytes += row * 2. * 4.; // the neighbour, in both passes
                cost.flops += row * (lattice_dilatation + lattice_force);
              }
            else
              {
                cost.bytes += row * (2. * 4. + 2. * 4.); // neighbours and c/|xi|^2, twice
                cost.flops += row * (lattice_dilatation + lattice_force + 2. * gathered_extra);
              }
          }
      }
    return cost;
  }

  ForceEvaluator::ForceEvaluator(const bonds::BondList     &bonds,
                                 const std::vector<double> &positions,
                                 const Material            &material)
    : m_bonds(bonds)
    , m_positions(positions)
    , m_material(material)
  {
    compute_weighted_volume(bonds, positions, m_weighted_volume);
    const std::size_t n = bonds.n_particles();
    m_px.resize(positions.size() / 2);
    m_py.resize(positions.size() / 2);
    for (std::size_t i = 0; i < m_px.size(); ++i)
      {
        m_px[i] = positions[2 * i];
        m_py[i] = positions[2 * i + 1];
      }
    m_dilatation.assign(n, 0.);
    m_ux.assign(n, 0.);
    m_uy.assign(n, 0.);
    m_a.assign(n, 0.);
    m_b.assign(n, 0.);
  }

  void ForceEvaluator::update_weighted_volume(const std::vector<std::uint32_t> &particles)
  {
    for (const auto i : particles)
      m_weighted_volume[i] = weighted_volume_of(m_bonds, m_positions.data(), i);
  }

  double ForceEvaluator::strain_energy(const std::vector<double>        &displacement,
                                       const std::vector<double>        &volumes,
                                       const std::vector<std::uint32_t> &particles) const
  {
    const double G  = m_material.shear_modulus();
    const double lg = m_material.lambda_star() - G;
    const double *u = displacement.data();
    double       energy = 0.;
    for (const auto i : particles)
      {
        const double m = m_weighted_volume[i];
        if (!(m > 0.))
          continue; // no bond left: no strain energy
        double sum_extension = 0., sum_square = 0.;
        for_each_bond(m_bonds, m_positions.data(), i,
                      [&](const std::uint32_t j, const double ex, const double ey, const double c,
                          const double c2) {
                        const double stretch =
                          ex * (u[2 * j] - u[2 * i]) + ey * (u[2 * j + 1] - u[2 * i + 1]);
                        sum_extension += c * stretch;
                        sum_square += c2 * stretch * stretch;
                      });
        const double theta = 2. * sum_extension / m;
        energy += volumes[i] * (0.5 * lg * theta * theta + 4. * G / m * sum_square);
      }
    return energy;
  }

  void ForceEvaluator::evaluate(const std::vector<double> &displacement,
                                std::vector<double>       &force)
  {
    const std::size_t n = m_bonds.n_particles();
    for_each_block(n, [&](const std::size_t block) {
      for (std::size_t i = block * B; i < std::min(n, (block + 1) * B); ++i)
        {
          m_ux[i] = displacement[2 * i];
          m_uy[i] = displacement[2 * i + 1];
        }
    });
    const StretchScreen *screen = m_screen.threshold > 0. ? &m_screen : nullptr;
    const bool overlap = m_distribution && m_distribution->start_ghost_update;
    if (overlap)
      {
        // The ghosts' values travel while the blocks that do not read them
        // compute; each particle's sums are those of the one-pass loops.
        m_distribution->start_ghost_update({&m_ux, &m_uy});
        compute_dilatation(m_bonds, m_px, m_py, m_ux, m_uy, m_weighted_volume, m_dilatation,
                           &m_interior_blocks);
        m_distribution->finish_ghost_update();
        compute_dilatation(m_bonds, m_px, m_py, m_ux, m_uy, m_weighted_volume, m_dilatation,
                           &m_boundary_blocks);
        compute_force_factors(m_material, m_weighted_volume, m_dilatation, m_a, m_b);
        // a ghost's factors need its whole family, which its owner has
        m_distribution->start_ghost_update({&m_a, &m_b});
        compute_force(m_bonds, m_px, m_py, m_ux, m_uy, m_a, m_b, force, &m_interior_blocks,
                      screen);
        m_distribution->finish_ghost_update();
        compute_force(m_bonds, m_px, m_py, m_ux, m_uy, m_a, m_b, force, &m_boundary_blocks,
                      screen);
        return;
      }
    const bool exchange = m_distribution && m_distribution->update_ghosts;
    if (exchange)
      m_distribution->update_ghosts({&m_ux, &m_uy});
    compute_dilatation(m_bonds, m_px, m_py, m_ux, m_uy, m_weighted_volume, m_dilatation);
    compute_force_factors(m_material, m_weighted_volume, m_dilatation, m_a, m_b);
    // a ghost's factors need its whole family, which its owner has
    if (exchange)
      m_distribution->update_ghosts({&m_a, &m_b});
    compute_force(m_bonds, m_px, m_py, m_ux, m_uy, m_a, m_b, force, nullptr, screen);
  }

  void ForceEvaluator::screen_stretch(const double threshold)
  {
    m_screen.threshold = threshold;
    m_screen.flagged   = &m_flagged;
    m_flagged.assign(threshold > 0. ? (m_bonds.n_particles() + B - 1) / B : 0, 0);
  }

  void ForceEvaluator::set_distribution(const Distribution *distribution)
  {
    m_distribution = distribution;
    m_interior_blocks.clear();
    m_boundary_blocks.clear();
    if (!distribution)
      return;
    // A block reads a ghost when a row's neighbour, or one of the 8
    // consecutive particles a lattice or padded block loads from there, is
    // one; blocks holding ghosts themselves go with them.
    const std::size_t n        = m_bonds.n_particles();
    const std::size_t n_owned  = distribution->owned(n);
    const std::size_t n_blocks = (n + B - 1) / B;
    for (std::size_t block = 0; block < n_blocks; ++block)
      {
        const std::size_t i0 = block * B, i1 = std::min(n, i0 + B);
        bool              reads_ghosts = i1 > n_owned;
        for (auto b = m_bonds.offsets[i0]; b < m_bonds.offsets[i1] && !reads_ghosts; ++b)
          reads_ghosts = std::size_t(m_bonds.neighbours[b]) + B - 1 >= n_owned;
        (reads_ghosts ? m_boundary_blocks : m_interior_blocks)
          .push_back(static_cast<std::uint32_t>(block));
      }
  }

  void ForceEvaluator::update_ghosts(std::vector<double> &displacement)
  {
    if (!m_distribution || !m_distribution->update_ghosts)
      return;
    const std::size_t n = m_bonds.n_particles();
    for (std::size_t i = 0; i < n; ++i)
      {
        m_ux[i] = displacement[2 * i];
        m_uy[i] = displacement[2 * i + 1];
      }
    m_distribution->update_ghosts({&m_ux, &m_uy});
    for (std::size_t i = m_distribution->owned(n); i < n; ++i)
      {
        displacement[2 * i]     = m_ux[i];
        displacement[2 * i + 1] = m_uy[i];
      }
  }

  void ForceEvaluator::collapsed_stress(const std::vector<double> &displacement,
                                        std::vector<double>       &stress) const
  {
    std::vector<unsigned int> all(m_bonds.n_particles());
    std::iota(all.begin(), all.end(), 0u);
    stress.assign(4 * all.size(), 0.);
    collapsed_stress(displacement, all, stress);
  }

  void ForceEvaluator::collapsed_stress(const std::vector<double>       &displacement,
                                        const std::vector<unsigned int> &particles,
                                        std::vector<double>             &stress) const
  {
    stress.resize(4 * m_bonds.n_particles());
    const auto &u  = displacement;
    const auto &pa = m_a;
    const auto &pb = m_b;
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, particles.size(), 256),
                      [&](const tbb::blocked_range<std::size_t> &range) {
      for (std::size_t k = range.begin(); k != range.end(); ++k)
        {
          const std::size_t i  = particles[k];
          const double      ui = u[2 * i], vi = u[2 * i + 1];
          double            s[4] = {0., 0., 0., 0.};
          for_each_bond(m_bonds, m_positions.data(), i,
                        [&](const std::uint32_t j, double ex, double ey, double c, double c2) {
                          const double xe = ex * (u[2 * j] - ui) + ey * (u[2 * j + 1] - vi);
                          // 1/2 (T_ij - T_ji) V beta = 1/2 (t_ij + t_ji) n V beta
                          const double t =
                            0.5 * (c * (pa[i] + pa[j]) + c2 * (pb[i] + pb[j]) * xe);
                          s[0] += t * ex * ex;
                          s[1] += t * ex * ey;
                          s[2] += t * ey * ex;
                          s[3] += t * ey * ey;
                        });
          for (int c = 0; c < 4; ++c)
            stress[4 * i + c] = s[c];
        }
    });
  }
} // namespace peridsif::ospd
