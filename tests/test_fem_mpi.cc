/**
 * @file test_fem_mpi.cc
 * The distributed FEM model (issue 11, part 4): coarse case 1 (dynamic,
 * stationary crack, and quasi-static) with 1, 2 and 3 MPI processes gives
 * the same K, and the distributed run on one process agrees with the
 * one-process model; the fields come in pieces (a .pvtu record per output
 * time, listed in the .pvd) that add up to the one-process files; a bad
 * input under MPI stops every process with one line.
 *
 * Also coarse case 5 (a prescribed running crack: the ties and their Schur
 * complement) on 1, 2 and 3 processes against one, and its checkpoints: a run
 * on 2 processes killed after its first checkpoint, restarted on 2, on 3 and
 * without MPI.
 *
 * And FEM/Solver = cg-amg (CG with BoomerAMG under MPI, with Trilinos ML on
 * one process) on 2 processes against one and against the direct solver.
 *
 * One executable, two roles: `test_fem_mpi --run MODE DIR [ANALYSIS [EDGE
 * [ELEMENT_SIZE FIELD_INTERVAL THREADS]]]` is one run of case 1 into DIR
 * (`--run MODE DIR running [checkpoint|restart]`: of coarse case 5, with
 * checkpoints every 2 us, or restarted from DIR's checkpoint; ANALYSIS short
 * or cg-amg: dynamic to 8 us without fields, direct or cg-amg)
 * (coarse unless ELEMENT_SIZE is given; MODE serial: run_fem() without MPI,
 * as the program without mpirun; distributed: MPI started, run_fem_distributed();
 * dispatch: MPI started, run_fem(), which goes distributed on more than one
 * process); without --run it is the GoogleTest suite, which starts those runs
 * with mpirun (PERIDSIF_MPIRUN) and compares their fem_dsif.csv. ctest label: mpi.
 */
#include <peridsif/base/exceptions.h>
#include <peridsif/base/parameters.h>
#include <peridsif/fem/fem_parameters.h>
#include <peridsif/fem/run_fem.h>
#include <peridsif/fracture/q_domain.h>

#include <peridsif/growth/crack_growth.h>

#include <deal.II/base/mpi.h>
#include <deal.II/base/multithread_info.h>
#include <deal.II/base/parameter_handler.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <sys/wait.h>

using namespace peridsif;
namespace fs = std::filesystem;

namespace
{
  const std::string meshes = std::string(PERIDSIF_SOURCE_DIR) + "/meshes/";
  std::string       self; // this executable

  /// Case 1 of CASES.md (as in test_fem), 16 us, fields at 8 us.
  parameters::Case case_1(const std::string &analysis, const std::string &top_edge)
  {
    parameters::Case c;
    c.geometry.mesh_file       = meshes + "inclined_crack.geo";
    c.geometry.crack_groups    = {"crack"};
    c.material.youngs_modulus  = 199.992e9;
    c.material.poissons_ratio  = 0.3;
    c.material.density         = 5000.;
    c.material.plane_condition = PlaneCondition::strain;
    c.loads.tractions          = {{top_edge, 0., 1e6}, {"bottom", 0., -1e6}};
    c.loads.time_function      = "heaviside";
    c.time.analysis            = analysis;
    c.time.end_time            = 16e-6;
    c.output.write_fields      = true;
    c.output.field_interval    = 8e-6;
    return c;
  }

  /// Coarse: Q2, 2 mm elements, 0.2 mm at the tips (a few seconds).
  fem::FemParameters coarse_fem()
  {
    fem::FemParameters f;
    f.element_size     = 2e-3;
    f.tip_element_size = 2e-4;
    return f;
  }

  /// Domains A, B, C of case 1, a row every 0.1 us, every double exactly (17 digits).
  fem::DsifOutputOptions dsif_options()
  {
    fem::DsifOutputOptions d;
    d.domains = {fracture::QDomain::make_circle("B", 1.2e-3, 1.4e-3),
                 fracture::QDomain::make_circle("A", 0.8e-3, 1.0e-3),
                 fracture::QDomain::make_square("C", 1.5e-3, 1.7e-3)};
    d.normalisation_length = 7.07e-3;
    d.reference_stress     = 1e6;
    d.output_interval      = 1e-7;
    d.significant_digits   = 17;
    return d;
  }

