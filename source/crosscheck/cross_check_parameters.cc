#include <peridsif/base/exceptions.h>
#include <peridsif/base/text.h>
#include <peridsif/crosscheck/cross_check_parameters.h>

#include <deal.II/base/parameter_handler.h>

#include <cctype>
#include <set>

#ifndef PERIDSIF_PYTHON
#define PERIDSIF_PYTHON "/usr/bin/python3"
#endif

namespace peridsif::crosscheck
{
  using dealii::ParameterHandler;
  using dealii::Patterns::Anything;
  using dealii::Patterns::Bool;
  using dealii::Patterns::Double;
  using dealii::Patterns::List;
  using dealii::Patterns::Selection;

  CrossCheckParameters::CrossCheckParameters()
      : plot_interpreter(PERIDSIF_PYTHON)
  {
  }

  void CrossCheckParameters::declare_parameters(ParameterHandler &prm)
  {
    prm.enter_subsection("Cross check");
    prm.declare_entry("Arrangements", "regular", List(Selection("regular|irregular"), 1, 2),
                      "The particle arrangements of the PD runs, each compared with the FEM "
                      "run (Peridynamics/Arrangement is set to each in turn).");
    prm.declare_entry("Window start", "0", Double(0.),
                      "Start of the time window of the metrics (s).");
    prm.declare_entry("Window end", "0", Double(0.),
                      "End of the time window of the metrics (s); 0 = Time/End time.");
    prm.declare_entry(
        "Static reference", "none", Selection("none|griffith|tada centre"),
        "Static solution drawn beside the curves (THEORY.md sec. 4): griffith = "
        "the inclined Griffith crack in an infinite plate (one crack with two "
        "tips; a and the angle from its tips); tada centre = Tada's centre crack in "
        "a strip as wide as the plate (K_II = 0). Dynamic K oscillate about it; it is "
        "drawn, not scored.");
    prm.declare_entry("Freund arrival time", "0", Double(0.),
                      "Time (s) at which the load reaches the crack faces all at once, for "
                      "Freund's early-time K_I of a suddenly loaded semi-infinite crack; 0 = no "
                      "Freund reference.");
    prm.declare_entry("Freund pressure", "2", Double(0.),
                      "Crack-face pressure of Freund's solution in units of DSIF/Reference "
                      "stress (2 where the waves from both loaded edges meet at the crack).");
    prm.declare_entry("Freund validity", "0", Double(0.),
                      "How long after the arrival Freund's solution holds (s): until the first "
                      "wave from another feature (far tip, hole, edge, the loaded edges' "
                      "corners) reaches the tip; for a running tip, computed along its path.");
    prm.declare_entry("Freund tolerance", "0", Double(0.),
                      "Largest accepted RMS of (model - Freund) over Freund's window, as a "
                      "fraction of Freund's peak in it, for every run and tip; 0 = reported, not "
                      "scored.");
    prm.declare_entry(
        "Freund exclusion", "0.5e-6", Double(0.),
        "For a crack that runs (Crack growth/Mode = prescribed, a constant speed): the time "
        "after the start of motion (s) left out of the Freund scores and of the fit after the "
        "drop. Freund's K drops to k(v) K_stat at once; the discrete crack advances bond by "
        "bond (PD) and node by node (FEM), and the fields near the tip need a few wave "
        "transits of the tip region to become those of a running crack.");
    prm.declare_entry("Drop tolerance", "0.03", Double(0.),
                      "For a crack that runs at a constant speed: the largest accepted |K(after) "
                      "/ K(before) / k(v) - 1| of the drop of K_I at the start of motion "
                      "(least-squares fits of c sqrt(t - Freund arrival time) before the start "
                      "and after the start plus the exclusion, up to the end of Freund's "
                      "validity); 0 = reported, not scored.");
    prm.declare_entry("Symmetric tips", "false", Bool(),
                      "Whether the two tips are symmetric images, so that their K must agree "
                      "(reported as a check).");
    prm.declare_entry("Pure mode I", "false", Bool(),
                      "Whether the case is pure mode I, so that K_II must vanish (reported as a "
                      "check against Mode II tolerance).");
    prm.declare_entry("Difference tolerance", "0.05", Double(0.),
                      "Largest accepted RMS of (PD - FEM) over the window, as a fraction of the "
                      "peak of |FEM|.");
    prm.declare_entry("Spread tolerance", "0.03", Double(0.),
                      "Largest accepted spread between the q-domains, as a fraction of the peak.");
    prm.declare_entry("Mode II tolerance", "0.01", Double(0.),
                      "Largest accepted |K_II| of a pure mode I case, as a fraction of the peak "
                      "of |K_I|.");
    prm.declare_entry("Variants", "", Anything(),
                      "A sweep: 'label: Subsection/Entry=value & Subsection/Entry=value; label: "
                      "...'. Each variant runs the whole cross-check with its overrides in the "
                      "folder named after its label; the plots overlay them. Empty = one run.");
    prm.declare_entry("Plots", "true", Bool(), "Whether K_I.png and K_II.png are drawn.");
    prm.declare_entry("Plot interpreter", PERIDSIF_PYTHON, Anything(),
                      "The Python interpreter, with matplotlib, that draws the plots.");
    prm.leave_subsection();
  }

