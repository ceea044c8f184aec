#pragma once
/**
 * @file elastic_model.h
 * The deal.II elastodynamic model of a cracked plate (step-8 shape):
 * FE_Q(degree)^2 displacements, plane strain or plane stress, consistent
 * mass, Newmark average acceleration (beta = 1/4, gamma = 1/2) with a fixed
 * step (the effective matrix M + beta dt^2 K factorised once), tractions on
 * boundary ids times a load factor, Dirichlet constraints on boundary ids,
 * and a static solve. Stress intensity factors come from
 * fracture::interaction_integral() fed with the fields at quadrature points.
 *
 * This header includes deal.II finite-element headers: only the fem module
 * and its test include it.
 */
#include <peridsif/restart/checkpoint.h>
#include <peridsif/base/point.h>
#include <peridsif/fracture/elastic_constants.h>
#include <peridsif/fracture/interaction_integral.h>
#include <peridsif/fracture/q_domain.h>
#include <peridsif/fracture/tip_frame.h>

#include <deal.II/dofs/dof_handler.h>
#include <deal.II/fe/fe_system.h>
#include <deal.II/fe/mapping_q.h>
#include <deal.II/grid/tria.h>
#include <deal.II/lac/affine_constraints.h>
#include <deal.II/lac/sparse_direct.h>
#include <deal.II/lac/sparse_matrix.h>
#include <deal.II/lac/sparsity_pattern.h>
#include <deal.II/lac/vector.h>

#include <array>
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

namespace peridsif::fem
{
  namespace internal
  {
    struct AmgSolver;
    class CholeskySolver;
  }

  /**
   * Linear elastic (dynamic or static) model on a fixed 2D triangulation.
   *
   * Use: construct, add loads and constraints, setup_system(),
   * assemble_system(), then either solve_static() or run() (or
   * initialise_dynamics() + do_timestep()). SIFs at the current state by
   * interaction_integral().
   */
  template <int dim>
  class ElasticModel
  {
  public:
    /// A prescribed boundary displacement u(x) (m); empty = zero.
    using BoundaryDisplacement = std::function<Point2(const Point2 &point)>;

    /**
     * @param[in] triangulation the mesh (kept by reference; must outlive the model)
     * @param[in] material E, nu and the plane condition
     * @param[in] density rho (kg/m^3), > 0
     * @param[in] degree polynomial degree of FE_Q, 1 or 2
     * @param[in] solver "direct" (sparse Cholesky, CHOLMOD), "umfpack" (deal.II's
     *   SparseDirectUMFPACK, LU) or "cg-amg" (CG + Trilinos ML)
     * @param[in] solver_tolerance relative residual of cg-amg
     * @throws peridsif::Error on a degree other than 1 or 2, a bad density or solver
     */
    ElasticModel(const dealii::Triangulation<dim> &triangulation,
                 const fracture::ElasticConstants &material, double density, unsigned int degree,
                 const std::string &solver = "direct", double solver_tolerance = 1e-10);
    ~ElasticModel();

    /// A traction @p traction (Pa), times the load factor, on the faces with @p boundary_id.
    void add_traction(dealii::types::boundary_id boundary_id, const Point2 &traction);
    /**
     * Constrain the x and/or y displacement on the faces with @p boundary_id to
     * @p displacement (zero if empty). The function is evaluated at each
     * support point moved by 1e-9 of the way towards its cell's centre, so that
     * a point on a crack lip (the two lips share coordinates) is evaluated on
     * its own side.
     */
    void add_dirichlet(dealii::types::boundary_id boundary_id, bool constrain_x, bool constrain_y,
                       const BoundaryDisplacement &displacement = BoundaryDisplacement());
    /**
     * For a static solve without Dirichlet boundaries: remove the rigid body
     * modes by three point constraints (both components at the support point
     * nearest the lower-left corner of the bounding box, the transverse
     * component at the point farthest from it). The loads must then be
     * self-equilibrated (checked by solve_static()).
     */
    void constrain_rigid_body_modes();
    /**
     * The DoFs that constrain_rigid_body_modes() fixes (after setup_system()):
     * both components of the node nearest the lower-left corner of the
     * bounding box, the transverse one of the node farthest from it. Also for
     * the distributed model, which fixes the same nodes.
     */
    std::vector<dealii::types::global_dof_index> rigid_body_dofs() const;
    /**
     * @throws peridsif::Error unless the tractions are self-equilibrated (zero
     *   net force and moment, to 1e-9 of the sum of |nodal force|); after
     *   setup_system(). solve_static() checks it with constrain_rigid_body_modes().
     */
    void check_self_equilibrated() const;

