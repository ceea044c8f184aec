#include <peridsif/base/exceptions.h>
#include <peridsif/base/parameters.h>
#include <peridsif/base/text.h>
#include <peridsif/coupling/crack_recorder.h>
#include <peridsif/coupling/dsif_parameters.h>
#include <peridsif/coupling/pd_sif_extractor.h>
#include <peridsif/crosscheck/run_cross_check.h>
#include <peridsif/fem/fem_parameters.h>
#include <peridsif/fracture/elastic_constants.h>
#include <peridsif/fem/run_fem.h>
#include <peridsif/restart/checkpoint.h>
#include <peridsif/geometry/mesh_reader.h>
#include <peridsif/growth/crack_growth.h>
#include <peridsif/solver/pd_solver.h>

#include "write_file.h"

#include <peridsif/parallel/communication.h>

#include <deal.II/base/exceptions.h>
#include <deal.II/base/parameter_handler.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <sstream>

#ifndef PERIDSIF_SCRIPT_DIRS
#define PERIDSIF_SCRIPT_DIRS ""
#endif

namespace peridsif::crosscheck
{
  namespace fs = std::filesystem;

  namespace
  {
    using Clock = std::chrono::steady_clock;

    double seconds_since(const Clock::time_point start)
    {
      return std::chrono::duration<double>(Clock::now() - start).count();
    }

    std::string fixed(const double value, const int digits)
    {
      std::ostringstream s;
      s << std::fixed << std::setprecision(digits) << value;
      return s.str();
    }

