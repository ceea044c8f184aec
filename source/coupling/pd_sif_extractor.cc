#include <peridsif/base/exceptions.h>
#include <peridsif/coupling/pd_sif_extractor.h>
#include <peridsif/fracture/analytic.h>
#include <peridsif/fracture/integration_grid.h>
#include <peridsif/meshfree/mls.h>
#include <peridsif/parallel/communication.h>
#include <peridsif/solver/pd_solver.h>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <limits>
#include <sstream>

namespace peridsif::coupling
{
  namespace
  {
    std::string point_text(const Point2 &p)
    {
      std::ostringstream text;
      text << std::setprecision(6) << "(" << p.x << ", " << p.y << ")";
      return text.str();
    }

    /// Whether @p p lies exactly on one of @p segments (exact orientation test).
    bool on_segments(const Point2 &p, const std::vector<Segment2> &segments)
    {
      for (const auto &s : segments)
        if (p.x >= std::min(s.a.x, s.b.x) && p.x <= std::max(s.a.x, s.b.x) &&
            p.y >= std::min(s.a.y, s.b.y) && p.y <= std::max(s.a.y, s.b.y) &&
            geometry::orientation(s.a, s.b, p) == 0)
          return true;
      return false;
    }

    /**
     * The particles among the first @p n at @p positions (interleaved) that
     * lie within @p reach of @p centre, in ascending order. A running tip's
     * samples are rebuilt at every output time, and this scan of the whole
     * plate was the rebuild's serial part: it runs over fixed chunks in
     * parallel (the list does not depend on the threads) and compares
     * squared distances.
     */
    std::vector<unsigned int> particles_within(const std::vector<double> &positions,
                                               const std::size_t n, const Point2 &centre,
                                               const double reach)
    {
      constexpr std::size_t                  chunk    = 16384;
      const std::size_t                      n_chunks = (n + chunk - 1) / chunk;
      std::vector<std::vector<unsigned int>> found(n_chunks);
      const double                           reach2 = reach * reach;
      tbb::parallel_for(std::size_t(0), n_chunks, [&](const std::size_t c) {
        for (std::size_t i = c * chunk; i < std::min(n, (c + 1) * chunk); ++i)
          {
            const double dx = positions[2 * i] - centre.x, dy = positions[2 * i + 1] - centre.y;
            if (dx * dx + dy * dy <= reach2)
              found[c].push_back(static_cast<unsigned int>(i));
          }
      });
      std::vector<unsigned int> all;
      for (const auto &list : found)
        all.insert(all.end(), list.begin(), list.end());
      return all;
    }

    fracture::PlaneCondition to_fracture(const PlaneCondition plane)
    {
      return plane == PlaneCondition::strain ? fracture::PlaneCondition::strain
                                             : fracture::PlaneCondition::stress;
    }
  } // namespace

  std::vector<fracture::TipFrame> tip_frames(const geometry::Domain &domain)
  {
    std::vector<fracture::TipFrame> frames;
    for (const auto &crack : domain.cracks)
      {
        require(crack.tip_directions.size() == crack.tips.size(),
                "crack '" + crack.name + "' has " + std::to_string(crack.tips.size()) +
                    " tips but " + std::to_string(crack.tip_directions.size()) + " tip directions");
        for (std::size_t k = 0; k < crack.tips.size(); ++k)
          frames.emplace_back(crack.tips[k], crack.tip_directions[k]);
      }
    return frames;
  }

