/**
 * The peridsif command-line program.
 *
 *   peridsif pd CASE.prm [--set "Subsection/Entry=value"]... [-o DIR] [--threads N] [--restart DIR]
 *   peridsif fem CASE.prm [--set ...]... [-o DIR] [--restart DIR]
 *   peridsif cross-check CASE.prm [--set ...]... [-o DIR] [--threads N] [--compare-only]
 *   peridsif compare REFERENCE.csv OTHER.csv [--window T0 T1]
 *   peridsif benchmark [CASE.prm] [--set ...]... [--threads N]
 *   peridsif --print-parameters
 *
 * Every error in the input is reported as one line on stderr with exit
 * status 1; an unstable run exits with status 3 after keeping what it wrote.
 */
#include <peridsif/base/exceptions.h>
#include <peridsif/base/parameters.h>
#include <peridsif/base/text.h>
#include <peridsif/coupling/crack_recorder.h>
#include <peridsif/coupling/dsif_parameters.h>
#include <peridsif/coupling/pd_sif_extractor.h>
#include <peridsif/crosscheck/run_cross_check.h>
#include <peridsif/fem/fem_parameters.h>
#include <peridsif/fem/run_fem.h>
#include <peridsif/growth/crack_growth.h>
#include <peridsif/ospd/kernels.h>
#include <peridsif/parallel/communication.h>
#include <peridsif/perf/machine_limits.h>
#include <peridsif/solver/pd_solver.h>

#include <deal.II/base/exceptions.h>
#include <deal.II/base/mpi.h>
#include <deal.II/base/parameter_handler.h>

#include <boost/property_tree/json_parser.hpp>
#include <boost/property_tree/ptree.hpp>

#include <tbb/global_control.h>
#include <tbb/task_arena.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>

namespace
{
  using namespace peridsif;

  const char *usage =
    "usage:\n"
    "  peridsif pd CASE.prm [--set \"Subsection/Entry=value\"]... [-o DIR] [--threads N]\n"
    "              [--restart DIR]\n"
    "  peridsif fem CASE.prm [--set ...]... [-o DIR] [--restart DIR]\n"
    "  peridsif cross-check CASE.prm [--set ...]... [-o DIR] [--threads N] [--compare-only]\n"
    "              [--restart DIR]\n"
    "  (--restart DIR: continue the run in DIR from its last checkpoint, Output/Checkpoint\n"
    "   interval; the case and its --set must be those of the run)\n"
    "  peridsif compare REFERENCE.csv OTHER.csv [--window T0 T1]\n"
    "  peridsif benchmark [CASE.prm] [--set ...]... [--threads N]\n"
    "  peridsif --print-parameters\n"
    "  peridsif --help\n"
    "  (pd, fem and cross-check also run distributed: mpirun -np N peridsif pd|fem|cross-check\n"
    "   CASE.prm ...; --threads per process)\n";

  struct Arguments
  {
    std::string              command;
    std::string              case_file;
    std::vector<std::string> overrides;
    std::string              output_directory;
    unsigned int             threads = 0;
    bool                     compare_only = false;
    std::string              restart_directory; ///< --restart DIR
  };

  Arguments parse_arguments(const int argc, char **argv)
  {
    Arguments args;
    require(argc >= 2, "no command given (see peridsif --help)");
    args.command = argv[1];
    for (int k = 2; k < argc; ++k)
      {
        const std::string a = argv[k];
        auto              value = [&](const std::string &flag) {
          require(k + 1 < argc, flag + " needs a value");
          return std::string(argv[++k]);
        };
        if (a == "--set")
          args.overrides.push_back(value(a));
        else if (a.rfind("--set=", 0) == 0)
          args.overrides.push_back(a.substr(6));
        else if (a == "--compare-only" && args.command == "cross-check")
          args.compare_only = true;
        else if (a == "-o" || a == "--output")
          args.output_directory = value(a);
        else if (a == "--restart" && args.command != "benchmark")
          args.restart_directory = value(a);
        else if (a == "--threads")
          {
            const std::string v = value(a);
            const auto        n = text::to_double(v);
            require(n && *n >= 1. && *n <= 4096. && *n == std::floor(*n),
                    "--threads needs a whole number from 1 to 4096, got '" + v + "'");
            args.threads = static_cast<unsigned int>(*n);
          }
        else if (!a.empty() && a[0] == '-')
          throw Error("unknown option '" + a + "'");
        else if (args.case_file.empty())
          args.case_file = a;
        else
          throw Error("unexpected argument '" + a + "' (one case file only)");
      }
    if (!args.restart_directory.empty())
      {
        require(!args.compare_only, "--restart and --compare-only exclude each other");
        require(std::filesystem::is_directory(args.restart_directory),
                "--restart: '" + args.restart_directory + "' is not a folder of an earlier run");
        std::error_code same_error;
        require(args.output_directory.empty() ||
                  std::filesystem::equivalent(args.output_directory, args.restart_directory,
                                              same_error),
                "--restart continues the run in its own folder: leave out -o or give the same");
        args.output_directory = args.restart_directory;
      }
    return args;
  }

