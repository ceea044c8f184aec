#pragma once
/**
 * @file seeding.h
 * Particle seeding: a cell-centred square lattice, optionally perturbed into
 * an irregular arrangement (seed paper Eq. 31), with Voronoi volumes.
 */
#include <peridsif/particles/particle_set.h>

#include <cstdint>
#include <vector>

namespace peridsif::geometry
{
  class Domain;
}

namespace peridsif::particles
{
  /// How particles are placed.
  enum class Arrangement
  {
    regular,  ///< the square lattice itself
    irregular ///< the lattice, each particle moved at random (seed Eq. 31)
  };

  /// Options of seed_particles().
  struct SeedOptions
  {
    /// Lattice spacing d (m), > 0.
    double spacing = 0.;
    /// Regular lattice or perturbed lattice.
    Arrangement arrangement = Arrangement::regular;
    /// beta_irr of seed Eq. 31: the largest move per coordinate, as a
    /// fraction of d; 0 <= beta_irr < 0.5 (so particles never swap cells).
    double irregularity = 0.3;
    /// Seed of the std::mt19937_64 generator of the irregular arrangement.
    unsigned int seed = 1;
  };

  /**
   * Seed particles in a domain and give them Voronoi volumes.
   *
   * Regular: the lattice x = xmin + (i + 1/2) d, y = ymin + (j + 1/2) d over
   * the domain's bounding box, keeping the points inside the closed domain
   * (DomainLocator::contains), in row-major order: rows of constant y by
   * increasing y, each by increasing x. Global ids are 0, 1, ... in that order.
   *
   * Irregular (seed Eq. 31): each lattice point, in the same order, moves to
   * x + d beta_irr r_x, y + d beta_irr r_y, with r_x then r_y drawn uniform in
   * [-1, 1) from std::mt19937_64(seed). The draw is r = 2 k 2^-53 - 1 with k
   * the top 53 bits of one engine output (not std::uniform_real_distribution,
   * whose algorithm differs between standard libraries), so a seed gives
   * bit-identical sets everywhere. If the moved point falls outside the
   * domain, a new pair is drawn, up to 16 pairs; after that the particle keeps
   * its lattice position. So the irregular set has the same particles, in the
   * same order, as the regular one with the same spacing.
   *
   * Volumes: voronoi_volumes() clipped to the domain. All particles are
   * owned (n_owned = size()); spacing = d.
   *
   * Throws peridsif::Error if d is not finite and positive, if beta_irr is
   * outside [0, 0.5), if the lattice would exceed 2e8 points, if no lattice
   * point falls inside the domain, or if the domain is invalid (see
   * DomainLocator).
   * @param[in] domain the domain (only its rings are used)
   * @param[in] options spacing, arrangement, irregularity and seed
   */
  ParticleSet seed_particles(const geometry::Domain &domain, const SeedOptions &options);

  class DomainLocator;
  /**
   * The positions seed_particles() gives its particles, in the same order
   * (global id = index), without their volumes; the same checks and errors.
   * It is lattice_of(), lattice_points() over every row, then perturb()
   * from the first draw.
   */
  std::vector<Point2> seed_positions(const geometry::Domain &domain, const SeedOptions &options);
  /// As above with the domain's locator already built (tiles of 4 d).
  std::vector<Point2> seed_positions(const DomainLocator &locator, const SeedOptions &options);

  /// The square lattice seed_positions() starts from: cell centres
  /// lower + (i + 1/2, j + 1/2) d, 0 <= i < n_x, 0 <= j < n_y (rows j).
  struct Lattice
  {
    Point2 lower;
    double spacing = 0.;
    long   n_x = 0, n_y = 0;
  };
  /// The lattice over the locator's bounding box; the checks of seed_positions() on @p options.
  Lattice lattice_of(const DomainLocator &locator, const SeedOptions &options);
  /**
   * The lattice points inside the domain in rows [@p row_begin, @p row_end),
   * in seed_positions()' order: a process of a distributed run seeds its
   * band of rows; the bands in row order are seed_positions()' regular set.
   */
  std::vector<Point2> lattice_points(const DomainLocator &locator, const Lattice &lattice,
                                     long row_begin, long row_end);
  /**
   * The irregular move of seed_positions() applied to @p positions (no-op
   * for a regular arrangement), which come after @p draws_before engine
   * outputs of the whole set: the engine is advanced by that many outputs
   * first. Returns the number of outputs drawn up to the end of
   * @p positions, which the next band starts from. Bands moved one after
   * the other so are bit for bit seed_positions()' irregular set.
   */
  std::uint64_t perturb(std::vector<Point2> &positions, const DomainLocator &locator,
                        const SeedOptions &options, std::uint64_t draws_before);
} // namespace peridsif::particles
