/**
 * @file elastic_model.cc
 * ElasticModel<dim> (assembly, Newmark, static solve, quadrature-point
 * samples for the interaction integral, output) and run_fem().
 */
#include <peridsif/base/exceptions.h>
#include <peridsif/fem/elastic_model.h>
#include <peridsif/fem/fem_mesh.h>
#include <peridsif/fem/run_fem.h>
#include <peridsif/fracture/analytic.h>

#include "fem_internal.h"
#include "ldl_solve.h"

#include <deal.II/base/mpi.h>
#include <deal.II/base/quadrature_lib.h>
#include <deal.II/base/timer.h>
#include <deal.II/dofs/dof_tools.h>
#include <deal.II/fe/fe_q.h>
#include <deal.II/fe/fe_values.h>
#include <deal.II/grid/grid_tools.h>
#include <deal.II/lac/dynamic_sparsity_pattern.h>
#include <deal.II/lac/precondition.h>
#include <deal.II/lac/solver_cg.h>
#include <deal.II/lac/solver_control.h>
#include <deal.II/lac/trilinos_precondition.h>
#include <deal.II/lac/trilinos_sparse_matrix.h>
#include <deal.II/numerics/data_out.h>
#include <deal.II/numerics/data_postprocessor.h>

#include <cholmod.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <future>
#include <iomanip>
#include <iostream>
#include <limits>
#include <map>
#include <sstream>

namespace peridsif::fem
{
  namespace internal
  {
    /// CG preconditioned by Trilinos ML on a copy of the matrix.
    struct AmgSolver
    {
      dealii::TrilinosWrappers::SparseMatrix     matrix;
      dealii::TrilinosWrappers::PreconditionAMG preconditioner;
    };

    /**
     * Sparse Cholesky factorisation (CHOLMOD of SuiteSparse, on deal.II's
     * link line with UMFPACK) of a symmetric positive definite deal.II
     * SparseMatrix, and repeated solves without allocation (solve2 reuses its
     * work arrays). Faster than UMFPACK's LU for these matrices: half the
     * factor, and no iterative refinement in each solve.
     *
     * A dynamic run factorises once and back-substitutes at every step, and
     * those solves are most of its time (the L-plate: 80 %). They are
     * memory-bound, so the factor is the simplicial LDL^T of CHOLMOD's
     * nested dissection (NESDIS) ordering: 13 % fewer entries than the
     * supernodal LL^T of its default AMD ordering (6.0 against 6.9 million on
     * the L-plate's 86186 DoFs), and no calls into the reference BLAS, which
     * the supernodal solve spends its time in: a third less time per solve.
     * The solves themselves are LdlSolve's (ldl_solve.h): the factor's
     * independent subtrees on two threads, 1.5 times faster than CHOLMOD's
     * one-thread solve on the L-plate and cases 1 and 5.
     */
    class CholeskySolver
    {
    public:
      CholeskySolver() { cholmod_start(&common); }
      ~CholeskySolver()
      {
        release();
        cholmod_finish(&common);
      }
      CholeskySolver(const CholeskySolver &)            = delete;
      CholeskySolver &operator=(const CholeskySolver &) = delete;

      void factorise(const dealii::SparseMatrix<double> &matrix)
      {
        release();
        const std::size_t n = matrix.m();
        // CSR row r, columns c >= r == CSC column r, rows c >= r: the lower triangle.
        std::size_t nnz = 0;
        for (std::size_t r = 0; r < n; ++r)
          for (auto it = matrix.begin(r); it != matrix.end(r); ++it)
            if (it->column() >= r && (it->value() != 0. || it->column() == r))
              ++nnz;
        cholmod_sparse *a = cholmod_allocate_sparse(n, n, nnz, 1, 1, -1, CHOLMOD_REAL, &common);
        require(a != nullptr, "CHOLMOD could not allocate the FEM matrix");
        auto *pointers = static_cast<int *>(a->p);
        auto *rows     = static_cast<int *>(a->i);
        auto *values   = static_cast<double *>(a->x);
        std::vector<std::pair<int, double>> column;
        std::size_t                         k = 0;
        for (std::size_t r = 0; r < n; ++r)
          {
            pointers[r] = static_cast<int>(k);
            column.clear();
            for (auto it = matrix.begin(r); it != matrix.end(r); ++it)
              if (it->column() >= r && (it->value() != 0. || it->column() == r))
                column.emplace_back(static_cast<int>(it->column()), it->value());
            std::sort(column.begin(), column.end());
            for (const auto &[row, value] : column)
              {
                rows[k]   = row;
                values[k] = value;
                ++k;
              }
          }
        pointers[n] = static_cast<int>(k);
        // one ordering, nested dissection; a simplicial factor (see above)
        common.nmethods           = 1;
        common.method[0].ordering = CHOLMOD_NESDIS;
        common.supernodal         = CHOLMOD_SIMPLICIAL;
        factor                    = cholmod_analyze(a, &common);
        const bool analysed = factor != nullptr;
        if (analysed)
          cholmod_factorize(a, factor, &common);
        cholmod_free_sparse(&a, &common);
        require(analysed && common.status == CHOLMOD_OK,
                "CHOLMOD could not factorise the FEM matrix (status " +
                  std::to_string(common.status) +
                  "; not positive definite: is the plate free to move in a static solve?)");
        // the solves on two threads (ldl_solve.h), from a copy of the factor
        require(!factor->is_super && !factor->is_ll && factor->itype == CHOLMOD_INT &&
                  factor->xtype == CHOLMOD_REAL,
                "CHOLMOD did not give a simplicial LDL^T factor");
        ldl = std::make_unique<LdlSolve>(n, static_cast<const int *>(factor->p),
                                         static_cast<const int *>(factor->i),
                                         static_cast<const int *>(factor->nz),
                                         static_cast<const double *>(factor->x),
                                         static_cast<const int *>(factor->Perm));
        cholmod_free_factor(&factor, &common);
      }

      void solve(dealii::Vector<double> &vector)
      {
        require(ldl && vector.size() > 0, "the FEM system is not factorised");
        ldl->solve(&vector[0]);
      }

    private:
      void release()
      {
        if (factor)
          cholmod_free_factor(&factor, &common);
        ldl.reset();
      }

      cholmod_common            common;
      cholmod_factor           *factor = nullptr;
      std::unique_ptr<LdlSolve> ldl;
    };

    /// Trilinos (Epetra on MPI_COMM_SELF) needs MPI; start it once if the program did not.
    void ensure_mpi()
    {
      if (dealii::Utilities::MPI::job_supports_mpi())
        return;
      static int                                     argc = 1;
      static char                                    name[] = "peridsif";
      static char                                   *arguments[] = {name, nullptr};
      static char                                  **argv = arguments;
      static dealii::Utilities::MPI::MPI_InitFinalize mpi(argc, argv);
    }

    bool distributed_run()
    {
      return dealii::Utilities::MPI::job_supports_mpi() &&
             dealii::Utilities::MPI::n_mpi_processes(MPI_COMM_WORLD) > 1;
    }
  } // namespace internal

  namespace
  {
    using dealii::types::global_dof_index;

    Point2 to_point2(const dealii::Point<2> &p) { return {p[0], p[1]}; }

    using internal::StressPostprocessor;
  } // namespace

  // ------------------------------------------------------------------ model
  template <int dim>
  ElasticModel<dim>::ElasticModel(const dealii::Triangulation<dim> &triangulation,
                                  const fracture::ElasticConstants &material, const double density,
                                  const unsigned int degree, const std::string &solver,
                                  const double solver_tolerance)
    : triangulation(triangulation)
    , material(material)
    , density(density)
    , degree((require(degree == 1 || degree == 2,
                      "the FEM degree must be 1 or 2, got " + std::to_string(degree)),
              degree))
    , solver(solver)
    , solver_tolerance(solver_tolerance)
    , fe(dealii::FE_Q<dim>(degree), dim)
    , mapping(1)
    , dof_handler(triangulation)
  {
    static_assert(dim == 2, "the fracture module is two-dimensional");
    material.validate();
    require(std::isfinite(density) && density > 0., "the FEM density must be > 0 (kg/m^3)");
    require(solver == "direct" || solver == "umfpack" || solver == "cg-amg",
            "the FEM solver must be direct, umfpack or cg-amg, got '" + solver + "'");
    require(solver_tolerance > 0. && solver_tolerance < 1., "the FEM solver tolerance must lie in (0, 1)");
  }

  template <int dim>
  ElasticModel<dim>::~ElasticModel()
  {
    dof_handler.clear();
  }

  template <int dim>
  void ElasticModel<dim>::add_traction(const dealii::types::boundary_id boundary_id,
                                       const Point2                    &traction)
  {
    tractions.push_back({boundary_id, traction});
    assembled = false;
  }

  template <int dim>
  void ElasticModel<dim>::add_dirichlet(const dealii::types::boundary_id boundary_id,
                                        const bool constrain_x, const bool constrain_y,
                                        const BoundaryDisplacement &displacement)
  {
    dirichlet.push_back({boundary_id, constrain_x, constrain_y, displacement});
    assembled = false;
  }

  template <int dim>
  void ElasticModel<dim>::constrain_rigid_body_modes()
  {
    rigid_body_constraints = true;
    assembled              = false;
  }

