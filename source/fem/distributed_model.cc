/**
 * @file distributed_model.cc
 * run_fem_distributed(): the FEM model of run_fem() (dynamic or static)
 * over the processes of MPI_COMM_WORLD. A parallel::shared::Triangulation
 * (every process holds the whole mesh, METIS partitions the cells), PETSc
 * matrices and vectors distributed by the locally owned DoFs, the Newmark
 * effective matrix (or K) factorised once by MUMPS (or, FEM/Solver =
 * cg-amg, CG with hypre's BoomerAMG set up once on it), the interaction
 * integral's samples gathered in the order of the one-process run, and the
 * fields written in pieces (one .vtu per process, a .pvtu record).
 */
#include <peridsif/base/exceptions.h>
#include <peridsif/fem/elastic_model.h>
#include <peridsif/fem/fem_mesh.h>
#include <peridsif/fem/run_fem.h>
#include <peridsif/fracture/interaction_integral.h>
#include <peridsif/fracture/tip_frame.h>
#include <peridsif/restart/checkpoint.h>

#include "fem_internal.h"

#include <deal.II/base/index_set.h>
#include <deal.II/base/mpi.h>
#include <deal.II/base/quadrature_lib.h>
#include <deal.II/distributed/shared_tria.h>
#include <deal.II/dofs/dof_handler.h>
#include <deal.II/dofs/dof_tools.h>
#include <deal.II/fe/fe_q.h>
#include <deal.II/fe/fe_system.h>
#include <deal.II/fe/fe_values.h>
#include <deal.II/fe/mapping_q.h>
#include <deal.II/lac/affine_constraints.h>
#include <deal.II/lac/dynamic_sparsity_pattern.h>
#include <deal.II/lac/petsc_precondition.h>
#include <deal.II/lac/petsc_solver.h>
#include <deal.II/lac/petsc_sparse_matrix.h>
#include <deal.II/lac/petsc_vector.h>
#include <deal.II/lac/solver_cg.h>
#include <deal.II/lac/solver_control.h>
#include <deal.II/lac/sparsity_tools.h>
#include <deal.II/lac/vector.h>
#include <deal.II/numerics/data_out.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <limits>
#include <memory>
#include <sstream>

namespace peridsif::fem
{
  namespace
  {
    using dealii::types::global_dof_index;
    using PetscVector = dealii::PETScWrappers::MPI::Vector;
    using PetscMatrix = dealii::PETScWrappers::MPI::SparseMatrix;

    /// Throw peridsif::Error(@p message) on every process unless @p ok on rank 0 (collective).
    void require_on_root(const bool ok, const std::string &message, const MPI_Comm comm)
    {
      int flag = ok ? 1 : 0;
      MPI_Bcast(&flag, 1, MPI_INT, 0, comm);
      require(flag == 1, message);
    }

    /**
     * The elastodynamic model of ElasticModel (same weak form, mass,
     * Newmark average acceleration, quadrature rules of the samples),
     * distributed: each process assembles its locally owned cells, PETSc
     * holds the matrices by the owned DoFs, MUMPS factorises M + dt^2/4 K
     * (or K, solve_static()) once, or (@p iterative) BoomerAMG is set up on it
     * once and each solve is CG to @p solver_tolerance of |b|, as
     * ElasticModel's cg-amg. Zero Dirichlet values only (as run_fem()).
     */
    class DistributedModel
    {
    public:
      DistributedModel(const MPI_Comm comm, const dealii::parallel::shared::Triangulation<2> &triangulation,
                       const fracture::ElasticConstants &material, const double density,
                       const unsigned int degree, const bool iterative, const double solver_tolerance)
        : comm(comm)
        , triangulation(triangulation)
        , material(material)
        , density(density)
        , degree(degree)
        , fe(dealii::FE_Q<2>(degree), 2)
        , mapping(1)
        , dof_handler(triangulation)
        , iterative(iterative)
        , solver_tolerance(solver_tolerance)
      {
        require(degree == 1 || degree == 2, "the FEM degree must be 1 or 2, got " + std::to_string(degree));
        require(std::isfinite(density) && density > 0., "the FEM density must be > 0 (kg/m^3)");
      }
      ~DistributedModel()
      {
        direct_solver.reset();
        amg.reset();
        dof_handler.clear();
      }

      void add_traction(const dealii::types::boundary_id id, const Point2 &value)
      {
        tractions.push_back({id, value});
      }
      void add_dirichlet(const dealii::types::boundary_id id, const bool x, const bool y)
      {
        dirichlet.push_back({id, x, y});
      }

      /// Number the DoFs (before set_serial_numbering() and setup_system()).
      void distribute_dofs() { dof_handler.distribute_dofs(fe); }

      /**
       * Fix @p dofs (this model's numbering) to zero, before setup_system():
       * the DoFs of ElasticModel::rigid_body_dofs() mapped by
       * distributed_dof(), for a static solve without constrained edges.
       */
      void constrain_dofs(const std::vector<global_dof_index> &dofs) { fixed_dofs = dofs; }

      /// The constraints, the sparsity pattern, the matrices and vectors (after distribute_dofs()).
      void setup_system()
      {
        owned = dof_handler.locally_owned_dofs();
        dealii::DoFTools::extract_locally_active_dofs(dof_handler, active);
        setup_constraints();
        dealii::DynamicSparsityPattern dsp(active);
        dealii::DoFTools::make_sparsity_pattern(dof_handler, dsp, constraints, false);
        dealii::SparsityTools::distribute_sparsity_pattern(dsp, owned, comm, active);
        for (PetscMatrix *m : {&stiffness_matrix, &mass_matrix, &effective_matrix})
          m->reinit(owned, owned, dsp, comm);
        for (PetscVector *v : {&unit_load, &solution, &velocity_vector, &acceleration_vector, &predictor, &rhs})
          v->reinit(owned, comm);
        // the samples of a cell may be taken on any process (see local_samples())
        const dealii::IndexSet all = dealii::complete_index_set(dof_handler.n_dofs());
        ghosted_solution.reinit(owned, all, comm);
        ghosted_acceleration.reinit(owned, all, comm);
        ghosted_velocity.reinit(owned, all, comm);
      }

      /// K, M and the unit load f on the locally owned cells, as ElasticModel::assemble_system().
      void assemble_system()
      {
        internal::CellAssembler<2>    assembler(mapping, fe, degree, material, density);
        std::vector<global_dof_index> dofs(fe.n_dofs_per_cell());
        for (const auto &cell : dof_handler.active_cell_iterators())
          {
            if (!cell->is_locally_owned())
              continue;
            assembler.compute(cell, tractions);
            cell->get_dof_indices(dofs);
            constraints.distribute_local_to_global(assembler.stiffness, dofs, stiffness_matrix);
            constraints.distribute_local_to_global(assembler.mass, dofs, mass_matrix);
            constraints.distribute_local_to_global(assembler.load, dofs, unit_load);
          }
        stiffness_matrix.compress(dealii::VectorOperation::add);
        mass_matrix.compress(dealii::VectorOperation::add);
        unit_load.compress(dealii::VectorOperation::add);
      }

