#pragma once
/**
 * @file fem_internal.h
 * Pieces of the FEM module shared by the one-process model (elastic_model.cc)
 * and the distributed one (distributed_model.cc); not installed.
 */
#include <peridsif/fem/fem_mesh.h>
#include <peridsif/fem/run_fem.h>
#include <peridsif/fracture/analytic.h>
#include <peridsif/fracture/elastic_constants.h>
#include <peridsif/fracture/q_domain.h>

#include <deal.II/numerics/data_postprocessor.h>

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
} // namespace peridsif::fem::internal
