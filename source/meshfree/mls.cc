/**
 * @file mls.cc
 * MLS shape functions with diffraction (see mls.h for the formulas).
 */
#include <peridsif/base/exceptions.h>
#include <peridsif/geometry/domain.h>
#include <peridsif/meshfree/mls.h>

// GCC 12 warns (-W[maybe-]uninitialized) of _mm512_undefined_pd() in
// Eigen's AVX-512 packet code, which the blocked LLT path instantiates (it is
// never taken for a 6 x 6 matrix); a false positive in headers we do not own.
// The warnings are issued where the templates are instantiated, so they are
// off for the whole file.
#pragma GCC diagnostic ignored "-Wuninitialized"
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <eigen3/Eigen/Cholesky>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <sstream>
#include <string>

namespace peridsif::meshfree
{
  namespace
  {
    constexpr unsigned int n_basis = 6;
    using Vector6                  = std::array<double, n_basis>;
    using Matrix6                  = Eigen::Matrix<double, n_basis, n_basis>;
    using Column6                  = Eigen::Matrix<double, n_basis, 1>;

    /// Evaluation points per work block: fixed, so that the partition of the
    /// work (and so the result) does not depend on the number of threads.
    constexpr std::size_t block_size = 64;

    std::string point_string(const Point2 &x)
    {
      std::ostringstream s;
      s.precision(17);
      s << "(" << x.x << ", " << x.y << ")";
      return s.str();
    }


    /// The scaled quadratic basis at offset (X, Y).
    Vector6 basis(const double X, const double Y) { return {{1., X, Y, X * X, X * Y, Y * Y}}; }

    /// Distance from @p x to the segment [a, b].
    double distance_to_segment(const Point2 &x, const Segment2 &segment)
    {
      const Point2 ab     = segment.b - segment.a;
      const double length = ab.norm_square();
      double       t      = length > 0. ? dot(x - segment.a, ab) / length : 0.;
      t                   = std::clamp(t, 0., 1.);
      return (segment.a + ab * t - x).norm();
    }

    /// A uniform cell grid over the particles for radius queries.
    class CellGrid
    {
    public:
      CellGrid(const std::vector<Point2> &points, const double radius)
      {
        lower = upper = points.front();
        for (const Point2 &p : points)
          {
            lower.x = std::min(lower.x, p.x);
            lower.y = std::min(lower.y, p.y);
            upper.x = std::max(upper.x, p.x);
            upper.y = std::max(upper.y, p.y);
          }
        // Cells of R/2 (a 5 x 5 block covers the support), made larger if
        // that would give far more cells than points.
        cell_size          = 0.5 * radius;
        const double width = upper.x - lower.x, height = upper.y - lower.y;
        const double max_cells = 4. * static_cast<double>(points.size()) + 1024.;
        while ((width / cell_size + 1.) * (height / cell_size + 1.) > max_cells)
          cell_size *= 2.;
        n_x = static_cast<std::size_t>(width / cell_size) + 1;
        n_y = static_cast<std::size_t>(height / cell_size) + 1;

        cell_start.assign(n_x * n_y + 1, 0);
        std::vector<std::size_t> cell_of(points.size());
        for (std::size_t i = 0; i < points.size(); ++i)
          {
            cell_of[i] = cell_index(points[i]);
            ++cell_start[cell_of[i] + 1];
          }
        for (std::size_t c = 0; c < n_x * n_y; ++c)
          cell_start[c + 1] += cell_start[c];
        cell_points.resize(points.size());
        std::vector<std::size_t> fill(cell_start.begin(), cell_start.end() - 1);
        for (std::size_t i = 0; i < points.size(); ++i)
          cell_points[fill[cell_of[i]]++] = static_cast<unsigned int>(i);
      }

