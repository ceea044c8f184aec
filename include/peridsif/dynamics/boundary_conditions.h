#pragma once
/**
 * @file boundary_conditions.h
 * Loads and constraints of a particle model. A traction t on a named edge is
 * applied as a body force on the outermost particle layer (thickness d),
 * b_i = t L / sum_layer V_i, so that the total force is exactly t L (for a
 * regular lattice b = t / d, Madenci & Oterkus). A constrained edge fixes the
 * displacement components of the particles within a layer of thickness
 * (Constraint layer) x horizon. A driven edge prescribes the velocity
 * v0 g(t) of the same layer's particles in its driven components.
 */
#include <peridsif/base/distribution.h>
#include <peridsif/base/parameters.h>
#include <peridsif/base/point.h>
#include <peridsif/geometry/domain.h>

#include <cstdint>
#include <vector>

namespace peridsif::dynamics
{
  /**
   * The history of the prescribed velocities, v(t) = v0 g(t): the step
   * (@p ramp_time = 0) g = 1 for t > 0, the velocity jumping at t = 0+; the
   * ramp g = min(1, t / T). Zero before t = 0.
   */
  struct VelocityHistory
  {
    double ramp_time = 0.; ///< T (s); 0 = the step

    /// g(t).
    double factor(double t) const;
    /// G(t), the integral of g from 0: t for the step; t^2 / (2T), then t - T/2, for the ramp.
    double integral(double t) const;
    /// g'(t) (1/s): 1/T on [0, T) for the ramp, else 0 (the step's Dirac at 0+ is left out:
    /// see CentralDifference::step()).
    double rate(double t) const;
  };

  struct BoundaryConditions
  {
    /// Body force density at full load, interleaved per particle (N/m^3).
    std::vector<double> body_force;
    /// 1 where a displacement component is fixed, interleaved per particle.
    std::vector<std::uint8_t> fixed;
    /// 1 where a displacement component is driven at a prescribed velocity
    /// (interleaved; fixed is 1 there too, so that every caller that asks
    /// for the free components leaves it out). Empty: none.
    std::vector<std::uint8_t> driven;
    /// The full-level velocity v0 of each driven component (m/s; 0 elsewhere).
    std::vector<double> driven_velocity;
    /// Their history g(t).
    VelocityHistory velocity_history;
    /// Number of particles loaded, constrained (driven included) and driven
    /// (for the run summary).
    std::size_t n_loaded      = 0;
    std::size_t n_constrained = 0;
    std::size_t n_driven      = 0;
  };

  /// Distance from @p p to the polyline made of @p segments.
  double distance_to_segments(const Point2 &p, const std::vector<Segment2> &segments);

  /**
   * Build the loads and constraints for particles at @p positions with
   * @p volumes. Throws peridsif::Error for an edge the domain lacks, an
   * edge layer that holds no particle, or a driven component that another
   * edge's layer also constrains or loads (at a corner). Distributed (@p distribution): the
   * layers' volumes, the counts and the conflicts are summed over the owned particles of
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
