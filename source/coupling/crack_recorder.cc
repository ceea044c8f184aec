#include <peridsif/base/exceptions.h>
#include <peridsif/coupling/crack_recorder.h>
#include <peridsif/fracture/analytic.h>
#include <peridsif/fracture/running_crack.h>
#include <peridsif/parallel/communication.h>
#include <peridsif/restart/checkpoint.h>
#include <peridsif/solver/pd_solver.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <limits>
#include <map>
#include <sstream>

namespace peridsif::coupling
{
  namespace
  {
    constexpr double nan = std::numeric_limits<double>::quiet_NaN();

    /// The fracture module's elastic constants of the particle model's material.
    fracture::ElasticConstants elastic_constants(const ospd::Material &pd)
    {
      return fracture::ElasticConstants(pd.youngs_modulus, pd.poissons_ratio,
                                        pd.plane_condition == PlaneCondition::stress ?
                                          fracture::PlaneCondition::stress :
                                          fracture::PlaneCondition::strain);
    }

    /// @p q scaled about the tip by @p f.
    fracture::QDomain scaled(fracture::QDomain q, const double f)
    {
      q.inner *= f;
      q.outer *= f;
      q.inner_height *= f;
      q.outer_height *= f;
      return q;
    }
  } // namespace

  CrackRecorder::CrackRecorder(solver::PdSolver &solver, const growth::CrackGrowthParameters &growth,
                               const DsifParameters &dsif, std::string directory)
    : m_solver(solver)
    , m_growth(growth)
    , m_dsif(dsif)
    , m_directory(std::move(directory))
  {
    require(growth.spontaneous(), "CrackRecorder needs Crack growth/Mode = spontaneous");
    require(dsif.output_interval > 0.,
            "DSIF/Output interval must be > 0 with Crack growth/Mode = spontaneous (the tips "
            "are tracked and K extracted at those times)");
    solver.on_step = [this](const dynamics::State &state) {
      const double tolerance = 1e-3 * m_solver.time_step();
      if (state.time < m_next_time - tolerance)
        return;
      record(state);
      while (m_next_time <= state.time + tolerance)
        m_next_time += m_dsif.output_interval;
    };
    solver.on_crack_output = [this](const dynamics::State &state) { record_damage(state); };
    // Checkpoints (rank 0 writes them, every process reads them): the
    // schedule, the tracker and the length of each file, so that a restarted
    // run cuts the files back and continues them as the run that wrote the
    // checkpoint did.
    solver.on_checkpoint = [this, previous = solver.on_checkpoint](restart::Writer &w) {
      if (previous)
        previous(w);
      const auto length = [](std::ofstream &f) {
        f.flush();
        return f.is_open() ? double(f.tellp()) : 0.;
      };
      w.put("crack recorder",
            std::vector<double>{m_next_time, m_peak_speed, m_initiation_time, m_started ? 1. : 0.,
                                length(m_damage), length(m_path), length(m_sif),
                                length(m_energy_file)});
      w.put("crack tracker", m_tracker ? m_tracker->state() : std::vector<double>());
    };
    solver.on_restart = [this, previous = solver.on_restart](restart::Reader &r) {
      if (previous)
        previous(r);
      const auto values = r.get_doubles("crack recorder");
      require(values.size() == 8,
              "the checkpoint '" + r.file() + "' holds no crack recorder of this version (one "
              "written before fracture_energy.csv was part of the outputs cannot be continued; "
              "run the case again)");
      m_next_time       = values[0];
      m_peak_speed      = values[1];
      m_initiation_time = values[2];
      m_resume_lengths  = {values[4], values[5], values[6], values[7]};
      m_resume          = values[3] != 0.;
      m_tracker_state   = r.get_doubles("crack tracker");
    };
  }

  CrackRecorder::~CrackRecorder() = default;

