#pragma once
/**
 * @file pd_sif_extractor.h
 * Dynamic stress intensity factors from the particle model: the PD side of
 * the interaction integral (seed Sec. 3, THEORY.md sec. 2-3).
 *
 * For each crack tip and q-domain the extractor precomputes, once, in the
 * reference configuration, the sample points (the particles in the support
 * of q with their volumes, or Gauss points of fracture::integration_grid())
 * and the MLS shape functions (with diffraction) at them. Each output time
 * then costs one sparse product per field:
 *  - displacement gradient grad u = sum_I u_I (x) grad phi_I (MLS);
 *  - actual stress: C : sym(grad u) of that gradient (Stress = mls), or the
 *    PD collapsed stress, taken at the particle (particles) or
 *    MLS-interpolated, sigma = sum_I phi_I sigma_I (gauss);
 *  - acceleration: the integrator's, at the particle or MLS-interpolated;
 * followed by fracture::interaction_integral().
 *
 * Particles on or within round-off of a crack line keep their positions:
 * geometry::crack_separates, used by the bond cut and the MLS alike, puts a
 * point exactly on a crack's line on the crack's left side
 * (orientation(a, b, .) > 0). Integration-grid points exactly on a crack
 * segment are left out of the samples.
 */
#include <peridsif/coupling/dsif_parameters.h>
#include <peridsif/fracture/elastic_constants.h>
#include <peridsif/fracture/interaction_integral.h>
#include <peridsif/fracture/tip_frame.h>
#include <peridsif/geometry/domain.h>
#include <peridsif/growth/crack_growth.h>

#include <cstddef>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

namespace peridsif::solver
{
  class PdSolver;
}

namespace peridsif::coupling
{
  /// One line of pd_dsif.csv.
  struct SifRow
  {
    double       time = 0.;      ///< s
    unsigned int tip  = 0;       ///< index over the domain's cracks, then each crack's tips
    std::string  domain;         ///< q-domain name
    double       K_I       = 0.; ///< Pa m^0.5
    double       K_II      = 0.; ///< Pa m^0.5
    double       K_I_norm  = 0.; ///< K_I / (sigma_0 sqrt(pi a))
    double       K_II_norm = 0.; ///< K_II / (sigma_0 sqrt(pi a))
    double       tip_x     = 0.; ///< the tip's position (m)
    double       tip_y     = 0.;
    double       speed     = 0.; ///< the tip's speed (m/s); 0 for a stationary tip
  };

  /**
   * The skin-effect rule of seed Sec. 3.3 and the containment check, for
   * every tip and q-domain:
   *  - a warning when the ramp of q comes closer than @p horizon to the tip
   *    (circle: r1 < delta; rectangle: min(w1, h1)/2 < delta), where the PD
   *    fields suffer from the missing bonds across the crack (skin effect);
   *  - a warning when the ramp is less than two particle spacings wide
   *    (nodal integration then has too few particles across it);
   *  - peridsif::Error when the support of q leaves the plate (circle:
   *    tip outside or closer than r2 to the boundary; rectangle: a corner
   *    outside, or a boundary segment meeting the outer rectangle).
   * @param[in] domain the plate (its rings)
   * @param[in] frames the crack tips
   * @param[in] q_domains the q-functions
   * @param[in] horizon delta (m)
   * @param[in] spacing nominal particle spacing d (m); 0 skips the width check
   * @return the warnings, one line each
   */
  std::vector<std::string> check_q_domains(const geometry::Domain                &domain,
                                           const std::vector<fracture::TipFrame> &frames,
                                           const std::vector<fracture::QDomain>  &q_domains,
                                           double horizon, double spacing);

  /// The crack tips of @p domain as tip frames, in the order of Domain::tips().
  std::vector<fracture::TipFrame> tip_frames(const geometry::Domain &domain);

  /**
   * The part of the samples an extractor sums: of the m samples of each
   * q-domain (in their order), those from m part / n_parts up to
   * m (part + 1) / n_parts. K is linear in the samples (K = E* M / 2, M
   * their sum), so the K of the parts 0 .. n_parts - 1 added up are the K
   * of the whole, to round-off. A distributed run gives each process one
   * part; part 0 alone prints the warnings. The default is the whole.
   */
  struct SampleShare
  {
    unsigned int part = 0, n_parts = 1;
  };

