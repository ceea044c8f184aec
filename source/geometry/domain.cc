/**
 * @file domain.cc
 * Domain queries (point location, distance to the boundary, areas, named
 * edges) and the exact segment intersection test.
 *
 * Acceleration structures (internal::DomainIndex), built lazily from the rings:
 * - contains(): the y-range of the bounding box is cut into horizontal slabs;
 *   each slab lists the boundary segments whose closed y-range meets it. A
 *   query runs the crossing-number test (ray towards +x) over its slab only,
 *   with exact orientation predicates, and reports boundary points as inside.
 * - distance_to_boundary(): a uniform grid over the bounding box; each cell
 *   lists the segments that can be nearest to some point of the cell: those
 *   whose distance to the cell is at most U, an upper bound of the distance
 *   from any point of the cell to the boundary (U = distance from the cell
 *   centre to the boundary + half the cell diagonal). The lists are built by
 *   recursive bisection of the grid, each block filtering its parent's list,
 *   so the build costs about (number of cells) x (list length), not
 *   (number of cells) x (number of segments).
 */
#include <peridsif/base/exceptions.h>
#include <peridsif/geometry/domain.h>

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>

#include <algorithm>
#include <optional>
#include <atomic>
#include <cmath>
#include <limits>
#include <sstream>

namespace peridsif::geometry
{
  namespace
  {
    using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;

    inline int exact_orientation(const Point2 &a, const Point2 &b, const Point2 &c)
    {
      return static_cast<int>(
        CGAL::orientation(Kernel::Point_2(a.x, a.y), Kernel::Point_2(b.x, b.y), Kernel::Point_2(c.x, c.y)));
    }

    /// Squared distance from @p p to the segment [a, b].
    inline double point_segment_distance_square(const Point2 &p, const Point2 &a, const Point2 &b)
    {
      const Point2 ab = b - a;
      const Point2 ap = p - a;
      const double length_square = ab.norm_square();
      double       t = length_square > 0. ? dot(ap, ab) / length_square : 0.;
      t = std::clamp(t, 0., 1.);
      return (ap - ab * t).norm_square();
    }

    /// Whether segment [a, b] meets the closed box [lo, hi] (Liang-Barsky clip).
    bool segment_meets_box(const Point2 &a, const Point2 &b, const Point2 &lo, const Point2 &hi)
    {
      double       t0 = 0., t1 = 1.;
      const double d[2] = {b.x - a.x, b.y - a.y};
      const double p0[2] = {a.x, a.y};
      const double l[2] = {lo.x, lo.y};
      const double h[2] = {hi.x, hi.y};
      for (unsigned int k = 0; k < 2; ++k)
        {
          if (d[k] == 0.)
            {
              if (p0[k] < l[k] || p0[k] > h[k])
                return false;
              continue;
            }
          double ta = (l[k] - p0[k]) / d[k];
          double tb = (h[k] - p0[k]) / d[k];
          if (ta > tb)
            std::swap(ta, tb);
          t0 = std::max(t0, ta);
          t1 = std::min(t1, tb);
          if (t0 > t1)
            return false;
        }
      return true;
    }

    /// Distance from segment [a, b] to the closed box [lo, hi].
    double segment_box_distance(const Point2 &a, const Point2 &b, const Point2 &lo, const Point2 &hi)
    {
      if (segment_meets_box(a, b, lo, hi))
        return 0.;
      // Disjoint convex sets: the minimum is attained at a vertex of one of them.
      auto point_box = [&](const Point2 &p) {
        const double dx = std::max({lo.x - p.x, 0., p.x - hi.x});
        const double dy = std::max({lo.y - p.y, 0., p.y - hi.y});
        return dx * dx + dy * dy;
      };
      double d2 = std::min(point_box(a), point_box(b));
      const Point2 corners[4] = {lo, {hi.x, lo.y}, hi, {lo.x, hi.y}};
      for (const Point2 &c : corners)
        d2 = std::min(d2, point_segment_distance_square(c, a, b));
      return std::sqrt(d2);
    }
  } // namespace

  namespace internal
  {
    struct DomainIndex
    {
      // Signature of the rings the index was built from.
      std::vector<std::size_t>    ring_sizes;
      std::vector<const Point2 *> ring_data;
      std::vector<Point2>         ring_samples; // first and middle vertex of each ring

      std::vector<Segment2> segments;
      Point2                lo, hi;

      // Slabs for contains().
      unsigned int              n_slabs = 0;
      double                    slab_y0 = 0., slab_inverse_height = 0.;
      std::vector<unsigned int> slab_offsets, slab_segments;