  template <int dim>
  std::vector<dealii::types::global_dof_index> ElasticModel<dim>::rigid_body_dofs() const
  {
    std::vector<global_dof_index> dofs;
    std::map<global_dof_index, dealii::Point<dim>> points;
    dealii::DoFTools::map_dofs_to_support_points(mapping, dof_handler, points);
    const auto box = dealii::GridTools::compute_bounding_box(triangulation);
    const dealii::Point<dim> corner = box.get_boundary_points().first;
    // Vertex DoFs: pick the x-DoF of the support point nearest the corner.
    global_dof_index a = 0;
    double           best = std::numeric_limits<double>::max();
    for (const auto &[dof, p] : points)
      if (p.distance(corner) < best)
        {
          best = p.distance(corner);
          a    = dof;
        }
    const dealii::Point<dim> pa = points[a];
    global_dof_index         b = 0;
    best                       = -1.;
    for (const auto &[dof, p] : points)
      if (p.distance(pa) > best)
        {
          best = p.distance(pa);
          b    = dof;
        }
    const dealii::Point<dim> pb = points[b];
    // Both components at pa, the transverse one at pb.
    const bool along_x = std::abs(pb[0] - pa[0]) >= std::abs(pb[1] - pa[1]);
    // One node at pa and one at pb (the lips of a crack may duplicate a
    // point): the node of DoF a, resp. b, found in the first cell that holds it.
    std::vector<global_dof_index> cell_dofs(fe.n_dofs_per_cell());
    bool                          done_a = false, done_b = false;
    for (const auto &cell : dof_handler.active_cell_iterators())
      {
        cell->get_dof_indices(cell_dofs);
        for (unsigned int i = 0; i < fe.n_dofs_per_cell(); ++i)
          {
            if (!done_a && cell_dofs[i] == a)
              {
                // a is one component of node pa; constrain both components of that node.
                const unsigned int base = fe.system_to_component_index(i).second;
                for (unsigned int j = 0; j < fe.n_dofs_per_cell(); ++j)
                  if (fe.system_to_component_index(j).second == base)
                    dofs.push_back(cell_dofs[j]);
                done_a = true;
              }
            if (!done_b && cell_dofs[i] == b)
              {
                const unsigned int base = fe.system_to_component_index(i).second;
                const unsigned int transverse = along_x ? 1 : 0;
                for (unsigned int j = 0; j < fe.n_dofs_per_cell(); ++j)
                  if (fe.system_to_component_index(j).second == base &&
                      fe.system_to_component_index(j).first == transverse)
                    dofs.push_back(cell_dofs[j]);
                done_b = true;
              }
          }
      }
    return dofs;
  }

  template <int dim>
  void ElasticModel<dim>::setup_constraints()
  {
    constraints.clear();
    // Boundary values at support points, evaluated slightly inside the cell.
    const std::vector<dealii::Point<dim>> &unit_points = fe.get_unit_support_points();
    std::vector<global_dof_index>          dofs(fe.n_dofs_per_cell());
    for (const auto &cell : dof_handler.active_cell_iterators())
      for (const unsigned int f : cell->face_indices())
        {
          if (!cell->face(f)->at_boundary())
            continue;
          const auto id = cell->face(f)->boundary_id();
          for (const Dirichlet &d : dirichlet)
            {
              if (d.id != id)
                continue;
              cell->get_dof_indices(dofs);
              const dealii::Point<dim> centre = cell->center();
              for (unsigned int i = 0; i < fe.n_dofs_per_cell(); ++i)
                {
                  if (!fe.has_support_on_face(i, f))
                    continue;
                  const unsigned int component = fe.system_to_component_index(i).first;
                  if ((component == 0 && !d.x) || (component == 1 && !d.y))
                    continue;
                  if (constraints.is_constrained(dofs[i]))
                    continue;
                  double value = 0.;
                  if (d.displacement)
                    {
                      const dealii::Point<dim> p =
                        mapping.transform_unit_to_real_cell(cell, unit_points[i]);
                      const dealii::Point<dim> inside = p + 1e-9 * (centre - p);
                      const Point2             u      = d.displacement(to_point2(inside));
                      value = component == 0 ? u.x : u.y;
                    }
                  constraints.add_line(dofs[i]);
                  constraints.set_inhomogeneity(dofs[i], value);
                }
            }
        }
    if (rigid_body_constraints && dirichlet.empty())
      for (const global_dof_index d : rigid_body_dofs())
        constraints.add_line(d);
    constraints.close();
  }

  template <int dim>
  void ElasticModel<dim>::setup_system()
  {
    {
      const std::lock_guard<std::mutex> lock(stationary_mutex);
      stationary_integrals.clear();
    }
    dof_handler.distribute_dofs(fe);
    setup_constraints();
    dealii::DynamicSparsityPattern dsp(dof_handler.n_dofs(), dof_handler.n_dofs());
    dealii::DoFTools::make_sparsity_pattern(dof_handler, dsp, constraints, false);
    sparsity_pattern.copy_from(dsp);
    stiffness_matrix.reinit(sparsity_pattern);
    mass_matrix.reinit(sparsity_pattern);
    effective_matrix.clear();
    factorised = nullptr;
    unit_load.reinit(dof_handler.n_dofs());
    lifting.reinit(dof_handler.n_dofs());
    solution.reinit(dof_handler.n_dofs());
    velocity_vector.reinit(dof_handler.n_dofs());
    acceleration_vector.reinit(dof_handler.n_dofs());
    predictor.reinit(dof_handler.n_dofs());
    rhs.reinit(dof_handler.n_dofs());
    current_time = 0.;
    dt           = 0.;
    dynamic      = false;
    assembled    = false;
  }

  template <int dim>
  void ElasticModel<dim>::assemble_system()
  {
    require(dof_handler.n_dofs() > 0, "ElasticModel: call setup_system() before assemble_system()");
    stiffness_matrix = 0.;
    mass_matrix      = 0.;
    unit_load        = 0.;
    lifting          = 0.;

    internal::CellAssembler<dim>  assembler(mapping, fe, degree, material, density);
    const unsigned int            n = fe.n_dofs_per_cell();
    dealii::Vector<double>        zero(n);
    std::vector<global_dof_index> dofs(n);

    dealii::AffineConstraints<double> homogeneous;
    homogeneous.copy_from(constraints);
    for (const auto &line : constraints.get_lines())
      homogeneous.set_inhomogeneity(line.index, 0.);

    for (const auto &cell : dof_handler.active_cell_iterators())
      {
        assembler.compute(cell, tractions);
        cell->get_dof_indices(dofs);
        // K with the inhomogeneities moved to `lifting`; M and f homogeneous.
        constraints.distribute_local_to_global(assembler.stiffness, zero, dofs, stiffness_matrix, lifting);
        homogeneous.distribute_local_to_global(assembler.mass, dofs, mass_matrix);
        homogeneous.distribute_local_to_global(assembler.load, dofs, unit_load);
      }
    assembled  = true;
    factorised = nullptr;
  }

  template <int dim>
  void ElasticModel<dim>::factorise(const dealii::SparseMatrix<double> &matrix)
  {
    if (factorised == &matrix)
      return;
    if (solver == "direct")
      {
        if (!cholesky_solver)
          cholesky_solver = std::make_unique<internal::CholeskySolver>();
        cholesky_solver->factorise(matrix);
      }
    else if (solver == "umfpack")
      direct_solver.initialize(matrix);
    else
      {
        internal::ensure_mpi();
        amg_solver = std::make_unique<internal::AmgSolver>();
        amg_solver->matrix.reinit(matrix);
        dealii::TrilinosWrappers::PreconditionAMG::AdditionalData data;
        data.elliptic              = true;
        data.higher_order_elements = degree > 1;
        data.smoother_sweeps       = 2;
        data.aggregation_threshold = 0.02;
        std::vector<std::vector<bool>> modes;
        dealii::DoFTools::extract_constant_modes(dof_handler, dealii::ComponentMask(), modes);
        data.constant_modes = modes;
        amg_solver->preconditioner.initialize(amg_solver->matrix, data);
      }
    factorised = &matrix;
  }

  template <int dim>
  void ElasticModel<dim>::solve_linear(const dealii::SparseMatrix<double> &matrix,
                                       dealii::Vector<double> &x, const dealii::Vector<double> &b)
  {
    const auto start = std::chrono::steady_clock::now();
    factorise(matrix);
    const auto factorised_at = std::chrono::steady_clock::now();
    factorisation_time += std::chrono::duration<double>(factorised_at - start).count();
    if (solver == "direct")
      {
        x = b;
        cholesky_solver->solve(x);
      }
    else if (solver == "umfpack")
      {
        x = b;
        direct_solver.solve(x);
      }
    else
      {
        dealii::SolverControl control(10000, solver_tolerance * b.l2_norm(), false, false);
        dealii::SolverCG<dealii::Vector<double>> cg(control);
        try
          {
            cg.solve(amg_solver->matrix, x, b, amg_solver->preconditioner);
          }
        catch (const dealii::SolverControl::NoConvergence &e)
          {
            throw Error("the FEM cg-amg solver did not converge in " + std::to_string(e.last_step) +
                        " iterations (residual " + std::to_string(e.last_residual) + ")");
          }
      }
    solve_time += std::chrono::duration<double>(std::chrono::steady_clock::now() - factorised_at).count();
  }

  template <int dim>
  void ElasticModel<dim>::check_self_equilibrated() const
  {
    // The loads must be self-equilibrated: zero net force and moment.
    std::map<global_dof_index, dealii::Point<dim>> points;
    dealii::DoFTools::map_dofs_to_support_points(mapping, dof_handler, points);
    const std::vector<unsigned int> component = [&] {
      std::vector<unsigned int>     c(dof_handler.n_dofs());
      std::vector<global_dof_index> d(fe.n_dofs_per_cell());
      for (const auto &cell : dof_handler.active_cell_iterators())
        {
          cell->get_dof_indices(d);
          for (unsigned int i = 0; i < fe.n_dofs_per_cell(); ++i)
            c[d[i]] = fe.system_to_component_index(i).first;
        }
      return c;
    }();
    // unit_load was condensed: rebuild the raw nodal forces without constraints.
    double fx = 0., fy = 0., moment = 0., scale = 0., size = 0.;
    const auto box = dealii::GridTools::compute_bounding_box(triangulation);
    size           = box.get_boundary_points().first.distance(box.get_boundary_points().second);
    dealii::Vector<double> raw(dof_handler.n_dofs());
    {
      const dealii::QGauss<dim - 1> face_quadrature(degree + 1);
      dealii::FEFaceValues<dim>     fv(mapping, fe, face_quadrature,
                                   dealii::update_values | dealii::update_JxW_values);
      std::vector<global_dof_index> d(fe.n_dofs_per_cell());
      for (const auto &cell : dof_handler.active_cell_iterators())
        for (const unsigned int f : cell->face_indices())
          if (cell->face(f)->at_boundary())
            for (const Traction &t : tractions)
              if (t.id == cell->face(f)->boundary_id())
                {
                  fv.reinit(cell, f);
                  cell->get_dof_indices(d);
                  for (const unsigned int q : fv.quadrature_point_indices())
                    for (unsigned int i = 0; i < fe.n_dofs_per_cell(); ++i)
                      raw(d[i]) += (fe.system_to_component_index(i).first == 0 ? t.value.x :
                                                                                 t.value.y) *
                                   fv.shape_value(i, q) * fv.JxW(q);
                }
    }
    for (global_dof_index i = 0; i < raw.size(); ++i)
      {
        const auto &p = points[i];
        if (component[i] == 0)
          {
            fx += raw(i);
            moment -= p[1] * raw(i);
          }
        else
          {
            fy += raw(i);
            moment += p[0] * raw(i);
          }
        scale += std::abs(raw(i));
      }
    std::ostringstream message;
    message << "a static FEM solve without constrained edges needs self-equilibrated loads; "
            << "net force (" << fx << ", " << fy << ") N/m, moment " << moment << " N";
    require(std::abs(fx) <= 1e-9 * scale && std::abs(fy) <= 1e-9 * scale &&
              std::abs(moment) <= 1e-9 * scale * size,
            message.str());
  }