  std::vector<std::string> check_q_domains(const geometry::Domain                &domain,
                                           const std::vector<fracture::TipFrame> &frames,
                                           const std::vector<fracture::QDomain>  &q_domains,
                                           const double horizon, const double spacing)
  {
    std::vector<std::string> warnings;
    for (std::size_t t = 0; t < frames.size(); ++t)
      {
        const auto       &frame = frames[t];
        const std::string where = " at tip " + std::to_string(t) + " " + point_text(frame.tip);
        require(domain.contains(frame.tip),
                "DSIF: the crack tip" + where + " lies outside the plate");
        for (const auto &q : q_domains)
          {
            q.validate();
            const std::string  name = "DSIF: q-domain '" + q.name + "'" + where;
            std::ostringstream message;
            message << std::setprecision(4);
            if (q.shape == fracture::QDomain::Shape::circle)
              {
                const double distance = domain.distance_to_boundary(frame.tip);
                if (distance < q.outer)
                  {
                    message << name << " leaves the plate: its outer radius " << q.outer
                            << " m exceeds the tip's distance to the boundary, " << distance
                            << " m; use a smaller domain";
                    throw Error(message.str());
                  }
                if (q.inner < horizon)
                  {
                    message << name << ": the inner radius r1 = " << q.inner
                            << " m is less than the horizon " << horizon
                            << " m, so the q-ramp samples the PD skin layer around the tip "
                               "(seed Sec. 3.3); K may be inaccurate";
                    warnings.push_back(message.str());
                    message.str("");
                  }
                if (spacing > 0. && q.outer - q.inner < 1.98 * spacing)
                  {
                    message << name << ": the ramp r2 - r1 = " << q.outer - q.inner
                            << " m is less than two particle spacings (" << spacing << " m)";
                    warnings.push_back(message.str());
                  }
              }
            else
              {
                const double w = 0.5 * q.outer, h = 0.5 * q.outer_height;
                const Point2 local[4] = {{-w, -h}, {w, -h}, {w, h}, {-w, h}};
                Point2       corner[4];
                for (int k = 0; k < 4; ++k)
                  corner[k] = frame.to_global(local[k]);
                bool leaves = false;
                for (int k = 0; k < 4; ++k)
                  leaves = leaves || !domain.contains(corner[k]);
                for (const auto &ring : domain.rings)
                  for (std::size_t v = 0; v < ring.size() && !leaves; ++v)
                    {
                      const Point2 &a = ring[v], &b = ring[(v + 1) % ring.size()];
                      const Point2  la = frame.to_local(a);
                      if (std::abs(la.x) < w && std::abs(la.y) < h)
                        leaves = true;
                      for (int k = 0; k < 4 && !leaves; ++k)
                        leaves = geometry::segments_intersect(corner[k], corner[(k + 1) % 4], a, b);
                    }
                if (leaves)
                  {
                    message << name << " leaves the plate: its outer rectangle " << q.outer << " x "
                            << q.outer_height << " m meets the boundary; use a smaller domain";
                    throw Error(message.str());
                  }
                const double half_inner = 0.5 * std::min(q.inner, q.inner_height);
                if (half_inner < horizon)
                  {
                    message << name << ": half the inner side, " << half_inner
                            << " m, is less than the horizon " << horizon
                            << " m, so the q-ramp samples the PD skin layer around the tip "
                               "(seed Sec. 3.3); K may be inaccurate";
                    warnings.push_back(message.str());
                    message.str("");
                  }
                const double ramp =
                    0.5 * std::min(q.outer - q.inner, q.outer_height - q.inner_height);
                if (spacing > 0. && ramp < 1.98 * spacing)
                  {
                    message << name << ": the ramp (outer - inner)/2 = " << ramp
                            << " m is less than two particle spacings (" << spacing << " m)";
                    warnings.push_back(message.str());
                  }
              }
          }
      }
    return warnings;
  }

  /// The precomputed samples of one tip and one q-domain.
  struct PdSifExtractor::Block
  {
    std::size_t               tip = 0;
    fracture::QDomain         q_domain;
    fracture::Samples         samples;
    std::vector<unsigned int> particle; // nodal integration: the particle of each sample
    std::vector<unsigned int> cloud;    // the particles of the MLS cloud
    meshfree::ShapeFunctions  shape;    // columns: particle indices of the whole set
  };

  PdSifExtractor::~PdSifExtractor()                          = default;
  PdSifExtractor::PdSifExtractor(PdSifExtractor &&) noexcept = default;

  PdSifExtractor::PdSifExtractor(const std::vector<double> &positions,
                                 const std::vector<double> &volumes, const geometry::Domain &domain,
                                 const fracture::ElasticConstants &material, const double density,
                                 const double horizon, const DsifParameters &parameters,
                                 const Share share, const bool print_warnings)
      : m_n_particles(volumes.size())
      , m_share(share)
      , m_material(material)
      , m_density(density)
      , m_parameters(parameters)
  {
    const auto start = std::chrono::steady_clock::now();
    require(m_n_particles > 0 && positions.size() == 2 * m_n_particles,
            "DSIF: the positions (2 per particle) and volumes do not match");
    require(density > 0., "DSIF: the density must be > 0");
    require(horizon > 0., "DSIF: the horizon must be > 0");
    require(!parameters.domains.empty(), "DSIF: no q-domain is given (DSIF/Domains)");
    require(parameters.mls_support > 0., "DSIF/MLS support must be > 0");
    require(share.n_parts >= 1 && share.part < share.n_parts, "DSIF: no such share of the samples");
    material.validate();
    m_horizon = horizon;

    m_frames = tip_frames(domain);
    require(!m_frames.empty(), "DSIF: the plate has no crack tip to extract K at");
    m_speeds.assign(m_frames.size(), 0.);

    // Nominal spacing from the median particle volume (for the ramp-width warning).
    std::vector<double> sorted(volumes);
    std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
    m_spacing  = std::sqrt(std::max(sorted[sorted.size() / 2], 0.));
    m_warnings = check_q_domains(domain, m_frames, parameters.domains, horizon, m_spacing);
    if (share.part == 0 && print_warnings)
      for (const auto &w : m_warnings)
        std::cerr << "warning: " << w << std::endl;

    m_positions = positions;
    m_volumes   = volumes;
    m_blocks.resize(m_frames.size() * parameters.domains.size());
    for (std::size_t t = 0; t < m_frames.size(); ++t)
      build_tip(t, domain);
    collect_stress_particles();
    m_setup_seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }

  void PdSifExtractor::build_tip(const std::size_t t, const geometry::Domain &domain)
  {
    std::vector<meshfree::MlsCrack> cracks;
    const auto                      crack_segments = domain.crack_segments();
    for (const auto &crack : domain.cracks)
      cracks.push_back({crack.segments(), crack.tips});
    meshfree::MlsOptions options;
    options.support_radius     = m_parameters.mls_support * m_horizon;
    options.diffraction        = m_parameters.diffraction;
    options.diffraction_lambda = m_parameters.diffraction_exponent;
    const double R             = options.support_radius;
    const auto  &positions     = m_positions;

    for (std::size_t k = 0; k < m_parameters.domains.size(); ++k)
      {
        const auto &q     = m_parameters.domains[k];
        const auto &frame = m_frames[t];
        Block       block;
        block.tip      = t;
        block.q_domain = q;
        // The MLS cloud: the particles that can reach a sample. A particle
        // on a crack line stays, at its own position: the crack rule
        // (geometry::crack_separates), shared by the bonds and the MLS,
        // puts it on the crack's left face in both.
        // (the margin covers the round-off of the squared distances)
        const double reach = q.support_radius() + R * (1. + 1e-9);
        std::vector<unsigned int> cloud_particle =
          particles_within(positions, m_n_particles, frame.tip, reach);
        std::vector<Point2> cloud(cloud_particle.size());
        for (std::size_t c = 0; c < cloud.size(); ++c)
          cloud[c] = {positions[2 * cloud_particle[c]], positions[2 * cloud_particle[c] + 1]};
        std::vector<Point2> points;
        auto               &s = block.samples;
        if (m_parameters.integration == DsifParameters::Integration::particles)
          for (std::size_t c = 0; c < cloud.size(); ++c)
            {
              if (!q.in_support(frame.to_local(cloud[c])))
                continue;
              points.push_back(cloud[c]);
              s.weight.push_back(m_volumes[cloud_particle[c]]);
              block.particle.push_back(cloud_particle[c]);
            }
        else
          {
            const auto grid = fracture::integration_grid(frame, q, m_parameters.grid_orders);
            for (std::size_t p = 0; p < grid.position.size(); ++p)
              if (!on_segments(grid.position[p], crack_segments))
                {
                  points.push_back(grid.position[p]);
                  s.weight.push_back(grid.weight[p]);
                }
          }
        require(!points.empty(), "DSIF: q-domain '" + q.name + "' at tip " + std::to_string(t) +
                                     " holds no particle");
        if (m_share.n_parts > 1) // this extractor's part of the samples
          {
            const std::size_t m = points.size(), n = m_share.n_parts;
            const std::size_t begin = m * m_share.part / n, end = m * (m_share.part + 1) / n;
            points.assign(points.begin() + begin, points.begin() + end);
            s.weight.assign(s.weight.begin() + begin, s.weight.begin() + end);
            if (!block.particle.empty())
              block.particle.assign(block.particle.begin() + begin, block.particle.begin() + end);
          }
        block.shape = meshfree::mls_shape_functions(cloud, points, cracks, options);
        for (auto &column : block.shape.particle)
          column = cloud_particle[column];
        block.shape.n_particles = m_n_particles;
        s.position              = points;
        s.resize(points.size(), true, false);
        block.cloud                                   = std::move(cloud_particle);
        m_blocks[t * m_parameters.domains.size() + k] = std::move(block);
      }
  }