  /// The folder holding cross_check/ and meshes/: the source tree, or the
  /// installed share/peridsif.
  std::string data_directory()
  {
    for (const std::string &dir : {std::string(PERIDSIF_SOURCE_DIR), std::string(PERIDSIF_DATA_DIR)})
      if (std::filesystem::exists(std::filesystem::path(dir) / "cross_check"))
        return dir;
    return PERIDSIF_SOURCE_DIR;
  }

  void write_used_parameters(const dealii::ParameterHandler &prm, const std::string &directory)
  {
    // one file from a distributed run: rank 0's (every process read the same case)
    if (parallel::rank() != 0)
      return;
    std::filesystem::create_directories(directory);
    const auto    file = std::filesystem::path(directory) / "used_parameters.prm";
    std::ofstream out(file);
    require(static_cast<bool>(out), "cannot write '" + file.string() + "'");
    prm.print_parameters(out, dealii::ParameterHandler::PRM);
  }

  /// Every subsection a case file may hold.
  void declare_all(dealii::ParameterHandler &prm) { crosscheck::declare_case_file(prm); }

  /// One subsection of the case file, parsed, with deal.II's errors as one line naming it.
  template <typename Parameters>
  Parameters parse_section(dealii::ParameterHandler &prm, const std::string &case_file,
                           const std::string &section)
  {
    Parameters p;
    try
      {
        p.parse_parameters(prm);
      }
    catch (const dealii::ExceptionBase &e)
      {
        throw Error("case file '" + case_file + "': " + section + ": " + e.get_exc_name());
      }
    return p;
  }

  coupling::DsifParameters parse_dsif(dealii::ParameterHandler &prm, const std::string &case_file)
  {
    return parse_section<coupling::DsifParameters>(prm, case_file, "DSIF");
  }

  growth::CrackGrowthParameters parse_growth(dealii::ParameterHandler &prm,
                                             const std::string        &case_file)
  {
    return parse_section<growth::CrackGrowthParameters>(prm, case_file, "Crack growth");
  }

