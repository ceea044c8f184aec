#include <peridsif/base/exceptions.h>
#include <peridsif/bonds/surface_correction.h>

#include <cmath>

namespace peridsif::bonds
{
  std::vector<double> family_volumes(const BondList            &bonds,
                                     const std::vector<double> &positions,
                                     const std::vector<double> &volumes,
                                     const BondOptions         &options)
  {
    const std::size_t n = bonds.n_particles();
    require(positions.size() == 2 * n && volumes.size() == n,
            "family_volumes: positions and volumes do not match the bond list");
    std::vector<double> family(n, 0.);
    for (std::size_t i = 0; i < n; ++i)
      {
        double sum = 0.;
        for (auto b = bonds.offsets[i]; b < bonds.offsets[i + 1]; ++b)
          {
            const auto   j      = bonds.neighbours[b];
            const double length = std::hypot(positions[2 * j] - positions[2 * i],
                                              positions[2 * j + 1] - positions[2 * i + 1]);
            const double beta =
              options.partial_volumes ? partial_volume(length, options.horizon, options.spacing) :
                                        1.;
            sum += volumes[j] * beta;
          }
        family[i] = sum;
      }
    return family;
  }

  double lattice_family_volume(const BondOptions &options)
  {
    const double delta = options.horizon, d = options.spacing;
    require(delta > 0. && d > 0., "lattice_family_volume: the horizon and spacing must be > 0");
    const long reach = static_cast<long>(std::ceil(delta / d + 1.));
    double     sum   = 0.;
    for (long k = -reach; k <= reach; ++k)
      for (long l = -reach; l <= reach; ++l)
        {
          if (k == 0 && l == 0)
            continue;
          const double length = d * std::hypot(double(k), double(l));
          if (options.partial_volumes)
            sum += partial_volume(length, delta, d);
          else if (length <= delta)
            sum += 1.;
        }
    return sum * d * d;
  }

  void apply_volume_correction(BondList                  &bonds,
                               const std::vector<double> &family_volume,
                               const double               interior_family_volume)
  {
    const std::size_t n = bonds.n_particles();
    require(family_volume.size() == n,
            "apply_volume_correction: one family volume per particle is needed");
    require(interior_family_volume > 0.,
            "apply_volume_correction: the interior family volume must be > 0");
    for (std::size_t i = 0; i < n; ++i)
      bonds.for_each_weight(i, [&](auto, const std::uint32_t j, float &c2) {
        const double sum = family_volume[i] + family_volume[j];
        // Bonds exist only between particles with a family, so sum > 0.
        const double lambda = sum > 0. ? 2. * interior_family_volume / sum : 1.;
        c2                  = static_cast<float>(c2 * lambda);
      });
    // Corrected families no longer match the lattice stencil.
    bonds.on_stencil.assign(n, 0);
    bonds.contiguous_block.assign(bonds.contiguous_block.size(), 0);
    bonds.interior_block.assign(bonds.interior_block.size(), 0);
  }
} // namespace peridsif::bonds