  template <int dim>
  void ElasticModel<dim>::solve_static(const double load_factor)
  {
    require(assembled, "ElasticModel: call assemble_system() before solve_static()");
    if (rigid_body_constraints && dirichlet.empty())
      check_self_equilibrated();
    rhs = unit_load;
    rhs *= load_factor;
    rhs += lifting;
    solve_linear(stiffness_matrix, solution, rhs);
    constraints.distribute(solution);
    velocity_vector     = 0.;
    acceleration_vector = 0.;
    dynamic             = false;
  }

  template <int dim>
  void ElasticModel<dim>::initialise_dynamics(const double time_step, const double initial_load_factor)
  {
    require(assembled, "ElasticModel: call assemble_system() before initialise_dynamics()");
    require(std::isfinite(time_step) && time_step > 0., "the FEM time step must be > 0");
    require(!constraints.has_inhomogeneities(),
            "the dynamic FEM model takes zero Dirichlet values only (clamped or fixed edges)");
    require(!rigid_body_constraints || !dirichlet.empty(),
            "rigid body constraints are for static solves only");
    dt = time_step;
    effective_matrix.reinit(sparsity_pattern);
    effective_matrix.copy_from(mass_matrix);
    effective_matrix.add(0.25 * dt * dt, stiffness_matrix);
    factorised = nullptr;

    solution        = 0.;
    velocity_vector = 0.;
    // M a_0 = g(0) f: CG with Jacobi (the consistent mass matrix is well conditioned).
    rhs = unit_load;
    rhs *= initial_load_factor;
    acceleration_vector = 0.;
    if (rhs.l2_norm() > 0.)
      {
        dealii::SolverControl                    control(2000, 1e-13 * rhs.l2_norm(), false, false);
        dealii::SolverCG<dealii::Vector<double>> cg(control);
        dealii::PreconditionJacobi<dealii::SparseMatrix<double>> jacobi;
        jacobi.initialize(mass_matrix);
        cg.solve(mass_matrix, acceleration_vector, rhs, jacobi);
        constraints.set_zero(acceleration_vector);
      }
    const auto start = std::chrono::steady_clock::now();
    factorise(effective_matrix);
    factorisation_time +=
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    current_time     = 0.;
    external_work    = 0.;
    last_load_factor = initial_load_factor;
    dynamic          = true;
    if (!ties.empty())
      setup_ties();
  }

  template <int dim>
  typename ElasticModel<dim>::Energy ElasticModel<dim>::energy() const
  {
    Energy e;
    e.kinetic       = 0.5 * mass_matrix.matrix_norm_square(velocity_vector);
    e.strain        = 0.5 * stiffness_matrix.matrix_norm_square(solution);
    e.external_work = external_work;
    return e;
  }

  template <int dim>
  std::vector<typename ElasticModel<dim>::NodePair>
  ElasticModel<dim>::node_pairs(const dealii::types::boundary_id boundary_id) const
  {
    require(dof_handler.n_dofs() > 0, "ElasticModel: call setup_system() before node_pairs()");
    // The two components of each node on the faces, keyed by the node's DoF
    // of component 0; coincident nodes found by sorting their support points.
    struct Node
    {
      Point2                           position;
      std::array<global_dof_index, 2> dofs;
    };
    std::map<global_dof_index, Node> nodes;
    const std::vector<dealii::Point<dim>> &unit_points = fe.get_unit_support_points();
    std::vector<global_dof_index>          dofs(fe.n_dofs_per_cell());
    for (const auto &cell : dof_handler.active_cell_iterators())
      for (const unsigned int f : cell->face_indices())
        if (cell->face(f)->at_boundary() && cell->face(f)->boundary_id() == boundary_id)
          {
            cell->get_dof_indices(dofs);
            for (unsigned int i = 0; i < fe.n_dofs_per_cell(); ++i)
              {
                if (!fe.has_support_on_face(i, f) || fe.system_to_component_index(i).first != 0)
                  continue;
                const unsigned int base = fe.system_to_component_index(i).second;
                unsigned int       j    = 0;
                while (!(fe.system_to_component_index(j).first == 1 &&
                         fe.system_to_component_index(j).second == base))
                  ++j;
                const Point2 p = to_point2(mapping.transform_unit_to_real_cell(cell, unit_points[i]));
                nodes[dofs[i]] = {p, {{dofs[i], dofs[j]}}};
              }
          }
    std::vector<Node> sorted;
    for (const auto &[dof, node] : nodes)
      sorted.push_back(node);
    std::sort(sorted.begin(), sorted.end(), [](const Node &a, const Node &b) {
      return a.position.x < b.position.x || (a.position.x == b.position.x && a.position.y < b.position.y);
    });
    const auto   box       = dealii::GridTools::compute_bounding_box(triangulation);
    const double tolerance = 1e-9 * box.get_boundary_points().first.distance(box.get_boundary_points().second);
    std::vector<NodePair> pairs;
    std::vector<bool>     used(sorted.size(), false);
    for (std::size_t k = 0; k < sorted.size(); ++k)
      {
        if (used[k])
          continue;
        std::vector<std::size_t> same = {k};
        for (std::size_t l = k + 1; l < sorted.size() && sorted[l].position.x - sorted[k].position.x <= tolerance; ++l)
          if (!used[l] && (sorted[l].position - sorted[k].position).norm() <= tolerance)
            same.push_back(l);
        for (const std::size_t l : same)
          used[l] = true;
        if (same.size() == 2)
          pairs.push_back({sorted[k].position, sorted[same[0]].dofs, sorted[same[1]].dofs});
        else
          require(same.size() == 1, "ElasticModel::node_pairs: more than two nodes at one point of a path");
      }
    return pairs;
  }

  template <int dim>
  void ElasticModel<dim>::set_ties(std::vector<Tie> new_ties)
  {
    require(dof_handler.n_dofs() > 0, "ElasticModel: call setup_system() before set_ties()");
    internal::check_and_order_ties(new_ties, constraints, dof_handler.n_dofs());
    ties     = std::move(new_ties);
    n_active = ties.size();
    ramping.clear();
    release_log.clear();
    schur_factor.clear();
  }

  template <int dim>
  void ElasticModel<dim>::setup_ties()
  {
    const auto        start = std::chrono::steady_clock::now();
    const std::size_t m     = 2 * ties.size();
    const auto row_dofs = [this](const std::size_t r) {
      const Tie &tie = ties[r / 2];
      return std::make_pair(tie.nodes.first[r % 2], tie.nodes.second[r % 2]);
    };
    // S = B A^-1 B^T, column by column: z = A^-1 b_j, S_ij = z_first(i) - z_second(i).
    std::vector<double>    schur(m * m);
    dealii::Vector<double> b(dof_handler.n_dofs()), z(dof_handler.n_dofs());
    for (std::size_t j = 0; j < m; ++j)
      {
        const auto [p, q] = row_dofs(j);
        b      = 0.;
        b(p)   = 1.;
        b(q)   = -1.;
        solve_linear(effective_matrix, z, b);
        for (std::size_t i = 0; i < m; ++i)
          {
            const auto [pi, qi] = row_dofs(i);
            schur[i * m + j]    = z(pi) - z(qi);
          }
      }
    schur_factor = internal::tie_schur_factor(schur, m);
    multipliers.assign(m, 0.);
    work.assign(m, 0.);
    tied_rhs.reinit(dof_handler.n_dofs());
    tie_setup_time += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }

  template <int dim>
  void ElasticModel<dim>::do_tied_timestep(const double load_factor)
  {
    using clock        = std::chrono::steady_clock;
    const double t_new = current_time + dt;
    const double beta_dt2 = 0.25 * dt * dt;
    const std::size_t m   = 2 * ties.size();

    // Releases: the ties whose release time this step reaches; each keeps the
    // force of its last tied step (on the first node -lambda, on the second +lambda).
    const auto release_start = clock::now();
    while (n_active > 0 && ties[n_active - 1].release_time <= t_new)
      {
        --n_active;
        ramping.push_back({n_active, multipliers[2 * n_active], multipliers[2 * n_active + 1]});
        multipliers[2 * n_active] = multipliers[2 * n_active + 1] = 0.;
        release_log.push_back({ties[n_active].release_time, t_new, ties[n_active].nodes.position});
      }
    release_time_spent += std::chrono::duration<double>(clock::now() - release_start).count();

    predictor = solution;
    predictor.add(dt, velocity_vector, beta_dt2, acceleration_vector);
    velocity_vector.add(0.5 * dt, acceleration_vector);
    stiffness_matrix.vmult(rhs, predictor);
    rhs.sadd(-1., load_factor, unit_load);
    // The released forces, ramped down linearly from the release time.
    const auto ramp_start = clock::now();
    for (std::size_t k = 0; k < ramping.size();)
      {
        const Tie   &tie    = ties[ramping[k].tie];
        const double factor = internal::ramp_factor(tie, t_new);
        if (factor == 0.)
          {
            ramping[k] = ramping.back();
            ramping.pop_back();
            continue;
          }
        rhs(tie.nodes.first[0]) -= factor * ramping[k].force_x;
        rhs(tie.nodes.first[1]) -= factor * ramping[k].force_y;
        rhs(tie.nodes.second[0]) += factor * ramping[k].force_x;
        rhs(tie.nodes.second[1]) += factor * ramping[k].force_y;
        ++k;
      }
    release_time_spent += std::chrono::duration<double>(clock::now() - ramp_start).count();
    constraints.set_zero(rhs);
    solve_linear(effective_matrix, acceleration_vector, rhs);

    const auto tie_start = clock::now();
    const std::size_t n_rows = 2 * n_active;
    if (n_rows > 0)
      {
        // c = B_C a0 + B_C u* / (dt^2/4); L y = c, L^T lambda = y (leading block).
        for (std::size_t r = 0; r < n_rows; ++r)
          {
            const Tie &tie = ties[r / 2];
            const auto p = tie.nodes.first[r % 2], q = tie.nodes.second[r % 2];
            work[r] = acceleration_vector(p) - acceleration_vector(q) +
                      (predictor(p) - predictor(q)) / beta_dt2;
          }
        internal::tie_multipliers(schur_factor, m, n_rows, work, multipliers);
        tied_rhs = rhs;
        for (std::size_t r = 0; r < n_rows; ++r)
          {
            const Tie &tie = ties[r / 2];
            tied_rhs(tie.nodes.first[r % 2]) -= multipliers[r];
            tied_rhs(tie.nodes.second[r % 2]) += multipliers[r];
          }
        tie_step_time += std::chrono::duration<double>(clock::now() - tie_start).count();
        solve_linear(effective_matrix, acceleration_vector, tied_rhs);
      }
    constraints.set_zero(acceleration_vector);
    solution = predictor;
    solution.add(beta_dt2, acceleration_vector);
    velocity_vector.add(0.5 * dt, acceleration_vector);
    current_time = t_new;
  }

