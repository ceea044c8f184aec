// The command-line program: bad input gives one clear line and a non-zero
// exit; a run writes its parameters and readable fields, also when killed.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <cmath>
#include <regex>
#include <set>
#include <limits>
#include <sstream>
#include <string>

namespace
{
  const std::string cli    = PERIDSIF_CLI;
  const std::string source = PERIDSIF_SOURCE_DIR;
  const std::string work   = std::filesystem::temp_directory_path() / "peridsif_test_cli";

  struct Result
  {
    int         status;
    std::string out, err;
  };

  std::string slurp(const std::string &file)
  {
    std::ifstream      in(file);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
  }

  Result run(const std::string &arguments)
  {
    std::filesystem::create_directories(work);
    const std::string out = work + "/stdout", err = work + "/stderr";
    const std::string command = cli + " " + arguments + " > " + out + " 2> " + err;
    const int         raw     = std::system(command.c_str());
    return {WIFEXITED(raw) ? WEXITSTATUS(raw) : -1, slurp(out), slurp(err)};
  }

  std::string write_case(const std::string &name, const std::string &text)
  {
    std::filesystem::create_directories(work);
    const std::string file = work + "/" + name;
    std::ofstream(file) << text;
    return file;
  }

  // A small, fast case: Chen's plate at a coarse spacing.
  const std::string chen = source + "/cross_check/chen.prm";
  const std::string quick =
    " --set \"Peridynamics/Particle spacing=4e-4\" --set \"Time/End time=2e-6\" ";

  /// Expect exit status 1 and exactly one line on stderr containing @p fragment.
  void expect_error(const std::string &arguments, const std::string &fragment)
  {
    const auto r = run(arguments);
    EXPECT_EQ(r.status, 1) << arguments << "\n" << r.err;
    EXPECT_NE(r.err.find(fragment), std::string::npos)
      << "stderr of '" << arguments << "' lacks '" << fragment << "':\n" << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  }
} // namespace

TEST(Cli, PrintParametersListsEveryRequiredEntry)
{
  const auto r = run("--print-parameters");
  ASSERT_EQ(r.status, 0);
  for (const char *entry : {"Particle spacing", "Horizon factor", "Arrangement", "Irregularity",
                            "Random seed", "End time", "Directory", "Mesh file", "Tractions"})
    EXPECT_NE(r.out.find(entry), std::string::npos) << entry;
  EXPECT_NE(r.out.find("[Double 0"), std::string::npos); // ranges are printed
}

TEST(Cli, BadInputGivesOneClearLine)
{
  expect_error("pd /nonexistent/case.prm", "cannot open the case file");
  expect_error("pd " + chen + " --set \"Peridynamics/No such entry=1\"", "No such entry");
  expect_error("pd " + chen + " --set \"Peridynamics/Particle spacing=-1\"", "Particle spacing");
  expect_error("pd " + chen + " --set \"Peridynamics/Horizon factor=1\"", "horizon must be larger");
  expect_error("pd " + chen + " --set \"Material/Poisson's ratio=0.5\"", "Poisson's ratio");
  expect_error("pd " + chen + " --set \"Geometry/Mesh file=/nonexistent/plate.geo\"", "plate.geo");
  expect_error("pd " + chen + quick + " --set \"Loads/Tractions=nowhere: 0 1e6\"", "nowhere");
  expect_error("pd " + chen + quick + " --set \"Loads/Clamped edges=nowhere\"", "nowhere");
  expect_error("pd " + chen + quick + " --set \"Time/Time step=1e-6\"", "above the stable step");
  expect_error("pd " + chen + " --bogus", "unknown option");
  expect_error("frobnicate", "unknown command");
  // A case file with an entry the program does not know.
  const auto unknown = write_case("unknown.prm", "subsection Peridynamics\n  set Spacing = 1\nend\n");
  expect_error("pd " + unknown, "Spacing");
  // The FEM command: a degree other than 1 or 2, a q-domain leaving the plate.
  expect_error("fem " + chen + " --set \"FEM/Degree=3\"", "Degree must be 1 or 2");
  expect_error("fem " + chen + " --set \"DSIF/Domains=A: circle 0.6e-3 30e-3\"", "leaves the plate");
  // A crack outside the plate (moved by the geometry's own parameter).
  expect_error("pd " + chen + quick + " --set \"Geometry/Mesh parameters=a=0.03\"", "crack");
  // The cross-check: an override that a variant of the sweep also sets, a
  // malformed variant list, an unknown arrangement, a missing history to compare.
  const std::string holes = source + "/cross_check/hole_cracks.prm";
  expect_error("cross-check " + holes + " --set \"Geometry/Mesh parameters=alpha=30\"",
               "conflicts with Cross check/Variants");
  expect_error("cross-check " + chen + " --set \"Cross check/Variants=no label\"",
               "not of the form");
  expect_error("cross-check " + chen + " --set \"Cross check/Arrangements=hexagonal\"",
               "Arrangements");
  // Running cracks: a speed at or above c_R (3637.5 m/s), a path out of the
  // plate, a tip that does not exist, a malformed speed table, growth in a
  // quasi-static run.
  const std::string running = source + "/cross_check/running_crack.prm";
  const std::string coarse_running =
    " --set \"Cross check/Variants=\" --set \"Peridynamics/Particle spacing=4e-4\" "
    "--set \"Time/End time=6e-6\" --set \"DSIF/Domains=A: circle 2.4e-3 3.2e-3\" ";
  expect_error("pd " + running + coarse_running + " --set \"Crack growth/Speed=4000\"",
               "Rayleigh");
  expect_error("fem " + running + coarse_running + " --set \"Crack growth/Speed=4000\"",
               "Rayleigh");
  expect_error("pd " + running + coarse_running + " --set \"Crack growth/Path=0.1 0\"",
               "Crack growth/Path");
  expect_error("pd " + running + coarse_running + " --set \"Crack growth/Tips=2\"",
               "Crack growth/Tips");
  expect_error("pd " + running + coarse_running + " --set \"Crack growth/Speed=1e-6 1; x\"",
               "Crack growth/Speed");
  expect_error("pd " + running + coarse_running + " --set \"Time/Analysis=quasi-static\"",
               "Crack growth");
  expect_error("compare /nonexistent/a.csv /nonexistent/b.csv", "cannot read the DSIF history");
  expect_error("compare " + chen, "two DSIF histories");
}