  int run_pd(const Arguments &args)
  {
    require(!args.case_file.empty(), "pd needs a case file (see peridsif --help)");
    dealii::ParameterHandler prm;
    declare_all(prm);
    const auto        c    = parameters::read_case(prm, args.case_file, args.overrides);
    const auto        dsif = parse_dsif(prm, args.case_file);
    const std::string directory =
      args.output_directory.empty() ? c.output.directory : args.output_directory;
    write_used_parameters(prm, directory);
    solver::PdSolver solver(c, directory);
    const auto       growth = parse_growth(prm, args.case_file);
    solver.set_crack_growth(growth);
    solver.set_checkpointing({c.output.checkpoint_interval, parameters::case_fingerprint(prm),
                              !args.restart_directory.empty()});
    if (growth.spontaneous())
      {
        // the tips are tracked and K extracted at them (pd_dsif.csv too)
        coupling::CrackRecorder recorder(solver, growth, dsif, directory);
        solver.run();
        recorder.finish();
        if (parallel::rank() != 0)
          return 0;
        std::cout << "fracture: ";
        if (recorder.initiation_time() < 0.)
          std::cout << "no crack grew";
        else
          std::cout << "growth first seen at t = " << recorder.initiation_time()
                    << " s, peak tip speed " << recorder.peak_speed()
                    << " m/s (over whole speed windows), " << recorder.tips().size()
                    << " tracked tip(s) at the end, " << recorder.n_joins()
                    << " advance(s) faster than c_d (damage joining a branch: speed restarted)";
        const auto &energy = recorder.fracture_energy();
        std::cout << "; energy to fracture: " << energy.dissipated << " J/m over "
                  << energy.crack_length << " m of tracked crack, "
                  << energy.dissipated_over_Gc_length << " G_c per unit length; G at the tips "
                  << "running at 0.1 c_R or faster, median " << energy.running_G_over_Gc
                  << " G_c (" << energy.n_running_rows << " rows)";
        std::cout << "; DSIF at the tracked tips: " << recorder.n_extractions()
                  << " extractions, " << recorder.n_skipped() << " q-domains skipped, "
                  << recorder.seconds() << " s; pd_dsif.csv, crack_path.csv, damage_map.csv, "
                     "outline.csv, fracture_energy.csv, fracture_summary.csv (plots: scripts/plot_crack.py)"
                  << std::endl;
        std::cout << "results in " << directory << std::endl;
        return 0;
      }
    const auto       extractor =
      coupling::attach_to_solver(solver, dsif, c.peridynamics.horizon(), directory);
    solver.run();
    if (!extractor) // the other ranks of a distributed run
      return 0;
    std::cout << "DSIF: " << extractor->n_extractions() << " extractions, "
              << extractor->extraction_seconds() << " s";
    if (solver.local_particles()) // the near-tip particles every process holds
      std::cout << " for rank 0's share, from " << extractor->n_particles()
                << " particles near the tips";
    std::cout << " (set-up "
              << extractor->setup_seconds() << " s";
    if (solver.growth())
      std::cout << ", " << extractor->n_rebuilds() << " rebuilds of a running tip's samples";
    std::cout << "); pd_dsif.csv" << std::endl;
    std::cout << "results in " << directory << std::endl;
    return 0;
  }

  int run_fem(const Arguments &args)
  {
    require(!args.case_file.empty(), "fem needs a case file (see peridsif --help)");
    dealii::ParameterHandler prm;
    declare_all(prm);
    const auto          c    = parameters::read_case(prm, args.case_file, args.overrides);
    const auto          dsif = parse_dsif(prm, args.case_file);
    auto                f    = parse_section<fem::FemParameters>(prm, args.case_file, "FEM");
    f.validate();
    const auto growth = parse_growth(prm, args.case_file);
    const std::string directory =
      args.output_directory.empty() ? c.output.directory : args.output_directory;
    write_used_parameters(prm, directory);
    fem::DsifOutputOptions options;
    options.domains              = dsif.domains;
    options.normalisation_length = dsif.normalisation_length;
    options.reference_stress     = dsif.reference_stress;
    options.output_interval      = dsif.output_interval;
    const auto summary           = fem::run_fem(
      c, f, options, directory, growth,
      {c.output.checkpoint_interval, parameters::case_fingerprint(prm), !args.restart_directory.empty()});
    if (parallel::rank() != 0) // one summary from a distributed run
      return 0;
    std::cout << "peridsif fem: " << summary.n_dofs << " DoFs, " << summary.n_steps
              << " steps of " << summary.time_step << " s, " << summary.seconds_per_step
              << " s per step, " << summary.total_seconds << " s in all; fem_dsif.csv"
              << std::endl;
    std::cout << "results in " << directory << std::endl;
    return 0;
  }

  int run_cross_check(const Arguments &args)
  {
    require(!args.case_file.empty(), "cross-check needs a case file (see peridsif --help)");
    crosscheck::CrossCheckOptions options;
    options.case_file        = args.case_file;
    options.overrides        = args.overrides;
    options.output_directory = args.output_directory;
    options.compare_only     = args.compare_only;
    options.restart          = !args.restart_directory.empty();
    const auto outcome       = crosscheck::run_cross_check(options);
    if (parallel::rank() != 0) // rank 0 compares, reports and draws
      return 0;
    std::cout << crosscheck::summary_text(outcome) << std::flush;
    // Everything else is written; missing plots are an error all the same.
    require(outcome.plot_error.empty(), "plots not written: " + outcome.plot_error);
    return 0;
  }