      /// Append to @p found the indices of the points within @p radius of x
      /// (strictly less), in increasing order. @p marks: a work array of
      /// (points.size() + 63) / 64 zero words, left zero.
      void query(const std::vector<Point2>  &points,
                 const Point2               &x,
                 const double                radius,
                 std::vector<unsigned int> &found,
                 std::vector<std::uint64_t> &marks) const
      {
        found.clear();
        const double r2 = radius * radius;
        const auto   range = [&](const double lo, const double hi, const std::size_t n,
                               const double origin, long &first, long &last) {
          // Clamp in floating point first: a far point must not overflow.
          const double top = static_cast<double>(n);
          first = static_cast<long>(std::clamp(std::floor((lo - origin) / cell_size), 0., top));
          last  = static_cast<long>(std::clamp(std::floor((hi - origin) / cell_size), -1., top - 1.));
        };
        long i0, i1, j0, j1;
        range(x.x - radius, x.x + radius, n_x, lower.x, i0, i1);
        range(x.y - radius, x.y + radius, n_y, lower.y, j0, j1);
        for (long j = j0; j <= j1; ++j)
          for (long i = i0; i <= i1; ++i)
            {
              const std::size_t c = static_cast<std::size_t>(j) * n_x + static_cast<std::size_t>(i);
              for (std::size_t k = cell_start[c]; k < cell_start[c + 1]; ++k)
                if ((points[cell_points[k]] - x).norm_square() < r2)
                  found.push_back(cell_points[k]);
            }
        // In increasing order: the indices (each found once) marked in a
        // bit set and read back word by word over their range (std::sort
        // here was a fifth of the MLS's time).
        if (found.empty())
          return;
        const auto [lowest, highest] = std::minmax_element(found.begin(), found.end());
        const std::size_t first = *lowest / 64, last = *highest / 64;
        for (const unsigned int i : found)
          marks[i / 64] |= std::uint64_t(1) << (i % 64);
        found.clear();
        for (std::size_t w = first; w <= last; ++w)
          {
            for (std::uint64_t bits = marks[w]; bits != 0; bits &= bits - 1)
              found.push_back(static_cast<unsigned int>(64 * w) +
                              static_cast<unsigned int>(__builtin_ctzll(bits)));
            marks[w] = 0;
          }
      }

    private:
      std::size_t cell_index(const Point2 &p) const
      {
        const auto i = std::min(static_cast<std::size_t>((p.x - lower.x) / cell_size), n_x - 1);
        const auto j = std::min(static_cast<std::size_t>((p.y - lower.y) / cell_size), n_y - 1);
        return j * n_x + i;
      }

      Point2                    lower, upper;
      double                    cell_size = 1.;
      std::size_t               n_x = 1, n_y = 1;
      std::vector<std::size_t>  cell_start;
      std::vector<unsigned int> cell_points;
    };

    /// One neighbour of an evaluation point: weight, its gradient, basis.
    struct Neighbour
    {
      unsigned int particle;
      double       weight, weight_x, weight_y;
      Vector6      p;
    };

    /// A crack segment near the current evaluation point.
    struct NearSegment
    {
      std::size_t crack;
      Segment2    segment;
    };

    /// Scratch space of one work block, reused for each of its points.
    struct Scratch
    {
      std::vector<unsigned int>  candidates;
      std::vector<std::uint64_t> marks; ///< CellGrid::query's bit set
      std::vector<NearSegment>  near_segments;
      std::vector<Neighbour>    neighbours;
    };

    /// Output rows of one work block, plus the first error met there.
    struct BlockResult
    {
      std::vector<std::size_t>  row_length;
      std::vector<unsigned int> particle;
      std::vector<double>       value, dx, dy;
      std::size_t               failed_point = std::numeric_limits<std::size_t>::max();
      std::string               message;
    };

