#include <peridsif/base/exceptions.h>
#include <peridsif/bonds/surface_correction.h>
#include <peridsif/geometry/mesh_reader.h>
#include <peridsif/io/field_writer.h>
#include <peridsif/parallel/communication.h>
#include <peridsif/particles/seeding.h>
#include <peridsif/solver/pd_solver.h>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <chrono>
#include <cmath>
#include <iomanip>
#include <iostream>
#include <limits>
#include <numeric>
#include <sstream>

namespace peridsif::solver
{
  namespace
  {
    /// The fields output_results() writes, with their components.
    std::vector<std::pair<std::string, unsigned int>> field_layout(const bool spontaneous)
    {
      if (spontaneous)
        return {{"displacement", 2}, {"velocity", 2}, {"damage", 1}, {"new_damage", 1},
                {"stress", 4}};
      return {{"displacement", 2}, {"velocity", 2}, {"damage", 1}, {"stress", 4}};
    }
  } // namespace

  struct PdSolver::Output
  {
    std::unique_ptr<io::FieldWriter> fields;
    double                           next_time = 0.;
    bool                             write = false;
  };

  PdSolver::PdSolver(const parameters::Case &parameters, const std::string &output_directory)
    : m_parameters(parameters)
    , m_output_directory(output_directory)
    , m_material(parameters.material)
    , m_output(std::make_unique<Output>())
  {}

  PdSolver::~PdSolver() = default;

  void PdSolver::set_crack_growth(const growth::CrackGrowthParameters &growth)
  {
    require(!m_set_up, "PdSolver::set_crack_growth must be called before setup()");
    m_growth_parameters = growth;
  }

  void PdSolver::set_checkpointing(const CheckpointOptions &options)
  {
    require(!m_set_up, "PdSolver::set_checkpointing must be called before setup()");
    require(std::isfinite(options.interval) && options.interval >= 0.,
            "Output/Checkpoint interval must be >= 0 (s)");
    m_checkpoint = options;
  }

  void PdSolver::log(const std::string &line) const
  {
    if (parallel::rank() == 0)
      std::cout << line << std::endl;
  }

  void PdSolver::setup()
  {
    if (m_set_up)
      return;
    const auto start = std::chrono::steady_clock::now();
    auto       mark  = start;
    const auto stage = [&](const std::size_t k) {
      const auto now     = std::chrono::steady_clock::now();
      m_stage_seconds[k] = std::chrono::duration<double>(now - mark).count();
      mark               = now;
    };
    setup_geometry();
    stage(0);
    setup_particles();
    stage(1);
    setup_bonds();
    stage(2);
    setup_loads();
    stage(3);
    choose_time_step();
    stage(4);
    if (m_local)
      {
        // the fingerprints of the whole plate in global-id order, hashed by
        // rank 0 and sent to all: a checkpoint does not depend on N
        std::vector<std::uint32_t> owned(m_local->n_owned);
        std::iota(owned.begin(), owned.end(), 0u);
        m_all_owned = std::make_unique<parallel::Gather>(owned, m_local->global_id);
        m_positions_hash = global_hash(m_positions, 2);
        m_volumes_hash   = global_hash(m_volumes, 1);
      }
    m_setup_weighted_volume_sums = weighted_volume_sums();
    m_setup_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    m_set_up = true;
  }

  void PdSolver::setup_geometry()
  {
    const auto           &g = m_parameters.geometry;
    geometry::MeshOptions options;
    options.file         = g.mesh_file;
    options.constants    = g.mesh_constants;
    options.mesh_size    = g.mesh_size;
    options.crack_groups = g.crack_groups;
    m_domain             = geometry::read_domain(options);
  }