  /// Two DSIF histories (pd_dsif.csv or fem_dsif.csv) compared on the
  /// reference's output times: RMS and largest difference per tip and mode.
  int run_compare(const int argc, char **argv)
  {
    std::vector<std::string> files;
    std::optional<crosscheck::Window> window;
    for (int k = 2; k < argc; ++k)
      {
        const std::string a = argv[k];
        if (a == "--window")
          {
            require(k + 2 < argc, "--window needs two times (s)");
            const auto t0 = text::to_double(argv[k + 1]), t1 = text::to_double(argv[k + 2]);
            require(t0 && t1 && *t0 <= *t1, "--window needs two increasing times (s)");
            window = crosscheck::Window{*t0, *t1};
            k += 2;
          }
        else if (!a.empty() && a[0] == '-')
          throw Error("unknown option '" + a + "' of compare");
        else
          files.push_back(a);
      }
    require(files.size() == 2, "compare needs two DSIF histories (see peridsif --help)");
    const crosscheck::DsifHistory reference(files[0]);
    std::vector<std::pair<std::string, crosscheck::DsifHistory>> other;
    other.emplace_back("other", crosscheck::DsifHistory(files[1]));
    for (std::size_t k = 0; k < 2; ++k)
      require((k == 0 ? reference : other.front().second).times().size() >= 2,
              "'" + files[k] + "' holds one output time only: compare needs two or more");
    const auto  &t        = reference.times();
    const double interval = t.size() > 1 ? (t.back() - t.front()) / double(t.size() - 1) : 1.;
    const crosscheck::Comparison c(reference, other, crosscheck::CrossCheckParameters(),
                                   window.value_or(crosscheck::Window{t.front(), t.back()}),
                                   interval, crosscheck::AnalyticReference());
    std::cout << "compare: " << files[1] << " against " << files[0] << ", q-domain "
              << reference.domains().front() << ", " << c.window().start * 1e6 << " to "
              << c.window().end * 1e6 << " us (fractions of the reference's peak)\n"
              << "tip mode  rms_difference  max_difference  peak  peak_time_us  "
                 "reference_peak  reference_peak_time_us\n";
    for (const auto &m : c.metrics())
      std::cout << m.tip + 1 << ' ' << crosscheck::mode_name(m.mode) << ' ' << m.difference.rms
                << ' ' << m.difference.max << ' ' << m.pd_peak.value << ' '
                << m.pd_peak.time * 1e6 << ' ' << m.fem_peak.value << ' '
                << m.fem_peak.time * 1e6 << '\n';
    return 0;
  }

  /// The processor time of this process so far (s), all threads.
  double process_cpu_seconds()
  {
    rusage usage;
    getrusage(RUSAGE_SELF, &usage);
    return double(usage.ru_utime.tv_sec + usage.ru_stime.tv_sec) +
           1e-6 * double(usage.ru_utime.tv_usec + usage.ru_stime.tv_usec);
  }

