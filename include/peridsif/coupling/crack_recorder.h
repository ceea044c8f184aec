#pragma once
/**
 * @file crack_recorder.h
 * Spontaneous fracture (Crack growth/Mode = spontaneous): the tips tracked
 * from the damage field, K at each tracked tip, and the crack outputs.
 *
 * At every DSIF output time (DSIF/Output interval) of a PdSolver run:
 * - the tips are tracked (growth::TipTracker) from the particles' new
 *   damage (the fraction of their bonds broken in the run);
 * - K_I, K_II at every tracked tip and q-domain (one PdSifExtractor per tip,
 *   built about the tip's current position and direction for the plate
 *   with its pre-cracks and every tracked branch as cracks: the MLS
 *   visibility and diffraction of the cracks as they are; the moving-crack
 *   interaction integral at the tip's smoothed speed). A q-domain that
 *   would reach another crack (another branch, another pre-crack) is shrunk
 *   about the tip to clear it by a particle spacing, and skipped (K = nan)
 *   when its inner radius would then fall below delta (the skin rule); a
 *   q-domain that leaves the plate is skipped; each with a warning in the
 *   log, once per tip and reason;
 * - `pd_dsif.csv` (its usual header; the tip column is the tracked tip's
 *   id) and `crack_path.csv` (`time,tip,x,y,speed,K_I,K_II,G,branch`, the
 *   first q-domain's K and G = (A_I(v) K_I^2 + A_II(v) K_II^2)/E',
 *   RUNNING_CRACKS.md section 2);
 * - `fracture_energy.csv` (`time,crack_length,external_work,kinetic,strain,
 *   dissipated,balance_error`: the tracked crack's length as in
 *   FractureEnergy, m; the run's energies then, J/m (dynamics::Energy: the
 *   work of the loads, the kinetic energy at the whole step, the strain
 *   energy, what the broken bonds took); and the balance's drift,
 *   Energy::balance_error(), which the plain kinetic energy does not show:
 *   it differs from the scheme's invariant by (omega dt)^2/4 per mode). The
 *   energy released per unit crack advance over any stretch of the run is
 *   the rise of `dissipated` over the rise of `crack_length`.
 * At every field output time (Output/Field interval, PdSolver::on_crack_output)
 * `damage_map.csv` (`time,x,y,damage`: the particles with new damage > 0);
 * `outline.csv` (`x0,y0,x1,y1,kind`: the plate's boundary and the
 * pre-cracks) once. scripts/plot_crack.py draws them.
 *
 * Distributed: rank 0 gathers the whole plate's fields at the output times
 * and does the tracking and the extraction alone (every process calls the
 * hooks); its memory then holds the whole plate's fields.
 */
#include <peridsif/coupling/dsif_parameters.h>
#include <peridsif/coupling/pd_sif_extractor.h>
#include <peridsif/dynamics/integrator.h>
#include <peridsif/growth/crack_growth.h>
#include <peridsif/growth/tip_tracking.h>

#include <fstream>
#include <memory>
#include <set>
#include <string>
#include <vector>

namespace peridsif::solver
{
  class PdSolver;
}

namespace peridsif::coupling
{
  class CrackRecorder
  {
  public:
    /**
     * Attach to @p solver's hooks (on_step, on_crack_output; call before
     * run()).
     * @param[in] solver the solver
     * @param[in] growth the subsection (Mode = spontaneous)
     * @param[in] dsif the DSIF subsection (its Output interval must be > 0)
     * @param[in] directory the output folder
     */
    CrackRecorder(solver::PdSolver &solver, const growth::CrackGrowthParameters &growth,
                  const DsifParameters &dsif, std::string directory);
    ~CrackRecorder();

    /**
     * After the run (collective): the time of the first broken bond over
     * every process (s, -1 if none), and, on rank 0, `fracture_summary.csv`
     * in the output folder: `first_break,growth_seen,peak_speed,tracked_tips,
     * crack_length,dissipated,dissipated_over_Gc_length,running_G_over_Gc`
     * (see FractureEnergy).
     */
    double finish();