  void PdSifExtractor::collect_stress_particles()
  {
    m_stress_particles.clear();
    for (const auto &block : m_blocks)
      {
        const auto &list = m_parameters.integration == DsifParameters::Integration::particles
                               ? block.particle
                               : block.cloud;
        m_stress_particles.insert(m_stress_particles.end(), list.begin(), list.end());
      }
    std::sort(m_stress_particles.begin(), m_stress_particles.end());
    m_stress_particles.erase(std::unique(m_stress_particles.begin(), m_stress_particles.end()),
                             m_stress_particles.end());
  }

  void PdSifExtractor::set_growth(std::shared_ptr<const growth::PrescribedGrowth> growth,
                                  const double                                    end_time)
  {
    m_growth = std::move(growth);
    if (!m_growth || !m_growth->active())
      return;
    growth::check_below_rayleigh_speed(m_growth->max_speed(),
                                       fracture::wave_speeds(m_material, m_density).rayleigh);
    // The q-domains along the way, at least every particle spacing of the
    // tips' advance (and 64 times), up to the end.
    double first = end_time, advance = 0.;
    for (const auto &path : m_growth->paths())
      {
        first   = std::min(first, path.time_at(0.));
        advance = std::max(advance, path.advance(end_time));
      }
    const geometry::Domain initial = m_growth->domain_at(0.);
    const int n = static_cast<int>(std::min(1e6, std::max(64., std::ceil(advance / m_spacing))));
    for (int k = 0; k <= n && first < end_time; ++k)
      {
        const double                    t      = first + (end_time - first) * k / n;
        const auto                      states = m_growth->tips_at(t);
        std::vector<fracture::TipFrame> frames;
        for (const auto &path : m_growth->paths())
          frames.emplace_back(states[path.tip()].position, states[path.tip()].direction);
        try
          {
            check_q_domains(initial, frames, m_parameters.domains, m_horizon, 0.);
          }
        catch (const Error &e)
          {
            std::ostringstream message;
            message << e.what() << " (a running tip reaches it at t = " << t << " s)";
            throw Error(message.str());
          }
      }
  }

  void PdSifExtractor::set_speeds(const std::vector<double> &speeds)
  {
    require(speeds.size() == m_frames.size(), "DSIF: one speed per tip expected");
    const double c_R = fracture::wave_speeds(m_material, m_density).rayleigh;
    for (const double v : speeds)
      require(std::isfinite(v) && v >= 0. && v < c_R,
              "DSIF: a tip speed must be >= 0 and below the Rayleigh speed");
    m_speeds = speeds;
  }

  void PdSifExtractor::move_tips(const double time)
  {
    if (!m_growth || !m_growth->active() || time == m_moved_to)
      return;
    const auto start                         = std::chrono::steady_clock::now();
    m_moved_to                               = time;
    const auto                        states = m_growth->tips_at(time);
    bool                              moved  = false;
    std::unique_ptr<geometry::Domain> domain;
    for (std::size_t t = 0; t < m_frames.size() && t < states.size(); ++t)
      {
        m_speeds[t] = states[t].speed;
        if (states[t].position == m_frames[t].tip)
          continue;
        if (!domain)
          domain = std::make_unique<geometry::Domain>(m_growth->domain_at(time));
        m_frames[t] = fracture::TipFrame(states[t].position, states[t].direction);
        build_tip(t, *domain);
        ++m_n_rebuilds;
        moved = true;
      }
    if (moved)
      collect_stress_particles();
    m_extraction_seconds +=
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }

  bool PdSifExtractor::needs_collapsed_stress() const
  {
    return m_parameters.stress == DsifParameters::StressSource::collapsed;
  }

  std::size_t PdSifExtractor::n_samples(const std::size_t tip, const std::size_t domain) const
  {
    const std::size_t k = tip * m_parameters.domains.size() + domain;
    require(tip < m_frames.size() && domain < m_parameters.domains.size(),
            "DSIF: no such tip or domain");
    return m_blocks[k].samples.size();
  }

