#include <peridsif/base/exceptions.h>
#include <peridsif/dynamics/boundary_conditions.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

namespace peridsif::dynamics
{
  double distance_to_segments(const Point2 &p, const std::vector<Segment2> &segments)
  {
    double best = std::numeric_limits<double>::max();
    for (const auto &s : segments)
      best = std::min(best, geometry::distance_to_segment(p, s));
    return best;
  }

  double VelocityHistory::factor(const double t) const
  {
    if (t <= 0.)
      return 0.;
    return ramp_time > 0. ? std::min(1., t / ramp_time) : 1.;
  }

  double VelocityHistory::integral(const double t) const
  {
    if (t <= 0.)
      return 0.;
    if (ramp_time > 0.)
      return t < ramp_time ? 0.5 * t * t / ramp_time : t - 0.5 * ramp_time;
    return t;
  }

  double VelocityHistory::rate(const double t) const
  {
    return ramp_time > 0. && t >= 0. && t < ramp_time ? 1. / ramp_time : 0.;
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

    /// The particles beside the named edge (geometry::beside_segment of one
    /// of its segments).
    std::vector<std::size_t> strip(const std::vector<Segment2> &segments,
                                   const std::vector<double>   &positions,
                                   const double                 thickness)
    {
      std::vector<std::size_t> result;
      for (const auto i : layer(segments, positions, thickness))
        {
          const Point2 p{positions[2 * i], positions[2 * i + 1]};
          if (std::any_of(segments.begin(), segments.end(), [&](const Segment2 &s) {
                return geometry::beside_segment(p, s, thickness);
              }))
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
    // Driven edges, after the tractions and constraints: a driven component
    // that another edge's layer also fixes, loads or drives at another
    // velocity (at a corner) is refused rather than overridden.
    if (!loads.velocities.empty())
      {
        bc.driven.assign(2 * n, 0);
        bc.driven_velocity.assign(2 * n, 0.);
        bc.velocity_history.ramp_time =
          loads.velocity_time_function == "ramp" ? loads.velocity_ramp_time : 0.;
        for (const auto &v : loads.velocities)
          {
            const auto members = strip(domain.edge(v.edge, "Loads/Velocities"), positions,
                                       loads.constraint_layer * horizon);
            require(owned_members(members) > 0., "Loads/Velocities: the edge '" + v.edge +
                                                   "' has no particle in its constraint layer");
            double conflicts = 0.;
            for (const auto i : members)
              for (const unsigned int c : {0u, 1u})
                {
                  if (!(c == 0 ? v.drive_x : v.drive_y))
                    continue;
                  const std::size_t k        = 2 * i + c;
                  const double      velocity = c == 0 ? v.vx : v.vy;
                  const bool        clash =
                    bc.driven[k] ? bc.driven_velocity[k] != velocity :
                                   (bc.fixed[k] != 0 || bc.body_force[k] != 0.);
                  if (clash && i < n_owned)
                    conflicts += 1.;
                  bc.fixed[k]           = 1;
                  bc.driven[k]          = 1;
                  bc.driven_velocity[k] = velocity;
                }
            conflicts = total(conflicts);
            require(conflicts == 0.,
                    "Loads/Velocities: " + std::to_string(static_cast<std::size_t>(conflicts)) +
                      " driven component(s) of the edge '" + v.edge +
                      "' lie also in the layer of another edge that constrains, loads or drives "
                      "them otherwise (at a corner); reduce Loads/Constraint layer or change the "
                      "edges");
          }
        for (std::size_t i = 0; i < n_owned; ++i)
          bc.n_driven += (bc.driven[2 * i] || bc.driven[2 * i + 1]) ? 1 : 0;
        bc.n_driven = static_cast<std::size_t>(total(double(bc.n_driven)));
      }
    bc.n_loaded = std::count(loaded.begin(), loaded.begin() + n_owned, 1);
    for (std::size_t i = 0; i < n_owned; ++i)
      bc.n_constrained += (bc.fixed[2 * i] || bc.fixed[2 * i + 1]) ? 1 : 0;
    bc.n_loaded      = static_cast<std::size_t>(total(double(bc.n_loaded)));
    bc.n_constrained = static_cast<std::size_t>(total(double(bc.n_constrained)));
    return bc;
  }
} // namespace peridsif::dynamics