      /// As ElasticModel::initialise_dynamics(): a_0 = M^-1 g(0) f, then MUMPS factorises M + dt^2/4 K (or AMG on it).
      void initialise_dynamics(const double time_step, const double initial_load_factor)
      {
        require(std::isfinite(time_step) && time_step > 0., "the FEM time step must be > 0");
        dt = time_step;
        effective_matrix = 0.;
        effective_matrix.add(1., mass_matrix);
        effective_matrix.add(0.25 * dt * dt, stiffness_matrix);
        solution        = 0.;
        velocity_vector = 0.;
        rhs             = unit_load;
        rhs *= initial_load_factor;
        acceleration_vector = 0.;
        if (rhs.l2_norm() > 0.)
          {
            dealii::SolverControl               control(2000, 1e-13 * rhs.l2_norm(), false, false);
            dealii::SolverCG<PetscVector>       cg(control);
            dealii::PETScWrappers::PreconditionJacobi jacobi(mass_matrix);
            cg.solve(mass_matrix, acceleration_vector, rhs, jacobi);
            constraints.set_zero(acceleration_vector);
          }
        prepare_solver(effective_matrix);
        current_time     = 0.;
        dynamic          = true;
        external_work    = 0.;
        load_work        = 0.;
        last_load_factor = initial_load_factor;
        if (!ties.empty())
          setup_ties();
      }

      /**
       * As ElasticModel::solve_static() (zero Dirichlet values; the loads'
       * balance checked on the one-process model): K u = load_factor f by
       * MUMPS (Cholesky) or CG with BoomerAMG from u = 0, v = a = 0.
       */
      void solve_static(const double load_factor)
      {
        rhs = unit_load;
        rhs *= load_factor;
        prepare_solver(stiffness_matrix);
        solution = 0.;
        solve(solution, rhs);
        constraints.set_zero(solution);
        velocity_vector     = 0.;
        acceleration_vector = 0.;
        current_time        = 0.;
        dynamic             = false;
      }

      /// Whether the fields are those of a dynamic run (initialise_dynamics()), not of solve_static().
      bool is_dynamic() const { return dynamic; }

      /**
       * The one-process DoF numbering: @p serial, a DoFHandler with this FE
       * on a serial copy of the mesh (the cells in the same order), numbers
       * the DoFs as the one-process model does; each DoF's number there is
       * taken cell by cell. For the ties and the checkpoints.
       */
      void set_serial_numbering(const dealii::DoFHandler<2> &serial)
      {
        require(serial.n_dofs() == dof_handler.n_dofs(),
                "the one-process numbering has another number of DoFs");
        to_serial.assign(dof_handler.n_dofs(), dealii::numbers::invalid_dof_index);
        std::vector<global_dof_index> here(fe.n_dofs_per_cell()), there(fe.n_dofs_per_cell());
        auto                          other = serial.begin_active();
        for (const auto &cell : dof_handler.active_cell_iterators())
          {
            cell->get_dof_indices(here);
            other->get_dof_indices(there);
            for (unsigned int i = 0; i < here.size(); ++i)
              to_serial[here[i]] = there[i];
            ++other;
          }
        for (const global_dof_index d : to_serial)
          require(d != dealii::numbers::invalid_dof_index, "a DoF lies on no cell");
        from_serial.assign(dof_handler.n_dofs(), 0);
        for (global_dof_index d = 0; d < dof_handler.n_dofs(); ++d)
          from_serial[to_serial[d]] = d;
      }

      /// The DoF of the one-process numbering @p serial_dof (after set_serial_numbering()).
      global_dof_index distributed_dof(const global_dof_index serial_dof) const
      {
        return from_serial[serial_dof];
      }

      using Tie = ElasticModel<2>::Tie;
      using Release = ElasticModel<2>::Release;
      /// As ElasticModel::set_ties() (the DoFs in this model's numbering), before initialise_dynamics().
      void set_ties(std::vector<Tie> new_ties)
      {
        internal::check_and_order_ties(new_ties, constraints, dof_handler.n_dofs());
        ties     = std::move(new_ties);
        n_active = ties.size();
        ramping.clear();
        release_log.clear();
        // the two DoFs of each row r (first, second), and where this process holds them
        tie_local.clear();
        const PetscInt begin = owned.n_elements() > 0 ? static_cast<PetscInt>(owned.nth_index_in_set(0)) : 0;
        for (std::size_t r = 0; r < 2 * ties.size(); ++r)
          for (const global_dof_index dof : {ties[r / 2].nodes.first[r % 2], ties[r / 2].nodes.second[r % 2]})
            tie_local.push_back(owned.is_element(dof) ? static_cast<PetscInt>(dof) - begin : -1);
      }
      const std::vector<Release> &releases() const { return release_log; }
      double tie_setup_seconds() const { return tie_setup_time; }
      double release_seconds() const { return release_time_spent; }
      double tie_step_seconds() const { return tie_step_time; }

      /**
       * As ElasticModel::do_timestep(), with its ties (ElasticModel's
       * do_tied_timestep()): the same releases, released forces and
       * multipliers in the same order, from the fields at the tied DoFs
       * gathered to every process, so that every process holds the same
       * multipliers.
       */
      void do_timestep(const double load_factor)
      {
        using clock           = std::chrono::steady_clock;
        const double t_new    = current_time + dt;
        const double beta_dt2 = 0.25 * dt * dt;
        const std::size_t m   = 2 * ties.size();
        const auto release_start = clock::now();
        while (n_active > 0 && ties[n_active - 1].release_time <= t_new)
          {
            --n_active;
            ramping.push_back({n_active, multipliers[2 * n_active], multipliers[2 * n_active + 1]});
            multipliers[2 * n_active] = multipliers[2 * n_active + 1] = 0.;
            release_log.push_back({ties[n_active].release_time, t_new, ties[n_active].nodes.position});
          }
        predictor = solution;
        predictor.add(dt, velocity_vector, beta_dt2, acceleration_vector);
        velocity_vector.add(0.5 * dt, acceleration_vector);
        stiffness_matrix.vmult(rhs, predictor);
        rhs.sadd(-1., load_factor, unit_load);
        if (!ramping.empty())
          {
            PetscScalar *b;
            VecGetArray(rhs, &b);
            for (std::size_t k = 0; k < ramping.size();)
              {
                const std::size_t t      = ramping[k].tie;
                const double      factor = internal::ramp_factor(ties[t], t_new);
                if (factor == 0.)
                  {
                    ramping[k] = ramping.back();
                    ramping.pop_back();
                    continue;
                  }
                add_at_row(b, 2 * t, -factor * ramping[k].force_x);
                add_at_row(b, 2 * t + 1, -factor * ramping[k].force_y);
                ++k;
              }
            VecRestoreArray(rhs, &b);
          }
        release_time_spent += std::chrono::duration<double>(clock::now() - release_start).count();
        constraints.set_zero(rhs);
        solve(acceleration_vector, rhs);
        const std::size_t n_rows = 2 * n_active;
        if (n_rows > 0)
          {
            const auto tie_start = clock::now();
            // c = B_C a0 + B_C u* / (dt^2/4), the multipliers, r - B_C^T lambda
            const std::vector<double> a0 = at_ties(acceleration_vector), u = at_ties(predictor);
            for (std::size_t r = 0; r < n_rows; ++r)
              work[r] = a0[2 * r] - a0[2 * r + 1] + (u[2 * r] - u[2 * r + 1]) / beta_dt2;
            internal::tie_multipliers(schur_factor, m, n_rows, work, multipliers);
            tied_rhs = rhs;
            PetscScalar *b;
            VecGetArray(tied_rhs, &b);
            for (std::size_t r = 0; r < n_rows; ++r)
              add_at_row(b, r, -multipliers[r]);
            VecRestoreArray(tied_rhs, &b);
            tie_step_time += std::chrono::duration<double>(clock::now() - tie_start).count();
            solve(acceleration_vector, tied_rhs);
          }
        constraints.set_zero(acceleration_vector);
        solution = predictor;
        solution.add(beta_dt2, acceleration_vector);
        velocity_vector.add(0.5 * dt, acceleration_vector);
        current_time = t_new;
        const std::array<double, 2> sums = step_sums();
        external_work += 0.5 * (last_load_factor + load_factor) * (sums[0] - load_work);
        load_work        = sums[0];
        fields_finite    = std::isfinite(sums[1]);
        last_load_factor = load_factor;
      }