    /**
     * What the run's cracks took, for the energy checks of issue 10 (rank 0,
     * after finish()):
     * - crack_length: the tracked crack, the sum of the lengths of the
     *   active branches' paths (each from its root or fork to its tip or
     *   own fork; the pre-crack not included), m;
     * - dissipated: the energy the broken bonds took out of the strain
     *   energy (dynamics::Energy::dissipated), J/m;
     * - dissipated_over_Gc_length: dissipated / (G_c crack_length), 1 for a
     *   crack that costs exactly G_c per unit length (NaN without a tracked
     *   crack);
     * - running_G_over_Gc: the median over the rows of crack_path.csv whose
     *   tip runs at 0.1 c_R or faster and whose G is finite of G / G_c, G
     *   from K and the speed (NaN for no such row).
     */
    struct FractureEnergy
    {
      double crack_length              = 0.;
      double dissipated                = 0.;
      double dissipated_over_Gc_length = 0.;
      double running_G_over_Gc         = 0.;
      std::size_t n_running_rows       = 0; ///< the rows of that median
    };
    const FractureEnergy &fracture_energy() const { return m_energy; }
    /// The tracked tips after the last output (rank 0; empty elsewhere).
    std::vector<growth::TrackedTip> tips() const;
    /// The largest tip speed so far measured over a whole speed window
    /// (growth::TrackedTip::whole_window; m/s, rank 0).
    double peak_speed() const { return m_peak_speed; }
    /// How often a tip's advance outran the dilatational wave speed (damage
    /// joined its branch; growth::TrackingOptions::max_speed), rank 0.
    unsigned int n_joins() const { return m_tracker ? m_tracker->n_joins() : 0; }
    /// The first output time at which a tip had moved (s; -1 while none has).
    double initiation_time() const { return m_initiation_time; }
    /// Extractions done, q-domains skipped, and the wall time of both (s).
    std::size_t n_extractions() const { return m_n_extractions; }
    std::size_t n_skipped() const { return m_n_skipped; }
    double      seconds() const { return m_seconds; }

  private:
    void start();
    /// Track and extract at @p state's time (collective).
    void record(const dynamics::State &state);
    /// Write the damage map rows of @p state's time (collective).
    void record_damage(const dynamics::State &state);
    /// The K rows of tip @p k of the tracker's current tips.
    std::vector<SifRow> extract_at(std::size_t k, const dynamics::State &state);
    void warn_once(const std::string &key, const std::string &line);
    /// The tracked crack's length now: the sum of the active branches' paths (rank 0).
    double tracked_length() const;
    /// FractureEnergy at the end of the run (rank 0).
    FractureEnergy measure_fracture_energy();

    solver::PdSolver                   &m_solver;
    growth::CrackGrowthParameters       m_growth;
    DsifParameters                      m_dsif;
    std::string                         m_directory;
    bool                                m_started = false;
    double                              m_next_time = 0.;
    std::vector<double>                 m_positions, m_volumes; // the whole plate, rank 0
    std::unique_ptr<growth::TipTracker> m_tracker;
    // the whole plate's fields at the current output, rank 0
    std::vector<double>                 m_u, m_v, m_a, m_stress;
    std::ofstream                       m_damage, m_path, m_sif, m_energy_file;
    std::set<std::string>               m_warned;
    double                              m_peak_speed      = 0.;
    double                              m_initiation_time = -1.;
    std::size_t                         m_n_extractions   = 0;
    // a restart: the files' lengths and the tracker at the checkpoint
    bool                                m_resume = false;
    std::vector<double>                 m_resume_lengths, m_tracker_state;
    std::size_t                         m_n_skipped       = 0;
    double                              m_seconds         = 0.;
    FractureEnergy                      m_energy;
  };
} // namespace peridsif::coupling
