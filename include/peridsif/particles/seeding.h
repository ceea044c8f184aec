#pragma once
/**
 * @file seeding.h
 * Particle seeding: a cell-centred square lattice, optionally perturbed into
 * an irregular arrangement (seed paper Eq. 31), with Voronoi volumes.
 */
#include <peridsif/particles/particle_set.h>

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
   * A distributed run seeds them on every process and keeps its piece.
   */
  std::vector<Point2> seed_positions(const geometry::Domain &domain, const SeedOptions &options);
  /// As above with the domain's locator already built (tiles of 4 d).
  std::vector<Point2> seed_positions(const DomainLocator &locator, const SeedOptions &options);
} // namespace peridsif::particles