  void PdSolver::setup_particles()
  {
    const auto            &p = m_parameters.peridynamics;
    particles::SeedOptions options;
    options.spacing      = p.particle_spacing;
    options.arrangement  = p.arrangement == "irregular" ? particles::Arrangement::irregular :
                                                          particles::Arrangement::regular;
    options.irregularity = p.irregularity;
    options.seed         = p.random_seed;
    if (parallel::distributed())
      {
        // Each process seeds a band of the lattice and keeps its piece and
        // ghosts, with their Voronoi volumes.
        {
          // every process meshed the plate itself: the geometry must agree
          restart::Hash hash;
          for (const auto &ring : m_domain.rings)
            for (const auto &q : ring)
              hash.add(q.x).add(q.y);
          for (const auto &crack : m_domain.cracks)
            for (const auto &q : crack.vertices)
              hash.add(q.x).add(q.y);
          parallel::require_everywhere(
            parallel::same_everywhere(hash.value()),
            "the MPI processes read different plates (gmsh meshed the plate differently "
            "on some of them); run on one process, or check that every node has the same gmsh");
        }
        m_local = parallel::seed_and_distribute(m_domain, options, bond_reach());
        {
          const std::size_t n_owned = m_local->n_owned;
          std::vector<double> extent{-HUGE_VAL, -HUGE_VAL, -HUGE_VAL, -HUGE_VAL};
          for (std::size_t i = 0; i < n_owned; ++i)
            {
              const double x = m_local->positions[2 * i], y = m_local->positions[2 * i + 1];
              extent        = {std::max(extent[0], -x), std::max(extent[1], x),
                               std::max(extent[2], -y), std::max(extent[3], y)};
            }
          m_local->distribution.max(extent);
          const double span = std::max(extent[0] + extent[1], extent[2] + extent[3]);
          if (!(p.horizon() < span))
            {
              std::ostringstream message;
              message << "Peridynamics/Horizon factor: the horizon " << p.horizon()
                      << " m is not smaller than the plate (its particles span " << span << " m)";
              throw Error(message.str());
            }
        }
        m_positions = std::move(m_local->positions);
        m_volumes   = std::move(m_local->volumes);
        return;
      }
    const auto        set = particles::seed_particles(m_domain, options);
    const std::size_t n   = set.size();
    m_positions.resize(2 * n);
    m_volumes.resize(n);
    for (std::size_t i = 0; i < n; ++i)
      {
        const Point2 x         = set.position(i);
        m_positions[2 * i]     = x.x;
        m_positions[2 * i + 1] = x.y;
        m_volumes[i]           = set.volume[i];
      }
  }

  void PdSolver::setup_bonds()
  {
    const auto        &p = m_parameters.peridynamics;
    bonds::BondOptions options;
    options.horizon         = p.horizon();
    options.spacing         = p.particle_spacing;
    options.influence       = bonds::influence_from_string(p.influence);
    options.partial_volumes = p.partial_volumes;
    if (m_local)
      options.n_rows = m_local->n_owned; // ghosts have no rows here
    // Crack mouths on the boundary are carried into the void beyond it by the
    // bond reach (delta + d/2 with partial volumes), so that no bond ties the
    // faces together around the mouth.
    m_bonds = bonds::build_bonds(m_positions, m_volumes,
                                 m_domain.bond_cutting_segments(p.horizon() + p.particle_spacing),
                                 options);
    if (p.surface_correction == "volume")
      {
        auto family = bonds::family_volumes(m_bonds, m_positions, m_volumes, options);
        if (m_local) // a bond's factor needs both ends' families
          m_local->halo.exchange({&family});
        bonds::apply_volume_correction(m_bonds, family, bonds::lattice_family_volume(options));
      }
    // A crack that cuts no bond lies off the particles: say so rather than
    // silently computing an uncracked plate.
    double n_cut = 0;
    for (const auto c : m_bonds.n_cut)
      n_cut += c;
    m_n_bonds_global = m_bonds.n_bonds();
    if (m_local)
      {
        std::vector<double> counts{n_cut, double(m_bonds.n_bonds())};
        parallel::sum(counts);
        n_cut            = counts[0];
        m_n_bonds_global = static_cast<std::size_t>(counts[1]);
      }
    require(m_domain.cracks.empty() || n_cut > 0,
            "the crack cuts no bond: it lies outside the particles or is shorter than the "
            "particle spacing");
    if (m_growth_parameters.spontaneous())
      {
        require(m_parameters.time.analysis == "dynamic",
                "Crack growth/Mode = spontaneous needs Time/Analysis = dynamic");
        require(p.surface_correction == "none",
                "Crack growth/Mode = spontaneous needs Peridynamics/Surface correction = none");
        const double kappa = m_material.lambda_star() + m_material.shear_modulus();
        const double s_c   = growth::critical_stretch(m_growth_parameters.fracture_energy, kappa,
                                                    p.horizon(), options.influence);
        std::vector<Segment2> zones;
        for (const auto &name : m_growth_parameters.no_fail_zones)
          {
            const auto &edge = m_domain.edge(name, "Crack growth/No-fail zones");
            zones.insert(zones.end(), edge.begin(), edge.end());
          }
        m_failure = std::make_unique<growth::BondFailure>(
          m_bonds, m_positions, s_c,
          growth::no_fail_flags(m_positions, zones,
                                m_growth_parameters.no_fail_layer * p.horizon()),
          0.8, m_local ? m_local->n_owned : m_volumes.size());
      }
    if (m_growth_parameters.active())
      {
        require(m_parameters.time.analysis == "dynamic",
                "Crack growth/Mode = prescribed needs Time/Analysis = dynamic");
        // The correction's factors come from the families at set-up; a grown
        // crack would not be the pre-crack of the same shape.
        require(p.surface_correction == "none",
                "Crack growth/Mode = prescribed needs Peridynamics/Surface correction = none");
        auto growth = std::make_shared<growth::PrescribedGrowth>(m_growth_parameters, m_domain);
        m_cutter    = std::make_unique<growth::BondCutter>(
          *growth, m_bonds, m_positions,
          p.horizon() + (p.partial_volumes ? 0.5 * p.particle_spacing : 0.),
          m_parameters.time.end_time);
        m_growth = growth;
      }
    m_forces = std::make_unique<ospd::ForceEvaluator>(m_bonds, m_positions, m_material);
    if (m_local)
      m_forces->set_distribution(&m_local->distribution);
    if (m_failure)
      m_forces->screen_stretch(m_failure->screen_threshold());
  }