      /**
       * The state of ElasticModel::save_dynamic_state(), in its records and
       * the one-process DoF order (after set_serial_numbering()): the fields
       * gathered to rank 0, which writes with @p writer (null on the other
       * ranks); @p system_hashes: ElasticModel::system_hashes() of the
       * one-process model of this mesh. Collective.
       */
      void save_dynamic_state(restart::Writer *writer, const std::array<std::uint64_t, 2> &system_hashes) const
      {
        const std::vector<double> u = serial_order(solution), v = serial_order(velocity_vector),
                                  a = serial_order(acceleration_vector);
        if (!writer)
          return;
        restart::Writer &w = *writer;
        internal::model_fingerprint(&w, nullptr, dof_handler.n_dofs(), system_hashes, ties.size(), dt);
        w.put("time", current_time);
        w.put("displacement", u);
        w.put("velocity", v);
        w.put("acceleration", a);
        internal::put_tie_records(w, n_active, multipliers, ramping, release_log);
        w.put("work and last load", std::vector<double>{external_work, last_load_factor});
      }

      /// ElasticModel::load_dynamic_state() on every process (each takes its DoFs' entries).
      void load_dynamic_state(restart::Reader &r, const std::array<std::uint64_t, 2> &system_hashes)
      {
        internal::model_fingerprint(nullptr, &r, dof_handler.n_dofs(), system_hashes, ties.size(), dt);
        current_time = r.get_double("time");
        for (PetscVector *v : {&solution, &velocity_vector, &acceleration_vector})
          {
            const std::vector<double> values =
              r.get_doubles(v == &solution ? "displacement" : v == &velocity_vector ? "velocity" : "acceleration");
            require(values.size() == dof_handler.n_dofs(),
                    "the checkpoint '" + r.file() + "' holds a field of another size");
            PetscScalar *x;
            VecGetArray(*v, &x);
            std::size_t k = 0;
            for (const global_dof_index d : owned)
              x[k++] = values[to_serial[d]];
            VecRestoreArray(*v, &x);
          }
        internal::get_tie_records(r, ties.size(), n_active, multipliers, ramping, release_log);
        const auto work_and_load = r.get_doubles("work and last load");
        require(work_and_load.size() == 2, "the checkpoint '" + r.file() + "' is malformed (work)");
        external_work    = work_and_load[0];
        last_load_factor = work_and_load[1];
        load_work        = step_sums()[0];
      }

      ElasticModel<2>::Energy energy() const
      {
        ElasticModel<2>::Energy e;
        e.kinetic       = 0.5 * mass_matrix.matrix_norm_square(velocity_vector);
        e.strain        = 0.5 * stiffness_matrix.matrix_norm_square(solution);
        e.external_work = external_work;
        return e;
      }

      /// Whether every displacement, velocity and acceleration is finite after the last step (the same on every process).
      bool finite() const { return fields_finite; }

      /// Bring the fields the samples read to the DoFs of the locally owned cells.
      void update_ghosts(const bool with_velocity)
      {
        ghosted_solution     = solution;
        ghosted_acceleration = acceleration_vector;
        if (with_velocity)
          ghosted_velocity = velocity_vector;
      }

      /// Per cell of local_samples(): its active index, its number of samples, then per
      /// sample x, y, JxW, the displacement gradient (4) and the acceleration (2), and
      /// @p with_velocity the velocity (2) and its gradient (4).
      static unsigned int per_sample(const bool with_velocity) { return with_velocity ? 15 : 9; }

      /**
       * The samples of ElasticModel::samples(frame, domain) (the same cells,
       * rules and fields as the one-process model) in this process's share
       * of the cells that meet the support: the k-th of them, in the order of
       * the active cells, on rank k mod N, whoever owns it (every process has
       * the whole mesh and, after update_ghosts(), every DoF of the fields),
       * so that the work is spread evenly however the partition falls about
       * the tips. Packed cell by cell; @p tip_in_mesh: whether one of these
       * cells holds the tip. Not collective.
       */
      std::vector<double> local_samples(const fracture::TipFrame &frame, const fracture::QDomain &domain,
                                        const bool with_velocity, bool &tip_in_mesh) const
      {
        domain.validate();
        internal::CellSampler<2> sampler(mapping, fe, degree, frame, domain);
        std::vector<double>      local;
        tip_in_mesh                = false;
        const unsigned int rank    = dealii::Utilities::MPI::this_mpi_process(comm);
        const unsigned int n_ranks = dealii::Utilities::MPI::n_mpi_processes(comm);
        unsigned int       k       = 0;
        for (const auto &cell : dof_handler.active_cell_iterators())
          {
            if (!sampler.meets_support(cell) || k++ % n_ranks != rank)
              continue;
            const std::size_t head = local.size();
            local.push_back(static_cast<double>(cell->active_cell_index()));
            local.push_back(0.);
            sampler.sample(cell, ghosted_solution, &ghosted_acceleration,
                           with_velocity ? &ghosted_velocity : nullptr, tip_in_mesh,
                           [&](const Point2 &x, const double JxW, const unsigned int q) {
                             const auto &g = sampler.gradients[q];
                             const auto &a = sampler.accelerations[q];
                             local.insert(local.end(), {x.x, x.y, JxW, g[0][0], g[0][1], g[1][0],
                                                        g[1][1], a[0], a[1]});
                             if (with_velocity)
                               {
                                 const auto &v = sampler.velocities[q];
                                 const auto &h = sampler.velocity_gradients[q];
                                 local.insert(local.end(),
                                              {v[0], v[1], h[0][0], h[0][1], h[1][0], h[1][1]});
                               }
                             local[head + 1] += 1.;
                           });
            if (local[head + 1] == 0.)
              local.resize(head);
          }
        return local;
      }