  int run_benchmark(const Arguments &args)
  {
    const std::string case_file =
      args.case_file.empty() ?
        (std::filesystem::path(data_directory()) / "cross_check" / "inclined_crack.prm").string() :
        args.case_file;
    dealii::ParameterHandler prm;
    declare_all(prm);
    const auto       c = parameters::read_case(prm, case_file, args.overrides);
    solver::PdSolver solver(c, "");
    // spontaneous fracture: the bond layout of a breaking run, and the cost
    // of the breaking measured below
    const auto growth = parse_growth(prm, case_file);
    if (growth.spontaneous())
      solver.set_crack_growth(growth);
    const auto       t0 = std::chrono::steady_clock::now();
    solver.setup();
    const double setup_time =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const std::size_t n_particles = solver.volumes().size();
    const std::size_t n_bonds     = solver.bonds().n_bonds();
    const auto &bl = solver.bonds();
    const std::size_t n_stencil =
      std::count(bl.on_stencil.begin(), bl.on_stencil.end(), std::uint8_t(1));
    const std::size_t n_blocks =
      std::count(bl.contiguous_block.begin(), bl.contiguous_block.end(), std::uint8_t(1));
    const std::size_t n_interior =
      std::count(bl.interior_block.begin(), bl.interior_block.end(), std::uint8_t(1));
    std::size_t n_padded_blocks = 0, n_padded_others = 0;
    for (std::size_t block = 0; block < bl.padded_index.size(); ++block)
      if (bl.padded_index[block] != bonds::BondList::not_padded)
        {
          ++n_padded_blocks;
          if (block >= bl.contiguous_block.size() || !bl.contiguous_block[block])
            ++n_padded_others;
        }
    std::cout << "benchmark: " << case_file << ": " << n_particles << " particles, " << n_bonds
              << " bonds (" << c.peridynamics.arrangement << ", d = "
              << c.peridynamics.particle_spacing << " m), " << bl.bytes_per_bond()
              << " bytes per bond (all bond arrays, padding included), set up in " << setup_time
              << " s; " << n_stencil << " particles on the lattice stencil, "
              << n_blocks * bonds::BondList::block_size << " in contiguous blocks ("
              << n_interior * bonds::BondList::block_size << " of them interior), "
              << n_padded_blocks * bonds::BondList::block_size << " in padded blocks ("
              << n_padded_others * bonds::BondList::block_size << " of them outside contiguous "
              << "blocks; " << bl.slot_offset.size() * bonds::BondList::block_size
              << " padded slots)" << std::endl;

    // A smooth displacement field, so that every bond does real work.
    std::vector<double> u(2 * n_particles), f, f_reference;
    for (std::size_t i = 0; i < n_particles; ++i)
      {
        const double x = solver.positions()[2 * i], y = solver.positions()[2 * i + 1];
        u[2 * i]     = 1e-6 * std::sin(1e3 * x + 2e3 * y);
        u[2 * i + 1] = 1e-6 * std::cos(3e3 * x - 1e3 * y);
      }
    std::vector<unsigned int> thread_counts;
    if (args.threads > 0)
      thread_counts = {args.threads};
    else
      for (const auto &t : parameters::split_list(c.benchmark.threads))
        thread_counts.push_back(std::stoul(t));
    std::string last;
    for (const unsigned int threads : thread_counts)
      {
        tbb::task_arena arena(static_cast<int>(threads));
        double          seconds = 0., cpu_seconds = 0.;
        arena.execute([&] {
          solver.forces().evaluate(u, f); // warm-up
          const double cpu_start = process_cpu_seconds();
          const auto   start     = std::chrono::steady_clock::now();
          for (unsigned int s = 0; s < c.benchmark.steps; ++s)
            solver.forces().evaluate(u, f);
          seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
          cpu_seconds = process_cpu_seconds() - cpu_start;
        });
        if (f_reference.empty())
          f_reference = f;
        double max_difference = 0., max_force = 0.;
        for (std::size_t k = 0; k < f.size(); ++k)
          {
            max_difference = std::max(max_difference, std::abs(f[k] - f_reference[k]));
            max_force      = std::max(max_force, std::abs(f_reference[k]));
          }
        const double rate = 2. * double(n_bonds) * c.benchmark.steps / seconds;
        if (auto *failure = solver.bond_failure())
          {
            // Bond breaking on top of the force loop: the stretch screen in
            // the force pass, then the exact test of the blocks it flags
            // (few in a run: those near the tips), against the same loop
            // unscreened.
            auto       &forces = solver.forces();
            double      plain = 0., screened = 0., tested = 0.;
            std::size_t n_flagged = 0;
            arena.execute([&] {
              const auto time = [&](auto &&body) {
                const auto start = std::chrono::steady_clock::now();
                for (unsigned int s = 0; s < c.benchmark.steps; ++s)
                  body();
                return std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
                  .count();
              };
              forces.screen_stretch(0.);
              plain = time([&] { forces.evaluate(u, f); });
              forces.screen_stretch(failure->screen_threshold());
              screened = time([&] { forces.evaluate(u, f); });
              tested   = time([&] {
                forces.evaluate(u, f);
                failure->find(u, forces.screened_blocks());
              });
              for (const auto flag : forces.screened_blocks())
                n_flagged += flag;
            });
            std::cout << "  threads " << threads << ": bond breaking (Crack growth/Mode = "
                      << "spontaneous): force loop " << plain / c.benchmark.steps
                      << " s, with the stretch screen " << screened / c.benchmark.steps
                      << " s (+" << 100. * (screened - plain) / plain
                      << " %), with the screen and the exact test of the " << n_flagged
                      << " flagged blocks " << tested / c.benchmark.steps << " s (+"
                      << 100. * (tested - plain) / plain << " %)" << std::endl;
          }
        std::ostringstream line;
        line << "bond_evals_per_second=" << rate << " threads=" << threads
             << " cpu_share=" << cpu_seconds / (seconds * threads)
             << " particles=" << n_particles << " bonds=" << n_bonds;
        // On a shared machine the threads may not get their cores: the
        // processor time they got says how far (TBB's idle workers spin a
        // little, so a share somewhat above 1 can happen).
        std::cout << "  threads " << threads << ": " << c.benchmark.steps << " force evaluations in "
                  << seconds << " s, " << c.benchmark.steps / seconds
                  << " steps/s, max |f - f(1st thread count)| / max |f| = "
                  << (max_force > 0. ? max_difference / max_force : 0.) << "; processor time "
                  << cpu_seconds << " s, " << cpu_seconds / (seconds * threads)
                  << " of the threads' wall time" << std::endl;
        // The physical limits of this loop, measured now with as many
        // threads: the bytes it must stream at the STREAM bandwidth, and its
        // flops at the multiply-add peak (ospd::bond_loop_cost: a model).
        const auto   cost      = ospd::bond_loop_cost(bl);
        const double bandwidth = perf::stream_triad_bandwidth(threads);
        const double peak      = perf::peak_flops(threads);
        const double bytes     = cost.bytes / cost.bond_evaluations;
        const double flops     = cost.flops / cost.bond_evaluations;
        std::cout << "  threads " << threads << ": limits: memory " << bandwidth * 1e-9
                  << " GB/s (STREAM triad) / " << bytes << " bytes per bond evaluation = "
                  << bandwidth / bytes << " bond evaluations/s, reached "
                  << 100. * rate * bytes / bandwidth << " %; compute " << peak * 1e-9
                  << " GFlop/s (multiply-add peak) / " << flops << " flops per bond evaluation = "
                  << peak / flops << " bond evaluations/s, reached " << 100. * rate * flops / peak
                  << " %" << std::endl;
        line << " memory_fraction=" << rate * bytes / bandwidth
             << " compute_fraction=" << rate * flops / peak;
        last = line.str();
        if (threads != thread_counts.back())
          std::cout << last << std::endl;
        if (threads == thread_counts.back() && c.benchmark.run_steps > 0 &&
            !growth.spontaneous() && c.time.analysis == "dynamic")
          {
            // One complete step: the case's own run, cut to Run steps
            // steps, with the DSIF of the case (no fields written), against
            // the force evaluation alone at this thread count.
            auto cut = c;
            cut.time.end_time =
              std::min(c.time.end_time, (c.benchmark.run_steps + 0.5) * solver.time_step());
            cut.output.write_fields = false;
            const auto directory =
              std::filesystem::temp_directory_path() /
              ("peridsif-benchmark-" + std::to_string(::getpid()));
            // the run's files go, whether it ends or throws
            const struct Scratch
            {
              std::filesystem::path path;
              ~Scratch()
              {
                std::error_code ignored;
                std::filesystem::remove_all(path, ignored);
              }
            } scratch{directory};
            solver::PdSolver run(cut, directory.string());
            run.set_crack_growth(growth);
            std::shared_ptr<coupling::PdSifExtractor> extractor;
            arena.execute([&] {
              run.setup();
              extractor = coupling::attach_to_solver(run, parse_dsif(prm, case_file),
                                                     c.peridynamics.horizon(), directory.string());
              run.run();
            });
            const double per_step = run.loop_seconds() / double(run.n_steps());
            const double force    = seconds / c.benchmark.steps;
            std::cout << "  threads " << threads << ": one complete step of the run (" << run.n_steps()
                      << " steps: forces, integration, boundary conditions, "
                      << (extractor ? extractor->n_extractions() : std::size_t(0))
                      << " DSIF extractions) " << per_step << " s against " << force
                      << " s for the force evaluation alone: " << per_step / force
                      << " times; the DSIF " << run.callback_seconds() / run.n_steps()
                      << " s per step" << std::endl;
            last += " step_over_force=" + std::to_string(per_step / force);
          }
      }
    std::cout << last << std::endl;
    return 0;
  }