    /**
     * The weight of particle @p node seen from @p x, or false when it is
     * hidden or out of the support. Fills distance gradient into @p grad_d.
     */
    bool distance_to_node(const Point2                   &x,
                          const Point2                   &node,
                          const std::vector<NearSegment> &near_segments,
                          const std::vector<MlsCrack>    &cracks,
                          const MlsOptions               &options,
                          double                         &distance,
                          Point2                         &grad_d)
    {
      const Point2 offset = x - node;
      const double s0     = offset.norm();
      if (s0 == 0.)
        {
          distance = 0.;
          grad_d   = {0., 0.};
          return true;
        }
      constexpr std::size_t none    = std::numeric_limits<std::size_t>::max();
      std::size_t           crossed = none;
      for (const NearSegment &near : near_segments)
        {
          if (!geometry::crack_separates(node, x, near.segment.a, near.segment.b))
            continue;
          if (crossed != none && crossed != near.crack)
            return false; // crosses two different cracks: hidden
          crossed = near.crack;
        }
      if (crossed == none)
        {
          distance = s0;
          grad_d   = offset * (1. / s0);
          return true;
        }
      if (!options.diffraction || cracks[crossed].tips.empty())
        return false;
      // The tip giving the shortest bent path s1 + s2 (so the smallest
      // diffracted distance; first tip on ties).
      const Point2 *tip         = nullptr;
      double        best_length = std::numeric_limits<double>::infinity();
      for (const Point2 &t : cracks[crossed].tips)
        {
          const double length = (node - t).norm() + (x - t).norm();
          if (length < best_length)
            {
              best_length = length;
              tip         = &t;
            }
        }
      distance = diffracted_distance(x, node, *tip, options.diffraction_lambda, grad_d);
      return true;
    }

