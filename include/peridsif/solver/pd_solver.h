#pragma once
/**
 * @file pd_solver.h
 * The peridynamic model of one case, end to end (step-8 shape): geometry
 * from gmsh through deal.II, particles, bonds, loads, the stable time step,
 * then either explicit dynamics or dynamic relaxation, with fields written
 * as it goes.
 */
#include <peridsif/base/parameters.h>
#include <peridsif/bonds/bond_list.h>
#include <peridsif/dynamics/boundary_conditions.h>
#include <peridsif/dynamics/integrator.h>
#include <peridsif/geometry/domain.h>
#include <peridsif/growth/bond_cutting.h>
#include <peridsif/growth/bond_failure.h>
#include <peridsif/growth/crack_growth.h>
#include <peridsif/ospd/kernels.h>
#include <peridsif/parallel/communication.h>
#include <peridsif/restart/checkpoint.h>

#include <array>
#include <chrono>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace peridsif::solver
{
  class PdSolver
  {
  public:
    PdSolver(const parameters::Case &parameters, const std::string &output_directory);
    ~PdSolver();

    /**
     * Let cracks grow as @p growth says (call before setup()): the bonds
     * the running tips pass are cut at the exact times the tips reach them
     * (growth::BondCutter). Mode = none leaves the cracks stationary.
     */
    void set_crack_growth(const growth::CrackGrowthParameters &growth);

    /// Checkpoints of a dynamic run, and restarting from one.
    struct CheckpointOptions
    {
      /// Simulated time between checkpoints (s); 0: none.
      double interval = 0.;
      /// The case, as text (every parameter outside Output): a checkpoint
      /// of another case is refused.
      std::string case_fingerprint;
      /// Continue from the checkpoint in the output folder.
      bool restart = false;
    };
    /**
     * Write the complete state of the run (displacements, velocities,
     * accelerations, forces, the integrator's accounts, the cut bonds, the
     * output series and whatever on_checkpoint adds) atomically into
     * OUTPUT/checkpoint.bin every @p options.interval of simulated time and
     * at the end; with @p options.restart, continue from that file (call
     * before setup()). The checkpoint names the build, the case, the
     * particles, the bonds and the time step, and is refused when any of
     * them differs. A restarted run computes the same numbers, bit for bit,
     * as one that ran through.
     */
    void set_checkpointing(const CheckpointOptions &options);
    bool restarting() const { return m_checkpoint.restart; }
    /// Extra records of a checkpoint (e.g. the DSIF output's), written after
    /// the solver's own and read back in the same order by on_restart.
    std::function<void(restart::Writer &)> on_checkpoint;
    std::function<void(restart::Reader &)> on_restart;

    /// Geometry, particles, bonds, loads and time step.
    void setup();
    /// setup() if needed, then the analysis of Time/Analysis.
    void run();

    /// Called at time 0 and after every step of a dynamic run (once at the
    /// end of a quasi-static one), e.g. to extract stress intensity factors.
    std::function<void(const dynamics::State &)> on_step;
    /// Spontaneous fracture: called at every field output time (Output/Field
    /// interval, and the end), whether fields are written or not, e.g. to
    /// track the tips.
    std::function<void(const dynamics::State &)> on_crack_output;
    /// Spontaneous fracture: per local particle, the fraction of its bonds
    /// broken during the run (0 otherwise).
    std::vector<double> new_damage() const;
    /// @p values (@p components per local particle) of the whole plate in
    /// global-id order on rank 0 (empty elsewhere); @p values itself on one
    /// process. Collective.
    std::vector<double> gather_owned(const std::vector<double> &values,
                                     unsigned int               components) const;
    /// Spontaneous fracture: the time at which this process broke its first
    /// bond (s; -1 while none).
    double first_break_time() const { return m_first_break; }
    /// The same over every process (collective).
    double first_break_global() const;
    /// The bond failure of spontaneous fracture (null otherwise).
    const growth::BondFailure *bond_failure() const { return m_failure.get(); }
    growth::BondFailure       *bond_failure() { return m_failure.get(); }

    const geometry::Domain             &domain() const { return m_domain; }
    /// The particles of this process (distributed: its owned ones, then
    /// its ghosts; see local_particles()).
    const std::vector<double>          &positions() const { return m_positions; }
    const std::vector<double>          &volumes() const { return m_volumes; }
    /// A distributed run (MPI active): the piece of the plate this process
    /// owns, its ghosts and their halo; null on one process without MPI.
    const parallel::LocalParticles     *local_particles() const { return m_local.get(); }
    /// The particles over all processes.
    std::size_t n_particles_global() const { return m_local ? m_local->n_global : m_volumes.size(); }
    /// The bonds over all processes.
    std::size_t n_bonds_global() const { return m_n_bonds_global; }
    const bonds::BondList              &bonds() const { return m_bonds; }
    const dynamics::State              &state() const { return m_state; }
    const dynamics::BoundaryConditions &boundary_conditions() const { return m_bc; }
    ospd::ForceEvaluator               &forces() { return *m_forces; }
    const ospd::Material               &material() const { return m_material; }
    /// The prescribed growth (null for stationary cracks).
    std::shared_ptr<const growth::PrescribedGrowth> growth() const { return m_growth; }
    /// The bond cutter of the prescribed growth (null for stationary cracks).
    const growth::BondCutter *bond_cutter() const { return m_cutter.get(); }
    /// The particle spacing d and the horizon delta (m).
    double spacing() const { return m_parameters.peridynamics.particle_spacing; }
    double horizon() const { return m_parameters.peridynamics.horizon(); }
    /// Time/End time (s).
    double      end_time() const { return m_parameters.time.end_time; }
    double      time_step() const { return m_time_step; }
    double      critical_time_step() const { return m_critical_time_step; }
    std::size_t n_steps() const { return m_n_steps; }
    /// The last dynamic run's time-stepping loop (s): every step with its
    /// boundary conditions, the on_step callbacks (the DSIF) and field
    /// output, set-up and the final output aside; and the callbacks' share.
    double loop_seconds() const { return m_loop_seconds; }
    double callback_seconds() const { return m_callback_seconds; }
    /// The largest drift of the energy balance of the run so far
    /// (dynamics::Energy::balance_error(), signed), and whether it went
    /// beyond Output/Energy tolerance.
    double worst_energy_balance() const { return m_worst_balance; }
    bool   energy_balance_exceeded() const { return m_balance_warned; }
    /// The energies at the end of a dynamic run (kinetic, strain, work of the
    /// loads, dissipated by cut bonds).
    const dynamics::Energy &final_energy() const { return m_final_energy; }
    /// The energies of the current state while a dynamic run steps (from
    /// its on_step hook; collective in a distributed run), final_energy()
    /// otherwise.
    dynamics::Energy energy_now() const;

  private:
    void setup_geometry();
    void setup_particles();
    void setup_bonds();
    void setup_loads();
    void choose_time_step();
    /// The reach of a bond: delta, plus d/2 with partial volumes (m).
    double bond_reach() const;
    void run_dynamic();
    void run_quasi_static();
    void output_results();
    void log(const std::string &line) const;
    /// The particles, bonds and time step as checkpoint records (written, or
    /// compared with @p reader's).
    void fingerprint(restart::Writer *writer, restart::Reader *reader) const;
    void write_checkpoint(const dynamics::CentralDifference &integrator) const;
    /// The file of write_checkpoint(), from the whole plate's state (rank 0).
    void commit_checkpoint(const dynamics::CentralDifference          &integrator,
                           std::chrono::steady_clock::time_point       start,
                           const std::vector<double>                  &displacement,
                           const std::vector<double>                  &velocity,
                           const std::vector<double>                  &acceleration,
                           const std::vector<double>                  &force,
                           std::uint64_t                               n_cut,
                           const std::vector<double>                  &m_sums) const;
    void read_checkpoint(dynamics::CentralDifference &integrator);
    /// Distributed: the hash of @p values (components per owned particle)
    /// over the whole plate in global-id order, the same on every process.
    std::uint64_t global_hash(const std::vector<double> &values, unsigned int components) const;
    /// Distributed: this process's entries (owned; ghosts 0) of an array of the whole plate.
    std::vector<double> owned_part(const std::vector<double> &all, unsigned int components) const;
    /// The sum and the sum of squares of the weighted volumes, over the
    /// whole plate in global-id order (the same on every process).
    std::vector<double> weighted_volume_sums() const;
    /// Write @p sums as checkpoint record @p name, or compare them with the
    /// stored ones to round-off (peridsif::Error naming @p what otherwise).
    void check_sums(restart::Writer *writer, restart::Reader *reader, const std::string &name,
                    const std::vector<double> &sums, const std::string &what) const;
    /**
     * Before a change of the bonds in a step (cut or broken, in the
     * integrator's before_forces, with u_{n+1} and v_{n+1/2} in the state):
     * the half sum m and the half difference h of the two steps'
     * displacements (collective in a distributed run). step_energy() is then
     * Q(m) - Q(h) = 1/2 u_n.K u_{n+1} over @p particles' strain energy Q: the
     * energy a change K -> K' takes out of the central-difference invariant
     * (1/2 rho v_{n-1/2}.v_{n+1/2} + 1/2 u_n.K_n u_n) is its difference before
     * and after. 1/2 u_{n+1}.(K - K') u_{n+1} misses by O(dt) per change
     * (measured on the glass plate: a balance drift of 2.6 % of the energy
     * put in at safety factor 0.7, 0.8 % at 0.35, 0.4 % at 0.175).
     */
    void   prepare_step_halves(double dt);
    double step_energy(const std::vector<std::uint32_t> &particles) const;
    /// The bonds the running crack has cut, over all processes.
    std::uint64_t cut_bonds_global() const;

    parameters::Case                      m_parameters;
    std::string                           m_output_directory;
    bool                                  m_set_up = false;
    geometry::Domain                      m_domain;
    std::vector<double>                   m_positions; // interleaved x y
    std::vector<double>                   m_volumes;
    std::unique_ptr<parallel::LocalParticles> m_local;
    std::unique_ptr<parallel::Gather>         m_all_owned; // every owned particle, to rank 0
    std::uint64_t                             m_positions_hash = 0, m_volumes_hash = 0;
    std::size_t                           m_n_bonds_global = 0;
    bonds::BondList                       m_bonds;
    ospd::Material                        m_material;
    std::unique_ptr<ospd::ForceEvaluator> m_forces;
    growth::CrackGrowthParameters         m_growth_parameters;
    std::shared_ptr<const growth::PrescribedGrowth> m_growth;
    std::unique_ptr<growth::BondCutter>   m_cutter;
    std::unique_ptr<growth::BondFailure>  m_failure;
    std::vector<double>                   m_mid, m_half; // scratch of the broken bonds' energy
    double                                m_first_break = -1.; // time of the first break (s)
    mutable double                        m_first_break_all = -1.; // over the processes, at a checkpoint
    mutable std::vector<double>           m_broken_record; // of a checkpoint, the whole plate
    double                                m_cut_seconds = 0.;
    dynamics::BoundaryConditions          m_bc;
    dynamics::State                       m_state;
    double                                m_max_eigenvalue     = 0.;
    double                                m_critical_time_step = 0.;
    double                                m_time_step          = 0.;
    std::size_t                           m_n_steps            = 0;
    double                                m_setup_seconds      = 0.;
    /// The set-up's stages (s): plate, particles, bonds, loads, stable step.
    std::array<double, 5>                 m_stage_seconds{};
    double                                m_loop_seconds       = 0.;
    double                                m_callback_seconds   = 0.;
    CheckpointOptions                     m_checkpoint;
    std::vector<double>                   m_setup_weighted_volume_sums;
    double                                m_next_checkpoint            = 0.;
    /// The worst energy balance error seen (Energy::balance_error()), and
    /// whether it was logged as above Output/Energy tolerance.
    double                                m_worst_balance  = 0.;
    bool                                  m_balance_warned = false;
    dynamics::Energy                      m_final_energy;
    /// The time stepping of run_dynamic() while it runs (energy_now()).
    const dynamics::CentralDifference    *m_integrator = nullptr;
    struct Output;
    std::unique_ptr<Output> m_output;
  };
} // namespace peridsif::solver