  void CrossCheckParameters::parse_parameters(ParameterHandler &prm)
  {
    prm.enter_subsection("Cross check");
    arrangements = text::split_list(prm.get("Arrangements"));
    require(std::set<std::string>(arrangements.begin(), arrangements.end()).size() ==
                arrangements.size(),
            "Cross check/Arrangements: an arrangement is listed twice");
    window_start        = prm.get_double("Window start");
    window_end          = prm.get_double("Window end");
    const auto s        = prm.get("Static reference");
    static_reference    = s == "griffith"      ? StaticReference::griffith
                          : s == "tada centre" ? StaticReference::tada_centre
                                               : StaticReference::none;
    freund_arrival_time = prm.get_double("Freund arrival time");
    freund_pressure     = prm.get_double("Freund pressure");
    freund_validity     = prm.get_double("Freund validity");
    require(freund_arrival_time == 0. || freund_validity > 0.,
            "Cross check/Freund validity must be positive when Freund arrival time is set");
    freund_tolerance     = prm.get_double("Freund tolerance");
    freund_exclusion     = prm.get_double("Freund exclusion");
    drop_tolerance       = prm.get_double("Drop tolerance");
    symmetric_tips       = prm.get_bool("Symmetric tips");
    pure_mode_I          = prm.get_bool("Pure mode I");
    difference_tolerance = prm.get_double("Difference tolerance");
    spread_tolerance     = prm.get_double("Spread tolerance");
    mode_II_tolerance    = prm.get_double("Mode II tolerance");
    variants             = parse_variants(prm.get("Variants"));
    plots                = prm.get_bool("Plots");
    plot_interpreter     = text::trim(prm.get("Plot interpreter"));
    require(!plots || !plot_interpreter.empty(),
            "Cross check/Plot interpreter is empty but Plots is true");
    prm.leave_subsection();
  }

  std::vector<Variant> CrossCheckParameters::parse_variants(const std::string &text)
  {
    std::vector<Variant>  result;
    std::set<std::string> labels, folders;
    for (const auto &item : text::split_list(text, ';'))
      {
        const auto colon = item.find(':');
        require(colon != std::string::npos && !text::trim(item.substr(0, colon)).empty(),
                "Cross check/Variants: '" + item +
                    "' is not of the form 'label: Subsection/Entry=value & ...'");
        Variant v;
        v.label = text::trim(item.substr(0, colon));
        require(labels.insert(v.label).second,
                "Cross check/Variants: the label '" + v.label + "' is repeated");
        require(!folder_name(v.label).empty() && folders.insert(folder_name(v.label)).second,
                "Cross check/Variants: the label '" + v.label +
                    "' gives no folder name of its own (letters, digits, '.', '-')");
        v.overrides = text::split_list(item.substr(colon + 1), '&');
        require(!v.overrides.empty(),
                "Cross check/Variants: variant '" + v.label + "' has no override");
        for (const auto &o : v.overrides)
          {
            const auto eq = o.find('=');
            require(eq != std::string::npos && o.find('/') < eq,
                    "Cross check/Variants: '" + o + "' (variant '" + v.label +
                        "') is not of the form Subsection/Entry=value");
            require(text::trim(o.substr(0, eq)) != "Cross check/Variants",
                    "Cross check/Variants: a variant cannot set the variants");
          }
        result.push_back(std::move(v));
      }
    return result;
  }

  std::string folder_name(const std::string &label)
  {
    std::string name;
    for (const char c : label)
      if (std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '-')
        name += c;
      else if (!name.empty() && name.back() != '_')
        name += '_';
    while (!name.empty() && name.back() == '_')
      name.pop_back();
    return name;
  }
} // namespace peridsif::crosscheck
