#include <peridsif/base/exceptions.h>
#include <peridsif/geometry/domain.h>
#include <peridsif/particles/domain_locator.h>
#include <peridsif/particles/particle_set.h>
#include <peridsif/particles/seeding.h>
#include <peridsif/particles/voronoi.h>

#include <CGAL/Delaunay_triangulation_2.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Triangulation_data_structure_2.h>
#include <CGAL/Triangulation_face_base_with_info_2.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

// The cells are clipped in parallel (DomainLocator::clipped_area), through
// CGAL's exact kernel, whose shared lazy numbers are thread-safe only with
// CGAL_HAS_THREADS.
#ifndef CGAL_HAS_THREADS
#  error "voronoi_volumes clips cells on several threads: CGAL must be built with CGAL_HAS_THREADS"
#endif

#include <algorithm>
#include <cstdint>
#include <cmath>
#include <limits>
#include <numeric>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>

namespace peridsif::particles
{
  namespace
  {
    using Kernel        = CGAL::Exact_predicates_inexact_constructions_kernel;
    using VertexBase    = CGAL::Triangulation_vertex_base_with_info_2<std::size_t, Kernel>;
    using FaceBase      = CGAL::Triangulation_face_base_with_info_2<std::size_t, Kernel>;
    using DataStructure = CGAL::Triangulation_data_structure_2<VertexBase, FaceBase>;
    using Delaunay      = CGAL::Delaunay_triangulation_2<Kernel, DataStructure>;
    using CgalPoint     = Kernel::Point_2;

    /// Union-find over triangles, with path halving.
    std::size_t find_root(std::vector<std::size_t> &parent, std::size_t f)
    {
      while (parent[f] != f)
        {
          parent[f] = parent[parent[f]];
          f         = parent[f];
        }
      return f;
    }

    std::string format_point(const Point2 &p)
    {
      std::ostringstream out;
      out.precision(17);
      out << "(" << p.x << ", " << p.y << ")";
      return out.str();
    }

    /// Name two coincident positions (called once the triangulation has
    /// merged some points).
    [[noreturn]] void report_coincident(const std::vector<Point2> &positions)
    {
      std::vector<std::size_t> order(positions.size());
      std::iota(order.begin(), order.end(), std::size_t(0));
      std::sort(order.begin(), order.end(), [&](const std::size_t a, const std::size_t b) {
        return positions[a].x < positions[b].x ||
               (positions[a].x == positions[b].x && positions[a].y < positions[b].y);
      });
      for (std::size_t k = 0; k + 1 < order.size(); ++k)
        if (positions[order[k]] == positions[order[k + 1]])
          throw Error("voronoi_volumes: particles " +
                      std::to_string(std::min(order[k], order[k + 1])) + " and " +
                      std::to_string(std::max(order[k], order[k + 1])) + " coincide at " +
                      format_point(positions[order[k]]));
      throw std::logic_error(
          "voronoi_volumes: the triangulation lost points that are all distinct");
    }
  } // namespace

  std::vector<double> voronoi_volumes(const std::vector<Point2> &positions,
                                      const DomainLocator       &domain)
  {
    return voronoi_volumes(positions, domain, positions.size());
  }