    /// Distribute DoFs, build the constraints and the sparsity pattern.
    void setup_system();
    /// Assemble the stiffness K, the consistent mass M and the unit load vector f.
    void assemble_system();

    /**
     * Solve K u = load_factor f with the constraints (velocity and acceleration
     * are set to zero).
     * @throws peridsif::Error if the rigid body modes were removed by
     *   constrain_rigid_body_modes() and the loads are not self-equilibrated
     */
    void solve_static(double load_factor = 1.);

    /**
     * Start a dynamic run from rest (u = v = 0 at t = 0) with the load
     * factor @p initial_load_factor at t = 0: a_0 = M^-1 (g(0) f). Factorise
     * the effective matrix M + dt^2/4 K.
     * @throws peridsif::Error if @p time_step <= 0 or a Dirichlet value is nonzero
     */
    void initialise_dynamics(double time_step, double initial_load_factor);
    /**
     * One Newmark step to t + dt with the load factor @p load_factor at the
     * new time: (M + dt^2/4 K) a_{n+1} = g_{n+1} f - K (u_n + dt v_n + dt^2/4 a_n),
     * u_{n+1} = u_n + dt v_n + dt^2/4 (a_n + a_{n+1}), v_{n+1} = v_n + dt/2 (a_n + a_{n+1}).
     */
    void do_timestep(double load_factor);
    /**
     * The time loop: initialise_dynamics(time_step, load_factor(0)), then
     * steps until @p end_time (the last step ends within dt/1000 of it), calling
     * @p observer(step, time) after the initialisation (step 0) and each step.
     */
    void run(double end_time, double time_step, const std::function<double(double)> &load_factor,
             const std::function<void(unsigned int, double)> &observer);

    /// A node on each lip of an opened path at one support point: its x and y DoFs.
    struct NodePair
    {
      Point2                                          position;
      std::array<dealii::types::global_dof_index, 2> first, second;
    };
    /**
     * The pairs of coincident support points on the faces with @p boundary_id
     * (the two lips of an opened path), in no particular order; points where
     * the lips meet (a single node) are left out. After setup_system().
     */
    std::vector<NodePair> node_pairs(dealii::types::boundary_id boundary_id) const;