  std::uint64_t PdSolver::cut_bonds_global() const
  {
    const double n = m_cutter ? double(m_cutter->n_cut()) :
                     m_failure ? double(m_failure->n_broken()) : 0.;
    return static_cast<std::uint64_t>(m_local ? parallel::sum(n) : n);
  }

  double PdSolver::bond_reach() const
  {
    const auto &p = m_parameters.peridynamics;
    return p.horizon() + (p.partial_volumes ? 0.5 * p.particle_spacing : 0.);
  }

  void PdSolver::setup_loads()
  {
    const auto &p = m_parameters.peridynamics;
    m_bc          = dynamics::make_boundary_conditions(m_domain, m_positions, m_volumes,
                                              p.particle_spacing, p.horizon(),
                                              m_parameters.loads,
                                              m_local ? &m_local->distribution : nullptr);
  }

  void PdSolver::choose_time_step()
  {
    m_max_eigenvalue =
      dynamics::estimate_max_eigenvalue(*m_forces, m_material.density, m_bc.fixed);
    m_critical_time_step = dynamics::critical_time_step(m_max_eigenvalue);
    const auto &t        = m_parameters.time;
    if (t.time_step > 0.)
      {
        if (t.time_step > m_critical_time_step)
          {
            std::ostringstream message;
            message << "Time/Time step = " << t.time_step
                    << " s is above the stable step estimated for these particles ("
                    << m_critical_time_step << " s)";
            throw Error(message.str());
          }
        m_time_step = t.time_step;
      }
    else
      m_time_step = t.safety_factor * m_critical_time_step;
    m_n_steps = parameters::step_count(t.end_time, m_time_step,
                                       t.time_step > 0. ? "Time/Time step" : "Time/Safety factor");
    if (m_n_steps > 0)
      m_time_step = t.end_time / m_n_steps;
  }

  void PdSolver::run()
  {
    setup();
    {
      std::ostringstream line;
      line << "peridsif pd: " << n_particles_global() << " particles, " << m_n_bonds_global
           << " bonds, d = " << m_parameters.peridynamics.particle_spacing
           << " m, delta = " << m_parameters.peridynamics.horizon() << " m, "
           << m_domain.cracks.size() << " crack(s), " << m_bc.n_loaded << " loaded and "
           << m_bc.n_constrained << " constrained particles; stable step "
           << m_critical_time_step << " s, step " << m_time_step << " s, " << m_n_steps
           << " steps (set up in " << m_setup_seconds << " s: plate " << m_stage_seconds[0]
           << ", particles " << m_stage_seconds[1] << ", bonds " << m_stage_seconds[2]
           << ", loads " << m_stage_seconds[3] << ", stable step " << m_stage_seconds[4] << ")";
      if (m_local)
        line << "; " << parallel::n_ranks() << " MPI processes, " << m_local->n_owned
             << " particles and " << m_local->halo.n_received() << " ghosts on rank 0";
      log(line.str());
    }
    m_output->write = m_parameters.output.write_fields;
    if (m_output->write && m_local)
      {
        // every process writes its owned particles' rows (their global ids)
        // into the files of a one-process run, collectively
        const std::vector<std::uint64_t> rows(m_local->global_id.begin(),
                                              m_local->global_id.begin() + m_local->n_owned);
        m_output->fields = std::make_unique<io::FieldWriter>(m_output_directory, m_positions,
                                                             rows, m_local->n_global);
      }
    else if (m_output->write)
      m_output->fields = std::make_unique<io::FieldWriter>(m_output_directory, m_positions);

    require(m_parameters.time.analysis == "dynamic" ||
              (m_checkpoint.interval == 0. && !m_checkpoint.restart),
            "checkpoints and --restart need Time/Analysis = dynamic");
    if (m_parameters.time.analysis == "quasi-static")
      run_quasi_static();
    else
      run_dynamic();
  }

  std::vector<double> PdSolver::gather_owned(const std::vector<double> &values,
                                             const unsigned int         components) const
  {
    if (!m_local)
      return values;
    return m_all_owned->gather(values, components);
  }

  std::vector<double> PdSolver::new_damage() const
  {
    // the fraction of each particle's bonds (pre-crack ones included in the
    // count) that broke during the run
    const std::size_t   n = m_bonds.n_particles();
    std::vector<double> d(n, 0.);
    if (!m_failure)
      return d;
    const auto &broken = m_failure->broken_counts();
    for (std::size_t i = 0; i < n; ++i)
      {
        const double total =
          static_cast<double>(m_bonds.offsets[i + 1] - m_bonds.offsets[i]) + m_bonds.n_cut[i];
        d[i] = total > 0. ? broken[i] / total : 0.;
      }
    return d;
  }

