#pragma once
/**
 * @file fem_parameters.h
 * The case-file subsection "FEM": discretisation and solver of the deal.II
 * elastodynamic model (step-44 style). The analysis type (dynamic or
 * quasi-static = one static solve under the load at the end time) is the
 * case's Time/Analysis; the end time is Time/End time.
 */
#include <string>

namespace dealii
{
  class ParameterHandler;
}

namespace peridsif::fem
{
  /// Parameters of subsection "FEM".
  struct FemParameters
  {
    /// Polynomial degree of the FE_Q elements: 1 or 2.
    unsigned int degree = 2;
    /// Size of the quadrilaterals away from the tips (m).
    double element_size = 5e-4;
    /// Size of the quadrilaterals near the tips (m).
    double tip_element_size = 1e-4;
    /**
     * Radius about each tip meshed at the tip element size (m); 0 = 1.25 times
     * the largest support radius of the q-domains (so every q-domain lies in
     * the fine mesh).
     */
    double refinement_radius = 0.;
    /**
     * Newmark time step (s); 0 = the default rule
     *   dt = Courant number x element size / (degree x c_d),
     * i.e. the Courant number on the nodal spacing of the elements away from the
     * tips (the ones the waves cross); the average-acceleration scheme is
     * unconditionally stable, so the rule is one of accuracy only.
     */
    double time_step = 0.;
    /// The Courant number of the default time-step rule (> 0).
    double courant_number = 0.5;
    /**
     * The near-tip exclusion of a running tip's q dA terms (inertia and
     * transient, see fracture::interaction_integral()), in tip element sizes
     * (>= 0), at most each q-domain's inner radius. Default 3: on case 5 (Q1,
     * 0.2 mm along the path) the RMS against Freund falls from 3.1 % (none)
     * to 2.0 %.
     */
    double near_tip_exclusion = 3.;
    /**
     * Linear solver: "direct" (sparse Cholesky by CHOLMOD, factorised once),
     * "umfpack" (deal.II's SparseDirectUMFPACK LU, factorised once; about 3 x
     * slower per solve: it refines each solution iteratively) or "cg-amg" (CG
     * with Trilinos ML AMG, rebuilt once per matrix).
     */
    std::string solver = "direct";
    /// Relative residual of the cg-amg solver.
    double solver_tolerance = 1e-10;

    /// Declare the entries of subsection "FEM" in @p prm.
    static void declare_parameters(dealii::ParameterHandler &prm);
    /**
     * Read subsection "FEM" of @p prm.
     * @throws peridsif::Error (one line) on a degree other than 1 or 2 or an
     *   invalid size
     */
    void parse_parameters(dealii::ParameterHandler &prm);
    /// Throw peridsif::Error unless the values are valid.
    void validate() const;
  };
} // namespace peridsif::fem