    /**
     * A tie between the two nodes of a pair: u_first = u_second while
     * t < release_time; at the first step that reaches release_time the tie
     * is released and the force it carried in its last tied step is applied
     * to both nodes (equal and opposite), ramped down linearly to zero over
     * ramp_time (+inf: held).
     *
     * This is the classical nodal-force release with a linear decay (as used
     * by Keegstra, 1976, and by Kobayashi and co-workers in the 1970s): the
     * released node's force goes from its tied value to zero while the tip
     * moves on to the next node, so the crack opens gradually instead of
     * node by node in one step (which radiates a stress pulse at every node).
     * Chosen because the issue asks for it and it is the reference scheme;
     * K still oscillates at the node-passage period (measured in test_fem's
     * case 5). Rydholm, Fredriksson and Nilsson (1978) proposed a non-linear
     * decay, derived from the near-tip fields, that reduces that oscillation:
     * a candidate if it matters.
     */
    struct Tie
    {
      NodePair nodes;
      double   release_time = std::numeric_limits<double>::infinity(); ///< s
      double   ramp_time    = 0.;                                       ///< s
    };
    /// A release as done: the tie's release_time and the time of the step that released it.
    struct Release
    {
      double release_time = 0.;
      double step_time    = 0.;
      Point2 position;
    };
    /**
     * Tie node pairs before initialise_dynamics() (dynamic runs only).
     *
     * The ties are Lagrange multipliers on the effective system, which is
     * that of the fully opened mesh and stays factorised once: with B the
     * rows u_first - u_second of the tied pairs and A = M + dt^2/4 K,
     *   A a + B^T lambda = r,  B (u* + dt^2/4 a) = 0,
     * solved with the Schur complement S = B A^-1 B^T (dense, m x m, m = 2 x
     * the number of ties, formed once by m back-substitutions and Cholesky
     * factorised once): a0 = A^-1 r, lambda = S_CC^-1 (B_C a0 + B_C u* / (dt^2/4)),
     * a = A^-1 (r - B_C^T lambda), C the ties still in force. The ties are
     * ordered by decreasing release time, so C is always a leading block of
     * S and its Cholesky factor the leading block of S's: a release costs no
     * factorisation at all (one more back-substitution per step while ties
     * remain, and O(m^2) for the multipliers).
     *
     * @throws peridsif::Error if a tied DoF is constrained, a DoF is tied twice,
     *   or the model is not set up
     */
    void set_ties(std::vector<Tie> ties);
    /// The releases done so far, in order.
    const std::vector<Release> &releases() const { return release_log; }
    /// The ties still in force.
    std::size_t n_active_ties() const { return n_active; }
    /// Wall time of the ties' set-up: S by back-substitutions and its Cholesky factor (s).
    double tie_setup_seconds() const { return tie_setup_time; }
    /// Wall time spent releasing ties and ramping the released forces (s).
    double release_seconds() const { return release_time_spent; }
    /// Wall time of the ties in the steps: the second back-substitution and the multipliers (s).
    double tie_step_seconds() const { return tie_step_time; }

    /// Current time (s).
    double time() const { return current_time; }
    /// The Newmark time step (s), 0 before initialise_dynamics().
    double time_step() const { return dt; }
    /// Number of degrees of freedom.
    dealii::types::global_dof_index n_dofs() const { return dof_handler.n_dofs(); }
    /// Whether the model has a velocity/acceleration state (after initialise_dynamics()).
    bool is_dynamic() const { return dynamic; }

    /**
     * The actual fields at quadrature points covering the support of @p domain
     * about @p frame: every cell that meets the support; cells that a kink of
     * q may cut (r = r1, r2 or a rectangle side), and the cell at the tip (where
     * the auxiliary gradient is singular), get an iterated Gauss rule (4 x 4
     * sub-cells of QGauss(degree + 1)), the others QGauss(degree + 2). grad u from the FE solution, stress = C : eps from
     * the material (the same Hooke law as the auxiliary fields), acceleration
     * and density when the model is dynamic.
     * @throws peridsif::Error if the tip lies in no cell of the mesh
     */
    fracture::Samples samples(const fracture::TipFrame &frame, const fracture::QDomain &domain) const;
    /**
     * As samples(frame, domain), for the given fields instead of the model's
     * current state (e.g. a snapshot evaluated on another thread while the
     * model steps on: the method only reads the DoFHandler and the arguments).
     * @param[in] displacement_field nodal displacements (n_dofs())
     * @param[in] acceleration_field nodal accelerations, or nullptr for a static field
     */
    /// @param[in] velocity_field nodal velocities, or nullptr: then Samples::velocity and
    ///   Samples::velocity_gradient stay empty (a stationary tip does not need them)
    fracture::Samples samples(const fracture::TipFrame &frame, const fracture::QDomain &domain,
                              const dealii::Vector<double> &displacement_field,
                              const dealii::Vector<double> *acceleration_field,
                              const dealii::Vector<double> *velocity_field = nullptr) const;
    /**
     * fracture::interaction_integral() over samples(frame, domain,
     * displacement_field, acceleration_field, velocity_field) for a tip
     * moving at @p tip_speed (m/s) along the frame's x axis, with the near-tip
     * exclusion radius @p near_tip_exclusion (m) of its q dA terms; 0 = a stationary
     * tip (then the velocity field is not sampled: the result is that of the
     * stationary integral, bit for bit). A stationary tip's integral is
     * folded, on first use, with the shape functions into a linear form of
     * the nodal displacements and accelerations (fracture::
     * interaction_integral_coefficients()), kept for the frame and domain:
     * later calls cost two dot products over the DoFs of the sampled cells,
     * and agree with fracture::interaction_integral() over the samples to
     * round-off (the same products summed in another order). A moving tip's
     * is made anew at every call.
     */
    fracture::SifPair interaction_integral(const fracture::TipFrame &frame,
                                           const fracture::QDomain  &domain,
                                           const dealii::Vector<double> &displacement_field,
                                           const dealii::Vector<double> *acceleration_field,
                                           fracture::InteractionIntegralTerms *terms = nullptr,
                                           const dealii::Vector<double> *velocity_field = nullptr,
                                           double tip_speed = 0.,
                                           double near_tip_exclusion = 0.) const;
    /// interaction_integral(frame, domain, displacement(), the acceleration if dynamic, terms).
    fracture::SifPair interaction_integral(const fracture::TipFrame &frame,
                                           const fracture::QDomain  &domain,
                                           fracture::InteractionIntegralTerms *terms = nullptr) const;

