#pragma once
/**
 * @file domain.h
 * The plate as the particle code sees it: boundary rings, named boundary
 * edges and crack polylines with their tips. It is built from a deal.II
 * Triangulation read from a gmsh mesh (see geometry/mesh_reader.h), but this
 * header itself depends on nothing heavy.
 */
#include <peridsif/base/point.h>

#include <map>
#include <memory>
#include <string>
#include <vector>

namespace peridsif::geometry
{
  namespace internal
  {
    struct DomainIndex;

    /**
     * Holder of the acceleration structures of a Domain (a slab list of the
     * boundary segments for contains(), a grid of candidate segments for
     * distance_to_boundary()). It is built on the first query, thread-safely,
     * and rebuilt automatically when the number of rings, or a ring's size,
     * storage address, first vertex or middle vertex changes (a cheap check
     * made on every query). Other changes of vertices in place need
     * Domain::rebuild_index(). Copying a Domain does not copy the index (the
     * copy builds its own).
     */
    class DomainIndexCache
    {
    public:
      DomainIndexCache() = default;
      DomainIndexCache(const DomainIndexCache &) {}
      DomainIndexCache &operator=(const DomainIndexCache &) { index.reset(); return *this; }

      /// The index; use only through std::atomic_load / std::atomic_store.
      mutable std::shared_ptr<const DomainIndex> index;
    };
  } // namespace internal

  /// A crack: a polyline (usually one segment) and the tips among its ends.
  struct Crack
  {
    std::string         name;     ///< the gmsh physical group it came from
    std::vector<Point2> vertices; ///< polyline vertices, in order (m)
    /// Ends of the polyline that lie inside the domain (not on its
    /// boundary), in polyline order: first vertex first.
    std::vector<Point2> tips;
    /// For each tip, the unit direction of crack advance at that tip.
    std::vector<Point2> tip_directions;

    /// The polyline as segments.
    std::vector<Segment2> segments() const;
  };

  /// The 2D domain: an outer boundary ring and holes, named edges, cracks.
  class Domain
  {
  public:
    /// rings[0] is the outer boundary (counter-clockwise), the others holes
    /// (clockwise). Each ring is closed implicitly (last vertex != first).
    std::vector<std::vector<Point2>> rings;
    /// Boundary edges by gmsh physical group name (e.g. "top", "hole").
    std::map<std::string, std::vector<Segment2>> edges;
    /// Cracks, in the order of their physical groups' names.
    std::vector<Crack> cracks;

    /**
     * Whether @p p lies inside the domain (boundary points count as inside).
     * Exact: the crossing test and the on-boundary test use exact orientation
     * predicates on the stored coordinates. Cost: one slab lookup and a pass
     * over the few boundary segments whose y-range contains p.y.
     */
    bool contains(const Point2 &p) const;
    /**
     * Whether @p p lies inside the domain or within @p tolerance (m) of its
     * boundary.
     */
    bool contains(const Point2 &p, double tolerance) const;
    /// Area of the domain (m^2): outer ring minus holes.
    double area() const;
    /// Lower-left and upper-right corners of the bounding box.
    std::pair<Point2, Point2> bounding_box() const;
    /**
     * Distance from @p p to the nearest boundary segment (m), inside or
     * outside. Cost: one grid-cell lookup and a pass over that cell's
     * candidate segments (points outside the bounding box: all segments).
     * Throws peridsif::Error if the domain has no boundary.
     */
    double distance_to_boundary(const Point2 &p) const;
    /// The segments of a named edge; throws peridsif::Error if it is absent.
    const std::vector<Segment2> &edge(const std::string &name) const;
    /// The same, with the case-file entry that names the edge in front of the error.
    const std::vector<Segment2> &edge(const std::string &name, const std::string &entry) const;
    /// All crack tips, in the order of cracks and then of each crack's tips.
    std::vector<Point2> tips() const;
    /// All crack segments of all cracks.
    std::vector<Segment2> crack_segments() const;
    /**
     * The crack segments that cut bonds: crack_segments() with each crack
     * mouth (an end of a crack that is not a tip: it lies on the boundary)
     * carried on outward, along the crack's end segment, by @p reach (m) into
     * the void beyond the boundary. Without it a bond between the two faces
     * that passes through the void around the mouth (a chord of a hole, of a
     * re-entrant arc) would not meet the crack and would tie the faces
     * together at the mouth; and a bond through the mouth point itself would
     * be cut or not by round-off. The extension is kept only as far as it
     * stays outside the domain (checked at 64 points along it; halved up to
     * 4 times, else left out), so it never cuts material beyond the void.
     */
    std::vector<Segment2> bond_cutting_segments(double reach) const;
    /// Total length of the named edge (m); throws like edge().
    double edge_length(const std::string &name) const;
    /**
     * Rebuild the acceleration structures now. Needed only after changing ring
     * vertices in place other than the first and the middle one of a ring
     * (other changes are detected, see internal::DomainIndexCache).
     */
    void rebuild_index() const;

