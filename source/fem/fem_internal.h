#pragma once
/**
 * @file fem_internal.h
 * Pieces of the FEM module shared by the one-process model (elastic_model.cc)
 * and the distributed one (distributed_model.cc); not installed.
 */
#include <peridsif/base/exceptions.h>
#include <peridsif/fem/elastic_model.h>
#include <peridsif/fem/fem_mesh.h>
#include <peridsif/fem/run_fem.h>
#include <peridsif/growth/crack_growth.h>
#include <peridsif/fracture/analytic.h>
#include <peridsif/fracture/elastic_constants.h>
#include <peridsif/fracture/q_domain.h>
#include <peridsif/fracture/tip_frame.h>

#include <deal.II/base/data_out_base.h>
#include <deal.II/base/quadrature_lib.h>
#include <deal.II/fe/fe_system.h>
#include <deal.II/fe/fe_values.h>
#include <deal.II/fe/mapping.h>
#include <deal.II/lac/full_matrix.h>
#include <deal.II/lac/vector.h>
#include <deal.II/numerics/data_postprocessor.h>

#include <algorithm>

#include <cmath>
#include <map>
#include <string>
#include <vector>

namespace peridsif::fem::internal
{
  /// Trilinos and PETSc need MPI; start it once if the program did not.
  void ensure_mpi();

  /// Whether run_fem() runs distributed: under MPI with more than one process in MPI_COMM_WORLD.
  bool distributed_run();

  /// What run_fem() derives from the case before meshing (validated).
  struct PreparedCase
  {
    fracture::ElasticConstants material;
    double                     density    = 0.;
    bool                       is_dynamic = true;
    double                     end_time   = 0.;
    fracture::WaveSpeeds       speeds;
    FemMeshOptions             mesh_options;
  };

  /**
   * run_fem()'s checks and mesh options before meshing: the FEM and DSIF
   * parameters, the material, the mesh sizes, the q-domains on a coarse read
   * of the plate, and (crack growth) the running paths to be meshed.
   */
  PreparedCase prepare_case(const parameters::Case &case_parameters, const FemParameters &fem,
                            const DsifOutputOptions &dsif, const growth::CrackGrowthParameters &growth);

  /// A tip's frame and speed at one output time.
  struct TipNow
  {
    fracture::TipFrame frame;
    double             speed;
  };

  /**
   * The frame and speed of every tip (@p frames, in Domain::tips() order) at
   * @p t: a tip that has not advanced along its path in @p running keeps its
   * stationary frame (bit for bit) and speed 0.
   */
  std::vector<TipNow> tips_now(const std::vector<fracture::TipFrame> &frames,
                               const growth::PrescribedGrowth &running, double t);

  /**
   * The ties of run_fem(): each node pair of the opened paths (@p pairs, from
   * ElasticModel::node_pairs()) on the path of @p running it lies on, released
   * by fem::release_schedule() (the sealed end of the meshed path four
   * elements of @p tip_element_size beyond the tip's position at @p end_time),
   * path by path in the order of the schedule.
   * @throws peridsif::Error if a pair lies on no path
   */
  std::vector<ElasticModel<2>::Tie> running_ties(const std::vector<ElasticModel<2>::NodePair> &pairs,
                                                 const growth::PrescribedGrowth &running,
                                                 const geometry::Domain &plate, double end_time,
                                                 double tip_element_size);

  /**
   * ElasticModel::set_ties()'s checks (no tied DoF constrained by
   * @p constraints, none tied twice) and order: by decreasing release time
   * (stable), so that the ties in force are always a leading block.
   * @throws peridsif::Error on a bad DoF
   */
  void check_and_order_ties(std::vector<ElasticModel<2>::Tie> &ties,
                            const dealii::AffineConstraints<double> &constraints,
                            dealii::types::global_dof_index n_dofs);

  /**
   * The lower Cholesky factor (row-major, m x m) of the Schur complement of
   * the ties @p schur (row-major, symmetrised first), as ElasticModel::set_ties()
   * describes. @throws peridsif::Error if it is not positive definite
   */
  std::vector<double> tie_schur_factor(const std::vector<double> &schur, std::size_t m);

  /**
   * The multipliers of the ties in force: with L = @p factor (m x m) and c =
   * @p work (its first @p n_rows entries), L_C y = c, L_C^T lambda = y over
   * the leading n_rows block; y overwrites @p work, lambda the first n_rows
   * of @p multipliers.
   */
  void tie_multipliers(const std::vector<double> &factor, std::size_t m, std::size_t n_rows,
                       std::vector<double> &work, std::vector<double> &multipliers);