  void PdSolver::output_results()
  {
    if (m_failure && on_crack_output)
      on_crack_output(m_state);
    if (!m_output->write)
      return;
    if (m_local)
      m_forces->update_ghosts(m_state.displacement);
    std::vector<double> stress;
    m_forces->collapsed_stress(m_state.displacement, stress);
    const auto damage = m_cutter  ? bonds::damage(m_bonds, m_cutter->cut_counts()) :
                        m_failure ? bonds::damage(m_bonds, m_failure->broken_counts()) :
                                    bonds::damage(m_bonds);
    if (m_failure)
      {
        const auto new_damage = this->new_damage();
        m_output->fields->write(m_state.time, {{"displacement", 2, &m_state.displacement},
                                               {"velocity", 2, &m_state.velocity},
                                               {"damage", 1, &damage},
                                               {"new_damage", 1, &new_damage},
                                               {"stress", 4, &stress}});
        return;
      }
    m_output->fields->write(m_state.time, {{"displacement", 2, &m_state.displacement},
                                           {"velocity", 2, &m_state.velocity},
                                           {"damage", 1, &damage},
                                           {"stress", 4, &stress}});
  }

  std::uint64_t PdSolver::global_hash(const std::vector<double> &values,
                                      const unsigned int         components) const
  {
    const auto all = m_all_owned->gather(values, components);
    return std::stoull(
      parallel::broadcast(std::to_string(restart::Hash().add(all).value())));
  }

  std::vector<double> PdSolver::weighted_volume_sums() const
  {
    // in global-id order, by rank 0 in a distributed run, sent to all
    const auto &m = m_forces->weighted_volume();
    const auto  all = m_local ? m_all_owned->gather(m, 1) : m;
    double      s = 0., s2 = 0.;
    for (const double v : all)
      s += v, s2 += v * v;
    std::vector<double> sums{s, s2};
    if (m_local)
      parallel::broadcast(sums);
    return sums;
  }

  void PdSolver::check_sums(restart::Writer *writer, restart::Reader *reader,
                            const std::string &name, const std::vector<double> &sums,
                            const std::string &what) const
  {
    if (writer)
      {
        writer->put(name, sums);
        return;
      }
    // The weighted volumes are sums over bonds whose order depends on the
    // number of processes: they agree to round-off, 1e-16 (one bond more
    // or less changes the sum by about 1 / (68 N): 1e-9 at N = 11.5 M).
    const auto stored = reader->get_doubles(name);
    bool       same   = stored.size() == sums.size();
    for (std::size_t k = 0; same && k < sums.size(); ++k)
      same = std::abs(stored[k] - sums[k]) <= 1e-11 * std::abs(sums[k]);
    require(same, "the checkpoint '" + reader->file() + "' belongs to another run: " + what +
                    " differ");
  }

  std::vector<double> PdSolver::owned_part(const std::vector<double> &all,
                                           const unsigned int         components) const
  {
    std::vector<double> part(components * m_volumes.size(), 0.);
    for (std::size_t k = 0; k < m_local->n_owned; ++k)
      for (unsigned int c = 0; c < components; ++c)
        part[components * k + c] = all[components * m_local->global_id[k] + c];
    return part;
  }

  void PdSolver::fingerprint(restart::Writer *writer, restart::Reader *reader) const
  {
    const auto record = [&](const std::string &name, const std::uint64_t value,
                            const std::string &what) {
      restart::fingerprint_record(writer, reader, name, value, what);
    };
    record("case", restart::Hash().add(m_checkpoint.case_fingerprint).value(),
           "the case (an entry outside Output)");
    record("particles", n_particles_global(), "the number of particles");
    record("positions", m_local ? m_positions_hash : restart::Hash().add(m_positions).value(),
           "the particle positions");
    record("volumes", m_local ? m_volumes_hash : restart::Hash().add(m_volumes).value(),
           "the particle volumes");
    record("bonds", m_n_bonds_global, "the number of bonds");
    check_sums(writer, reader, "weighted volumes", m_setup_weighted_volume_sums,
               "the bonds' weights (their weighted volumes)");
    record("time step", restart::Hash().add(m_time_step).value(), "the time step");
    record("steps", m_n_steps, "the number of steps");
  }