      // Candidate grid for distance_to_boundary().
      unsigned int              nx = 0, ny = 0;
      double                    cell_hx = 0., cell_hy = 0.;
      std::vector<unsigned int> cell_offsets, cell_segments;

      bool matches(const std::vector<std::vector<Point2>> &rings) const
      {
        if (rings.size() != ring_sizes.size())
          return false;
        for (std::size_t r = 0; r < rings.size(); ++r)
          if (rings[r].size() != ring_sizes[r] || rings[r].data() != ring_data[r] ||
              (!rings[r].empty() && (!(rings[r].front() == ring_samples[2 * r]) ||
                                     !(rings[r][rings[r].size() / 2] == ring_samples[2 * r + 1]))))
            return false;
        return true;
      }

      unsigned int slab_of(const double y) const
      {
        const double s = std::floor((y - slab_y0) * slab_inverse_height);
        if (!(s > 0.)) // also catches NaN
          return 0;
        return static_cast<unsigned int>(std::min<double>(s, n_slabs - 1));
      }

      /// Minimum distance from @p p over all segments.
      double brute_force_distance(const Point2 &p) const
      {
        double d2 = std::numeric_limits<double>::infinity();
        for (const Segment2 &s : segments)
          d2 = std::min(d2, point_segment_distance_square(p, s.a, s.b));
        return std::sqrt(d2);
      }

      explicit DomainIndex(const std::vector<std::vector<Point2>> &rings)
      {
        for (const auto &ring : rings)
          {
            ring_sizes.push_back(ring.size());
            ring_data.push_back(ring.data());
            ring_samples.push_back(ring.empty() ? Point2{} : ring.front());
            ring_samples.push_back(ring.empty() ? Point2{} : ring[ring.size() / 2]);
            for (std::size_t i = 0; i < ring.size(); ++i)
              segments.push_back({ring[i], ring[(i + 1) % ring.size()]});
          }
        require(!segments.empty(), "the domain has no boundary (no rings)");
        lo = hi = segments.front().a;
        for (const Segment2 &s : segments)
          for (const Point2 &p : {s.a, s.b})
            {
              lo = {std::min(lo.x, p.x), std::min(lo.y, p.y)};
              hi = {std::max(hi.x, p.x), std::max(hi.y, p.y)};
            }
        const std::size_t n_segments = segments.size();

        // Slabs.
        n_slabs = static_cast<unsigned int>(std::clamp<std::size_t>(n_segments, 1, 1u << 16));
        slab_y0 = lo.y;
        slab_inverse_height = hi.y > lo.y ? n_slabs / (hi.y - lo.y) : 0.;
        std::vector<std::vector<unsigned int>> slabs(n_slabs);
        for (unsigned int k = 0; k < n_segments; ++k)
          {
            const Segment2 &s = segments[k];
            const unsigned int first = slab_of(std::min(s.a.y, s.b.y));
            const unsigned int last = slab_of(std::max(s.a.y, s.b.y));
            for (unsigned int j = first; j <= last; ++j)
              slabs[j].push_back(k);
          }
        slab_offsets.assign(1, 0);
        for (const auto &slab : slabs)
          {
            slab_segments.insert(slab_segments.end(), slab.begin(), slab.end());
            slab_offsets.push_back(static_cast<unsigned int>(slab_segments.size()));
          }

        // Candidate grid: about 4 cells per segment, at most 2^18 cells.
        const double width = std::max(hi.x - lo.x, 1e-300);
        const double height = std::max(hi.y - lo.y, 1e-300);
        const double n_cells = std::clamp<double>(4. * n_segments, 256., double(1u << 18));
        const double h = std::sqrt(width * height / n_cells);
        nx = static_cast<unsigned int>(std::clamp(std::ceil(width / h), 1., 8192.));
        ny = static_cast<unsigned int>(std::clamp(std::ceil(height / h), 1., 8192.));
        cell_hx = width / nx;
        cell_hy = height / ny;
        std::vector<std::vector<unsigned int>> cells(std::size_t(nx) * ny);
        std::vector<unsigned int>              all(n_segments);
        for (unsigned int k = 0; k < n_segments; ++k)
          all[k] = k;
        fill_cells(0, nx, 0, ny, all, std::numeric_limits<double>::infinity(), cells);
        cell_offsets.assign(1, 0);
        for (const auto &cell : cells)
          {
            cell_segments.insert(cell_segments.end(), cell.begin(), cell.end());
            cell_offsets.push_back(static_cast<unsigned int>(cell_segments.size()));
          }
      }

