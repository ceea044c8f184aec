#pragma once
/**
 * @file domain_locator.h
 * A tiled view of a geometry::Domain for the many point-in-domain tests and
 * polygon clippings that seeding and Voronoi volumes need.
 *
 * It uses only Domain::rings (not the geometry module's member functions),
 * through Boost.Geometry: the rings become one polygon with holes (orientation
 * and closure corrected with boost::geometry::correct, then checked with
 * boost::geometry::is_valid). The bounding box is covered by a grid of square
 * tiles of a given size; each tile is classified once as
 * - boundary: a boundary segment meets the closed tile; the tile keeps the
 *   part of the domain inside it, domain ∩ tile, computed by
 *   boost::geometry::intersection (by recursive bisection of the grid, each
 *   half cut from its parent's piece: O(n log n) for n boundary vertices);
 * - inside or outside: no segment meets it, so the whole tile is on one side
 *   (decided for each connected group of such tiles by one
 *   boost::geometry::covered_by test).
 * Queries then cost O(1) away from the boundary and involve only the local
 * part of the boundary near it, whatever the number of boundary vertices.
 *
 * Boost.Geometry stays out of this header (pimpl), so including it is cheap.
 * The implementation defines BOOST_GEOMETRY_NO_ROBUSTNESS: Boost 1.74's
 * default rescaling of overlay input to an integer grid rounds clipped cells
 * to about 1e-7 of their size (measured: volume sums off by 1e-7 relative).
 * Its Boost.Geometry objects use a point type with internal linkage, so
 * other files may use Boost.Geometry with the default settings.
 */
#include <peridsif/base/point.h>

#include <memory>
#include <utility>
#include <vector>

namespace peridsif::geometry
{
  class Domain;
}

namespace peridsif::particles
{
  /// Point location and polygon clipping against a domain's rings.
  class DomainLocator
  {
  public:
    /**
     * Build the tiles. Throws peridsif::Error if the domain has no outer ring,
     * a ring with fewer than 3 vertices, a non-finite coordinate, or rings that
     * do not form a valid polygon with holes (self-intersection, a hole outside
     * the outer ring, ...).
     * @param[in] domain the domain; only its rings are used
     * @param[in] tile_size edge length of a tile (m), > 0. A few particle
     *   spacings is a good choice; it is enlarged if the grid would exceed
     *   about four million tiles.
     */
    DomainLocator(const geometry::Domain &domain, double tile_size);
    ~DomainLocator();
    DomainLocator(DomainLocator &&) noexcept;
    DomainLocator &operator=(DomainLocator &&) noexcept;

    /**
     * Whether @p p lies in the closed domain: boundary points count as
     * inside. O(1) in inside and outside tiles; in a boundary tile,
     * boost::geometry::covered_by against domain ∩ tile, whose edges are the
     * rings' edges cut where they cross tile edges. So ring vertices and
     * points on axis-aligned edges are inside exactly; a point on a slanted
     * edge, or within round-off (about 1e-16 of its coordinates) of one, may
     * fall either way. A point on or within 1e-9 tile of a tile edge is
     * tested against the tiles on both sides of it (it is inside if one of
     * them holds it), so that the rounding of its tile index cannot drop it;
     * hence a point within 1e-9 tile of both a tile edge and the boundary
     * may count as inside.
     */
    bool contains(const Point2 &p) const;
    /// Area of the domain (m^2): outer ring minus holes.
    double area() const;
    /// Lower-left and upper-right corners of the domain's bounding box.
    std::pair<Point2, Point2> bounding_box() const;
    /// The tile size in use (m).
    double tile_size() const;
    /**
     * Area of the part of a simple polygon inside the domain (m^2).
     * A polygon whose bounding box touches only inside tiles is not clipped
     * (its shoelace area is returned); otherwise it is intersected, tile by
     * tile, with domain ∩ tile (or the tile, where it is inside) by CGAL's
     * exact Boolean operations, and the pieces' areas are summed exactly
     * (the tiles partition the plane) and rounded once. Each exact
     * domain ∩ tile is made, and its vertices evaluated exactly, the first
     * time a polygon needs it, so the areas do not depend on the order of
     * the calls.
     * Safe to call from several threads at once (voronoi_volumes() does):
     * it only reads the locator, and CGAL's exact numbers are thread-safe
     * with CGAL_HAS_THREADS.
     * @param[in] polygon vertices, counter-clockwise, not closed (the last
     *   vertex differs from the first), at least 3
     */
    double clipped_area(const std::vector<Point2> &polygon) const;

  private:
    struct Implementation;
    std::unique_ptr<Implementation> implementation;
  };
} // namespace peridsif::particles