  /// K of the particle model at every tip and q-domain; see the file comment.
  class PdSifExtractor
  {
  public:
    using Share = SampleShare;
    /**
     * Precompute the samples and MLS shape functions of every tip and domain.
     * Prints each warning of check_q_domains() on one line of stderr.
     * @param[in] positions reference positions, interleaved x0 y0 x1 y1 ... (m)
     * @param[in] volumes particle volumes (m^2 per unit thickness)
     * @param[in] domain the plate: rings (containment) and cracks (tips, MLS)
     * @param[in] material elastic constants (E*, Hooke, auxiliary fields)
     * @param[in] density rho (kg/m^3) of the inertia term, > 0
     * @param[in] horizon delta (m): MLS support = mls_support x delta
     * @param[in] parameters the DSIF subsection
     * @param[in] share which part of every q-domain's samples this extractor
     *   sums (see SampleShare)
     * @param[in] print_warnings whether part 0 prints the warnings (they are
     *   in warnings() either way)
     * @throws peridsif::Error if there is no tip or no domain, a domain leaves
     *   the plate, sizes disagree, or an MLS point has too few neighbours
     */
    PdSifExtractor(const std::vector<double> &positions, const std::vector<double> &volumes,
                   const geometry::Domain &domain, const fracture::ElasticConstants &material,
                   double density, double horizon, const DsifParameters &parameters,
                   Share share = {}, bool print_warnings = true);
    ~PdSifExtractor();
    PdSifExtractor(PdSifExtractor &&) noexcept;

    /**
     * Let the tips of @p growth run: from now on the samples and MLS shape
     * functions of a running tip are rebuilt at each extraction time at which
     * it has moved, about its current position and direction, with the MLS
     * visibility and diffraction of the crack grown so far
     * (PrescribedGrowth::domain_at), and K comes from the moving-crack
     * interaction integral at the tip's speed. The q-domains are checked
     * against the plate along the paths up to @p end_time now.
     * @throws peridsif::Error if a q-domain would leave the plate on the way
     */
    void set_growth(std::shared_ptr<const growth::PrescribedGrowth> growth, double end_time);
    /**
     * The tips' speeds (m/s, one per tip, >= 0 and below c_R) for tips that
     * move without a PrescribedGrowth (e.g. tracked tips of spontaneous
     * fracture, whose samples are built about their current position): K
     * then comes from the moving-crack interaction integral at that speed.
     * @throws peridsif::Error on a size mismatch or a speed out of range
     */
    void set_speeds(const std::vector<double> &speeds);
    /// Rebuild the samples of the tips that have moved by @p time (extract()
    /// does it too; call it first when stress_particles() must be current).
    void move_tips(double time);

    /**
     * K_I, K_II at every tip and domain (tips outer, domains inner).
     * @param[in] time the time of the fields (s), copied into the rows
     * @param[in] displacement interleaved per particle (m)
     * @param[in] velocity interleaved per particle (m/s); needed when a tip
     *   runs (its gradient enters the moving-crack integral), else may be empty
     * @param[in] acceleration interleaved per particle (m/s^2); empty = static
     * @param[in] collapsed_stress 4 per particle, row-major (Pa); needed only
     *   when needs_collapsed_stress(), else may be empty
     * @throws peridsif::Error if a field has the wrong size
     */
    std::vector<SifRow> extract(double time, const std::vector<double> &displacement,
                                const std::vector<double> &velocity,
                                const std::vector<double> &acceleration,
                                const std::vector<double> &collapsed_stress);
    /// extract() of fields without velocities (stationary tips only).
    std::vector<SifRow> extract(double time, const std::vector<double> &displacement,
                                const std::vector<double> &acceleration,
                                const std::vector<double> &collapsed_stress)
    {
      return extract(time, displacement, {}, acceleration, collapsed_stress);
    }

    /// Whether extract() needs the PD collapsed stress (Stress = collapsed).
    bool needs_collapsed_stress() const;
    /**
     * The particles whose collapsed stress extract() reads (sorted, unique):
     * those of the MLS clouds (Gauss) or the samples (particles). A few
     * thousand at most, so a kernel restricted to them would make the stress
     * pass far cheaper than ForceEvaluator::collapsed_stress() over all.
     */
    const std::vector<unsigned int> &stress_particles() const { return m_stress_particles; }
    /// The tips, in output order (at their current positions).
    const std::vector<fracture::TipFrame> &frames() const { return m_frames; }
    /// Number of times a running tip's samples were rebuilt.
    std::size_t n_rebuilds() const { return m_n_rebuilds; }
    /// The skin-effect warnings found at construction.
    const std::vector<std::string> &warnings() const { return m_warnings; }
    /// Number of samples of tip @p tip and domain @p domain.
    std::size_t n_samples(std::size_t tip, std::size_t domain) const;
    /// Wall time spent in the constructor's MLS set-up (s).
    double setup_seconds() const { return m_setup_seconds; }
    /// The particles it was built from (the whole set, or a distributed run's near-tip set).
    std::size_t n_particles() const { return m_n_particles; }
    /// Total wall time spent in extract() so far (s), and the number of calls.
    double      extraction_seconds() const { return m_extraction_seconds; }
    std::size_t n_extractions() const { return m_n_extractions; }