  std::vector<double> voronoi_volumes(const std::vector<Point2> &positions,
                                      const DomainLocator       &domain,
                                      const std::size_t          n_plate)
  {
    const std::size_t n = positions.size();
    require(n > 0, "voronoi_volumes: no particles");
    require(n_plate > 0, "voronoi_volumes: no particles in the plate");

    // Bounding box of the particles and the domain.
    auto [lower, upper] = domain.bounding_box();
    for (std::size_t i = 0; i < n; ++i)
      {
        const Point2 &p = positions[i];
        require(std::isfinite(p.x) && std::isfinite(p.y),
                "voronoi_volumes: particle " + std::to_string(i) + " has a non-finite coordinate");
        lower = {std::min(lower.x, p.x), std::min(lower.y, p.y)};
        upper = {std::max(upper.x, p.x), std::max(upper.y, p.y)};
      }

    // Particles plus a ring of dummies on a square 1.5 diagonals outside the
    // box: every particle is strictly inside the convex hull (bounded cell),
    // and a point of the box is at most one diagonal from any particle but
    // at least 1.5 from any dummy, so no dummy takes part of the domain.
    std::vector<std::pair<CgalPoint, std::size_t>> points;
    const int                                      n_per_side = 8;
    points.reserve(n + 4 * n_per_side);
    for (std::size_t i = 0; i < n; ++i)
      points.emplace_back(CgalPoint(positions[i].x, positions[i].y), i);
    const double diagonal = (upper - lower).norm();
    const double offset   = 1.5 * diagonal;
    const double dx0 = lower.x - offset, dx1 = upper.x + offset;
    const double dy0 = lower.y - offset, dy1 = upper.y + offset;
    for (int k = 0; k < n_per_side; ++k)
      {
        const double      s  = static_cast<double>(k) / n_per_side;
        const std::size_t id = n + static_cast<std::size_t>(k);
        points.emplace_back(CgalPoint(dx0 + s * (dx1 - dx0), dy0), id);
        points.emplace_back(CgalPoint(dx1, dy0 + s * (dy1 - dy0)), id);
        points.emplace_back(CgalPoint(dx1 - s * (dx1 - dx0), dy1), id);
        points.emplace_back(CgalPoint(dx0, dy1 - s * (dy1 - dy0)), id);
      }

    Delaunay triangulation;
    triangulation.insert(points.begin(), points.end()); // spatially sorted insertion
    if (triangulation.number_of_vertices() != points.size())
      report_coincident(positions);

    // Near dummies bound the cells of the particles that border an empty
    // region (outside a concave boundary, in a hole): without them such a
    // cell reaches far across the empty region as a long thin wedge, which
    // the polygon clipping cannot cut reliably. A dummy goes on a grid of
    // spacing 2h (h the mean particle spacing) wherever the nearest particle
    // is between 4h and 10h away. It takes no part of the domain: a point of
    // the domain lies within r < 2h of some particle p (the lattice leaves no
    // gap wider than about h, irregularity adds at most 0.5 h), so a dummy q
    // closer to it than p would be within 4h of p.
    {
      const double h       = std::sqrt(domain.area() / static_cast<double>(n_plate));
      const double spacing = 2. * h, reach = 10. * h;
      std::vector<std::pair<CgalPoint, std::size_t>> near;
      const long   nx = static_cast<long>((upper.x - lower.x + 2. * reach) / spacing) + 1;
      const long   ny = static_cast<long>((upper.y - lower.y + 2. * reach) / spacing) + 1;
      Delaunay::Vertex_handle hint;
      for (long j = 0; j < ny; ++j)
        for (long i = 0; i < nx; ++i)
          {
            const CgalPoint q(lower.x - reach + (i + 0.5) * spacing,
                              lower.y - reach + (j + 0.5) * spacing);
            hint = triangulation.nearest_vertex(q, hint == Delaunay::Vertex_handle() ?
                                                     Delaunay::Face_handle() :
                                                     hint->face());
            if (hint->info() >= n)
              continue; // nearer to a far dummy: far from every particle
            const double r = std::sqrt(CGAL::to_double(CGAL::squared_distance(q, hint->point())));
            if (r >= 4. * h && r <= reach)
              near.emplace_back(q, n + n_per_side);
          }
      triangulation.insert(near.begin(), near.end());
    }

    // Number the triangles and compute their circumcentres. Each from its
    // points in one order, the lowest (x, then y) first: a cell's vertices
    // then do not depend on how the triangulation stores its triangles, so
    // a particle gets the same volume, bit for bit, from any set of points
    // that holds its neighbourhood (a distributed run's piece).
    const auto lower_point = [](const CgalPoint &a, const CgalPoint &b) {
      return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
    };
    const auto circumcentre = [&](CgalPoint a, CgalPoint b, CgalPoint c) {
      // rotate (keeping the orientation) so that the lowest point leads
      while (lower_point(b, a) || lower_point(c, a))
        {
          const CgalPoint t = a;
          a = b, b = c, c = t;
        }
      const CgalPoint centre = CGAL::circumcenter(a, b, c);
      return Point2{centre.x(), centre.y()};
    };
    // The finite triangles, numbered in the triangulation's order (their
    // info), and the particles' vertices: the loops below run over them in
    // parallel, each result in its own slot, so nothing depends on the
    // number of threads.
    std::vector<Delaunay::Face_handle> faces;
    faces.reserve(triangulation.number_of_faces());
    for (auto f = triangulation.finite_faces_begin(); f != triangulation.finite_faces_end(); ++f)
      {
        f->info() = faces.size();
        faces.push_back(f);
      }
    std::vector<Delaunay::Vertex_handle> particle_vertices;
    particle_vertices.reserve(n);
    for (auto v = triangulation.finite_vertices_begin(); v != triangulation.finite_vertices_end();
         ++v)
      if (v->info() < n)
        particle_vertices.push_back(v);
    const std::size_t n_faces = faces.size();
    std::vector<Point2> circumcentres(n_faces);
    // cocircular[3 f + e]: triangle f and its neighbour across edge e, of a
    // higher number, have their four points exactly on one circle
    std::vector<std::uint8_t> cocircular(3 * n_faces, 0);
    const auto side_of_circle = Kernel().side_of_oriented_circle_2_object();
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n_faces, 4096),
                      [&](const tbb::blocked_range<std::size_t> &range) {
                        for (std::size_t k = range.begin(); k != range.end(); ++k)
                          {
                            const auto f     = faces[k];
                            circumcentres[k] = circumcentre(f->vertex(0)->point(),
                                                            f->vertex(1)->point(),
                                                            f->vertex(2)->point());
                            for (int e = 0; e < 3; ++e)
                              {
                                const auto g = f->neighbor(e);
                                if (triangulation.is_infinite(g) || g->info() < k)
                                  continue;
                                const CgalPoint &q = triangulation.mirror_vertex(f, e)->point();
                                cocircular[3 * k + e] =
                                  side_of_circle(f->vertex(0)->point(), f->vertex(1)->point(),
                                                 f->vertex(2)->point(),
                                                 q) == CGAL::ON_ORIENTED_BOUNDARY;
                              }
                          }
                      });

    // Merge neighbouring triangles whose four points are exactly cocircular:
    // they have one circumcentre, which they then share bit for bit.
    std::vector<std::size_t> parent(n_faces);
    std::iota(parent.begin(), parent.end(), std::size_t(0));
    for (std::size_t k = 0; k < n_faces; ++k)
      for (int e = 0; e < 3; ++e)
        if (cocircular[3 * k + e])
          {
            const std::size_t a = find_root(parent, k);
            const std::size_t b = find_root(parent, faces[k]->neighbor(e)->info());
            if (a != b)
              parent[std::max(a, b)] = std::min(a, b);
          }
    for (std::size_t f = 0; f < n_faces; ++f)
      parent[f] = find_root(parent, f);
    // A group of cocircular points (a lattice square) may be split into
    // triangles either way: its one circumcentre comes from its three
    // lowest points, whichever triangles hold them.
    {
      std::vector<std::uint8_t> merged(n_faces, 0);
      for (std::size_t f = 0; f < n_faces; ++f)
        if (parent[f] != f)
          merged[f] = merged[parent[f]] = 1;
      // the merged triangles by group, in CSR form
      std::vector<std::size_t> roots, group_start(n_faces + 1, 0), members;
      for (std::size_t f = 0; f < n_faces; ++f)
        if (merged[f])
          {
            ++group_start[parent[f] + 1];
            if (parent[f] == f)
              roots.push_back(f);
          }
      std::partial_sum(group_start.begin(), group_start.end(), group_start.begin());
      members.resize(group_start.back());
      {
        std::vector<std::size_t> fill(group_start.begin(), group_start.end() - 1);
        for (std::size_t f = 0; f < n_faces; ++f)
          if (merged[f])
            members[fill[parent[f]]++] = f;
      }
      tbb::parallel_for(tbb::blocked_range<std::size_t>(0, roots.size(), 1024),
                        [&](const tbb::blocked_range<std::size_t> &range) {
                          std::vector<CgalPoint> points;
                          for (std::size_t r = range.begin(); r != range.end(); ++r)
                            {
                              const std::size_t f = roots[r];
                              points.clear();
                              for (std::size_t m = group_start[f]; m < group_start[f + 1]; ++m)
                                for (int k = 0; k < 3; ++k)
                                  points.push_back(faces[members[m]]->vertex(k)->point());
                              std::sort(points.begin(), points.end(), lower_point);
                              points.erase(std::unique(points.begin(), points.end()),
                                           points.end());
                              const CgalPoint centre =
                                CGAL::circumcenter(points[0], points[1], points[2]);
                              circumcentres[f] = {centre.x(), centre.y()};
                            }
                        });
    }

    // Each particle's cell: the representative circumcentres of its incident
    // triangles, counter-clockwise, without repeats; then clip.
    std::vector<double> volumes(n, 0.);
    tbb::parallel_for(
      tbb::blocked_range<std::size_t>(0, particle_vertices.size(), 1024),
      [&](const tbb::blocked_range<std::size_t> &range) {
        std::vector<Point2> cell;
        for (std::size_t k = range.begin(); k != range.end(); ++k)
          {
            const auto        v = particle_vertices[k];
            const std::size_t i = v->info();
            cell.clear();
            std::size_t previous = static_cast<std::size_t>(-1);
            std::size_t first    = previous;
            auto        face     = triangulation.incident_faces(v);
            const auto  done     = face;
            do
              {
                if (triangulation.is_infinite(face))
                  throw std::logic_error("voronoi_volumes: a particle lies on the convex hull");
                const std::size_t root = parent[face->info()];
                if (root != previous)
                  {
                    cell.push_back(circumcentres[root]);
                    if (first == static_cast<std::size_t>(-1))
                      first = root;
                    previous = root;
                  }
              }
            while (++face != done);
            if (cell.size() > 1 && previous == first)
              cell.pop_back();
            // start at the lowest vertex (the order around the particle stays)
            std::rotate(cell.begin(),
                        std::min_element(cell.begin(), cell.end(),
                                         [](const Point2 &a, const Point2 &b) {
                                           return a.x < b.x || (a.x == b.x && a.y < b.y);
                                         }),
                        cell.end());
            // Nearly cocircular points (a lattice up to round-off) give
            // circumcentres a few ulps apart: such slivers of edges make the
            // polygon clipping fail, so vertices closer than 1e-9 of the
            // cell's size are merged (the area changes by less than 1e-18 of
            // d^2).
            {
              double x0 = cell[0].x, x1 = x0, y0 = cell[0].y, y1 = y0;
              for (const auto &p : cell)
                {
                  x0 = std::min(x0, p.x);
                  x1 = std::max(x1, p.x);
                  y0 = std::min(y0, p.y);
                  y1 = std::max(y1, p.y);
                }
              const double tol  = 1e-9 * std::max(x1 - x0, y1 - y0);
              std::size_t  kept = 1;
              for (std::size_t c = 1; c < cell.size(); ++c)
                if (std::abs(cell[c].x - cell[kept - 1].x) > tol ||
                    std::abs(cell[c].y - cell[kept - 1].y) > tol)
                  cell[kept++] = cell[c];
              cell.resize(kept);
              while (cell.size() > 1 && std::abs(cell.back().x - cell[0].x) <= tol &&
                     std::abs(cell.back().y - cell[0].y) <= tol)
                cell.pop_back();
            }
            if (cell.size() < 3)
              throw std::logic_error("voronoi_volumes: a degenerate Voronoi cell");
            volumes[i] = domain.clipped_area(cell);
          }
      });
    return volumes;
  }

  std::vector<double> lattice_voronoi_volumes(const std::vector<Point2> &positions,
                                              const DomainLocator       &domain,
                                              const std::size_t          n_plate,
                                              const Lattice             &lattice,
                                              std::size_t               *n_general)
  {
    const std::size_t n = positions.size();
    const auto general  = [&]() {
      if (n_general)
        *n_general = n;
      return voronoi_volumes(positions, domain, n_plate);
    };
    const double d = lattice.spacing;
    if (n == 0 || !(d > 0.) || lattice.n_x <= 0 || lattice.n_y <= 0)
      return general();
    // Each point's lattice index; a point off the lattice (or a non-finite
    // one) leaves everything to the general path.
    std::vector<long> column(n), row(n);
    long              j_lo = lattice.n_y, j_hi = -1;
    for (std::size_t k = 0; k < n; ++k)
      {
        const Point2 &p  = positions[k];
        const double  fi = std::floor((p.x - lattice.lower.x) / d);
        const double  fj = std::floor((p.y - lattice.lower.y) / d);
        if (!(fi >= 0. && fi < double(lattice.n_x) && fj >= 0. && fj < double(lattice.n_y)))
          return general();
        const long i = static_cast<long>(fi), j = static_cast<long>(fj);
        // the coordinates exactly as lattice_points() computes them
        if (p.x != lattice.lower.x + (static_cast<double>(i) + 0.5) * d ||
            p.y != lattice.lower.y + (static_cast<double>(j) + 0.5) * d)
          return general();
        column[k] = i;
        row[k]    = j;
        j_lo      = std::min(j_lo, j);
        j_hi      = std::max(j_hi, j);
      }
    // The points on a grid of the rows they occupy, with a frame of empty
    // slots, so that neighbours need no bounds checks.
    const long n_x = lattice.n_x + 2, n_y = j_hi - j_lo + 3;
    const auto slot = [&](const long i, const long j) {
      return static_cast<std::size_t>((j - j_lo + 1) * n_x + (i + 1));
    };
    constexpr std::uint32_t none = std::numeric_limits<std::uint32_t>::max();
    if (n >= none)
      return general();
    std::vector<std::uint32_t> grid(static_cast<std::size_t>(n_x * n_y), none);
    for (std::size_t k = 0; k < n; ++k)
      {
        auto &g = grid[slot(column[k], row[k])];
        if (g != none)
          return general(); // coincident points: the general path names them
        g = static_cast<std::uint32_t>(k);
      }
    // A point with all eight lattice neighbours present has the square of
    // the four lattice squares' centres as its cell (each square is a
    // Delaunay cell: its circumcircle holds no other lattice point). The
    // others, near the plate's edges and holes, go to the general path with
    // every point within 30 spacings of them (the neighbourhood on which
    // voronoi_volumes() gives a point its whole-plate volume bit for bit).
    std::vector<std::uint8_t> general_point(static_cast<std::size_t>(n_x * n_y), 0);
    for (std::size_t k = 0; k < n; ++k)
      {
        const std::size_t s    = slot(column[k], row[k]);
        bool              full = true;
        for (long dj = -1; dj <= 1; ++dj)
          for (long di = -1; di <= 1; ++di)
            full = full && grid[s + dj * n_x + di] != none;
        general_point[s] = !full;
      }
    // the neighbourhood: the general points dilated by 30 slots each way
    // (a running count along the rows, then along the columns)
    constexpr long            reach = 30;
    std::vector<std::uint8_t> near(general_point.size(), 0), along(general_point.size(), 0);
    // out[k] = whether some in[k'] is set, |k' - k| <= reach, along a line of
    // n entries stride apart
    const auto dilate = [reach](const std::uint8_t *in, std::uint8_t *out, const long n,
                                const long stride) {
      long count = 0;
      for (long k = 0; k < n + reach; ++k)
        {
          if (k < n)
            count += in[k * stride];
          if (k - 2 * reach - 1 >= 0)
            count -= in[(k - 2 * reach - 1) * stride];
          if (k - reach >= 0 && k - reach < n)
            out[(k - reach) * stride] = count > 0;
        }
    };
    for (long j = 0; j < n_y; ++j)
      dilate(general_point.data() + j * n_x, along.data() + j * n_x, n_x, 1);
    for (long i = 0; i < n_x; ++i)
      dilate(along.data() + i, near.data() + i, n_y, n_x);
    // With every fourth point of every fourth row beyond that: an empty
    // interior would get helper points of its own, and the nearest-point
    // searches that place them, across the empty region, cost more than the
    // whole plate. These points are the plate's own, so the neighbourhood
    // of each general point is still the whole plate's.
    std::vector<Point2>      subset;
    std::vector<std::size_t> subset_index;
    for (std::size_t k = 0; k < n; ++k)
      if (near[slot(column[k], row[k])] || (column[k] % 4 == 0 && row[k] % 4 == 0))
        {
          subset.push_back(positions[k]);
          subset_index.push_back(k);
        }
    if (n_general)
      *n_general = subset.size();
    std::vector<double> volumes(n, 0.);
    if (!subset.empty())
      {
        const auto subset_volumes = voronoi_volumes(subset, domain, n_plate);
        for (std::size_t m = 0; m < subset.size(); ++m)
          if (general_point[slot(column[subset_index[m]], row[subset_index[m]])])
            volumes[subset_index[m]] = subset_volumes[m];
      }
    // The squares, as voronoi_volumes() forms them: each corner the
    // circumcentre of its lattice square's three lowest points (x, then y),
    // the cell counter-clockwise from its lowest vertex, then clipped.
    // (The lowest-vertex rule matters: the shoelace sum's order changes its
    // last bits.)
    const auto corner = [&](const long i, const long j) { // square from lattice (i, j) to (i+1, j+1)
      const Point2 &a = positions[grid[slot(i, j)]], &b = positions[grid[slot(i, j + 1)]],
                   &c = positions[grid[slot(i + 1, j)]];
      const CgalPoint centre =
        CGAL::circumcenter(CgalPoint(a.x, a.y), CgalPoint(b.x, b.y), CgalPoint(c.x, c.y));
      return Point2{centre.x(), centre.y()};
    };
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096),
                      [&](const tbb::blocked_range<std::size_t> &range) {
                        std::vector<Point2> cell(4);
                        for (std::size_t k = range.begin(); k != range.end(); ++k)
                          {
                            const long i = column[k], j = row[k];
                            if (general_point[slot(i, j)])
                              continue;
                            cell[0]    = corner(i - 1, j - 1);
                            cell[1]    = corner(i, j - 1);
                            cell[2]    = corner(i, j);
                            cell[3]    = corner(i - 1, j);
                            // the corners' x and y may differ in their last
                            // bits: start at the lowest one, as there
                            std::rotate(cell.begin(),
                                        std::min_element(cell.begin(), cell.end(),
                                                         [](const Point2 &a, const Point2 &b) {
                                                           return a.x < b.x ||
                                                                  (a.x == b.x && a.y < b.y);
                                                         }),
                                        cell.end());
                            volumes[k] = domain.clipped_area(cell);
                          }
                      });
    return volumes;
  }

  std::vector<double> voronoi_volumes(const std::vector<Point2> &positions,
                                      const geometry::Domain    &domain)
  {
    require(!positions.empty(), "voronoi_volumes: no particles");
    // Estimate the spacing from the bounding box of the domain: tiles of a few
    // spacings keep clipping local.
    // (The probe's single tile spans the outer ring's bounding box.)
    double extent = 1.;
    if (!domain.rings.empty() && !domain.rings[0].empty())
      {
        double x0 = domain.rings[0][0].x, x1 = x0, y0 = domain.rings[0][0].y, y1 = y0;
        for (const Point2 &p : domain.rings[0])
          {
            x0 = std::min(x0, p.x);
            x1 = std::max(x1, p.x);
            y0 = std::min(y0, p.y);
            y1 = std::max(y1, p.y);
          }
        const double size = std::max(x1 - x0, y1 - y0);
        if (std::isfinite(size) && size > 0.)
          extent = size;
      }
    const DomainLocator probe(domain, extent);
    const double        spacing = std::sqrt(probe.area() / static_cast<double>(positions.size()));
    const DomainLocator locator(domain, 4. * spacing);
    return voronoi_volumes(positions, locator);
  }

  std::vector<double> voronoi_volumes(const ParticleSet &particles, const geometry::Domain &domain)
  {
    return voronoi_volumes(particles.positions(), domain);
  }
} // namespace peridsif::particles
