#pragma once
/**
 * @file pd_solver.h
 * The peridynamic model of one case, end to end (step-8 shape): geometry
 * from gmsh through deal.II, particles, bonds, loads, the stable time step,
 * then either explicit dynamics or dynamic relaxation, with fields written
 * as it goes.
 */
#include <peridsif/base/parameters.h>
#include <peridsif/bonds/bond_list.h>
#include <peridsif/dynamics/boundary_conditions.h>
#include <peridsif/dynamics/integrator.h>
#include <peridsif/geometry/domain.h>
#include <peridsif/growth/bond_cutting.h>
#include <peridsif/growth/crack_growth.h>
#include <peridsif/ospd/kernels.h>

#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace peridsif::solver
{
  class PdSolver
  {
  public:
    PdSolver(const parameters::Case &parameters, const std::string &output_directory);
    ~PdSolver();

    /**
     * Let cracks grow as @p growth says (call before setup()): the bonds
     * the running tips pass are cut at the exact times the tips reach them
     * (growth::BondCutter). Mode = none leaves the cracks stationary.
     */
    void set_crack_growth(const growth::CrackGrowthParameters &growth);

    /// Geometry, particles, bonds, loads and time step.
    void setup();
    /// setup() if needed, then the analysis of Time/Analysis.
    void run();

    /// Called at time 0 and after every step of a dynamic run (once at the
    /// end of a quasi-static one), e.g. to extract stress intensity factors.
    std::function<void(const dynamics::State &)> on_step;

    const geometry::Domain             &domain() const { return m_domain; }
    const std::vector<double>          &positions() const { return m_positions; }
    const std::vector<double>          &volumes() const { return m_volumes; }
    const bonds::BondList              &bonds() const { return m_bonds; }
    const dynamics::State              &state() const { return m_state; }
    const dynamics::BoundaryConditions &boundary_conditions() const { return m_bc; }
    ospd::ForceEvaluator               &forces() { return *m_forces; }
    const ospd::Material               &material() const { return m_material; }
    /// The prescribed growth (null for stationary cracks).
    std::shared_ptr<const growth::PrescribedGrowth> growth() const { return m_growth; }
    /// The bond cutter of the prescribed growth (null for stationary cracks).
    const growth::BondCutter *bond_cutter() const { return m_cutter.get(); }
    /// Time/End time (s).
    double      end_time() const { return m_parameters.time.end_time; }
    double      time_step() const { return m_time_step; }
    double      critical_time_step() const { return m_critical_time_step; }
    std::size_t n_steps() const { return m_n_steps; }

  private:
    void setup_geometry();
    void setup_particles();
    void setup_bonds();
    void setup_loads();
    void choose_time_step();
    void run_dynamic();
    void run_quasi_static();
    void output_results();
    void log(const std::string &line) const;

    parameters::Case                      m_parameters;
    std::string                           m_output_directory;
    bool                                  m_set_up = false;
    geometry::Domain                      m_domain;
    std::vector<double>                   m_positions; // interleaved x y
    std::vector<double>                   m_volumes;
    bonds::BondList                       m_bonds;
    ospd::Material                        m_material;
    std::unique_ptr<ospd::ForceEvaluator> m_forces;
    growth::CrackGrowthParameters         m_growth_parameters;
    std::shared_ptr<const growth::PrescribedGrowth> m_growth;
    std::unique_ptr<growth::BondCutter>   m_cutter;
    double                                m_cut_seconds = 0.;
    dynamics::BoundaryConditions          m_bc;
    dynamics::State                       m_state;
    double                                m_max_eigenvalue     = 0.;
    double                                m_critical_time_step = 0.;
    double                                m_time_step          = 0.;
    std::size_t                           m_n_steps            = 0;
    double                                m_setup_seconds      = 0.;
    struct Output;
    std::unique_ptr<Output> m_output;
  };
} // namespace peridsif::solver
