#include <peridsif/ospd/kernels.h>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

namespace peridsif::ospd
{
  namespace
  {
    constexpr std::size_t grain = 2048;

    template <typename Body>
    void for_each_particle(const std::size_t n, const Body &body)
    {
      tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, grain),
                        [&](const tbb::blocked_range<std::size_t> &range) {
                          for (std::size_t i = range.begin(); i != range.end(); ++i)
                            body(i);
                        });
    }
  } // namespace

  void compute_weighted_volume(const bonds::BondList     &bonds,
                               const std::vector<double> &positions,
                               std::vector<double>       &weighted_volume)
  {
    const std::size_t n = bonds.n_particles();
    weighted_volume.resize(n);
    for_each_particle(n, [&](const std::size_t i) {
      const double xi = positions[2 * i], yi = positions[2 * i + 1];
      double       m  = 0.;
      for (auto b = bonds.offsets[i]; b < bonds.offsets[i + 1]; ++b)
        {
          const auto   j  = bonds.neighbours[b];
          const double dx = positions[2 * j] - xi, dy = positions[2 * j + 1] - yi;
          m += bonds.weight[b] * (dx * dx + dy * dy);
        }
      weighted_volume[i] = m;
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
    const double *__restrict x = positions.data();
    const double *__restrict u = displacement.data();
    const std::uint32_t *__restrict nb = bonds.neighbours.data();
    const float *__restrict c          = bonds.weight.data();
    for_each_particle(n, [&](const std::size_t i) {
      const double xi = x[2 * i], yi = x[2 * i + 1];
      const double ui = u[2 * i], vi = u[2 * i + 1];
      double       s  = 0.;
      const auto   end = bonds.offsets[i + 1];
      for (auto b = bonds.offsets[i]; b < end; ++b)
        {
          const auto j = nb[b];
          // omega |xi| e V beta with e = xi . eta / |xi|
          s += c[b] * ((x[2 * j] - xi) * (u[2 * j] - ui) + (x[2 * j + 1] - yi) * (u[2 * j + 1] - vi));
        }
      const double m = weighted_volume[i];
      dilatation[i]  = m > 0. ? 2. * s / m : 0.;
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
        const double m = weighted_volume[i];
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
    const double *__restrict x = positions.data();
    const double *__restrict u = displacement.data();
    const double *__restrict p = factors.data();
    const std::uint32_t *__restrict nb = bonds.neighbours.data();
    const float *__restrict c          = bonds.weight.data();
    const float *__restrict c2         = bonds.weight_over_length2.data();
    double *__restrict f               = force.data();
    for_each_particle(n, [&](const std::size_t i) {
      const double xi = x[2 * i], yi = x[2 * i + 1];
      const double ui = u[2 * i], vi = u[2 * i + 1];
      const double ai = p[2 * i], bi = p[2 * i + 1];
      double       fx = 0., fy = 0.;
      const auto   end = bonds.offsets[i + 1];
      for (auto b = bonds.offsets[i]; b < end; ++b)
        {
          const auto   j   = nb[b];
          const double dx  = x[2 * j] - xi, dy = x[2 * j + 1] - yi;
          const double xe  = dx * (u[2 * j] - ui) + dy * (u[2 * j + 1] - vi); // |xi| e |xi|
          // (t_ij + t_ji) n V beta = c (a_i + a_j) xi + c/|xi|^2 (b_i + b_j) (xi.eta) xi
          const double s = c[b] * (ai + p[2 * j]) + c2[b] * (bi + p[2 * j + 1]) * xe;
          fx += s * dx;
          fy += s * dy;
        }
      f[2 * i]     = fx;
      f[2 * i + 1] = fy;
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
    const auto &x = m_positions;
    const auto &u = displacement;
    for_each_particle(n, [&](const std::size_t i) {
      const double xi = x[2 * i], yi = x[2 * i + 1];
      const double ui = u[2 * i], vi = u[2 * i + 1];
      double       s[4] = {0., 0., 0., 0.};
      for (auto b = m_bonds.offsets[i]; b < m_bonds.offsets[i + 1]; ++b)
        {
          const auto   j  = m_bonds.neighbours[b];
          const double dx = x[2 * j] - xi, dy = x[2 * j + 1] - yi;
          const double xe = dx * (u[2 * j] - ui) + dy * (u[2 * j + 1] - vi);
          // 1/2 (T_ij - T_ji) V beta = 1/2 (t_ij + t_ji) n V beta  (T_ji = -t_ji n)
          const double t = 0.5 * (m_bonds.weight[b] * (m_factors[2 * i] + m_factors[2 * j]) +
                                  m_bonds.weight_over_length2[b] *
                                    (m_factors[2 * i + 1] + m_factors[2 * j + 1]) * xe);
          s[0] += t * dx * dx;
          s[1] += t * dx * dy;
          s[2] += t * dy * dx;
          s[3] += t * dy * dy;
        }
      for (int k = 0; k < 4; ++k)
        stress[4 * i + k] = s[k];
    });
  }
} // namespace peridsif::ospd