      /**
       * The local_samples() of every process gathered on rank @p owner, in
       * the order of the cells' active index, the order of
       * ElasticModel::samples() (each cell is sampled on one process). Empty
       * on the other ranks. Collective.
       */
      fracture::Samples gather_samples(const std::vector<double> &local, const bool with_velocity,
                                       const unsigned int owner) const
      {
        const unsigned int rank    = dealii::Utilities::MPI::this_mpi_process(comm);
        const unsigned int n_ranks = dealii::Utilities::MPI::n_mpi_processes(comm);
        const int          count   = static_cast<int>(local.size());
        std::vector<int>   counts(rank == owner ? n_ranks : 0), offsets(rank == owner ? n_ranks + 1 : 0);
        MPI_Gather(&count, 1, MPI_INT, counts.data(), 1, MPI_INT, static_cast<int>(owner), comm);
        std::vector<double> all;
        if (rank == owner)
          {
            offsets[0] = 0;
            for (unsigned int r = 0; r < n_ranks; ++r)
              offsets[r + 1] = offsets[r] + counts[r];
            all.resize(offsets[n_ranks]);
          }
        MPI_Gatherv(local.data(), count, MPI_DOUBLE, all.data(), counts.data(), offsets.data(),
                    MPI_DOUBLE, static_cast<int>(owner), comm);
        fracture::Samples result;
        if (rank != owner)
          return result;
        // The cells in their global order.
        std::vector<std::pair<double, std::size_t>> cells; // active index, offset in all
        const std::size_t n_values = per_sample(with_velocity);
        for (std::size_t k = 0; k < all.size(); k += 2 + n_values * static_cast<std::size_t>(all[k + 1]))
          cells.emplace_back(all[k], k);
        std::sort(cells.begin(), cells.end());
        for (const auto &[index, k] : cells)
          {
            const auto n_samples = static_cast<std::size_t>(all[k + 1]);
            for (std::size_t s = 0; s < n_samples; ++s)
              {
                const double *d = all.data() + k + 2 + n_values * s;
                const Tensor2 grad{{d[3], d[4], d[5], d[6]}};
                result.position.push_back({d[0], d[1]});
                result.weight.push_back(d[2]);
                result.displacement_gradient.push_back(grad);
                result.stress.push_back(material.stress(grad));
                if (dynamic) // ElasticModel::samples() of a static solve: no inertia
                  {
                    result.acceleration.push_back({d[7], d[8]});
                    result.density.push_back(density);
                  }
                if (with_velocity)
                  {
                    result.velocity.push_back({d[9], d[10]});
                    result.velocity_gradient.push_back(Tensor2{{d[11], d[12], d[13], d[14]}});
                  }
              }
          }
        return result;
      }

      /**
       * ElasticModel::output_results() in pieces (collective): each process
       * writes its locally owned cells to @p directory/fem_fields_NNNN.R.vtu
       * (NNNN: @p counter, R: its rank) and rank 0 the record
       * fem_fields_NNNN.pvtu of the pieces; returns once every piece is closed.
       */
      void output_results(const std::string &directory, const unsigned int counter)
      {
        update_ghosts(true);
        internal::StressPostprocessor<2> stress(material);
        dealii::DataOut<2>               data_out; // on a parallel mesh: the locally owned cells
        data_out.attach_dof_handler(dof_handler);
        const std::vector<dealii::DataComponentInterpretation::DataComponentInterpretation>
          vector_field(2, dealii::DataComponentInterpretation::component_is_part_of_vector);
        data_out.add_data_vector(ghosted_solution, std::vector<std::string>(2, "displacement"),
                                 dealii::DataOut<2>::type_dof_data, vector_field);
        data_out.add_data_vector(ghosted_velocity, std::vector<std::string>(2, "velocity"),
                                 dealii::DataOut<2>::type_dof_data, vector_field);
        data_out.add_data_vector(ghosted_solution, stress);
        data_out.build_patches(mapping, degree);
        data_out.set_flags(internal::field_file_flags());
        std::string failure;
        try
          {
            data_out.write_vtu_with_pvtu_record(directory + "/", "fem_fields", counter, comm, 4);
          }
        catch (const std::exception &e)
          {
            failure = e.what();
          }
        int ok = failure.empty() ? 1 : 0, all_ok = 0; // also: every piece is closed
        MPI_Allreduce(&ok, &all_ok, 1, MPI_INT, MPI_MIN, comm);
        require(all_ok == 1, "cannot write the field file " + internal::field_file_name(counter, true) +
                               " or its pieces in '" + directory + "'" +
                               (failure.empty() ? "" : ": " + failure));
      }

      global_dof_index n_dofs() const { return dof_handler.n_dofs(); }
      double           time() const { return current_time; }
      double           factorisation_seconds() const { return factorisation_time; }
      double           solve_seconds() const { return solve_time; }
      /// The CG iterations per solve on average (cg-amg; 0 before the first solve).
      double mean_iterations() const
      {
        return n_solves > 0 ? static_cast<double>(n_iterations) / static_cast<double>(n_solves) : 0.;
      }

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
      };

      /// One reduction for a step's checks: f . u (the work of the loads) and the
      /// sum of u, v and a (NaN or inf if any entry is). Collective.
      std::array<double, 2> step_sums() const
      {
        double             local[2] = {0., 0.}, global[2] = {0., 0.};
        const PetscInt     n = static_cast<PetscInt>(solution.locally_owned_size());
        const PetscScalar *u, *v, *a, *f;
        VecGetArrayRead(solution, &u);
        VecGetArrayRead(velocity_vector, &v);
        VecGetArrayRead(acceleration_vector, &a);
        VecGetArrayRead(unit_load, &f);
        for (PetscInt i = 0; i < n; ++i)
          {
            local[0] += f[i] * u[i];
            local[1] += u[i] + v[i] + a[i];
          }
        VecRestoreArrayRead(unit_load, &f);
        VecRestoreArrayRead(acceleration_vector, &a);
        VecRestoreArrayRead(velocity_vector, &v);
        VecRestoreArrayRead(solution, &u);
        MPI_Allreduce(local, global, 2, MPI_DOUBLE, MPI_SUM, comm);
        return {{global[0], global[1]}};
      }

      /**
       * Make solve() solve with @p matrix (M + dt^2/4 K or K): MUMPS factorises
       * it, or BoomerAMG is set up on it (the time in factorisation_seconds()).
       *
       * BoomerAMG: symmetric_operator (symmetric smoothing, so that the
       * preconditioner is SPD and CG applies) and strong threshold 0.5, as
       * hypre advises for elasticity (on coarse case 1, 2 processes: operator
       * complexity 2.4 and 11.9 CG iterations per step, against 2.7 and 13.5
       * at the 2D default 0.25); the other data at their defaults. Scalar AMG,
       * not the systems form: deal.II 9.4's wrapper sets neither a block size
       * nor a near-null space, and deal.II fixes the PETSc matrix's layout
       * (block size 1) when it allocates it. The effective matrix at the
       * Courant step is dominated by M, so CG converges in a few iterations
       * anyway (the mean is printed); K alone (static) takes more.
       */
      void prepare_solver(const PetscMatrix &matrix)
      {
        const auto start = std::chrono::steady_clock::now();
        system_matrix    = &matrix;
        if (iterative)
          {
            dealii::PETScWrappers::PreconditionBoomerAMG::AdditionalData data;
            data.symmetric_operator = true;
            data.strong_threshold   = 0.5;
            amg = std::make_unique<dealii::PETScWrappers::PreconditionBoomerAMG>(comm, data);
            amg->initialize(matrix, data);
          }
        else
          {
            direct_solver = std::make_unique<dealii::PETScWrappers::SparseDirectMUMPS>(direct_control, comm);
            direct_solver->set_symmetric_mode(true);
            // The factorisation happens in the first solve; done here (the result is not used).
            PetscVector x(owned, comm);
            direct_solver->solve(matrix, x, unit_load);
          }
        factorisation_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      }