  /// The factor of a released tie's force at @p time: 1 at its release, linearly down to 0 over its ramp.
  inline double ramp_factor(const ElasticModel<2>::Tie &tie, const double time)
  {
    const double elapsed = time - tie.release_time;
    return std::isinf(tie.ramp_time) ? 1. :
           tie.ramp_time > 0.        ? std::max(0., 1. - elapsed / tie.ramp_time) :
                                       0.;
  }

  /**
   * The model's fingerprint records of a dynamic checkpoint (written with
   * @p writer or compared with @p reader): DoFs, the hashes of the matrices
   * and of the load (ElasticModel::system_hashes()), the ties, the time step.
   */
  void model_fingerprint(restart::Writer *writer, restart::Reader *reader, std::uint64_t n_dofs,
                         const std::array<std::uint64_t, 2> &system_hashes, std::uint64_t n_ties,
                         double time_step);

  /**
   * The tie records of a dynamic checkpoint (ElasticModel::save_dynamic_state()):
   * the ties in force, their multipliers, the released forces still ramping
   * (@p Ramp: .tie, .force_x, .force_y) and the releases done.
   */
  template <class Ramp>
  void put_tie_records(restart::Writer &w, const std::size_t n_active, const std::vector<double> &multipliers,
                       const std::vector<Ramp> &ramping,
                       const std::vector<ElasticModel<2>::Release> &release_log)
  {
    w.put("ties in force", std::uint64_t(n_active));
    w.put("multipliers", multipliers);
    std::vector<double> ramps, releases;
    for (const auto &r : ramping)
      ramps.insert(ramps.end(), {double(r.tie), r.force_x, r.force_y});
    for (const auto &r : release_log)
      releases.insert(releases.end(), {r.release_time, r.step_time, r.position.x, r.position.y});
    w.put("ramping forces", ramps);
    w.put("releases", releases);
  }

  /// put_tie_records() read back for a model of @p n_ties ties (@p multipliers: sized already).
  template <class Ramp>
  void get_tie_records(restart::Reader &r, const std::size_t n_ties, std::size_t &n_active,
                       std::vector<double> &multipliers, std::vector<Ramp> &ramping,
                       std::vector<ElasticModel<2>::Release> &release_log)
  {
    n_active          = r.get_integer("ties in force");
    const auto lambda = r.get_doubles("multipliers");
    require(n_active <= n_ties && lambda.size() == multipliers.size(),
            "the checkpoint '" + r.file() + "' holds ties of another run");
    multipliers      = lambda;
    const auto ramps = r.get_doubles("ramping forces");
    const auto log   = r.get_doubles("releases");
    require(ramps.size() % 3 == 0 && log.size() % 4 == 0,
            "the checkpoint '" + r.file() + "' is malformed (released ties)");
    ramping.clear();
    for (std::size_t k = 0; k < ramps.size(); k += 3)
      {
        require(ramps[k] >= 0. && ramps[k] < double(n_ties),
                "the checkpoint '" + r.file() + "' names a tie this model lacks");
        ramping.push_back({std::size_t(ramps[k]), ramps[k + 1], ramps[k + 2]});
      }
    release_log.clear();
    for (std::size_t k = 0; k < log.size(); k += 4)
      release_log.push_back({log[k], log[k + 1], {log[k + 2], log[k + 3]}});
  }

  /// The run's fingerprint records of a FEM checkpoint (before the model's): the case and the number of steps.
  void run_fingerprint(restart::Writer *writer, restart::Reader *reader,
                       const FemCheckpointOptions &checkpoint, std::uint64_t n_steps);

  /// Where the output of a checkpointed run stands: the records after the model's state.
  struct OutputState
  {
    std::uint64_t       step       = 0;
    double              next_row   = 0.; ///< the next output time of fem_dsif.csv (s)
    double              next_field = 0.; ///< of the fields (s)
    std::vector<double> field_times;     ///< of the field files written so far
    double              next_checkpoint = 0.;
    std::uint64_t       csv_length      = 0; ///< of fem_dsif.csv (bytes)
    void                put(restart::Writer &writer) const;
    void                get(restart::Reader &reader);
  };

