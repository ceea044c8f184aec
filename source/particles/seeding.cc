#include <peridsif/base/exceptions.h>
#include <peridsif/geometry/domain.h>
#include <peridsif/particles/domain_locator.h>
#include <peridsif/particles/seeding.h>
#include <peridsif/particles/voronoi.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <sstream>
#include <string>

namespace peridsif::particles
{
  namespace
  {
    /// Uniform in [-1, 1) from the top 53 bits of one engine output: the
    /// same on every platform (std::uniform_real_distribution is not).
    double draw_symmetric_unit(std::mt19937_64 &engine)
    {
      const std::uint64_t bits = engine() >> 11;                // 53 random bits
      return 2. * (static_cast<double>(bits) * 0x1.0p-53) - 1.; // exact in double
    }

    std::string to_string_precise(const double value)
    {
      std::ostringstream out;
      out.precision(6);
      out << value;
      return out.str();
    }
  } // namespace

  std::vector<Point2> seed_positions(const geometry::Domain &domain, const SeedOptions &options)
  {
    require(std::isfinite(options.spacing) && options.spacing > 0.,
            "Particle spacing must be positive and finite (got " +
                to_string_precise(options.spacing) + " m)");
    const DomainLocator locator(domain, 4. * options.spacing);
    return seed_positions(locator, options);
  }

  Lattice lattice_of(const DomainLocator &locator, const SeedOptions &options)
  {
    const double d = options.spacing;
    require(std::isfinite(d) && d > 0.,
            "Particle spacing must be positive and finite (got " + to_string_precise(d) + " m)");
    require(options.arrangement == Arrangement::regular ||
                options.arrangement == Arrangement::irregular,
            "Unknown particle arrangement");
    const double beta = options.irregularity;
    require(std::isfinite(beta) && beta >= 0. && beta < 0.5,
            "Irregularity beta_irr must lie in [0, 0.5) (got " + to_string_precise(beta) + ")");

    const auto [lower, upper] = locator.bounding_box();
    const double n_x_real     = std::ceil((upper.x - lower.x) / d);
    const double n_y_real     = std::ceil((upper.y - lower.y) / d);
    require(n_x_real * n_y_real <= 2.e8, "Particle spacing " + to_string_precise(d) +
                                             " m is too small for the domain: the "
                                             "lattice would have " +
                                             to_string_precise(n_x_real * n_y_real) +
                                             " points (at most 2e8)");
    Lattice lattice;
    lattice.lower   = lower;
    lattice.spacing = d;
    lattice.n_x     = std::max(1L, static_cast<long>(n_x_real));
    lattice.n_y     = std::max(1L, static_cast<long>(n_y_real));
    return lattice;
  }

  std::vector<Point2> lattice_points(const DomainLocator &locator, const Lattice &lattice,
                                     const long row_begin, const long row_end)
  {
    // Regular lattice, row-major, cell centres inside the closed domain.
    // Every row computes x the same way, so lattice squares are exact
    // rectangles in floating point (which voronoi_volumes relies on to detect
    // the cocircular points).
    const double        d = lattice.spacing;
    std::vector<Point2> positions;
    for (long j = std::max(0L, row_begin); j < std::min(lattice.n_y, row_end); ++j)
      {
        const double y = lattice.lower.y + (static_cast<double>(j) + 0.5) * d;
        for (long i = 0; i < lattice.n_x; ++i)
          {
            const Point2 p{lattice.lower.x + (static_cast<double>(i) + 0.5) * d, y};
            if (locator.contains(p))
              positions.push_back(p);
          }
      }
    return positions;
  }

  std::uint64_t perturb(std::vector<Point2> &positions, const DomainLocator &locator,
                        const SeedOptions &options, const std::uint64_t draws_before)
  {
    if (options.arrangement != Arrangement::irregular)
      return draws_before;
    std::mt19937_64 engine(options.seed);
    engine.discard(draws_before);
    std::uint64_t draws        = draws_before;
    const double  amplitude    = options.spacing * options.irregularity;
    const int     max_attempts = 16;
    for (Point2 &p : positions)
      for (int attempt = 0; attempt < max_attempts; ++attempt)
        {
          const double r_x = draw_symmetric_unit(engine);
          const double r_y = draw_symmetric_unit(engine);
          draws += 2;
          const Point2 moved{p.x + amplitude * r_x, p.y + amplitude * r_y};
          if (locator.contains(moved))
            {
              p = moved;
              break;
            }
          // else: draw again; after max_attempts keep the lattice point.
        }
    return draws;
  }

  std::vector<Point2> seed_positions(const DomainLocator &locator, const SeedOptions &options)
  {
    const Lattice       lattice   = lattice_of(locator, options);
    std::vector<Point2> positions = lattice_points(locator, lattice, 0, lattice.n_y);
    require(!positions.empty(),
            "Particle spacing " + to_string_precise(options.spacing) +
                " m is too large for the domain: no lattice point lies inside it");
    perturb(positions, locator, options, 0);
    return positions;
  }

  ParticleSet seed_particles(const geometry::Domain &domain, const SeedOptions &options)
  {
    require(std::isfinite(options.spacing) && options.spacing > 0.,
            "Particle spacing must be positive and finite (got " +
                to_string_precise(options.spacing) + " m)");
    const double d = options.spacing;
    // Tiles of four spacings: containment and clipping stay local.
    const DomainLocator       locator(domain, 4. * d);
    const std::vector<Point2> positions = seed_positions(locator, options);
    // a regular lattice's cells away from the edges are its squares
    const std::vector<double> volumes =
      options.arrangement == Arrangement::regular ?
        lattice_voronoi_volumes(positions, locator, positions.size(), lattice_of(locator, options)) :
        voronoi_volumes(positions, locator);

    ParticleSet particles;
    particles.spacing = d;
    particles.reserve(positions.size());
    for (std::size_t i = 0; i < positions.size(); ++i)
      particles.add_owned_particle(positions[i], volumes[i], i);
    return particles;
  }
} // namespace peridsif::particles