    /// Shape functions of one evaluation point, appended to @p out.
    /// Returns false (with a message) when the point is rejected.
    bool point_shape_functions(const std::vector<Point2>   &particles,
                               const CellGrid              &grid,
                               const Point2                &x,
                               const std::vector<MlsCrack> &cracks,
                               const MlsOptions            &options,
                               Scratch                     &scratch,
                               BlockResult                 &out,
                               std::string                 &message)
    {
      const double R = options.support_radius;
      const double h = R; // basis scale
      scratch.marks.resize((particles.size() + 63) / 64); // (zero when new; left zero)
      grid.query(particles, x, R, scratch.candidates, scratch.marks);

      scratch.near_segments.clear();
      for (std::size_t c = 0; c < cracks.size(); ++c)
        for (const Segment2 &segment : cracks[c].segments)
          // A segment that separates x from a node within R meets [x, x_I], so
          // lies closer than R; the margin covers the round-off of the distance.
          if (distance_to_segment(x, segment) < R * (1. + 1e-9))
            scratch.near_segments.push_back({c, segment});

      scratch.neighbours.clear();
      for (const unsigned int j : scratch.candidates)
        {
          double distance;
          Point2 grad_d;
          if (!distance_to_node(x, particles[j], scratch.near_segments, cracks, options, distance,
                                grad_d))
            continue;
          const double s = 2. * distance / R;
          double       dw_ds;
          const double w = cubic_spline_weight(s, dw_ds);
          if (!(w > 0.))
            continue;
          const double scale = dw_ds * 2. / R;
          const Point2 offset = (particles[j] - x) * (1. / h);
          scratch.neighbours.push_back(
            {j, w, scale * grad_d.x, scale * grad_d.y, basis(offset.x, offset.y)});
        }

      if (scratch.neighbours.size() < n_basis)
        {
          message = "MLS: only " + std::to_string(scratch.neighbours.size()) +
                    " particles with a nonzero weight at the point " + point_string(x) +
                    " (at least 6 needed for the quadratic basis); increase the support radius "
                    "or check that the point lies inside the particle cloud";
          return false;
        }

      // Moment matrix and its derivatives (symmetric; full storage, so the
      // same in row- and column-major order).
      // The upper triangles' 21 entries are summed side by side (padded to
      // 24, a whole number of vectors), so that the sums stay in vector
      // registers; they were stored and loaded at every neighbour. Each
      // entry's terms are added in neighbour order, as before.
      constexpr unsigned int n_upper = n_basis * (n_basis + 1) / 2, n_packed = 24;
      constexpr auto         upper   = [] {
        std::array<std::array<unsigned int, 2>, n_packed> rc{};
        unsigned int                                      k = 0;
        for (unsigned int r = 0; r < n_basis; ++r)
          for (unsigned int c = r; c < n_basis; ++c)
            rc[k++] = {{r, c}};
        return rc; // (the padding: entry (0, 0) again, never read)
      }();
      std::array<double, n_packed> m{}, m_x{}, m_y{};
      for (const Neighbour &n : scratch.neighbours)
        {
          std::array<double, n_packed> pp;
          for (unsigned int k = 0; k < n_packed; ++k)
            pp[k] = n.p[upper[k][0]] * n.p[upper[k][1]];
          for (unsigned int k = 0; k < n_packed; ++k)
            {
              m[k] += n.weight * pp[k];
              m_x[k] += n.weight_x * pp[k];
              m_y[k] += n.weight_y * pp[k];
            }
        }
      std::array<double, n_basis * n_basis> a, a_x, a_y;
      for (unsigned int k = 0; k < n_upper; ++k)
        {
          const unsigned int r = upper[k][0], c = upper[k][1];
          a[r * n_basis + c] = a[c * n_basis + r] = m[k];
          a_x[r * n_basis + c] = a_x[c * n_basis + r] = m_x[k];
          a_y[r * n_basis + c] = a_y[c * n_basis + r] = m_y[k];
        }
      const Eigen::Map<const Matrix6> A(a.data()), A_x(a_x.data()), A_y(a_y.data());

      // Cholesky A = L L^T; it fails on a pivot that is not positive (A
      // singular or indefinite). rcond() estimates the reciprocal 1-norm
      // condition number 1/(|A|_1 |A^-1|_1) as LAPACK does (|A^-1|_1 by
      // Hager and Higham's method, from a few solves with the factors); a
      // NaN in A gives a NaN estimate, rejected too.
      const Eigen::LLT<Matrix6> cholesky(A);
      const bool   ok = cholesky.info() == Eigen::Success;
      const double reciprocal_condition = ok ? cholesky.rcond() : 0.;
      if (!ok || !std::isfinite(reciprocal_condition) ||
          reciprocal_condition < options.min_reciprocal_condition)
        {
          std::ostringstream s;
          s << "MLS: singular or ill-conditioned moment matrix at the point " << point_string(x)
            << " (" << scratch.neighbours.size() << " neighbours, reciprocal condition "
            << (std::isfinite(reciprocal_condition) ? reciprocal_condition : 0.) << " < "
            << options.min_reciprocal_condition
            << "); the neighbours are too few or nearly collinear: increase the support radius";
          message = s.str();
          return false;
        }

      // gamma = A^-1 e_0; gamma_,k = A^-1 (p_,k - A_,k gamma), p_,x = e_1/h,
      // p_,y = e_2/h: three solves with the factors.
      const Column6 gamma = cholesky.solve(Column6::Unit(0));
      Eigen::Matrix<double, n_basis, 2> rhs;
      rhs.col(0) = Column6::Unit(1) * (1. / h) - A_x * gamma;
      rhs.col(1) = Column6::Unit(2) * (1. / h) - A_y * gamma;
      const Eigen::Matrix<double, n_basis, 2> gamma_xy = cholesky.solve(rhs);
      const Column6 gamma_x = gamma_xy.col(0), gamma_y = gamma_xy.col(1);

      for (const Neighbour &n : scratch.neighbours)
        {
          double gp = 0., gxp = 0., gyp = 0.;
          for (unsigned int r = 0; r < n_basis; ++r)
            {
              gp += gamma[r] * n.p[r];
              gxp += gamma_x[r] * n.p[r];
              gyp += gamma_y[r] * n.p[r];
            }
          out.particle.push_back(n.particle);
          out.value.push_back(n.weight * gp);
          out.dx.push_back(n.weight * gxp + n.weight_x * gp);
          out.dy.push_back(n.weight * gyp + n.weight_y * gp);
        }
      out.row_length.push_back(scratch.neighbours.size());
      return true;
    }

    void check_sizes(const ShapeFunctions &shape_functions, const std::size_t n_values,
                     const char *what)
    {
      require(n_values == shape_functions.n_particles,
              std::string("MLS interpolation of ") + what + ": " + std::to_string(n_values) +
                " nodal values given for " + std::to_string(shape_functions.n_particles) +
                " particles");
    }
  } // namespace

  double cubic_spline_weight(const double s, double &derivative)
  {
    if (s < 1.)
      {
        derivative = -3. * s + 2.25 * s * s;
        return 1. - 1.5 * s * s + 0.75 * s * s * s;
      }
    if (s < 2.)
      {
        const double t = 2. - s;
        derivative     = -0.75 * t * t;
        return 0.25 * t * t * t;
      }
    derivative = 0.;
    return 0.;
  }

