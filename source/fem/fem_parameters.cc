/**
 * @file fem_parameters.cc
 * Subsection "FEM" of the case file.
 */
#include <peridsif/base/exceptions.h>
#include <peridsif/fem/fem_parameters.h>

#include <deal.II/base/parameter_handler.h>

#include <cmath>

namespace peridsif::fem
{
  void FemParameters::declare_parameters(dealii::ParameterHandler &prm)
  {
    using namespace dealii::Patterns;
    prm.enter_subsection("FEM");
    prm.declare_entry("Degree", "2", Integer(0), "Polynomial degree of the FE_Q elements: 1 or 2.");
    prm.declare_entry("Element size", "5e-4", Double(0.),
                      "Size of the quadrilaterals away from the crack tips (m).");
    prm.declare_entry("Tip element size", "1e-4", Double(0.),
                      "Size of the quadrilaterals near the crack tips (m).");
    prm.declare_entry("Refinement radius", "0", Double(0.),
                      "Radius about each tip meshed at the tip element size (m); 0 = 1.25 x "
                      "the largest support radius of the q-domains.");
    prm.declare_entry("Time step", "0", Double(0.),
                      "Newmark (average acceleration) time step (s); 0 = Courant number x "
                      "element size / (degree x c_d).");
    prm.declare_entry("Courant number", "0.5", Double(0.),
                      "Courant number of the default time-step rule (on the nodal spacing of "
                      "the elements away from the tips).");
    prm.declare_entry("Near-tip exclusion", "3", Double(0.),
                      "Radius about a RUNNING tip, in tip element sizes (>= 0), inside which "
                      "the inertia and transient (q dA) terms of the moving-crack interaction "
                      "integral are left out (they diverge like log r at the tip and cancel "
                      "only in their sum, which the elements at the tip cannot represent); "
                      "kept inside each q-domain's inner boundary; unused for stationary tips.");
    prm.declare_entry("Solver", "direct", Selection("direct|umfpack|cg-amg"),
                      "direct: sparse Cholesky (CHOLMOD), the effective matrix factorised once; "
                      "umfpack: deal.II's UMFPACK LU, likewise; cg-amg: conjugate gradients "
                      "preconditioned by Trilinos ML (under mpirun: by hypre's BoomerAMG).");
    prm.declare_entry("Solver tolerance", "1e-10", Double(0.),
                      "Relative residual of the cg-amg solver.");
    prm.leave_subsection();
  }

  void FemParameters::parse_parameters(dealii::ParameterHandler &prm)
  {
    prm.enter_subsection("FEM");
    degree            = static_cast<unsigned int>(prm.get_integer("Degree"));
    element_size      = prm.get_double("Element size");
    tip_element_size  = prm.get_double("Tip element size");
    refinement_radius = prm.get_double("Refinement radius");
    time_step         = prm.get_double("Time step");
    courant_number    = prm.get_double("Courant number");
    near_tip_exclusion = prm.get_double("Near-tip exclusion");
    solver            = prm.get("Solver");
    solver_tolerance  = prm.get_double("Solver tolerance");
    prm.leave_subsection();
    validate();
  }

  void FemParameters::validate() const
  {
    require(degree == 1 || degree == 2,
            "FEM/Degree must be 1 or 2, got " + std::to_string(degree));
    require(std::isfinite(4. * element_size) && element_size > 0.,
            "FEM/Element size must be > 0 and finite (m)");
    require(std::isfinite(tip_element_size) && tip_element_size > 0. &&
              tip_element_size <= element_size,
            "FEM/Tip element size must satisfy 0 < tip element size <= element size (m)");
    require(std::isfinite(refinement_radius) && refinement_radius >= 0.,
            "FEM/Refinement radius must be >= 0 (m)");
    require(std::isfinite(time_step) && time_step >= 0., "FEM/Time step must be >= 0 (s)");
    require(std::isfinite(courant_number) && courant_number > 0.,
            "FEM/Courant number must be > 0");
    require(std::isfinite(near_tip_exclusion) && near_tip_exclusion >= 0.,
            "FEM/Near-tip exclusion must be >= 0 (tip element sizes)");
    require(solver == "direct" || solver == "umfpack" || solver == "cg-amg",
            "FEM/Solver must be direct, umfpack or cg-amg, got '" + solver + "'");
    require(std::isfinite(solver_tolerance) && solver_tolerance > 0. && solver_tolerance < 1.,
            "FEM/Solver tolerance must lie in (0, 1)");
  }
} // namespace peridsif::fem
