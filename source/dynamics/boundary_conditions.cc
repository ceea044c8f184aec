#include <peridsif/base/exceptions.h>
#include <peridsif/dynamics/boundary_conditions.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace peridsif::dynamics
{
  double distance_to_segments(const Point2 &p, const std::vector<Segment2> &segments)
  {
    double best = std::numeric_limits<double>::max();
    for (const auto &s : segments)
      {
        const Point2 ab = s.b - s.a;
        const double l2 = ab.norm_square();
        const double t  = l2 > 0. ? std::clamp(dot(p - s.a, ab) / l2, 0., 1.) : 0.;
        best            = std::min(best, (p - (s.a + ab * t)).norm());
      }
    return best;
  }

  namespace
  {
    double length(const std::vector<Segment2> &segments)
    {
      double l = 0.;
      for (const auto &s : segments)
        l += (s.b - s.a).norm();
      return l;
    }

    /// Particles within @p thickness of the named edge, by bounding-box prefilter.
    std::vector<std::size_t> layer(const std::vector<Segment2> &segments,
                                   const std::vector<double>   &positions,
                                   const double                 thickness)
    {
      double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
      for (const auto &s : segments)
        {
          x0 = std::min({x0, s.a.x, s.b.x});
          x1 = std::max({x1, s.a.x, s.b.x});
          y0 = std::min({y0, s.a.y, s.b.y});
          y1 = std::max({y1, s.a.y, s.b.y});
        }
      std::vector<std::size_t> result;
      const std::size_t        n = positions.size() / 2;
      for (std::size_t i = 0; i < n; ++i)
        {
          const Point2 p{positions[2 * i], positions[2 * i + 1]};
          if (p.x < x0 - thickness || p.x > x1 + thickness || p.y < y0 - thickness ||
              p.y > y1 + thickness)
            continue;
          if (distance_to_segments(p, segments) < thickness)
            result.push_back(i);
        }
      return result;
    }
  } // namespace

  BoundaryConditions make_boundary_conditions(const geometry::Domain    &domain,
                                              const std::vector<double> &positions,
                                              const std::vector<double> &volumes,
                                              const double               spacing,
                                              const double               horizon,
                                              const parameters::Loads   &loads,
                                              const Distribution        *distribution)
  {
    const std::size_t  n = positions.size() / 2;
    const std::size_t  n_owned = distribution ? distribution->owned(n) : n;
    // counts and sums over the owned particles of every process
    const auto total = [&](const double local) {
      return distribution ? distribution->sum_of(local) : local;
    };
    const auto owned_members = [&](const std::vector<std::size_t> &members) {
      return total(double(std::count_if(members.begin(), members.end(),
                                        [&](const std::size_t i) { return i < n_owned; })));
    };
    BoundaryConditions bc;
    bc.body_force.assign(2 * n, 0.);
    bc.fixed.assign(2 * n, 0);
    std::vector<std::uint8_t> loaded(n, 0);
    for (const auto &t : loads.tractions)
      {
        const auto &segments = domain.edge(t.edge, "Loads/Tractions");
        const auto  members  = layer(segments, positions, spacing);
        require(owned_members(members) > 0., "Loads/Tractions: the edge '" + t.edge +
                                               "' has no particle within one spacing of it");
        double layer_volume = 0.;
        for (const auto i : members)
          if (i < n_owned)
            layer_volume += volumes[i];
        layer_volume = total(layer_volume);
        const double L = length(segments);
        for (const auto i : members)
          {
            bc.body_force[2 * i] += t.tx * L / layer_volume;
            bc.body_force[2 * i + 1] += t.ty * L / layer_volume;
            loaded[i] = 1;
          }
      }
    auto constrain = [&](const std::vector<std::string> &edges, const bool fix_x,
                         const bool fix_y, const char *entry) {
      for (const auto &name : edges)
        {
          const auto members =
            layer(domain.edge(name, std::string("Loads/") + entry), positions,
                  loads.constraint_layer * horizon);
          require(owned_members(members) > 0., std::string("Loads/") + entry + ": the edge '" +
                                                 name + "' has no particle in its constraint layer");
          for (const auto i : members)
            {
              if (fix_x)
                bc.fixed[2 * i] = 1;
              if (fix_y)
                bc.fixed[2 * i + 1] = 1;
            }
        }
    };
    constrain(loads.clamped_edges, true, true, "Clamped edges");
    constrain(loads.fixed_x_edges, true, false, "Fixed x edges");
    constrain(loads.fixed_y_edges, false, true, "Fixed y edges");
    bc.n_loaded = std::count(loaded.begin(), loaded.begin() + n_owned, 1);
    for (std::size_t i = 0; i < n_owned; ++i)
      bc.n_constrained += (bc.fixed[2 * i] || bc.fixed[2 * i + 1]) ? 1 : 0;
    bc.n_loaded      = static_cast<std::size_t>(total(double(bc.n_loaded)));
    bc.n_constrained = static_cast<std::size_t>(total(double(bc.n_constrained)));
    return bc;
  }
} // namespace peridsif::dynamics