    /// The displacement at @p point (m), from the cell that contains it.
    Point2 displacement_at(const Point2 &point) const;

    /**
     * Write displacement, velocity and stress (sigma_xx, sigma_xy, sigma_yy,
     * von Mises) to @p file_name (.vtu).
     */
    void output_results(const std::string &file_name) const;
    /// As output_results(file_name), for the given fields instead of the model's current
    /// state (a snapshot written on another thread while the model steps on).
    void output_results(const std::string &file_name, const dealii::Vector<double> &displacement_field,
                        const dealii::Vector<double> &velocity_field) const;

    /// Wall time spent factorising (direct) or building the AMG preconditioner (s).
    double factorisation_seconds() const { return factorisation_time; }
    /// Wall time spent in back-substitutions or CG iterations (s).
    double solve_seconds() const { return solve_time; }

    /**
     * The state of a dynamic run (after initialise_dynamics() and set_ties():
     * displacement, velocity, acceleration, time, the ties in force, their
     * multipliers and the released forces still ramping) as checkpoint
     * records, with the model's fingerprint (DoFs, ties, time step, a hash
     * of the stiffness and mass matrices and of the load);
     * load_dynamic_state() checks the fingerprint and puts the state back, so
     * that the next steps are those of the run that wrote it, bit for bit.
     */
    void save_dynamic_state(restart::Writer &writer) const;

    /**
     * The hashes of the fingerprint of save_dynamic_state(): of the stiffness
     * and mass matrices (every stored entry in order) and of the load vector.
     * After assemble_system(); a distributed run writes them into its
     * checkpoints from a one-process model of the same mesh.
     */
    std::array<std::uint64_t, 2> system_hashes() const;

    /// Energies of a dynamic run (J per m of thickness).
    struct Energy
    {
      double kinetic       = 0.; ///< 1/2 v.M v
      double strain        = 0.; ///< 1/2 u.K u
      double external_work = 0.; ///< of the loads since t = 0, trapezoidal in the load factor
      /// (kinetic + strain - work) / |work|: Newmark's average acceleration
      /// conserves kinetic + strain - work exactly for the linear model
      /// without ties, so this is round-off (and the initial CG solve's
      /// tolerance) while the run is sound; 0 while no work was done.
      double balance_error() const
      {
        return external_work != 0. ? (kinetic + strain - external_work) / std::abs(external_work) : 0.;
      }
    };
    Energy energy() const;
    void load_dynamic_state(restart::Reader &reader);

    const dealii::Vector<double> &displacement() const { return solution; }
    const dealii::Vector<double> &velocity() const { return velocity_vector; }
    const dealii::Vector<double> &acceleration() const { return acceleration_vector; }
    const dealii::DoFHandler<dim> &get_dof_handler() const { return dof_handler; }

  private:
    struct Traction
    {
      dealii::types::boundary_id id;
      Point2                     value;
    };
    struct Dirichlet
    {
      dealii::types::boundary_id id;
      bool                       x, y;
      BoundaryDisplacement       displacement;
    };

