#pragma once
/**
 * @file run_fem.h
 * The entry point of the FEM model for a case file: mesh with opened cracks,
 * the elastodynamic (or static) solve, the DSIF history fem_dsif.csv and the
 * fields for ParaView. Light header (no deal.II finite-element headers).
 */
#include <peridsif/base/parameters.h>
#include <peridsif/fem/fem_parameters.h>
#include <peridsif/fracture/q_domain.h>
#include <peridsif/fracture/tip_frame.h>
#include <peridsif/geometry/domain.h>
#include <peridsif/growth/crack_growth.h>

#include <cstddef>
#include <string>
#include <vector>

namespace peridsif::fem
{
  /// What the DSIF history holds (the lead maps coupling::DsifParameters onto it).
  struct DsifOutputOptions
  {
    /// The q-domains, evaluated at every tip, in output order.
    std::vector<fracture::QDomain> domains;
    /// a of K / (sigma_0 sqrt(pi a)) (m), > 0.
    double normalisation_length = 7.07e-3;
    /// sigma_0 of K / (sigma_0 sqrt(pi a)) (Pa), > 0.
    double reference_stress = 1e6;
    /// Time between two rows (s); 0 = every step.
    double output_interval = 0.;
    /// Significant digits of K, the tip position and speed in fem_dsif.csv, 1
    /// to 17 (17: every double exactly, as pd_dsif.csv, e.g. to compare runs to
    /// round-off; 10: the file as it always was); times always have 10.
    unsigned int significant_digits = 17;
  };

  /// What a run did.
  struct FemRunSummary
  {
    std::size_t  n_cells        = 0;
    std::size_t  n_dofs         = 0;
    unsigned int n_steps        = 0;  ///< 0 for a static solve
    double       time_step      = 0.; ///< s
    double       setup_seconds  = 0.; ///< wall time of meshing, assembly and factorisation
    double       seconds_per_step = 0.; ///< wall time per Newmark step (DSIF and output included)
    double       total_seconds  = 0.;
    double       solve_seconds  = 0.; ///< of which linear solves in the time loop
    /// interaction integrals and fem_dsif.csv, on a second thread beside the time loop
    double       dsif_seconds   = 0.;
    double       dsif_wait_seconds = 0.; ///< of the total: the time loop waiting for them
    double       field_seconds  = 0.; ///< the field files (.vtu), on a second thread beside the time loop
    std::size_t  n_ties         = 0;  ///< node pairs tied ahead of the running tips
    std::size_t  n_releases     = 0;  ///< of which released during the run
    double       tie_setup_seconds = 0.; ///< the ties' Schur complement and its factor
    double       release_seconds   = 0.; ///< releasing ties and ramping their forces
    double       tie_step_seconds  = 0.; ///< the ties' multipliers in the steps (second solve aside)
    /// Every release done: the node, its scheduled (exact) time and the time of the step that did it.
    struct Release
    {
      Point2 position;
      double release_time = 0., step_time = 0.;
    };
    std::vector<Release> releases;
    /// The largest drift of the energy balance (ElasticModel::Energy), NaN
    /// where it is not kept (running tips); beyond Output/Energy tolerance.
    double energy_balance = 0.;
    bool   energy_warning = false;
  };

  /// A node of a running path and when the tip passes it.
  struct NodeRelease
  {
    Point2 position;
    double arc_length   = 0.; ///< along the path from the initial tip (m)
    double release_time = 0.; ///< the exact time the tip reaches it (s), +inf if never
    double ramp_time    = 0.; ///< until the tip reaches the next node (s), +inf after the last
  };

  /**
   * The release schedule of the nodes at @p positions on @p path, ordered
   * along it: arc length = the path's arc length at the node's nearest point,
   * release_time = path.time_at(arc length) (the speed history's exact
   * inverse), ramp_time = the next node's release time minus this one's; for
   * the last node, the time to the sealed end of the meshed path at arc length
   * @p end_arc (< 0: none, +inf); +inf where the tip never gets there (held).
   * Nodes at the same arc length (round-off) share the next distinct node's time.
   */
  std::vector<NodeRelease> release_schedule(const growth::TipPath &path,
                                            const std::vector<Point2> &positions,
                                            double end_arc = -1.);

  /**
   * The default Newmark time step: @p courant_number x @p element_size /
   * (@p degree x c_d), c_d the dilatational wave speed of the plane condition.
   */
  double default_time_step(double courant_number, double element_size, unsigned int degree,
                           double dilatational_speed);

  /**
   * Throw peridsif::Error unless the support of @p domain about the tip of
   * @p frame lies inside the plate: 720 points on the outer boundary of the
   * support must be inside @p plate and no boundary vertex of the plate may lie
   * in the support.
   */
  void validate_q_domain(const geometry::Domain &plate, const fracture::TipFrame &frame,
                         const fracture::QDomain &domain);