    /// Acceleration structures of contains() and distance_to_boundary().
    internal::DomainIndexCache index_cache;
  };

  /**
   * Whether the closed segments [p, q] and [a, b] intersect (exact
   * orientation test; touching counts as intersecting; collinear
   * overlapping counts as intersecting).
   *
   * A plain geometric test (used e.g. for q-domain edges); bonds and MLS
   * decide crack crossing with crack_separates(), which gives points on a
   * crack line a side. Decision for the degenerate cases: an endpoint of
   * one segment lying on the other (T or L contact), a shared endpoint, and
   * collinear segments sharing at least one point all count as
   * intersecting; collinear segments with a gap do not.
   * A zero-length segment is a point and intersects iff it lies on the other
   * segment. The test rejects on bounding boxes first, then uses CGAL's exact
   * (statically filtered) orientation predicate on the doubles as given.
   */
  bool segments_intersect(const Point2 &p, const Point2 &q, const Point2 &a, const Point2 &b);

  /// Distance from @p p to the closed segment @p s (m).
  double distance_to_segment(const Point2 &p, const Segment2 &s);

  /**
   * Whether @p p lies in the strip beside @p s: within @p thickness of it,
   * with its closest point of @p s not an end (the layer along the segment
   * without its round ends). A layer of an edge that ends at a crack mouth
   * (Kalthoff-Winkler's impact between two notches) then does not reach
   * across the crack. Driven edges and no-fail zones use it.
   */
  bool beside_segment(const Point2 &p, const Segment2 &s, double thickness);

  /**
   * Whether the crack segment [@p a, @p b] separates the points @p p and
   * @p q: the one crack-crossing rule of the library (bonds are cut by it,
   * MLS nodes are hidden or diffracted by it).
   *
   * Tie-break for points on the crack's line: a point exactly on the line
   * through a and b (orientation(a, b, .) == 0) is taken to lie on the
   * crack's left side, the side where orientation(a, b, .) > 0; symbolically,
   * the crack is moved an infinitesimal amount to its right. With that,
   * p and q are separated iff
   * - they lie on opposite sides of the line (a, b) after the tie-break, and
   * - the segment [p, q] meets the closed segment [a, b] (a crack tip lying
   *   exactly on [p, q] counts as meeting).
   *
   * Consequences: a particle on the crack keeps its bonds to the left side
   * and loses those to the right side that meet the crack; a segment [p, q]
   * along the crack (collinear with it) is never separated; a degenerate
   * crack (a == b) separates nothing; the result is symmetric in p and q.
   * A point exactly at a tip is separated from every point strictly right of
   * the line (the closed crack meets the segment at the tip itself), so a
   * particle sitting on a tip loses all its bonds to the right side, also
   * those ahead of the tip.
   * Reversing the crack's direction moves the points on its line to the
   * other side. Exact: CGAL's orientation predicate on the doubles as given
   * (no tolerance), after a bounding-box reject.
   *
   * @param[in] p first end of the segment tested (m)
   * @param[in] q second end of the segment tested (m)
   * @param[in] a first end of the crack segment (m)
   * @param[in] b second end of the crack segment (m)
   * @return true iff the crack separates p from q.
   */
  bool crack_separates(const Point2 &p, const Point2 &q, const Point2 &a, const Point2 &b);

  /**
   * Exact orientation of the triangle (@p a, @p b, @p c): +1 if c lies to the
   * left of the directed line a->b (counter-clockwise turn), -1 if to the
   * right, 0 if the three points are collinear.
   */
  int orientation(const Point2 &a, const Point2 &b, const Point2 &c);

  /// Signed area of a closed polygon (m^2): positive if counter-clockwise.
  double signed_area(const std::vector<Point2> &ring);
} // namespace peridsif::geometry