  /**
   * The name of the field file @p counter: fem_fields_NNNN.vtu, or with
   * @p record fem_fields_NNNN.pvtu (the distributed model's record of its pieces).
   */
  std::string field_file_name(unsigned int counter, bool record);

  /**
   * The index (time, file) of the field files of @p field_times (a restarted
   * run's), each checked to exist in @p output_directory: the
   * field_file_name() of this run's kind (@p record) if it is there, else the
   * other kind's (the steps before a checkpoint that another number of
   * processes wrote).
   * @throws peridsif::Error naming the first that is missing
   */
  std::vector<std::pair<double, std::string>> field_index(const std::string &output_directory,
                                                          const std::vector<double> &field_times,
                                                          bool record);

  /**
   * Write @p index to @p output_directory/fem_fields.pvd, through a temporary
   * file renamed over it, so that a run killed at any moment leaves a whole
   * index of the field files written before (call it once they are closed).
   * @throws peridsif::Error if it cannot be written
   */
  void write_field_index(const std::string &output_directory,
                         const std::vector<std::pair<double, std::string>> &index);

  /// The boundary id of the edge @p name, or peridsif::Error naming @p what and the known edges.
  dealii::types::boundary_id edge_id(const std::map<std::string, dealii::types::boundary_id> &ids,
                                     const std::string &name, const std::string &what);

    /**
     * Whether a cell (bounding circle: centre @p centre, radius @p radius, in
     * the tip frame) may be cut by a kink of q (r = r1, r = r2, or a side line of
     * a rectangle), or holds the tip. Conservative: the bounding circle is tested.
     */
    inline bool needs_fine_rule(const fracture::QDomain &domain, const Point2 &centre, const double radius)
    {
      const double distance = centre.norm();
      if (distance <= radius)
        return true;
      const auto brackets = [](const double lo, const double hi, const double value) {
        return lo <= value && value <= hi;
      };
      if (domain.shape == fracture::QDomain::Shape::circle)
        return brackets(distance - radius, distance + radius, domain.inner) ||
               brackets(distance - radius, distance + radius, domain.outer);
      const double x0 = std::abs(centre.x) - radius, x1 = std::abs(centre.x) + radius;
      const double y0 = std::abs(centre.y) - radius, y1 = std::abs(centre.y) + radius;
      return brackets(x0, x1, 0.5 * domain.inner) || brackets(x0, x1, 0.5 * domain.outer) ||
             brackets(y0, y1, 0.5 * domain.inner_height) || brackets(y0, y1, 0.5 * domain.outer_height);
    }

    /// Stress and von Mises stress from the displacement gradient.
    template <int dim>
    class StressPostprocessor : public dealii::DataPostprocessor<dim>
    {
    public:
      explicit StressPostprocessor(const fracture::ElasticConstants &material)
        : material(material)
      {}

      void evaluate_vector_field(const dealii::DataPostprocessorInputs::Vector<dim> &inputs,
                                 std::vector<dealii::Vector<double>> &computed) const override
      {
        for (unsigned int q = 0; q < inputs.solution_gradients.size(); ++q)
          {
            const auto   &g = inputs.solution_gradients[q];
            const Tensor2 s = material.stress({{g[0][0], g[0][1], g[1][0], g[1][1]}});
            // sigma_33 (plane strain nu (s11 + s22), plane stress 0) for von Mises.
            const double s33 = material.plane_condition == fracture::PlaneCondition::strain ?
                                 material.nu * (s[0] + s[3]) :
                                 0.;
            computed[q](0) = s[0];
            computed[q](1) = s[1];
            computed[q](2) = s[3];
            computed[q](3) = std::sqrt(0.5 * ((s[0] - s[3]) * (s[0] - s[3]) +
                                              (s[3] - s33) * (s[3] - s33) +
                                              (s33 - s[0]) * (s33 - s[0])) +
                                       3. * s[1] * s[1]);
          }
      }
      std::vector<std::string> get_names() const override
      {
        return {"sigma_xx", "sigma_xy", "sigma_yy", "von_mises"};
      }
      dealii::UpdateFlags get_needed_update_flags() const override
      {
        return dealii::update_gradients;
      }

    private:
      fracture::ElasticConstants material;
    };
  /**
   * The .vtu flags of the field files: zlib's fastest level. The data are
   * the same; deal.II's default, the best level, took 9 of 20 s of case 1
   * at 1 mm elements for files 2.5 % smaller (1 s at the fastest).
   */
  inline dealii::DataOutBase::VtkFlags field_file_flags()
  {
    dealii::DataOutBase::VtkFlags flags;
    flags.compression_level = dealii::DataOutBase::VtkFlags::best_speed;
    return flags;
  }