      /**
       * Candidates of the block of cells [i0, i1) x [j0, j1), found among the
       * candidates of the enclosing block (@p parent) with its distance bound
       * @p parent_bound, then split in two until single cells. The bound of a
       * block, min(parent bound, distance of its centre to the boundary + its
       * half diagonal), bounds the distance to the boundary of all its points;
       * a segment nearest to some point of the block is no further from the
       * block than that, and, being nearest to a point of the parent too, is
       * among the parent's candidates; so is the nearest segment of the centre.
       */
      void fill_cells(const unsigned int i0, const unsigned int i1, const unsigned int j0, const unsigned int j1,
                      const std::vector<unsigned int> &parent, const double parent_bound,
                      std::vector<std::vector<unsigned int>> &cells) const
      {
        const Point2 block_lo{lo.x + i0 * cell_hx, lo.y + j0 * cell_hy};
        const Point2 block_hi{lo.x + i1 * cell_hx, lo.y + j1 * cell_hy};
        const Point2 centre = (block_lo + block_hi) * 0.5;
        double       d2 = std::numeric_limits<double>::infinity();
        for (const unsigned int k : parent)
          d2 = std::min(d2, point_segment_distance_square(centre, segments[k].a, segments[k].b));
        // Relative margin against round-off in the distances.
        const double bound =
          std::min(parent_bound, (std::sqrt(d2) + 0.5 * (block_hi - block_lo).norm()) * (1. + 1e-9));
        std::vector<unsigned int> candidates;
        for (const unsigned int k : parent)
          {
            const Segment2 &s = segments[k];
            // Cheap lower bound first: the gap between the two boxes.
            const double gap_x =
              std::max({block_lo.x - std::max(s.a.x, s.b.x), 0., std::min(s.a.x, s.b.x) - block_hi.x});
            const double gap_y =
              std::max({block_lo.y - std::max(s.a.y, s.b.y), 0., std::min(s.a.y, s.b.y) - block_hi.y});
            if (gap_x > bound || gap_y > bound)
              continue;
            if (segment_box_distance(s.a, s.b, block_lo, block_hi) <= bound)
              candidates.push_back(k);
          }
        if (i1 - i0 == 1 && j1 - j0 == 1)
          {
            cells[std::size_t(j0) * nx + i0] = std::move(candidates);
            return;
          }
        // Split the longer side.
        if ((i1 - i0) * cell_hx >= (j1 - j0) * cell_hy && i1 - i0 > 1)
          {
            const unsigned int im = (i0 + i1) / 2;
            fill_cells(i0, im, j0, j1, candidates, bound, cells);
            fill_cells(im, i1, j0, j1, candidates, bound, cells);
          }
        else
          {
            const unsigned int jm = (j0 + j1) / 2;
            fill_cells(i0, i1, j0, jm, candidates, bound, cells);
            fill_cells(i0, i1, jm, j1, candidates, bound, cells);
          }
      }

      bool contains(const Point2 &p) const
      {
        if (p.x < lo.x || p.x > hi.x || p.y < lo.y || p.y > hi.y)
          return false;
        const unsigned int slab = slab_of(p.y);
        bool               inside = false;
        for (unsigned int m = slab_offsets[slab]; m < slab_offsets[slab + 1]; ++m)
          {
            const Segment2 &s = segments[slab_segments[m]];
            const Point2 &a = s.a, &b = s.b;
            if ((a.y > p.y) != (b.y > p.y))
              {
                // The segment straddles the horizontal line through p (half-open rule).
                const int o = exact_orientation(a, b, p);
                if (o == 0)
                  return true; // on the boundary
                // Upward segment: the crossing lies right of p iff p is left of a->b.
                if ((b.y > a.y) == (o > 0))
                  inside = !inside;
              }
            else if (p.y >= std::min(a.y, b.y) && p.y <= std::max(a.y, b.y) &&
                     p.x >= std::min(a.x, b.x) && p.x <= std::max(a.x, b.x) &&
                     exact_orientation(a, b, p) == 0)
              return true; // on a horizontal segment or at a vertex
          }
        return inside;
      }

      double distance(const Point2 &p) const
      {
        if (!(p.x >= lo.x && p.x <= hi.x && p.y >= lo.y && p.y <= hi.y))
          return brute_force_distance(p);
        const unsigned int i = std::min(static_cast<unsigned int>((p.x - lo.x) / cell_hx), nx - 1);
        const unsigned int j = std::min(static_cast<unsigned int>((p.y - lo.y) / cell_hy), ny - 1);
        const unsigned int c = j * nx + i;
        double             d2 = std::numeric_limits<double>::infinity();
        for (unsigned int m = cell_offsets[c]; m < cell_offsets[c + 1]; ++m)
          {
            const Segment2 &s = segments[cell_segments[m]];
            d2 = std::min(d2, point_segment_distance_square(p, s.a, s.b));
          }
        return std::sqrt(d2);
      }
    };
  } // namespace internal