  double diffracted_distance(const Point2 &x, const Point2 &node, const Point2 &tip,
                             const double lambda, Point2 &gradient)
  {
    const Point2 to_node = x - node, to_tip = x - tip;
    const double s0 = to_node.norm(), s1 = (node - tip).norm(), s2 = to_tip.norm();
    const double ratio          = (s1 + s2) / s0;
    const double ratio_power    = std::pow(ratio, lambda);
    const Point2 unit_tip       = s2 > 0. ? to_tip * (1. / s2) : Point2{0., 0.};
    const Point2 unit_node      = to_node * (1. / s0);
    gradient = unit_tip * (lambda * ratio_power / ratio) + unit_node * ((1. - lambda) * ratio_power);
    return ratio_power * s0;
  }

  ShapeFunctions mls_shape_functions(const std::vector<Point2>  &particles,
                                     const std::vector<Point2>  &evaluation_points,
                                     const std::vector<MlsCrack> &cracks,
                                     const MlsOptions           &options)
  {
    require(std::isfinite(options.support_radius) && options.support_radius > 0.,
            "MLS: the support radius must be positive and finite (got " +
              std::to_string(options.support_radius) + ")");
    require(std::isfinite(options.diffraction_lambda) && options.diffraction_lambda > 0.,
            "MLS: the diffraction exponent lambda must be positive (got " +
              std::to_string(options.diffraction_lambda) + ")");
    require(options.min_reciprocal_condition >= 0. && options.min_reciprocal_condition < 1.,
            "MLS: the minimum reciprocal condition number must lie in [0, 1)");
    require(particles.size() >= n_basis,
            "MLS: " + std::to_string(particles.size()) +
              " particles given; the quadratic basis needs at least 6");
    require(particles.size() < std::numeric_limits<unsigned int>::max(),
            "MLS: too many particles for 32-bit indices");
    // (the messages are built only for a point that fails: formatting one
    // for every point was a third of a running tip's rebuild)
    const auto finite = [](const Point2 &p) { return std::isfinite(p.x) && std::isfinite(p.y); };
    for (const Point2 &p : particles)
      if (!finite(p))
        throw Error("MLS: a particle has a non-finite position " + point_string(p));
    for (const Point2 &p : evaluation_points)
      if (!finite(p))
        throw Error("MLS: an evaluation point is not finite: " + point_string(p));
    for (const MlsCrack &crack : cracks)
      {
        for (const Segment2 &s : crack.segments)
          require(finite(s.a) && finite(s.b), "MLS: a crack segment has a non-finite end");
        for (const Point2 &t : crack.tips)
          if (!finite(t))
            throw Error("MLS: a crack tip is not finite: " + point_string(t));
      }

    const CellGrid    grid(particles, options.support_radius);
    const std::size_t n_points = evaluation_points.size();
    const std::size_t n_blocks = (n_points + block_size - 1) / block_size;
    std::vector<BlockResult> blocks(n_blocks);

    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n_blocks), [&](const auto &range) {
      Scratch scratch;
      for (std::size_t b = range.begin(); b != range.end(); ++b)
        {
          BlockResult      &out   = blocks[b];
          const std::size_t first = b * block_size;
          const std::size_t last  = std::min(first + block_size, n_points);
          out.row_length.reserve(last - first);
          for (std::size_t i = first; i < last; ++i)
            if (!point_shape_functions(particles, grid, evaluation_points[i], cracks, options,
                                       scratch, out, out.message))
              {
                out.failed_point = i;
                break;
              }
        }
    });

    // Report the failing point of lowest index, so the message does not
    // depend on the scheduling.
    for (const BlockResult &block : blocks)
      if (block.failed_point != std::numeric_limits<std::size_t>::max())
        throw Error(block.message);

    ShapeFunctions result;
    result.n_particles = particles.size();
    result.offsets.assign(n_points + 1, 0);
    std::size_t n_entries = 0, row = 0;
    for (const BlockResult &block : blocks)
      for (const std::size_t length : block.row_length)
        {
          n_entries += length;
          result.offsets[++row] = n_entries;
        }
    result.particle.reserve(n_entries);
    result.value.reserve(n_entries);
    result.dx.reserve(n_entries);
    result.dy.reserve(n_entries);
    for (const BlockResult &block : blocks)
      {
        result.particle.insert(result.particle.end(), block.particle.begin(), block.particle.end());
        result.value.insert(result.value.end(), block.value.begin(), block.value.end());
        result.dx.insert(result.dx.end(), block.dx.begin(), block.dx.end());
        result.dy.insert(result.dy.end(), block.dy.begin(), block.dy.end());
      }
    return result;
  }

  void interpolate_scalar(const ShapeFunctions &shape_functions,
                          const std::vector<double> &nodal_values, std::vector<double> &values)
  {
    check_sizes(shape_functions, nodal_values.size(), "a scalar field");
    const std::size_t n = shape_functions.n_points();
    values.resize(n);
    for (std::size_t i = 0; i < n; ++i)
      {
        double v = 0.;
        for (std::size_t k = shape_functions.offsets[i]; k < shape_functions.offsets[i + 1]; ++k)
          v += shape_functions.value[k] * nodal_values[shape_functions.particle[k]];
        values[i] = v;
      }
  }

  void interpolate_scalar_gradient(const ShapeFunctions &shape_functions,
                                   const std::vector<double> &nodal_values,
                                   std::vector<Point2> &gradients)
  {
    check_sizes(shape_functions, nodal_values.size(), "a scalar field gradient");
    const std::size_t n = shape_functions.n_points();
    gradients.resize(n);
    for (std::size_t i = 0; i < n; ++i)
      {
        Point2 g{0., 0.};
        for (std::size_t k = shape_functions.offsets[i]; k < shape_functions.offsets[i + 1]; ++k)
          {
            const double u = nodal_values[shape_functions.particle[k]];
            g.x += shape_functions.dx[k] * u;
            g.y += shape_functions.dy[k] * u;
          }
        gradients[i] = g;
      }
  }

  void interpolate_vector(const ShapeFunctions &shape_functions,
                          const std::vector<Point2> &nodal_values, std::vector<Point2> &values)
  {
    check_sizes(shape_functions, nodal_values.size(), "a vector field");
    const std::size_t n = shape_functions.n_points();
    values.resize(n);
    for (std::size_t i = 0; i < n; ++i)
      {
        Point2 v{0., 0.};
        for (std::size_t k = shape_functions.offsets[i]; k < shape_functions.offsets[i + 1]; ++k)
          v = v + nodal_values[shape_functions.particle[k]] * shape_functions.value[k];
        values[i] = v;
      }
  }

  void interpolate_vector_gradient(const ShapeFunctions &shape_functions,
                                   const std::vector<Point2> &nodal_values,
                                   std::vector<Tensor2> &gradients)
  {
    check_sizes(shape_functions, nodal_values.size(), "a vector field gradient");
    const std::size_t n = shape_functions.n_points();
    gradients.resize(n);
    for (std::size_t i = 0; i < n; ++i)
      {
        Tensor2 g{};
        for (std::size_t k = shape_functions.offsets[i]; k < shape_functions.offsets[i + 1]; ++k)
          {
            const Point2 &u = nodal_values[shape_functions.particle[k]];
            g[0] += u.x * shape_functions.dx[k];
            g[1] += u.x * shape_functions.dy[k];
            g[2] += u.y * shape_functions.dx[k];
            g[3] += u.y * shape_functions.dy[k];
          }
        gradients[i] = g;
      }
  }

  void interpolate_tensor(const ShapeFunctions &shape_functions,
                          const std::vector<Tensor2> &nodal_values, std::vector<Tensor2> &values)
  {
    check_sizes(shape_functions, nodal_values.size(), "a tensor field");
    const std::size_t n = shape_functions.n_points();
    values.resize(n);
    for (std::size_t i = 0; i < n; ++i)
      {
        Tensor2 v{};
        for (std::size_t k = shape_functions.offsets[i]; k < shape_functions.offsets[i + 1]; ++k)
          {
            const Tensor2 &t   = nodal_values[shape_functions.particle[k]];
            const double   phi = shape_functions.value[k];
            for (unsigned int c = 0; c < 4; ++c)
              v[c] += phi * t[c];
          }
        values[i] = v;
      }
  }
} // namespace peridsif::meshfree