      /**
       * x = A^-1 b with the matrix of prepare_solver(): a MUMPS
       * back-substitution, or, as ElasticModel's cg-amg, deal.II's CG from
       * @p x (the last solution: the previous acceleration in a step) to a
       * residual |b - A x| <= tolerance |b| in at most 10000 iterations, and
       * peridsif::Error if it does not get there (the norms are global, so
       * every process throws alike). Collective.
       */
      void solve(PetscVector &x, const PetscVector &b)
      {
        const auto start = std::chrono::steady_clock::now();
        if (iterative)
          {
            dealii::SolverControl         control(10000, solver_tolerance * b.l2_norm(), false, false);
            dealii::SolverCG<PetscVector> cg(control);
            try
              {
                cg.solve(*system_matrix, x, b, *amg);
              }
            catch (const dealii::SolverControl::NoConvergence &e)
              {
                throw Error("the FEM cg-amg solver did not converge in " + std::to_string(e.last_step) +
                            " iterations (residual " + std::to_string(e.last_residual) + ")");
              }
            n_iterations += control.last_step();
            ++n_solves;
          }
        else
          direct_solver->solve(*system_matrix, x, b);
        solve_time += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      }

      /// b(first) += value, b(second) -= value for tie row @p r, where this process holds them (@p b: its owned entries).
      void add_at_row(PetscScalar *b, const std::size_t r, const double value) const
      {
        if (tie_local[2 * r] >= 0)
          b[tie_local[2 * r]] += value;
        if (tie_local[2 * r + 1] >= 0)
          b[tie_local[2 * r + 1]] -= value;
      }

      /// The entries of @p v at the tied DoFs (row r: first, second) on every process. Collective.
      std::vector<double> at_ties(const PetscVector &v) const
      {
        std::vector<double> local(tie_local.size(), 0.), all(tie_local.size());
        const PetscScalar  *x;
        VecGetArrayRead(v, &x);
        for (std::size_t k = 0; k < tie_local.size(); ++k)
          if (tie_local[k] >= 0)
            local[k] = x[tie_local[k]];
        VecRestoreArrayRead(v, &x);
        // one process holds each entry, the others add zeros: exact
        MPI_Allreduce(local.data(), all.data(), static_cast<int>(local.size()), MPI_DOUBLE, MPI_SUM, comm);
        return all;
      }

      /// @p v in the one-process DoF order on rank 0 (empty elsewhere). Collective.
      std::vector<double> serial_order(const PetscVector &v) const
      {
        const bool          root = dealii::Utilities::MPI::this_mpi_process(comm) == 0;
        std::vector<double> local(dof_handler.n_dofs(), 0.), all(root ? dof_handler.n_dofs() : 0);
        const PetscScalar  *x;
        VecGetArrayRead(v, &x);
        std::size_t k = 0;
        for (const global_dof_index d : owned)
          local[to_serial[d]] = x[k++];
        VecRestoreArrayRead(v, &x);
        MPI_Reduce(local.data(), all.data(), static_cast<int>(local.size()), MPI_DOUBLE, MPI_SUM, 0, comm);
        return all;
      }

      /**
       * As ElasticModel::setup_ties(): S = B A^-1 B^T column by column, each
       * column one MUMPS solve, its entries at the tied DoFs gathered to every
       * process, and S's Cholesky factor (the same on every process).
       */
      void setup_ties()
      {
        const auto          start = std::chrono::steady_clock::now();
        const std::size_t   m     = 2 * ties.size();
        std::vector<double> schur(m * m);
        PetscVector         b(owned, comm), z(owned, comm);
        for (std::size_t j = 0; j < m; ++j)
          {
            b = 0.;
            PetscScalar *x;
            VecGetArray(b, &x);
            add_at_row(x, j, 1.);
            VecRestoreArray(b, &x);
            solve(z, b);
            const std::vector<double> column = at_ties(z);
            for (std::size_t i = 0; i < m; ++i)
              schur[i * m + j] = column[2 * i] - column[2 * i + 1];
          }
        schur_factor = internal::tie_schur_factor(schur, m);
        multipliers.assign(m, 0.);
        work.assign(m, 0.);
        tied_rhs.reinit(owned, comm);
        tie_setup_time += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      }