  template <int dim>
  void ElasticModel<dim>::do_timestep(const double load_factor)
  {
    require(dynamic, "ElasticModel: call initialise_dynamics() before do_timestep()");
    // the work of the loads over the step: the trapezoidal rule in time,
    // exact for Newmark's average acceleration
    const double load_before = unit_load * solution;
    if (!ties.empty())
      do_tied_timestep(load_factor);
    else
      do_untied_timestep(load_factor);
    external_work += 0.5 * (last_load_factor + load_factor) * (unit_load * solution - load_before);
    last_load_factor = load_factor;
  }

  template <int dim>
  void ElasticModel<dim>::do_untied_timestep(const double load_factor)
  {
    // Predictor u* = u + dt v + dt^2/4 a, v* = v + dt/2 a.
    predictor = solution;
    predictor.add(dt, velocity_vector, 0.25 * dt * dt, acceleration_vector);
    velocity_vector.add(0.5 * dt, acceleration_vector);
    // (M + dt^2/4 K) a_new = g f - K u*.
    stiffness_matrix.vmult(rhs, predictor);
    rhs.sadd(-1., load_factor, unit_load);
    constraints.set_zero(rhs);
    solve_linear(effective_matrix, acceleration_vector, rhs);
    constraints.set_zero(acceleration_vector);
    solution = predictor;
    solution.add(0.25 * dt * dt, acceleration_vector);
    velocity_vector.add(0.5 * dt, acceleration_vector);
    current_time += dt;
  }

  template <int dim>
  void ElasticModel<dim>::run(const double end_time, const double time_step,
                              const std::function<double(double)>             &load_factor,
                              const std::function<void(unsigned int, double)> &observer)
  {
    initialise_dynamics(time_step, load_factor(0.));
    if (observer)
      observer(0, 0.);
    unsigned int step = 0;
    while (current_time < end_time - 1e-3 * dt)
      {
        do_timestep(load_factor(current_time + dt));
        ++step;
        if (observer)
          observer(step, current_time);
      }
  }

  namespace
  {
    using internal::needs_fine_rule;
  } // namespace

  template <int dim>
  fracture::Samples ElasticModel<dim>::samples(const fracture::TipFrame &frame,
                                               const fracture::QDomain  &domain) const
  {
    return samples(frame, domain, solution, dynamic ? &acceleration_vector : nullptr);
  }

  namespace
  {
    /// The sample points of @p frame and @p domain if a cell holds the tip; else peridsif::Error.
    template <int dim>
    internal::SamplePoints<dim>
    sample_points(const dealii::Mapping<dim> &mapping, const dealii::FESystem<dim> &fe,
                  const unsigned int degree, const dealii::DoFHandler<dim> &dof_handler,
                  const fracture::TipFrame &frame, const fracture::QDomain &domain)
    {
      internal::SamplePoints<dim> points(mapping, fe, degree, dof_handler, frame, domain);
      if (!points.tip_in_mesh)
        {
          std::ostringstream message;
          message << "the crack tip (" << frame.tip.x << ", " << frame.tip.y
                  << ") lies outside the FE mesh";
          throw Error(message.str());
        }
      return points;
    }

    /// The fields at @p points (ElasticModel::samples()).
    template <int dim>
    fracture::Samples fields_at(const internal::SamplePoints<dim>  &points,
                                const fracture::ElasticConstants   &material,
                                const double                        density,
                                const dealii::Vector<double>       &displacement_field,
                                const dealii::Vector<double>       *acceleration_field,
                                const dealii::Vector<double>       *velocity_field)
    {
      fracture::Samples result;
      result.position = points.position;
      result.weight   = points.weight;
      points.gradients(displacement_field, result.displacement_gradient);
      result.stress.resize(points.size());
      for (std::size_t k = 0; k < points.size(); ++k)
        result.stress[k] = material.stress(result.displacement_gradient[k]);
      if (acceleration_field)
        {
          points.values(*acceleration_field, result.acceleration);
          result.density.assign(points.size(), density);
        }
      if (velocity_field)
        {
          points.values(*velocity_field, result.velocity);
          points.gradients(*velocity_field, result.velocity_gradient);
        }
      return result;
    }
  } // namespace

  /**
   * The interaction integral of a stationary tip as a linear form of the
   * nodal displacements U and accelerations A, made once from the
   * integral's coefficients at the sample points
   * (fracture::interaction_integral_coefficients(), with the stress C : grad u
   * and the inertia force rho u_tt folded in) and the shape functions there:
   *   K_mode = factor_mode (g[mode] . U + h[mode] . A)
   * over the DoFs of the sampled cells. The points are dropped once it is made.
   */
  template <int dim>
  struct ElasticModel<dim>::StationaryIntegral
  {
    StationaryIntegral(const ElasticModel &model, const fracture::TipFrame &frame,
                       const fracture::QDomain &domain)
      : frame(frame)
      , domain(domain)
    {
      const internal::SamplePoints<dim> points =
        sample_points(model.mapping, model.fe, model.degree, model.dof_handler, frame, domain);
      const fracture::PreparedInteractionIntegral integral = fracture::prepare_interaction_integral(
        points.position, points.weight, frame, domain, model.material);
      factor           = integral.factor;
      n_used           = integral.index.size();
      n_skipped_at_tip = integral.n_skipped_at_tip;
      const fracture::InteractionIntegralCoefficients coefficients =
        fracture::interaction_integral_coefficients(integral);
      // C^T: the coefficients of grad u in c : C(grad u)
      Tensor2 unit_stress[4];
      for (unsigned int j = 0; j < 4; ++j)
        {
          Tensor2 e{{0., 0., 0., 0.}};
          e[j]           = 1.;
          unit_stress[j] = model.material.stress(e);
        }
      dofs = points.dof_indices();
      std::vector<double>  per_dof(model.dof_handler.n_dofs());
      std::vector<Tensor2> c_gradient(points.size());
      std::vector<Point2>  c_acceleration(points.size());
      for (unsigned int mode = 0; mode < 2; ++mode)
        {
          std::fill(c_gradient.begin(), c_gradient.end(), Tensor2{{0., 0., 0., 0.}});
          std::fill(c_acceleration.begin(), c_acceleration.end(), Point2{0., 0.});
          for (std::size_t k = 0; k < integral.index.size(); ++k)
            {
              const auto &c  = coefficients.of_mode[mode][k];
              Tensor2    &cg = c_gradient[integral.index[k]];
              for (unsigned int j = 0; j < 4; ++j)
                {
                  cg[j] = c.displacement_gradient[j];
                  for (unsigned int l = 0; l < 4; ++l)
                    cg[j] += c.stress[l] * unit_stress[j][l];
                }
              c_acceleration[integral.index[k]] = c.inertia_force * model.density;
            }
          std::fill(per_dof.begin(), per_dof.end(), 0.);
          points.add_transpose_gradients(c_gradient, per_dof);
          for (const auto d : dofs)
            g[mode].push_back(per_dof[d]);
          std::fill(per_dof.begin(), per_dof.end(), 0.);
          points.add_transpose_values(c_acceleration, per_dof);
          for (const auto d : dofs)
            h[mode].push_back(per_dof[d]);
        }
    }

    /// Whether it was made for @p frame_ and @p domain_.
    bool made_for(const fracture::TipFrame &frame_, const fracture::QDomain &domain_) const
    {
      return frame.tip == frame_.tip && frame.direction == frame_.direction &&
             domain.name == domain_.name && domain.shape == domain_.shape &&
             domain.inner == domain_.inner && domain.outer == domain_.outer &&
             domain.inner_height == domain_.inner_height &&
             domain.outer_height == domain_.outer_height;
    }

    /// K of the fields (and its terms, if @p terms).
    fracture::SifPair operator()(const dealii::Vector<double>       &displacement_field,
                                 const dealii::Vector<double>       *acceleration_field,
                                 fracture::InteractionIntegralTerms *terms) const
    {
      double M_grad[2] = {0., 0.}, M_inertia[2] = {0., 0.};
      for (unsigned int mode = 0; mode < 2; ++mode)
        for (std::size_t j = 0; j < dofs.size(); ++j)
          {
            M_grad[mode] += g[mode][j] * displacement_field[dofs[j]];
            if (acceleration_field)
              M_inertia[mode] += h[mode][j] * (*acceleration_field)[dofs[j]];
          }
      if (terms != nullptr)
        {
          *terms                  = fracture::InteractionIntegralTerms();
          terms->q_gradient       = {factor.K_I * M_grad[0], factor.K_II * M_grad[1]};
          terms->inertia          = {factor.K_I * M_inertia[0], factor.K_II * M_inertia[1]};
          terms->n_used           = n_used;
          terms->n_skipped_at_tip = n_skipped_at_tip;
        }
      return {factor.K_I * (M_grad[0] + M_inertia[0]), factor.K_II * (M_grad[1] + M_inertia[1])};
    }

    fracture::TipFrame                           frame;
    fracture::QDomain                            domain;
    std::vector<dealii::types::global_dof_index> dofs; ///< of the sampled cells, increasing
    std::vector<double>                          g[2], h[2]; ///< per DoF: of U, of A
    fracture::SifPair                            factor;
    std::size_t                                  n_used = 0, n_skipped_at_tip = 0;
  };

  template <int dim>
  std::shared_ptr<const typename ElasticModel<dim>::StationaryIntegral>
  ElasticModel<dim>::stationary_integral(const fracture::TipFrame &frame,
                                         const fracture::QDomain  &domain) const
  {
    {
      const std::lock_guard<std::mutex> lock(stationary_mutex);
      for (const auto &s : stationary_integrals)
        if (s->made_for(frame, domain))
          return s;
    }
    // made outside the lock: another thread may make the same one meanwhile (both are equal)
    auto made = std::make_shared<const StationaryIntegral>(*this, frame, domain);
    const std::lock_guard<std::mutex> lock(stationary_mutex);
    // a few tips and domains at a time: a bound keeps a long series of frames from piling up
    constexpr std::size_t max_kept = 64;
    if (stationary_integrals.size() >= max_kept)
      stationary_integrals.erase(stationary_integrals.begin());
    stationary_integrals.push_back(made);
    return made;
  }

