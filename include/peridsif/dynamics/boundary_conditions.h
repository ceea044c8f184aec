#pragma once
/**
 * @file boundary_conditions.h
 * Loads and constraints of a particle model. A traction t on a named edge is
 * applied as a body force on the outermost particle layer (thickness d),
 * b_i = t L / sum_layer V_i, so that the total force is exactly t L (for a
 * regular lattice b = t / d, Madenci & Oterkus). A constrained edge fixes the
 * displacement components of the particles within a layer of thickness
 * (Constraint layer) x horizon.
 */
#include <peridsif/base/distribution.h>
#include <peridsif/base/parameters.h>
#include <peridsif/base/point.h>
#include <peridsif/geometry/domain.h>

#include <cstdint>
#include <vector>

namespace peridsif::dynamics
{
  struct BoundaryConditions
  {
    /// Body force density at full load, interleaved per particle (N/m^3).
    std::vector<double> body_force;
    /// 1 where a displacement component is fixed, interleaved per particle.
    std::vector<std::uint8_t> fixed;
    /// Number of particles loaded and constrained (for the run summary).
    std::size_t n_loaded      = 0;
    std::size_t n_constrained = 0;
  };

  /// Distance from @p p to the polyline made of @p segments.
  double distance_to_segments(const Point2 &p, const std::vector<Segment2> &segments);

  /**
   * Build the loads and constraints for particles at @p positions with
   * @p volumes. Throws peridsif::Error for an edge the domain lacks or an
   * edge layer that holds no particle. Distributed (@p distribution): the
   * layers' volumes and the counts are summed over the owned particles of
   * every process (every process must call it).
   */
  BoundaryConditions make_boundary_conditions(const geometry::Domain      &domain,
                                              const std::vector<double>   &positions,
                                              const std::vector<double>   &volumes,
                                              double                       spacing,
                                              double                       horizon,
                                              const parameters::Loads     &loads,
                                              const Distribution          *distribution = nullptr);
} // namespace peridsif::dynamics
