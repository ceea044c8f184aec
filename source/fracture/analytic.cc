#include <peridsif/base/exceptions.h>
#include <peridsif/fracture/analytic.h>

#include <cmath>
#include <string>

namespace peridsif::fracture
{
  WaveSpeeds wave_speeds(const ElasticConstants &material, const double density)
  {
    material.validate();
    require(std::isfinite(density) && density > 0.,
            "density must be positive, got " + std::to_string(density) + " kg/m^3");
    WaveSpeeds   speeds;
    const double G      = material.G();
    speeds.dilatational = std::sqrt((material.lambda_in_plane() + 2. * G) / density);
    speeds.shear        = std::sqrt(G / density);

    // Rayleigh: with x = (c/c_s)^2, k = (c_s/c_d)^2, squaring
    // (2 - x)^2 = 4 sqrt(1 - x) sqrt(1 - k x) and dropping the root x = 0 gives
    // x^3 - 8 x^2 + (24 - 16 k) x - 16 (1 - k) = 0, negative at 0 and 1 at x = 1;
    // its root in (0, 1) is the Rayleigh speed (bisection).
    const double k = (speeds.shear * speeds.shear) / (speeds.dilatational * speeds.dilatational);
    const auto   cubic = [k](const double x) {
      return ((x - 8.) * x + (24. - 16. * k)) * x - 16. * (1. - k);
    };
    double lower = 0., upper = 1.;
    for (unsigned int iteration = 0; iteration < 200 && upper - lower > 1e-16; ++iteration)
      {
        const double middle                  = 0.5 * (lower + upper);
        (cubic(middle) < 0. ? lower : upper) = middle;
      }
    speeds.rayleigh = speeds.shear * std::sqrt(0.5 * (lower + upper));
    return speeds;
  }

  double freund_mode_I_sif(const double pressure, const double time,
                           const ElasticConstants &material, const double density)
  {
    const WaveSpeeds speeds = wave_speeds(material, density);
    if (time <= 0.)
      return 0.;
    const double ratio = speeds.shear / speeds.dilatational;
    return 4. * pressure * ratio * std::sqrt(1. - ratio * ratio) *
           std::sqrt(speeds.dilatational * time / M_PI);
  }

  double tada_centre_crack_factor(const double a_over_b)
  {
    require(std::isfinite(a_over_b) && a_over_b >= 0. && a_over_b < 1.,
            "centre crack: need 0 <= a/b < 1, got a/b = " + std::to_string(a_over_b));
    const double L2 = a_over_b * a_over_b;
    return (1. - 0.025 * L2 + 0.06 * L2 * L2) / std::sqrt(std::cos(0.5 * M_PI * a_over_b));
  }

  double tada_edge_crack_factor(const double a_over_b)
  {
    require(std::isfinite(a_over_b) && a_over_b >= 0. && a_over_b < 1.,
            "edge crack: need 0 <= a/b < 1, got a/b = " + std::to_string(a_over_b));
    const double angle = 0.5 * M_PI * a_over_b;
    // sqrt(tan(angle) / angle) -> 1 as a/b -> 0.
    const double root          = angle > 0. ? std::sqrt(std::tan(angle) / angle) : 1.;
    const double one_minus_sin = 1. - std::sin(angle);
    return root * (0.752 + 2.02 * a_over_b + 0.37 * one_minus_sin * one_minus_sin * one_minus_sin) /
           std::cos(angle);
  }

  SifPair inclined_griffith_sif(const double remote_stress, const double half_length,
                                const double crack_angle)
  {
    require(std::isfinite(half_length) && half_length > 0.,
            "Griffith crack: the half-length must be positive");
    const double K0 = remote_stress * std::sqrt(M_PI * half_length);
    const double c = std::cos(crack_angle), s = std::sin(crack_angle);
    return {K0 * c * c, K0 * s * c};
  }
} // namespace peridsif::fracture