  /**
   * Coarse case 5 of CASES.md (cross_check/running_crack.prm as test_cli's
   * restart test runs it): 160 x 60 mm, the edge crack's tip at the origin
   * runs along +x at 0.3 c_R from 5.09 us; Q1, 2 mm elements, 0.5 mm along
   * the path, Courant 0.125 (235 steps to 8 us), domain B, a row every 0.2 us.
   */
  void running_case(parameters::Case &c, fem::FemParameters &f, fem::DsifOutputOptions &d,
                    growth::CrackGrowthParameters &g)
  {
    c                       = case_1("dynamic", "top");
    c.geometry.mesh_file    = meshes + "running_crack.geo";
    c.time.end_time         = 8e-6;
    c.output.field_interval = 4e-6;
    f                       = coarse_fem();
    f.degree                = 1;
    f.tip_element_size      = 5e-4;
    f.courant_number        = 0.125;
    d                       = dsif_options();
    d.domains               = {fracture::QDomain::make_circle("B", 2.4e-3, 3.2e-3)};
    d.normalisation_length  = 0.08;
    d.output_interval       = 2e-7;
    dealii::ParameterHandler prm;
    growth::CrackGrowthParameters::declare_parameters(prm);
    prm.parse_input_from_string("subsection Crack growth\n set Mode = prescribed\n set Tips = 1\n"
                                " set Start time = 5.0883926e-6\n set Speed = 1091.2618\n"
                                " set Path = straight\nend\n");
    g.parse_parameters(prm);
  }

  /// One run (the child role); exit status 1 on an Error (one line from rank 0), 3 on an instability.
  int child(int argc, char **argv)
  {
    const std::string mode     = argv[2];
    const std::string dir      = argv[3];
    const std::string analysis = argc > 4 ? argv[4] : "dynamic";
    const std::string top      = argc > 5 ? argv[5] : "top";
    // for timings: the element size, the field interval and the threads per process
    const double       element_size   = argc > 6 ? std::stod(argv[6]) : coarse_fem().element_size;
    const double       field_interval = argc > 7 ? std::stod(argv[7]) : 8e-6;
    const unsigned int threads        = argc > 8 ? std::stoul(argv[8]) : 1;
    std::optional<dealii::Utilities::MPI::MPI_InitFinalize> mpi;
    if (mode != "serial")
      mpi.emplace(argc, argv, threads);
    else if (argc > 8)
      dealii::MultithreadInfo::set_thread_limit(threads);
    const bool root = !mpi || dealii::Utilities::MPI::this_mpi_process(MPI_COMM_WORLD) == 0;
    try
      {
        if (analysis == "running")
          {
            parameters::Case              c;
            fem::FemParameters            f;
            fem::DsifOutputOptions        d;
            growth::CrackGrowthParameters g;
            running_case(c, f, d, g);
            fem::FemCheckpointOptions checkpoint;
            checkpoint.case_fingerprint = "coarse case 5";
            checkpoint.interval         = top == "top" ? 0. : 2e-6;
            checkpoint.restart          = top == "restart";
            if (mode == "distributed")
              fem::run_fem_distributed(c, f, d, dir, g, checkpoint);
            else
              fem::run_fem(c, f, d, dir, g, checkpoint);
            return 0;
          }
        // short, cg-amg: dynamic, 8 us, no fields (direct, cg-amg)
        const bool short_run    = analysis == "short" || analysis == "cg-amg";
        auto c                  = case_1(short_run ? "dynamic" : analysis, top);
        c.output.field_interval = field_interval;
        auto f                  = coarse_fem();
        if (short_run)
          {
            c.time.end_time       = 8e-6;
            c.output.write_fields = false;
          }
        if (analysis == "cg-amg")
          f.solver = "cg-amg";
        if (const char *tolerance = std::getenv("PERIDSIF_TEST_SOLVER_TOLERANCE"))
          f.solver_tolerance = std::stod(tolerance); // to see the cg-amg test fail
        if (argc > 6)
          {
            f.element_size     = element_size;
            f.tip_element_size = 1e-4;
          }
        if (mode == "distributed")
          fem::run_fem_distributed(c, f, dsif_options(), dir);
        else
          fem::run_fem(c, f, dsif_options(), dir);
      }
    catch (const InstabilityError &e)
      {
        if (root)
          std::cerr << "error: " << e.what() << std::endl;
        return 3;
      }
    catch (const Error &e)
      {
        if (root)
          std::cerr << "error: " << e.what() << std::endl;
        return 1;
      }
    return 0;
  }

