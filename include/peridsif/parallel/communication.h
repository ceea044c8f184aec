#pragma once
/**
 * @file communication.h
 * Distributed runs over MPI: the process's place in MPI_COMM_WORLD, the
 * partition of the particles into compact pieces (Zoltan's recursive
 * coordinate bisection), the ghost halo exchanged
 * with non-blocking messages, sums over the processes, and the gather of
 * selected particles' values to rank 0 in global-id order (for the outputs
 * rank 0 writes). Built on MPI itself; the program starts MPI (through
 * deal.II's MPI_InitFinalize) only when an MPI launcher started it, so a
 * plain run never touches MPI.
 */
#include <peridsif/base/distribution.h>
#include <peridsif/base/point.h>

#include <mpi.h>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace peridsif::geometry
{
  class Domain;
}
namespace peridsif::particles
{
  struct SeedOptions;
}

namespace peridsif::parallel
{
  /// Whether an MPI launcher (mpirun, mpiexec, srun) started this process.
  bool launched_by_mpi();
  /// Whether MPI is initialised (and not finalised).
  bool mpi_active();
  /// This process's rank in MPI_COMM_WORLD (0 without MPI).
  unsigned int rank();
  /// The number of processes in MPI_COMM_WORLD (1 without MPI).
  unsigned int n_ranks();
  /// Whether this is a distributed run: MPI active (with any number of ranks).
  inline bool distributed()
  {
    return mpi_active();
  }

  /// @p value summed over the processes (every process gets it).
  double sum(double value);
  /// The largest @p value over the processes.
  double max(double value);
  /// Element-wise sums, in place.
  void sum(std::vector<double> &values);
  /// Whether @p condition holds on every process (collective).
  bool all(bool condition);
  /// Whether every process passes the same @p value (collective).
  bool same_everywhere(std::uint64_t value);
  /**
   * Collective check: throws peridsif::Error with @p message on every
   * process unless @p condition holds on all of them (the message of the
   * lowest failing rank, sent to all, so that rank 0 prints it).
   */
  void require_everywhere(bool condition, const std::string &message);
  /// Wait for every process.
  void barrier();
  /// @p text from rank 0 on every process.
  std::string broadcast(const std::string &text);
  /// @p values from rank 0 on every process (in place; the sizes must agree).
  void broadcast(std::vector<double> &values);
  /**
   * Element-wise sums over the processes in a fixed order (collective; the
   * sizes must agree): rank 0 adds the processes' values in rank order,
   * 0, 1, ..., and every process gets the sums. The same values give the
   * same sums on every repetition, whatever MPI's reduction algorithms do.
   */
  void sum_in_rank_order(std::vector<double> &values);

  /**
   * The part (0 .. n_ranks() - 1, part r on rank r) of each point of this
   * process's @p band, whose global ids are @p first_id onwards (collective;
   * each process passes its own band): Zoltan's recursive coordinate
   * bisection, which cuts each box across its longer side where the counts
   * on either side match the parts there. Compact pieces of nearly equal
   * size; the same bands on the same number of processes give the same parts.
   */
  std::vector<unsigned int> partition(const std::vector<Point2> &band, std::uint64_t first_id);

  /**
   * The ghost halo of one process: which owned particles go to which
   * process, and which ghost range each process fills. Ghosts are stored by
   * owner, each owner's range by global id.
   */
  class Halo
  {
  public:
    struct Neighbour
    {
      unsigned int               rank = 0;
      std::vector<std::uint32_t> send; ///< local indices of owned particles it needs
      std::size_t                ghost_begin = 0, ghost_end = 0; ///< its range of our ghosts
    };
    std::vector<Neighbour> neighbours;

    /// Copy the owners' values into the ghost entries of @p arrays (one
    /// value per local particle), with one message per neighbour each way
    /// (non-blocking sends and receives, packed arrays).
    void exchange(const std::vector<std::vector<double> *> &arrays) const;
    /// exchange() in two halves: start() packs and sends the owned values
    /// and posts the receives; finish() waits and fills the ghosts. The
    /// arrays must stay in place in between; one exchange at a time.
    void start(const std::vector<std::vector<double> *> &arrays) const;
    void finish() const;
    /// Ghost values received / sent per exchange of one array (counts).
    std::size_t n_received() const;
    std::size_t n_sent() const;

    /// What the exchanges cost so far: calls, messages sent, bytes sent and
    /// wall time (packing, waiting and unpacking).
    struct Statistics
    {
      std::size_t exchanges = 0, messages = 0, bytes = 0;
      double      seconds = 0.;
    };
    const Statistics &statistics() const { return m_statistics; }

