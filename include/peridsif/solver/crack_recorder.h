#pragma once
/**
 * @file crack_recorder.h
 * The outputs of spontaneous fracture (Crack growth/Mode = spontaneous), at
 * every field output time of a PdSolver run (PdSolver::on_crack_output):
 * - `outline.csv` (`x0,y0,x1,y1,kind`): the plate's boundary segments
 *   (`boundary`) and the pre-cracks (`crack`), once;
 * - `damage_map.csv` (`time,x,y,damage`): the particles with new damage
 *   (the fraction of their bonds broken in the run) > 0;
 * - `crack_path.csv` (`time,tip,x,y,speed,K_I,K_II,G,branch`): one row per
 *   tracked tip (growth::TipTracker); the K and G columns are nan where no
 *   DSIF was extracted at that tip (see the README: the DSIF at tracked
 *   tips is not written yet; pd_dsif.csv holds the pre-cracks' K).
 * scripts/plot_crack.py draws them. Distributed: rank 0 gathers the new
 * damage and writes; every process calls record().
 */
#include <peridsif/dynamics/integrator.h>
#include <peridsif/growth/crack_growth.h>
#include <peridsif/growth/tip_tracking.h>

#include <fstream>
#include <memory>
#include <string>
#include <vector>

namespace peridsif::solver
{
  class PdSolver;

  class CrackRecorder
  {
  public:
    /**
     * @param[in] solver the solver (set up before the first record())
     * @param[in] growth the subsection (Mode = spontaneous)
     * @param[in] directory the output folder
     */
    CrackRecorder(const PdSolver &solver, const growth::CrackGrowthParameters &growth,
                  std::string directory);
    ~CrackRecorder();

    /// Write the rows of @p state's time (collective).
    void record(const dynamics::State &state);

    /// The tracked tips after the last record() (rank 0; empty elsewhere).
    std::vector<growth::TrackedTip> tips() const;
    /// The largest tip speed recorded so far (m/s, rank 0).
    double peak_speed() const { return m_peak_speed; }
    /// The first output time at which a tip had moved (s; -1 while none has).
    double initiation_time() const { return m_initiation_time; }

  private:
    void start();

    const PdSolver                       &m_solver;
    growth::CrackGrowthParameters         m_growth;
    std::string                           m_directory;
    bool                                  m_started = false;
    std::vector<double>                   m_positions; // the whole plate, rank 0
    std::unique_ptr<growth::TipTracker>   m_tracker;
    std::ofstream                         m_damage, m_path;
    double                                m_peak_speed      = 0.;
    double                                m_initiation_time = -1.;
  };
} // namespace peridsif::solver
