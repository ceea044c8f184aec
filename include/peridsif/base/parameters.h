#pragma once
/**
 * @file parameters.h
 * The case file: a deal.II ParameterHandler with one subsection per module
 * (step-44 style). Each struct declares its entries, with range and unit in
 * the documentation, and parses them; derived values are checked here so that
 * a bad case fails before any work is done.
 */
#include <cstddef>
#include <map>
#include <string>
#include <utility>
#include <vector>

namespace dealii
{
  class ParameterHandler;
}

namespace peridsif
{
  /// Plane strain or plane stress.
  enum class PlaneCondition
  {
    strain,
    stress
  };

  namespace parameters
  {
    /// Subsection "Geometry": the gmsh file and its parameters.
    struct Geometry
    {
      std::string                   mesh_file;     ///< absolute path once parsed
      std::map<std::string, double> mesh_constants; ///< DefineConstant overrides
      double                        mesh_size = 0.; ///< m; 0 = the file's own
      std::vector<std::string>      crack_groups;   ///< empty = every group crack*

      static void declare_parameters(dealii::ParameterHandler &prm);
      void parse_parameters(dealii::ParameterHandler &prm, const std::string &case_directory);
    };

    /// Subsection "Material": isotropic linear elasticity.
    struct Material
    {
      double         youngs_modulus  = 199.992e9; ///< Pa
      double         poissons_ratio  = 0.3;
      double         density         = 5000.;     ///< kg/m^3
      PlaneCondition plane_condition = PlaneCondition::strain;

      static void declare_parameters(dealii::ParameterHandler &prm);
      void        parse_parameters(dealii::ParameterHandler &prm);
    };

    /// Subsection "Peridynamics": discretisation of the OSPD model.
    struct Peridynamics
    {
      double       particle_spacing = 5e-5; ///< d (m)
      double       horizon_factor   = 4.;   ///< delta / d
      std::string  arrangement      = "regular";
      double       irregularity     = 0.3;  ///< beta_irr
      unsigned int random_seed      = 1;
      std::string  influence        = "gaussian";
      bool         partial_volumes  = true;
      std::string  surface_correction = "none"; ///< none|volume

      double horizon() const { return horizon_factor * particle_spacing; }

      static void declare_parameters(dealii::ParameterHandler &prm);
      void        parse_parameters(dealii::ParameterHandler &prm);
    };

    /// A traction (t_x, t_y) in Pa applied on a named edge.
    struct EdgeTraction
    {
      std::string edge;
      double      tx = 0.;
      double      ty = 0.;
    };

    /// A prescribed velocity (v_x, v_y) in m/s on a named edge; a component
    /// that is not driven is left free (drive_x, drive_y false).
    struct EdgeVelocity
    {
      std::string edge;
      bool        drive_x = false;
      bool        drive_y = false;
      double      vx      = 0.;
      double      vy      = 0.;
    };

    /// Subsection "Loads": tractions, prescribed velocities, constraints and
    /// the time functions.
    struct Loads
    {
      std::vector<EdgeTraction> tractions;
      std::string               time_function = "heaviside"; ///< heaviside|ramp
      double                    ramp_time     = 0.;          ///< s
      std::vector<EdgeVelocity> velocities;
      std::string               velocity_time_function = "step"; ///< step|ramp
      double                    velocity_ramp_time     = 0.;     ///< s
      std::vector<std::string>  clamped_edges;
      std::vector<std::string>  fixed_x_edges;
      std::vector<std::string>  fixed_y_edges;
      double                    constraint_layer = 1.; ///< thickness / horizon

      /// The load factor at time @p t.
      double time_factor(double t) const;

      static void declare_parameters(dealii::ParameterHandler &prm);
      void        parse_parameters(dealii::ParameterHandler &prm);
    };

    /// Subsection "Time": the integrator.
    struct Time
    {
      std::string  analysis       = "dynamic"; ///< dynamic|quasi-static
      double       end_time       = 16e-6;     ///< s
      double       time_step      = 0.;        ///< s; 0 = safety x estimated stable step
      double       safety_factor  = 0.7;
      double       relaxation_tolerance = 1e-6;
      unsigned int max_relaxation_steps = 200000;

      static void declare_parameters(dealii::ParameterHandler &prm);
      void        parse_parameters(dealii::ParameterHandler &prm);
    };

    /// Subsection "Output".
    struct Output
    {
      std::string  directory      = "results";
      double       field_interval = 0.;   ///< s; 0 = fields at the end only
      bool         write_fields   = true;
      double       progress_interval = 2.; ///< s of wall time between progress lines
      double       checkpoint_interval = 0.; ///< s of simulated time; 0 = no checkpoints
      double       energy_tolerance    = 0.01; ///< of the energy put in; see Energy::balance_error()

      static void declare_parameters(dealii::ParameterHandler &prm);
      void parse_parameters(dealii::ParameterHandler &prm, const std::string &case_directory);
    };

    /// Subsection "Benchmark": the force-loop timing.
    struct Benchmark
    {
      unsigned int steps = 20;
      std::string  threads = "1,2";
      unsigned int run_steps = 200; ///< complete steps of the case's run timed (0: none)

      static void declare_parameters(dealii::ParameterHandler &prm);
      void        parse_parameters(dealii::ParameterHandler &prm);
    };

    /// Every subsection of a case file.
    struct Case
    {
      Geometry     geometry;
      Material     material;
      Peridynamics peridynamics;
      Loads        loads;
      Time         time;
      Output       output;
      Benchmark    benchmark;

      static void declare_parameters(dealii::ParameterHandler &prm);
      void parse_parameters(dealii::ParameterHandler &prm, const std::string &case_directory);
    };

    /// Reads @p case_file into @p prm (declared by Case::declare_parameters),
    /// applies the overrides "Subsection/Entry=value" in order, and parses it.
    /// Every failure is a peridsif::Error with one line.
    Case read_case(dealii::ParameterHandler             &prm,
                   const std::string                    &case_file,
                   const std::vector<std::string>       &overrides);

    /// Every entry of @p prm outside the subsection Output, as text: what a
    /// checkpoint must have been written with to be resumed (the folder,
    /// the output intervals and the checkpoint interval may change).
    std::string case_fingerprint(const dealii::ParameterHandler &prm);

    /// Apply one override "Sub/Sub/Entry=value" to @p prm.
    void apply_override(dealii::ParameterHandler &prm, const std::string &assignment);

    /// Split "a, b ,c" into trimmed non-empty items.
    std::vector<std::string> split_list(const std::string &text, char separator = ',');

    /// The most time steps a run may take (10^9: days of wall time at any size).
    inline constexpr double max_time_steps = 1e9;

    /// The number of steps of @p time_step (s, > 0) to @p end_time (s), ceil(end / step)
    /// less round-off; an Error naming Time/End time and @p step_entry when it is not
    /// finite or above max_time_steps (an end time of 1e300 s, a step of 1e-300 s).
    std::size_t step_count(double end_time, double time_step, const std::string &step_entry);
  } // namespace parameters
} // namespace peridsif
