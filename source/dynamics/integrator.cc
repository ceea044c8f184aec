#include <peridsif/base/exceptions.h>
#include <peridsif/dynamics/integrator.h>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <random>
#include <sstream>
#include <utility>

namespace peridsif::dynamics
{
  namespace
  {
    /**
     * body(k0, k1, sums) over [0, @p n) in chunks of a fixed length, in
     * parallel; the chunks' sums are added in chunk order, so the totals do
     * not depend on the number of threads.
     */
    template <std::size_t N, typename Body>
    std::array<double, N> chunked_sums(const std::size_t n, const Body &body)
    {
      constexpr std::size_t                chunk    = 8192; // components
      const std::size_t                    n_chunks = (n + chunk - 1) / chunk;
      std::vector<std::array<double, N>>   partial(n_chunks);
      tbb::parallel_for(std::size_t(0), n_chunks, [&](const std::size_t c) {
        std::array<double, N> sums{};
        body(c * chunk, std::min(n, (c + 1) * chunk), sums);
        partial[c] = sums;
      });
      std::array<double, N> total{};
      for (const auto &sums : partial)
        for (std::size_t i = 0; i < N; ++i)
          total[i] += sums[i];
      return total;
    }
  } // namespace

  double estimate_max_eigenvalue(ospd::ForceEvaluator            &forces,
                                 const double                     density,
                                 const std::vector<std::uint8_t> &fixed,
                                 const unsigned int               n_iterations)
  {
    const std::size_t      n = fixed.size();
    std::vector<double>    v(n), f(n);
    const Distribution    *distribution = forces.distribution();
    // The start vector: seeded random components over the free ones, in
    // global order. A distributed run draws it on rank 0 for the whole
    // plate, exactly as one process does, and hands each process its part:
    // the estimate, and so the time step, do not depend on how the plate is
    // distributed (nor on whether it is).
    const auto draw = [](const std::vector<double> &is_fixed) {
      std::mt19937_64                        generator(12345);
      std::uniform_real_distribution<double> uniform(-1., 1.);
      std::vector<double>                    start(is_fixed.size());
      for (std::size_t k = 0; k < start.size(); ++k)
        start[k] = is_fixed[k] != 0. ? 0. : uniform(generator);
      return start;
    };
    if (distribution && distribution->distributed())
      {
        require(distribution->gather_to_root && distribution->scatter_from_root,
                "estimate_max_eigenvalue: the distribution cannot gather to rank 0");
        const std::vector<double> flags(fixed.begin(), fixed.end());
        const auto                all = distribution->gather_to_root(flags, 2);
        v = distribution->scatter_from_root(distribution->root ? draw(all) : std::vector<double>(),
                                            2);
      }
    else
      v = draw(std::vector<double>(fixed.begin(), fixed.end()));
    // sums over the owned components (all of them on one process)
    const std::size_t n_owned = 2 * (distribution ? distribution->owned(n / 2) : n / 2);
    const auto        sum     = [distribution](std::vector<double> values) {
      if (distribution && distribution->sum)
        distribution->sum(values);
      return values;
    };
    // (the loops over the components in parallel, their sums in fixed
    // chunks: the estimate does not depend on the number of threads)
    // (after the first iteration |v|^2 is the previous iteration's next2:
    // the same squares, summed in the same chunks and the same order)
    double lambda = 0., next2 = 0.;
    for (unsigned int it = 0; it < n_iterations; ++it)
      {
        double norm2 = next2;
        if (it == 0)
          {
            norm2 = chunked_sums<1>(n_owned, [&](const std::size_t k0, const std::size_t k1,
                                                 std::array<double, 1> &sums) {
              for (std::size_t k = k0; k < k1; ++k)
                sums[0] += v[k] * v[k];
            })[0];
            norm2 = sum({norm2})[0];
          }
        require(norm2 > 0., "no free particle: every displacement is constrained");
        const double scale = 1. / std::sqrt(norm2);
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 8192),
                          [&](const tbb::blocked_range<std::size_t> &range) {
                            for (std::size_t k = range.begin(); k != range.end(); ++k)
                              v[k] *= scale;
                          });
        forces.evaluate(v, f);
        const auto owned = chunked_sums<2>(n, [&](const std::size_t k0, const std::size_t k1,
                                                  std::array<double, 2> &sums) {
          for (std::size_t k = k0; k < k1; ++k)
            {
              const double av = fixed[k] ? 0. : -f[k] / density;
              if (k < n_owned)
                {
                  sums[0] += v[k] * av;
                  sums[1] += av * av;
                }
              f[k] = av;
            }
        });
        const auto   sums     = sum({owned[0], owned[1]});
        const double rayleigh = sums[0];
        next2                 = sums[1];
        lambda = std::max(lambda, rayleigh);
        std::swap(v, f);
        if (next2 == 0.)
          break;
      }
    return lambda;
  }

  double critical_time_step(const double max_eigenvalue)
  {
    require(max_eigenvalue > 0., "the stiffness estimate is not positive: are there bonds?");
    return 2. / std::sqrt(max_eigenvalue);
  }

  namespace
  {
    /// The mean velocities per unit v0 of a driven component over the steps
    /// before and after the whole step @p t: (G(t) - G(t - dt)) / dt and
    /// (G(t + dt) - G(t)) / dt, G = 0 before t = 0 (at rest).
    std::pair<double, double> driven_mean_velocities(const VelocityHistory &history,
                                                     const double t, const double dt)
    {
      const double G = history.integral(t);
      return {(G - history.integral(t - dt)) / dt, (history.integral(t + dt) - G) / dt};
    }

    /// The acceleration per unit v0 that the central-difference scheme needs
    /// to reproduce the prescribed displacements at the whole step @p t,
    /// (G(t + dt) - 2 G(t) + G(t - dt)) / dt^2: g'(t) on the ramp and after
    /// it, and the kinks' jumps of g spread over one step (the step's 1/dt at
    /// t = 0).
    double driven_acceleration(const VelocityHistory &history, const double t, const double dt)
    {
      const auto [before, after] = driven_mean_velocities(history, t, dt);
      return (after - before) / dt;
    }
  } // namespace

  CentralDifference::CentralDifference(ospd::ForceEvaluator         &forces,
                                       const BoundaryConditions     &bc,
                                       const std::vector<double>    &volumes,
                                       const double                  density,
                                       const double                  time_step,
                                       std::function<double(double)> load_factor)
    : m_forces(forces)
    , m_bc(bc)
    , m_volumes(volumes)
    , m_density(density)
    , m_time_step(time_step)
    , m_load_factor(std::move(load_factor))
  {
    require(time_step > 0., "the time step must be > 0");
  }

  void CentralDifference::initialize(State &state)
  {
    const std::size_t n2 = m_bc.fixed.size();
    state.displacement.resize(n2, 0.);
    state.velocity.resize(n2, 0.);
    state.acceleration.assign(n2, 0.);
    const auto &history = m_bc.velocity_history;
    const bool  any_driven = !m_bc.driven.empty();
    for (std::size_t k = 0; k < n2; ++k)
      if (any_driven && m_bc.driven[k])
        {
          state.displacement[k] = m_bc.driven_velocity[k] * history.integral(state.time);
          state.velocity[k]     = m_bc.driven_velocity[k] * history.factor(state.time);
        }
      else if (m_bc.fixed[k])
        state.displacement[k] = state.velocity[k] = 0.;
    if (before_forces)
      before_forces(state.time);
    m_forces.evaluate(state.displacement, state.force);
    const double load = m_load_factor(state.time);
    for (std::size_t k = 0; k < n2; ++k)
      state.acceleration[k] =
        any_driven && m_bc.driven[k] ? m_bc.driven_velocity[k] * history.rate(state.time) :
        m_bc.fixed[k]                ? 0. :
                                       (state.force[k] + load * m_bc.body_force[k]) / m_density;
    m_external_work  = 0.;
    m_dissipated     = 0.;
    const Energy e0  = energy(state);
    m_initial_energy = e0.total();
    m_initial_correction = e0.scheme_correction;
  }

  void CentralDifference::restore(const std::vector<double> &accounts)
  {
    require(accounts.size() == 4, "CentralDifference::restore: four accounts expected");
    m_external_work      = accounts[0];
    m_initial_energy     = accounts[1];
    m_dissipated         = accounts[2];
    m_initial_correction = accounts[3];
  }

  double Energy::balance_error() const
  {
    const double put_in = std::abs(initial) + std::abs(external_work);
    return put_in > 0. ?
             (kinetic + scheme_correction + strain + dissipated - initial - initial_correction -
              external_work) /
               put_in :
             0.;
  }

  void CentralDifference::step(State &state)
  {
    const double      dt = m_time_step;
    const std::size_t n2 = state.displacement.size();
    const double      load_old = m_load_factor(state.time);
    const double      load_new = m_load_factor(state.time + dt);
    const Distribution *distribution = m_forces.distribution();
    const std::size_t n_owned = 2 * (distribution ? distribution->owned(n2 / 2) : n2 / 2);
    double            work     = 0.;
    // Driven components: u = v0 G(t) exactly, the half-step velocity the
    // mean v0 (G(t + dt) - G(t)) / dt over the step (with the step history
    // v0 over the first step: the jump at t = 0+ is made in full by u(dt) =
    // v0 dt), and at whole steps v = v0 g(t), a = v0 g'(t). The driving
    // force is the one the scheme needs, F = V (rho a_h - f) with a_h the
    // central difference of the prescribed u (see driven_acceleration());
    // its work over the step is the trapezoid 1/2 (F(t) + F(t + dt)) du, as
    // for the body forces, and keeps Energy::balance_error() at round-off
    // (the step's impulse rho V v0 gives rho V v0^2 / 2, the kinetic energy
    // it makes).
    const auto &history    = m_bc.velocity_history;
    const bool  any_driven = !m_bc.driven.empty();
    const double G_old = any_driven ? history.integral(state.time) : 0.;
    const double G_new = any_driven ? history.integral(state.time + dt) : 0.;
    const double a_old = any_driven ? driven_acceleration(history, state.time, dt) : 0.;
    const double a_new = any_driven ? driven_acceleration(history, state.time + dt, dt) : 0.;
    // the particles' updates are independent: in parallel, the work summed in fixed chunks
    const auto work_before = chunked_sums<1>(n2, [&](const std::size_t k0, const std::size_t k1,
                                                     std::array<double, 1> &sums) {
      if (!any_driven)
        {
          // no driven component: the same updates as below without a branch,
          // as vector loops (the work's sum in vector lanes: a fixed order)
          double *__restrict v                 = state.velocity.data();
          double *__restrict u                 = state.displacement.data();
          const double *__restrict a           = state.acceleration.data();
          const double *__restrict body        = m_bc.body_force.data();
          const double *__restrict volume      = m_volumes.data();
          const std::uint8_t *__restrict fixed = m_bc.fixed.data();
          const double load                    = 0.5 * (load_old + load_new);
          const std::size_t k_owned            = std::min(k1, std::max(k0, n_owned));
          double            w                  = 0.;
#pragma omp simd reduction(+ : w)
          for (std::size_t k = k0; k < k1; ++k)
            {
              v[k] += 0.5 * dt * a[k];
              const double du = fixed[k] ? 0. : dt * v[k];
              u[k] += du;
              w += k < k_owned ? load * body[k] * du * volume[k / 2] : 0.;
            }
          sums[0] = w;
          return;
        }
      for (std::size_t k = k0; k < k1; ++k)
        {
          if (any_driven && m_bc.driven[k])
            {
              const double v0 = m_bc.driven_velocity[k];
              const double du = v0 * (G_new - G_old);
              state.velocity[k]     = du / dt;
              state.displacement[k] = v0 * G_new;
              if (k < n_owned)
                sums[0] += 0.5 * m_volumes[k / 2] * (m_density * v0 * a_old - state.force[k]) * du;
              continue;
            }
          state.velocity[k] += 0.5 * dt * state.acceleration[k];
          const double du = m_bc.fixed[k] ? 0. : dt * state.velocity[k];
          state.displacement[k] += du;
          // trapezoidal work of the body force over the step (owned particles)
          if (k < n_owned)
            sums[0] += 0.5 * (load_old + load_new) * m_bc.body_force[k] * du * m_volumes[k / 2];
        }
    });
    work += work_before[0];
    if (before_forces)
      before_forces(state.time + dt);
    m_forces.evaluate(state.displacement, state.force);
    // x * 0 is 0 for every finite x and NaN for NaN and inf: one sum tells
    // whether any value of the step stopped being finite (the padded kernels
    // read unbonded neighbours, so a NaN must not spread silently).
    const auto after = chunked_sums<2>(n2, [&](const std::size_t k0, const std::size_t k1,
                                               std::array<double, 2> &sums) {
      if (!any_driven)
        {
          double *__restrict v                 = state.velocity.data();
          double *__restrict a                 = state.acceleration.data();
          const double *__restrict u           = state.displacement.data();
          const double *__restrict f           = state.force.data();
          const double *__restrict body        = m_bc.body_force.data();
          const std::uint8_t *__restrict fixed = m_bc.fixed.data();
          const double      density            = m_density;
          double            probe              = 0.;
#pragma omp simd reduction(+ : probe)
          for (std::size_t k = k0; k < k1; ++k)
            {
              a[k]  = fixed[k] ? 0. : (f[k] + load_new * body[k]) / density;
              v[k]  = fixed[k] ? 0. : v[k] + 0.5 * dt * a[k];
              probe += (v[k] + u[k] + f[k]) * 0.;
            }
          sums[1] = probe;
          return;
        }
      for (std::size_t k = k0; k < k1; ++k)
        {
          if (any_driven && m_bc.driven[k])
            {
              const double v0 = m_bc.driven_velocity[k];
              if (k < n_owned)
                sums[0] += 0.5 * m_volumes[k / 2] * (m_density * v0 * a_new - state.force[k]) * v0 *
                        (G_new - G_old);
              state.acceleration[k] = v0 * history.rate(state.time + dt);
              state.velocity[k]     = v0 * history.factor(state.time + dt);
              sums[1] += (state.velocity[k] + state.displacement[k] + state.force[k]) * 0.;
              continue;
            }
          state.acceleration[k] =
            m_bc.fixed[k] ? 0. : (state.force[k] + load_new * m_bc.body_force[k]) / m_density;
          state.velocity[k] = m_bc.fixed[k] ? 0. : state.velocity[k] + 0.5 * dt * state.acceleration[k];
          sums[1] += (state.velocity[k] + state.displacement[k] + state.force[k]) * 0.;
        }
    });
    work += after[0];
    double probe = after[1];
    if (!distribution || !distribution->sum)
      m_external_work += work; // (distributed: summed with the probe below)
    // every process stops at the same step: one sum of the work and the probe
    if (distribution && distribution->sum)
      {
        std::vector<double> sums{work, probe};
        distribution->sum(sums);
        m_external_work += sums[0];
        probe = sums[1];
      }
    state.time += dt;
    ++state.step;
    if (!std::isfinite(probe))
      {
        std::ostringstream message;
        message << "the run went unstable at step " << state.step << " (t = " << state.time
                << " s): a displacement, velocity or force is not finite; reduce Time/Time "
                   "step or Time/Safety factor";
        throw InstabilityError(message.str());
      }
    if (check_interval > 0 && state.step % check_interval == 0)
      check_stability(state);
  }

  Energy CentralDifference::energy(const State &state) const
  {
    Energy            e;
    const Distribution *distribution = m_forces.distribution();
    const std::size_t   n2 = 2 * (distribution ? distribution->owned(state.displacement.size() / 2) :
                                                 state.displacement.size() / 2);
    // A driven component's share of the invariant is 1/2 rho V w_- w_+, its
    // mean velocities over the steps before and after (v -/+ dt a / 2 but
    // at the history's kinks): the correction is 1/2 rho V (w_- w_+ - v^2).
    const bool any_driven = !m_bc.driven.empty();
    const auto [w_before, w_after] =
      any_driven ? driven_mean_velocities(m_bc.velocity_history, state.time, m_time_step) :
                   std::pair<double, double>(0., 0.);
    const auto sums = chunked_sums<3>(n2, [&](const std::size_t k0, const std::size_t k1,
                                              std::array<double, 3> &s) {
      for (std::size_t k = k0; k < k1; ++k)
        {
          const double V = m_volumes[k / 2];
          s[0] += 0.5 * m_density * V * state.velocity[k] * state.velocity[k];
          s[1] -= 0.5 * V * state.force[k] * state.displacement[k];
          if (any_driven && m_bc.driven[k])
            {
              const double v0 = m_bc.driven_velocity[k];
              s[2] += 0.5 * m_density * V *
                      (v0 * v0 * w_before * w_after - state.velocity[k] * state.velocity[k]);
            }
          else if (k < state.acceleration.size())
            s[2] -= 0.125 * m_time_step * m_time_step * m_density * V * state.acceleration[k] *
                    state.acceleration[k];
        }
    });
    e.kinetic           = sums[0];
    e.strain            = sums[1];
    e.scheme_correction = sums[2];
    if (distribution && distribution->sum)
      {
        std::vector<double> sums{e.kinetic, e.strain, e.scheme_correction};
        distribution->sum(sums);
        e.kinetic           = sums[0];
        e.strain            = sums[1];
        e.scheme_correction = sums[2];
      }
    e.external_work = m_external_work;
    e.dissipated    = m_dissipated;
    e.initial       = std::max(m_initial_energy, 0.);
    e.initial_correction = m_initial_correction;
    return e;
  }

  void CentralDifference::check_stability(const State &state)
  {
    const Energy e = energy(state);
    std::ostringstream where;
    where << "at step " << state.step << " (t = " << state.time << " s)";
    if (!std::isfinite(e.kinetic) || !std::isfinite(e.strain))
      throw InstabilityError("the run went unstable " + where.str() +
                             ": non-finite displacements or velocities; reduce Time/Time "
                             "step or Time/Safety factor");
    // Energy can only come from the loads (and the initial state): a total
    // energy far above the work done means an unstable mode is growing. The
    // discrete energy of the central-difference scheme differs from the
    // exact one by O((omega dt)^2) in its highest modes, up to a factor of
    // about 2 near the stability limit, hence the generous factor 10; an
    // unstable mode grows geometrically and passes it within a few steps.
    const double budget = std::max(m_initial_energy + std::abs(e.external_work), 1e-300);
    if (e.total() > 10. * budget + 1e-30)
      {
        std::ostringstream message;
        message << "the run went unstable " << where.str() << ": energy " << e.total()
                << " J/m exceeds the work done on the plate (" << budget
                << " J/m); reduce Time/Time step or Time/Safety factor";
        throw InstabilityError(message.str());
      }
  }

  RelaxationResult dynamic_relaxation(ospd::ForceEvaluator     &forces,
                                      const BoundaryConditions &bc,
                                      const double              density,
                                      const double              max_eigenvalue,
                                      const double              tolerance,
                                      const std::size_t         max_iterations,
                                      std::vector<double>      &u,
                                      const std::function<void(std::size_t, double)> &progress)
  {
    // (every process alike: n_driven counts the driven particles of all)
    require(bc.n_driven == 0 && std::count(bc.driven.begin(), bc.driven.end(), 1) == 0,
            "Loads/Velocities: a prescribed velocity has no static meaning; use Time/Analysis = "
            "dynamic");
    const std::size_t n2 = bc.fixed.size();
    u.resize(n2, 0.);
    // Fictitious density: stable with dt = 1 when Lambda >= rho lambda_max / 4;
    // the power iteration approaches lambda_max from below, hence the margin.
    const double        Lambda = 1.3 * 0.25 * density * max_eigenvalue;
    std::vector<double> v(n2, 0.), f(n2, 0.), f_old(n2, 0.);
    // A distributed run updates every local entry (the ghosts' are then
    // overwritten from their owners by each force evaluation) and takes the
    // largest values and sums over the owned ones, on every process alike.
    const Distribution *distribution = forces.distribution();
    const std::size_t   n_owned2 = 2 * (distribution ? distribution->owned(n2 / 2) : n2 / 2);
    const auto          largest  = [distribution](const double value) {
      return distribution ? distribution->max_of(value) : value;
    };
    double b_max = 0.;
    for (std::size_t k = 0; k < n_owned2; ++k)
      if (!bc.fixed[k])
        b_max = std::max(b_max, std::abs(bc.body_force[k]));
    b_max = largest(b_max);
    require(b_max > 0., "dynamic relaxation needs a load: no traction acts on a free particle");

    RelaxationResult result;
    auto             residual = [&](std::vector<double> &total) {
      forces.evaluate(u, total);
      double r = 0.;
      for (std::size_t k = 0; k < n2; ++k)
        {
          total[k] = bc.fixed[k] ? 0. : total[k] + bc.body_force[k];
          if (k < n_owned2)
            r = std::max(r, std::abs(total[k]));
        }
      return largest(r) / b_max;
    };
    double r = residual(f);
    for (std::size_t k = 0; k < n2; ++k)
      v[k] = 0.5 * f[k] / Lambda; // v^{1/2}
    for (std::size_t it = 1; it <= max_iterations; ++it)
      {
        for (std::size_t k = 0; k < n2; ++k)
          u[k] += bc.fixed[k] ? 0. : v[k];
        std::swap(f, f_old);
        r = residual(f);
        result.iterations = it;
        result.residual   = r;
        if (progress && it % 1000 == 0)
          progress(it, r);
        if (r <= tolerance)
          return result;
        // Damping from the Rayleigh quotient of the diagonal local stiffness
        // K_kk = -(f^n - f^{n-1}) / (Lambda v^{n-1/2}).
        double num = 0., den = 0.;
        for (std::size_t k = 0; k < n_owned2; ++k)
          {
            if (bc.fixed[k])
              continue;
            den += u[k] * u[k];
            if (v[k] != 0.)
              num += u[k] * u[k] * (-(f[k] - f_old[k]) / (Lambda * v[k]));
          }
        if (distribution && distribution->sum)
          {
            std::vector<double> sums{num, den};
            distribution->sum(sums);
            num = sums[0], den = sums[1];
          }
        double c = (den > 0. && num > 0.) ? 2. * std::sqrt(num / den) : 0.;
        c        = std::min(c, 1.9);
        for (std::size_t k = 0; k < n2; ++k)
          v[k] = bc.fixed[k] ? 0. : ((2. - c) * v[k] + 2. * f[k] / Lambda) / (2. + c);
      }
    std::ostringstream message;
    message << "dynamic relaxation did not converge in " << max_iterations
            << " steps (residual " << r << " > " << tolerance
            << "): raise Time/Maximum relaxation steps or check the constraints";
    throw Error(message.str());
  }
} // namespace peridsif::dynamics