  /// deal.II's tree keys escape every character but letters and digits as _XX.
  std::string demangle(const std::string &key)
  {
    std::string name;
    for (std::size_t k = 0; k < key.size(); ++k)
      if (key[k] == '_' && k + 2 < key.size() + 0 && std::isxdigit(key[k + 1]) &&
          std::isxdigit(key[k + 2]))
        {
          name += static_cast<char>(std::stoi(key.substr(k + 1, 2), nullptr, 16));
          k += 2;
        }
      else
        name += key[k];
    return name;
  }

  void print_tree(const boost::property_tree::ptree &tree, const std::string &indent)
  {
    for (const auto &[key, child] : tree)
      {
        if (child.count("value") && child.count("documentation"))
          {
            std::cout << indent << "# " << child.get<std::string>("documentation") << "\n"
                      << indent << "# range: " << child.get<std::string>("pattern_description")
                      << "\n"
                      << indent << "set " << demangle(key) << " = "
                      << child.get<std::string>("default_value") << "\n\n";
          }
        else
          {
            std::cout << indent << "subsection " << demangle(key) << "\n";
            print_tree(child, indent + "  ");
            std::cout << indent << "end\n\n";
          }
      }
  }

  /// Every entry with its default, range and documentation (units in the
  /// documentation), as a case file a user can start from.
  int print_parameters()
  {
    dealii::ParameterHandler prm;
    declare_all(prm);
    std::stringstream json;
    prm.print_parameters(json, dealii::ParameterHandler::JSON);
    boost::property_tree::ptree tree;
    boost::property_tree::read_json(json, tree);
    std::cout << "# PeriDSIF case-file entries: default, range and meaning of each.\n\n";
    print_tree(tree, "");
    return 0;
  }
} // namespace