  template <int dim>
  fracture::Samples ElasticModel<dim>::samples(const fracture::TipFrame     &frame,
                                               const fracture::QDomain      &domain,
                                               const dealii::Vector<double> &displacement_field,
                                               const dealii::Vector<double> *acceleration_field,
                                               const dealii::Vector<double> *velocity_field) const
  {
    require(displacement_field.size() == dof_handler.n_dofs() &&
              (!acceleration_field || acceleration_field->size() == dof_handler.n_dofs()) &&
              (!velocity_field || velocity_field->size() == dof_handler.n_dofs()),
            "ElasticModel::samples: field vectors do not match the DoFs");
    domain.validate();
    return fields_at(sample_points(mapping, fe, degree, dof_handler, frame, domain), material,
                     density, displacement_field, acceleration_field, velocity_field);
  }

  template <int dim>
  fracture::SifPair
  ElasticModel<dim>::interaction_integral(const fracture::TipFrame &frame,
                                          const fracture::QDomain  &domain,
                                          fracture::InteractionIntegralTerms *terms) const
  {
    return interaction_integral(frame, domain, solution, dynamic ? &acceleration_vector : nullptr,
                                terms);
  }

  template <int dim>
  fracture::SifPair ElasticModel<dim>::interaction_integral(
    const fracture::TipFrame &frame, const fracture::QDomain &domain,
    const dealii::Vector<double> &displacement_field, const dealii::Vector<double> *acceleration_field,
    fracture::InteractionIntegralTerms *terms, const dealii::Vector<double> *velocity_field,
    const double tip_speed, const double near_tip_exclusion) const
  {
    require(displacement_field.size() == dof_handler.n_dofs() &&
              (!acceleration_field || acceleration_field->size() == dof_handler.n_dofs()) &&
              (!velocity_field || velocity_field->size() == dof_handler.n_dofs()),
            "ElasticModel::interaction_integral: field vectors do not match the DoFs");
    domain.validate();
    if (tip_speed == 0.)
      return (*stationary_integral(frame, domain))(displacement_field, acceleration_field, terms);
    // a moving tip: its frame moves, nothing is kept
    const internal::SamplePoints<dim> points =
      sample_points(mapping, fe, degree, dof_handler, frame, domain);
    return fracture::interaction_integral(
      fracture::prepare_interaction_integral(points.position, points.weight, frame, domain,
                                             material, tip_speed, density, near_tip_exclusion),
      fields_at(points, material, density, displacement_field, acceleration_field, velocity_field),
      terms);
  }

  template <int dim>
  Point2 ElasticModel<dim>::displacement_at(const Point2 &point) const
  {
    const dealii::Point<dim> p(point.x, point.y);
    const auto found = dealii::GridTools::find_active_cell_around_point(mapping, dof_handler, p);
    const dealii::Quadrature<dim> quadrature(
      dealii::GeometryInfo<dim>::project_to_unit_cell(found.second));
    dealii::FEValues<dim> fe_values(mapping, fe, quadrature, dealii::update_values);
    fe_values.reinit(found.first);
    std::vector<dealii::Tensor<1, dim>> values(1);
    fe_values[dealii::FEValuesExtractors::Vector(0)].get_function_values(solution, values);
    return {values[0][0], values[0][1]};
  }

  template <int dim>
  void ElasticModel<dim>::output_results(const std::string &file_name) const
  {
    output_results(file_name, solution, velocity_vector);
  }

  template <int dim>
  void ElasticModel<dim>::output_results(const std::string            &file_name,
                                         const dealii::Vector<double> &displacement_field,
                                         const dealii::Vector<double> &velocity_field) const
  {
    require(displacement_field.size() == dof_handler.n_dofs() &&
              velocity_field.size() == dof_handler.n_dofs(),
            "ElasticModel::output_results: field vectors do not match the DoFs");
    StressPostprocessor<dim> stress(material);
    dealii::DataOut<dim>     data_out;
    data_out.attach_dof_handler(dof_handler);
    const std::vector<dealii::DataComponentInterpretation::DataComponentInterpretation>
      vector_field(dim, dealii::DataComponentInterpretation::component_is_part_of_vector);
    data_out.add_data_vector(displacement_field, std::vector<std::string>(dim, "displacement"),
                             dealii::DataOut<dim>::type_dof_data, vector_field);
    data_out.add_data_vector(velocity_field, std::vector<std::string>(dim, "velocity"),
                             dealii::DataOut<dim>::type_dof_data, vector_field);
    data_out.add_data_vector(displacement_field, stress);
    data_out.build_patches(mapping, degree);
    data_out.set_flags(internal::field_file_flags());
    std::ofstream out(file_name);
    require(out.good(), "cannot open '" + file_name + "' for writing");
    data_out.write_vtu(out);
    require(out.good(), "cannot write '" + file_name + "'");
  }

  template <int dim>
  std::array<std::uint64_t, 2> ElasticModel<dim>::system_hashes() const
  {
    restart::Hash matrices;
    for (const auto *m : {&stiffness_matrix, &mass_matrix})
      for (auto entry = m->begin(); entry != m->end(); ++entry)
        matrices.add(entry->value());
    return {{matrices.value(),
             restart::Hash().add(std::vector<double>(unit_load.begin(), unit_load.end())).value()}};
  }

  template <int dim>
  void ElasticModel<dim>::fingerprint(restart::Writer *writer, restart::Reader *reader) const
  {
    internal::model_fingerprint(writer, reader, dof_handler.n_dofs(), system_hashes(), ties.size(), dt);
  }

  namespace internal
  {
    void model_fingerprint(restart::Writer *writer, restart::Reader *reader, const std::uint64_t n_dofs,
                           const std::array<std::uint64_t, 2> &system_hashes, const std::uint64_t n_ties,
                           const double time_step)
    {
      const auto record = [&](const std::string &name, const std::uint64_t value,
                              const std::string &what) {
        restart::fingerprint_record(writer, reader, name, value, what);
      };
      record("DoFs", n_dofs, "the number of DoFs");
      record("matrices", system_hashes[0], "the mesh or the material (stiffness and mass matrices)");
      record("load", system_hashes[1], "the load");
      record("ties", n_ties, "the number of tied node pairs");
      record("time step", restart::Hash().add(time_step).value(), "the time step");
    }

    void check_and_order_ties(std::vector<ElasticModel<2>::Tie> &ties,
                              const dealii::AffineConstraints<double> &constraints,
                              const dealii::types::global_dof_index n_dofs)
    {
      std::vector<bool> tied(n_dofs, false);
      for (const auto &tie : ties)
        for (const auto &node : {tie.nodes.first, tie.nodes.second})
          for (const global_dof_index dof : node)
            {
              require(dof < n_dofs && !constraints.is_constrained(dof),
                      "ElasticModel::set_ties: a tied node is constrained (a path on a clamped edge?)");
              require(!tied[dof], "ElasticModel::set_ties: a node is tied twice");
              tied[dof] = true;
            }
      // Decreasing release time: the ties in force are always a prefix.
      std::stable_sort(ties.begin(), ties.end(), [](const auto &a, const auto &b) {
        return a.release_time > b.release_time;
      });
    }

    std::vector<double> tie_schur_factor(const std::vector<double> &schur, const std::size_t m)
    {
      // Cholesky S = L L^T (lower, row-major), symmetrised first.
      std::vector<double> factor(m * m, 0.);
      for (std::size_t i = 0; i < m; ++i)
        for (std::size_t j = 0; j <= i; ++j)
          {
            double sum = 0.5 * (schur[i * m + j] + schur[j * m + i]);
            for (std::size_t k = 0; k < j; ++k)
              sum -= factor[i * m + k] * factor[j * m + k];
            if (i == j)
              {
                require(sum > 0., "ElasticModel: the Schur complement of the ties is not positive definite");
                factor[i * m + i] = std::sqrt(sum);
              }
            else
              factor[i * m + j] = sum / factor[j * m + j];
          }
      return factor;
    }

    void tie_multipliers(const std::vector<double> &factor, const std::size_t m, const std::size_t n_rows,
                         std::vector<double> &work, std::vector<double> &multipliers)
    {
      for (std::size_t i = 0; i < n_rows; ++i)
        {
          double sum = work[i];
          for (std::size_t k = 0; k < i; ++k)
            sum -= factor[i * m + k] * work[k];
          work[i] = sum / factor[i * m + i];
        }
      for (std::size_t i = n_rows; i-- > 0;)
        {
          double sum = work[i];
          for (std::size_t k = i + 1; k < n_rows; ++k)
            sum -= factor[k * m + i] * multipliers[k];
          multipliers[i] = sum / factor[i * m + i];
        }
    }
  } // namespace internal

  template <int dim>
  void ElasticModel<dim>::save_dynamic_state(restart::Writer &w) const
  {
    require(dynamic, "ElasticModel: no dynamic state to save");
    fingerprint(&w, nullptr);
    const auto as_vector = [](const dealii::Vector<double> &v) {
      return std::vector<double>(v.begin(), v.end());
    };
    w.put("time", current_time);
    w.put("displacement", as_vector(solution));
    w.put("velocity", as_vector(velocity_vector));
    w.put("acceleration", as_vector(acceleration_vector));
    internal::put_tie_records(w, n_active, multipliers, ramping, release_log);
    w.put("work and last load", std::vector<double>{external_work, last_load_factor});
  }

  template <int dim>
  void ElasticModel<dim>::load_dynamic_state(restart::Reader &r)
  {
    require(dynamic, "ElasticModel: call initialise_dynamics() before load_dynamic_state()");
    fingerprint(nullptr, &r);
    const auto into = [&](const std::string &name, dealii::Vector<double> &v) {
      const auto values = r.get_doubles(name);
      require(values.size() == v.size(),
              "the checkpoint '" + r.file() + "' holds a field of another size");
      std::copy(values.begin(), values.end(), v.begin());
    };
    current_time = r.get_double("time");
    into("displacement", solution);
    into("velocity", velocity_vector);
    into("acceleration", acceleration_vector);
    internal::get_tie_records(r, ties.size(), n_active, multipliers, ramping, release_log);
    const auto work = r.get_doubles("work and last load");
    require(work.size() == 2, "the checkpoint '" + r.file() + "' is malformed (work)");
    external_work    = work[0];
    last_load_factor = work[1];
  }