  private:
    struct Block;
    /// (Re)build the blocks of tip @p tip about m_frames[tip] with the cracks of @p domain.
    void build_tip(std::size_t tip, const geometry::Domain &domain);
    void collect_stress_particles();

    std::size_t                                     m_n_particles = 0;
    Share                                           m_share;
    std::vector<double>                             m_positions, m_volumes;
    double                                          m_horizon = 0.;
    double                                          m_spacing = 0.;
    std::shared_ptr<const growth::PrescribedGrowth> m_growth;
    std::vector<double>                             m_speeds; // per tip, at the last move_tips()
    double                                          m_moved_to   = -1.;
    std::size_t                                     m_n_rebuilds = 0;
    fracture::ElasticConstants                      m_material;
    double                                          m_density = 0.;
    DsifParameters                                  m_parameters;
    std::vector<fracture::TipFrame>                 m_frames;
    std::vector<std::string>                        m_warnings;
    std::vector<Block>                              m_blocks; // tip-major
    std::vector<unsigned int>                       m_stress_particles;
    double                                          m_setup_seconds      = 0.;
    double                                          m_extraction_seconds = 0.;
    std::size_t                                     m_n_extractions      = 0;
  };

  /// Writer of pd_dsif.csv: header
  /// `time,tip,domain,K_I,K_II,K_I_norm,K_II_norm,tip_x,tip_y,speed`.
  class SifCsvWriter
  {
  public:
    /// Create (truncate) @p file_name and write the header; with @p resume,
    /// open the existing file of a run that restarts from a checkpoint
    /// instead (cut back to its checkpoint's length by truncate()).
    /// @throws peridsif::Error if the file cannot be opened
    explicit SifCsvWriter(const std::string &file_name, bool resume = false);
    /// Append @p rows and flush.
    void write(const std::vector<SifRow> &rows);
    /// The file's length (bytes): every row written so far, flushed.
    std::uint64_t size() const;
    /// Cut the file back to its first @p bytes (the rows a checkpoint
    /// recorded), so that a restarted run appends without duplicates.
    void truncate(std::uint64_t bytes);
    /// The header line (without newline).
    static const char *header();

  private:
    std::string   m_file_name;
    std::ofstream m_stream;
  };

  /**
   * Wire DSIF extraction into a PD run: calls solver.setup(), builds a
   * PdSifExtractor from the solver's particles, domain and material, opens
   * @p output_directory/pd_dsif.csv, and sets solver.on_step so that K is
   * extracted at t = 0 and then whenever a multiple of the output interval
   * is reached (every step for 0). The collapsed stress is computed (from
   * the solver's ForceEvaluator, whose last evaluation is the state's) only
   * when Stress = collapsed. A callback already in solver.on_step is kept
   * and called first. (A surface correction, Peridynamics/Surface
   * correction, acts on the bonds and is applied by the solver itself.)
   * When the solver restarts from a checkpoint (PdSolver::set_checkpointing),
   * pd_dsif.csv is continued: the callback's next output time and the
   * file's length go into every checkpoint and come back from it.
   * @param[in,out] solver the PD solver (kept by reference in on_step)
   * @param[in] parameters the DSIF subsection
   * @param[in] horizon delta (m)
   * @param[in] output_directory folder of pd_dsif.csv (created if missing)
   * Distributed (solver.local_particles()): the owned particles near the
   * tips (along their paths) are gathered to rank 0 in global-id order at
   * each output time; rank 0 alone holds the extractor, built from those
   * particles, and writes pd_dsif.csv (the same rows on any number of
   * processes, to the round-off of the fields). Every process calls this
   * and every process's on_step takes part.
   * @return the extractor (shared with the callback) for logs and timings;
   *   null on the ranks other than 0 of a distributed run
   */
  std::shared_ptr<PdSifExtractor> attach_to_solver(solver::PdSolver     &solver,
                                                   const DsifParameters &parameters, double horizon,
                                                   const std::string &output_directory);
} // namespace peridsif::coupling