  void PdSolver::write_checkpoint(const dynamics::CentralDifference &integrator) const
  {
    const auto      start = std::chrono::steady_clock::now();
    // Distributed: the state of the whole plate gathered to rank 0 in
    // global-id order, which writes the file a one-process run writes.
    const auto whole = [this](const std::vector<double> &v) {
      return m_local ? m_all_owned->gather(v, 2) : v;
    };
    const auto displacement = whole(m_state.displacement);
    const auto velocity     = whole(m_state.velocity);
    const auto acceleration = whole(m_state.acceleration);
    const auto force        = whole(m_state.force);
    const auto n_cut        = cut_bonds_global();
    const auto m_sums       = weighted_volume_sums();
    m_first_break_all       = m_failure ? first_break_global() : -1.;
    // spontaneous fracture: the broken bonds, by the neighbours' global ids
    // (the same record on any number of processes)
    constexpr unsigned int C = growth::BondFailure::record_components;
    m_broken_record.clear();
    if (m_failure)
      m_broken_record =
        m_local ? m_all_owned->gather(m_failure->checkpoint_record(m_local->global_id), C) :
                  m_failure->checkpoint_record();
    if (m_local)
      {
        // rank 0 writes; whether it could goes to every process
        std::string failure;
        if (parallel::rank() == 0)
          try
            {
              commit_checkpoint(integrator, start, displacement, velocity, acceleration, force,
                                n_cut, m_sums);
            }
          catch (const std::exception &e)
            {
              failure = e.what();
            }
        parallel::require_everywhere(failure.empty(), failure);
        return;
      }
    commit_checkpoint(integrator, start, displacement, velocity, acceleration, force, n_cut,
                      m_sums);
  }

  void PdSolver::commit_checkpoint(const dynamics::CentralDifference          &integrator,
                                   const std::chrono::steady_clock::time_point start,
                                   const std::vector<double>                  &displacement,
                                   const std::vector<double>                  &velocity,
                                   const std::vector<double>                  &acceleration,
                                   const std::vector<double>                  &force,
                                   const std::uint64_t                         n_cut,
                                   const std::vector<double>                  &m_sums) const
  {
    restart::Writer w("pd");
    fingerprint(&w, nullptr);
    w.put("step", std::uint64_t(m_state.step));
    w.put("time", m_state.time);
    w.put("displacement", displacement);
    w.put("velocity", velocity);
    w.put("acceleration", acceleration);
    w.put("force", force);
    w.put("integrator", integrator.accounts());
    w.put("cut bonds", n_cut);
    if (m_failure)
      {
        w.put("broken bonds", m_broken_record);
        w.put("first break", m_first_break_all);
      }
    w.put("weighted volumes now", m_sums);
    w.put("next field time", m_output->next_time);
    w.put("field times", m_output->fields ? m_output->fields->times() : std::vector<double>());
    w.put("next checkpoint time", m_next_checkpoint);
    w.put("worst energy balance", m_worst_balance);
    w.put("energy balance warned", std::uint64_t(m_balance_warned));
    if (on_checkpoint)
      on_checkpoint(w);
    w.commit(restart::checkpoint_file(m_output_directory));
    std::ostringstream line;
    line << "  checkpoint at step " << m_state.step << " (t = " << m_state.time << " s): "
         << restart::checkpoint_file(m_output_directory) << ", " << w.size() / 1e6 << " MB in "
         << std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count()
         << " s";
    log(line.str());
  }

  void PdSolver::read_checkpoint(dynamics::CentralDifference &integrator)
  {
    // Every process reads the file (a distributed run takes its particles'
    // entries by global id), so every process makes the same checks.
    restart::Reader r(restart::checkpoint_file(m_output_directory), "pd");
    fingerprint(nullptr, &r);
    const std::size_t n2 = 2 * n_particles_global();
    m_state.step         = r.get_integer("step");
    m_state.time         = r.get_double("time");
    m_state.displacement = r.get_doubles("displacement");
    m_state.velocity     = r.get_doubles("velocity");
    m_state.acceleration = r.get_doubles("acceleration");
    m_state.force        = r.get_doubles("force");
    require(m_state.displacement.size() == n2 && m_state.velocity.size() == n2 &&
              m_state.acceleration.size() == n2 && m_state.force.size() == n2,
            "the checkpoint '" + r.file() + "' holds fields of another size");
    if (m_local)
      {
        m_state.displacement = owned_part(m_state.displacement, 2);
        m_state.velocity     = owned_part(m_state.velocity, 2);
        m_state.acceleration = owned_part(m_state.acceleration, 2);
        m_state.force        = owned_part(m_state.force, 2);
        m_forces->update_ghosts(m_state.displacement);
      }
    integrator.restore(r.get_doubles("integrator"));
    // The cut bonds: cut again up to the checkpoint's time. The weighted
    // volumes are recomputed from the weights (one sum per particle), so this
    // gives the bonds of the run that wrote the checkpoint, bit for bit.
    const std::uint64_t n_cut = r.get_integer("cut bonds");
    if (m_cutter)
      m_cutter->cut_until(m_state.time, m_bonds, *m_forces);
    if (m_failure)
      {
        constexpr unsigned int C      = growth::BondFailure::record_components;
        const auto             record = r.get_doubles("broken bonds");
        require(record.size() == C * n_particles_global(),
                "the checkpoint '" + r.file() + "' holds broken bonds of another size");
        m_failure->restore(m_local ? owned_part(record, C) : record,
                           m_local ? m_local->global_id : std::vector<std::uint64_t>(),
                           *m_forces);
        m_first_break = r.get_double("first break");
        // the stretch screen of the checkpoint's step, as the run that wrote
        // it had it (the same bonds, weighted volumes and displacement)
        std::vector<double> force;
        m_forces->evaluate(m_state.displacement, force);
      }
    require(cut_bonds_global() == n_cut,
            "the checkpoint '" + r.file() + "' does not fit this run: the bonds cut by its time "
            "differ");
    check_sums(nullptr, &r, "weighted volumes now", weighted_volume_sums(),
               "the bonds cut by its time (the weighted volumes)");
    m_output->next_time = r.get_double("next field time");
    const auto field_times = r.get_doubles("field times");
    if (m_output->fields)
      m_output->fields->resume(field_times, field_layout(m_failure != nullptr));
    m_next_checkpoint = r.get_double("next checkpoint time");
    m_worst_balance   = r.get_double("worst energy balance");
    m_balance_warned  = r.get_integer("energy balance warned") != 0;
    if (on_restart)
      on_restart(r);
    std::ostringstream line;
    line << "restarted from " << r.file() << " at step " << m_state.step << " of " << m_n_steps
         << " (t = " << m_state.time << " s)";
    log(line.str());
  }

