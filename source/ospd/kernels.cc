#include <peridsif/ospd/kernels.h>

#include <tbb/blocked_range.h>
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

    bool contiguous(const bonds::BondList &bonds, const std::size_t block)
    {
      return block < bonds.contiguous_block.size() && bonds.contiguous_block[block];
    }

    /// The bond geometry of particle i: from the stencil table or from the
    /// positions and per-bond weights. Calls f(j, xi_x, xi_y, c, c / |xi|^2)
    /// per bond.
    template <typename F>
    inline void for_each_bond(const bonds::BondList &bonds, const double *__restrict x,
                              const std::size_t i, const F &f)
    {
      const auto begin = bonds.offsets[i], end = bonds.offsets[i + 1];
      if (bonds.on_stencil[i])
        {
          const auto &st = bonds.stencil;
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
          for (auto b = begin; b < end; ++b)
            {
              const auto j = bonds.neighbours[b];
              f(j, x[2 * j] - xi, x[2 * j + 1] - yi, bonds.weight[b], bonds.weight_over_length2[b]);
            }
        }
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
        {
          double m = 0.;
          for_each_bond(bonds, x, i, [&](auto, double ex, double ey, double c, double) {
            m += c * (ex * ex + ey * ey);
          });
          weighted_volume[i] = m;
        }
    });
  }

  void compute_dilatation(const bonds::BondList     &bonds,
                          const std::vector<double> &positions,
                          const std::vector<double> &displacement,
                          const std::vector<double> &weighted_volume,
                          std::vector<double>       &dilatation)
  {
    const std::size_t n = bonds.n_particles();
    dilatation.resize(n);
    const double *__restrict x         = positions.data();
    const double *__restrict u         = displacement.data();
    const std::uint32_t *__restrict nb = bonds.neighbours.data();
    const auto  &st                    = bonds.stencil;
    const std::size_t K                = st.size();
    const double *__restrict sxi       = st.xi.data();
    const double *__restrict sc        = st.weight.data();

    for_each_block(n, [&](const std::size_t block) {
      const std::size_t i0 = block * B;
      if (contiguous(bonds, block))
        {
          // theta_i = (2/m) sum_k c_k xi_k . (u_{j_k + l} - u_{i0 + l}), 8 lanes l
          double       s[B] = {};
          const double *ui  = u + 2 * i0;
          const auto   b0   = bonds.offsets[i0];
          for (std::size_t k = 0; k < K; ++k)
            {
              const double *uj = u + 2 * std::size_t(nb[b0 + k]);
              const double  ex = sxi[2 * k], ey = sxi[2 * k + 1], c = sc[k];
#pragma omp simd
              for (unsigned int l = 0; l < B; ++l)
                s[l] += c * (ex * (uj[2 * l] - ui[2 * l]) + ey * (uj[2 * l + 1] - ui[2 * l + 1]));
            }
          for (unsigned int l = 0; l < B; ++l)
            dilatation[i0 + l] = 2. * s[l] / weighted_volume[i0 + l];
          return;
        }
      for (std::size_t i = i0; i < std::min(n, i0 + B); ++i)
        {
          const double ui = u[2 * i], vi = u[2 * i + 1];
          double       s  = 0.;
          for_each_bond(bonds, x, i, [&](const std::uint32_t j, double ex, double ey, double c, double) {
            s += c * (ex * (u[2 * j] - ui) + ey * (u[2 * j + 1] - vi));
          });
          const double m = weighted_volume[i];
          dilatation[i]  = m > 0. ? 2. * s / m : 0.;
        }
    });
  }

  void compute_force_factors(const Material            &material,
                             const std::vector<double> &weighted_volume,
                             const std::vector<double> &dilatation,
                             std::vector<double>       &factors)
  {
    const std::size_t n = weighted_volume.size();
    factors.resize(2 * n);
    const double G  = material.shear_modulus();
    const double lg = material.lambda_star() - G;
    for (std::size_t i = 0; i < n; ++i)
      {
        const double m     = weighted_volume[i];
        factors[2 * i]     = m > 0. ? 2. * lg * dilatation[i] / m : 0.;
        factors[2 * i + 1] = m > 0. ? 8. * G / m : 0.;
      }
  }

  void compute_force(const bonds::BondList     &bonds,
                     const std::vector<double> &positions,
                     const std::vector<double> &displacement,
                     const std::vector<double> &factors,
                     std::vector<double>       &force)
  {
    const std::size_t n = bonds.n_particles();
    force.resize(2 * n);
    const double *__restrict x         = positions.data();
    const double *__restrict u         = displacement.data();
    const double *__restrict p         = factors.data();
    const std::uint32_t *__restrict nb = bonds.neighbours.data();
    double *__restrict f               = force.data();
    const auto  &st                    = bonds.stencil;
    const std::size_t K                = st.size();
    const double *__restrict sxi       = st.xi.data();
    const double *__restrict sc        = st.weight.data();
    const double *__restrict sc2       = st.weight_over_length2.data();

    for_each_block(n, [&](const std::size_t block) {
      const std::size_t i0 = block * B;
      if (contiguous(bonds, block))
        {
          // (t_ij + t_ji) n V beta = c (a_i + a_j) xi + c/|xi|^2 (b_i + b_j) (xi.eta) xi
          double        fx[B] = {}, fy[B] = {};
          const double *ui = u + 2 * i0, *pi = p + 2 * i0;
          const auto    b0 = bonds.offsets[i0];
          for (std::size_t k = 0; k < K; ++k)
            {
              const std::size_t j0 = nb[b0 + k];
              const double     *uj = u + 2 * j0, *pj = p + 2 * j0;
              const double      ex = sxi[2 * k], ey = sxi[2 * k + 1], c = sc[k], c2 = sc2[k];
#pragma omp simd
              for (unsigned int l = 0; l < B; ++l)
                {
                  const double xe = ex * (uj[2 * l] - ui[2 * l]) + ey * (uj[2 * l + 1] - ui[2 * l + 1]);
                  const double t  = c * (pi[2 * l] + pj[2 * l]) + c2 * (pi[2 * l + 1] + pj[2 * l + 1]) * xe;
                  fx[l] += t * ex;
                  fy[l] += t * ey;
                }
            }
          for (unsigned int l = 0; l < B; ++l)
            {
              f[2 * (i0 + l)]     = fx[l];
              f[2 * (i0 + l) + 1] = fy[l];
            }
          return;
        }
      for (std::size_t i = i0; i < std::min(n, i0 + B); ++i)
        {
          const double ui = u[2 * i], vi = u[2 * i + 1], ai = p[2 * i], bi = p[2 * i + 1];
          double       fx = 0., fy = 0.;
          for_each_bond(bonds, x, i,
                        [&](const std::uint32_t j, double ex, double ey, double c, double c2) {
                          const double xe = ex * (u[2 * j] - ui) + ey * (u[2 * j + 1] - vi);
                          const double t  = c * (ai + p[2 * j]) + c2 * (bi + p[2 * j + 1]) * xe;
                          fx += t * ex;
                          fy += t * ey;
                        });
          f[2 * i]     = fx;
          f[2 * i + 1] = fy;
        }
    });
  }

  ForceEvaluator::ForceEvaluator(const bonds::BondList     &bonds,
                                 const std::vector<double> &positions,
                                 const Material            &material)
    : m_bonds(bonds)
    , m_positions(positions)
    , m_material(material)
  {
    compute_weighted_volume(bonds, positions, m_weighted_volume);
    m_dilatation.assign(bonds.n_particles(), 0.);
    m_factors.assign(2 * bonds.n_particles(), 0.);
  }

  void ForceEvaluator::evaluate(const std::vector<double> &displacement,
                                std::vector<double>       &force)
  {
    compute_dilatation(m_bonds, m_positions, displacement, m_weighted_volume, m_dilatation);
    compute_force_factors(m_material, m_weighted_volume, m_dilatation, m_factors);
    compute_force(m_bonds, m_positions, displacement, m_factors, force);
  }

  void ForceEvaluator::collapsed_stress(const std::vector<double> &displacement,
                                        std::vector<double>       &stress) const
  {
    const std::size_t n = m_bonds.n_particles();
    stress.assign(4 * n, 0.);
    const auto &u = displacement;
    const auto &p = m_factors;
    for_each_block(n, [&](const std::size_t block) {
      for (std::size_t i = block * B; i < std::min(n, (block + 1) * B); ++i)
        {
          const double ui = u[2 * i], vi = u[2 * i + 1];
          double       s[4] = {0., 0., 0., 0.};
          for_each_bond(m_bonds, m_positions.data(), i,
                        [&](const std::uint32_t j, double ex, double ey, double c, double c2) {
                          const double xe = ex * (u[2 * j] - ui) + ey * (u[2 * j + 1] - vi);
                          // 1/2 (T_ij - T_ji) V beta = 1/2 (t_ij + t_ji) n V beta
                          const double t = 0.5 * (c * (p[2 * i] + p[2 * j]) +
                                                  c2 * (p[2 * i + 1] + p[2 * j + 1]) * xe);
                          s[0] += t * ex * ex;
                          s[1] += t * ex * ey;
                          s[2] += t * ey * ex;
                          s[3] += t * ey * ey;
                        });
          for (int k = 0; k < 4; ++k)
            stress[4 * i + k] = s[k];
        }
    });
  }
} // namespace peridsif::ospd
