#include <peridsif/base/exceptions.h>
#include <peridsif/geometry/domain.h>
#include <peridsif/particles/domain_locator.h>

// Boost.Geometry 1.74 by default rescales overlay input to an integer grid
// spanning the inputs' bounding box ("robustness" rescaling), which rounds
// clipped cells far from the origin to about 1e-7 of their size. Without it
// the overlay works in plain double precision (the default of later Boost
// releases). Must be defined before any Boost.Geometry header.
#define BOOST_GEOMETRY_NO_ROBUSTNESS
// GCC 12 warns (-Wmaybe-uninitialized) inside Boost's envelope code used by
// the overlay; a false positive in a header we do not own.
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <boost/geometry.hpp>
#include <boost/geometry/geometries/box.hpp>
#include <boost/geometry/geometries/multi_polygon.hpp>
#include <boost/geometry/geometries/point_xy.hpp>
#include <boost/geometry/geometries/polygon.hpp>
#include <boost/geometry/geometries/register/point.hpp>
#include <boost/geometry/geometries/segment.hpp>

#include <CGAL/Boolean_set_operations_2.h>
#include <CGAL/Exact_predicates_exact_constructions_kernel.h>
#include <CGAL/Polygon_2.h>
#include <CGAL/Polygon_with_holes_2.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>

namespace peridsif::particles
{
  namespace
  {
    /// The point type of every Boost.Geometry object here. It has internal
    /// linkage, so this file's instantiations (made with
    /// BOOST_GEOMETRY_NO_ROBUSTNESS) cannot clash with another file's
    /// instantiations of the same Boost templates made without it.
    struct LocatorPoint
    {
      LocatorPoint() = default;
      LocatorPoint(const double x, const double y)
          : x_(x)
          , y_(y)
      {
      }
      double x() const { return x_; }
      double y() const { return y_; }
      double x_ = 0.;
      double y_ = 0.;
    };
  } // namespace
} // namespace peridsif::particles

BOOST_GEOMETRY_REGISTER_POINT_2D(peridsif::particles::LocatorPoint, double,
                                 boost::geometry::cs::cartesian, x_, y_)

namespace peridsif::particles
{
  namespace
  {
    namespace bg            = boost::geometry;
    using BoostPoint        = LocatorPoint;
    using BoostPolygon      = bg::model::polygon<BoostPoint, /*clockwise*/ false, /*closed*/ true>;
    using BoostMultiPolygon = bg::model::multi_polygon<BoostPolygon>;
    using BoostBox          = bg::model::box<BoostPoint>;
    using BoostSegment      = bg::model::segment<BoostPoint>;

    enum TileState : unsigned char
    {
      outside  = 0,
      inside   = 1,
      boundary = 2,
      unknown  = 3
    };

    /// Shoelace area of a ring given by its vertices (closed or not), taken
    /// relative to the first vertex: coordinates of a small cell far from the
    /// origin would otherwise lose digits to cancellation.
    template <typename Ring, typename GetX, typename GetY>
    double shifted_shoelace_area(const Ring &ring, const GetX &get_x, const GetY &get_y)
    {
      const std::size_t n = ring.size();
      if (n < 3)
        return 0.;
      const double x0  = get_x(ring[0]);
      const double y0  = get_y(ring[0]);
      double       sum = 0.;
      for (std::size_t k = 1; k + 1 < n; ++k)
        sum += (get_x(ring[k]) - x0) * (get_y(ring[k + 1]) - y0) -
               (get_x(ring[k + 1]) - x0) * (get_y(ring[k]) - y0);
      return 0.5 * sum;
    }