  void CrackRecorder::start()
  {
    m_started   = true;
    m_positions = m_solver.gather_owned(m_solver.positions(), 2);
    m_volumes   = m_solver.gather_owned(m_solver.volumes(), 1);
    if (parallel::rank() != 0)
      return;
    std::filesystem::create_directories(m_directory);
    const auto &domain = m_solver.domain();
    if (m_resume)
      {
        // a restart: the files of the run so far, cut back to the checkpoint
        const char *names[4] = {"/damage_map.csv", "/crack_path.csv", "/pd_dsif.csv",
                                "/fracture_energy.csv"};
        std::ofstream *files[4] = {&m_damage, &m_path, &m_sif, &m_energy_file};
        for (int k = 0; k < 4; ++k)
          {
            const std::string file = m_directory + names[k];
            require(std::filesystem::exists(file) &&
                      std::filesystem::file_size(file) >= m_resume_lengths[k],
                    "cannot restart: '" + file + "' is missing or shorter than at the checkpoint");
            std::filesystem::resize_file(file, static_cast<std::uintmax_t>(m_resume_lengths[k]));
            files[k]->open(file, std::ios::app);
            require(static_cast<bool>(*files[k]), "cannot write '" + file + "'");
            *files[k] << std::setprecision(k == 2 ? 10 : 9);
          }
      }
    if (!m_resume)
    {
      std::ofstream outline(m_directory + "/outline.csv");
      outline << std::setprecision(12) << "x0,y0,x1,y1,kind\n";
      for (const auto &ring : domain.rings)
        for (std::size_t k = 0; k < ring.size(); ++k)
          {
            const Point2 &a = ring[k], &b = ring[(k + 1) % ring.size()];
            outline << a.x << ',' << a.y << ',' << b.x << ',' << b.y << ",boundary\n";
          }
      for (const auto &s : domain.crack_segments())
        outline << s.a.x << ',' << s.a.y << ',' << s.b.x << ',' << s.b.y << ",crack\n";
      require(static_cast<bool>(outline), "cannot write " + m_directory + "/outline.csv");
    }
    if (!m_resume)
      {
        m_damage.open(m_directory + "/damage_map.csv");
        m_path.open(m_directory + "/crack_path.csv");
        m_sif.open(m_directory + "/pd_dsif.csv");
        m_energy_file.open(m_directory + "/fracture_energy.csv");
        require(m_damage && m_path && m_sif && m_energy_file,
                "cannot write the crack outputs into " + m_directory);
        m_energy_file << std::setprecision(9)
                      << "time,crack_length,external_work,kinetic,strain,dissipated,"
                         "balance_error\n";
        m_damage << std::setprecision(9) << "time,x,y,damage\n";
        m_path << std::setprecision(9) << "time,tip,x,y,speed,K_I,K_II,G,branch\n";
        m_sif << std::setprecision(10) << SifCsvWriter::header() << '\n';
      }

    std::vector<std::pair<Point2, Point2>> tips;
    for (const auto &crack : domain.cracks)
      for (std::size_t k = 0; k < crack.tips.size(); ++k)
        tips.emplace_back(crack.tips[k], crack.tip_directions[k]);
    growth::TrackingOptions options;
    options.spacing          = m_solver.spacing();
    options.horizon          = m_solver.horizon();
    options.damage_threshold = m_growth.damage_threshold;
    options.speed_window     = m_growth.speed_window;
    options.max_speed        = m_solver.material().dilatational_wave_speed();
    m_tracker                = std::make_unique<growth::TipTracker>(tips, options);
    if (m_resume && !m_tracker_state.empty())
      m_tracker->restore(m_tracker_state);
  }

  void CrackRecorder::warn_once(const std::string &key, const std::string &line)
  {
    if (m_warned.insert(key).second)
      std::cerr << "warning: " << line << std::endl;
  }

