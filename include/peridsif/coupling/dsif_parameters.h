#pragma once
/**
 * @file dsif_parameters.h
 * The case-file subsection "DSIF": how stress intensity factors are
 * extracted from the particle model (step-44 style: declare_parameters(),
 * parse_parameters()). The choices the seed paper leaves open (THEORY.md
 * sec. 2: which actual stress, which quadrature) are entries here, with the
 * defaults chosen by the measurements of tests/test_coupling.cc.
 */
#include <peridsif/fracture/integration_grid.h>
#include <peridsif/fracture/q_domain.h>

#include <string>
#include <vector>

namespace dealii
{
  class ParameterHandler;
}

namespace peridsif::coupling
{
  /// Parameters of the PD-side DSIF extraction (subsection "DSIF").
  struct DsifParameters
  {
    /// Which actual stress enters the interaction integral.
    enum class StressSource
    {
      collapsed, ///< the PD collapsed stress of each particle (seed Eq. 12)
      mls        ///< C : eps with eps = sym(grad u) from the MLS displacement gradient
    };

    /// Where the interaction integral is sampled.
    enum class Integration
    {
      particles, ///< nodal integration over the particles, weight = particle volume (the seed's)
      gauss      ///< Gauss points of fracture::integration_grid(), fields MLS-interpolated
    };

    /// Time between two extractions (s); 0 = every step.
    double output_interval = 0.;
    /// The length a of K / (sigma_0 sqrt(pi a)) (m), > 0.
    double normalisation_length = 7.07e-3;
    /// The stress sigma_0 of K / (sigma_0 sqrt(pi a)) (Pa), > 0.
    double reference_stress = 1e6;
    /// The q-domains, evaluated at every tip, in output order.
    std::vector<fracture::QDomain> domains;
    /// Default collapsed: on PD solutions its K_II was the more accurate
    /// (static inclined crack: within 0.4 % against 1 to 2.6 % with mls)
    /// and its K the more path-independent (case 1: 0.6 % against 1.6 %);
    /// mls is exact only for fields that are not PD solutions.
    StressSource stress = StressSource::collapsed;
    /// Default gauss: 0.05 % on an imposed Williams field, against 1 to 2 %
    /// for nodal integration (the kinks of q cut the particle cells).
    Integration integration = Integration::gauss;
    /// Support radius of the MLS weight, in horizons (> 0; 2 = the seed's 2 delta).
    double mls_support = 2.;
    /// Diffraction of the MLS weights around the crack tips (else visibility).
    bool diffraction = true;
    /// Exponent lambda of the diffracted distance (> 0).
    double diffraction_exponent = 2.;
    /// The near-tip exclusion of a running tip's q dA terms, in horizons
    /// (>= 0; fracture::interaction_integral()), at most each q-domain's
    /// inner radius. Default 2 = the MLS support: on an imposed exact
    /// running-crack field at d = 0.05 mm K is then within 0.05 % (0.3 and
    /// 0.6 c_R), against 4 % and 20 % with none.
    double near_tip_exclusion = 2.;
    /// Quadrature orders of the Gauss integration.
    fracture::IntegrationGridOrders grid_orders;

    /// Default: the seed's domains A, B, C (THEORY.md / CASES.md case 1).
    DsifParameters();

    /// Declare the entries of subsection "DSIF" in @p prm.
    static void declare_parameters(dealii::ParameterHandler &prm);
    /**
     * Read subsection "DSIF" of @p prm.
     * @throws peridsif::Error (one line) on an invalid domain list or value
     */
    void parse_parameters(dealii::ParameterHandler &prm);

    /**
     * Parse a domain list such as
     * "B: circle 1.2e-3 1.4e-3; A: circle 0.8e-3 1.0e-3; C: square 1.5e-3 1.7e-3;
     *  D: rectangle w1 h1 w2 h2" (radii, or FULL side lengths, in m).
     * @throws peridsif::Error on a malformed item, a repeated name or an
     *   invalid domain (inner >= outer, non-positive sizes)
     */
    static std::vector<fracture::QDomain> parse_domains(const std::string &text);
    /// The inverse of parse_domains() (for used_parameters.prm and logs).
    static std::string format_domains(const std::vector<fracture::QDomain> &domains);
  };
} // namespace peridsif::coupling