    /// Parse one subsection with a one-line error naming it.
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
          throw Error("case file '" + case_file + "': " + section + ": " +
                      text::one_line(e.get_exc_name()));
        }
      return p;
    }

    /// Everything read from the case file under one set of overrides.
    struct CaseSetup
    {
      parameters::Case              c;
      coupling::DsifParameters      dsif;
      fem::FemParameters            fem;
      CrossCheckParameters          cross;
      growth::CrackGrowthParameters growth;
      std::string                   used;        // ShortPRM
      std::string                   fingerprint; // parameters::case_fingerprint()
    };

    CaseSetup read_setup(const std::string &case_file, const std::vector<std::string> &overrides)
    {
      dealii::ParameterHandler prm;
      declare_case_file(prm);
      CaseSetup s;
      s.c      = parameters::read_case(prm, case_file, overrides);
      s.dsif   = parse_section<coupling::DsifParameters>(prm, case_file, "DSIF");
      s.fem    = parse_section<fem::FemParameters>(prm, case_file, "FEM");
      s.cross  = parse_section<CrossCheckParameters>(prm, case_file, "Cross check");
      s.growth = parse_section<growth::CrackGrowthParameters>(prm, case_file, "Crack growth");
      s.fem.validate();
      std::ostringstream used;
      prm.print_parameters(used, dealii::ParameterHandler::ShortPRM);
      s.used        = used.str();
      s.fingerprint = parameters::case_fingerprint(prm);
      return s;
    }

    /// The name of the entry an override sets ("Sub/Entry" of "Sub/Entry=value").
    std::string entry_of(const std::string &assignment)
    {
      return text::trim(assignment.substr(0, assignment.find('=')));
    }

    /// A number with all its digits (std::to_string keeps six decimals only).
    std::string exact(const double value)
    {
      std::ostringstream s;
      s << std::setprecision(17) << value;
      return s.str();
    }

    /// The run records of an earlier cross-check (its runs.csv), by run name.
    std::map<std::string, RunRecord> read_run_records(const fs::path &file)
    {
      std::map<std::string, RunRecord> records;
      std::ifstream                    in(file);
      require(static_cast<bool>(in),
              "--compare-only: cannot read '" + file.string() + "' (run the cross-check first)");
      std::string line;
      std::getline(in, line); // header
      while (std::getline(in, line))
        {
          // name,"resolution","size",time_step,steps,wall_seconds
          std::vector<std::string> fields;
          std::string              field;
          bool                     quoted = false;
          for (const char c : line)
            if (c == '"')
              quoted = !quoted;
            else if (c == ',' && !quoted)
              {
                fields.push_back(field);
                field.clear();
              }
            else
              field += c;
          fields.push_back(field);
          require(fields.size() == 6 || fields.size() == 7,
                  "'" + file.string() + "' has a malformed line: " + line);
          RunRecord r;
          r.name          = fields[0];
          r.resolution    = fields[1];
          r.size          = fields[2];
          r.time_step     = text::to_double(fields[3]).value_or(0.);
          r.n_steps       = std::size_t(text::to_double(fields[4]).value_or(0.));
          r.wall_seconds  = text::to_double(fields[5]).value_or(0.);
          if (fields.size() == 7)
            r.energy_balance = text::to_double(fields[6]).value_or(r.energy_balance);
          r.completed     = true;
          records[r.name] = r;
        }
      return records;
    }

    /// runs.csv and each run's run_record.csv: one line per run.
    std::string run_record_header() { return "run,resolution,size,time_step,steps,wall_seconds,energy_balance\n"; }
    std::string run_record_line(const RunRecord &r)
    {
      std::ostringstream line;
      line << r.name << ",\"" << r.resolution << "\",\"" << r.size << "\"," << r.time_step << ','
           << r.n_steps << ',' << r.wall_seconds << ',' << r.energy_balance << '\n';
      return line.str();
    }

    /// A run that completed leaves its record in its folder (--restart then
    /// keeps it); one that was cut leaves none.
    void write_completed_record(const RunRecord &r)
    {
      internal::write_file(fs::path(r.directory) / "run_record.csv",
                           run_record_header() + run_record_line(r));
    }

    std::string shell_quote(const std::string &word)
    {
      std::string q = "'";
      for (const char c : word)
        q += c == '\'' ? std::string("'\\''") : std::string(1, c);
      return q + "'";
    }

    std::string find_plot_script()
    {
      for (const auto &dir : text::split_list(PERIDSIF_SCRIPT_DIRS, ':'))
        if (fs::exists(fs::path(dir) / "plot_dsif.py"))
          return (fs::path(dir) / "plot_dsif.py").string();
      return "";
    }

    /**
     * Draw K_I.png and K_II.png into @p directory from the comparison.csv of
     * each (label, file); returns the error, empty on success.
     */
    std::string draw(const CrossCheckParameters &p, const std::string &directory,
                     const std::string &title, const std::vector<std::string> &tip_labels,
                     const Window                                           &window,
                     const std::vector<std::pair<std::string, std::string>> &curves,
                     const std::string &static_label, const std::string &transient_label,
                     std::vector<std::string> &plots, const AnalyticReference *freund = nullptr)
    {
      const std::string script = find_plot_script();
      if (script.empty())
        return "the plot script plot_dsif.py was not found (looked in " +
               std::string(PERIDSIF_SCRIPT_DIRS) + ")";
      std::string command = shell_quote(p.plot_interpreter) + " " + shell_quote(script) +
                            " --output " + shell_quote(directory) + " --title " +
                            shell_quote(title) + " --window " + shell_quote(exact(window.start)) +
                            " " + shell_quote(exact(window.end));
      for (const auto &t : tip_labels)
        command += " --tip " + shell_quote(t);
      if (!static_label.empty())
        command += " --static-label " + shell_quote(static_label);
      if (!transient_label.empty())
        command += " --transient-label " + shell_quote(transient_label);
      if (freund && freund->has_transient())
        {
          command += " --freund " + shell_quote(exact(freund->arrival_time)) + " " +
                     shell_quote(exact(freund->arrival_time + freund->validity)) + " " +
                     shell_quote(exact(freund->coefficient));
          if (!freund->running_tips.empty())
            {
              std::string tips;
              for (const auto tip : freund->running_tips)
                tips += (tips.empty() ? "" : ",") + std::to_string(tip);
              command += " --freund-running " + shell_quote(exact(freund->start_time)) + " " +
                         shell_quote(exact(freund->speed_factor)) + " " + shell_quote(tips) +
                         " --exclusion " + shell_quote(exact(p.freund_exclusion));
            }
        }
      for (const auto &[label, file] : curves)
        command += " --curves " + shell_quote(label) + " " + shell_quote(file);
      const std::string log = (fs::path(directory) / "plot.log").string();
      command += " > " + shell_quote(log) + " 2>&1";
      const int status = std::system(command.c_str());
      if (status != 0)
        {
          std::ifstream in(log);
          std::string   line, last;
          while (std::getline(in, line))
            if (!text::trim(line).empty())
              last = text::trim(line);
          return "the plot program failed (" + p.plot_interpreter + " " + script +
                 (last.empty() ? std::string(")") : "): " + last);
        }
      for (const char *name : {"K_I.png", "K_II.png"})
        {
          const auto file = fs::path(directory) / name;
          if (!fs::exists(file))
            return "the plot program did not write " + file.string();
          plots.push_back(file.string());
        }
      fs::remove(log);
      return "";
    }

    /// The plate of @p c, read as the PD solver reads it.
    geometry::Domain read_plate(const parameters::Case &c)
    {
      geometry::MeshOptions options;
      options.file         = c.geometry.mesh_file;
      options.constants    = c.geometry.mesh_constants;
      options.mesh_size    = c.geometry.mesh_size;
      options.crack_groups = c.geometry.crack_groups;
      return geometry::read_domain(options);
    }

    std::string tip_label(const std::size_t k, const Point2 &tip)
    {
      // In mm to 3 decimals, without a "-0.000".
      auto mm = [](const double x) { return fixed(std::round(x * 1e6) / 1e3 + 0., 3); };
      return "tip " + std::to_string(k + 1) + " at (" + mm(tip.x) + ", " + mm(tip.y) + ") mm";
    }

    std::string thousands(const std::size_t n)
    {
      std::string digits = std::to_string(n), out;
      for (std::size_t k = 0; k < digits.size(); ++k)
        {
          if (k > 0 && (digits.size() - k) % 3 == 0)
            out += ',';
          out += digits[k];
        }
      return out;
    }
    /**
     * Copy the DSIF history @p from to @p to up to (without) the first output
     * time at which a K is not finite or the tips are no longer those of the
     * first output time: spontaneous fracture skips q-domains (nan) once
     * cracks grow near others or leave the plate, and a branching starts new
     * tips; the comparison with the stationary FEM is about the time before.
     */
    void copy_finite_times(const fs::path &from, const std::string &to)
    {
      std::ifstream in(from);
      std::string   header, line;
      require(static_cast<bool>(std::getline(in, header)), "cannot read '" + from.string() + "'");
      // the rows of each output time, in order
      std::vector<std::pair<std::string, std::vector<std::string>>> times;
      while (std::getline(in, line))
        {
          const std::string time = line.substr(0, line.find(','));
          if (times.empty() || times.back().first != time)
            times.push_back({time, {}});
          times.back().second.push_back(line);
        }
      // (tip, domain) of a row, and whether its K columns (4 to 7) are finite
      const auto key = [](const std::string &row, bool &finite) {
        std::stringstream        fields(row);
        std::string              field;
        std::vector<std::string> columns;
        while (std::getline(fields, field, ','))
          columns.push_back(field);
        finite = columns.size() >= 7;
        for (std::size_t c = 3; c < 7 && c < columns.size(); ++c)
          {
            const auto value = text::to_double(columns[c]);
            finite           = finite && value && std::isfinite(*value);
          }
        return columns.size() >= 3 ? columns[1] + "," + columns[2] : row;
      };
      std::vector<std::string> first_keys;
      std::ofstream            out(to);
      out << header << '\n';
      for (const auto &[time, rows] : times)
        {
          std::vector<std::string> keys;
          bool                     all_finite = true;
          for (const auto &row : rows)
            {
              bool finite = true;
              keys.push_back(key(row, finite));
              all_finite = all_finite && finite;
            }
          if (first_keys.empty())
            first_keys = keys;
          if (!all_finite || keys != first_keys)
            break;
          for (const auto &row : rows)
            out << row << '\n';
        }
      require(static_cast<bool>(out), "cannot write '" + to + "'");
    }

    /// The initiation times of spontaneous fracture (VariantOutcome::Initiation).
    VariantOutcome::Initiation initiation(const CaseSetup &base, const DsifHistory &fem,
                                          const std::vector<RunRecord> &runs)
    {
      VariantOutcome::Initiation result;
      const fracture::ElasticConstants material(
          base.c.material.youngs_modulus, base.c.material.poissons_ratio,
          base.c.material.plane_condition == PlaneCondition::stress ?
              fracture::PlaneCondition::stress :
              fracture::PlaneCondition::strain);
      result.K_Ic = std::sqrt(base.growth.fracture_energy * material.E_star());
      const double K0 =
          base.dsif.reference_stress * std::sqrt(M_PI * base.dsif.normalisation_length);
      const std::string &domain = fem.domains().front();
      for (std::size_t tip = 0; tip < fem.n_tips(); ++tip)
        {
          const auto K = fem.normalised(tip, domain, 0);
          for (std::size_t k = 1; k < K.time.size(); ++k)
            if (K.value[k] * K0 >= result.K_Ic)
              {
                const double t = K.time[k - 1] + (result.K_Ic / K0 - K.value[k - 1]) *
                                                     (K.time[k] - K.time[k - 1]) /
                                                     (K.value[k] - K.value[k - 1]);
                if (result.fem_time < 0. || t < result.fem_time)
                  result.fem_time = t;
                break;
              }
        }
      for (const auto &r : runs)
        if (r.name != "fem")
          {
            std::ifstream in(fs::path(r.directory) / "fracture_summary.csv");
            std::string   header, line;
            double        first = -1., seen = -1.;
            if (std::getline(in, header) && std::getline(in, line))
              {
                std::replace(line.begin(), line.end(), ',', ' ');
                std::istringstream(line) >> first >> seen;
              }
            result.runs.push_back(r.title);
            result.first_break.push_back(first);
            result.growth_seen.push_back(seen);
          }
      return result;
    }


    /// Run one variant: the PD runs, the FEM run, the comparison, plots and report.
    VariantOutcome run_variant(const std::string &case_file, const std::string &label,
                               const std::vector<std::string> &overrides, const fs::path &directory,
                               std::ostream &log, std::vector<std::string> &plots,
                               std::string &plot_error, const bool compare_only,
                               const bool restart)
    {
      VariantOutcome outcome;
      outcome.label        = label;
      outcome.directory    = directory.string();
      outcome.overrides    = overrides;
      const CaseSetup base = read_setup(case_file, overrides);
      outcome.main_domain  = base.dsif.domains.front().name;
      outcome.case_title   = fs::path(case_file).stem().string() +
                           (label.empty() ? std::string() : " (" + label + ")");
      fs::create_directories(directory);

      auto fail = [&](RunRecord record, const std::string &why) {
        record.error = why;
        outcome.runs.push_back(record);
        write_variant_report(outcome, case_file, {}, "");
      };

      geometry::Domain                 domain;
      std::map<std::string, RunRecord> previous; // compare_only: the earlier runs
      // An earlier run's record @p earlier, kept under this run's names and files.
      auto keep = [&](const RunRecord &record, RunRecord earlier) {
        earlier.title     = record.title;
        earlier.directory = record.directory;
        earlier.dsif_file = record.dsif_file;
        outcome.runs.push_back(earlier);
      };
      // compare_only: take @p record's run from the earlier cross-check.
      auto reuse = [&](const RunRecord &record) {
        if (previous.empty())
          previous = read_run_records(directory / "runs.csv");
        const auto r = previous.find(record.name);
        require(r != previous.end() && fs::exists(record.dsif_file),
                "--compare-only: " + directory.string() + " holds no complete " + record.title +
                    " run");
        keep(record, r->second);
        outcome.compared_only = true;
      };
      // restart: keep @p record's run if it completed before the cut.
      auto completed_before = [&](const RunRecord &record) {
        const fs::path marker = fs::path(record.directory) / "run_record.csv";
        if (!restart || !fs::exists(marker) || !fs::exists(record.dsif_file))
          return false;
        const auto earlier = read_run_records(marker);
        const auto r       = earlier.find(record.name);
        if (r == earlier.end())
          return false;
        keep(record, r->second);
        log << "cross-check " << outcome.case_title << ": " << record.title
            << " completed before the restart; kept" << std::endl;
        return true;
      };
      // The PD runs.
      for (const auto &arrangement : base.cross.arrangements)
        {
          auto run_overrides = overrides;
          run_overrides.push_back("Peridynamics/Arrangement=" + arrangement);
          const CaseSetup s = read_setup(case_file, run_overrides);
          if (outcome.used_parameters.empty() && !compare_only)
            outcome.used_parameters = s.used;
          RunRecord record;
          record.name       = "pd_" + arrangement;
          record.title      = "PD, " + arrangement + " particles";
          record.directory  = (directory / record.name).string();
          record.dsif_file  = (directory / ("pd_dsif_" + arrangement + ".csv")).string();
          const double d    = s.c.peridynamics.particle_spacing;
          record.resolution = "d = " + fixed(d * 1e3, 3) +
                              " mm, delta = " + fixed(s.c.peridynamics.horizon() * 1e3, 3) + " mm" +
                              (arrangement == "irregular"
                                   ? ", irregularity " + fixed(s.c.peridynamics.irregularity, 2)
                                   : std::string());
          if (compare_only)
            {
              reuse(record);
              std::ifstream      used(fs::path(record.directory) / "used_parameters.prm");
              std::ostringstream text;
              text << used.rdbuf();
              outcome.used_parameters = text.str();
              if (domain.rings.empty())
                domain = read_plate(s.c);
              continue;
            }
          if (completed_before(record))
            {
              if (domain.rings.empty())
                domain = read_plate(s.c);
              continue;
            }
          const bool resume =
            restart && fs::exists(restart::checkpoint_file(record.directory));
          log << "cross-check " << outcome.case_title << ": " << record.title << " ("
              << record.resolution << ") -> " << record.directory
              << (resume ? " (restarted from its checkpoint)" : "") << std::endl;
          internal::write_file(fs::path(record.directory) / "used_parameters.prm", s.used);
          const auto start = Clock::now();
          try
            {
              solver::PdSolver solver(s.c, record.directory);
              solver.set_crack_growth(s.growth);
              solver.set_checkpointing({s.c.output.checkpoint_interval, s.fingerprint, resume});
              // spontaneous fracture: K at the tracked tips (the recorder
              // writes pd_dsif.csv); otherwise at the cracks' own tips
              std::unique_ptr<coupling::CrackRecorder> recorder;
              std::shared_ptr<coupling::PdSifExtractor> extractor;
              solver.setup();
              if (s.growth.spontaneous())
                recorder = std::make_unique<coupling::CrackRecorder>(solver, s.growth, s.dsif,
                                                                     record.directory);
              else
                extractor = coupling::attach_to_solver(solver, s.dsif,
                                                       s.c.peridynamics.horizon(),
                                                       record.directory);
              domain      = solver.domain();
              record.size = thousands(solver.n_particles_global()) + " particles, " +
                            fixed(double(solver.n_bonds_global()) * 1e-6, 2) + " M bonds";
              solver.run();
              if (recorder)
                recorder->finish();
              record.time_step      = solver.time_step();
              record.n_steps        = solver.n_steps();
              record.energy_balance = solver.worst_energy_balance();
              record.energy_warning = solver.energy_balance_exceeded();
            }
          catch (const Error &e)
            {
              record.wall_seconds = seconds_since(start);
              fail(record, e.what());
              throw;
            }
          record.wall_seconds = seconds_since(start);
          if (parallel::rank() == 0 && s.growth.spontaneous())
            copy_finite_times(fs::path(record.directory) / "pd_dsif.csv", record.dsif_file);
          else if (parallel::rank() == 0)
            fs::copy_file(fs::path(record.directory) / "pd_dsif.csv", record.dsif_file,
                          fs::copy_options::overwrite_existing);
          record.completed = true;
          write_completed_record(record);
          outcome.runs.push_back(record);
        }
      for (std::size_t k = 0; k < domain.tips().size(); ++k)
        outcome.tip_labels.push_back(tip_label(k, domain.tips()[k]));

      // The FEM run.
      {
        RunRecord record;
        record.name       = "fem";
        record.title      = "FEM";
        record.directory  = (directory / "fem").string();
        record.dsif_file  = (directory / "fem_dsif.csv").string();
        record.resolution = "Q" + std::to_string(base.fem.degree) + ", elements " +
                            fixed(base.fem.element_size * 1e3, 3) + " mm, " +
                            fixed(base.fem.tip_element_size * 1e3, 3) + " mm at the tips";
        if (compare_only)
          reuse(record);
        else if (!completed_before(record))
          {
            const bool resume =
              restart && fs::exists(restart::checkpoint_file(record.directory));
            log << "cross-check " << outcome.case_title << ": FEM (" << record.resolution << ") -> "
                << record.directory << (resume ? " (restarted from its checkpoint)" : "")
                << std::endl;
            internal::write_file(fs::path(record.directory) / "used_parameters.prm", base.used);
            fem::DsifOutputOptions options;
            options.domains              = base.dsif.domains;
            options.normalisation_length = base.dsif.normalisation_length;
            options.reference_stress     = base.dsif.reference_stress;
            options.output_interval      = base.dsif.output_interval;
            const auto start             = Clock::now();
            try
              {
                const auto summary = fem::run_fem(
                  base.c, base.fem, options, record.directory, base.growth,
                  {base.c.output.checkpoint_interval, base.fingerprint, resume});
                record.size =
                    thousands(summary.n_dofs) + " DoFs, " + thousands(summary.n_cells) + " cells";
                record.time_step      = summary.time_step;
                record.n_steps        = summary.n_steps;
                record.energy_balance = summary.energy_balance;
                record.energy_warning = summary.energy_warning;
              }
            catch (const Error &e)
              {
                record.wall_seconds = seconds_since(start);
                fail(record, e.what());
                throw;
              }
            record.wall_seconds = seconds_since(start);
            if (parallel::rank() == 0)
              fs::copy_file(fs::path(record.directory) / "fem_dsif.csv", record.dsif_file,
                            fs::copy_options::overwrite_existing);
            record.completed = true;
            write_completed_record(record);
            outcome.runs.push_back(record);
          }
      }

      // The comparison, by rank 0 in a distributed run (the runs above took
      // every process; the rest reads and writes files).
      if (parallel::rank() != 0)
        return outcome;
      const DsifHistory                                fem_history(outcome.runs.back().dsif_file);
      std::vector<std::pair<std::string, DsifHistory>> pd;
      for (const auto &r : outcome.runs)
        if (r.name != "fem")
          pd.emplace_back(r.name, DsifHistory(r.dsif_file));
      // A case whose tips run must have runs whose tips ran (else a model
      // that does not honour Crack growth would be compared as if it did).
      if (base.growth.active() &&
          growth::SpeedHistory(base.growth.start_time, base.growth.speed_table)
                  .arc_length(base.c.time.end_time) > 0.)
        for (const auto &r : outcome.runs)
          {
            const auto         pd_run = std::find_if(pd.begin(), pd.end(),
                                                     [&](const auto &run) { return run.first == r.name; });
            const DsifHistory &h      = pd_run != pd.end() ? pd_run->second : fem_history;
            require(h.has_running_tip(),
                    "cross-check: the tips of the " + r.title + " run (" + r.dsif_file +
                        ") did not move, although Crack growth/Mode = prescribed runs them from " +
                        fixed(base.growth.start_time * 1e6, 3) + " us at " +
                        base.growth.speed_text +
                        " m/s: does this build's model honour Crack growth?");
          }
      if (base.growth.spontaneous())
        outcome.initiation = initiation(base, fem_history, outcome.runs);
      Window window{base.cross.window_start, base.cross.window_end > 0.
                                                 ? base.cross.window_end
                                                 : base.c.time.end_time};
      // spontaneous fracture: the PD histories end where a K stopped being
      // finite (copy_finite_times); compare up to the earliest such end
      if (base.growth.spontaneous())
        {
          for (const auto &[name, history] : pd)
            if (!history.times().empty())
              window.end = std::min(window.end, history.times().back());
          // and up to the FEM's initiation: the same stationary problem before
          if (outcome.initiation && outcome.initiation->fem_time > window.start)
            window.end = std::min(window.end, outcome.initiation->fem_time);
        }
      double       interval = base.dsif.output_interval;
      if (interval <= 0.)
        {
          const auto &t = fem_history.times();
          interval      = t.size() > 1 ? (t.back() - t.front()) / double(t.size() - 1) : 1.;
        }
      outcome.comparison.emplace(fem_history, pd, base.cross, window, interval,
                                 analytic_reference(base.cross, base.c, base.growth, domain,
                                                    base.dsif.normalisation_length,
                                                    base.dsif.reference_stress));
      outcome.comparison->write_csv((directory / "comparison.csv").string());
      outcome.comparison->write_metrics_csv((directory / "metrics.csv").string());
      {
        std::string runs = run_record_header();
        for (const auto &r : outcome.runs)
          runs += run_record_line(r);
        internal::write_file(directory / "runs.csv", runs);
      }

      if (base.cross.plots)
        plot_error = draw(
            base.cross, directory.string(), outcome.case_title, outcome.tip_labels,
            outcome.comparison->window(), {{"", (directory / "comparison.csv").string()}},
            outcome.comparison->analytic().static_label,
            outcome.comparison->analytic().transient_label, plots, &outcome.comparison->analytic());
      write_variant_report(outcome, case_file, plots, plot_error);
      return outcome;
    }
  } // namespace

  void declare_case_file(dealii::ParameterHandler &prm)
  {
    parameters::Case::declare_parameters(prm);
    coupling::DsifParameters::declare_parameters(prm);
    fem::FemParameters::declare_parameters(prm);
    CrossCheckParameters::declare_parameters(prm);
    growth::CrackGrowthParameters::declare_parameters(prm);
  }

  bool CrossCheckOutcome::all_passed() const
  {
    return std::all_of(variants.begin(), variants.end(), [](const VariantOutcome &v) {
      return v.comparison && v.comparison->all_passed();
    });
  }

  CrossCheckOutcome run_cross_check(const CrossCheckOptions &options)
  {
    require(!options.case_file.empty(), "cross-check needs a case file");
    // a distributed run logs from rank 0
    std::ostream      silent(nullptr);
    std::ostream     &log = parallel::rank() != 0 ? silent : options.log ? *options.log : std::cout;
    const CaseSetup   top = read_setup(options.case_file, options.overrides);
    CrossCheckOutcome outcome;
    outcome.case_file = options.case_file;
    outcome.directory =
        options.output_directory.empty() ? top.c.output.directory : options.output_directory;
    const fs::path directory(outcome.directory);
    fs::create_directories(directory);

    if (top.cross.variants.empty())
      {
        outcome.variants.push_back(run_variant(options.case_file, "", options.overrides, directory,
                                               log, outcome.plots, outcome.plot_error,
                                               options.compare_only, options.restart));
        outcome.report_file = (directory / "report.md").string();
        return outcome;
      }

    // A sweep: the user's overrides first, then the variant's; both may not
    // set the same entry.
    for (const auto &variant : top.cross.variants)
      for (const auto &o : variant.overrides)
        for (const auto &user : options.overrides)
          require(entry_of(o) != entry_of(user),
                  "--set " + entry_of(user) + " conflicts with Cross check/Variants (variant '" +
                      variant.label +
                      "' sets it); clear the variants with --set \"Cross "
                      "check/Variants=\" to run one case");
    // Every variant's case must read, before the first run: say which does not.
    for (const auto &variant : top.cross.variants)
      {
        auto overrides = options.overrides;
        overrides.insert(overrides.end(), variant.overrides.begin(), variant.overrides.end());
        try
          {
            read_setup(options.case_file, overrides);
          }
        catch (const Error &e)
          {
            throw Error("Cross check/Variants: variant '" + variant.label + "': " + e.what());
          }
      }
    std::vector<std::pair<std::string, std::string>> overlay;
    for (const auto &variant : top.cross.variants)
      {
        auto overrides = options.overrides;
        overrides.insert(overrides.end(), variant.overrides.begin(), variant.overrides.end());
        std::vector<std::string> variant_plots;
        std::string              variant_plot_error;
        try
          {
            outcome.variants.push_back(run_variant(
                options.case_file, variant.label, overrides, directory / folder_name(variant.label),
                log, variant_plots, variant_plot_error, options.compare_only, options.restart));
          }
        catch (const Error &e)
          {
            outcome.failure = variant.label + ": " + e.what();
            if (parallel::rank() == 0)
              write_sweep_report(outcome, {});
            throw;
          }
        if (!variant_plot_error.empty() && outcome.plot_error.empty())
          outcome.plot_error = variant.label + ": " + variant_plot_error;
        overlay.emplace_back(variant.label,
                             (directory / folder_name(variant.label) / "comparison.csv").string());
        if (parallel::rank() == 0)
          write_sweep_report(outcome, {});
      }
    if (parallel::rank() != 0)
      return outcome; // rank 0 draws and reports
    if (top.cross.plots && outcome.plot_error.empty())
      {
        const auto &first = outcome.variants.front();
        outcome.plot_error =
            draw(top.cross, directory.string(), fs::path(options.case_file).stem().string(),
                 first.tip_labels, first.comparison->window(), overlay, "", "", outcome.plots);
      }
    outcome.report_file = (directory / "report.md").string();
    write_sweep_report(outcome, outcome.plots);
    return outcome;
  }
} // namespace peridsif::crosscheck