  void CrackRecorder::record_damage(const dynamics::State &state)
  {
    if (!m_started)
      start();
    const auto damage = m_solver.gather_owned(m_solver.new_damage(), 1);
    if (parallel::rank() != 0)
      return;
    for (std::size_t i = 0; i < damage.size(); ++i)
      if (damage[i] > 0.)
        m_damage << state.time << ',' << m_positions[2 * i] << ',' << m_positions[2 * i + 1]
                 << ',' << damage[i] << '\n';
    m_damage.flush();
    require(static_cast<bool>(m_damage), "cannot write " + m_directory + "/damage_map.csv");
  }

  void CrackRecorder::record(const dynamics::State &state)
  {
    if (!m_started)
      start();
    const auto start_clock = std::chrono::steady_clock::now();
    // every process: its part of the fields, to rank 0
    const auto damage = m_solver.gather_owned(m_solver.new_damage(), 1);
    // Rank 0 tracks the tips, and every process then computes the collapsed
    // stress of its particles within reach of a tip's q-domains and MLS
    // clouds only: extract_at() reads no other (the whole plate's, at every
    // output, took a third of Kalthoff-Winkler's run).
    std::vector<growth::TrackedTip> tips;
    std::vector<double>             where(1, 0.); // the number of tips, then x, y of each
    if (parallel::rank() == 0)
      {
        std::vector<Point2> points;
        std::vector<double> values;
        for (std::size_t i = 0; i < damage.size(); ++i)
          if (damage[i] > 0.)
            {
              points.push_back({m_positions[2 * i], m_positions[2 * i + 1]});
              values.push_back(damage[i]);
            }
        tips     = m_tracker->update(state.time, points, values);
        where[0] = static_cast<double>(tips.size());
      }
    parallel::broadcast(where);
    where.resize(1 + 2 * static_cast<std::size_t>(where[0]));
    for (std::size_t k = 0; k < tips.size(); ++k)
      {
        where[1 + 2 * k] = tips[k].position.x;
        where[2 + 2 * k] = tips[k].position.y;
      }
    parallel::broadcast(where);
    double reach = 0.; // as extract_at()'s, with the q-domains before any shrinking
    for (const auto &q : m_dsif.domains)
      reach = std::max(reach, q.support_radius());
    reach += m_dsif.mls_support * m_solver.horizon() + 2. * m_solver.spacing();
    const auto               &x = m_solver.positions();
    std::vector<unsigned int> near;
    for (std::size_t i = 0; 2 * i < x.size(); ++i)
      for (std::size_t k = 1; k < where.size(); k += 2)
        if ((Point2{x[2 * i], x[2 * i + 1]} - Point2{where[k], where[k + 1]}).norm_square() <
            reach * reach)
          {
            near.push_back(static_cast<unsigned int>(i));
            break;
          }
    std::vector<double> u = state.displacement, stress(4 * (x.size() / 2), 0.); // 4 per particle
    auto               &forces = m_solver.forces();
    forces.update_ghosts(u);
    forces.collapsed_stress(u, near, stress);
    m_u      = m_solver.gather_owned(state.displacement, 2);
    m_v      = m_solver.gather_owned(state.velocity, 2);
    m_a      = m_solver.gather_owned(state.acceleration, 2);
    m_stress = m_solver.gather_owned(stress, 4);
    const auto energy = m_solver.energy_now();
    if (parallel::rank() != 0)
      return;
    const auto &pd  = m_solver.material();
    const auto  material = elastic_constants(pd);
    for (std::size_t k = 0; k < tips.size(); ++k)
      {
        const auto &tip  = tips[k];
        const auto  rows = extract_at(k, state);
        for (const auto &r : rows)
          m_sif << r.time << ',' << r.tip << ',' << r.domain << ',' << r.K_I << ',' << r.K_II
                << ',' << r.K_I_norm << ',' << r.K_II_norm << ',' << r.tip_x << ',' << r.tip_y
                << ',' << r.speed << '\n';
        double G = nan;
        if (!rows.empty() && std::isfinite(rows.front().K_I))
          try
            {
              G = fracture::running_crack_energy_release_rate({rows.front().K_I, rows.front().K_II},
                                                              tip.speed, material, pd.density);
            }
          catch (const Error &)
            {
              G = nan; // a speed at or beyond c_R
            }
        m_path << state.time << ',' << tip.id << ',' << tip.position.x << ',' << tip.position.y
               << ',' << tip.speed << ',' << (rows.empty() ? nan : rows.front().K_I) << ','
               << (rows.empty() ? nan : rows.front().K_II) << ',' << G << ',' << tip.branch
               << '\n';
        // a young tip's slope through two or three outputs is too coarse
        // to be a peak speed
        if (tip.whole_window)
          m_peak_speed = std::max(m_peak_speed, tip.speed);
        if (m_initiation_time < 0. && tip.advance > 0.)
          m_initiation_time = state.time;
      }
    m_energy_file << state.time << ',' << tracked_length() << ',' << energy.external_work << ','
                  << energy.kinetic << ',' << energy.strain << ',' << energy.dissipated << ','
                  << energy.balance_error() << '\n';
    m_path.flush();
    m_sif.flush();
    m_energy_file.flush();
    require(m_path && m_sif && m_energy_file, "cannot write the crack outputs into " + m_directory);
    m_seconds +=
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_clock).count();
  }

  std::vector<SifRow> CrackRecorder::extract_at(const std::size_t k, const dynamics::State &state)
  {
    const auto &tips     = m_tracker->tips();
    const auto &branches = m_tracker->branches();
    const auto &tip      = tips[k];
    const double d = m_solver.spacing(), delta = m_solver.horizon();
    const std::string who = "tracked tip " + std::to_string(tip.id);

    // The plate with its pre-cracks and every branch as cracks, and this tip
    // its only tip.
    geometry::Domain plate = m_solver.domain();
    for (auto &crack : plate.cracks)
      crack.tips.clear(), crack.tip_directions.clear();
    std::map<unsigned int, std::size_t> branch_crack; // branch id -> crack index
    for (const auto &b : branches)
      if (b.path.size() >= 2)
        {
          geometry::Crack crack;
          crack.name     = "branch " + std::to_string(b.id);
          crack.vertices = b.path;
          branch_crack[b.id] = plate.cracks.size();
          plate.cracks.push_back(crack);
        }
    // the cracks the tip's own faces belong to: its branch and the branches
    // it grew from, and the pre-crack the first of them started at
    std::set<std::size_t> own;
    const growth::Branch *root = nullptr;
    for (unsigned int id = tip.branch;;)
      {
        const growth::Branch *b = nullptr;
        for (const auto &candidate : branches)
          if (candidate.id == id)
            b = &candidate;
        if (!b)
          break;
        if (branch_crack.count(b->id))
          own.insert(branch_crack[b->id]);
        root = b;
        if (b->parent == b->id)
          break;
        id = b->parent;
      }
    const Point2 origin = root && !root->path.empty() ? root->path.front() : tip.position;
    const auto &initial = m_solver.domain().cracks;
    for (std::size_t c = 0; c < initial.size(); ++c)
      for (const auto &t : initial[c].tips)
        if ((t - origin).norm() < 2. * d || (t - tip.position).norm() < 2. * d)
          own.insert(c);
    if (tip.advance > 0. && branch_crack.count(tip.branch))
      {
        auto &crack = plate.cracks[branch_crack[tip.branch]];
        if (!(crack.vertices.back() == tip.position))
          crack.vertices.push_back(tip.position);
        crack.tips           = {tip.position};
        crack.tip_directions = {tip.direction};
      }
    else
      {
        // not moved: the pre-crack's own tip
        bool found = false;
        for (std::size_t c = 0; c < initial.size() && !found; ++c)
          for (std::size_t t = 0; t < initial[c].tips.size() && !found; ++t)
            if ((initial[c].tips[t] - tip.position).norm() < 1e-12 + 1e-9 * delta)
              {
                plate.cracks[c].tips           = {initial[c].tips[t]};
                plate.cracks[c].tip_directions = {initial[c].tip_directions[t]};
                found                          = true;
              }
        if (!found)
          {
            warn_once(who + " place", who + ": no crack ends at it; no K");
            return {};
          }
      }
    double clearance = std::numeric_limits<double>::infinity();
    for (std::size_t c = 0; c < plate.cracks.size(); ++c)
      if (!own.count(c))
        for (const auto &s : plate.cracks[c].segments())
          clearance = std::min(clearance, geometry::distance_to_segment(tip.position, s));

    // The q-domains: shrunk to clear the other cracks by d, skipped below the
    // skin rule or where they leave the plate.
    DsifParameters      parameters = m_dsif;
    std::vector<bool>   used(m_dsif.domains.size(), false);
    parameters.domains.clear();
    const double boundary = plate.distance_to_boundary(tip.position);
    for (std::size_t j = 0; j < m_dsif.domains.size(); ++j)
      {
        auto         q = m_dsif.domains[j];
        const double R = q.support_radius();
        if (clearance < R + d)
          {
            const double f = (clearance - d) / R;
            if (!(f > 0.) || f * q.inner_radius() < delta)
              {
                ++m_n_skipped;
                warn_once(who + " skip " + q.name,
                          who + ": q-domain " + q.name + " would reach another crack and cannot "
                          "shrink to clear it with an inner radius of at least delta; skipped "
                          "(K = nan) while it is so near");
                continue;
              }
            warn_once(who + " shrink " + q.name,
                      who + ": q-domain " + q.name + " shrunk about the tip to clear another "
                      "crack by a particle spacing (while it is so near)");
            q = scaled(q, f);
          }
        if (!plate.contains(tip.position) || boundary < q.support_radius())
          {
            ++m_n_skipped;
            warn_once(who + " leaves " + q.name, who + ": q-domain " + q.name +
                                                   " leaves the plate; skipped (K = nan)");
            continue;
          }
        used[j] = true;
        parameters.domains.push_back(q);
      }
    std::vector<SifRow> rows;
    const auto blank = [&](const std::size_t j) {
      SifRow r;
      r.time   = state.time;
      r.tip    = tip.id;
      r.domain = m_dsif.domains[j].name;
      r.K_I = r.K_II = r.K_I_norm = r.K_II_norm = nan;
      r.tip_x  = tip.position.x;
      r.tip_y  = tip.position.y;
      r.speed  = tip.speed;
      return r;
    };
    std::vector<SifRow> computed;
    if (!parameters.domains.empty())
      try
        {
          // The particles within reach of the q-domains' MLS clouds (the
          // support of q, the MLS support, a spacing to spare), in their
          // order: the extractor sees the neighbours it would see among all.
          double reach = 0.;
          for (const auto &q : parameters.domains)
            reach = std::max(reach, q.support_radius());
          reach += parameters.mls_support * delta + 2. * d;
          std::vector<std::size_t> near;
          for (std::size_t i = 0; i < m_volumes.size(); ++i)
            if ((Point2{m_positions[2 * i], m_positions[2 * i + 1]} - tip.position).norm_square() <
                reach * reach)
              near.push_back(i);
          const auto subset = [&](const std::vector<double> &all, const unsigned int c) {
            std::vector<double> part(c * near.size());
            for (std::size_t k = 0; k < near.size(); ++k)
              for (unsigned int j = 0; j < c; ++j)
                part[c * k + j] = all[c * near[k] + j];
            return part;
          };
          const auto &pd = m_solver.material();
          PdSifExtractor extractor(subset(m_positions, 2), subset(m_volumes, 1), plate,
                                   elastic_constants(pd), pd.density, delta, parameters, {},
                                   false);
          if (tip.speed > 0.)
            extractor.set_speeds({tip.speed});
          computed = extractor.extract(state.time, subset(m_u, 2), subset(m_v, 2), subset(m_a, 2),
                                       subset(m_stress, 4));
          ++m_n_extractions;
        }
      catch (const Error &e)
        {
          warn_once(who + " error", who + ": no K (" + std::string(e.what()) + ")");
          computed.clear();
        }
    for (std::size_t j = 0, c = 0; j < m_dsif.domains.size(); ++j)
      {
        auto r = blank(j);
        if (used[j] && c < computed.size())
          {
            const auto &x = computed[c++];
            r.K_I         = x.K_I;
            r.K_II        = x.K_II;
            r.K_I_norm    = x.K_I_norm;
            r.K_II_norm   = x.K_II_norm;
          }
        rows.push_back(r);
      }
    return rows;
  }

  double CrackRecorder::finish()
  {
    const double first = m_solver.first_break_global();
    if (parallel::rank() == 0)
      {
        m_energy = measure_fracture_energy();
        std::filesystem::create_directories(m_directory);
        std::ofstream out(m_directory + "/fracture_summary.csv");
        out << std::setprecision(12)
            << "first_break,growth_seen,peak_speed,tracked_tips,crack_length,dissipated,"
               "dissipated_over_Gc_length,running_G_over_Gc\n"
            << first << ',' << m_initiation_time << ',' << m_peak_speed << ','
            << (m_tracker ? m_tracker->tips().size() : 0) << ',' << m_energy.crack_length << ','
            << m_energy.dissipated << ',' << m_energy.dissipated_over_Gc_length << ','
            << m_energy.running_G_over_Gc << '\n';
        require(static_cast<bool>(out), "cannot write " + m_directory + "/fracture_summary.csv");
      }
    return first;
  }

  double CrackRecorder::tracked_length() const
  {
    double length = 0.;
    if (m_tracker)
      for (const auto &branch : m_tracker->branches())
        if (branch.active)
          for (std::size_t k = 1; k < branch.path.size(); ++k)
            length += (branch.path[k] - branch.path[k - 1]).norm();
    return length;
  }

  CrackRecorder::FractureEnergy CrackRecorder::measure_fracture_energy()
  {
    const double   G_c = m_growth.fracture_energy;
    FractureEnergy e;
    e.crack_length              = tracked_length();
    e.dissipated                = m_solver.final_energy().dissipated;
    e.dissipated_over_Gc_length = e.crack_length > 0. ? e.dissipated / (G_c * e.crack_length) : nan;
    // the median G / G_c at the running tips, from the whole crack_path.csv
    // (a restarted run's file holds the rows from before the restart too)
    m_path.flush();
    const auto  &pd  = m_solver.material();
    const double c_R = fracture::wave_speeds(elastic_constants(pd), pd.density).rayleigh;
    std::ifstream       in(m_directory + "/crack_path.csv");
    std::string         line;
    std::vector<double> G;
    std::getline(in, line); // the header
    while (std::getline(in, line))
      {
        // time,tip,x,y,speed,K_I,K_II,G,branch
        std::vector<std::string> fields;
        std::istringstream       row(line);
        for (std::string field; std::getline(row, field, ',');)
          fields.push_back(field);
        require(fields.size() == 9, "crack_path.csv: a row without 9 fields: " + line);
        const double speed = std::strtod(fields[4].c_str(), nullptr),
                     g     = std::strtod(fields[7].c_str(), nullptr);
        if (speed >= 0.1 * c_R && std::isfinite(g))
          G.push_back(g / G_c);
      }
    e.n_running_rows = G.size();
    if (G.empty())
      e.running_G_over_Gc = nan;
    else
      {
        std::sort(G.begin(), G.end());
        const std::size_t h = G.size() / 2;
        e.running_G_over_Gc = G.size() % 2 ? G[h] : 0.5 * (G[h - 1] + G[h]);
      }
    return e;
  }

  std::vector<growth::TrackedTip> CrackRecorder::tips() const
  {
    return m_tracker ? m_tracker->tips() : std::vector<growth::TrackedTip>();
  }
} // namespace peridsif::coupling