  inline Point2 to_point2(const dealii::Point<2> &p) { return {p[0], p[1]}; }

  /**
   * The cell terms of ElasticModel::assemble_system(), for the one-process and
   * the distributed model alike: the stiffness (plane Hooke law), the
   * consistent mass and the load of the unit tractions on the cell's
   * boundary faces, by QGauss(degree + 1).
   */
  template <int dim>
  class CellAssembler
  {
  public:
    CellAssembler(const dealii::Mapping<dim> &mapping, const dealii::FESystem<dim> &fe,
                  const unsigned int degree, const fracture::ElasticConstants &material,
                  const double density)
      : stiffness(fe.n_dofs_per_cell(), fe.n_dofs_per_cell())
      , mass(fe.n_dofs_per_cell(), fe.n_dofs_per_cell())
      , load(fe.n_dofs_per_cell())
      , fe(fe)
      , fe_values(mapping, fe, dealii::QGauss<dim>(degree + 1),
                  dealii::update_values | dealii::update_gradients | dealii::update_JxW_values)
      , fe_face_values(mapping, fe, dealii::QGauss<dim - 1>(degree + 1),
                       dealii::update_values | dealii::update_JxW_values)
      , lambda(material.lambda_in_plane())
      , G(material.G())
      , density(density)
      , eps(fe.n_dofs_per_cell())
      , div(fe.n_dofs_per_cell())
      , phi(fe.n_dofs_per_cell())
    {}

    /// stiffness, mass and load of @p cell; @p tractions: items with .id (boundary id) and .value (Point2).
    template <class Cell, class Tractions>
    void compute(const Cell &cell, const Tractions &tractions)
    {
      const unsigned int                       n = fe.n_dofs_per_cell();
      const dealii::FEValuesExtractors::Vector displacement(0);
      fe_values.reinit(cell);
      stiffness = 0.;
      mass      = 0.;
      load      = 0.;
      for (const unsigned int q : fe_values.quadrature_point_indices())
        {
          const double JxW = fe_values.JxW(q);
          for (unsigned int i = 0; i < n; ++i)
            {
              eps[i] = fe_values[displacement].symmetric_gradient(i, q);
              div[i] = fe_values[displacement].divergence(i, q);
              phi[i] = fe_values[displacement].value(i, q);
            }
          for (unsigned int i = 0; i < n; ++i)
            for (unsigned int j = 0; j <= i; ++j)
              {
                stiffness(i, j) += (lambda * div[i] * div[j] + 2. * G * (eps[i] * eps[j])) * JxW;
                mass(i, j) += density * (phi[i] * phi[j]) * JxW;
              }
        }
      for (unsigned int i = 0; i < n; ++i)
        for (unsigned int j = 0; j < i; ++j)
          {
            stiffness(j, i) = stiffness(i, j);
            mass(j, i)      = mass(i, j);
          }
      for (const unsigned int f : cell->face_indices())
        if (cell->face(f)->at_boundary())
          for (const auto &t : tractions)
            if (t.id == cell->face(f)->boundary_id())
              {
                fe_face_values.reinit(cell, f);
                for (const unsigned int q : fe_face_values.quadrature_point_indices())
                  for (unsigned int i = 0; i < n; ++i)
                    {
                      const unsigned int c = fe.system_to_component_index(i).first;
                      load(i) += (c == 0 ? t.value.x : t.value.y) * fe_face_values.shape_value(i, q) *
                                 fe_face_values.JxW(q);
                    }
              }
    }

    dealii::FullMatrix<double> stiffness, mass;
    dealii::Vector<double>     load;

  private:
    const dealii::FESystem<dim>                  &fe;
    dealii::FEValues<dim>                         fe_values;
    dealii::FEFaceValues<dim>                     fe_face_values;
    const double                                  lambda, G, density;
    std::vector<dealii::SymmetricTensor<2, dim>> eps;
    std::vector<double>                           div;
    std::vector<dealii::Tensor<1, dim>>           phi;
  };