  private:
    mutable Statistics m_statistics;
    struct Pending
    {
      std::vector<std::vector<double> *> arrays;
      std::vector<MPI_Request>           requests;
      std::vector<std::vector<double>>   receive, send;
    };
    mutable Pending m_pending;
  };

  /// One process's particles: owned ones first (by global id), then the ghosts.
  struct LocalParticles
  {
    std::vector<double>        positions; ///< interleaved x y (m)
    std::vector<double>        volumes;   ///< Voronoi volumes (m^2)
    std::vector<std::uint64_t> global_id;
    std::size_t                n_owned  = 0;
    std::size_t                n_global = 0; ///< particles over all processes
    Halo                       halo;
    /// Every owned particle, to rank 0 in global-id order (and back).
    std::unique_ptr<class Gather> owned;
    /// The Distribution the particle modules use (hooks on this halo and
    /// MPI sums); valid while this object lives and is not moved.
    Distribution distribution;
  };

  /**
   * Seed the particles of a distributed run and distribute them
   * (collective): each process seeds one band of the lattice rows of
   * particles::seed_positions() (global ids in its order; the irregular
   * moves continue from band to band, so the set is bit for bit the
   * one-process set), partition() cuts the plate into n_ranks() pieces, each
   * piece goes to its process, and each process receives, as ghosts, every
   * other particle within @p reach of its piece. Voronoi volumes (clipped to
   * @p domain, as particles::voronoi_volumes(), so bit for bit the
   * one-process volumes) are computed here for the piece and its ghosts
   * from the particles within reach + 30 spacings, the ghosts' volumes then
   * taken from their owners. No process holds more than its band, its piece
   * and their neighbourhoods. Throws (on every process) the errors of
   * seed_positions(), and when there are fewer particles than processes.
   */
  std::unique_ptr<LocalParticles> seed_and_distribute(const geometry::Domain       &domain,
                                                      const particles::SeedOptions &options,
                                                      double                        reach);
  /**
   * As seed_and_distribute() from given positions @p all (every process
   * passes the same, in global-id order; each starts from its share of them)
   * and @p spacing.
   */
  std::unique_ptr<LocalParticles> distribute(const std::vector<Point2> &all,
                                             const geometry::Domain &domain, double reach,
                                             double spacing);

  /**
   * Gather of selected owned particles to rank 0, in global-id order: rank
   * 0 gets the values of the union of every process's selection, ordered
   * by global id, exactly as one process holding all of them would order
   * them (so what rank 0 computes from them does not depend on the number
   * of processes).
   */
  class Gather
  {
  public:
    /// @p selection: local indices of owned particles; @p global_id of every local particle.
    Gather(const std::vector<std::uint32_t> &selection,
           const std::vector<std::uint64_t> &global_id);
    /// The number of gathered particles (on rank 0; 0 elsewhere).
    std::size_t size() const { return m_order.size(); }
    /// Their global ids in order (rank 0).
    const std::vector<std::uint64_t> &global_ids() const { return m_ids; }
    /// @p values (components per local particle) of the selection, on
    /// rank 0 in global-id order (components per particle); empty elsewhere.
    std::vector<double> gather(const std::vector<double> &values, unsigned int components) const;
    /// gather(), then rank 0's result to every process.
    std::vector<double> gather_everywhere(const std::vector<double> &values,
                                          unsigned int               components) const;
    /// The inverse of gather(): rank 0's @p values (components per gathered
    /// particle, global-id order) to each process's selection, in an array
    /// of @p n_local particles (the others 0).
    std::vector<double> scatter(const std::vector<double> &values, unsigned int components,
                                std::size_t n_local) const;

  private:
    std::vector<std::uint32_t> m_selection;
    std::vector<int>           m_counts; ///< per rank (rank 0)
    std::vector<std::size_t>   m_order;  ///< received position of each sorted entry (rank 0)
    std::vector<std::uint64_t> m_ids;
  };
} // namespace peridsif::parallel

namespace peridsif::parallel
{
  /// Call once after MPI starts (collective): sets up the channel report_error() uses.
  void start();
  /**
   * The end of a run that failed with @p line (one line for the user) and
   * exit status @p code. On one process: print it, return @p code. In a
   * distributed run the processes wait for each other on a channel of their
   * own for up to @p wait_seconds (30 s: an error every process meets may reach
   * them at different times, e.g. while rank 0 draws plots): when every process failed (an input
   * error each sees, or a collective check), rank 0 alone prints the line
   * and each returns @p code; when some process is still busy (an error only
   * this one hit), this one prints the line with its rank and aborts the
   * run (MPI_Abort, status @p code on every process), so nothing hangs.
   */
  int report_error(const std::string &line, int code, double wait_seconds = 30.);
} // namespace peridsif::parallel