// Inputs of the fuzz test (tests/fuzz_cli.py) that once hung, crashed or
// were accepted or reported unclearly, each as it was found (issue 13).
namespace
{
  // Chen's plate, coarse, with a q-domain the coarse horizon accepts without
  // a warning (a warning is a second line on stderr).
  const std::string fuzz_base =
    "pd " + chen + quick + " --set \"DSIF/Domains=A: circle 2e-3 4e-3\" -o " + work + "/fuzz ";
  const std::string fuzz_fem = "fem " + chen + quick +
                               " --set \"DSIF/Domains=A: circle 2e-3 4e-3\""
                               " --set \"FEM/Element size=2e-3\" --set \"FEM/Degree=1\""
                               " --set \"FEM/Tip element size=4e-4\" -o " + work + "/fuzz ";
  const std::string growing = " --set \"Crack growth/Mode=prescribed\" --set \"Crack growth/Tips=2\""
                              " --set \"Crack growth/Speed=500\" --set \"Crack growth/Start time=1e-6\" ";

  /// A .geo of Chen's plate whose crack is the polyline @p points ("x, y; x, y").
  std::string crack_geo(const std::string &name, const std::string &points)
  {
    std::ostringstream geo;
    geo << "B = 0.02; H = 0.04; lc = 0.002;\n"
           "Point(1) = {-B/2, -H/2, 0, lc}; Point(2) = {B/2, -H/2, 0, lc};\n"
           "Point(3) = {B/2, H/2, 0, lc}; Point(4) = {-B/2, H/2, 0, lc};\n"
           "Line(1) = {1, 2}; Line(2) = {2, 3}; Line(3) = {3, 4}; Line(4) = {4, 1};\n"
           "Curve Loop(1) = {1, 2, 3, 4}; Plane Surface(1) = {1};\n";
    std::istringstream list(points);
    std::string        point, lines;
    int                n = 0;
    while (std::getline(list, point, ';'))
      geo << "Point(" << 10 + n++ << ") = {" << point << ", 0, lc};\n";
    for (int k = 0; k + 1 < n; ++k)
      {
        geo << "Line(" << 10 + k << ") = {" << 10 + k << ", " << 11 + k << "};\n";
        lines += (k ? ", " : "") + std::to_string(10 + k);
      }
    geo << "Physical Surface(\"plate\") = {1}; Physical Curve(\"bottom\") = {1};\n"
           "Physical Curve(\"right\") = {2}; Physical Curve(\"top\") = {3};\n"
           "Physical Curve(\"left\") = {4}; Physical Curve(\"crack\") = {" << lines << "};\n";
    return write_case(name, geo.str());
  }
} // namespace

TEST(Cli, FuzzRegressionHugeHorizonFactorHung)
{
  // 1e308 x 4e-4 m: every particle bonded to every other, for minutes.
  expect_error(fuzz_base + "--set \"Peridynamics/Horizon factor=1e308\"", "Horizon factor");
}

TEST(Cli, FuzzRegressionTinyOrHugeTimesHung)
{
  // ceil(end / step) beyond any step counter: a run without end.
  expect_error(fuzz_base + "--set \"Time/Time step=1e-300\"", "Time/Time step");
  expect_error(fuzz_base + "--set \"Time/End time=1e300\"", "Time/End time");
  expect_error(fuzz_fem + "--set \"FEM/Time step=1e-300\"", "FEM/Time step");
  // It reported a CHOLMOD failure ("is the plate free to move?").
  expect_error(fuzz_fem + "--set \"Time/End time=1e300\"", "Time/End time");
}

TEST(Cli, FuzzRegressionOverflowingSizesNamedTheirEntry)
{
  // "DomainLocator: the tile size must be positive and finite".
  expect_error(fuzz_base + "--set \"Peridynamics/Particle spacing=1e308\"", "Particle spacing");
  // "no free particle: every displacement is constrained".
  expect_error(fuzz_base + "--set \"Material/Young's modulus=1e308\"", "Young's modulus");
  // "mesh size must be >= 0 (0: the file's own `lc`), got inf".
  expect_error(fuzz_fem + "--set \"FEM/Element size=1e308\"", "FEM/Element size");
}

TEST(Cli, FuzzRegressionMalformedThreadCountsAccepted)
{
  // std::stoul took "-1" as 2^64 - 1 threads and "2x" as 2.
  expect_error(fuzz_base + "--threads -1", "--threads");
  expect_error(fuzz_base + "--threads 2x", "--threads");
}

TEST(Cli, FuzzRegressionCrossingCracksAndPathsAccepted)
{
  expect_error(fuzz_base + "--set \"Geometry/Mesh file=" +
                 crack_geo("self_crossing.geo", "-3e-3, 0; 3e-3, 0; 3e-3, 2e-3; 0, -2e-3") + "\"",
               "crosses or folds back over itself");
  expect_error(fuzz_base + "--set \"Geometry/Mesh file=" +
                 crack_geo("folded.geo", "-3e-3, 0; 3e-3, 0; -1e-3, 0") + "\"",
               "crosses or folds back over itself");
  // Two points at one place: "crack advance direction must be a non-zero, finite vector".
  expect_error(fuzz_base + "--set \"Geometry/Mesh file=" +
                 crack_geo("point.geo", "1e-3, 1e-3; 1e-3, 1e-3") + "\"",
               "zero length");
  expect_error(fuzz_base + growing + "--set \"Crack growth/Path=5e-3 0, 5e-3 2e-3, 3e-3 -1e-3\"",
               "crosses or folds back over the path");
  expect_error(fuzz_base + growing + "--set \"Crack growth/Path=5e-3 0, 0 0\"",
               "runs into the crack");
}

TEST(Cli, FuzzRegressionCaseFileFolderOrBinary)
{
  // A folder read as an empty case file: "mesh file '.../inclined_crack.geo' does not exist".
  std::filesystem::create_directories(work + "/folder.prm");
  expect_error("pd " + work + "/folder.prm -o " + work + "/fuzz", "is a folder");
  // Random bytes quoted with their control characters: four lines on stderr.
  std::string noise;
  for (int k = 0; k < 512; ++k)
    noise += static_cast<char>((k * 7919 + 13) % 256);
  expect_error("pd " + write_case("noise.prm", noise) + " -o " + work + "/fuzz", "noise.prm");
}

