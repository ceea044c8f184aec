#pragma once
/**
 * @file voronoi.h
 * Particle volumes as Voronoi cells clipped to the domain (seed paper
 * Sec. 2.3, Fig. 4). For a 2D plate a "volume" is an area per unit
 * thickness (m^2).
 *
 * Method:
 * 1. CGAL::Delaunay_triangulation_2 (Exact_predicates_inexact_constructions
 *    kernel) of the particles plus a ring of dummy points on a square at
 *    1.5 diagonals outside the bounding box of particles and domain. Every
 *    particle is then strictly inside the convex hull, so its Voronoi cell is
 *    bounded: the circumcentres of its incident triangles, counter-clockwise.
 *    The dummies change no cell inside the domain: any point of the box is
 *    nearer to every particle than to any dummy.
 * 2. Cocircular points (the regular lattice: four points on every square)
 *    make several triangles share one circumcentre. Neighbouring triangles
 *    whose fourth point is exactly on the circumcircle (CGAL's exact
 *    side_of_oriented_circle predicate) are merged and use one
 *    representative circumcentre, so cells have no zero-length edges and
 *    neighbouring cells share bit-identical vertices (the cells tile the
 *    plane exactly in floating point).
 * 3. Each cell is clipped to the domain by DomainLocator::clipped_area
 *    (Boost.Geometry); cells away from the boundary are not clipped.
 * The volumes then sum to the domain area up to round-off.
 *
 * The triangulation is built on one thread; the circumcentres, the
 * cocircularity tests and the cells run on TBB's threads, each result in
 * its own slot (the merging of cocircular triangles is one ordered pass),
 * so the volumes are the same, bit for bit, for any number of threads.
 */
#include <peridsif/base/point.h>

#include <vector>

namespace peridsif::geometry
{
  class Domain;
}

namespace peridsif::particles
{
  class DomainLocator;
  class ParticleSet;
  struct Lattice;

  /**
   * Voronoi volumes of points, clipped to a domain.
   * A point outside the domain gets the area of the part of its cell inside
   * the domain (often 0). Throws peridsif::Error if @p positions is empty,
   * holds a non-finite coordinate or two coincident points.
   * @param[in] positions the particle positions (m)
   * @param[in] domain the domain (only its rings are used)
   * @return the volume of each particle (m^2), in the order of @p positions
   */
  std::vector<double> voronoi_volumes(const std::vector<Point2> &positions,
                                      const geometry::Domain    &domain);

  /// As above, with a domain locator that is already built (saves building
  /// the tiles twice when seeding).
  std::vector<double> voronoi_volumes(const std::vector<Point2> &positions,
                                      const DomainLocator       &domain);
  /**
   * As above for @p positions that are part of a plate of @p n_plate
   * particles (a distributed run's piece and its neighbourhood): the
   * helper points that bound the cells at the plate's edges are placed as
   * for the whole plate, so a particle whose neighbours within 30 spacings
   * are all in @p positions gets its whole-plate volume, bit for bit.
   */
  std::vector<double> voronoi_volumes(const std::vector<Point2> &positions,
                                      const DomainLocator       &domain,
                                      std::size_t                n_plate);

  /**
   * voronoi_volumes(positions, domain, n_plate), bit for bit, for points of
   * a regular lattice (each exactly as lattice_points() places it), at a
   * fraction of the cost. A point whose eight lattice neighbours are all in
   * @p positions has the square between the four neighbouring lattice
   * squares' centres as its cell; the cell's corners are computed as
   * voronoi_volumes() computes them (the circumcentre of each square's three
   * lowest points) and clipped the same way. Only the other points (near the
   * edges and holes of the plate, or of a distributed run's piece) go through
   * the Delaunay triangulation, with every point within 30 spacings of them.
   * If a point is off the lattice, all of them take the general path.
   * @param[out] n_general if not null, the number of points triangulated
   */
  std::vector<double> lattice_voronoi_volumes(const std::vector<Point2> &positions,
                                              const DomainLocator       &domain,
                                              std::size_t                n_plate,
                                              const Lattice             &lattice,
                                              std::size_t               *n_general = nullptr);

  /// As above for every particle of @p particles (owned and ghosts).
  std::vector<double> voronoi_volumes(const ParticleSet &particles, const geometry::Domain &domain);
} // namespace peridsif::particles