    void setup_constraints();

    /// The interaction integral of a stationary tip as a linear form of the nodal fields.
    struct StationaryIntegral;
    /**
     * The StationaryIntegral of @p frame and @p domain (validated): made on
     * first use and kept until setup_system() (the sample points, their
     * weights and shape functions, q and the auxiliary fields do not change
     * while the model steps). Safe to call from several threads.
     * @throws peridsif::Error if the tip lies in no cell of the mesh
     */
    std::shared_ptr<const StationaryIntegral> stationary_integral(const fracture::TipFrame &frame,
                                                                  const fracture::QDomain &domain) const;
    mutable std::mutex                                             stationary_mutex;
    mutable std::vector<std::shared_ptr<const StationaryIntegral>> stationary_integrals;
    /// Factorise (direct, umfpack) or build the AMG preconditioner of (cg-amg)
    /// @p matrix, unless it is the matrix factorised last.
    void factorise(const dealii::SparseMatrix<double> &matrix);
    /// Solve @p matrix @p x = @p b with the chosen solver (factorising first if needed).
    void solve_linear(const dealii::SparseMatrix<double> &matrix, dealii::Vector<double> &x,
                      const dealii::Vector<double> &b);

    const dealii::Triangulation<dim> &triangulation;
    fracture::ElasticConstants        material;
    double                            density;
    unsigned int                      degree;
    std::string                       solver;
    double                            solver_tolerance;

    dealii::FESystem<dim>     fe;
    dealii::MappingQ<dim>     mapping;
    dealii::DoFHandler<dim>   dof_handler;
    dealii::AffineConstraints<double> constraints;

    std::vector<Traction>  tractions;
    std::vector<Dirichlet> dirichlet;
    bool                   rigid_body_constraints = false;

    dealii::SparsityPattern      sparsity_pattern;
    dealii::SparseMatrix<double> stiffness_matrix;
    dealii::SparseMatrix<double> mass_matrix;
    dealii::SparseMatrix<double> effective_matrix;
    dealii::Vector<double>       unit_load;
    /// K applied to the prescribed (inhomogeneous) boundary values, moved to the rhs.
    dealii::Vector<double>       lifting;
    bool                         assembled = false;

    dealii::SparseDirectUMFPACK          direct_solver;
    std::unique_ptr<internal::AmgSolver>      amg_solver;
    std::unique_ptr<internal::CholeskySolver> cholesky_solver;
    const dealii::SparseMatrix<double>  *factorised = nullptr;

    dealii::Vector<double> solution;
    dealii::Vector<double> velocity_vector;
    dealii::Vector<double> acceleration_vector;
    dealii::Vector<double> predictor, rhs; // work vectors of do_timestep()
    double                 current_time = 0.;
    double                 dt           = 0.;
    double                 external_work     = 0.; ///< see Energy
    double                 last_load_factor  = 0.; ///< of the last step (or t = 0)
    bool                   dynamic      = false;
    double                 factorisation_time = 0.;
    double                 solve_time         = 0.;

    // Ties (set_ties()): ordered by decreasing release time, 2 rows each (x, y).
    std::vector<Tie>     ties;
    std::size_t          n_active = 0;        ///< ties[0, n_active) in force
    std::vector<double>  schur_factor;        ///< lower Cholesky factor of S, row-major, m x m
    std::vector<double>  multipliers, work;   ///< lambda of the last step (m), work (m)
    dealii::Vector<double> tied_rhs;          ///< r - B_C^T lambda
    /// Released ties still ramping: index into ties and the force at release (x, y).
    struct RampingForce
    {
      std::size_t tie;
      double      force_x, force_y;
    };
    std::vector<RampingForce> ramping;
    std::vector<Release>      release_log;
    double                    tie_setup_time = 0., release_time_spent = 0., tie_step_time = 0.;
    void setup_ties();
    void do_tied_timestep(double load_factor);
    void do_untied_timestep(double load_factor);
    /// The fingerprint records of save/load_dynamic_state().
    void fingerprint(restart::Writer *writer, restart::Reader *reader) const;
  };
} // namespace peridsif::fem