  /**
   * The quadrature points of ElasticModel::samples() cell by cell, for the
   * one-process and the distributed model alike: a cell that meets the
   * support of the q-domain about the tip gets the iterated rule (4 x 4
   * sub-cells of QGauss(degree + 1)) if a kink of q may cut it or it holds the
   * tip, QGauss(degree + 2) otherwise; the fields are evaluated at its points
   * and the points inside the support are handed on, in the rule's order.
   * The domain must be validated.
   */
  template <int dim>
  class CellSampler
  {
  public:
    CellSampler(const dealii::Mapping<dim> &mapping, const dealii::FESystem<dim> &fe,
                const unsigned int degree, const fracture::TipFrame &frame,
                const fracture::QDomain &domain)
      : frame(frame)
      , domain(domain)
      , support(domain.support_radius())
      , tip(frame.tip.x, frame.tip.y)
      , fine_values(mapping, fe, dealii::QIterated<dim>(dealii::QGauss<1>(degree + 1), 4), flags())
      , plain_values(mapping, fe, dealii::QGauss<dim>(degree + 2), flags())
    {}

    /**
     * Sample @p cell: unless it is beyond the support, set @p tip_in_mesh if
     * it holds the tip (while not yet set), evaluate grad u (and a, v, grad v
     * where given) at its points into gradients, accelerations, velocities,
     * velocity_gradients, and call @p emit(x, JxW, q) for each point q in the support.
     */
    template <class Cell, class VectorType, class Emit>
    void sample(const Cell &cell, const VectorType &displacement_field,
                const VectorType *acceleration_field, const VectorType *velocity_field,
                bool &tip_in_mesh, Emit &&emit)
    {
      dealii::FEValues<dim> *rule = reinit(cell, tip_in_mesh);
      if (rule == nullptr)
        return;
      dealii::FEValues<dim>                   &fe_values = *rule;
      const dealii::FEValuesExtractors::Vector displacement(0);
      const unsigned int                       n_q = fe_values.n_quadrature_points;
      gradients.resize(n_q);
      accelerations.resize(n_q);
      fe_values[displacement].get_function_gradients(displacement_field, gradients);
      if (acceleration_field)
        fe_values[displacement].get_function_values(*acceleration_field, accelerations);
      if (velocity_field)
        {
          velocities.resize(n_q);
          velocity_gradients.resize(n_q);
          fe_values[displacement].get_function_values(*velocity_field, velocities);
          fe_values[displacement].get_function_gradients(*velocity_field, velocity_gradients);
        }
      for (unsigned int q = 0; q < n_q; ++q)
        {
          const Point2 x = to_point2(fe_values.quadrature_point(q));
          if (!in_support(x))
            continue;
          emit(x, fe_values.JxW(q), q);
        }
    }

    /**
     * sample()'s rule for @p cell: nullptr if the cell is beyond the support,
     * else the FEValues of its rule reinitialised on it (and @p tip_in_mesh set
     * as sample() sets it).
     */
    template <class Cell>
    dealii::FEValues<dim> *reinit(const Cell &cell, bool &tip_in_mesh)
    {
      const double radius   = bounding_radius(cell);
      const double distance = cell->center().distance(tip);
      if (distance - radius > support)
        return nullptr;
      if (!tip_in_mesh && distance <= radius * (1. + 1e-12))
        tip_in_mesh = cell->point_inside(tip);
      const Point2 local_centre = frame.to_local(to_point2(cell->center()));
      dealii::FEValues<dim> &fe_values =
        needs_fine_rule(domain, local_centre, radius) ? fine_values : plain_values;
      fe_values.reinit(cell);
      return &fe_values;
    }

    /// Whether the point @p x (global frame) lies in the support of q (sample() emits it).
    bool in_support(const Point2 &x) const { return domain.in_support(frame.to_local(x)); }

    /// Whether sample() looks at @p cell (its bounding circle meets the support).
    template <class Cell>
    bool meets_support(const Cell &cell) const
    {
      return cell->center().distance(tip) - bounding_radius(cell) <= support;
    }

    std::vector<dealii::Tensor<2, dim>> gradients, velocity_gradients;
    std::vector<dealii::Tensor<1, dim>> accelerations, velocities;

  private:
    template <class Cell>
    static double bounding_radius(const Cell &cell)
    {
      double radius = 0.;
      for (const unsigned int v : cell->vertex_indices())
        radius = std::max(radius, cell->vertex(v).distance(cell->center()));
      return radius;
    }