  template class ElasticModel<2>;

  // ---------------------------------------------------------------- run_fem
  double default_time_step(const double courant_number, const double element_size,
                           const unsigned int degree, const double dilatational_speed)
  {
    require(courant_number > 0. && element_size > 0. && degree > 0 && dilatational_speed > 0.,
            "default_time_step: all arguments must be > 0");
    return courant_number * element_size / (degree * dilatational_speed);
  }

  std::vector<NodeRelease> release_schedule(const growth::TipPath &path,
                                            const std::vector<Point2> &positions,
                                            const double end_arc)
  {
    std::vector<NodeRelease> schedule;
    for (const Point2 &p : positions)
      {
        // The nearest point of the path, as an arc length.
        const double arc = path.nearest(p).arc_length;
        schedule.push_back({p, arc, path.time_at(arc), 0.});
      }
    std::sort(schedule.begin(), schedule.end(),
              [](const NodeRelease &a, const NodeRelease &b) { return a.arc_length < b.arc_length; });
    const double same = 1e-9 * std::max(path.length(), 1e-300);
    for (std::size_t k = 0; k < schedule.size(); ++k)
      {
        std::size_t next = k + 1;
        while (next < schedule.size() && schedule[next].arc_length - schedule[k].arc_length <= same)
          ++next;
        // the last node ramps down until the tip reaches the sealed end
        const double next_time = next < schedule.size() ? schedule[next].release_time :
                                 end_arc > schedule[k].arc_length ? path.time_at(end_arc) :
                                                                    std::numeric_limits<double>::infinity();
        schedule[k].ramp_time = next_time - schedule[k].release_time;
        if (std::isnan(schedule[k].ramp_time))
          schedule[k].ramp_time = std::numeric_limits<double>::infinity();
      }
    return schedule;
  }

  void validate_q_domain(const geometry::Domain &plate, const fracture::TipFrame &frame,
                         const fracture::QDomain &domain)
  {
    domain.validate();
    std::ostringstream where;
    where << "q-domain '" << domain.name << "' about the tip (" << frame.tip.x << ", " << frame.tip.y
          << ")";
    const unsigned int n = 720;
    for (unsigned int k = 0; k < n; ++k)
      {
        Point2 local;
        if (domain.shape == fracture::QDomain::Shape::circle)
          {
            const double angle = 2. * M_PI * (k + 0.5) / n;
            local = {domain.outer * std::cos(angle), domain.outer * std::sin(angle)};
          }
        else
          {
            // Perimeter of the outer rectangle, k-th of n points.
            const double w = domain.outer, h = domain.outer_height;
            double       s = (k + 0.5) / n * 2. * (w + h);
            if (s < w)
              local = {-w / 2 + s, -h / 2};
            else if ((s -= w) < h)
              local = {w / 2, -h / 2 + s};
            else if ((s -= h) < w)
              local = {w / 2 - s, h / 2};
            else
              local = {-w / 2, h / 2 - (s - w)};
          }
        require(plate.contains(frame.to_global(local)), where.str() + " leaves the plate");
      }
    for (const auto &ring : plate.rings)
      for (const Point2 &v : ring)
        require(!domain.in_support(frame.to_local(v)), where.str() + " holds a boundary point of the plate");
  }

  namespace
  {
    fracture::PlaneCondition to_fracture(const PlaneCondition condition)
    {
      return condition == PlaneCondition::strain ? fracture::PlaneCondition::strain :
                                                   fracture::PlaneCondition::stress;
    }

    using internal::edge_id;
  } // namespace

  namespace internal
  {
    PreparedCase prepare_case(const parameters::Case &case_parameters, const FemParameters &fem,
                              const DsifOutputOptions &dsif, const growth::CrackGrowthParameters &growth)
    {
      fem.validate();
      require(dsif.normalisation_length > 0. && dsif.reference_stress > 0.,
              "FEM DSIF normalisation length and reference stress must be > 0");
      require(dsif.output_interval >= 0., "FEM DSIF output interval must be >= 0");
      require(dsif.significant_digits >= 1 && dsif.significant_digits <= 17,
              "FEM DSIF significant digits must lie in [1, 17]");
      const auto &material_parameters = case_parameters.material;
      const fracture::ElasticConstants material(material_parameters.youngs_modulus,
                                                material_parameters.poissons_ratio,
                                                to_fracture(material_parameters.plane_condition));
      const double density = material_parameters.density;
      const bool   is_dynamic = case_parameters.time.analysis == "dynamic";
      require(case_parameters.loads.velocities.empty(),
              "Loads/Velocities: prescribed velocities are not supported in the FEM model "
              "(the particle model only)");

      // Mesh.
      double max_support = 0.;
      for (const auto &d : dsif.domains)
        {
          d.validate();
          max_support = std::max(max_support, d.support_radius());
        }
      FemMeshOptions mesh_options;
      mesh_options.geometry.file         = case_parameters.geometry.mesh_file;
      mesh_options.geometry.constants    = case_parameters.geometry.mesh_constants;
      mesh_options.geometry.crack_groups = case_parameters.geometry.crack_groups;
      mesh_options.element_size          = fem.element_size;
      mesh_options.tip_element_size      = fem.tip_element_size;
      mesh_options.refinement_radius =
        fem.refinement_radius > 0. ? fem.refinement_radius :
                                     std::max(1.25 * max_support, 4. * fem.tip_element_size);
      const double end_time = case_parameters.time.end_time;
      require(!growth.active() || is_dynamic,
              "Crack growth/Mode = prescribed needs Time/Analysis = dynamic in the FEM model");
      // The ties' Schur complement is formed from solves with the effective
      // matrix: an iterative solver would hold the ties to its tolerance only.
      require(!growth.active() || fem.solver != "cg-amg",
              "Crack growth/Mode = prescribed needs FEM/Solver = direct or umfpack (the ties of "
              "the running path are solved exactly)");
      const fracture::WaveSpeeds speeds = fracture::wave_speeds(material, density);
      if (growth.active())
        growth::check_below_rayleigh_speed(growth.max_speed(), speeds.rayleigh);
      // The q-domains are checked on a coarse read of the plate first, so that a
      // bad domain fails before the fine meshing; a running tip's domains all
      // the way to its position at the end time. The meshed part of each path
      // ends four tip elements beyond that position (or at the path's end).
      {
        geometry::MeshOptions coarse = mesh_options.geometry;
        const geometry::Domain plate = geometry::read_domain(coarse);
        for (const auto &crack : plate.cracks)
          for (std::size_t t = 0; t < crack.tips.size(); ++t)
            for (const auto &d : dsif.domains)
              validate_q_domain(plate, fracture::TipFrame(crack.tips[t], crack.tip_directions[t]), d);
        const growth::PrescribedGrowth running(growth, plate);
        for (const auto &path : running.paths())
          {
            const double s_end = path.advance(end_time);
            if (s_end <= 0.)
              continue;
            const std::string where = "Crack growth/Path of tip " + std::to_string(path.tip() + 1);
            const double      step  = std::max(fem.tip_element_size, 1e-3 * s_end);
            for (double s = 0.;; s = std::min(s + step, s_end))
              {
                const double t = path.time_at(s);
                try
                  {
                    const growth::TipState state = path.state(t);
                    for (const auto &d : dsif.domains)
                      validate_q_domain(plate, fracture::TipFrame(state.position, state.direction), d);
                  }
                catch (const Error &e)
                  {
                    std::ostringstream message;
                    message << where << ": the running tip at t = " << t << " s: " << e.what();
                    throw Error(message.str());
                  }
                if (s >= s_end)
                  break;
              }
            const double s_mesh = std::min(path.length(), s_end + 4. * fem.tip_element_size);
            std::vector<Point2> polyline = {path.vertices().front()};
            double              length   = 0.;
            for (std::size_t k = 1; k < path.vertices().size(); ++k)
              {
                length += (path.vertices()[k] - path.vertices()[k - 1]).norm();
                if (length >= s_mesh)
                  break;
                polyline.push_back(path.vertices()[k]);
              }
            polyline.push_back(path.point_at(s_mesh));
            std::ostringstream message;
            message << where << ": the meshed path ends at (" << polyline.back().x << ", "
                    << polyline.back().y
                    << ") within a tip element of the plate's boundary (the tip would run out of it)";
            require(plate.contains(polyline.back()) &&
                      plate.distance_to_boundary(polyline.back()) > fem.tip_element_size,
                    message.str());
            mesh_options.paths.push_back(polyline);
          }
      }
      return {material, density, is_dynamic, end_time, speeds, mesh_options};
    }

    void run_fingerprint(restart::Writer *writer, restart::Reader *reader,
                         const FemCheckpointOptions &checkpoint, const std::uint64_t n_steps)
    {
      restart::fingerprint_record(writer, reader, "case",
                                  restart::Hash().add(checkpoint.case_fingerprint).value(),
                                  "the case (an entry outside Output)");
      restart::fingerprint_record(writer, reader, "steps", n_steps, "the number of steps");
    }

    void OutputState::put(restart::Writer &w) const
    {
      w.put("step", step);
      w.put("next row time", next_row);
      w.put("next field time", next_field);
      w.put("field times", field_times);
      w.put("next checkpoint time", next_checkpoint);
      w.put("DSIF file length", csv_length);
    }

    void OutputState::get(restart::Reader &r)
    {
      step            = r.get_integer("step");
      next_row        = r.get_double("next row time");
      next_field      = r.get_double("next field time");
      field_times     = r.get_doubles("field times");
      next_checkpoint = r.get_double("next checkpoint time");
      csv_length      = r.get_integer("DSIF file length");
    }

    std::string field_file_name(const unsigned int counter, const bool record)
    {
      std::ostringstream name;
      name << "fem_fields_" << std::setw(4) << std::setfill('0') << counter << (record ? ".pvtu" : ".vtu");
      return name.str();
    }

    std::vector<std::pair<double, std::string>> field_index(const std::string &output_directory,
                                                            const std::vector<double> &field_times,
                                                            const bool record)
    {
      namespace fs = std::filesystem;
      std::vector<std::pair<double, std::string>> pvd;
      for (const double t : field_times)
        {
          const auto counter = static_cast<unsigned int>(pvd.size());
          std::string name   = field_file_name(counter, record);
          if (!fs::is_regular_file(fs::path(output_directory) / name))
            name = field_file_name(counter, !record);
          require(fs::is_regular_file(fs::path(output_directory) / name),
                  "cannot restart: the field file '" + field_file_name(counter, record) + "' is missing");
          pvd.emplace_back(t, name);
        }
      return pvd;
    }