  fs::path scratch(const std::string &name)
  {
    const fs::path path = fs::temp_directory_path() / ("peridsif-test-fem-mpi-" + name);
    fs::remove_all(path);
    fs::create_directories(path);
    return path;
  }

  /// Run `self --run ARGS` under mpirun -np @p n (0: without mpirun); output into @p log.
  int run(const unsigned int n, const std::string &arguments, const fs::path &log)
  {
    std::string command = "timeout 600 ";
    if (n > 0)
      command += std::string(PERIDSIF_MPIRUN) + " --allow-run-as-root --oversubscribe -np " +
                 std::to_string(n) + " ";
    command += "'" + self + "' --run " + arguments + " > '" + log.string() + "' 2>&1";
    const int status = std::system(command.c_str());
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }

  /**
   * Run `self --run ARGS` under mpirun -np @p n (0: without mpirun) in a
   * session of its own and SIGKILL the whole session (mpirun and its
   * processes) as soon as @p marker exists (polled every 20 ms); false if
   * the run ended first.
   */
  bool run_and_kill_after(const unsigned int n, const std::string &arguments, const fs::path &marker,
                          const fs::path &log)
  {
    const std::string mpirun = n > 0 ? std::string(PERIDSIF_MPIRUN) +
                                         " --allow-run-as-root --oversubscribe -np " +
                                         std::to_string(n) + " " :
                                       "";
    const std::string script =
      "setsid " + mpirun + "'" + self + "' --run " + arguments + " > '" + log.string() +
      "' 2>&1 & pid=$!; while [ ! -e '" + marker.string() + "' ]; do kill -0 $pid 2> /dev/null " +
      "|| exit 1; sleep 0.02; done; pkill -KILL -s $pid; wait $pid 2> /dev/null; " +
      "n=0; while pgrep -s $pid > /dev/null && [ $n -lt 3000 ]; do sleep 0.02; n=$((n + 1)); " +
      "done; exit 0";
    const fs::path file = log.string() + ".sh";
    std::ofstream(file) << script << '\n';
    return std::system(("bash '" + file.string() + "'").c_str()) == 0;
  }

  std::string read_file(const fs::path &file)
  {
    std::ifstream     in(file);
    std::stringstream text;
    text << in.rdbuf();
    return text.str();
  }

  std::size_t count_of(const std::string &text, const std::string &what)
  {
    std::size_t count = 0;
    for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1))
      ++count;
    return count;
  }

  struct Row
  {
    std::string         key;    ///< time, tip, domain as written
    std::vector<double> values; ///< K_I, K_II, K_I_norm, K_II_norm
    std::string         tip;    ///< tip_x, tip_y, speed as written
  };

  std::vector<Row> read_csv(const fs::path &file, std::string &header)
  {
    std::ifstream in(file);
    std::getline(in, header);
    std::vector<Row> rows;
    std::string      line;
    while (std::getline(in, line))
      {
        std::vector<std::string> fields;
        std::stringstream        s(line);
        std::string              field;
        while (std::getline(s, field, ','))
          fields.push_back(field);
        if (fields.size() != 10)
          continue;
        Row r;
        r.key = fields[0] + "," + fields[1] + "," + fields[2];
        for (int k = 3; k < 7; ++k)
          r.values.push_back(std::stod(fields[k]));
        r.tip = fields[7] + "," + fields[8] + "," + fields[9];
        rows.push_back(r);
      }
    return rows;
  }

  /// The largest |K| (K_I and K_II, Pa m^0.5) of @p rows.
  double peak(const std::vector<Row> &rows)
  {
    double p = 0.;
    for (const Row &r : rows)
      p = std::max({p, std::abs(r.values[0]), std::abs(r.values[1])});
    return p;
  }

  /// The largest difference of K_I, K_II (and the normalised ones times their
  /// scale) between @p a and @p b, as a fraction of @p scale; the rows must match.
  double max_difference(const std::vector<Row> &a, const std::vector<Row> &b, const double scale)
  {
    EXPECT_EQ(a.size(), b.size());
    double worst = 0.;
    const double norm = 1e6 * std::sqrt(M_PI * 7.07e-3);
    for (std::size_t k = 0; k < std::min(a.size(), b.size()); ++k)
      {
        EXPECT_EQ(a[k].key, b[k].key) << "row " << k;
        EXPECT_EQ(a[k].tip, b[k].tip) << "row " << k;
        for (int c = 0; c < 4; ++c)
          worst = std::max(worst, std::abs(a[k].values[c] - b[k].values[c]) * (c < 2 ? 1. : norm) / scale);
      }
    return worst;
  }

  /// The value of the attribute @p name of the first element at or after @p at in @p text.
  std::string attribute(const std::string &text, const std::string &name, std::size_t &at)
  {
    at = text.find(name + "=\"", at);
    if (at == std::string::npos)
      return "";
    const std::size_t begin = at + name.size() + 2;
    at                      = text.find('"', begin);
    return text.substr(begin, at - begin);
  }

  /// The NumberOfPoints and NumberOfCells of a .vtu (summed over its pieces).
  std::array<long, 2> vtu_size(const fs::path &file)
  {
    const std::string   text = read_file(file);
    std::array<long, 2> n{{0, 0}};
    for (std::size_t at = 0; at != std::string::npos;)
      {
        const std::string points = attribute(text, "NumberOfPoints", at);
        if (points.empty())
          break;
        n[0] += std::stol(points);
        n[1] += std::stol(attribute(text, "NumberOfCells", at));
      }
    return n;
  }

  /// The files named by the attribute @p name (file or Source) in @p index, in order.
  std::vector<std::string> listed(const fs::path &index, const std::string &name)
  {
    const std::string        text = read_file(index);
    std::vector<std::string> files;
    for (std::size_t at = 0;;)
      {
        const std::string file = attribute(text, name, at);
        if (file.empty())
          return files;
        files.push_back(file);
      }
  }
} // namespace