TEST(Cli, FuzzRegressionEndlessGeometries)
{
  // gmsh recursed without end on a .geo that includes itself, and meshed a
  // plate 1e308 m tall for ever.
  const std::string self = write_case("self.geo", "Include \"self.geo\";\n");
  expect_error(fuzz_base + "--set \"Geometry/Mesh file=" + self + "\"", "endless Include");
  expect_error(fuzz_base + "--set \"Geometry/Mesh parameters=H=1e308\"", "more than 1 km");
}

TEST(Cli, FuzzRegressionEntriesNamedInTheirErrors)
{
  // Each named the value only: "the domain has no boundary edge named 'nowhere'",
  // "constant 'a' must be finite", "--set 'Nowhere/Entry=1': ...".
  expect_error(fuzz_base + "--set \"Loads/Tractions=nowhere: 0 1e6\"", "Loads/Tractions");
  expect_error(fuzz_base + "--set \"Loads/Clamped edges=nowhere\"", "Loads/Clamped edges");
  expect_error(fuzz_base + "--set \"Geometry/Mesh parameters=a=nan\"", "Geometry/Mesh parameters");
  expect_error("cross-check " + chen + " --set \"Cross check/Variants=a: Nowhere/Entry=1\" -o " +
                 work + "/fuzz",
               "Cross check/Variants");
  // Benchmark/Threads: "stoul" for 'abc'; an empty list, 0 and '2x' were run.
  for (const char *threads : {"", "abc", "0", "2x"})
    expect_error("benchmark " + chen + quick + " --set \"Benchmark/Threads=" + threads + "\"",
                 "Benchmark/Threads");
}

TEST(Cli, FuzzRegressionBrokenHistoriesCompared)
{
  std::ostringstream csv;
  csv << "time,tip,domain,K_I,K_II,K_I_norm,K_II_norm,tip_x,tip_y,speed\n";
  for (int k = 0; k < 5; ++k)
    csv << k * 1e-7 << ",0,A," << (k == 2 ? "x" : "1") << ",0,1,0,0,0,0\n";
  const std::string good = write_case("good.csv", "time,tip,domain,K_I,K_II,K_I_norm,K_II_norm,"
                                                  "tip_x,tip_y,speed\n0,0,A,1,0,1,0,0,0,0\n"
                                                  "1e-7,0,A,1,0,1,0,0,0,0\n");
  // A K_I that is no number was accepted (the column is not compared).
  expect_error("compare " + good + " " + write_case("broken.csv", csv.str()), "broken.csv");
  // One output time: "interpolate: time 0.000000 s lies outside the series".
  const std::string one = write_case("one.csv", "time,tip,domain,K_I,K_II,K_I_norm,K_II_norm,"
                                                "tip_x,tip_y,speed\n0,0,A,1,0,1,0,0,0,0\n");
  expect_error("compare " + good + " " + one, "one.csv");
}

