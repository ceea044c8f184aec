#include <peridsif/base/exceptions.h>
#include <peridsif/base/parameters.h>
#include <peridsif/base/text.h>

#include <deal.II/base/exceptions.h>
#include <deal.II/base/parameter_handler.h>

#include <boost/property_tree/json_parser.hpp>
#include <boost/property_tree/ptree.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace peridsif::parameters
{
  using dealii::ParameterHandler;
  using dealii::Patterns::Anything;
  using dealii::Patterns::Bool;
  using dealii::Patterns::Double;
  using dealii::Patterns::Integer;
  using dealii::Patterns::Selection;

  namespace
  {
    using text::trim;

    /// Collapse a deal.II exception text into one informative line: the part
    /// after "Additional information:" and before "Stacktrace:", without the
    /// dashes of deal.II's frame in front.
    std::string one_line(const std::string &what)
    {
      std::string message = what;
      const auto  info = message.find("Additional information:");
      if (info != std::string::npos)
        message = message.substr(info + std::string("Additional information:").size());
      const auto stack = message.find("Stacktrace:");
      if (stack != std::string::npos)
        message = message.substr(0, stack);
      const auto begin = message.find_first_not_of(" \t\r\n-");
      if (begin == std::string::npos)
        return "";
      return text::one_line(message.substr(begin));
    }

    std::string resolve_path(const std::string &path, const std::string &directory)
    {
      if (path.empty())
        return path;
      std::filesystem::path p(path);
      if (p.is_relative() && !directory.empty())
        p = std::filesystem::path(directory) / p;
      return p.lexically_normal().string();
    }

    double to_double(const std::string &number, const std::string &what)
    {
      if (const auto value = text::to_double(number); value && std::isfinite(*value))
        return *value;
      throw Error("cannot read '" + number + "' as a finite number in " + what);
    }
  } // namespace

  std::vector<std::string> split_list(const std::string &list, const char separator)
  {
    return text::split_list(list, separator);
  }

  std::size_t step_count(const double end_time, const double time_step,
                         const std::string &step_entry)
  {
    const double n = std::ceil(end_time / time_step - 1e-9);
    if (!(std::isfinite(n) && n <= max_time_steps))
      {
        std::ostringstream message;
        message << "Time/End time = " << end_time << " s needs " << n << " steps of " << time_step
                << " s (" << step_entry << "), more than " << max_time_steps;
        throw Error(message.str());
      }
    return static_cast<std::size_t>(std::max(n, 0.));
  }

  // ---------------------------------------------------------------- Geometry
  void Geometry::declare_parameters(ParameterHandler &prm)
  {
    prm.enter_subsection("Geometry");
    prm.declare_entry("Mesh file", "../meshes/inclined_crack.geo", Anything(),
                      "The plate: a gmsh .geo file (meshed by the program) or a .msh file, "
                      "with named physical groups for the plate surface, the loaded or "
                      "constrained edges and the cracks (crack*). A relative path is taken "
                      "relative to the case file's folder.");
    prm.declare_entry("Mesh parameters", "", Anything(),
                      "Overrides of the .geo file's DefineConstant values, as "
                      "'name=value, name=value' (lengths in m, angles in degrees).");
    prm.declare_entry("Mesh size", "0", Double(0.),
                      "Characteristic length of the geometry mesh (m); 0 keeps the file's "
                      "own 'lc'. The geometry mesh only describes the boundary for the "
                      "particles; it does not set the particle spacing.");
    prm.declare_entry("Crack groups", "", Anything(),
                      "Comma-separated names of the physical curve groups that are cracks, in "
                      "the order in which their tips are numbered; empty: every group whose "
                      "name starts with 'crack', sorted by name.");
    prm.leave_subsection();
  }

  void Geometry::parse_parameters(ParameterHandler &prm, const std::string &case_directory)
  {
    prm.enter_subsection("Geometry");
    mesh_file = resolve_path(prm.get("Mesh file"), case_directory);
    mesh_constants.clear();
    for (const auto &item : split_list(prm.get("Mesh parameters")))
      {
        const auto eq = item.find('=');
        require(eq != std::string::npos && eq > 0,
                "Geometry/Mesh parameters: '" + item + "' is not of the form name=value");
        mesh_constants[trim(item.substr(0, eq))] =
          to_double(trim(item.substr(eq + 1)), "Geometry/Mesh parameters");
      }
    mesh_size    = prm.get_double("Mesh size");
    crack_groups = split_list(prm.get("Crack groups"));
    prm.leave_subsection();
  }

  // ---------------------------------------------------------------- Material
  void Material::declare_parameters(ParameterHandler &prm)
  {
    prm.enter_subsection("Material");
    prm.declare_entry("Young's modulus", "199.992e9", Double(0.), "E (Pa), > 0.");
    prm.declare_entry("Poisson's ratio", "0.3", Double(-1., 0.5),
                      "nu, -1 < nu < 0.5 (dimensionless).");
    prm.declare_entry("Density", "5000", Double(0.), "rho (kg/m^3), > 0.");
    prm.declare_entry("Plane condition", "strain", Selection("strain|stress"),
                      "Plane strain or plane stress.");
    prm.leave_subsection();
  }

  void Material::parse_parameters(ParameterHandler &prm)
  {
    prm.enter_subsection("Material");
    youngs_modulus  = prm.get_double("Young's modulus");
    poissons_ratio  = prm.get_double("Poisson's ratio");
    density         = prm.get_double("Density");
    plane_condition = prm.get("Plane condition") == "strain" ? PlaneCondition::strain :
                                                               PlaneCondition::stress;
    prm.leave_subsection();
    require(youngs_modulus > 0., "Material/Young's modulus must be > 0");
    require(density > 0., "Material/Density must be > 0");
    // A wave speed sqrt(E / rho) at or above the speed of light is no material
    // (and overflows the stable step and the stiffness).
    if (!(std::sqrt(youngs_modulus / density) < 299792458.))
      {
        std::ostringstream message;
        message << "Material/Young's modulus / Density: the wave speed sqrt(E / rho) = "
                << std::sqrt(youngs_modulus / density) << " m/s is not below the speed of light";
        throw Error(message.str());
      }
    require(poissons_ratio < 0.5 && poissons_ratio > -1.,
            "Material/Poisson's ratio must satisfy -1 < nu < 0.5 (got " +
              std::to_string(poissons_ratio) + ")");
  }

  // ------------------------------------------------------------ Peridynamics
  void Peridynamics::declare_parameters(ParameterHandler &prm)
  {
    prm.enter_subsection("Peridynamics");
    prm.declare_entry("Particle spacing", "5e-5", Double(0.), "d (m), > 0.");
    prm.declare_entry("Horizon factor", "4", Double(0.),
                      "delta / d (dimensionless); must be > 1. The paper uses 4.");
    prm.declare_entry("Arrangement", "regular", Selection("regular|irregular"),
                      "regular: cell-centred square lattice; irregular: each lattice point "
                      "moved by d r beta_irr, r uniform in [-1, 1] per coordinate (seed Eq. 31).");
    prm.declare_entry("Irregularity", "0.3", Double(0., 0.5),
                      "beta_irr of the irregular arrangement (dimensionless), 0 <= beta < 0.5.");
    prm.declare_entry("Random seed", "1", Integer(0),
                      "Seed of the generator of the irregular arrangement.");
    prm.declare_entry("Influence function", "gaussian", Selection("gaussian|constant|conical"),
                      "omega(|xi|): gaussian exp(-|xi|^2/delta^2), constant 1, conical "
                      "1 - |xi|/delta.");
    prm.declare_entry("Partial volumes", "true", Bool(),
                      "Scale bonds near the horizon by the fraction of the neighbour's cell "
                      "inside it: beta = 1/2 + (delta - |xi|)/d.");
    prm.declare_entry("Surface correction", "none", Selection("none|volume"),
                      "Correction of the PD skin effect near free surfaces and crack faces: "
                      "none, or volume (Le & Bobaru 2018): every bond weight scaled by "
                      "2 V0 / (V_H(x) + V_H(x')), V_H a particle's family volume and V0 that of "
                      "an interior particle.");
    prm.leave_subsection();
  }

  void Peridynamics::parse_parameters(ParameterHandler &prm)
  {
    prm.enter_subsection("Peridynamics");
    particle_spacing = prm.get_double("Particle spacing");
    horizon_factor   = prm.get_double("Horizon factor");
    arrangement      = prm.get("Arrangement");
    irregularity     = prm.get_double("Irregularity");
    random_seed      = prm.get_integer("Random seed");
    influence        = prm.get("Influence function");
    partial_volumes  = prm.get_bool("Partial volumes");
    surface_correction = prm.get("Surface correction");
    prm.leave_subsection();
    require(particle_spacing > 0., "Peridynamics/Particle spacing must be > 0");
    require(horizon_factor > 1.,
            "Peridynamics/Horizon factor must be > 1: the horizon must be larger than the "
            "particle spacing (got " + std::to_string(horizon_factor) + ")");
    require(irregularity < 0.5, "Peridynamics/Irregularity must be < 0.5");
    // The bond reach (delta + d/2) and the lattice extents must be finite numbers.
    if (!std::isfinite(4. * horizon_factor * particle_spacing))
      {
        std::ostringstream message;
        message << "Peridynamics/Particle spacing x Horizon factor (the horizon, "
                << particle_spacing << " x " << horizon_factor << " m) must be a finite length";
        throw Error(message.str());
      }
  }

  // ------------------------------------------------------------------- Loads
  double Loads::time_factor(const double t) const
  {
    if (t < 0.)
      return 0.;
    if (time_function == "ramp" && ramp_time > 0.)
      return std::min(1., t / ramp_time);
    return 1.;
  }

  void Loads::declare_parameters(ParameterHandler &prm)
  {
    prm.enter_subsection("Loads");
    prm.declare_entry("Tractions", "top: 0 1e6; bottom: 0 -1e6", Anything(),
                      "Tractions on named edges, 'edge: t_x t_y; edge: t_x t_y' (Pa). In PD "
                      "each is applied as a body force on the outermost particle layer "
                      "(thickness d), scaled so that the total force is exactly t times the "
                      "edge length.");
    prm.declare_entry("Time function", "heaviside", Selection("heaviside|ramp"),
                      "Load history f(t): heaviside f = 1 for t >= 0; ramp f = min(1, t / "
                      "ramp time).");
    prm.declare_entry("Ramp time", "0", Double(0.), "Duration of the ramp (s).");
    prm.declare_entry("Velocities", "", Anything(),
                      "Prescribed velocities on named edges, 'edge: v_x v_y; edge: v_x v_y' "
                      "(m/s), each component a number or 'free' (not driven). The driven "
                      "components of the particles within the constraint layer of the edge "
                      "follow u = v G(t), G the integral of the velocity time function; the "
                      "work they do is part of the energy balance. Dynamic analysis of the "
                      "particle model only; an edge may not also carry a traction or a "
                      "constraint in a driven component.");
    prm.declare_entry("Velocity time function", "step", Selection("step|ramp"),
                      "Velocity history g(t): step g = 1 for t > 0 (the velocity jumps at "
                      "t = 0+); ramp g = min(1, t / velocity ramp time). The tractions keep "
                      "their own Time function.");
    prm.declare_entry("Velocity ramp time", "0", Double(0.),
                      "Duration of the velocity ramp (s), > 0 with the ramp.");
    prm.declare_entry("Clamped edges", "", Anything(),
                      "Comma-separated named edges whose particle layer is fixed (u = 0).");
    prm.declare_entry("Fixed x edges", "", Anything(),
                      "Named edges whose particle layer has u_x = 0 (rollers).");
    prm.declare_entry("Fixed y edges", "", Anything(),
                      "Named edges whose particle layer has u_y = 0 (rollers).");
    prm.declare_entry("Constraint layer", "1", Double(0.),
                      "Thickness of the constrained particle layer, in horizons.");
    prm.leave_subsection();
  }

  void Loads::parse_parameters(ParameterHandler &prm)
  {
    prm.enter_subsection("Loads");
    tractions.clear();
    for (const auto &item : split_list(prm.get("Tractions"), ';'))
      {
        const auto colon = item.find(':');
        require(colon != std::string::npos,
                "Loads/Tractions: '" + item + "' is not of the form 'edge: t_x t_y'");
        EdgeTraction t;
        t.edge = trim(item.substr(0, colon));
        std::istringstream values(item.substr(colon + 1));
        std::string        extra;
        require(static_cast<bool>(values >> t.tx >> t.ty) && !(values >> extra),
                "Loads/Tractions: '" + item + "' needs two numbers t_x t_y (Pa)");
        tractions.push_back(t);
      }
    velocities.clear();
    for (const auto &item : split_list(prm.get("Velocities"), ';'))
      {
        const auto colon = item.find(':');
        require(colon != std::string::npos && colon > 0,
                "Loads/Velocities: '" + item + "' is not of the form 'edge: v_x v_y'");
        EdgeVelocity v;
        v.edge = trim(item.substr(0, colon));
        std::istringstream       values(item.substr(colon + 1));
        std::vector<std::string> words;
        for (std::string word; values >> word;)
          words.push_back(word);
        require(words.size() == 2, "Loads/Velocities: '" + item +
                                     "' needs two components v_x v_y (m/s or 'free')");
        const auto component = [&](const std::string &word, bool &driven, double &value) {
          if (word == "free")
            return;
          const auto number = text::to_double(word);
          require(number && std::isfinite(*number),
                  "Loads/Velocities: '" + item + "': '" + word +
                    "' is neither a finite velocity (m/s) nor 'free'");
          driven = true;
          value  = *number;
        };
        component(words[0], v.drive_x, v.vx);
        component(words[1], v.drive_y, v.vy);
        require(v.drive_x || v.drive_y,
                "Loads/Velocities: '" + item + "' drives no component (both are 'free')");
        for (const auto &other : velocities)
          require(other.edge != v.edge,
                  "Loads/Velocities: the edge '" + v.edge + "' is given more than once");
        velocities.push_back(v);
      }
    velocity_time_function = prm.get("Velocity time function");
    velocity_ramp_time     = prm.get_double("Velocity ramp time");
    time_function    = prm.get("Time function");
    ramp_time        = prm.get_double("Ramp time");
    clamped_edges    = split_list(prm.get("Clamped edges"));
    fixed_x_edges    = split_list(prm.get("Fixed x edges"));
    fixed_y_edges    = split_list(prm.get("Fixed y edges"));
    constraint_layer = prm.get_double("Constraint layer");
    prm.leave_subsection();
    require(time_function != "ramp" || ramp_time > 0.,
            "Loads/Ramp time must be > 0 with the ramp time function");
    require(velocity_time_function != "ramp" || velocity_ramp_time > 0.,
            "Loads/Velocity ramp time must be > 0 with the ramp velocity time function");
    // A driven component has its displacement prescribed: a traction or a
    // constraint on the same edge and component would be overridden silently.
    const auto listed = [](const std::vector<std::string> &edges, const std::string &edge) {
      return std::find(edges.begin(), edges.end(), edge) != edges.end();
    };
    for (const auto &v : velocities)
      {
        const std::string what = "Loads/Velocities: the edge '" + v.edge + "' is driven in ";
        for (const auto &t : tractions)
          require(t.edge != v.edge || !((v.drive_x && t.tx != 0.) || (v.drive_y && t.ty != 0.)),
                  what + "a component that Loads/Tractions also loads");
        require(!listed(clamped_edges, v.edge),
                "Loads/Velocities: the edge '" + v.edge + "' is driven and in Loads/Clamped edges");
        require(!v.drive_x || !listed(fixed_x_edges, v.edge), what + "x and in Loads/Fixed x edges");
        require(!v.drive_y || !listed(fixed_y_edges, v.edge), what + "y and in Loads/Fixed y edges");
      }
  }

  // -------------------------------------------------------------------- Time
  void Time::declare_parameters(ParameterHandler &prm)
  {
    prm.enter_subsection("Time");
    prm.declare_entry("Analysis", "dynamic", Selection("dynamic|quasi-static"),
                      "dynamic: explicit central differences up to the end time; "
                      "quasi-static: adaptive dynamic relaxation (Kilic & Madenci 2010) to "
                      "the static solution under the full load.");
    prm.declare_entry("End time", "16e-6", Double(0.), "Duration of the dynamic run (s).");
    prm.declare_entry("Time step", "0", Double(0.),
                      "Time step (s); 0 = Safety factor x the stable step estimated from "
                      "the particle set. A given step above the estimated stable one is an "
                      "error.");
    prm.declare_entry("Safety factor", "0.7", Double(0., 1.),
                      "Fraction of the estimated stable time step used (0 < s <= 1).");
    prm.declare_entry("Relaxation tolerance", "1e-6", Double(0.),
                      "Dynamic relaxation stops when the largest residual force is below this "
                      "fraction of the largest applied force.");
    prm.declare_entry("Maximum relaxation steps", "200000", Integer(1),
                      "Dynamic relaxation gives up (with an error) after this many steps.");
    prm.leave_subsection();
  }

  void Time::parse_parameters(ParameterHandler &prm)
  {
    prm.enter_subsection("Time");
    analysis             = prm.get("Analysis");
    end_time             = prm.get_double("End time");
    time_step            = prm.get_double("Time step");
    safety_factor        = prm.get_double("Safety factor");
    relaxation_tolerance = prm.get_double("Relaxation tolerance");
    max_relaxation_steps = prm.get_integer("Maximum relaxation steps");
    prm.leave_subsection();
    require(safety_factor > 0., "Time/Safety factor must be > 0");
  }

  // ------------------------------------------------------------------ Output
  void Output::declare_parameters(ParameterHandler &prm)
  {
    prm.enter_subsection("Output");
    prm.declare_entry("Directory", "results", Anything(),
                      "Folder for the results (created if needed); relative to the current "
                      "folder. The command line's -o overrides it.");
    prm.declare_entry("Field interval", "0", Double(0.),
                      "Simulated time between field outputs (s); 0: only the first and last.");
    prm.declare_entry("Write fields", "true", Bool(),
                      "Write HDF5/XDMF fields (displacement, velocity, damage, stress).");
    prm.declare_entry("Progress interval", "2", Double(0.),
                      "Wall-clock seconds between progress lines on stdout; 0 = none.");
    prm.declare_entry("Checkpoint interval", "0", Double(0.),
                      "Simulated time between checkpoints of a dynamic run (s), written "
                      "atomically to checkpoint.bin in the output folder (and at the end); "
                      "continue a run that was cut with --restart DIR. 0 = none.");
    prm.declare_entry("Energy tolerance", "0.01", Double(0.),
                      "Largest drift of the energy balance (kinetic + strain + dissipated "
                      "energy against the initial energy plus the work of the loads), as a "
                      "fraction of the energy put in, before the log and the report say so.");
    prm.leave_subsection();
  }

  void Output::parse_parameters(ParameterHandler &prm, const std::string &)
  {
    prm.enter_subsection("Output");
    directory         = prm.get("Directory");
    field_interval    = prm.get_double("Field interval");
    write_fields      = prm.get_bool("Write fields");
    progress_interval = prm.get_double("Progress interval");
    checkpoint_interval = prm.get_double("Checkpoint interval");
    energy_tolerance    = prm.get_double("Energy tolerance");
    prm.leave_subsection();
    require(!directory.empty(), "Output/Directory must not be empty");
    require(std::isfinite(checkpoint_interval),
            "Output/Checkpoint interval must be a finite time (s), or 0 for none");
    require(std::isfinite(energy_tolerance), "Output/Energy tolerance must be a finite fraction");
  }

  // --------------------------------------------------------------- Benchmark
  void Benchmark::declare_parameters(ParameterHandler &prm)
  {
    prm.enter_subsection("Benchmark");
    prm.declare_entry("Steps", "20", Integer(1),
                      "Force evaluations timed per thread count by 'peridsif benchmark'.");
    prm.declare_entry("Threads", "1,2", Anything(),
                      "Comma-separated thread counts to time, the last one reported last.");
    prm.declare_entry("Run steps", "200", Integer(0),
                      "Complete steps of the case's own run (forces, integration, boundary "
                      "conditions, the DSIF when due) timed by 'peridsif benchmark' with the last "
                      "thread count, beside the force loop alone; 0: none.");
    prm.leave_subsection();
  }

  void Benchmark::parse_parameters(ParameterHandler &prm)
  {
    prm.enter_subsection("Benchmark");
    steps   = prm.get_integer("Steps");
    threads = prm.get("Threads");
    run_steps = prm.get_integer("Run steps");
    prm.leave_subsection();
    const auto counts = split_list(threads);
    require(!counts.empty(), "Benchmark/Threads: at least one thread count is needed");
    for (const auto &count : counts)
      {
        const auto n = text::to_double(count);
        require(n && *n >= 1. && *n <= 4096. && *n == std::floor(*n),
                "Benchmark/Threads: '" + count + "' is not a whole number from 1 to 4096");
      }
  }

  // -------------------------------------------------------------------- Case
  void Case::declare_parameters(ParameterHandler &prm)
  {
    Geometry::declare_parameters(prm);
    Material::declare_parameters(prm);
    Peridynamics::declare_parameters(prm);
    Loads::declare_parameters(prm);
    Time::declare_parameters(prm);
    Output::declare_parameters(prm);
    Benchmark::declare_parameters(prm);
  }

  void Case::parse_parameters(ParameterHandler &prm, const std::string &case_directory)
  {
    geometry.parse_parameters(prm, case_directory);
    material.parse_parameters(prm);
    peridynamics.parse_parameters(prm);
    loads.parse_parameters(prm);
    time.parse_parameters(prm);
    output.parse_parameters(prm, case_directory);
    benchmark.parse_parameters(prm);
    require(loads.velocities.empty() || time.analysis == "dynamic",
            "Loads/Velocities: a prescribed velocity has no static meaning; use Time/Analysis = "
            "dynamic");
  }

  void apply_override(ParameterHandler &prm, const std::string &assignment)
  {
    const auto eq = assignment.find('=');
    require(eq != std::string::npos,
            "--set '" + assignment + "': expected \"Subsection/Entry=value\"");
    const std::string path  = trim(assignment.substr(0, eq));
    const std::string value = trim(assignment.substr(eq + 1));
    const auto        parts = split_list(path, '/');
    require(parts.size() >= 2,
            "--set '" + assignment + "': expected \"Subsection/Entry=value\"");
    unsigned int entered = 0;
    try
      {
        for (std::size_t i = 0; i + 1 < parts.size(); ++i, ++entered)
          prm.enter_subsection(parts[i]);
        prm.set(parts.back(), value);
      }
    catch (const dealii::ExceptionBase &e)
      {
        for (unsigned int i = 0; i < entered; ++i)
          prm.leave_subsection();
        throw Error("--set '" + assignment + "': " + one_line(e.what()));
      }
    for (unsigned int i = 0; i < entered; ++i)
      prm.leave_subsection();
  }

  std::string case_fingerprint(const ParameterHandler &prm)
  {
    std::stringstream json;
    prm.print_parameters(json, ParameterHandler::JSON);
    boost::property_tree::ptree tree;
    boost::property_tree::read_json(json, tree);
    tree.erase("Output");
    std::ostringstream text;
    boost::property_tree::write_json(text, tree, false);
    return text.str();
  }

  Case read_case(ParameterHandler               &prm,
                 const std::string              &case_file,
                 const std::vector<std::string> &overrides)
  {
    {
      std::ifstream probe(case_file);
      require(static_cast<bool>(probe), "cannot open the case file '" + case_file + "'");
      std::error_code error;
      require(!std::filesystem::is_directory(case_file, error),
              "the case file '" + case_file + "' is a folder");
    }
    try
      {
        prm.parse_input(case_file, "", false, false);
      }
    catch (const dealii::ExceptionBase &e)
      {
        throw Error("case file '" + case_file + "': " + one_line(e.what()));
      }
    for (const auto &assignment : overrides)
      apply_override(prm, assignment);
    Case c;
    const std::string directory =
      std::filesystem::absolute(case_file).parent_path().string();
    try
      {
        c.parse_parameters(prm, directory);
      }
    catch (const dealii::ExceptionBase &e)
      {
        throw Error("case file '" + case_file + "': " + one_line(e.what()));
      }
    return c;
  }
} // namespace peridsif::parameters