    void write_field_index(const std::string &output_directory,
                           const std::vector<std::pair<double, std::string>> &index)
    {
      namespace fs = std::filesystem;
      const fs::path file = fs::path(output_directory) / "fem_fields.pvd";
      const fs::path part = fs::path(output_directory) / "fem_fields.pvd.part";
      {
        std::ofstream out(part.string());
        dealii::DataOutBase::write_pvd_record(out, index);
        require(out.good(), "cannot write '" + part.string() + "'");
      }
      std::error_code error;
      fs::rename(part, file, error);
      require(!error, "cannot rename '" + part.string() + "' to '" + file.string() + "'");
    }

    std::vector<TipNow> tips_now(const std::vector<fracture::TipFrame> &frames,
                                 const growth::PrescribedGrowth &running, const double t)
    {
      std::vector<TipNow> result;
      for (std::size_t tip = 0; tip < frames.size(); ++tip)
        {
          const growth::TipPath *path = running.path_of(static_cast<unsigned int>(tip));
          if (path == nullptr || path->advance(t) <= 0.)
            result.push_back({frames[tip], 0.});
          else
            {
              const growth::TipState state = path->state(t);
              result.push_back({fracture::TipFrame(state.position, state.direction), state.speed});
            }
        }
      return result;
    }

    std::vector<ElasticModel<2>::Tie> running_ties(const std::vector<ElasticModel<2>::NodePair> &pairs,
                                                   const growth::PrescribedGrowth &running,
                                                   const geometry::Domain &plate, const double end_time,
                                                   const double tip_element_size)
    {
      const auto [lo, hi]    = plate.bounding_box();
      const double tolerance = 1e-6 * (hi - lo).norm();
      std::vector<ElasticModel<2>::Tie> ties;
      for (const auto &path : running.paths())
        {
          std::vector<Point2>      positions;
          std::vector<std::size_t> which;
          for (std::size_t k = 0; k < pairs.size(); ++k)
            {
              const Point2 p = pairs[k].position;
              // On this path: its distance to the path's nearest point.
              if (path.nearest(p).distance <= tolerance)
                {
                  positions.push_back(p);
                  which.push_back(k);
                }
            }
          // the sealed end of the meshed path (as prepare_case() meshes it)
          const double s_sealed = std::min(path.length(), path.advance(end_time) + 4. * tip_element_size);
          const auto   schedule = release_schedule(path, positions, s_sealed);
          for (const NodeRelease &r : schedule)
            for (std::size_t k = 0; k < positions.size(); ++k)
              if (positions[k] == r.position)
                ties.push_back({pairs[which[k]], r.release_time, r.ramp_time});
        }
      require(ties.size() == pairs.size(),
              "the FEM mesh has node pairs on the running paths that lie on no path");
      return ties;
    }

      dealii::types::boundary_id
      edge_id(const std::map<std::string, dealii::types::boundary_id> &ids, const std::string &name,
              const std::string &what)
      {
        const auto found = ids.find(name);
        if (found == ids.end())
          {
            std::string known;
            for (const auto &[n, id] : ids)
              known += (known.empty() ? "" : ", ") + n;
            throw Error(what + ": no edge named '" + name + "' in the mesh (named curves: " + known + ")");
          }
        return found->second;
      }
  } // namespace internal