TEST(Cli, RunWritesParametersAndFields)
{
  const std::string dir = work + "/run";
  std::filesystem::remove_all(dir);
  const auto r = run("pd " + chen + quick + " --set \"Output/Field interval=5e-7\" -o " + dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(std::filesystem::exists(dir + "/used_parameters.prm"));
  // The used parameters record the override.
  EXPECT_NE(slurp(dir + "/used_parameters.prm").find("4e-4"), std::string::npos);
  const std::string xdmf = slurp(dir + "/fields.xdmf");
  EXPECT_NE(xdmf.find("CollectionType=\"Temporal\""), std::string::npos);
  // every HDF5 file the index names exists and h5ls can read it
  std::regex  file(R"((fields_\d+\.h5):/displacement)");
  std::size_t n = 0;
  for (auto it = std::sregex_iterator(xdmf.begin(), xdmf.end(), file); it != std::sregex_iterator();
       ++it, ++n)
    {
      const std::string h5 = dir + "/" + (*it)[1].str();
      ASSERT_TRUE(std::filesystem::exists(h5)) << h5;
      EXPECT_EQ(std::system(("h5ls " + h5 + " > /dev/null").c_str()), 0) << h5;
    }
  EXPECT_GE(n, 4u); // t = 0, 0.5, 1, 1.5 us and the end
  // The DSIF history: its header, and one row per output time, tip and domain.
  const std::string dsif = slurp(dir + "/pd_dsif.csv");
  EXPECT_EQ(dsif.substr(0, dsif.find('\n')),
            "time,tip,domain,K_I,K_II,K_I_norm,K_II_norm,tip_x,tip_y,speed");
  EXPECT_GT(std::count(dsif.begin(), dsif.end(), '\n'), 8);
  EXPECT_NE(r.out.find("done:"), std::string::npos);
}

TEST(Cli, RunningCrackRun)
{
  // Case 5 at d = 0.4 mm to 6 us: the tip starts at 5.09 us; the DSIF rows
  // carry its position and speed, and the log says how many bonds were cut.
  const std::string dir = work + "/running";
  std::filesystem::remove_all(dir);
  const auto r = run("pd " + source + "/cross_check/running_crack.prm" +
                     " --set \"Peridynamics/Particle spacing=4e-4\" --set \"Time/End time=6e-6\""
                     " --set \"DSIF/Domains=A: circle 2.4e-3 3.2e-3\" --set \"Output/Write fields=false\""
                     " -o " + dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("crack growth:"), std::string::npos) << r.out;
  std::ifstream in(dir + "/pd_dsif.csv");
  std::string   line;
  std::getline(in, line);
  EXPECT_EQ(line, "time,tip,domain,K_I,K_II,K_I_norm,K_II_norm,tip_x,tip_y,speed");
  std::size_t n_running = 0, n_rows = 0;
  while (std::getline(in, line))
    {
      ++n_rows;
      std::replace(line.begin(), line.end(), ',', ' ');
      std::istringstream f(line);
      double             t, K_I, K_II, n_I, n_II, x, y, v;
      std::string        tip, domain;
      f >> t >> tip >> domain >> K_I >> K_II >> n_I >> n_II >> x >> y >> v;
      ASSERT_FALSE(f.fail()) << line;
      if (t > 5.0883926e-6)
        {
          ++n_running;
          EXPECT_NEAR(v, 1091.2618, 1e-6); // the case's speed
          EXPECT_NEAR(x, v * (t - 5.0883926e-6), 1e-9);
        }
      else
        EXPECT_EQ(v, 0.);
    }
  EXPECT_GT(n_rows, 50u);
  EXPECT_GT(n_running, 5u);
}

TEST(Cli, KilledRunLeavesReadableResults)
{
  // Kill a longer run after a few seconds: the index must name only
  // complete files.
  const std::string dir = work + "/killed";
  std::filesystem::remove_all(dir);
  const std::string command = "timeout -s KILL 6 " + cli + " pd " + chen +
                              " --set \"Peridynamics/Particle spacing=2e-4\""
                              " --set \"Output/Field interval=1e-7\" -o " + dir +
                              " > /dev/null 2>&1";
  std::system(command.c_str());
  ASSERT_TRUE(std::filesystem::exists(dir + "/used_parameters.prm"));
  if (!std::filesystem::exists(dir + "/fields.xdmf"))
    GTEST_SKIP() << "the machine was too slow to write a first field in 6 s";
  const std::string xdmf = slurp(dir + "/fields.xdmf");
  EXPECT_NE(xdmf.find("</Xdmf>"), std::string::npos); // complete index
  std::regex file(R"((fields_\d+\.h5):/displacement)");
  for (auto it = std::sregex_iterator(xdmf.begin(), xdmf.end(), file); it != std::sregex_iterator(); ++it)
    EXPECT_EQ(std::system(("h5ls " + dir + "/" + (*it)[1].str() + " > /dev/null").c_str()), 0);
}

namespace
{
  /// Run `peridsif ARGUMENTS` in the background and SIGKILL it as soon as
  /// @p marker exists (polled every 20 ms); false if it ended first.
  bool run_and_kill_after(const std::string &arguments, const std::string &marker)
  {
    const std::string script = cli + " " + arguments + " > /dev/null 2>&1 & pid=$!; " +
                               "while [ ! -e " + marker + " ]; do " +
                               "kill -0 $pid 2> /dev/null || exit 1; sleep 0.02; done; " +
                               "kill -9 $pid; wait $pid; exit 0";
    std::ofstream(work + "/kill.sh") << script << '\n';
    return std::system(("bash " + work + "/kill.sh").c_str()) == 0;
  }

  std::size_t n_lines(const std::string &text) { return std::count(text.begin(), text.end(), '\n'); }

  /// One q-domain that suits a coarse spacing (d = 0.4 mm, delta = 1.6 mm):
  /// no warning on stderr.
  const std::string coarse_domain = " --set \"DSIF/Domains=B: circle 2.4e-3 3.2e-3\" ";
} // namespace

TEST(Cli, RestartAfterKillGivesTheSameDsifFile)
{
  // A run killed by SIGKILL right after its first checkpoint, restarted with
  // --restart, gives the pd_dsif.csv of a run that went through, byte for
  // byte (the state, the cut bonds and the output state come back bit for
  // bit; the file is cut back to the checkpoint's rows), and the field
  // series names every output time once. For a stationary crack (case 1)
  // and a running one (case 5, whose cut bonds are replayed on restart), and
  // for the FEM of case 5 (fem_dsif.csv).
  const std::string running = source + "/cross_check/running_crack.prm";
  struct Case
  {
    std::string command, name, arguments, csv;
  };
  const std::string running_args =
    running + coarse_domain +
    " --set \"Cross check/Variants=\" --set \"Peridynamics/Particle spacing=4e-4\" --set "
    "\"Output/Field interval=2e-6\" --set \"DSIF/Output interval=2e-7\" --set \"Time/End "
    "time=8e-6\" --set \"FEM/Element size=2e-3\" --set \"FEM/Tip element size=5e-4\"";
  const std::vector<Case> cases = {
    {"pd", "stationary",
     source + "/cross_check/inclined_crack.prm" + coarse_domain +
       " --set \"Peridynamics/Particle spacing=4e-4\" --set \"Time/End time=8e-6\""
       " --set \"Output/Field interval=1e-6\"",
     "pd_dsif.csv"},
    {"pd", "running", running_args, "pd_dsif.csv"},
    // the FEM with its running tip's ties, multipliers and released forces
    {"fem", "fem_running", running_args, "fem_dsif.csv"},
    // spontaneous fracture (glass, delta = 2 mm): killed after its checkpoint
    // at 10 us, with bonds broken and the tip tracked since 6.5 us; the
    // broken bonds, the tracker and the crack files come back
    {"pd", "spontaneous",
     source + "/cross_check/glass_branching.prm --set \"Peridynamics/Particle spacing=5e-4\""
       " --set \"DSIF/Domains=A: circle 6e-3 9e-3\" --set \"Output/Checkpoint interval=1e-5\"",
     "crack_path.csv"}};
  for (const auto &[command, name, arguments, csv] : cases)
    {
      const std::string through = work + "/restart_" + name + "_through",
                        cut     = work + "/restart_" + name + "_cut";
      std::filesystem::remove_all(through);
      std::filesystem::remove_all(cut);
      const std::string args =
        command + " " + arguments +
        (name == "spontaneous" ? std::string(" ") : " --set \"Output/Checkpoint interval=1e-6\" ");
      ASSERT_EQ(run(args + " -o " + through).status, 0) << name;
      ASSERT_TRUE(run_and_kill_after(args + " -o " + cut, cut + "/checkpoint.bin"))
        << name << ": the run ended before its first checkpoint";
      const std::string full = slurp(through + "/" + csv);
      EXPECT_LT(n_lines(slurp(cut + "/" + csv)), n_lines(full)) << name << ": not cut half way";
      const auto r = run(args + " --restart " + cut);
      ASSERT_EQ(r.status, 0) << name << "\n" << r.err;
      EXPECT_NE(r.out.find("restarted from"), std::string::npos) << r.out;
      EXPECT_EQ(slurp(cut + "/" + csv), full) << name;
      if (name == "spontaneous")
        {
          for (const std::string other :
               {"pd_dsif.csv", "damage_map.csv", "fracture_energy.csv", "fracture_summary.csv"})
            EXPECT_EQ(slurp(cut + "/" + other), slurp(through + "/" + other)) << other;
        }
      if (command == "pd")
        {
          EXPECT_EQ(slurp(cut + "/fields.xdmf"), slurp(through + "/fields.xdmf")) << name;
        }
      // restarting a finished run does nothing and changes nothing
      const auto again = run(args + " --restart " + cut);
      EXPECT_EQ(again.status, 0);
      EXPECT_NE(again.out.find("is complete"), std::string::npos) << again.out;
      EXPECT_EQ(slurp(cut + "/" + csv), full) << name;
    }
}

TEST(Cli, ForeignOrDamagedCheckpointIsRefused)
{
  // A checkpoint is resumed only into the run that wrote it: another case
  // (an entry outside Output), other particles, a damaged file or a folder
  // without one are refused with one line, and nothing is changed.
  const std::string dir  = work + "/restart_refused";
  const std::string args = source + "/cross_check/inclined_crack.prm" + coarse_domain +
                           " --set \"Peridynamics/Particle spacing=4e-4\" --set \"Time/End "
                           "time=2e-6\" --set \"Output/Checkpoint interval=1e-6\" ";
  std::filesystem::remove_all(dir);
  ASSERT_EQ(run("pd " + args + " -o " + dir).status, 0);
  const std::string csv = slurp(dir + "/pd_dsif.csv");
  expect_error("pd " + args + " --set \"Material/Density=5001\" --restart " + dir,
               "belongs to another run: the case");
  expect_error("pd " + args + " --set \"Peridynamics/Random seed=9\" --set "
               "\"Peridynamics/Arrangement=irregular\" --restart " + dir,
               "belongs to another run");
  expect_error("pd " + args + " --restart " + dir + " -o " + work + "/elsewhere", "--restart");
  expect_error("pd " + args + " --restart " + work + "/no_such_run", "not a folder");
  {
    std::fstream f(dir + "/checkpoint.bin", std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(100);
    f.put('\x7f');
  }
  expect_error("pd " + args + " --restart " + dir, "damaged");
  std::filesystem::remove(dir + "/checkpoint.bin");
  expect_error("pd " + args + " --restart " + dir, "cannot open the checkpoint");
  EXPECT_EQ(slurp(dir + "/pd_dsif.csv"), csv);
  // a PD folder is no FEM run
  expect_error("fem " + args + " --restart " + dir, "cannot restart: '");
}

TEST(Cli, CrossCheckRestartKeepsCompletedRunsAndContinuesTheCutOne)
{
  // A cross-check killed while its irregular-particle run is under way:
  // --restart keeps the regular run (its record), continues the irregular
  // one from its checkpoint and runs the FEM; the comparison equals that of
  // a cross-check that went through.
  const std::string coarse =
    " --set \"Peridynamics/Particle spacing=4e-4\" --set \"FEM/Element size=4e-3\" "
    "--set \"FEM/Tip element size=1e-3\" --set \"Time/End time=8e-6\" "
    "--set \"Cross check/Plots=false\" --set \"Output/Checkpoint interval=1e-6\" "
    "--set \"Cross check/Arrangements=regular, irregular\" ";
  const std::string through = work + "/xrestart_through", cut = work + "/xrestart_cut";
  std::filesystem::remove_all(through);
  std::filesystem::remove_all(cut);
  const std::string args = "cross-check " + chen + coarse;
  ASSERT_EQ(run(args + " -o " + through).status, 0);
  ASSERT_TRUE(run_and_kill_after(args + " -o " + cut, cut + "/pd_irregular/checkpoint.bin"));
  EXPECT_TRUE(std::filesystem::exists(cut + "/pd_regular/run_record.csv"));
  EXPECT_FALSE(std::filesystem::exists(cut + "/pd_irregular/run_record.csv"));
  const auto r = run(args + " --restart " + cut);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("completed before the restart; kept"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("restarted from"), std::string::npos) << r.out;
  for (const char *file : {"pd_dsif_regular.csv", "pd_dsif_irregular.csv", "fem_dsif.csv"})
    EXPECT_EQ(slurp(cut + "/" + file), slurp(through + "/" + file)) << file;
  EXPECT_EQ(slurp(cut + "/comparison.csv"), slurp(through + "/comparison.csv"));
}

namespace
{
  /// The rows of a crack_path.csv: time, tip, x, y, speed, K_I, K_II, G, branch.
  struct PathRow
  {
    double       time, x, y, speed, K_I, K_II, G;
    unsigned int tip, branch;
  };

  std::vector<PathRow> read_crack_path(const std::string &file)
  {
    std::ifstream in(file);
    std::string   line;
    std::getline(in, line);
    EXPECT_EQ(line, "time,tip,x,y,speed,K_I,K_II,G,branch");
    std::vector<PathRow> rows;
    while (std::getline(in, line))
      {
        std::replace(line.begin(), line.end(), ',', ' ');
        std::istringstream f(line);
        PathRow            r;
        std::string        K_I, K_II, G; // may be nan
        f >> r.time >> r.tip >> r.x >> r.y >> r.speed >> K_I >> K_II >> G >> r.branch;
        EXPECT_FALSE(f.fail()) << line;
        r.K_I  = std::strtod(K_I.c_str(), nullptr);
        r.K_II = std::strtod(K_II.c_str(), nullptr);
        r.G    = std::strtod(G.c_str(), nullptr);
        rows.push_back(r);
      }
    return rows;
  }

  /// K_I of tip @p tip on its first q-domain in the DSIF history @p file,
  /// linearly interpolated at @p time (NaN beyond its end).
  double K_I_at(const std::string &file, const double time, const unsigned int tip = 0)
  {
    std::ifstream in(file);
    std::string   line;
    std::getline(in, line);
    double      t0 = 0., K0 = 0.;
    std::string first_domain;
    while (std::getline(in, line))
      {
        std::replace(line.begin(), line.end(), ',', ' ');
        std::istringstream f(line);
        double             t, K_I;
        unsigned int       k;
        std::string        domain;
        f >> t >> k >> domain >> K_I;
        if (first_domain.empty())
          first_domain = domain;
        if (k != tip || domain != first_domain)
          continue;
        if (t >= time)
          return K0 + (K_I - K0) * (time - t0) / (t - t0);
        t0 = t, K0 = K_I;
      }
    return std::nan("");
  }

  /// The number after @p key in @p text.
  double number_after(const std::string &text, const std::string &key)
  {
    const auto at = text.find(key);
    EXPECT_NE(at, std::string::npos) << "no '" << key << "' in:\n" << text;
    return at == std::string::npos ? std::nan("") : std::strtod(text.c_str() + at + key.size(), nullptr);
  }
} // namespace

TEST(Cli, KalthoffWinklerCracksLeaveTheNotchTipsAsMirrorImages)
{
  // CASES.md case 7 at delta = 2 mm (d = 0.5 mm, 80,000 particles), to 40 us:
  // both cracks start at the notch tips, run away from the centre line at
  // 60 to 75 deg to the notch direction over their first 20 mm (the issue's
  // band; RUNNING_CRACKS.md section 5: about 70 deg in the experiment,
  // 60-70 in simulations), as mirror images within 3 deg (the lattice is
  // symmetric about y = 100 mm, so they agree to round-off here), below c_R
  // (2803 m/s). Measured: 61.3 deg both, peak 1869 m/s; at delta = 1 mm
  // 61.9 deg (README).
  const std::string dir = work + "/kalthoff";
  std::filesystem::remove_all(dir);
  const auto r = run("pd " + source + "/cross_check/kalthoff_winkler.prm" +
                     " --set \"Peridynamics/Particle spacing=5e-4\" --set \"Time/End time=40e-6\""
                     " --set \"DSIF/Output interval=1e-6\""
                     " --set \"DSIF/Domains=A: circle 8e-3 1.2e-2\" -o " + dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(r.out.find("ABOVE Output/Energy tolerance"), std::string::npos) << r.out;
  EXPECT_LT(number_after(r.out, "energy balance within "), 1e-6); // %: round-off
  const auto rows = read_crack_path(dir + "/crack_path.csv");
  const double pi = 3.14159265358979323846, c_R = 2803.0, delta = 2e-3;
  double       angle[2] = {0., 0.};
  for (const unsigned int tip : {0u, 1u})
    {
      const double y_notch = tip == 0 ? 0.075 : 0.125;
      double       peak = 0.;
      bool         moved = false, reached = false;
      for (const auto &row : rows)
        if (row.tip == tip)
          {
            peak = std::max(peak, row.speed);
            const double dx = row.x - 0.05, dy = row.y - y_notch;
            if (!moved && std::hypot(dx, dy) > 0.)
              {
                moved = true; // the first moved position: at the notch tip
                EXPECT_LT(std::hypot(dx, dy), 2. * delta) << "tip " << tip;
              }
            if (!reached && std::hypot(dx, dy) >= 0.02)
              {
                reached = true;
                angle[tip] = std::atan2(std::abs(dy), dx) * 180. / pi;
                // away from the centre line y = 100 mm
                EXPECT_GT(tip == 0 ? -dy : dy, 0.) << "tip " << tip;
              }
          }
      ASSERT_TRUE(reached) << "tip " << tip << " did not grow 20 mm by 40 us";
      EXPECT_GT(angle[tip], 60.) << "tip " << tip;
      EXPECT_LT(angle[tip], 75.) << "tip " << tip;
      EXPECT_LT(peak, c_R) << "tip " << tip;
    }
  EXPECT_NEAR(angle[0], angle[1], 3.);
}

TEST(Cli, GlassPlateCrackStartsAtTheToughnessAndBranches)
{
  // CASES.md case 8 at delta = 2 mm (d = 0.5 mm, 16,000 particles), 2 MPa:
  // the first bond breaks when the K_I of the stationary notch reaches
  // K_Ic = sqrt(G_0 E) = 0.5231 MPa m^0.5 (plane stress) within 5 %: the
  // critical stretch comes from G_0 (growth/bond_failure.h), and the
  // discrete tip field at delta = 2 mm and the K(t) sampled every 0.15 us
  // (it rises 0.7 % per sample then) leave a few percent (measured: +4.2 %;
  // -1.8 % at delta = 1 mm). The crack then branches: two new branches whose
  // parent is the notch's, mirror images about y = 0 (a regular lattice
  // symmetric about the notch).
  const std::string dir = work + "/glass";
  std::filesystem::remove_all(dir);
  const auto r = run("pd " + source + "/cross_check/glass_branching.prm" +
                     " --set \"Peridynamics/Particle spacing=5e-4\""
                     " --set \"DSIF/Domains=A: circle 6e-3 9e-3\" -o " + dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_LT(number_after(r.out, "energy balance within "), 1e-6);
  const double first_break = number_after(r.out, "the first at t = ");
  // K_I of the notch tip (tip 0) from pd_dsif.csv, before it moved
  const double K_at_break = K_I_at(dir + "/pd_dsif.csv", first_break);
  const double K_Ic = std::sqrt(3.8 * 72e9);
  EXPECT_NEAR(K_at_break, K_Ic, 0.05 * K_Ic);
  const auto rows = read_crack_path(dir + "/crack_path.csv");
  std::set<unsigned int> branches;
  double                 y_up = 0., y_down = 0., x_end = 0.;
  for (const auto &row : rows)
    {
      branches.insert(row.branch);
      if (row.time == rows.back().time)
        {
          (row.y > 0. ? y_up : y_down) = row.y;
          x_end = std::max(x_end, row.x);
        }
    }
  EXPECT_GE(branches.size(), 3u); // the notch's branch and two arms
  EXPECT_GT(y_up, 5e-3);
  EXPECT_NEAR(y_up, -y_down, 1e-3); // within 2 d
  EXPECT_GT(x_end, 0.08);

  // The energy to fracture in fracture_summary.csv and the log. The
  // tracked length lies between the farthest tip's distance from the notch
  // tip and 1.2 times the sum of the end tips' distances (each arm and the
  // stem at most 20 % longer than their chords: smooth arms); the ratio is
  // dissipated / (G_c length); the median G is that of the crack_path.csv
  // rows at 0.1 c_R (315.62 m/s) or faster with a finite G.
  std::ifstream summary(dir + "/fracture_summary.csv");
  std::string   header, values;
  std::getline(summary, header);
  std::getline(summary, values);
  EXPECT_EQ(header, "first_break,growth_seen,peak_speed,tracked_tips,crack_length,dissipated,"
                    "dissipated_over_Gc_length,running_G_over_Gc");
  std::replace(values.begin(), values.end(), ',', ' ');
  std::istringstream f(values);
  double first, seen, peak, n_tips, length, dissipated, ratio, running_G;
  f >> first >> seen >> peak >> n_tips >> length >> dissipated >> ratio >> running_G;
  ASSERT_FALSE(f.fail()) << values;
  double farthest = 0., chords = 0.;
  for (const auto &row : rows)
    if (row.time == rows.back().time)
      {
        const double chord = std::hypot(row.x - 0.05, row.y);
        farthest           = std::max(farthest, chord);
        chords += chord;
      }
  EXPECT_GE(length, farthest);
  EXPECT_LE(length, 1.2 * chords);
  EXPECT_NEAR(dissipated, number_after(r.out, "dissipated by the broken bonds "),
              1e-5 * dissipated); // the log's 6 digits
  EXPECT_NEAR(ratio, dissipated / (3.8 * length), 1e-10 * ratio); // 12 digits of each in the file
  std::vector<double> G;
  for (const auto &row : rows)
    if (row.speed >= 0.1 * 3156.2 && std::isfinite(row.G))
      G.push_back(row.G / 3.8);
  ASSERT_FALSE(G.empty());
  std::sort(G.begin(), G.end());
  const std::size_t h = G.size() / 2;
  EXPECT_NEAR(running_G, G.size() % 2 ? G[h] : 0.5 * (G[h - 1] + G[h]), 1e-9 * running_G);
  std::printf("glass at delta = 2 mm: %.1f mm of tracked crack, %.3f G_c per unit length "
              "dissipated; G at the running tips %.3f G_c (median of %zu rows)\n",
              1e3 * length, ratio, running_G, G.size());

  // fracture_energy.csv: a row at each output time of crack_path.csv, in
  // order; the balance closed to round-off in every row (as the log's
  // worst); the last row's length and dissipated energy are the summary's
  // (9 digits in this file, 12 in the summary).
  std::ifstream history(dir + "/fracture_energy.csv");
  std::getline(history, header);
  EXPECT_EQ(header, "time,crack_length,external_work,kinetic,strain,dissipated,balance_error");
  std::vector<double> times, energy_times;
  for (const auto &row : rows)
    if (times.empty() || row.time != times.back())
      times.push_back(row.time);
  double last_length = -1., last_dissipated = -1., worst_balance = 0.;
  for (std::string line; std::getline(history, line);)
    {
      std::replace(line.begin(), line.end(), ',', ' ');
      std::istringstream e(line);
      double             t, l, work, kinetic, strain, booked, balance;
      e >> t >> l >> work >> kinetic >> strain >> booked >> balance;
      ASSERT_FALSE(e.fail()) << line;
      energy_times.push_back(t);
      last_length     = l;
      last_dissipated = booked;
      worst_balance   = std::max(worst_balance, std::abs(balance));
    }
  EXPECT_EQ(energy_times, times);
  EXPECT_LT(worst_balance, 1e-8);
  EXPECT_NEAR(last_length, length, 1e-8 * length);
  EXPECT_NEAR(last_dissipated, dissipated, 1e-8 * dissipated);
}

namespace
{
  /// The largest x among the particles of damage_map.csv with damage at
  /// least @p threshold at its last time (-inf for none).
  double damaged_reach(const std::string &file, const double threshold)
  {
    std::ifstream in(file);
    std::string   line;
    std::getline(in, line);
    EXPECT_EQ(line, "time,x,y,damage");
    double last = -1., reach = -std::numeric_limits<double>::infinity();
    while (std::getline(in, line))
      {
        std::replace(line.begin(), line.end(), ',', ' ');
        std::istringstream f(line);
        double             t, x, y, damage;
        f >> t >> x >> y >> damage;
        EXPECT_FALSE(f.fail()) << line;
        if (t > last)
          {
            last  = t;
            reach = -std::numeric_limits<double>::infinity();
          }
        if (damage >= threshold)
          reach = std::max(reach, x);
      }
    return reach;
  }
} // namespace

TEST(Cli, GlassPlateAt12MPaBranchesAtTheNotch)
{
  // Issue 10: at 12 MPa the glass plate's crack branches before it crosses
  // x = 80 mm. The step waves from the two loaded edges meet on the notch
  // line at 20 mm / c_d = 3.6 us and double the stress ahead of the notch to
  // 24 MPa, a strain of 3.2e-4 across the line; the step's front overshoots
  // that in the discrete model by 19 to 30 % (the line broke at delta = 0.6
  // mm, where s_c is 1.19 times that strain, and not at 0.5 mm, where it is
  // 1.30 times). The model's strength there,
  // (E / (1 - nu^2)) s_c with s_c ~ delta^-1/2, is 22.1 MPa at delta = 1 mm
  // and 31.2 MPa at 0.5 mm. So at delta = 1 mm (checked below, to 5 us) the
  // whole line ahead of the notch breaks within 1.4 us of the waves'
  // meeting, before any crack runs there (damage >= 0.25 beyond x = 95 mm);
  // at delta = 0.5 mm (here with m = 3, d = 0.167 mm: 144,000 particles; 0.6
  // mm still broke the line) the notch's crack starts and branches: a new
  // branch within 10 mm of the notch tip (measured: x = 54.8 mm at 5.8 us;
  // 54.0 mm, 5.3 us at m = 4), and by 8 us, with a fan of arms, no damage
  // beyond x = 80 mm.
  const std::string coarse = work + "/glass12_delta1", fine = work + "/glass12_delta05";
  for (const auto &dir : {coarse, fine})
    std::filesystem::remove_all(dir);
  const std::string load = " --set \"Loads/Tractions=top: 0 12e6; bottom: 0 -12e6\"";
  auto r = run("pd " + source + "/cross_check/glass_branching.prm" + load +
               " --set \"Time/End time=5e-6\" -o " + coarse);
  ASSERT_EQ(r.status, 0) << r.err;
  const double line = damaged_reach(coarse + "/damage_map.csv", 0.25);
  EXPECT_GT(line, 0.095);
  std::printf("glass at 12 MPa, delta = 1 mm: damage reaches x = %.1f mm at 5 us\n", 1e3 * line);

  r = run("pd " + source + "/cross_check/glass_branching.prm" + load +
          " --set \"Peridynamics/Particle spacing=1.6666666666666667e-4\""
          " --set \"Peridynamics/Horizon factor=3\" --set \"Time/End time=8e-6\" -o " + fine);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_LT(number_after(r.out, "energy balance within "), 1e-6);
  const auto rows = read_crack_path(fine + "/crack_path.csv");
  double     branched = -1., x_branch = 0.;
  for (const auto &row : rows)
    if (row.branch != 0)
      {
        branched = row.time;
        x_branch = row.x;
        break;
      }
  ASSERT_GT(branched, 0.) << "no branching";
  EXPECT_LT(x_branch, 0.06);
  for (const auto &row : rows)
    {
      if (row.time <= branched)
        {
          EXPECT_LT(row.x, 0.06) << "tip " << row.tip << " at " << row.time;
        }
    }
  const double reach = damaged_reach(fine + "/damage_map.csv", 0.25);
  EXPECT_LT(reach, 0.08);
  std::printf("glass at 12 MPa, delta = 0.5 mm: first new branch at x = %.1f mm, %.2f us; "
              "damage reaches x = %.1f mm at 8 us\n",
              1e3 * x_branch, 1e6 * branched, 1e3 * reach);
}

TEST(Cli, ChenPlateCrackStartsWhenTheFemReachesTheToughness)
{
  // Issue 10, part 4: `peridsif cross-check` on Chen's plate (case 4) with
  // Mode = spontaneous and G_c chosen so that K_Ic = 1.5 sigma_0 sqrt(pi a) =
  // 0.13025 MPa m^0.5 (G_c = K_Ic^2 (1 - nu^2) / E = 0.077192 J/m^2) runs the
  // FEM with the crack stationary (1 mm elements) and reports when its K_I
  // reaches K_Ic, and when the PD crack (d = 0.2 mm) starts: within 0.3 us
  // of it. "Starts" is the first output time at which a tracked tip has
  // advanced (by a particle spacing): measured +0.17 us here (+0.03 us at
  // d = 0.1 mm). The first broken bond comes earlier, 0.56 us before (at
  // K_I = 0.80 K_Ic at d = 0.1 mm): the README says so.
  const std::string dir = work + "/chen_initiation";
  std::filesystem::remove_all(dir);
  const auto r = run("cross-check " + source + "/cross_check/chen.prm" +
                     " --set \"Peridynamics/Particle spacing=2e-4\" --set \"FEM/Element size=1e-3\""
                     " --set \"Crack growth/Mode=spontaneous\""
                     " --set \"Crack growth/Fracture energy=0.07719201917946839\""
                     " --set \"Crack growth/No-fail zones=top, bottom\""
                     " --set \"Cross check/Arrangements=regular\" --set \"Cross check/Plots=false\""
                     " --set \"Output/Write fields=false\" -o " + dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NEAR(number_after(r.out, "reaches K_Ic = "), 0.1302, 1e-4) << r.out; // MPa m^0.5
  const double t_fem  = number_after(r.out, "MPa m^0.5 at ");       // us
  const double t_pd   = number_after(r.out, "a tip first seen to move "); // us
  const double broken = number_after(r.out, "first bond broken ");  // us
  EXPECT_NEAR(t_pd, t_fem, 0.3) << r.out;
  EXPECT_NEAR(number_after(r.out, " us ("), t_pd - t_fem, 1e-2) << r.out; // the reported difference
  EXPECT_LT(broken, t_pd); // bonds break before the tip is seen to move
  EXPECT_NE(slurp(dir + "/report.md").find("## Initiation (spontaneous fracture)"),
            std::string::npos);
}

TEST(Cli, SlowlyLoadedEdgeCrackStartsAtTheToughness)
{
  // Issue 10: a plate loaded quasi-statically with a long edge crack starts
  // to grow it when the extracted K_I reaches K_Ic, within 5 %. The glass
  // plate (a 50 mm edge notch in 100 x 40 mm) at delta = 2 mm, its traction
  // ramped to 2 MPa over 300 us (about 50 transits of a wave across the
  // plate, so the K of the notch rises smoothly, 0.017 MPa m^0.5 per us):
  // the first bond breaks at K_I = 0.531 MPa m^0.5, +1.5 % over K_Ic =
  // sqrt(G_0 E) = 0.5231. The 5 %: the discrete tip field at m = 4 and the
  // K sampled every us (1 us is 3 % of K_Ic there).
  const std::string dir = work + "/slow_glass";
  std::filesystem::remove_all(dir);
  const auto r = run("pd " + source + "/cross_check/glass_branching.prm" +
                     " --set \"Peridynamics/Particle spacing=5e-4\""
                     " --set \"DSIF/Domains=A: circle 6e-3 9e-3\" --set \"Loads/Time function=ramp\""
                     " --set \"Loads/Ramp time=300e-6\" --set \"Time/End time=80e-6\""
                     " --set \"DSIF/Output interval=1e-6\" --set \"Output/Field interval=1e-5\""
                     " -o " + dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const double first_break = number_after(r.out, "the first at t = ");
  const double K_at_break = K_I_at(dir + "/pd_dsif.csv", first_break);
  const double K_Ic = std::sqrt(3.8 * 72e9);
  EXPECT_NEAR(K_at_break, K_Ic, 0.05 * K_Ic) << "first break at " << first_break << " s";
}

TEST(Cli, GlassPlateCrossCheckStopsAtInitiationAndNewTips)
{
  // `peridsif cross-check` of the glass plate at delta = 2 mm: the PD crack
  // branches (new tips) and its q-domains leave the plate (nan K) later on;
  // the comparison with the stationary FEM runs up to the FEM's K_I = K_Ic
  // (6.10 us), where the two are the same problem, and its four scored
  // checks pass (measured: RMS 1.8 % of the FEM's K_I peak).
  const std::string dir = work + "/glass_cross_check";
  std::filesystem::remove_all(dir);
  const auto r = run("cross-check " + source + "/cross_check/glass_branching.prm" +
                     " --set \"Peridynamics/Particle spacing=5e-4\""
                     " --set \"DSIF/Domains=A: circle 6e-3 9e-3\" --set \"Cross check/Plots=false\""
                     " -o " + dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NEAR(number_after(r.out, "reaches K_Ic = "), 0.5231, 1e-4) << r.out;
  const double t_fem = number_after(r.out, "MPa m^0.5 at ");
  EXPECT_NE(r.out.find("to " + std::string(std::to_string(t_fem)).substr(0, 4)), std::string::npos)
    << r.out; // the window ends there
  EXPECT_NE(r.out.find("all 4 scored checks within their tolerances"), std::string::npos) << r.out;
}