TEST(FemMpi, Case1SameKOnOneTwoAndThreeProcesses)
{
  // Coarse case 1 (dynamic, stationary crack, Q2, 2 mm / 0.2 mm elements,
  // 16 us, domains B, A, C, a row every 0.1 us, 17 digits): the one-process
  // model (no MPI), the distributed model on 1 process, and run_fem() under
  // mpirun -np 2 and 3 (distributed). The distributed K are summed in the
  // one-process order of the samples (gathered to rank 0, sorted by the cells'
  // active index), so K differs between process counts only by the round-off
  // of the MUMPS solves (another partition numbers the DoFs, and so orders
  // the factorisation, differently): the bound, 1e-10 of the peak
  // |K|. The distributed model on 1 process against the one-process model
  // (CHOLMOD's Cholesky factor against MUMPS's, the initial a_0 by CG to
  // 1e-13 in both): round-off of two direct solvers, the same bound.
  const fs::path dir = scratch("case1");
  ASSERT_EQ(run(0, "serial '" + (dir / "serial").string() + "'", dir / "serial.log"), 0)
    << read_file(dir / "serial.log");
  ASSERT_EQ(run(1, "distributed '" + (dir / "np1").string() + "'", dir / "np1.log"), 0)
    << read_file(dir / "np1.log");
  ASSERT_EQ(run(2, "dispatch '" + (dir / "np2").string() + "'", dir / "np2.log"), 0)
    << read_file(dir / "np2.log");
  ASSERT_EQ(run(3, "dispatch '" + (dir / "np3").string() + "'", dir / "np3.log"), 0)
    << read_file(dir / "np3.log");
  std::cout << read_file(dir / "np2.log");

  std::string header_serial, header;
  const auto  serial = read_csv(dir / "serial" / "fem_dsif.csv", header_serial);
  const auto  np1    = read_csv(dir / "np1" / "fem_dsif.csv", header);
  EXPECT_EQ(header, header_serial);
  const auto np2 = read_csv(dir / "np2" / "fem_dsif.csv", header);
  EXPECT_EQ(header, header_serial);
  const auto np3 = read_csv(dir / "np3" / "fem_dsif.csv", header);
  EXPECT_EQ(header, header_serial);
  // 161 output times x 2 tips x 3 domains
  EXPECT_EQ(serial.size(), 161u * 6u);
  const double p = peak(serial);
  EXPECT_GT(p, 1e5);
  const double d1s = max_difference(np1, serial, p), d21 = max_difference(np2, np1, p),
               d31 = max_difference(np3, np1, p), d32 = max_difference(np3, np2, p);
  std::cout << "peak |K| " << p << " Pa m^0.5; largest difference / peak: np1 vs serial " << d1s
            << ", np2 vs np1 " << d21 << ", np3 vs np1 " << d31 << ", np3 vs np2 " << d32 << "\n";
  EXPECT_LT(d1s, 1e-10);
  EXPECT_LT(d21, 1e-10);
  EXPECT_LT(d31, 1e-10);
  EXPECT_LT(d32, 1e-10);
  // The log of each run has one set of progress lines (rank 0's).
  const std::string log2 = read_file(dir / "np2.log");
  EXPECT_NE(log2.find("on 2 MPI processes"), std::string::npos) << log2;
  EXPECT_EQ(count_of(log2, "FEM: Newmark"), 1u) << log2;
  // The fields: the one-process run writes fem_fields_000K.vtu, the
  // distributed runs on N processes fem_fields_000K.pvtu, each the record of
  // N pieces fem_fields_000K.R.vtu (process R's cells), all listed in
  // fem_fields.pvd at the same times. Each cell is a patch of its own in
  // both, so the pieces hold as many points and cells as the one-process
  // file, which fails if a cell is missing or written twice.
  for (const char *name : {"fem_fields.pvd", "fem_fields_0000.vtu", "fem_fields_0001.vtu", "fem_fields_0002.vtu"})
    EXPECT_TRUE(fs::is_regular_file(dir / "serial" / name)) << name;
  const auto series = listed(dir / "serial" / "fem_fields.pvd", "file");
  EXPECT_EQ(series, (std::vector<std::string>{"fem_fields_0000.vtu", "fem_fields_0001.vtu", "fem_fields_0002.vtu"}));
  const auto times = [](const fs::path &index) { return listed(index, "timestep"); };
  for (const unsigned int n : {2u, 3u})
    {
      const fs::path run_dir = dir / ("np" + std::to_string(n));
      EXPECT_EQ(times(run_dir / "fem_fields.pvd"), times(dir / "serial" / "fem_fields.pvd"));
      const auto records = listed(run_dir / "fem_fields.pvd", "file");
      ASSERT_EQ(records.size(), series.size()) << run_dir;
      for (std::size_t k = 0; k < records.size(); ++k)
        {
          EXPECT_EQ(records[k], series[k].substr(0, series[k].size() - 4) + ".pvtu");
          const auto pieces = listed(run_dir / records[k], "Source");
          EXPECT_EQ(pieces.size(), n) << records[k];
          std::array<long, 2> sum{{0, 0}};
          for (const std::string &piece : pieces)
            {
              ASSERT_TRUE(fs::is_regular_file(run_dir / piece)) << piece;
              const auto size = vtu_size(run_dir / piece);
              EXPECT_GT(size[1], 0) << piece;
              sum[0] += size[0];
              sum[1] += size[1];
            }
          EXPECT_EQ(sum, vtu_size(dir / "serial" / series[k])) << run_dir << "/" << records[k];
        }
      EXPECT_FALSE(fs::exists(run_dir / "fem_fields_0003.pvtu"));
      EXPECT_FALSE(fs::exists(run_dir / "fem_fields.pvd.part"));
    }
  EXPECT_GT(vtu_size(dir / "serial" / series[0])[1], 1000);
}