    static dealii::UpdateFlags flags()
    {
      return dealii::update_values | dealii::update_gradients | dealii::update_quadrature_points |
             dealii::update_JxW_values;
    }
    const fracture::TipFrame &frame;
    const fracture::QDomain  &domain;
    const double              support;
    const dealii::Point<dim>  tip;
    dealii::FEValues<dim>     fine_values, plain_values;
  };

  /**
   * The sample points of CellSampler over the active cells of a DoFHandler,
   * with all that does not change while the model steps: the cells that hold
   * points in the support, their DoF indices, and at each point (in
   * CellSampler::sample()'s order) its position, weight and the values and
   * gradients of the shape functions. gradients() and values() then evaluate a
   * nodal field there without FEValues, as FEValuesViews::Vector's
   * get_function_gradients() and get_function_values() do: the same sums in
   * the same order, unfused, so that the results agree bit for bit (the
   * points of a cell side by side, for the vector units).
   */
  template <int dim>
  class SamplePoints
  {
  public:
    /// The points of CellSampler(mapping, fe, degree, frame, domain) over @p dof_handler's active cells.
    SamplePoints(const dealii::Mapping<dim> &mapping, const dealii::FESystem<dim> &fe,
                 const unsigned int degree, const dealii::DoFHandler<dim> &dof_handler,
                 const fracture::TipFrame &frame, const fracture::QDomain &domain)
      : n(fe.n_dofs_per_cell())
      , component(n)
    {
      for (unsigned int i = 0; i < n; ++i)
        component[i] = fe.system_to_component_index(i).first;
      CellSampler<dim>                             sampler(mapping, fe, degree, frame, domain);
      std::vector<dealii::types::global_dof_index> cell_dofs(n);
      std::vector<unsigned int>                    in_support;
      for (const auto &cell : dof_handler.active_cell_iterators())
        {
          dealii::FEValues<dim> *rule = sampler.reinit(cell, tip_in_mesh);
          if (rule == nullptr)
            continue;
          const dealii::FEValues<dim> &fe_values = *rule;
          in_support.clear();
          for (const unsigned int q : fe_values.quadrature_point_indices())
            if (sampler.in_support(to_point2(fe_values.quadrature_point(q))))
              in_support.push_back(q);
          if (in_support.empty())
            continue;
          cell->get_dof_indices(cell_dofs);
          dofs.insert(dofs.end(), cell_dofs.begin(), cell_dofs.end());
          cell_start.push_back(position.size());
          const std::size_t n_points = in_support.size();
          max_points                 = std::max(max_points, n_points);
          for (const unsigned int q : in_support)
            {
              position.push_back(to_point2(fe_values.quadrature_point(q)));
              weight.push_back(fe_values.JxW(q));
            }
          // shape functions i, (derivatives d,) points p of the cell: [i][p] and [i][d][p]
          for (unsigned int i = 0; i < n; ++i)
            for (const unsigned int q : in_support)
              shape_value.push_back(fe_values.shape_value_component(i, q, component[i]));
          for (unsigned int i = 0; i < n; ++i)
            for (unsigned int d = 0; d < dim; ++d)
              for (const unsigned int q : in_support)
                shape_gradient.push_back(fe_values.shape_grad_component(i, q, component[i])[d]);
        }
      cell_start.push_back(position.size());
    }

    std::size_t size() const { return position.size(); }

    /// grad u (row-major) of the nodal field @p field at every point, into @p out (resized).
    template <class VectorType>
    void gradients(const VectorType &field, std::vector<Tensor2> &out) const
    {
      static_assert(dim == 2, "Tensor2 holds a 2 x 2 gradient");
      out.resize(size());
      std::vector<double> local(n), sums(dim * dim * max_points);
      for (std::size_t c = 0; c + 1 < cell_start.size(); ++c)
        {
          const std::size_t first = cell_start[c], n_points = cell_start[c + 1] - first;
          cell_values(field, c, local);
          accumulate(local.data(), shape_gradient.data() + dim * n * first, dim * n_points,
                     sums.data());
          // sums: [component][derivative][point]
          for (std::size_t p = 0; p < n_points; ++p)
            out[first + p] = {{sums[p], sums[n_points + p], sums[2 * n_points + p],
                               sums[3 * n_points + p]}};
        }
    }

