#pragma once
/**
 * @file integrator.h
 * Explicit central-difference time integration (velocity form:
 * v += dt/2 a; u += dt v; a = (f(u) + b(t)) / rho; v += dt/2 a), the stable
 * time step estimated from the particle set by power iteration on the
 * linearised force operator, and adaptive dynamic relaxation (Kilic &
 * Madenci 2010) for quasi-static solutions. Driven components
 * (BoundaryConditions::driven) follow their prescribed motion exactly.
 */
#include <peridsif/base/parameters.h>
#include <peridsif/dynamics/boundary_conditions.h>
#include <peridsif/ospd/kernels.h>

#include <functional>
#include <vector>

namespace peridsif::dynamics
{
  /**
   * The largest eigenvalue of the operator u -> -f(u)/rho over the free
   * components (rad^2/s^2), by @p n_iterations power iterations from a
   * seeded random vector. Its Rayleigh quotient approaches from below, so
   * callers keep a safety factor.
   */
  double estimate_max_eigenvalue(ospd::ForceEvaluator            &forces,
                                 double                           density,
                                 const std::vector<std::uint8_t> &fixed,
                                 unsigned int                     n_iterations = 60);

  /// Critical step 2 / sqrt(lambda_max) of the central-difference scheme (s).
  double critical_time_step(double max_eigenvalue);

  /// Position, velocity and acceleration of every particle (interleaved).
  struct State
  {
    std::vector<double> displacement;
    std::vector<double> velocity;
    std::vector<double> acceleration;
    std::vector<double> force; ///< internal force density f(u) at the current u
    double              time = 0.;
    std::size_t         step = 0;
  };

  /// Energies per unit thickness (J/m).
  struct Energy
  {
    double kinetic       = 0.;
    double strain        = 0.;
    double external_work = 0.; ///< work done by the body forces so far
    double dissipated    = 0.; ///< strain energy of the bonds cut so far, when they were cut
    double initial       = 0.; ///< kinetic + strain energy of the initial state
    /// -(dt^2/8) sum rho V |a|^2: with it, kinetic + strain is the energy the
    /// central-difference scheme conserves exactly for the linear model
    /// (1/2 rho v_{n-1/2}.v_{n+1/2} + strain: see balance_error()).
    double scheme_correction = 0.;
    /// scheme_correction of the initial state (with a step load, the
    /// initial acceleration's: the invariant starts below the energy)
    double initial_correction = 0.;
    double total() const { return kinetic + strain; }
    /**
     * (kinetic + scheme_correction + strain + dissipated) - (initial + work
     * of the loads), as a fraction of the energy put in (initial + |work|);
     * 0 while nothing was put in. The plain kinetic energy at whole steps
     * differs from the scheme's invariant by (omega dt)^2/4 of the energy
     * in each mode (up to half of it in the highest modes at the stability
     * limit, which a step load excites); the invariant does not, so this is
     * round-off plus the O(dt) of the loads' work, until something is wrong
     * (a bond cut without its energy booked, a growing mode, a NaN).
     */
    double balance_error() const;
  };

  class CentralDifference
  {
  public:
    CentralDifference(ospd::ForceEvaluator        &forces,
                      const BoundaryConditions    &bc,
                      const std::vector<double>   &volumes,
                      double                       density,
                      double                       time_step,
                      std::function<double(double)> load_factor);

    /// Set time 0 with the given (or zero) displacement and velocity and
    /// compute the first acceleration (fixed components at rest, driven
    /// ones at their prescribed u = v0 G(t), v = v0 g(t), a = v0 g'(t)).
    void initialize(State &state);
    /**
     * Advance one step. A driven component moves to u = v0 G(t + dt)
     * exactly; its half-step velocity is the mean over the step, so the
     * step history's jump at t = 0+ is made in full over the first step
     * (u(dt) = v0 dt; v = 0 at t = 0, v0 after). The work of the force that
     * drives it, F = V (rho a_h - f) with a_h the central difference of the
     * prescribed displacements (g' but at the history's kinks; the step's
     * impulse as v0 / dt over the first step), is booked in
     * Energy::external_work by the trapezoidal rule of the body forces.
     *
     * Throws InstabilityError at the step where a displacement, velocity
     * or acceleration stops being finite, and when the energy exceeds what
     * the loads and the initial state put in (checked every
     * @p check_interval steps).
     */
    void step(State &state);
    /// Energies of @p state (its force must belong to its displacement).
    Energy energy(const State &state) const;

    double       time_step() const { return m_time_step; }
    unsigned int check_interval = 10;

    /// Book @p energy (J/m) as dissipated: the strain energy that cut bonds
    /// held when they were cut (see ForceEvaluator::strain_energy()).
    void add_dissipated_energy(const double energy) { m_dissipated += energy; }

    /// The integrator's own state beyond State (work, initial and dissipated
    /// energy), for checkpoints; restore() sets it back.
    std::vector<double> accounts() const
    {
      return {m_external_work, m_initial_energy, m_dissipated, m_initial_correction};
    }
    void                restore(const std::vector<double> &accounts);
    /// If set, called in each step with the new time t + dt before the
    /// forces at t + dt are evaluated (e.g. to cut the bonds a running crack
    /// tip has passed by then).
    std::function<void(double)> before_forces;

  private:
    void check_stability(const State &state);

    ospd::ForceEvaluator         &m_forces;
    const BoundaryConditions     &m_bc;
    const std::vector<double>    &m_volumes;
    double                        m_density;
    double                        m_time_step;
    std::function<double(double)> m_load_factor;
    double                        m_external_work = 0.;
    double                        m_initial_energy = -1.;
    double                        m_dissipated     = 0.;
    double                        m_initial_correction = 0.;
  };

  struct RelaxationResult
  {
    std::size_t iterations = 0;
    double      residual   = 0.; ///< max |f + b| / max |b| at the end
  };

  /**
   * Adaptive dynamic relaxation to the static solution under the full body
   * force of @p bc: fictitious density Lambda >= lambda_max rho / 4 (the
   * scheme is then stable with dt = 1), damping from the Rayleigh quotient of
   * the local stiffness. Stops when max |f + b| <= @p tolerance max |b|;
   * throws peridsif::Error after @p max_iterations, and for driven
   * components (a prescribed velocity has no static meaning). In a distributed run
   * (forces.distribution()) the residual and the damping come from the owned
   * entries of every process (a maximum and two sums per step), so every
   * process takes the same steps.
   */
  RelaxationResult dynamic_relaxation(ospd::ForceEvaluator     &forces,
                                      const BoundaryConditions &bc,
                                      double                    density,
                                      double                    max_eigenvalue,
                                      double                    tolerance,
                                      std::size_t               max_iterations,
                                      std::vector<double>      &displacement,
                                      const std::function<void(std::size_t, double)> &progress = {});
} // namespace peridsif::dynamics