TEST(FemMpi, Case1StaticSameKOnOneTwoAndThreeProcesses)
{
  // Coarse case 1 quasi-static (K u = f, no constrained edges: the rigid-body
  // modes fixed at the nodes the one-process model fixes, found on a serial
  // copy of the mesh; the interaction integral once, at the end time): the
  // one-process model (CHOLMOD on K), the distributed model on 1 process and
  // run_fem() on 2 and 3 (MUMPS on K). The samples are summed in the same
  // order, so K differ by the round-off of the two direct solves of the same
  // system only: the bound, 1e-10 of the peak |K| (K is worse
  // conditioned than M + dt^2/4 K, so this is the tighter test of it).
  const fs::path dir = scratch("static");
  ASSERT_EQ(run(0, "serial '" + (dir / "serial").string() + "' quasi-static", dir / "serial.log"), 0)
    << read_file(dir / "serial.log");
  ASSERT_EQ(run(1, "distributed '" + (dir / "np1").string() + "' quasi-static", dir / "np1.log"), 0)
    << read_file(dir / "np1.log");
  ASSERT_EQ(run(2, "dispatch '" + (dir / "np2").string() + "' quasi-static", dir / "np2.log"), 0)
    << read_file(dir / "np2.log");
  ASSERT_EQ(run(3, "dispatch '" + (dir / "np3").string() + "' quasi-static", dir / "np3.log"), 0)
    << read_file(dir / "np3.log");
  const std::string log2 = read_file(dir / "np2.log");
  std::cout << log2;
  EXPECT_NE(log2.find("FEM: static solve"), std::string::npos) << log2;
  EXPECT_EQ(count_of(log2, "FEM: static solve"), 1u) << log2;
  std::string header_serial, header;
  const auto  serial = read_csv(dir / "serial" / "fem_dsif.csv", header_serial);
  ASSERT_EQ(serial.size(), 6u); // one time, 2 tips x 3 domains
  const double p = peak(serial);
  EXPECT_GT(p, 5e4); // measured 9.0e4 Pa m^0.5
  for (const char *name : {"np1", "np2", "np3"})
    {
      const auto rows = read_csv(dir / name / "fem_dsif.csv", header);
      EXPECT_EQ(header, header_serial);
      const double d = max_difference(rows, serial, p);
      std::cout << "static: peak |K| " << p << " Pa m^0.5; " << name
                << " against the one-process model: largest difference / peak " << d << "\n";
      EXPECT_LT(d, 1e-10) << name;
    }
  // one field record, of 2 pieces, at the end time
  EXPECT_EQ(listed(dir / "np2" / "fem_fields.pvd", "file"), std::vector<std::string>{"fem_fields_0000.pvtu"});
  EXPECT_EQ(listed(dir / "np2" / "fem_fields_0000.pvtu", "Source").size(), 2u);
  EXPECT_EQ(vtu_size(dir / "np2" / "fem_fields_0000.0.vtu")[1] + vtu_size(dir / "np2" / "fem_fields_0000.1.vtu")[1],
            vtu_size(dir / "serial" / "fem_fields_0000.vtu")[1]);
}