  namespace
  {
    std::shared_ptr<const internal::DomainIndex> get_index(const Domain &domain)
    {
      auto index = std::atomic_load(&domain.index_cache.index);
      if (index && index->matches(domain.rings))
        return index;
      index = std::make_shared<const internal::DomainIndex>(domain.rings);
      std::atomic_store(&domain.index_cache.index, index);
      return index;
    }
  } // namespace

  std::vector<Segment2> Crack::segments() const
  {
    std::vector<Segment2> result;
    for (std::size_t i = 0; i + 1 < vertices.size(); ++i)
      result.push_back({vertices[i], vertices[i + 1]});
    return result;
  }

  bool Domain::contains(const Point2 &p) const
  {
    if (rings.empty())
      return false;
    return get_index(*this)->contains(p);
  }

  bool Domain::contains(const Point2 &p, const double tolerance) const
  {
    if (rings.empty())
      return false;
    const auto index = get_index(*this);
    return index->contains(p) || index->distance(p) <= tolerance;
  }

  double Domain::area() const
  {
    double result = 0.;
    for (const auto &ring : rings)
      result += signed_area(ring);
    return result;
  }

  std::pair<Point2, Point2> Domain::bounding_box() const
  {
    require(!rings.empty() && !rings.front().empty(), "the domain has no boundary (no rings)");
    Point2 lo = rings.front().front(), hi = lo;
    for (const auto &ring : rings)
      for (const Point2 &p : ring)
        {
          lo = {std::min(lo.x, p.x), std::min(lo.y, p.y)};
          hi = {std::max(hi.x, p.x), std::max(hi.y, p.y)};
        }
    return {lo, hi};
  }

  double Domain::distance_to_boundary(const Point2 &p) const
  {
    return get_index(*this)->distance(p);
  }

  const std::vector<Segment2> &Domain::edge(const std::string &name) const
  {
    return edge(name, "");
  }

  const std::vector<Segment2> &Domain::edge(const std::string &name, const std::string &entry) const
  {
    const auto it = edges.find(name);
    if (it == edges.end())
      {
        std::ostringstream message;
        if (!entry.empty())
          message << entry << ": ";
        message << "the domain has no boundary edge named '" << name << "' (edges present:";
        if (edges.empty())
          message << " none";
        for (const auto &[present, segments] : edges)
          message << ' ' << present;
        message << ')';
        throw Error(message.str());
      }
    return it->second;
  }

  double Domain::edge_length(const std::string &name) const
  {
    double length = 0.;
    for (const Segment2 &s : edge(name))
      length += (s.b - s.a).norm();
    return length;
  }

  std::vector<Point2> Domain::tips() const
  {
    std::vector<Point2> result;
    for (const Crack &crack : cracks)
      result.insert(result.end(), crack.tips.begin(), crack.tips.end());
    return result;
  }

  std::vector<Segment2> Domain::crack_segments() const
  {
    std::vector<Segment2> result;
    for (const Crack &crack : cracks)
      for (const Segment2 &s : crack.segments())
        result.push_back(s);
    return result;
  }

  std::vector<Segment2> Domain::bond_cutting_segments(const double reach) const
  {
    require(reach >= 0., "bond_cutting_segments: the reach must not be negative");
    auto is_tip = [](const Crack &crack, const Point2 &p) {
      return std::any_of(crack.tips.begin(), crack.tips.end(),
                         [&](const Point2 &t) { return t.x == p.x && t.y == p.y; });
    };
    // The extension of the mouth @p mouth away from @p inner, or none.
    auto extension = [&](const Point2 &mouth, const Point2 &inner) -> std::optional<Segment2> {
      const double dx = mouth.x - inner.x, dy = mouth.y - inner.y;
      const double length = std::hypot(dx, dy);
      if (length == 0. || reach == 0.)
        return std::nullopt;
      for (double l = reach, halvings = 0; halvings <= 4; l *= 0.5, ++halvings)
        {
          const Point2 end{mouth.x + dx / length * l, mouth.y + dy / length * l};
          bool         outside = true;
          for (int k = 1; k <= 64 && outside; ++k)
            {
              const double s = double(k) / 64.;
              outside        = !contains(Point2{mouth.x + s * (end.x - mouth.x),
                                                mouth.y + s * (end.y - mouth.y)});
            }
          if (outside)
            return Segment2{end, mouth};
        }
      return std::nullopt;
    };
    std::vector<Segment2> result = crack_segments();
    for (const Crack &crack : cracks)
      {
        const auto &v = crack.vertices;
        if (v.size() < 2)
          continue;
        if (!is_tip(crack, v.front()))
          if (const auto e = extension(v.front(), v[1]))
            result.push_back(*e);
        if (!is_tip(crack, v.back()))
          if (const auto e = extension(v.back(), v[v.size() - 2]))
            result.push_back(*e);
      }
    return result;
  }