    BoostPolygon box_polygon(const double x0, const double y0, const double x1, const double y1)
    {
      BoostPolygon polygon;
      polygon.outer() = {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}, {x0, y0}};
      return polygon;
    }
  } // namespace

  namespace
  {
    using ExactKernel      = CGAL::Exact_predicates_exact_constructions_kernel;
    using ExactPolygon     = CGAL::Polygon_2<ExactKernel>;
    using ExactPolygonWithHoles = CGAL::Polygon_with_holes_2<ExactKernel>;
  } // namespace

  struct DomainLocator::Implementation
  {
    BoostPolygon polygon;
    /// The same polygon for CGAL's exact Boolean operations.
    ExactPolygonWithHoles exact_polygon;
    double       area = 0.;
    Point2       lower;
    Point2       upper;
    double       tile = 0.;
    Point2       origin;
    long         n_x = 0;
    long         n_y = 0;
    /// TileState of each tile, index i + n_x j.
    std::vector<unsigned char> state;
    /// For a boundary tile, its index into pieces; -1 otherwise.
    std::vector<std::int32_t> piece_index;
    /// domain ∩ tile for each boundary tile.
    std::vector<BoostMultiPolygon> pieces;
    /// The same pieces in CGAL's exact arithmetic, each made the first time
    /// clipped_area() needs it (by whichever thread gets there first).
    mutable std::unique_ptr<std::once_flag[]>               exact_made;
    mutable std::vector<std::vector<ExactPolygonWithHoles>> exact_pieces;

    /// The tile (i, j) as an exact polygon, counter-clockwise.
    ExactPolygon exact_tile(const long i, const long j) const
    {
      ExactPolygon rectangle;
      const double x0 = origin.x + i * tile, x1 = origin.x + (i + 1) * tile;
      const double y0 = origin.y + j * tile, y1 = origin.y + (j + 1) * tile;
      rectangle.push_back(ExactKernel::Point_2(x0, y0));
      rectangle.push_back(ExactKernel::Point_2(x1, y0));
      rectangle.push_back(ExactKernel::Point_2(x1, y1));
      rectangle.push_back(ExactKernel::Point_2(x0, y1));
      return rectangle;
    }
    /// domain ∩ tile (i, j), exactly, for a boundary tile.
    const std::vector<ExactPolygonWithHoles> &exact_piece(const long i, const long j) const
    {
      const std::size_t k = static_cast<std::size_t>(piece_index[index(i, j)]);
      std::call_once(exact_made[k], [&] {
        CGAL::intersection(exact_tile(i, j), exact_polygon, std::back_inserter(exact_pieces[k]));
        // Evaluate the vertices exactly now. A lazy number's interval
        // shrinks once some computation has needed its exact value, and
        // to_double() of a later area follows the intervals: left lazy, a
        // piece shared by many cells would make their areas depend on the
        // order the threads clip them in.
        for (const auto &part : exact_pieces[k])
          {
            for (const auto &v : part.outer_boundary().vertices())
              CGAL::exact(v);
            for (auto hole = part.holes_begin(); hole != part.holes_end(); ++hole)
              for (const auto &v : hole->vertices())
                CGAL::exact(v);
          }
      });
      return exact_pieces[k];
    }

    long tile_x(const double x) const
    {
      return static_cast<long>(std::floor((x - origin.x) / tile));
    }
    long tile_y(const double y) const
    {
      return static_cast<long>(std::floor((y - origin.y) / tile));
    }
    std::size_t index(const long i, const long j) const
    {
      return static_cast<std::size_t>(i) +
             static_cast<std::size_t>(n_x) * static_cast<std::size_t>(j);
    }
    BoostBox tile_box(const long i, const long j) const
    {
      return {{origin.x + i * tile, origin.y + j * tile},
              {origin.x + (i + 1) * tile, origin.y + (j + 1) * tile}};
    }
    BoostPolygon tile_polygon(const long i, const long j) const
    {
      return box_polygon(origin.x + i * tile, origin.y + j * tile, origin.x + (i + 1) * tile,
                         origin.y + (j + 1) * tile);
    }

    /// Whether @p p lies in the closed part of the domain in tile (i, j)
    /// (false for a tile outside the grid).
    bool tile_contains(long i, long j, const Point2 &p) const;

    void build_polygon(const geometry::Domain &domain);
    void build_tiles(double tile_size);
    void cut_pieces(long i0, long i1, long j0, long j1, const BoostMultiPolygon &part);
  };

  /// Store domain ∩ tile for every boundary tile of [i0, i1) x [j0, j1),
  /// given @p part = domain ∩ that block of tiles.
  void DomainLocator::Implementation::cut_pieces(const long i0, const long i1, const long j0,
                                                 const long j1, const BoostMultiPolygon &part)
  {
    bool any = false;
    for (long j = j0; j < j1 && !any; ++j)
      for (long i = i0; i < i1 && !any; ++i)
        any = (state[index(i, j)] == boundary);
    if (!any)
      return;
    if (i1 - i0 == 1 && j1 - j0 == 1)
      {
        piece_index[index(i0, j0)] = static_cast<std::int32_t>(pieces.size());
        pieces.push_back(part);
        return;
      }
    const auto cut = [&](const long a0, const long a1, const long b0, const long b1) {
      BoostMultiPolygon sub;
      bg::intersection(box_polygon(origin.x + a0 * tile, origin.y + b0 * tile, origin.x + a1 * tile,
                                   origin.y + b1 * tile),
                       part, sub);
      cut_pieces(a0, a1, b0, b1, sub);
    };
    if (i1 - i0 >= j1 - j0)
      {
        const long middle = (i0 + i1) / 2;
        cut(i0, middle, j0, j1);
        cut(middle, i1, j0, j1);
      }
    else
      {
        const long middle = (j0 + j1) / 2;
        cut(i0, i1, j0, middle);
        cut(i0, i1, middle, j1);
      }
  }

  void DomainLocator::Implementation::build_polygon(const geometry::Domain &domain)
  {
    require(!domain.rings.empty(),
            "Domain has no boundary ring: rings[0] must be the outer boundary");
    for (std::size_t r = 0; r < domain.rings.size(); ++r)
      {
        const auto &ring = domain.rings[r];
        require(ring.size() >= 3, "Domain ring " + std::to_string(r) + " has " +
                                      std::to_string(ring.size()) +
                                      " vertices; a ring needs at least 3");
        BoostPolygon::ring_type boost_ring;
        boost_ring.reserve(ring.size() + 1);
        for (const Point2 &p : ring)
          {
            require(std::isfinite(p.x) && std::isfinite(p.y),
                    "Domain ring " + std::to_string(r) + " has a non-finite vertex");
            boost_ring.emplace_back(p.x, p.y);
          }
        if (r == 0)
          polygon.outer() = std::move(boost_ring);
        else
          polygon.inners().push_back(std::move(boost_ring));
      }
    // Close the rings and orient them (outer counter-clockwise, holes clockwise).
    bg::correct(polygon);
    std::string reason;
    require(bg::is_valid(polygon, reason),
            "Domain rings do not form a valid polygon with holes: " + reason);
    area = bg::area(polygon);
    require(area > 0., "Domain has zero area");
    auto exact_ring = [](const BoostPolygon::ring_type &ring) {
      ExactPolygon p;
      for (std::size_t k = 0; k + 1 < ring.size(); ++k) // closed ring: skip the repeat
        p.push_back(ExactKernel::Point_2(ring[k].x(), ring[k].y()));
      return p;
    };
    exact_polygon = ExactPolygonWithHoles(exact_ring(polygon.outer()));
    for (const auto &inner : polygon.inners())
      exact_polygon.add_hole(exact_ring(inner));
    // The outer ring bounds the domain.
    lower = upper = {polygon.outer()[0].x(), polygon.outer()[0].y()};
    for (const BoostPoint &p : polygon.outer())
      {
        lower = {std::min(lower.x, p.x()), std::min(lower.y, p.y())};
        upper = {std::max(upper.x, p.x()), std::max(upper.y, p.y())};
      }
  }

  void DomainLocator::Implementation::build_tiles(const double tile_size)
  {
    require(std::isfinite(tile_size) && tile_size > 0.,
            "DomainLocator: the tile size must be positive and finite");
    tile                   = tile_size;
    const double width     = upper.x - lower.x;
    const double height    = upper.y - lower.y;
    const double max_tiles = 4.e6;
    while ((width / tile + 2.) * (height / tile + 2.) > max_tiles)
      tile *= 2.;
    // Shift the grid by a tenth of a tile so that tile edges do not fall on
    // the sides of an axis-aligned domain, nor on the lattice points or cell
    // edges of seed_particles() (at (k + 1/2) d and k d from the bounding
    // box) for the tile sizes it uses, 4 d times a power of two: the edges
    // are then at (4 m 2^p - 0.4 2^p) d, at least 0.1 d from every half
    // integer multiple of d. (An eighth, 0.5 d for 4 d tiles, put the tile
    // edges on lattice points.) contains() does not rely on this: it is
    // consistent for points on tile edges too.
    origin = {lower.x - 0.1 * tile, lower.y - 0.1 * tile};
    n_x    = tile_x(upper.x) + 1;
    n_y    = tile_y(upper.y) + 1;
    state.assign(static_cast<std::size_t>(n_x * n_y), unknown);
    piece_index.assign(state.size(), -1);

    // 1. Boundary tiles: those a boundary segment meets (closed tiles).
    const auto mark_ring = [&](const BoostPolygon::ring_type &ring) {
      for (std::size_t k = 0; k + 1 < ring.size(); ++k)
        {
          const BoostSegment segment(ring[k], ring[k + 1]);
          const double       x0 = std::min(ring[k].x(), ring[k + 1].x());
          const double       x1 = std::max(ring[k].x(), ring[k + 1].x());
          const double       y0 = std::min(ring[k].y(), ring[k + 1].y());
          const double       y1 = std::max(ring[k].y(), ring[k + 1].y());
          // One tile of margin on each side: floor() near a tile edge must not
          // miss a tile that the exact test would accept.
          const long i0 = std::max(0L, tile_x(x0) - 1), i1 = std::min(n_x - 1, tile_x(x1) + 1);
          const long j0 = std::max(0L, tile_y(y0) - 1), j1 = std::min(n_y - 1, tile_y(y1) + 1);
          for (long j = j0; j <= j1; ++j)
            for (long i = i0; i <= i1; ++i)
              if (state[index(i, j)] != boundary && bg::intersects(segment, tile_box(i, j)))
                state[index(i, j)] = boundary;
        }
    };
    mark_ring(polygon.outer());
    for (const auto &inner : polygon.inners())
      mark_ring(inner);

    // 2. domain ∩ tile for each boundary tile, by recursive bisection of the
    // grid: each half is cut from its parent's piece, so the work per level
    // is about the number of boundary vertices and the total O(n log n),
    // instead of cutting every tile from the whole domain.
    cut_pieces(0, n_x, 0, n_y, BoostMultiPolygon{polygon});
    exact_made = std::make_unique<std::once_flag[]>(pieces.size());
    exact_pieces.assign(pieces.size(), {});

    // 3. The other tiles: each 4-connected group of them lies on one side of
    // the boundary (neighbours share an edge that no segment meets); one
    // covered_by test per group decides which.
    std::vector<std::size_t> stack;
    for (long j = 0; j < n_y; ++j)
      for (long i = 0; i < n_x; ++i)
        if (state[index(i, j)] == unknown)
          {
            const BoostPoint    centre(origin.x + (i + 0.5) * tile, origin.y + (j + 0.5) * tile);
            const unsigned char side = bg::covered_by(centre, polygon) ? inside : outside;
            state[index(i, j)]       = side;
            stack.assign(1, index(i, j));
            while (!stack.empty())
              {
                const std::size_t t = stack.back();
                stack.pop_back();
                const long ti               = static_cast<long>(t % static_cast<std::size_t>(n_x));
                const long tj               = static_cast<long>(t / static_cast<std::size_t>(n_x));
                const long neighbours[4][2] = {
                    {ti - 1, tj}, {ti + 1, tj}, {ti, tj - 1}, {ti, tj + 1}};
                for (const auto &nb : neighbours)
                  if (nb[0] >= 0 && nb[0] < n_x && nb[1] >= 0 && nb[1] < n_y &&
                      state[index(nb[0], nb[1])] == unknown)
                    {
                      state[index(nb[0], nb[1])] = side;
                      stack.push_back(index(nb[0], nb[1]));
                    }
              }
          }
  }

  DomainLocator::DomainLocator(const geometry::Domain &domain, const double tile_size)
      : implementation(std::make_unique<Implementation>())
  {
    implementation->build_polygon(domain);
    implementation->build_tiles(tile_size);
  }

  DomainLocator::~DomainLocator()                                    = default;
  DomainLocator::DomainLocator(DomainLocator &&) noexcept            = default;
  DomainLocator &DomainLocator::operator=(DomainLocator &&) noexcept = default;

  bool DomainLocator::Implementation::tile_contains(const long i, const long j,
                                                    const Point2 &p) const
  {
    if (i < 0 || i >= n_x || j < 0 || j >= n_y)
      return false;
    switch (state[index(i, j)])
      {
      case inside:
        return true;
      case outside:
        return false;
      default:
        // Near the boundary: the test against domain ∩ tile. Its vertices
        // are those of the rings plus the points where the tile edges cut
        // them, so a point within round-off (~1e-16 of the coordinates) of
        // a boundary edge may fall either way; ring vertices and points on
        // axis-aligned edges are inside.
        return bg::covered_by(BoostPoint(p.x, p.y), pieces[piece_index[index(i, j)]]);
      }
  }

  bool DomainLocator::contains(const Point2 &p) const
  {
    const Implementation &m = *implementation;
    if (!(p.x >= m.lower.x && p.x <= m.upper.x && p.y >= m.lower.y && p.y <= m.upper.y))
      return false;
    // The tile of p by floor(), and, for a point on or near a tile edge, the
    // tiles across it: floor((x - origin) / tile) and the pieces' cut edges
    // (at origin + k tile) round differently, so a point on a tile edge can
    // be given a tile whose closed piece misses it by round-off (in a
    // boundary tile, the point then fell outside the domain). The tiles
    // partition the plane, so p is in the closed domain iff it is in one of
    // the closed pieces (or inside tiles) around it. The slack, 1e-9 tile,
    // is far above the round-off and far below any particle spacing.
    const double slack = 1e-9 * m.tile;
    const long   i0 = m.tile_x(p.x - slack), i1 = m.tile_x(p.x + slack);
    const long   j0 = m.tile_y(p.y - slack), j1 = m.tile_y(p.y + slack);
    for (long j = j0; j <= j1; ++j)
      for (long i = i0; i <= i1; ++i)
        if (m.tile_contains(i, j, p))
          return true;
    return false;
  }

  double DomainLocator::area() const
  {
    return implementation->area;
  }

  std::pair<Point2, Point2> DomainLocator::bounding_box() const
  {
    return {implementation->lower, implementation->upper};
  }

  double DomainLocator::tile_size() const
  {
    return implementation->tile;
  }

  double DomainLocator::clipped_area(const std::vector<Point2> &polygon) const
  {
    const Implementation &m = *implementation;
    require(polygon.size() >= 3,
            "DomainLocator::clipped_area: a polygon needs at least 3 vertices");
    double x0 = polygon[0].x, x1 = x0, y0 = polygon[0].y, y1 = y0;
    for (const Point2 &p : polygon)
      {
        x0 = std::min(x0, p.x);
        x1 = std::max(x1, p.x);
        y0 = std::min(y0, p.y);
        y1 = std::max(y1, p.y);
      }
    long       i0 = m.tile_x(x0), i1 = m.tile_x(x1), j0 = m.tile_y(y0), j1 = m.tile_y(y1);
    const bool beyond_grid = i0 < 0 || j0 < 0 || i1 >= m.n_x || j1 >= m.n_y;
    i0                     = std::max(i0, 0L);
    j0                     = std::max(j0, 0L);
    i1                     = std::min(i1, m.n_x - 1);
    j1                     = std::min(j1, m.n_y - 1);
    if (i0 > i1 || j0 > j1)
      return 0.; // entirely outside the grid, hence outside the domain

    bool all_inside = !beyond_grid, all_outside = true;
    for (long j = j0; j <= j1; ++j)
      for (long i = i0; i <= i1; ++i)
        {
          const unsigned char s = m.state[m.index(i, j)];
          all_inside            = all_inside && (s == inside);
          all_outside           = all_outside && (s == outside);
        }
    if (all_inside)
      return shifted_shoelace_area(
          polygon, [](const Point2 &p) { return p.x; }, [](const Point2 &p) { return p.y; });
    if (all_outside)
      return 0.;

    // A cell that meets the boundary: CGAL's exact Boolean intersection
    // with the domain, tile by tile (the tiles partition the plane, and the
    // areas are summed exactly): with domain ∩ tile where the tile meets the
    // boundary, with the tile where it is inside. (Boost.Geometry's overlay,
    // without its rescaling, cut some exactly degenerate lattice cells
    // wrongly: the L-plate's regular lattice summed to 1.00012 of its area.
    // The whole domain's polygon at once cost 20 times more: a gmsh plate's
    // ring has hundreds of vertices.)
    ExactPolygon exact_cell;
    for (const Point2 &p : polygon)
      exact_cell.push_back(ExactKernel::Point_2(p.x, p.y));
    if (exact_cell.is_clockwise_oriented())
      exact_cell.reverse_orientation();
    ExactKernel::FT                    exact_area = 0;
    std::vector<ExactPolygonWithHoles> parts;
    const auto add = [&](const auto &region) {
      parts.clear();
      CGAL::intersection(exact_cell, region, std::back_inserter(parts));
      for (const auto &part : parts)
        {
          exact_area += part.outer_boundary().area();
          for (auto hole = part.holes_begin(); hole != part.holes_end(); ++hole)
            exact_area += hole->area(); // holes are clockwise: negative area
        }
    };
    for (long j = j0; j <= j1; ++j)
      for (long i = i0; i <= i1; ++i)
        switch (m.state[m.index(i, j)])
          {
          case inside:
            add(m.exact_tile(i, j));
            break;
          case boundary:
            for (const auto &piece : m.exact_piece(i, j))
              add(piece);
            break;
          default:
            break;
          }
    return CGAL::to_double(exact_area);
  }
} // namespace peridsif::particles