TEST(FemMpi, RunningCrackAndRestartsAgreeOnAnyNumberOfProcesses)
{
  // Coarse case 5 (running_case(): 12 tied node pairs, 8 released as the tip
  // passes): the one-process model (CHOLMOD), the distributed model on 1
  // process, and run_fem() on 2 (with checkpoints every 2 us, which only
  // write) and 3 processes. The distributed ties are those of one process
  // (its node pairs, in its order) and their algebra is the one-process
  // algebra in the same order (the Schur complement's columns by MUMPS
  // solves, its Cholesky factor, the multipliers, the released forces), on
  // every process from the tied DoFs' values gathered exactly; so K differ
  // only by the round-off of the two direct solvers, carried through S: the
  // issue's bound, 1e-10 of the peak |K|.
  //
  // Then a run on 2 processes killed (SIGKILL) after its first checkpoint
  // (t = 2 us of 8) is restarted from it on 2, on 3 and without mpirun (the
  // one-process program), and a one-process run killed so on 2: rank 0
  // wrote the one-process file, its fields in
  // the one-process DoF order, so each continues to the fem_dsif.csv of the
  // run that went through, again to the round-off of the solves (MUMPS on 2
  // processes is not bitwise reproducible from run to run): 1e-10 of the peak.
  const fs::path dir = scratch("running");
  const auto     path = [&](const std::string &name) { return "'" + (dir / name).string() + "'"; };
  ASSERT_EQ(run(0, "serial " + path("serial") + " running", dir / "serial.log"), 0)
    << read_file(dir / "serial.log");
  ASSERT_EQ(run(1, "distributed " + path("np1") + " running", dir / "np1.log"), 0)
    << read_file(dir / "np1.log");
  ASSERT_EQ(run(2, "dispatch " + path("np2") + " running checkpoint", dir / "np2.log"), 0)
    << read_file(dir / "np2.log");
  ASSERT_EQ(run(3, "dispatch " + path("np3") + " running", dir / "np3.log"), 0)
    << read_file(dir / "np3.log");
  std::cout << read_file(dir / "np2.log");
  const std::string log2 = read_file(dir / "np2.log");
  EXPECT_NE(log2.find("node pairs tied"), std::string::npos) << log2;
  EXPECT_EQ(count_of(log2, "FEM: Newmark"), 1u) << log2;

  std::string header;
  const auto  serial = read_csv(dir / "serial" / "fem_dsif.csv", header);
  // 41 output times, one tip, one domain; the tip moves from 5.09 us on
  ASSERT_EQ(serial.size(), 41u);
  EXPECT_EQ(serial.back().tip.substr(serial.back().tip.rfind(',') + 1).substr(0, 9), "1091.2618");
  const double p = peak(serial);
  EXPECT_GT(p, 1e5);
  const auto np1 = read_csv(dir / "np1" / "fem_dsif.csv", header);
  const auto np2 = read_csv(dir / "np2" / "fem_dsif.csv", header);
  const auto np3 = read_csv(dir / "np3" / "fem_dsif.csv", header);
  const double d1s = max_difference(np1, serial, p), d2s = max_difference(np2, serial, p),
               d3s = max_difference(np3, serial, p), d32 = max_difference(np3, np2, p);
  std::cout << "running crack: peak |K| " << p << " Pa m^0.5; largest difference / peak: np1 vs serial "
            << d1s << ", np2 vs serial " << d2s << ", np3 vs serial " << d3s << ", np3 vs np2 " << d32
            << "\n";
  EXPECT_LT(d1s, 1e-10);
  EXPECT_LT(d2s, 1e-10);
  EXPECT_LT(d3s, 1e-10);
  EXPECT_LT(d32, 1e-10);

  // Killed on 2 processes after the first checkpoint; three copies restarted.
  ASSERT_TRUE(run_and_kill_after(2, "dispatch " + path("cut2") + " running checkpoint",
                                 dir / "cut2" / "checkpoint.bin", dir / "cut2.log"))
    << "the run ended before its first checkpoint: " << read_file(dir / "cut2.log");
  EXPECT_LT(read_csv(dir / "cut2" / "fem_dsif.csv", header).size(), serial.size()) << "not cut half way";
  for (const char *copy : {"cut3", "cut1"})
    fs::copy(dir / "cut2", dir / copy, fs::copy_options::recursive);
  struct Restart
  {
    unsigned int n; // 0: without mpirun
    const char  *name;
  };
  for (const Restart &r : {Restart{2, "cut2"}, Restart{3, "cut3"}, Restart{0, "cut1"}})
    {
      const fs::path log = dir / (std::string(r.name) + "_restart.log");
      ASSERT_EQ(run(r.n, std::string(r.n > 0 ? "dispatch " : "serial ") + path(r.name) + " running restart", log), 0)
        << read_file(log);
      EXPECT_NE(read_file(log).find("restarted from"), std::string::npos) << read_file(log);
      const auto   rows = read_csv(dir / r.name / "fem_dsif.csv", header);
      const double d    = max_difference(rows, np2, p);
      std::cout << "killed on 2 processes, restarted " << (r.n > 0 ? "on " + std::to_string(r.n) : "without MPI")
                << ": largest difference / peak against the run that went through " << d << "\n";
      EXPECT_LT(d, 1e-10) << r.name;
    }
  // and the other way: a one-process run killed after its first checkpoint, restarted on 2
  ASSERT_TRUE(run_and_kill_after(0, "serial " + path("cut0") + " running checkpoint",
                                 dir / "cut0" / "checkpoint.bin", dir / "cut0.log"))
    << "the run ended before its first checkpoint: " << read_file(dir / "cut0.log");
  ASSERT_EQ(run(2, "dispatch " + path("cut0") + " running restart", dir / "cut0_restart.log"), 0)
    << read_file(dir / "cut0_restart.log");
  EXPECT_NE(read_file(dir / "cut0_restart.log").find("on 2 MPI processes"), std::string::npos);
  const double d0 = max_difference(read_csv(dir / "cut0" / "fem_dsif.csv", header), serial, p);
  std::cout << "killed without MPI, restarted on 2: largest difference / peak against the "
               "one-process run "
            << d0 << "\n";
  EXPECT_LT(d0, 1e-10);
  // the field series names every output time once
  for (const char *name : {"cut2", "cut3", "cut1"})
    EXPECT_EQ(count_of(read_file(dir / name / "fem_fields.pvd"), "<DataSet"), 3u) << name;
  // the record the 2 processes wrote before the checkpoint, the files of the one-process restart after it
  EXPECT_EQ(listed(dir / "cut1" / "fem_fields.pvd", "file"),
            (std::vector<std::string>{"fem_fields_0000.pvtu", "fem_fields_0001.vtu", "fem_fields_0002.vtu"}));
  EXPECT_EQ(listed(dir / "cut3" / "fem_fields.pvd", "file"),
            (std::vector<std::string>{"fem_fields_0000.pvtu", "fem_fields_0001.pvtu", "fem_fields_0002.pvtu"}));
  for (const char *name : {"fem_fields_0000.pvtu", "fem_fields_0001.vtu", "fem_fields_0002.vtu"})
    EXPECT_TRUE(fs::is_regular_file(dir / "cut1" / name)) << name;
  EXPECT_FALSE(fs::exists(dir / "cut1" / "fem_fields_0003.vtu"));
}

