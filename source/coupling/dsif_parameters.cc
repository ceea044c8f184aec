#include <peridsif/base/exceptions.h>
#include <peridsif/base/text.h>
#include <peridsif/coupling/dsif_parameters.h>

#include <deal.II/base/parameter_handler.h>

#include <cmath>
#include <iomanip>
#include <set>
#include <sstream>

namespace peridsif::coupling
{
  using dealii::ParameterHandler;
  using dealii::Patterns::Anything;
  using dealii::Patterns::Bool;
  using dealii::Patterns::Double;
  using dealii::Patterns::Selection;

  namespace
  {
    using text::trim;

    double to_double(const std::string &number, const std::string &where)
    {
      const auto value = text::to_double(number);
      if (value && std::isfinite(*value))
        return *value;
      throw Error("DSIF/" + where + ": cannot read '" + number + "' as a number");
    }

    const char *default_domains =
      "B: circle 1.2e-3 1.4e-3; A: circle 0.8e-3 1.0e-3; C: square 1.5e-3 1.7e-3";
  } // namespace

  DsifParameters::DsifParameters()
    : domains(parse_domains(default_domains))
  {}

  std::vector<fracture::QDomain> DsifParameters::parse_domains(const std::string &text)
  {
    std::vector<fracture::QDomain> result;
    std::set<std::string>          names;
    for (const auto &item : peridsif::text::split_list(text, ';'))
      {
        const auto colon = item.find(':');
        require(colon != std::string::npos && !trim(item.substr(0, colon)).empty(),
                "DSIF/Domains: '" + item +
                  "' is not of the form 'name: circle r1 r2', 'name: square s1 s2' or "
                  "'name: rectangle w1 h1 w2 h2'");
        const std::string name = trim(item.substr(0, colon));
        require(names.insert(name).second, "DSIF/Domains: the name '" + name + "' is repeated");
        std::istringstream       words(item.substr(colon + 1));
        std::string              shape, word;
        std::vector<double>      sizes;
        words >> shape;
        while (words >> word)
          sizes.push_back(to_double(word, "Domains (" + name + ")"));
        auto expect = [&](const std::size_t n) {
          require(sizes.size() == n, "DSIF/Domains: domain '" + name + "' (" + shape + ") needs " +
                                       std::to_string(n) + " sizes in m, got " +
                                       std::to_string(sizes.size()));
        };
        try
          {
            if (shape == "circle")
              {
                expect(2);
                result.push_back(fracture::QDomain::make_circle(name, sizes[0], sizes[1]));
              }
            else if (shape == "square")
              {
                expect(2);
                result.push_back(fracture::QDomain::make_square(name, sizes[0], sizes[1]));
              }
            else if (shape == "rectangle")
              {
                expect(4);
                result.push_back(fracture::QDomain::make_rectangle(name, sizes[0], sizes[1],
                                                                   sizes[2], sizes[3]));
              }
            else
              throw Error("DSIF/Domains: domain '" + name + "' has unknown shape '" + shape +
                          "' (circle|square|rectangle)");
            result.back().validate();
          }
        catch (const Error &e)
          {
            const std::string what = e.what();
            if (what.rfind("DSIF/", 0) == 0)
              throw;
            throw Error("DSIF/Domains: domain '" + name + "': " + what);
          }
      }
    require(!result.empty(), "DSIF/Domains: at least one q-domain is needed");
    return result;
  }

  std::string DsifParameters::format_domains(const std::vector<fracture::QDomain> &domains)
  {
    std::ostringstream text;
    text << std::setprecision(12);
    for (std::size_t k = 0; k < domains.size(); ++k)
      {
        const auto &q = domains[k];
        if (k > 0)
          text << "; ";
        text << q.name << ": ";
        if (q.shape == fracture::QDomain::Shape::circle)
          text << "circle " << q.inner << ' ' << q.outer;
        else if (q.inner == q.inner_height && q.outer == q.outer_height)
          text << "square " << q.inner << ' ' << q.outer;
        else
          text << "rectangle " << q.inner << ' ' << q.inner_height << ' ' << q.outer << ' '
               << q.outer_height;
      }
    return text.str();
  }