namespace
{
  /// The value of --threads in @p argv (0 if absent or not a number).
  unsigned int threads_argument(const int argc, char **argv)
  {
    for (int k = 1; k + 1 < argc; ++k)
      if (std::string(argv[k]) == "--threads")
        {
          const auto n = peridsif::text::to_double(argv[k + 1]);
          if (n && *n >= 1. && *n <= 4096. && *n == std::floor(*n))
            return static_cast<unsigned int>(*n);
        }
    return 0;
  }

  int run(int argc, char **argv);
} // namespace

int main(int argc, char **argv)
{
  // MPI only when an MPI launcher started the program: a plain run stays a
  // plain process. Threads per process: --threads, else deal.II shares the
  // cores among the processes of the node.
  std::optional<dealii::Utilities::MPI::MPI_InitFinalize> mpi;
  if (peridsif::parallel::launched_by_mpi())
    {
      const unsigned int threads = threads_argument(argc, argv);
      mpi.emplace(argc, argv, threads > 0 ? threads : dealii::numbers::invalid_unsigned_int);
      peridsif::parallel::start();
    }
  return run(argc, argv);
}

namespace
{
int run(int argc, char **argv)
{
  using peridsif::parallel::report_error;
  try
    {
      Arguments args;
      if (argc >= 2 && (std::string(argv[1]) == "--help" || std::string(argv[1]) == "-h"))
        {
          std::cout << usage;
          return 0;
        }
      if (argc >= 2 && std::string(argv[1]) == "--print-parameters")
        return print_parameters();
      if (argc >= 2 && std::string(argv[1]) == "compare")
        return run_compare(argc, argv);
      args = parse_arguments(argc, argv);
      std::optional<tbb::global_control> threads;
      if (args.threads > 0 && args.command != "benchmark")
        threads.emplace(tbb::global_control::max_allowed_parallelism, args.threads);
      if (args.command == "benchmark" && parallel::n_ranks() > 1)
        throw Error("peridsif benchmark runs on one process (run it without mpirun)");
      if (args.command == "pd")
        return run_pd(args);
      if (args.command == "benchmark")
        return run_benchmark(args);
      if (args.command == "fem")
        return run_fem(args);
      if (args.command == "cross-check")
        return run_cross_check(args);
      throw Error("unknown command '" + args.command + "' (see peridsif --help)");
    }
  catch (const peridsif::InstabilityError &e)
    {
      return report_error("peridsif: error: " + text::one_line(e.what()), 3);
    }
  catch (const peridsif::Error &e)
    {
      return report_error("peridsif: error: " + text::one_line(e.what()), 1);
    }
  catch (const dealii::ExceptionBase &e)
    {
      return report_error("peridsif: error: " + text::one_line(e.get_exc_name()), 1);
    }
  catch (const std::exception &e)
    {
      return report_error("peridsif: error: " + text::one_line(e.what()), 1);
    }
  catch (...)
    {
      return report_error("peridsif: error: unknown exception", 1);
    }
}
} // namespace