  std::vector<SifRow> PdSifExtractor::extract(const double time, const std::vector<double> &u,
                                              const std::vector<double> &velocity,
                                              const std::vector<double> &acceleration,
                                              const std::vector<double> &collapsed_stress)
  {
    move_tips(time);
    const auto        start = std::chrono::steady_clock::now();
    const std::size_t n     = m_n_particles;
    require(u.size() == 2 * n, "DSIF: the displacement needs 2 values per particle");
    const bool dynamic = !acceleration.empty();
    require(!dynamic || acceleration.size() == 2 * n,
            "DSIF: the acceleration needs 2 values per particle (or none for a static field)");
    const bool collapsed = needs_collapsed_stress();
    require(!collapsed || collapsed_stress.size() == 4 * n,
            "DSIF: Stress = collapsed needs the collapsed stress, 4 values per particle");
    const bool   nodal = m_parameters.integration == DsifParameters::Integration::particles;
    const double norm =
        m_parameters.reference_stress * std::sqrt(M_PI * m_parameters.normalisation_length);

    std::vector<SifRow> rows;
    rows.reserve(m_blocks.size());
    for (auto &block : m_blocks)
      {
        auto             &s       = block.samples;
        const auto       &shape   = block.shape;
        const std::size_t m       = s.size();
        const double      speed   = m_speeds[block.tip];
        const bool        running = speed > 0.;
        require(!running || (dynamic && velocity.size() == 2 * n),
                "DSIF: a running tip needs the velocity and acceleration, 2 values per particle");
        if (dynamic)
          {
            s.acceleration.resize(m);
            s.density.assign(m, m_density);
          }
        else
          {
            s.acceleration.clear();
            s.density.clear();
          }
        s.velocity.resize(running ? m : 0);
        s.velocity_gradient.resize(running ? m : 0);
        // (each sample on its own: in parallel, the same sums as in order)
        const auto sample = [&](const std::size_t p) {
          // grad u = sum_I u_I (x) grad phi_I; sigma, a, v = sum_I phi_I (.)_I;
          // grad v = sum_I v_I (x) grad phi_I
          double g[4] = {0., 0., 0., 0.}, sigma[4] = {0., 0., 0., 0.}, a[2] = {0., 0.};
          double v[2] = {0., 0.}, gv[4] = {0., 0., 0., 0.};
          for (std::size_t e = shape.offsets[p]; e < shape.offsets[p + 1]; ++e)
            {
              const std::size_t I  = shape.particle[e];
              const double      ux = u[2 * I], uy = u[2 * I + 1];
              g[0] += ux * shape.dx[e];
              g[1] += ux * shape.dy[e];
              g[2] += uy * shape.dx[e];
              g[3] += uy * shape.dy[e];
              if (running)
                {
                  const double vx = velocity[2 * I], vy = velocity[2 * I + 1];
                  gv[0] += vx * shape.dx[e];
                  gv[1] += vx * shape.dy[e];
                  gv[2] += vy * shape.dx[e];
                  gv[3] += vy * shape.dy[e];
                  if (!nodal)
                    {
                      v[0] += shape.value[e] * vx;
                      v[1] += shape.value[e] * vy;
                    }
                }
              if (!nodal)
                {
                  const double phi = shape.value[e];
                  if (collapsed)
                    for (int k = 0; k < 4; ++k)
                      sigma[k] += phi * collapsed_stress[4 * I + k];
                  if (dynamic)
                    {
                      a[0] += phi * acceleration[2 * I];
                      a[1] += phi * acceleration[2 * I + 1];
                    }
                }
            }
          if (nodal)
            {
              const std::size_t i = block.particle[p];
              if (collapsed)
                for (int k = 0; k < 4; ++k)
                  sigma[k] = collapsed_stress[4 * i + k];
              if (dynamic)
                a[0] = acceleration[2 * i], a[1] = acceleration[2 * i + 1];
              if (running)
                v[0] = velocity[2 * i], v[1] = velocity[2 * i + 1];
            }
          s.displacement_gradient[p] = {{g[0], g[1], g[2], g[3]}};
          s.stress[p]                = collapsed ? Tensor2{{sigma[0], sigma[1], sigma[2], sigma[3]}}
                                                 : m_material.stress(s.displacement_gradient[p]);
          if (dynamic)
            s.acceleration[p] = {a[0], a[1]};
          if (running)
            {
              s.velocity[p]          = {v[0], v[1]};
              s.velocity_gradient[p] = {{gv[0], gv[1], gv[2], gv[3]}};
            }
        };
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, m, 128),
                          [&](const tbb::blocked_range<std::size_t> &range) {
                            for (std::size_t p = range.begin(); p != range.end(); ++p)
                              sample(p);
                          });
        const auto  &frame = m_frames[block.tip];
        const double exclusion =
            std::min(m_parameters.near_tip_exclusion * m_horizon, block.q_domain.inner_radius());
        // (a share without samples adds nothing)
        const auto K = m == 0 ? fracture::SifPair{0., 0.}
                       : running
                           ? fracture::interaction_integral(s, frame, block.q_domain, m_material,
                                                            nullptr, speed, m_density, exclusion)
                           : fracture::interaction_integral(s, frame, block.q_domain, m_material);
        SifRow     row;
        row.time      = time;
        row.tip       = static_cast<unsigned int>(block.tip);
        row.domain    = block.q_domain.name;
        row.K_I       = K.K_I;
        row.K_II      = K.K_II;
        row.K_I_norm  = K.K_I / norm;
        row.K_II_norm = K.K_II / norm;
        row.tip_x     = frame.tip.x;
        row.tip_y     = frame.tip.y;
        row.speed     = speed;
        rows.push_back(row);
      }
    m_extraction_seconds +=
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    ++m_n_extractions;
    return rows;
  }

  // ------------------------------------------------------------ SifCsvWriter
  const char *SifCsvWriter::header()
  {
    return "time,tip,domain,K_I,K_II,K_I_norm,K_II_norm,tip_x,tip_y,speed";
  }

  SifCsvWriter::SifCsvWriter(const std::string &file_name, const bool resume)
      : m_file_name(file_name)
  {
    if (resume)
      {
        require(std::filesystem::is_regular_file(file_name),
                "cannot restart: '" + file_name + "' is missing");
        m_stream.open(file_name, std::ios::out | std::ios::app);
        require(m_stream.good(), "cannot open '" + file_name + "' for writing");
        return;
      }
    m_stream.open(file_name, std::ios::out | std::ios::trunc);
    require(m_stream.good(), "cannot open '" + file_name + "' for writing");
    m_stream << header() << '\n';
    m_stream.flush();
  }

  std::uint64_t SifCsvWriter::size() const
  {
    return std::filesystem::file_size(m_file_name);
  }

  void SifCsvWriter::truncate(const std::uint64_t bytes)
  {
    m_stream.close();
    restart::cut_back(m_file_name, bytes);
    m_stream.open(m_file_name, std::ios::out | std::ios::app);
    require(m_stream.good(), "cannot open '" + m_file_name + "' for writing");
  }

  void SifCsvWriter::write(const std::vector<SifRow> &rows)
  {
    // the output times to 10 digits (they match the FEM's rows); K and the
    // tip to 17, every bit (so that runs can be compared to round-off)
    for (const auto &r : rows)
      m_stream << std::setprecision(10) << r.time << std::setprecision(17) << ',' << r.tip << ','
               << r.domain << ',' << r.K_I << ',' << r.K_II << ',' << r.K_I_norm << ','
               << r.K_II_norm << ',' << r.tip_x << ',' << r.tip_y << ',' << r.speed << '\n';
    m_stream.flush();
    require(m_stream.good(), "cannot write to '" + m_file_name + "'");
  }

  // --------------------------------------------------------- attach_to_solver
  namespace
  {
    /// The extractor of @p solver's case for the particles at @p positions
    /// with @p volumes, and the output folder created.
    std::shared_ptr<PdSifExtractor>
    make_extractor(const std::vector<double> &positions, const std::vector<double> &volumes,
                   const solver::PdSolver &solver, const double horizon,
                   const DsifParameters &parameters, const std::string &output_directory,
                   const PdSifExtractor::Share share = {})
    {
      const auto                      &pd = solver.material();
      const fracture::ElasticConstants material(pd.youngs_modulus, pd.poissons_ratio,
                                                to_fracture(pd.plane_condition));
      auto                             extractor = std::make_shared<PdSifExtractor>(
          positions, volumes, solver.domain(), material, pd.density, horizon, parameters, share);
      if (solver.growth())
        extractor->set_growth(solver.growth(), solver.end_time());
      if (!output_directory.empty())
        {
          std::error_code error;
          std::filesystem::create_directories(output_directory, error);
          require(!error, "cannot create the output folder '" + output_directory + "'");
        }
      return extractor;
    }

    /// The DSIF output's records in every checkpoint (its next output time
    /// and the length of pd_dsif.csv) and back on a restart; @p writer may
    /// be null (the ranks other than 0 of a distributed run).
    void attach_checkpoint_records(solver::PdSolver                    &solver,
                                   const std::shared_ptr<SifCsvWriter> &writer,
                                   const std::shared_ptr<double>       &next_time)
    {
      solver.on_checkpoint = [writer, next_time,
                              previous = solver.on_checkpoint](restart::Writer &checkpoint) {
        if (previous)
          previous(checkpoint);
        checkpoint.put("DSIF next output time", *next_time);
        checkpoint.put("DSIF file length", writer ? writer->size() : 0);
      };
      solver.on_restart = [writer, next_time,
                           previous = solver.on_restart](restart::Reader &checkpoint) {
        if (previous)
          previous(checkpoint);
        *next_time = checkpoint.get_double("DSIF next output time");
        if (writer)
          writer->truncate(checkpoint.get_integer("DSIF file length"));
      };
    }

    /// The message for the first row of @p rows whose K is not finite ("" if none).
    std::string non_finite_row(const std::vector<SifRow> &rows, const dynamics::State &state)
    {
      for (const auto &r : rows)
        if (!std::isfinite(r.K_I) || !std::isfinite(r.K_II))
          {
            std::ostringstream message;
            message << "the DSIF of tip " << r.tip << ", q-domain " << r.domain
                    << ", is not finite at step " << state.step << " (t = " << state.time
                    << " s); pd_dsif.csv keeps the rows before it";
            return message.str();
          }
      return "";
    }

    /// The next output time after an output at @p now (every @p interval
    /// from 0; every step when the interval is 0).
    void advance_output_time(double &next_time, const double interval, const double now)
    {
      if (interval > 0.)
        {
          if (next_time < 0.)
            next_time = 0.;
          while (next_time <= now)
            next_time += interval;
        }
    }

    std::string dsif_file(const std::string &output_directory)
    {
      return (std::filesystem::path(output_directory.empty() ? "." : output_directory) /
              "pd_dsif.csv")
          .string();
    }

    /**
     * A distributed run's DSIF: the owned particles within reach of every
     * tip's q-domains and MLS clouds (along the whole path of a running tip)
     * are gathered in global-id order and handed to every process, which
     * builds the extractor a one-process run builds, from the same
     * particles in the same order, but sums only its share of each
     * q-domain's samples (PdSifExtractor::Share): the MLS shape functions
     * and the sums of the samples are split over the processes. The shares'
     * K are added on rank 0 in rank order (parallel::sum_in_rank_order), a
     * fixed order, so the K of a run are the same on every repetition and,
     * to round-off, on any number of processes.
     */
    std::shared_ptr<PdSifExtractor> attach_distributed(solver::PdSolver     &solver,
                                                       const DsifParameters &parameters,
                                                       const double          horizon,
                                                       const std::string    &output_directory)
    {
      const auto *local = solver.local_particles();
      // Where the samples and their MLS clouds can be: around every tip,
      // at the q-domains' reach plus the MLS support (and a horizon spare).
      double reach = 0.;
      for (const auto &q : parameters.domains)
        reach = std::max(reach, q.support_radius());
      reach += (parameters.mls_support + 1.) * horizon;
      std::vector<Point2> tips;
      for (const auto &f : tip_frames(solver.domain()))
        tips.push_back(f.tip);
      double step = 0.;
      if (solver.growth())
        {
          const int           n_samples = 400;
          std::vector<Point2> previous  = tips;
          for (int k = 1; k <= n_samples; ++k)
            {
              const auto frames =
                  tip_frames(solver.growth()->domain_at(solver.end_time() * k / n_samples));
              for (std::size_t t = 0; t < frames.size() && t < previous.size(); ++t)
                {
                  step        = std::max(step, (frames[t].tip - previous[t]).norm());
                  previous[t] = frames[t].tip;
                  tips.push_back(frames[t].tip);
                }
            }
        }
      reach += step;
      const auto                &x = solver.positions();
      std::vector<std::uint32_t> selection;
      for (std::size_t i = 0; i < local->n_owned; ++i)
        for (const auto &tip : tips)
          if ((Point2{x[2 * i], x[2 * i + 1]} - tip).norm() <= reach)
            {
              selection.push_back(static_cast<std::uint32_t>(i));
              break;
            }
      auto       gather    = std::make_shared<parallel::Gather>(selection, local->global_id);
      const auto positions = gather->gather_everywhere(x, 2);
      const auto volumes   = gather->gather_everywhere(solver.volumes(), 1);
      const bool root      = parallel::rank() == 0;

      // every process builds its share's extractor, rank 0 the file; an
      // error on any stops every process
      std::shared_ptr<PdSifExtractor> extractor;
      std::shared_ptr<SifCsvWriter>   writer;
      std::string                     failure;
      try
        {
          extractor = make_extractor(positions, volumes, solver, horizon, parameters,
                                     root ? output_directory : std::string(),
                                     {parallel::rank(), parallel::n_ranks()});
          if (root)
            writer =
                std::make_shared<SifCsvWriter>(dsif_file(output_directory), solver.restarting());
        }
      catch (const std::exception &e)
        {
          failure = e.what();
          if (failure.empty())
            failure = "the DSIF set-up failed";
        }
      parallel::require_everywhere(failure.empty(), failure);

      const bool   collapsed = parameters.stress == DsifParameters::StressSource::collapsed;
      auto         next_time = std::make_shared<double>(-std::numeric_limits<double>::max());
      const double interval  = parameters.output_interval;
      // rank 0 writes the checkpoints; every process reads them back
      attach_checkpoint_records(solver, writer, next_time);
      const double norm =
          parameters.reference_stress * std::sqrt(M_PI * parameters.normalisation_length);
      solver.on_step = [&solver, extractor, writer, gather, selection, collapsed, next_time,
                        interval, norm, previous = solver.on_step](const dynamics::State &state) {
        if (previous)
          previous(state);
        const double tolerance = 1e-3 * solver.time_step();
        if (state.time + tolerance < *next_time)
          return;
        std::vector<double> stress;
        if (collapsed)
          {
            auto u = state.displacement;
            solver.forces().update_ghosts(u);
            std::vector<unsigned int> particles(selection.begin(), selection.end());
            solver.forces().collapsed_stress(u, particles, stress);
          }
        const auto u     = gather->gather_everywhere(state.displacement, 2);
        const auto v     = gather->gather_everywhere(state.velocity, 2);
        const auto a     = gather->gather_everywhere(state.acceleration, 2);
        const auto sigma = collapsed ? gather->gather_everywhere(stress, 4) : std::vector<double>();
        // this share's K, then their sum on rank 0
        std::string         failure;
        std::vector<SifRow> rows;
        try
          {
            extractor->move_tips(state.time);
            rows = extractor->extract(state.time, u, v, a, sigma);
          }
        catch (const std::exception &e)
          {
            failure = e.what();
            if (failure.empty())
              failure = "the DSIF extraction failed";
          }
        parallel::require_everywhere(failure.empty(), failure);
        std::vector<double> K;
        for (const auto &r : rows)
          K.insert(K.end(), {r.K_I, r.K_II});
        parallel::sum_in_rank_order(K);
        // rank 0's outcome goes to every process, which all stop alike:
        // "I" + message for an instability, "E" + message for an error
        if (writer)
          try
            {
              for (std::size_t k = 0; k < rows.size(); ++k)
                {
                  auto &r     = rows[k];
                  r.K_I       = K[2 * k];
                  r.K_II      = K[2 * k + 1];
                  r.K_I_norm  = r.K_I / norm;
                  r.K_II_norm = r.K_II / norm;
                }
              failure = non_finite_row(rows, state);
              if (failure.empty())
                writer->write(rows);
              else
                failure = "I" + failure;
            }
          catch (const std::exception &e)
            {
              failure = std::string("E") + e.what();
            }
        failure = parallel::broadcast(failure);
        if (!failure.empty() && failure[0] == 'I')
          throw InstabilityError(failure.substr(1));
        if (!failure.empty())
          throw Error(failure.substr(1));
        advance_output_time(*next_time, interval, state.time + tolerance);
      };
      return root ? extractor : nullptr;
    }
  } // namespace

  std::shared_ptr<PdSifExtractor> attach_to_solver(solver::PdSolver     &solver,
                                                   const DsifParameters &parameters,
                                                   const double          horizon,
                                                   const std::string    &output_directory)
  {
    solver.setup();
    if (solver.local_particles())
      return attach_distributed(solver, parameters, horizon, output_directory);
    auto extractor           = make_extractor(solver.positions(), solver.volumes(), solver, horizon,
                                              parameters, output_directory);
    const std::string file   = dsif_file(output_directory);
    auto              writer = std::make_shared<SifCsvWriter>(file, solver.restarting());
    auto              stress = std::make_shared<std::vector<double>>();
    auto              next_time = std::make_shared<double>(-std::numeric_limits<double>::max());
    const double      interval  = parameters.output_interval;
    attach_checkpoint_records(solver, writer, next_time);
    solver.on_step = [&solver, extractor, writer, stress, next_time, interval,
                      previous = solver.on_step](const dynamics::State &state) {
      if (previous)
        previous(state);
      const double tolerance = 1e-3 * solver.time_step();
      if (state.time + tolerance < *next_time)
        return;
      extractor->move_tips(state.time);
      if (extractor->needs_collapsed_stress())
        solver.forces().collapsed_stress(state.displacement, extractor->stress_particles(),
                                         *stress);
      const auto        rows    = extractor->extract(state.time, state.displacement, state.velocity,
                                                     state.acceleration, *stress);
      const std::string failure = non_finite_row(rows, state);
      if (!failure.empty())
        throw InstabilityError(failure);
      writer->write(rows);
      advance_output_time(*next_time, interval, state.time + tolerance);
    };
    return extractor;
  }
} // namespace peridsif::coupling