  void DsifParameters::declare_parameters(ParameterHandler &prm)
  {
    prm.enter_subsection("DSIF");
    prm.declare_entry("Output interval", "0", Double(0.),
                      "Time between two extractions of K (s), >= 0; 0 = every step. K is "
                      "always extracted at t = 0.");
    prm.declare_entry("Normalisation length", "7.07e-3", Double(0.),
                      "The crack length a of K / (sigma_0 sqrt(pi a)) (m), > 0: the half-length "
                      "of a centre crack, the full length of an edge crack.");
    prm.declare_entry("Reference stress", "1e6", Double(0.),
                      "The applied stress sigma_0 of K / (sigma_0 sqrt(pi a)) (Pa), > 0.");
    prm.declare_entry("Domains", default_domains, Anything(),
                      "The q-domains, each evaluated at every crack tip: a ';'-separated list "
                      "of 'name: circle r1 r2' (radii, m), 'name: square s1 s2' (FULL inner "
                      "and outer side lengths, m) or 'name: rectangle w1 h1 w2 h2' (FULL "
                      "side lengths along and across the crack, m), 0 < inner < outer. Keep "
                      "r1 (half the inner side) >= the horizon (skin effect) and the support "
                      "inside the plate.");
    prm.declare_entry("Stress", "collapsed", Selection("collapsed|mls"),
                      "The actual stress of the interaction integral: 'collapsed' = the PD "
                      "collapsed stress (seed Eq. 12; the default: on PD solutions its K_II is "
                      "the more accurate and its K the more path-independent), 'mls' = C : eps "
                      "of the MLS displacement gradient (exact for fields that are not PD "
                      "solutions, such as an imposed Williams field; saves the stress pass).");
    prm.declare_entry("Integration", "gauss", Selection("particles|gauss"),
                      "Quadrature of the domain integral: 'gauss' = Gauss points covering the "
                      "q-domain with MLS-interpolated fields (the default: 0.05 % on exact "
                      "fields), 'particles' = nodal integration over the particles with their "
                      "volumes (the seed's; 1 to 3 % errors from the kinks of q).");
    prm.declare_entry("MLS support", "2", Double(0.),
                      "Support radius of the MLS weight in horizons (-), > 0; the seed's "
                      "cubic spline reaches 2 delta.");
    prm.declare_entry("Diffraction", "true", Bool(),
                      "Whether MLS weights are diffracted around the crack tips (Organ et "
                      "al. 1996); false = visibility criterion.");
    prm.declare_entry("Diffraction exponent", "2", Double(0.),
                      "The exponent lambda of the diffracted distance (-), > 0; 1 = the bent "
                      "path length.");
    prm.declare_entry("Near-tip exclusion", "2", Double(0.),
                      "Radius about a RUNNING tip, in horizons (>= 0), inside which the "
                      "inertia and transient (q dA) terms of the moving-crack interaction "
                      "integral are left out: each diverges like log r at the tip and only "
                      "their sum, zero for the steady near-tip field, is integrable, which the "
                      "MLS fields within a support of the tip cannot represent. Kept inside "
                      "each q-domain's inner boundary. The default 2 is the MLS support at its "
                      "default of 2 horizons (0.05 % on exact running-crack fields); unused for "
                      "stationary tips.");
    prm.declare_entry("Grid orders", "8, 4, 48, 12", Anything(),
                      "Gauss orders of the 'gauss' integration, four integers >= 1: radial "
                      "points in the inner disc, radial points on the ring, angular points "
                      "(circles), points per direction and sub-rectangle (rectangles).");
    prm.leave_subsection();
  }

  void DsifParameters::parse_parameters(ParameterHandler &prm)
  {
    prm.enter_subsection("DSIF");
    output_interval      = prm.get_double("Output interval");
    normalisation_length = prm.get_double("Normalisation length");
    reference_stress     = prm.get_double("Reference stress");
    const std::string domain_text = prm.get("Domains");
    stress      = prm.get("Stress") == "collapsed" ? StressSource::collapsed : StressSource::mls;
    integration = prm.get("Integration") == "particles" ? Integration::particles :
                                                          Integration::gauss;
    mls_support          = prm.get_double("MLS support");
    diffraction          = prm.get_bool("Diffraction");
    diffraction_exponent = prm.get_double("Diffraction exponent");
    near_tip_exclusion   = prm.get_double("Near-tip exclusion");
    const std::string orders_text = prm.get("Grid orders");
    prm.leave_subsection();

    require(normalisation_length > 0., "DSIF/Normalisation length must be > 0 (m)");
    require(reference_stress > 0., "DSIF/Reference stress must be > 0 (Pa)");
    require(mls_support > 0., "DSIF/MLS support must be > 0 (horizons)");
    require(diffraction_exponent > 0., "DSIF/Diffraction exponent must be > 0");
    domains = parse_domains(domain_text);

    const auto items = text::split_list(orders_text, ',');
    require(items.size() == 4,
            "DSIF/Grid orders: four integers are needed (inner radial, ring radial, angular, "
            "rectangle), got '" + orders_text + "'");
    unsigned int values[4];
    for (int k = 0; k < 4; ++k)
      {
        const double v = to_double(items[k], "Grid orders");
        require(v >= 1. && v <= 1000. && v == std::floor(v),
                "DSIF/Grid orders: '" + items[k] + "' is not an integer in [1, 1000]");
        values[k] = static_cast<unsigned int>(v);
      }
    grid_orders.n_radial_inner = values[0];
    grid_orders.n_radial_ring  = values[1];
    grid_orders.n_angular      = values[2];
    grid_orders.n_rectangle    = values[3];
  }
} // namespace peridsif::coupling