TEST(FemMpi, Case1CgAmgAgreesWithOneProcessAndWithDirect)
{
  // Coarse case 1 dynamic to 8 us (118 steps) with FEM/Solver = cg-amg: on
  // one process (CG + Trilinos ML) and under mpirun -np 2 (CG + hypre's
  // BoomerAMG on the PETSc matrices), and the distributed direct run (MUMPS)
  // on 2. Each CG stops at |b - A a| <= 1e-10 |b| (FEM/Solver tolerance), so
  // each step's acceleration is off by at most cond(A) 1e-10 relative, and
  // A = M + dt^2/4 K at the Courant step is dominated by the consistent mass
  // (cond(A) of order 10); the Newmark average acceleration neither damps
  // nor amplifies these errors, which add over the steps with signs that
  // vary. Bound: 1e-8 of the peak |K| (100 x the tolerance); measured 2e-10.
  // A looser CG fails it: the difference follows the tolerance (with
  // PERIDSIF_TEST_SOLVER_TOLERANCE=1e-7 in the environment: 2.9e-7, 1.8e-7).
  // Three processes would cost another 25 s on 2 cores, so 2 only.
  const fs::path dir = scratch("cg-amg");
  ASSERT_EQ(run(0, "serial '" + (dir / "serial").string() + "' cg-amg", dir / "serial.log"), 0)
    << read_file(dir / "serial.log");
  ASSERT_EQ(run(2, "dispatch '" + (dir / "np2").string() + "' cg-amg", dir / "np2.log"), 0)
    << read_file(dir / "np2.log");
  ASSERT_EQ(run(2, "dispatch '" + (dir / "direct").string() + "' short", dir / "direct.log"), 0)
    << read_file(dir / "direct.log");
  const std::string log2 = read_file(dir / "np2.log");
  std::cout << log2;
  EXPECT_NE(log2.find("solver cg-amg (CG + hypre BoomerAMG, PETSc) on 2 MPI processes"), std::string::npos)
    << log2;
  EXPECT_NE(log2.find("iterations per solve"), std::string::npos) << log2;
  std::string header_serial, header;
  const auto  serial = read_csv(dir / "serial" / "fem_dsif.csv", header_serial);
  ASSERT_EQ(serial.size(), 81u * 6u); // 81 output times x 2 tips x 3 domains
  const double p = peak(serial);
  EXPECT_GT(p, 1e5);
  const auto np2 = read_csv(dir / "np2" / "fem_dsif.csv", header);
  EXPECT_EQ(header, header_serial);
  const auto direct = read_csv(dir / "direct" / "fem_dsif.csv", header);
  EXPECT_EQ(header, header_serial);
  const double ds = max_difference(np2, serial, p), dd = max_difference(np2, direct, p);
  std::cout << "cg-amg: peak |K| " << p << " Pa m^0.5; largest difference / peak: np2 cg-amg vs "
            << "one-process cg-amg " << ds << ", vs np2 direct " << dd << "\n";
  EXPECT_LT(ds, 1e-8);
  EXPECT_LT(dd, 1e-8);
}

TEST(FemMpi, BadInputStopsEveryProcess)
{
  // Under mpirun -np 2: a bad input found after meshing (an edge the mesh
  // lacks) is one line from rank 0 and exit status 1 on every process
  // (mpirun returns it), never a hang (the runs are under `timeout 600`).
  const fs::path dir = scratch("refusals");
  EXPECT_EQ(run(2, "dispatch '" + (dir / "edge").string() + "' dynamic nowhere", dir / "edge.log"), 1);
  const std::string edge = read_file(dir / "edge.log");
  EXPECT_NE(edge.find("error: Loads/Tractions: no edge named 'nowhere'"), std::string::npos) << edge;
  EXPECT_EQ(count_of(edge, "error:"), 1u) << edge;
}

int main(int argc, char **argv)
{
  self = fs::absolute(argv[0]).string();
  if (argc >= 4 && std::string(argv[1]) == "--run")
    return child(argc, argv);
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