  double PdSolver::first_break_global() const
  {
    double first = m_first_break < 0. ? std::numeric_limits<double>::max() : m_first_break;
    if (m_local)
      first = -parallel::max(-first);
    return first == std::numeric_limits<double>::max() ? -1. : first;
  }

  void PdSolver::prepare_step_halves(const double dt)
  {
    const std::size_t n2 = m_state.displacement.size();
    m_mid.resize(n2);
    m_half.resize(n2);
    // (elementwise, in parallel: these ran at every step that cuts a bond)
    const auto each = [n2](const auto &body) {
      tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n2, 16384),
                        [&body](const tbb::blocked_range<std::size_t> &range) {
                          for (std::size_t k = range.begin(); k != range.end(); ++k)
                            body(k);
                        });
    };
    each([&](const std::size_t k) { m_half[k] = 0.5 * dt * m_state.velocity[k]; });
    if (m_local) // the ghosts' velocities live with their owners
      m_forces->update_ghosts(m_half);
    each([&](const std::size_t k) { m_mid[k] = m_state.displacement[k] - m_half[k]; });
  }

  double PdSolver::step_energy(const std::vector<std::uint32_t> &particles) const
  {
    return m_forces->strain_energy(m_mid, m_volumes, particles) -
           m_forces->strain_energy(m_half, m_volumes, particles);
  }

  dynamics::Energy PdSolver::energy_now() const
  {
    return m_integrator ? m_integrator->energy(m_state) : m_final_energy;
  }

  void PdSolver::run_dynamic()
  {
    const auto                 &loads = m_parameters.loads;
    dynamics::CentralDifference integrator(*m_forces, m_bc, m_volumes, m_material.density,
                                           m_time_step,
                                           [&loads](double t) { return loads.time_factor(t); });
    // energy_now() reads it while the run steps, and only then
    struct Running
    {
      const dynamics::CentralDifference *&current;
      ~Running() { current = nullptr; }
    } running{m_integrator};
    m_integrator = &integrator;
    if (m_failure)
      integrator.before_forces = [this, &integrator](const double t) {
        const auto start = std::chrono::steady_clock::now();
        // the neighbours' displacements at the new time: both ends of a bond
        // across two pieces test the same numbers (bond_failure.h)
        if (m_local)
          m_forces->update_ghosts(m_state.displacement);
        const auto  &due   = m_failure->find(m_state.displacement, m_forces->screened_blocks(),
                                              m_local ? &m_local->distribution : nullptr);
        const double n_due = m_local ? parallel::sum(double(due.size())) : double(due.size());
        if (n_due > 0.)
          {
            prepare_step_halves(integrator.time_step());
            const auto energy = [this](const std::vector<std::uint32_t> &rows) {
              return step_energy(rows);
            };
            if (m_first_break < 0. && !due.empty())
              m_first_break = t;
            const std::vector<std::uint32_t> rows(due.begin(), due.end());
            const double before = energy(rows);
            m_failure->apply(*m_forces);
            double dissipated = before - energy(rows);
            // the particles left too stiff for the step by their lost bonds
            // are detached (BondFailure::find_weakened), in a few rounds
            for (int round = 0; round < 4; ++round)
              {
                const auto weak = m_failure->find_weakened(m_local ? &m_local->distribution :
                                                                     nullptr);
                const double n_weak =
                  m_local ? parallel::sum(double(weak.size())) : double(weak.size());
                if (n_weak == 0.)
                  break;
                const double e0 = energy(weak);
                m_failure->apply(*m_forces);
                dissipated += e0 - energy(weak);
              }
            integrator.add_dissipated_energy(m_local ? parallel::sum(dissipated) : dissipated);
          }
        m_cut_seconds +=
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      };
    if (m_cutter)
      integrator.before_forces = [this, &integrator](const double t) {
        const auto start = std::chrono::steady_clock::now();
        // Distributed: the neighbours' displacements at t for the energies
        // (every process takes part, cutting or not).
        if (m_local)
          m_forces->update_ghosts(m_state.displacement);
        // The strain energy the cut bonds held, on the particles that lose
        // one (step_energy(), before and after the cut).
        const auto   due   = m_cutter->particles_due(t);
        const double n_due = m_local ? parallel::sum(double(due.size())) : double(due.size());
        if (n_due > 0.)
          {
            prepare_step_halves(integrator.time_step());
            const double before = step_energy(due);
            m_cutter->cut_until(t, m_bonds, *m_forces);
            const double dissipated = before - step_energy(due);
            integrator.add_dissipated_energy(m_local ? parallel::sum(dissipated) : dissipated);
          }
        m_cut_seconds +=
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      };
    integrator.initialize(m_state);
    const double interval = m_parameters.output.field_interval;
    const double checkpoint_interval = m_checkpoint.interval;
    if (m_checkpoint.restart)
      read_checkpoint(integrator);
    else
      {
        output_results();
        m_output->next_time = interval > 0. ? interval : std::numeric_limits<double>::max();
        m_next_checkpoint =
          checkpoint_interval > 0. ? checkpoint_interval : std::numeric_limits<double>::max();
        if (on_step)
          on_step(m_state);
      }
    const std::size_t first_step = m_state.step;
    if (first_step >= m_n_steps && m_checkpoint.restart)
      {
        log("the run in " + m_output_directory + " is complete: nothing to restart");
        return;
      }

    const double tolerance = m_parameters.output.energy_tolerance;
    const auto check_energy = [&] {
      const auto   e     = integrator.energy(m_state);
      const double error = e.balance_error();
      if (std::abs(error) > std::abs(m_worst_balance))
        m_worst_balance = error;
      if (std::abs(error) > tolerance && !m_balance_warned)
        {
          m_balance_warned = true;
          std::ostringstream line;
          line << "warning: the energy balance drifts by " << std::setprecision(3)
               << 100. * error << " % of the energy put in at step " << m_state.step
               << " (t = " << m_state.time << " s), beyond Output/Energy tolerance = "
               << 100. * tolerance << " %: kinetic " << e.kinetic << ", strain " << e.strain
               << ", dissipated " << e.dissipated << ", work of the loads " << e.external_work
               << " J/m";
          log(line.str());
        }
    };

    const auto start      = std::chrono::steady_clock::now();
    auto       last_print = start;
    const auto halo_before =
      m_local ? m_local->halo.statistics() : parallel::Halo::Statistics();
    double callback_seconds = 0.; // the DSIF extraction, when attached
    for (std::size_t s = first_step; s < m_n_steps; ++s)
      {
        try
          {
            integrator.step(m_state);
          }
        catch (const InstabilityError &e)
          {
            // say where: the particle of this process that moves fastest
            std::size_t worst = 0;
            double      speed = -1.;
            for (std::size_t i = 0; 2 * i + 1 < m_state.velocity.size(); ++i)
              {
                const double v = std::hypot(m_state.velocity[2 * i], m_state.velocity[2 * i + 1]);
                if (!(v <= speed)) // NaN first
                  {
                    speed = v;
                    worst = i;
                    if (std::isnan(v))
                      break;
                  }
              }
            std::ostringstream where;
            where << e.what() << "; the fastest particle of rank " << parallel::rank()
                  << " at (" << m_positions[2 * worst] << ", " << m_positions[2 * worst + 1]
                  << ") m, |v| = " << speed << " m/s";
            throw InstabilityError(where.str());
          }
        if (m_state.step % integrator.check_interval == 0)
          check_energy();
        if (on_step)
          {
            const auto callback_start = std::chrono::steady_clock::now();
            on_step(m_state);
            callback_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() -
                                                              callback_start)
                                  .count();
          }
        if (m_state.time >= m_output->next_time - 1e-3 * m_time_step && s + 1 < m_n_steps)
          {
            output_results();
            m_output->next_time += interval;
          }
        if (m_state.time >= m_next_checkpoint - 1e-3 * m_time_step && s + 1 < m_n_steps)
          {
            while (m_next_checkpoint <= m_state.time + 1e-3 * m_time_step)
              m_next_checkpoint += checkpoint_interval;
            write_checkpoint(integrator);
          }
        const auto   now     = std::chrono::steady_clock::now();
        const double elapsed = std::chrono::duration<double>(now - start).count();
        if (m_parameters.output.progress_interval > 0. &&
            std::chrono::duration<double>(now - last_print).count() >
              m_parameters.output.progress_interval)
          {
            last_print     = now;
            const double f = double(s + 1) / m_n_steps;
            const double f_run = double(s + 1 - first_step) / (m_n_steps - first_step);
            std::ostringstream line;
            line << "  step " << s + 1 << "/" << m_n_steps << "  t = " << std::setprecision(4)
                 << m_state.time * 1e6 << " us  (" << std::fixed << std::setprecision(1)
                 << 100. * f << " %)  elapsed " << elapsed << " s  ETA "
                 << elapsed * (1. - f_run) / f_run << " s";
            log(line.str());
          }
      }
    m_loop_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    m_callback_seconds = callback_seconds;
    output_results();
    check_energy();
    if (checkpoint_interval > 0.)
      write_checkpoint(integrator); // the end: a restart of a finished run does nothing
    const auto   e = integrator.energy(m_state);
    m_final_energy = e;
    const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const std::size_t n_run = m_n_steps - first_step;
    std::ostringstream line;
    line << "done: " << n_run << " steps in " << elapsed << " s ("
         << (elapsed > 0. ? n_run / elapsed : 0.) << " steps/s); energy " << e.total()
         << " J/m, work of the loads " << e.external_work << " J/m";
    if (m_cutter)
      line << ", dissipated by the cut bonds " << e.dissipated << " J/m";
    if (m_failure)
      line << ", dissipated by the broken bonds " << e.dissipated << " J/m";
    line << "; energy balance within " << std::setprecision(3) << 100. * std::abs(m_worst_balance)
         << " % of the energy put in" << (m_balance_warned ? " (ABOVE Output/Energy tolerance)" : "")
         << std::setprecision(6);
    if (on_step)
      line << "; per-step callbacks (DSIF) " << callback_seconds << " s ("
           << std::setprecision(3) << (elapsed > 0. ? 100. * callback_seconds / elapsed : 0.)
           << " % of the steps' time)" << std::setprecision(6);
    if (m_local)
      {
        // rank 0's halo, over the steps of this run (set-up and time step aside)
        const auto &h = m_local->halo.statistics();
        const auto  n = double(std::max<std::size_t>(n_run, 1));
        line << "; halo of rank 0: " << m_local->halo.neighbours.size() << " neighbours, "
             << m_local->halo.n_received() << " ghosts, "
             << double(h.messages - halo_before.messages) / n << " messages and "
             << double(h.bytes - halo_before.bytes) / n / 1e3 << " kB sent per step, "
             << h.seconds - halo_before.seconds << " s exchanging ("
             << std::setprecision(3)
             << (elapsed > 0. ? 100. * (h.seconds - halo_before.seconds) / elapsed : 0.)
             << " % of the steps' time)" << std::setprecision(6);
      }
    if (m_cutter)
      {
        std::vector<double> counts{double(m_cutter->n_cut()), double(m_cutter->n_scheduled())};
        if (m_local)
          parallel::sum(counts);
        line << "; crack growth: " << std::size_t(counts[0]) << " of " << std::size_t(counts[1])
             << " scheduled bonds cut in " << m_cut_seconds << " s";
      }
    if (m_failure)
      {
        const double first = first_break_global();
        const double detached = m_local ? parallel::sum(double(m_failure->n_detached())) :
                                          double(m_failure->n_detached());
        line << "; fracture: " << cut_bonds_global() << " directed bonds broken (s_c = "
             << m_failure->critical_stretch() << "; " << detached
             << " particles detached as too stiff for the step), ";
        if (first >= 0.)
          line << "the first at t = " << first << " s, ";
        line << m_cut_seconds << " s breaking ("
           << std::setprecision(3) << (elapsed > 0. ? 100. * m_cut_seconds / elapsed : 0.)
           << " % of the steps' time)" << std::setprecision(6);
      }
    log(line.str());
  }

  void PdSolver::run_quasi_static()
  {
    const auto &t = m_parameters.time;
    const auto  r = dynamics::dynamic_relaxation(
      *m_forces, m_bc, m_material.density, m_max_eigenvalue, t.relaxation_tolerance,
      t.max_relaxation_steps, m_state.displacement, [this](std::size_t it, double res) {
        std::ostringstream line;
        line << "  relaxation step " << it << "  residual " << res;
        log(line.str());
      });
    m_state.velocity.assign(m_state.displacement.size(), 0.);
    m_state.acceleration.assign(m_state.displacement.size(), 0.);
    m_forces->evaluate(m_state.displacement, m_state.force);
    m_state.time = 0.;
    std::ostringstream line;
    line << "dynamic relaxation converged in " << r.iterations << " steps (residual "
         << r.residual << ")";
    log(line.str());
    if (on_step)
      on_step(m_state);
    output_results();
  }
} // namespace peridsif::solver