  /**
   * Run the FEM model of @p case_parameters.
   *
   * The mesh is case_parameters.geometry's .geo (constants, crack groups) at
   * the sizes of @p fem (refinement radius 0: 1.25 x the largest q-domain
   * support radius). Loads: Loads/Tractions on their named edges times
   * Loads::time_factor(t); Loads/Clamped, Fixed x, Fixed y edges as Dirichlet
   * constraints (u = 0). Time/Analysis = dynamic: Newmark from rest to
   * Time/End time with n = ceil(end / dt) equal steps of end / n, dt =
   * fem.time_step (0: default_time_step()). quasi-static: one static solve
   * under time_factor(end time) (rigid body modes removed by point
   * constraints when no edge is constrained).
   *
   * Crack growth (@p growth, Mode = prescribed; dynamic analysis only): each
   * running tip's path, from the tip to where the tip is at the end time plus
   * four tip elements, is embedded in the mesh, refined along (tip element
   * size within the refinement radius) and opened; its node pairs are tied
   * (ElasticModel::set_ties()) and released at the exact time the tip reaches
   * them, the released force ramped down linearly until the tip reaches the
   * next node. The K of a running tip come from the q-domains about its
   * current position, with the tip's speed; a tip that has not moved (speed 0
   * and no advance) is evaluated exactly as a stationary one, so a zero speed
   * gives the stationary results bit for bit (no path is meshed when no tip
   * advances before the end time).
   *
   * Writes into @p output_directory (created): fem_dsif.csv with the header
   * `time,tip,domain,K_I,K_II,K_I_norm,K_II_norm,tip_x,tip_y,speed` (tip
   * position in m, its speed in m/s, 0 for a tip that does not move; tip: index in
   * Domain::tips() order; rows appended and flushed at every output time:
   * t = 0 and every @p dsif.output_interval), fem_fields_NNNN.vtu + fem_fields.pvd
   * (displacement, velocity, stress) at Output/Field interval (0: the end only;
   * none if Output/Write fields is false). Prints the DoFs, the steps and the
   * time per step to stdout.
   *
   * @throws peridsif::Error on invalid parameters, a crack gmsh cannot open, a
   *   q-domain that leaves the plate (about a running tip: anywhere on its way
   *   to its position at the end time), an unknown edge name, crack growth in
   *   a static analysis, a speed >= c_R, or a path that leaves the plate
   */
  /// Checkpoints of a dynamic FEM run, as solver::PdSolver::CheckpointOptions.
  struct FemCheckpointOptions
  {
    double      interval = 0.;    ///< simulated time between checkpoints (s); 0: none
    std::string case_fingerprint; ///< parameters::case_fingerprint() of the case
    bool        restart = false;  ///< continue from OUTPUT/checkpoint.bin
  };

  FemRunSummary run_fem(const parameters::Case &case_parameters, const FemParameters &fem,
                        const DsifOutputOptions &dsif, const std::string &output_directory,
                        const growth::CrackGrowthParameters &growth = growth::CrackGrowthParameters(),
                        const FemCheckpointOptions &checkpoint = FemCheckpointOptions());

  /**
   * run_fem() distributed over the processes of MPI_COMM_WORLD (MPI started;
   * run_fem() calls it when there is more than one process; on one process it
   * runs the distributed path too, for tests). Every process meshes the plate
   * (the same gmsh mesh, checked) into a parallel::shared::Triangulation
   * partitioned by METIS; the matrices and vectors are PETSc's, distributed by
   * the locally owned DoFs; the Newmark effective matrix is factorised once by
   * MUMPS (through PETSc, Cholesky) and each step is one distributed
   * back-substitution. The interaction integral's samples are taken where
   * their cells live, gathered to rank 0 and put in the order of the cells'
   * global (active cell) index, which is the order of the one-process run, so
   * K is summed in the same order on any number of processes: K differs
   * between process counts by the round-off of the solves only. Rank 0 writes
   * fem_dsif.csv and the fields (the whole mesh, gathered) and prints the
   * progress lines. Same files as run_fem().
   *
   * Running tips (crack growth): the ties of run_fem(), the same node pairs
   * in the same order (found on a serial copy of the mesh, in the one-process
   * DoF numbering), their Schur complement formed by MUMPS solves and the
   * multipliers computed on every process from the tied DoFs' values, in the
   * one-process order. Checkpoints: the file run_fem() writes (rank 0 writes
   * the state gathered in the one-process DoF order), so a run restarts on
   * any number of processes or without MPI, and a one-process checkpoint
   * restarts here.
   *
   * Solvers: direct and umfpack both mean MUMPS here; cg-amg is CG with
   * hypre's BoomerAMG (through PETSc) set up once, to the one-process
   * FEM/Solver tolerance, and peridsif::Error on every process if CG does
   * not converge.
   */
  FemRunSummary run_fem_distributed(const parameters::Case &case_parameters, const FemParameters &fem,
                                    const DsifOutputOptions &dsif, const std::string &output_directory,
                                    const growth::CrackGrowthParameters &growth = growth::CrackGrowthParameters(),
                                    const FemCheckpointOptions &checkpoint = FemCheckpointOptions());
} // namespace peridsif::fem