      /// ElasticModel::setup_constraints() with zero values: every process sees every cell.
      void setup_constraints()
      {
        constraints.clear();
        std::vector<global_dof_index> dofs(fe.n_dofs_per_cell());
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
                  for (unsigned int i = 0; i < fe.n_dofs_per_cell(); ++i)
                    {
                      if (!fe.has_support_on_face(i, f))
                        continue;
                      const unsigned int component = fe.system_to_component_index(i).first;
                      if ((component == 0 && !d.x) || (component == 1 && !d.y))
                        continue;
                      if (!constraints.is_constrained(dofs[i]))
                        constraints.add_line(dofs[i]);
                    }
                }
            }
        for (const global_dof_index d : fixed_dofs)
          if (!constraints.is_constrained(d))
            constraints.add_line(d);
        constraints.close();
      }

      MPI_Comm                                          comm;
      const dealii::parallel::shared::Triangulation<2> &triangulation;
      fracture::ElasticConstants                        material;
      double                                            density;
      unsigned int                                      degree;
      dealii::FESystem<2>                               fe;
      dealii::MappingQ<2>                               mapping;
      dealii::DoFHandler<2>                             dof_handler;
      dealii::IndexSet                                  owned, active;
      dealii::AffineConstraints<double>                 constraints;
      std::vector<Traction>                             tractions;
      std::vector<Dirichlet>                            dirichlet;
      std::vector<global_dof_index>                     fixed_dofs; ///< see constrain_dofs()

      PetscMatrix stiffness_matrix, mass_matrix, effective_matrix;
      PetscVector unit_load, solution, velocity_vector, acceleration_vector, predictor, rhs;
      PetscVector ghosted_solution, ghosted_acceleration, ghosted_velocity;
      dealii::SolverControl                                     direct_control;
      std::unique_ptr<dealii::PETScWrappers::SparseDirectMUMPS> direct_solver;
      bool                                                      iterative; ///< cg-amg
      double                                                    solver_tolerance;
      std::unique_ptr<dealii::PETScWrappers::PreconditionBoomerAMG> amg;
      const PetscMatrix *system_matrix = nullptr; ///< see prepare_solver()
      unsigned long      n_iterations = 0, n_solves = 0;
      std::vector<global_dof_index> to_serial, from_serial; ///< see set_serial_numbering()
      // Ties (set_ties()), as in ElasticModel: ties[0, n_active) in force.
      struct RampingForce
      {
        std::size_t tie;
        double      force_x, force_y;
      };
      std::vector<Tie>          ties;
      std::size_t               n_active = 0;
      std::vector<PetscInt>     tie_local; ///< per row r: its first's and second's owned index here, or -1
      std::vector<double>       schur_factor, multipliers, work;
      PetscVector               tied_rhs;
      std::vector<RampingForce> ramping;
      std::vector<Release>      release_log;
      double                    tie_setup_time = 0., release_time_spent = 0., tie_step_time = 0.;
      double current_time = 0., dt = 0., external_work = 0., last_load_factor = 0.;
      double load_work     = 0.;   ///< f . u after the last step
      bool   fields_finite = true; ///< of the last step
      bool   dynamic       = false; ///< see is_dynamic()
      double factorisation_time = 0., solve_time = 0.;
    };

    /// A hash of the mesh (cells, vertices, boundary ids), to check that every process has the same.
    std::uint64_t mesh_hash(const dealii::Triangulation<2> &triangulation)
    {
      std::uint64_t h   = 1469598103934665603ull;
      const auto    mix = [&h](const std::uint64_t value) {
        h ^= value;
        h *= 1099511628211ull;
      };
      for (const auto &cell : triangulation.active_cell_iterators())
        {
          for (const unsigned int v : cell->vertex_indices())
            for (unsigned int d = 0; d < 2; ++d)
              {
                std::uint64_t bits;
                const double  x = cell->vertex(v)[d];
                std::memcpy(&bits, &x, sizeof bits);
                mix(bits);
              }
          for (const unsigned int f : cell->face_indices())
            mix(cell->face(f)->at_boundary() ? cell->face(f)->boundary_id() : 0xffffu);
        }
      return h;
    }
  } // namespace

  FemRunSummary run_fem_distributed(const parameters::Case &case_parameters, const FemParameters &fem,
                                    const DsifOutputOptions &dsif, const std::string &output_directory,
                                    const growth::CrackGrowthParameters &growth,
                                    const FemCheckpointOptions &checkpoint)
  {
    using clock        = std::chrono::steady_clock;
    const auto start   = clock::now();
    const auto seconds = [](clock::time_point a, clock::time_point b) {
      return std::chrono::duration<double>(b - a).count();
    };
    internal::ensure_mpi();
    const MPI_Comm     comm    = MPI_COMM_WORLD;
    const unsigned int n_ranks = dealii::Utilities::MPI::n_mpi_processes(comm);
    const bool         root    = dealii::Utilities::MPI::this_mpi_process(comm) == 0;

    // Every check below reads the same inputs on every process, so a refusal
    // or a bad input throws the same error everywhere (no process waits).
    const internal::PreparedCase prepared = internal::prepare_case(case_parameters, fem, dsif, growth);
    require(std::isfinite(checkpoint.interval) && checkpoint.interval >= 0.,
            "Output/Checkpoint interval must be >= 0 (s)");
    require(prepared.is_dynamic || (checkpoint.interval == 0. && !checkpoint.restart),
            "checkpoints and --restart need Time/Analysis = dynamic");
    const fracture::ElasticConstants &material = prepared.material;
    const double                      end_time = prepared.end_time;

    dealii::parallel::shared::Triangulation<2> triangulation(
      comm, dealii::Triangulation<2>::none, false,
      dealii::parallel::shared::Triangulation<2>::partition_metis);
    std::map<std::string, dealii::types::boundary_id> ids;
    const geometry::Domain plate = create_cracked_mesh(prepared.mesh_options, triangulation, ids);
    {
      const unsigned long long h = mesh_hash(triangulation);
      unsigned long long       lo = 0, hi = 0;
      MPI_Allreduce(&h, &lo, 1, MPI_UNSIGNED_LONG_LONG, MPI_MIN, comm);
      MPI_Allreduce(&h, &hi, 1, MPI_UNSIGNED_LONG_LONG, MPI_MAX, comm);
      require(lo == hi, "the MPI processes meshed the plate differently (gmsh): the FEM cannot "
                        "run distributed on this mesh");
    }

    std::vector<fracture::TipFrame> frames;
    for (const auto &crack : plate.cracks)
      for (std::size_t t = 0; t < crack.tips.size(); ++t)
        frames.emplace_back(crack.tips[t], crack.tip_directions[t]);
    for (const auto &frame : frames)
      for (const auto &d : dsif.domains)
        validate_q_domain(plate, frame, d);

    const growth::PrescribedGrowth running(growth, plate);
    const auto tips_now = [&](const double t) { return internal::tips_now(frames, running, t); };

    // direct and umfpack both mean MUMPS here; cg-amg: CG with BoomerAMG (the
    // one-process tolerance). Running tips with cg-amg are refused by
    // prepare_case(), as on one process (the ties' Schur columns are solved exactly).
    const bool iterative = fem.solver == "cg-amg";
    DistributedModel model(comm, triangulation, material, prepared.density, fem.degree, iterative,
                           fem.solver_tolerance);
    // The one-process model of the same mesh (a serial copy of it), set up
    // for running tips (its node pairs, in the one-process DoF numbering),
    // for a static solve without constrained edges (its rigid-body DoFs and
    // the check of the loads' balance) and assembled for checkpoints (the
    // hashes of its matrices in their records); the loads and constraints in
    // the same order as run_fem().
    const auto &loads        = case_parameters.loads;
    const bool  running_tips = !prepared.mesh_options.paths.empty();
    const bool  checkpoints  = checkpoint.interval > 0. || checkpoint.restart;
    const bool  rigid_body   = !prepared.is_dynamic && loads.clamped_edges.empty() &&
                            loads.fixed_x_edges.empty() && loads.fixed_y_edges.empty();
    dealii::Triangulation<2> serial_triangulation;
    std::unique_ptr<ElasticModel<2>> serial_model;
    if (running_tips || checkpoints || rigid_body)
      {
        serial_triangulation.copy_triangulation(triangulation);
        serial_model = std::make_unique<ElasticModel<2>>(serial_triangulation, material,
                                                         prepared.density, fem.degree);
      }
    const auto add_loads = [&](auto &to) {
      for (const auto &t : loads.tractions)
        to.add_traction(internal::edge_id(ids, t.edge, "Loads/Tractions"), {t.tx, t.ty});
      for (const auto &e : loads.clamped_edges)
        to.add_dirichlet(internal::edge_id(ids, e, "Loads/Clamped edges"), true, true);
      for (const auto &e : loads.fixed_x_edges)
        to.add_dirichlet(internal::edge_id(ids, e, "Loads/Fixed x edges"), true, false);
      for (const auto &e : loads.fixed_y_edges)
        to.add_dirichlet(internal::edge_id(ids, e, "Loads/Fixed y edges"), false, true);
    };
    add_loads(model);
    model.distribute_dofs();
    std::array<std::uint64_t, 2> system_hashes{{0, 0}};
    if (serial_model)
      {
        add_loads(*serial_model);
        if (rigid_body)
          serial_model->constrain_rigid_body_modes();
        serial_model->setup_system();
        model.set_serial_numbering(serial_model->get_dof_handler());
        if (rigid_body)
          {
            // the nodes the one-process model fixes (every process checks alike)
            serial_model->check_self_equilibrated();
            std::vector<global_dof_index> fixed = serial_model->rigid_body_dofs();
            for (global_dof_index &dof : fixed)
              dof = model.distributed_dof(dof);
            model.constrain_dofs(fixed);
          }
        if (checkpoints)
          {
            serial_model->assemble_system();
            system_hashes = serial_model->system_hashes();
          }
      }
    model.setup_system();
    model.assemble_system();
    // The ties of run_fem() (the same pairs, in the same order, each node
    // the one-process model's first or second), in this model's DoFs.
    std::size_t n_ties = 0;
    if (running_tips)
      {
        auto pairs = serial_model->node_pairs(ids.at(path_boundary_name));
        for (auto &pair : pairs)
          for (auto *node : {&pair.first, &pair.second})
            for (auto &dof : *node)
              dof = model.distributed_dof(dof);
        auto ties = internal::running_ties(pairs, running, plate, end_time, fem.tip_element_size);
        n_ties    = ties.size();
        model.set_ties(std::move(ties));
      }
    serial_model.reset(); // the one-process model is needed no more
    serial_triangulation.clear();

    namespace fs = std::filesystem;
    const std::string csv_name = (fs::path(output_directory) / "fem_dsif.csv").string();
    std::ofstream     csv;
    {
      bool made = true;
      if (root)
        {
          std::error_code error;
          fs::create_directories(output_directory, error);
          made = fs::is_directory(output_directory);
        }
      require_on_root(made, "cannot create the output directory '" + output_directory + "'", comm);
      if (checkpoint.restart)
        require_on_root(!root || fs::is_regular_file(csv_name),
                        "cannot restart: '" + csv_name + "' is missing", comm);
      bool opened = true;
      if (root)
        {
          csv.open(csv_name, checkpoint.restart ? std::ios::out | std::ios::app :
                                                  std::ios::out | std::ios::trunc);
          if (!checkpoint.restart)
            csv << "time,tip,domain,K_I,K_II,K_I_norm,K_II_norm,tip_x,tip_y,speed\n";
          csv << std::setprecision(static_cast<int>(dsif.significant_digits));
          csv.flush();
          opened = csv.good();
        }
      require_on_root(opened, "cannot open '" + csv_name + "' for writing", comm);
    }
    const double norm = dsif.reference_stress * std::sqrt(M_PI * dsif.normalisation_length);
    double       dsif_seconds = 0.;
    // The rows of one output time: the samples of each (tip, domain) pair
    // gathered to one process (pair p to rank p mod N), which sums its
    // integral in the one-process order; rank 0 gathers the K and writes; a
    // non-finite K or a failed write stops every process.
    const unsigned int rank    = dealii::Utilities::MPI::this_mpi_process(comm);
    const std::size_t  n_pairs = frames.size() * dsif.domains.size();
    std::vector<double> K_local(2 * n_pairs), K_all(root ? 2 * n_pairs * n_ranks : 0);
    const auto write_rows = [&](const double t) {
      const auto rows_start = clock::now();
      const std::vector<internal::TipNow> now = tips_now(t);
      bool                                moving = false;
      for (const auto &tip : now)
        moving = moving || tip.speed > 0.;
      model.update_ghosts(moving);
      std::fill(K_local.begin(), K_local.end(), 0.);
      // Every process samples its cells for every pair first (the tips'
      // cells may live on different processes), then each pair is gathered
      // to its rank, then each rank sums its pairs.
      std::vector<std::vector<double>> local(n_pairs);
      std::vector<int>                 in_mesh(n_pairs), found(n_pairs);
      for (std::size_t p = 0; p < n_pairs; ++p)
        {
          bool here = false;
          const internal::TipNow &tip = now[p / dsif.domains.size()];
          local[p] = model.local_samples(tip.frame, dsif.domains[p % dsif.domains.size()],
                                         tip.speed > 0., here);
          in_mesh[p] = here ? 1 : 0;
        }
      MPI_Allreduce(in_mesh.data(), found.data(), static_cast<int>(n_pairs), MPI_INT, MPI_MAX, comm);
      for (std::size_t p = 0; p < n_pairs; ++p)
        if (!found[p])
          {
            const fracture::TipFrame &frame = now[p / dsif.domains.size()].frame;
            std::ostringstream        message;
            message << "the crack tip (" << frame.tip.x << ", " << frame.tip.y
                    << ") lies outside the FE mesh";
            throw Error(message.str());
          }
      std::vector<fracture::Samples> gathered(n_pairs);
      for (std::size_t p = 0; p < n_pairs; ++p)
        gathered[p] = model.gather_samples(local[p], now[p / dsif.domains.size()].speed > 0.,
                                           static_cast<unsigned int>(p % n_ranks));
      // as ElasticModel::interaction_integral(): the moving-crack integral for a moving tip
      for (std::size_t p = rank; p < n_pairs; p += n_ranks)
        {
          const internal::TipNow  &tip = now[p / dsif.domains.size()];
          const fracture::QDomain &d   = dsif.domains[p % dsif.domains.size()];
          const fracture::SifPair  K =
            tip.speed == 0. ?
              fracture::interaction_integral(gathered[p], tip.frame, d, material) :
              fracture::interaction_integral(gathered[p], tip.frame, d, material, nullptr, tip.speed,
                                             prepared.density,
                                             std::min(fem.near_tip_exclusion * fem.tip_element_size,
                                                      d.inner_radius()));
          K_local[2 * p]     = K.K_I;
          K_local[2 * p + 1] = K.K_II;
        }
      MPI_Gather(K_local.data(), static_cast<int>(2 * n_pairs), MPI_DOUBLE, K_all.data(),
                 static_cast<int>(2 * n_pairs), MPI_DOUBLE, 0, comm);
      std::ostringstream text;
      const int          digits = static_cast<int>(dsif.significant_digits);
      int status[3] = {0, 0, 0}; // 1: K not finite (tip, domain); 2: write failed
      for (std::size_t p = 0; root && p < n_pairs && status[0] == 0; ++p)
        {
          const std::size_t tip = p / dsif.domains.size(), k = p % dsif.domains.size();
          const double     *K   = K_all.data() + 2 * n_pairs * (p % n_ranks) + 2 * p;
          if (!std::isfinite(K[0]) || !std::isfinite(K[1]))
            {
              status[0] = 1;
              status[1] = static_cast<int>(tip);
              status[2] = static_cast<int>(k);
              break;
            }
          text << std::setprecision(10) << t << std::setprecision(digits) << ',' << tip
               << ',' << dsif.domains[k].name << ',' << K[0] << ',' << K[1] << ','
               << K[0] / norm << ',' << K[1] / norm << ',' << now[tip].frame.tip.x << ','
               << now[tip].frame.tip.y << ',' << now[tip].speed << '\n';
        }
      if (root && status[0] == 0)
        {
          csv << text.str();
          csv.flush();
          if (!csv.good())
            status[0] = 2;
        }
      MPI_Bcast(status, 3, MPI_INT, 0, comm);
      if (status[0] == 1)
        {
          std::ostringstream message;
          message << "the FEM DSIF of tip " << status[1] << ", q-domain "
                  << dsif.domains[static_cast<std::size_t>(status[2])].name
                  << ", is not finite at t = " << t << " s; fem_dsif.csv keeps the rows before it";
          throw InstabilityError(message.str());
        }
      require(status[0] == 0, "cannot write to '" + csv_name + "'");
      dsif_seconds += seconds(rows_start, clock::now());
    };

    const auto &output = case_parameters.output;
    std::vector<std::pair<double, std::string>> pvd;
    unsigned int                                n_fields = 0;
    const auto write_fields = [&](const double t) {
      if (!output.write_fields)
        return;
      model.output_results(output_directory, n_fields);
      pvd.emplace_back(t, internal::field_file_name(n_fields++, true));
      std::string failure; // the index of the records whose pieces are all closed
      if (root)
        try
          {
            internal::write_field_index(output_directory, pvd);
          }
        catch (const std::exception &e)
          {
            failure = e.what();
          }
      require_on_root(failure.empty(), failure, comm);
    };

    FemRunSummary summary;
    summary.n_cells = triangulation.n_global_active_cells();
    summary.n_dofs  = model.n_dofs();
    if (root)
      std::cout << "FEM: " << summary.n_cells << " cells, degree " << fem.degree << ", "
                << summary.n_dofs << " DoFs, " << frames.size() << " tips, solver "
                << (iterative ? "cg-amg (CG + hypre BoomerAMG, PETSc)" : "MUMPS (PETSc)") << " on "
                << n_ranks << " MPI processes" << std::endl;
    if (!prepared.is_dynamic)
      {
        // as run_fem(): K u = g(end) f, the rows and fields of that time
        const double factor = loads.time_factor(end_time);
        model.solve_static(factor);
        summary.setup_seconds = seconds(start, clock::now());
        write_rows(end_time);
        write_fields(end_time);
        summary.total_seconds = seconds(start, clock::now());
        if (root)
          {
            std::cout << "FEM: static solve, load factor " << factor << ", " << summary.total_seconds
                      << " s (";
            if (iterative)
              std::cout << "AMG set-up " << model.factorisation_seconds() << " s, CG "
                        << model.mean_iterations() << " iterations";
            else
              std::cout << "MUMPS " << model.factorisation_seconds() << " s";
            std::cout << ") on " << n_ranks << " MPI processes" << std::endl;
          }
        return summary;
      }

    const double c_d = prepared.speeds.dilatational;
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
    if (root)
      std::cout << "FEM: Newmark average acceleration, dt = " << dt << " s ("
                << (fem.time_step > 0. ? "given" : "Courant rule") << "), " << n_steps
                << " steps to " << end_time << " s" << std::endl;
    const auto   loop_start = clock::now();
    double       next_row   = 0.;
    double       next_field = output.field_interval > 0. ? 0. : end_time;
    const double eps_time   = 1e-3 * dt;
    const auto   observer   = [&](const unsigned int step, const double t) {
      if (step == 0)
        summary.setup_seconds = seconds(start, clock::now());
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
    model.initialise_dynamics(dt, loads.time_factor(0.));
    // Checkpoints as run_fem()'s: the file a one-process run writes (the
    // state gathered in the one-process DoF order, written by rank 0), read
    // back by every process, whatever the number of processes that wrote it.
    unsigned int      step            = 0;
    double            next_checkpoint = checkpoint.interval > 0. ? checkpoint.interval :
                                                                   std::numeric_limits<double>::max();
    const std::string checkpoint_name = restart::checkpoint_file(output_directory);
    const auto        write_checkpoint = [&] {
      std::unique_ptr<restart::Writer> w;
      if (root)
        {
          w = std::make_unique<restart::Writer>("fem");
          internal::run_fingerprint(w.get(), nullptr, checkpoint, n_steps);
        }
      model.save_dynamic_state(w.get(), system_hashes);
      std::string failure;
      if (root)
        try
          {
            csv.flush();
            internal::OutputState state{step, next_row, next_field, {}, next_checkpoint,
                                        std::uint64_t(fs::file_size(csv_name))};
            for (const auto &entry : pvd)
              state.field_times.push_back(entry.first);
            state.put(*w);
            w->commit(checkpoint_name);
            std::cout << "  checkpoint at step " << step << " (t = " << model.time()
                      << " s): " << checkpoint_name << std::endl;
          }
        catch (const std::exception &e)
          {
            failure = e.what();
          }
      require_on_root(failure.empty(), failure, comm);
    };
    if (checkpoint.restart)
      {
        // every process reads the file and checks it alike (the same error on every process)
        restart::Reader r(checkpoint_name, "fem");
        internal::run_fingerprint(nullptr, &r, checkpoint, n_steps);
        model.load_dynamic_state(r, system_hashes);
        internal::OutputState state;
        state.get(r);
        step            = static_cast<unsigned int>(state.step);
        next_row        = state.next_row;
        next_field      = state.next_field;
        next_checkpoint = state.next_checkpoint;
        pvd             = internal::field_index(output_directory, state.field_times, true);
        n_fields        = static_cast<unsigned int>(pvd.size());
        std::string failure;
        if (root)
          try
            {
              csv.close();
              restart::cut_back(csv_name, state.csv_length);
              csv.open(csv_name, std::ios::out | std::ios::app);
              require(csv.good(), "cannot open '" + csv_name + "' for writing");
              csv << std::setprecision(static_cast<int>(dsif.significant_digits));
              std::cout << "FEM: restarted from " << checkpoint_name << " at step " << step << " of "
                        << n_steps << " (t = " << model.time() << " s) on " << n_ranks
                        << " MPI processes" << std::endl;
              if (step >= n_steps)
                std::cout << "FEM: the run in " << output_directory
                          << " is complete: nothing to restart" << std::endl;
            }
          catch (const std::exception &e)
            {
              failure = e.what();
            }
        require_on_root(failure.empty(), failure, comm);
      }
    else
      observer(0, 0.);
    // The energy balance (without ties: the released forces of a running tip
    // do work on the opening that is not booked, as in run_fem()).
    double     worst_balance  = 0.;
    bool       balance_warned = false;
    const auto check_energy   = [&] {
      if (n_ties > 0)
        return;
      const auto   e     = model.energy();
      const double error = e.balance_error();
      if (std::abs(error) > std::abs(worst_balance))
        worst_balance = error;
      if (std::abs(error) > case_parameters.output.energy_tolerance && !balance_warned)
        {
          balance_warned = true;
          if (root)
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
        if (!model.finite())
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
    summary.n_steps          = n_steps;
    summary.energy_balance   = n_ties > 0 ? std::numeric_limits<double>::quiet_NaN() : worst_balance;
    summary.energy_warning   = balance_warned;
    summary.total_seconds    = seconds(start, clock::now());
    summary.seconds_per_step = n_steps > 0 ? seconds(loop_start, clock::now()) / n_steps : 0.;
    summary.solve_seconds    = model.solve_seconds();
    summary.dsif_seconds     = dsif_seconds;
    summary.n_ties            = n_ties;
    summary.n_releases        = model.releases().size();
    summary.tie_setup_seconds = model.tie_setup_seconds();
    summary.release_seconds   = model.release_seconds();
    summary.tie_step_seconds  = model.tie_step_seconds();
    for (const auto &r : model.releases())
      summary.releases.push_back({r.position, r.release_time, r.step_time});
    if (root && n_ties > 0)
      std::cout << "FEM: running tips: " << n_ties << " node pairs tied, " << summary.n_releases
                << " released (Schur complement of the ties " << summary.tie_setup_seconds
                << " s once, by MUMPS; releases and force ramps " << summary.release_seconds
                << " s in all; multipliers " << summary.tie_step_seconds
                << " s in the steps; no refactorisation)" << std::endl;
    if (root)
      {
        std::cout << "FEM: " << n_steps << " steps, " << summary.seconds_per_step << " s/step, total "
                  << summary.total_seconds << " s (setup " << summary.setup_seconds
                  << " s, of which " << (iterative ? "AMG set-up " : "MUMPS factorisation ")
                  << model.factorisation_seconds() << " s; "
                  << (iterative ? "CG solves " : "back-substitutions ") << summary.solve_seconds << " s";
        if (iterative)
          std::cout << " (" << model.mean_iterations() << " iterations per solve)";
        std::cout << ", DSIF " << summary.dsif_seconds << " s) on " << n_ranks << " MPI processes";
        if (n_ties == 0)
          std::cout << "; energy balance within " << std::setprecision(3) << 100. * std::abs(worst_balance)
                    << " % of the work of the loads"
                    << (balance_warned ? " (ABOVE Output/Energy tolerance)" : "") << std::setprecision(6);
        std::cout << std::endl;
      }
    return summary;
  }
} // namespace peridsif::fem