    /// The nodal field @p field at every point, into @p out (resized).
    template <class VectorType>
    void values(const VectorType &field, std::vector<Point2> &out) const
    {
      out.resize(size());
      std::vector<double> local(n), sums(dim * max_points);
      for (std::size_t c = 0; c + 1 < cell_start.size(); ++c)
        {
          const std::size_t first = cell_start[c], n_points = cell_start[c + 1] - first;
          cell_values(field, c, local);
          accumulate(local.data(), shape_value.data() + n * first, n_points, sums.data());
          for (std::size_t p = 0; p < n_points; ++p)
            out[first + p] = {sums[p], sums[n_points + p]};
        }
    }

    /**
     * The transpose of gradients(): adds to @p per_dof (one entry per DoF of
     * the DoFHandler) the coefficients of the nodal values in
     * sum_k c[k] : grad u(x_k) (@p c row-major, one per point).
     */
    void add_transpose_gradients(const std::vector<Tensor2> &c, std::vector<double> &per_dof) const
    {
      for (std::size_t cell = 0; cell + 1 < cell_start.size(); ++cell)
        {
          const std::size_t first = cell_start[cell], n_points = cell_start[cell + 1] - first;
          const double     *grad  = shape_gradient.data() + dim * n * first;
          for (unsigned int i = 0; i < n; ++i)
            {
              double sum = 0.;
              for (unsigned int d = 0; d < dim; ++d)
                for (std::size_t p = 0; p < n_points; ++p)
                  sum += c[first + p][dim * component[i] + d] * grad[(dim * i + d) * n_points + p];
              per_dof[dofs[n * cell + i]] += sum;
            }
        }
    }

    /// The transpose of values(): as add_transpose_gradients() for sum_k c[k] . u(x_k).
    void add_transpose_values(const std::vector<Point2> &c, std::vector<double> &per_dof) const
    {
      for (std::size_t cell = 0; cell + 1 < cell_start.size(); ++cell)
        {
          const std::size_t first = cell_start[cell], n_points = cell_start[cell + 1] - first;
          const double     *value = shape_value.data() + n * first;
          for (unsigned int i = 0; i < n; ++i)
            {
              double sum = 0.;
              for (std::size_t p = 0; p < n_points; ++p)
                sum += (component[i] == 0 ? c[first + p].x : c[first + p].y) * value[i * n_points + p];
              per_dof[dofs[n * cell + i]] += sum;
            }
        }
    }

    /// The DoFs of the cells with points, each once, in increasing order.
    std::vector<dealii::types::global_dof_index> dof_indices() const
    {
      std::vector<dealii::types::global_dof_index> result(dofs);
      std::sort(result.begin(), result.end());
      result.erase(std::unique(result.begin(), result.end()), result.end());
      return result;
    }

    std::vector<Point2> position; ///< x of each point (m)
    std::vector<double> weight;   ///< JxW of each point (m^2)
    bool                tip_in_mesh = false; ///< whether a cell holds the tip

  private:
    template <class VectorType>
    void cell_values(const VectorType &field, const std::size_t c, std::vector<double> &local) const
    {
      for (unsigned int i = 0; i < n; ++i)
        local[i] = field(dofs[n * c + i]);
    }

    // No fused multiply-adds: the sums of deal.II's FEValuesViews (built
    // without them), bit for bit.
#pragma GCC push_options
#pragma GCC optimize("fp-contract=off")
    /**
     * sums[component(i)][j] = sum over the DoFs i of one cell, in order, of
     * local[i] shape[i][j] (j < @p length), skipping zero DoF values, as
     * FEValuesViews does.
     */
    void accumulate(const double *local, const double *shape, const std::size_t length,
                    double *sums) const
    {
      std::fill(sums, sums + dim * length, 0.);
      for (unsigned int i = 0; i < n; ++i)
        {
          const double value = local[i];
          if (value == 0.)
            continue;
          double       *s  = sums + component[i] * length;
          const double *sh = shape + i * length;
          for (std::size_t j = 0; j < length; ++j)
            s[j] += value * sh[j];
        }
    }
#pragma GCC pop_options

    unsigned int                                 n;              ///< DoFs per cell
    std::vector<unsigned int>                    component;      ///< of each local DoF
    std::vector<dealii::types::global_dof_index> dofs;           ///< n per cell with points
    std::vector<std::size_t>                     cell_start;     ///< its first point; one past the end last
    std::size_t                                  max_points = 0; ///< in one cell
    std::vector<double>                          shape_value;    ///< per cell: [i][point]
    std::vector<double>                          shape_gradient; ///< per cell: [i][d][point]
  };
} // namespace peridsif::fem::internal