  FemRunSummary run_fem(const parameters::Case &case_parameters, const FemParameters &fem,
                        const DsifOutputOptions &dsif, const std::string &output_directory,
                        const growth::CrackGrowthParameters &growth,
                        const FemCheckpointOptions &checkpoint)
  {
    if (internal::distributed_run())
      return run_fem_distributed(case_parameters, fem, dsif, output_directory, growth, checkpoint);
    using clock          = std::chrono::steady_clock;
    const auto start     = clock::now();
    const auto seconds   = [](clock::time_point a, clock::time_point b) {
      return std::chrono::duration<double>(b - a).count();
    };
    const internal::PreparedCase     prepared = internal::prepare_case(case_parameters, fem, dsif, growth);
    const fracture::ElasticConstants &material     = prepared.material;
    const double                      density      = prepared.density;
    const bool                        is_dynamic   = prepared.is_dynamic;
    const double                      end_time     = prepared.end_time;
    const fracture::WaveSpeeds       &speeds       = prepared.speeds;
    const FemMeshOptions             &mesh_options = prepared.mesh_options;
    dealii::Triangulation<2>                          triangulation;
    std::map<std::string, dealii::types::boundary_id> ids;
    const geometry::Domain plate = create_cracked_mesh(mesh_options, triangulation, ids);

    std::vector<fracture::TipFrame> frames;
    for (const auto &crack : plate.cracks)
      for (std::size_t t = 0; t < crack.tips.size(); ++t)
        frames.emplace_back(crack.tips[t], crack.tip_directions[t]);
    for (const auto &frame : frames)
      for (const auto &d : dsif.domains)
        validate_q_domain(plate, frame, d);
    const growth::PrescribedGrowth running(growth, plate);
    using internal::TipNow;
    const auto tips_now = [&](const double t) { return internal::tips_now(frames, running, t); };

    ElasticModel<2> model(triangulation, material, density, fem.degree, fem.solver,
                          fem.solver_tolerance);
    const auto &loads = case_parameters.loads;
    for (const auto &t : loads.tractions)
      model.add_traction(edge_id(ids, t.edge, "Loads/Tractions"), {t.tx, t.ty});
    for (const auto &e : loads.clamped_edges)
      model.add_dirichlet(edge_id(ids, e, "Loads/Clamped edges"), true, true);
    for (const auto &e : loads.fixed_x_edges)
      model.add_dirichlet(edge_id(ids, e, "Loads/Fixed x edges"), true, false);
    for (const auto &e : loads.fixed_y_edges)
      model.add_dirichlet(edge_id(ids, e, "Loads/Fixed y edges"), false, true);
    const bool constrained =
      !loads.clamped_edges.empty() || !loads.fixed_x_edges.empty() || !loads.fixed_y_edges.empty();
    if (!is_dynamic && !constrained)
      model.constrain_rigid_body_modes();
    model.setup_system();
    model.assemble_system();

    // Ties of the running paths' node pairs, released when the tip reaches them.
    std::size_t n_ties = 0;
    if (!mesh_options.paths.empty())
      {
        auto ties = internal::running_ties(model.node_pairs(ids.at(path_boundary_name)), running,
                                           plate, end_time, fem.tip_element_size);
        n_ties = ties.size();
        model.set_ties(std::move(ties));
      }

    namespace fs = std::filesystem;
    std::error_code error;
    fs::create_directories(output_directory, error);
    require(fs::is_directory(output_directory),
            "cannot create the output directory '" + output_directory + "'");
    const std::string csv_name = (fs::path(output_directory) / "fem_dsif.csv").string();
    require(std::isfinite(checkpoint.interval) && checkpoint.interval >= 0.,
            "Output/Checkpoint interval must be >= 0 (s)");
    require(is_dynamic || (checkpoint.interval == 0. && !checkpoint.restart),
            "checkpoints and --restart need Time/Analysis = dynamic");
    if (checkpoint.restart)
      require(fs::is_regular_file(csv_name), "cannot restart: '" + csv_name + "' is missing");
    std::ofstream csv(csv_name, checkpoint.restart ? std::ios::out | std::ios::app :
                                                     std::ios::out | std::ios::trunc);
    require(csv.good(), "cannot open '" + csv_name + "' for writing");
    if (!checkpoint.restart)
      csv << "time,tip,domain,K_I,K_II,K_I_norm,K_II_norm,tip_x,tip_y,speed\n";
    csv << std::setprecision(static_cast<int>(dsif.significant_digits));
    csv.flush();
    const double norm = dsif.reference_stress * std::sqrt(M_PI * dsif.normalisation_length);
    // The rows of one output time are computed on a second thread from a
    // snapshot of the fields, while the time loop goes on (the model only
    // reads its DoFHandler there); one output is in flight at a time.
    double                 dsif_seconds = 0., dsif_wait_seconds = 0., field_seconds = 0.;
    dealii::Vector<double> snapshot_displacement, snapshot_acceleration, snapshot_velocity;
    std::future<void>      pending;
    const auto             finish_rows = [&] {
      if (!pending.valid())
        return;
      const auto wait_start = clock::now();
      pending.get(); // rethrows what the worker threw
      dsif_wait_seconds += seconds(wait_start, clock::now());
    };
    const auto write_rows = [&](const double t) {
      finish_rows();
      snapshot_displacement = model.displacement();
      const bool with_inertia = model.is_dynamic();
      if (with_inertia)
        snapshot_acceleration = model.acceleration();
      const std::vector<TipNow> now = tips_now(t);
      bool                      moving = false;
      for (const auto &tip : now)
        moving = moving || tip.speed > 0.;
      if (moving)
        snapshot_velocity = model.velocity();
      pending = std::async(std::launch::async, [&, t, with_inertia, now] {
        const auto         rows_start = clock::now();
        std::ostringstream text;
        const int          digits = static_cast<int>(dsif.significant_digits);
        for (std::size_t tip = 0; tip < now.size(); ++tip)
          for (const auto &d : dsif.domains)
            {
              const fracture::SifPair K = model.interaction_integral(
                now[tip].frame, d, snapshot_displacement, with_inertia ? &snapshot_acceleration : nullptr,
                nullptr, now[tip].speed > 0. ? &snapshot_velocity : nullptr, now[tip].speed,
                std::min(fem.near_tip_exclusion * fem.tip_element_size, d.inner_radius()));
              if (!std::isfinite(K.K_I) || !std::isfinite(K.K_II))
                {
                  std::ostringstream message;
                  message << "the FEM DSIF of tip " << tip << ", q-domain " << d.name
                          << ", is not finite at t = " << t
                          << " s; fem_dsif.csv keeps the rows before it";
                  throw InstabilityError(message.str());
                }
              text << std::setprecision(10) << t << std::setprecision(digits) << ',' << tip
                   << ',' << d.name << ',' << K.K_I << ',' << K.K_II << ','
                   << K.K_I / norm << ',' << K.K_II / norm << ',' << now[tip].frame.tip.x << ','
                   << now[tip].frame.tip.y << ',' << now[tip].speed << '\n';
            }
        csv << text.str();
        csv.flush();
        require(csv.good(), "cannot write to '" + csv_name + "'");
        dsif_seconds += seconds(rows_start, clock::now());
      });
    };

    // The field files too are written on a second thread from a snapshot
    // (the index after each file); one file is in flight at a time.
    const auto &output = case_parameters.output;
    std::vector<std::pair<double, std::string>> pvd;
    unsigned int                                n_fields = 0;
    dealii::Vector<double>                      field_displacement, field_velocity;
    std::future<void>                           pending_fields;
    const auto finish_fields = [&] {
      if (pending_fields.valid())
        pending_fields.get(); // rethrows what the writer threw
    };
    const auto write_fields = [&](const double t) {
      if (!output.write_fields)
        return;
      finish_fields();
      field_displacement     = model.displacement();
      field_velocity         = model.velocity();
      const std::string name = internal::field_file_name(n_fields++, false);
      pending_fields         = std::async(std::launch::async, [&, t, name] {
        const auto field_start = clock::now();
        model.output_results((fs::path(output_directory) / name).string(), field_displacement,
                             field_velocity);
        pvd.emplace_back(t, name);
        internal::write_field_index(output_directory, pvd);
        field_seconds += seconds(field_start, clock::now());
      });
    };

    FemRunSummary summary;
    summary.n_cells = triangulation.n_active_cells();
    summary.n_dofs  = model.n_dofs();
    std::cout << "FEM: " << summary.n_cells << " cells, degree " << fem.degree << ", "
              << summary.n_dofs << " DoFs, " << frames.size() << " tips, solver " << fem.solver
              << std::endl;

    if (!is_dynamic)
      {
        const double factor = loads.time_factor(end_time);
        model.solve_static(factor);
        summary.setup_seconds = seconds(start, clock::now());
        write_rows(end_time);
        finish_rows();
        write_fields(end_time);
        finish_fields();
        summary.total_seconds = seconds(start, clock::now());
        std::cout << "FEM: static solve, load factor " << factor << ", " << summary.total_seconds
                  << " s" << std::endl;
        return summary;
      }

    const double c_d = speeds.dilatational;
    double dt = fem.time_step > 0. ? fem.time_step :
                                     default_time_step(fem.courant_number, fem.element_size,
                                                       fem.degree, c_d);
    const unsigned int n_steps =
      end_time > 0. ?
        static_cast<unsigned int>(parameters::step_count(
          end_time, dt, fem.time_step > 0. ? "FEM/Time step" : "FEM/Courant number")) :
        0;
    if (n_steps > 0)
      dt = end_time / n_steps;
    summary.time_step = dt;
    std::cout << "FEM: Newmark average acceleration, dt = " << dt << " s ("
              << (fem.time_step > 0. ? "given" : "Courant rule") << "), " << n_steps
              << " steps to " << end_time << " s" << std::endl;
    const auto   loop_start = clock::now();
    double       next_row   = 0.;
    double       next_field = output.field_interval > 0. ? 0. : end_time;
    const double eps_time   = 1e-3 * dt;
    const auto   observer   = [&](const unsigned int step, const double t) {
      if (step == 0)
        {
          summary.setup_seconds = seconds(start, clock::now());
        }
      if (t >= next_row - eps_time || step == n_steps)
        {
          write_rows(t);
          next_row = dsif.output_interval > 0. ? next_row + dsif.output_interval : t;
          while (dsif.output_interval > 0. && next_row <= t + eps_time)
            next_row += dsif.output_interval;
        }
      if (t >= next_field - eps_time || (step == n_steps && output.field_interval > 0.))
        {
          write_fields(t);
          next_field = output.field_interval > 0. ? next_field + output.field_interval :
                                                    std::numeric_limits<double>::max();
          while (next_field <= t + eps_time)
            next_field += output.field_interval;
        }
    };
    // The time loop of ElasticModel::run(), with checkpoints: the model's
    // state, the step, the output times and the length of fem_dsif.csv
    // (its rows of that time written first), atomically.
    model.initialise_dynamics(dt, loads.time_factor(0.));
    unsigned int step            = 0;
    double       next_checkpoint = checkpoint.interval > 0. ? checkpoint.interval :
                                                              std::numeric_limits<double>::max();
    const std::string checkpoint_name = restart::checkpoint_file(output_directory);
    const auto write_checkpoint = [&] {
      finish_rows();
      finish_fields();
      csv.flush();
      restart::Writer w("fem");
      internal::run_fingerprint(&w, nullptr, checkpoint, n_steps);
      model.save_dynamic_state(w);
      internal::OutputState state{step, next_row, next_field, {}, next_checkpoint,
                                  std::uint64_t(fs::file_size(csv_name))};
      for (const auto &entry : pvd)
        state.field_times.push_back(entry.first);
      state.put(w);
      w.commit(checkpoint_name);
      std::cout << "  checkpoint at step " << step << " (t = " << model.time()
                << " s): " << checkpoint_name << std::endl;
    };
    if (checkpoint.restart)
      {
        restart::Reader r(checkpoint_name, "fem");
        internal::run_fingerprint(nullptr, &r, checkpoint, n_steps);
        model.load_dynamic_state(r);
        internal::OutputState state;
        state.get(r);
        step            = state.step;
        next_row        = state.next_row;
        next_field      = state.next_field;
        next_checkpoint = state.next_checkpoint;
        const std::uint64_t length = state.csv_length;
        pvd      = internal::field_index(output_directory, state.field_times, false);
        n_fields = static_cast<unsigned int>(pvd.size());
        csv.close();
        restart::cut_back(csv_name, length);
        csv.open(csv_name, std::ios::out | std::ios::app);
        require(csv.good(), "cannot open '" + csv_name + "' for writing");
        csv << std::setprecision(static_cast<int>(dsif.significant_digits));
        std::cout << "FEM: restarted from " << checkpoint_name << " at step " << step << " of "
                  << n_steps << " (t = " << model.time() << " s)" << std::endl;
      }
    else
      observer(0, 0.);
    if (checkpoint.restart && step >= n_steps)
      std::cout << "FEM: the run in " << output_directory << " is complete: nothing to restart"
                << std::endl;
    // The energy balance (without ties: the released forces of a running
    // tip do work on the opening that is not booked) and the NaN check.
    double worst_balance  = 0.; // since the start of this process
    bool   balance_warned = false;
    const auto check_energy = [&] {
      if (n_ties > 0)
        return;
      const auto   e     = model.energy();
      const double error = e.balance_error();
      if (std::abs(error) > std::abs(worst_balance))
        worst_balance = error;
      if (std::abs(error) > case_parameters.output.energy_tolerance && !balance_warned)
        {
          balance_warned = true;
          std::cout << "warning: the FEM energy balance drifts by " << std::setprecision(3)
                    << 100. * error << " % of the work of the loads at step " << step
                    << " (t = " << model.time() << " s), beyond Output/Energy tolerance = "
                    << 100. * case_parameters.output.energy_tolerance << " %: kinetic "
                    << e.kinetic << ", strain " << e.strain << ", work " << e.external_work
                    << " J/m" << std::setprecision(6) << std::endl;
        }
    };
    while (step < n_steps && model.time() < end_time - 1e-3 * dt)
      {
        model.do_timestep(loads.time_factor(model.time() + dt));
        ++step;
        // NaN + anything is NaN, inf - inf too: one sum per field tells
        if (!std::isfinite(model.displacement().mean_value()) ||
            !std::isfinite(model.velocity().mean_value()) ||
            !std::isfinite(model.acceleration().mean_value()))
          {
            std::ostringstream message;
            message << "the FEM run went unstable at step " << step << " (t = " << model.time()
                    << " s): a displacement, velocity or acceleration is not finite";
            throw InstabilityError(message.str());
          }
        if (step % 10 == 0 || step == n_steps)
          check_energy();
        observer(step, model.time());
        if (model.time() >= next_checkpoint - eps_time && step < n_steps)
          {
            while (next_checkpoint <= model.time() + eps_time)
              next_checkpoint += checkpoint.interval;
            write_checkpoint();
          }
      }
    if (checkpoint.interval > 0. && !(checkpoint.restart && step == 0))
      write_checkpoint(); // the end: a restart of a finished run does nothing
    finish_rows();
    finish_fields();
    summary.n_steps          = n_steps;
    summary.energy_balance   = n_ties > 0 ? std::numeric_limits<double>::quiet_NaN() : worst_balance;
    summary.energy_warning   = balance_warned;
    summary.total_seconds    = seconds(start, clock::now());
    summary.seconds_per_step = n_steps > 0 ? seconds(loop_start, clock::now()) / n_steps : 0.;
    summary.solve_seconds    = model.solve_seconds();
    summary.dsif_seconds      = dsif_seconds;
    summary.dsif_wait_seconds = dsif_wait_seconds;
    summary.field_seconds     = field_seconds;
    summary.n_ties            = n_ties;
    summary.n_releases        = model.releases().size();
    summary.tie_setup_seconds = model.tie_setup_seconds();
    summary.release_seconds   = model.release_seconds();
    summary.tie_step_seconds  = model.tie_step_seconds();
    for (const auto &r : model.releases())
      summary.releases.push_back({r.position, r.release_time, r.step_time});
    if (n_ties > 0)
      std::cout << "FEM: running tips: " << n_ties << " node pairs tied, " << summary.n_releases
                << " released (Schur complement of the ties " << summary.tie_setup_seconds
                << " s once; releases and force ramps " << summary.release_seconds
                << " s in all; multipliers " << summary.tie_step_seconds
                << " s in the steps; no refactorisation)" << std::endl;
    std::cout << "FEM: " << n_steps << " steps, " << summary.seconds_per_step << " s/step, total "
              << summary.total_seconds << " s (setup " << summary.setup_seconds
              << " s, back-substitutions " << summary.solve_seconds << " s, DSIF "
              << summary.dsif_seconds << " s, field files " << summary.field_seconds << " s)";
    if (n_ties == 0)
      std::cout << "; energy balance within " << std::setprecision(3)
                << 100. * std::abs(worst_balance) << " % of the work of the loads"
                << (balance_warned ? " (ABOVE Output/Energy tolerance)" : "") << std::setprecision(6);
    std::cout << std::endl;
    std::cout << "FEM: interaction integral " << summary.dsif_seconds << " s of " << summary.total_seconds
              << " s (" << std::setprecision(3) << 100. * summary.dsif_seconds / summary.total_seconds
              << " %) on a second thread, of which the time loop waited " << std::setprecision(6)
              << summary.dsif_wait_seconds << " s" << std::endl;
    return summary;
  }
} // namespace peridsif::fem