  void Domain::rebuild_index() const
  {
    if (rings.empty())
      std::atomic_store(&index_cache.index, std::shared_ptr<const internal::DomainIndex>());
    else
      std::atomic_store(&index_cache.index,
                        std::shared_ptr<const internal::DomainIndex>(
                          std::make_shared<const internal::DomainIndex>(rings)));
  }

  int orientation(const Point2 &a, const Point2 &b, const Point2 &c)
  {
    return exact_orientation(a, b, c);
  }

  double signed_area(const std::vector<Point2> &ring)
  {
    // Shoelace formula about the first vertex (smaller round-off).
    double twice_area = 0.;
    for (std::size_t i = 1; i + 1 < ring.size(); ++i)
      twice_area += cross(ring[i] - ring[0], ring[i + 1] - ring[0]);
    return 0.5 * twice_area;
  }

  bool segments_intersect(const Point2 &p, const Point2 &q, const Point2 &a, const Point2 &b)
  {
    // Bounding-box reject: the common case when cutting bonds.
    if (std::max(p.x, q.x) < std::min(a.x, b.x) || std::max(a.x, b.x) < std::min(p.x, q.x) ||
        std::max(p.y, q.y) < std::min(a.y, b.y) || std::max(a.y, b.y) < std::min(p.y, q.y))
      return false;
    const int o1 = exact_orientation(p, q, a);
    const int o2 = exact_orientation(p, q, b);
    if (o1 == o2 && o1 != 0)
      return false; // a and b strictly on one side of line pq
    const int o3 = exact_orientation(a, b, p);
    const int o4 = exact_orientation(a, b, q);
    if (o3 == o4 && o3 != 0)
      return false; // p and q strictly on one side of line ab
    // Either a proper crossing or a touching (one orientation zero: the point
    // lies on the other segment, see the header), or all four zero: collinear,
    // and then the overlapping bounding boxes mean the segments share a point.
    return true;
  }

  bool crack_separates(const Point2 &p, const Point2 &q, const Point2 &a, const Point2 &b)
  {
    // Bounding-box reject (closed boxes: a segment meeting [a, b] meets its box).
    if (std::max(p.x, q.x) < std::min(a.x, b.x) || std::max(a.x, b.x) < std::min(p.x, q.x) ||
        std::max(p.y, q.y) < std::min(a.y, b.y) || std::max(a.y, b.y) < std::min(p.y, q.y))
      return false;
    // Sides of line (a, b), a point on the line counting as left (+1).
    const int side_p = exact_orientation(a, b, p) < 0 ? -1 : 1;
    const int side_q = exact_orientation(a, b, q) < 0 ? -1 : 1;
    if (side_p == side_q)
      return false;
    // Now one end is strictly right of the line and the other left of it or on
    // it, so p != q, a != b and line (p, q) is not parallel to line (a, b):
    // the two lines meet in one point X, which lies on [p, q]. X lies on the
    // closed segment [a, b] iff a and b are not strictly on one side of
    // line (p, q) (they cannot both lie on it).
    const int o_a = exact_orientation(p, q, a);
    const int o_b = exact_orientation(p, q, b);
    return !(o_a == o_b && o_a != 0);
  }

  double distance_to_segment(const Point2 &p, const Segment2 &s)
  {
    const Point2 ab = s.b - s.a;
    const double l2 = ab.norm_square();
    const double t  = l2 > 0. ? std::clamp(dot(p - s.a, ab) / l2, 0., 1.) : 0.;
    return (p - (s.a + ab * t)).norm();
  }

  bool beside_segment(const Point2 &p, const Segment2 &s, const double thickness)
  {
    const Point2 ab = s.b - s.a;
    const double l2 = ab.norm_square();
    const double t  = l2 > 0. ? dot(p - s.a, ab) / l2 : -1.;
    return t >= 0. && t <= 1. && distance_to_segment(p, s) < thickness;
  }
} // namespace peridsif::geometry
