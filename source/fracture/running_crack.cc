#include <peridsif/base/exceptions.h>
#include <peridsif/fracture/integration_grid.h>
#include <peridsif/fracture/running_crack.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <string>

namespace peridsif::fracture
{
  namespace
  {
    using Complex = std::complex<double>;

    /// alpha_d, alpha_s and D / v^2 at speed v (see running_crack_velocity_factors()).
    struct SpeedFunctions
    {
      double alpha_d;
      double alpha_s;
      double D_over_v2; ///< D(v) / v^2 (s^2/m^2), without cancellation
    };

    SpeedFunctions speed_functions(const double speed, const WaveSpeeds &speeds)
    {
      const double   inv_cd2 = 1. / (speeds.dilatational * speeds.dilatational);
      const double   inv_cs2 = 1. / (speeds.shear * speeds.shear);
      const double   v2      = speed * speed;
      SpeedFunctions f;
      f.alpha_d = std::sqrt(1. - v2 * inv_cd2);
      f.alpha_s = std::sqrt(1. - v2 * inv_cs2);
      // D = 4 (alpha_d alpha_s - 1) + 4 beta_s - beta_s^2 with beta = v^2 / c^2, and
      // alpha_d alpha_s - 1 = (alpha_d^2 alpha_s^2 - 1) / (alpha_d alpha_s + 1).
      f.D_over_v2 =
          4. * (v2 * inv_cd2 * inv_cs2 - inv_cd2 - inv_cs2) / (1. + f.alpha_d * f.alpha_s) +
          (4. - v2 * inv_cs2) * inv_cs2;
      return f;
    }

    /// The time derivatives of a steady field from its u_i,1 and u_i,1j.
    void add_time_derivatives(const double speed, RunningCrackField &field)
    {
      const Tensor2 &g   = field.displacement_gradient;
      const Point2  &u11 = field.displacement_x1x1;
      field.velocity     = {-speed * g[0], -speed * g[2]};
      field.acceleration = u11 * (speed * speed);
    }

    /// log S(1/v) = (1/pi) int_{1/c_d}^{1/c_s} theta(eta) / (1/v - eta) d eta (see freund_k()).
    double log_freund_S(const double speed, const WaveSpeeds &speeds)
    {
      static const QuadratureRule1D rule = gauss_legendre(64);
      const double                  a = 1. / speeds.dilatational, b = 1. / speeds.shear;
      const double                  middle = b / std::sqrt(2.);
      const auto                    theta  = [a, b](const double eta) {
        const double numerator = 4. * eta * eta * std::sqrt(std::max(eta * eta - a * a, 0.)) *
                                 std::sqrt(std::max(b * b - eta * eta, 0.));
        const double root = b * b - 2. * eta * eta;
        return std::atan2(numerator, root * root);
      };
      double integral = 0.;
      // Each half from its square-root end: eta = end + (middle - end) s^2, s in [0, 1];
      // theta / (1/v - eta) = v theta / (1 - v eta) is finite at v = 0.
      for (const double end : {a, b})
        for (std::size_t k = 0; k < rule.points.size(); ++k)
          {
            const double s      = 0.5 * (rule.points[k] + 1.);
            const double eta    = end + (middle - end) * s * s;
            const double weight = 0.5 * rule.weights[k] * 2. * std::abs(middle - end) * s;
            integral += weight * speed * theta(eta) / (1. - speed * eta);
          }
      return integral / M_PI;
    }
  } // namespace

  void check_running_crack_speed(const double speed, const WaveSpeeds &speeds)
  {
    require(std::isfinite(speed) && speed >= 0. && speed < speeds.rayleigh,
            "running crack: the tip speed must satisfy 0 <= v < c_R = " +
                std::to_string(speeds.rayleigh) + " m/s, got " + std::to_string(speed) + " m/s");
  }

  RunningCrackField running_crack_field_local(const Point2 &local_point, const SifPair &sif,
                                              const double speed, const ElasticConstants &material,
                                              const WaveSpeeds &speeds)
  {
    RunningCrackField field;
    if (speed < running_crack_williams_threshold * speeds.rayleigh)
      {
        static_cast<WilliamsField &>(field) = williams_field_local(local_point, sif, material);
        const Tensor2 u1j = williams_displacement_x1_gradient_local(local_point, sif, material);
        field.displacement_x1x1 = {u1j[0], u1j[2]};
        for (unsigned int i = 0; i < 4; ++i)
          field.velocity_gradient[i] = -speed * u1j[i];
        add_time_derivatives(speed, field);
        return field;
      }

    const SpeedFunctions f  = speed_functions(speed, speeds);
    const double         ad = f.alpha_d, as = f.alpha_s, as2 = 1. + as * as;
    const double         D  = speed * speed * f.D_over_v2;
    const double         KI = sif.K_I, KII = sif.K_II;
    const double         x = local_point.x, y = local_point.y;
    const Complex        I(0., 1.);

    // u_i = C Re[P_i sqrt(z_d) + Q_i sqrt(z_s)] (Im[X] = Re[-i X]), modes I and II summed.
    const double  C    = std::sqrt(2. / M_PI) / (material.G() * D);
    const Complex P[2] = {KI * as2 - 2. * I * KII * as, I * KI * ad * as2 + 2. * KII * ad * as};
    const Complex Q[2] = {-2. * KI * ad * as + I * KII * as * as2, -2. * I * KI * ad - KII * as2};
    const Complex wd = std::sqrt(Complex(x, ad * y)), ws = std::sqrt(Complex(x, as * y));
    // d/dx1 sqrt z = 1/(2 sqrt z), d/dx2 = i alpha d/dx1, d2/dx1^2 sqrt z = -1/(4 z^(3/2)).
    const Complex d1d = 0.5 / wd, d1s = 0.5 / ws;
    const Complex d11d = -0.25 / (wd * wd * wd), d11s = -0.25 / (ws * ws * ws);
    for (unsigned int i = 0; i < 2; ++i)
      {
        const double u   = C * std::real(P[i] * wd + Q[i] * ws);
        const double u1  = C * std::real(P[i] * d1d + Q[i] * d1s);
        const double u2  = C * std::real(I * (ad * P[i] * d1d + as * Q[i] * d1s));
        const double u11 = C * std::real(P[i] * d11d + Q[i] * d11s);
        const double u12 = C * std::real(I * (ad * P[i] * d11d + as * Q[i] * d11s));
        (i == 0 ? field.displacement.x : field.displacement.y)           = u;
        (i == 0 ? field.displacement_x1x1.x : field.displacement_x1x1.y) = u11;
        field.displacement_gradient[2 * i]                               = u1;
        field.displacement_gradient[2 * i + 1]                           = u2;
        field.velocity_gradient[2 * i]                                   = -speed * u11;
        field.velocity_gradient[2 * i + 1]                               = -speed * u12;
      }
    const Tensor2 &g   = field.displacement_gradient;
    const double   e12 = 0.5 * (g[1] + g[2]);
    field.strain       = {{g[0], e12, e12, g[3]}};

    // Closed-form stress (RUNNING_CRACKS.md sec. 2): gamma = sqrt(1 - (v sin th / c)^2),
    // theta_d = atan2(alpha_d sin th, cos th), and c_d/s = cos(theta_d/s / 2) / sqrt(gamma_d/s),
    // s_d/s likewise with sin.
    const double r = local_point.norm(), sin_theta = y / r, cos_theta = x / r;
    const auto   half_angle = [&](const double alpha, const double wave_speed, double &cosine,
                                double &sine) {
      const double ratio = speed * sin_theta / wave_speed;
      const double root  = 1. / std::sqrt(std::sqrt(1. - ratio * ratio));
      const double angle = 0.5 * std::atan2(alpha * sin_theta, cos_theta);
      cosine             = std::cos(angle) * root;
      sine               = std::sin(angle) * root;
    };
    double cd, sd, cs, ss;
    half_angle(ad, speeds.dilatational, cd, sd);
    half_angle(as, speeds.shear, cs, ss);
    const double c = 1. / (D * std::sqrt(2. * M_PI * r));
    const double b = 1. + 2. * ad * ad - as * as, adas = 4. * ad * as;
    const double s11 =
        KI * as2 * c * (b * cd - adas / as2 * cs) - KII * 2. * as * c * (b * sd - as2 * ss);
    const double s22 =
        KI * as2 * c * (-as2 * cd + adas / as2 * cs) + KII * 2. * as * as2 * c * (sd - ss);
    const double s12 = KI * 2. * ad * as2 * c * (sd - ss) + KII * c * (adas * cd - as2 * as2 * cs);
    field.stress     = {{s11, s12, s12, s22}};
    add_time_derivatives(speed, field);
    return field;
  }

  RunningCrackField running_crack_field_local(const Point2 &local_point, const SifPair &sif,
                                              const double speed, const ElasticConstants &material,
                                              const double density)
  {
    const WaveSpeeds speeds = wave_speeds(material, density);
    check_running_crack_speed(speed, speeds);
    return running_crack_field_local(local_point, sif, speed, material, speeds);
  }

  RunningCrackField running_crack_field(const Point2 &point, const TipFrame &frame,
                                        const SifPair &sif, const double speed,
                                        const ElasticConstants &material, const double density)
  {
    const RunningCrackField local =
        running_crack_field_local(frame.to_local(point), sif, speed, material, density);
    RunningCrackField global;
    global.displacement          = frame.vector_to_global(local.displacement);
    global.displacement_gradient = frame.tensor_to_global(local.displacement_gradient);
    global.stress                = frame.tensor_to_global(local.stress);
    global.strain                = frame.tensor_to_global(local.strain);
    global.displacement_x1x1     = frame.vector_to_global(local.displacement_x1x1);
    global.velocity              = frame.vector_to_global(local.velocity);
    global.velocity_gradient     = frame.tensor_to_global(local.velocity_gradient);
    global.acceleration          = frame.vector_to_global(local.acceleration);
    return global;
  }

  double freund_k(const double speed, const ElasticConstants &material, const double density)
  {
    const WaveSpeeds speeds = wave_speeds(material, density);
    check_running_crack_speed(speed, speeds);
    return (1. - speed / speeds.rayleigh) / std::sqrt(1. - speed / speeds.dilatational) *
           std::exp(log_freund_S(speed, speeds));
  }

  double freund_k_II(const double speed, const ElasticConstants &material, const double density)
  {
    const WaveSpeeds speeds = wave_speeds(material, density);
    check_running_crack_speed(speed, speeds);
    return (1. - speed / speeds.rayleigh) / std::sqrt(1. - speed / speeds.shear) *
           std::exp(log_freund_S(speed, speeds));
  }

  double freund_running_sif(const double sigma_star, const double time_since_arrival,
                            const double tau, const double speed, const ElasticConstants &material,
                            const double density)
  {
    require(std::isfinite(tau) && tau >= 0.,
            "running crack: the start time tau must be >= 0, got " + std::to_string(tau) + " s");
    const double k      = freund_k(speed, material, density); // also checks speed and density
    const double K_stat = freund_mode_I_sif(sigma_star, time_since_arrival, material, density);
    return time_since_arrival < tau ? K_stat : k * K_stat;
  }

  SifPair running_crack_velocity_factors(const double speed, const ElasticConstants &material,
                                         const WaveSpeeds &speeds)
  {
    const SpeedFunctions f = speed_functions(speed, speeds);
    // A = E* v^2 alpha / (2 mu c_s^2 D) = (E* / (2 mu)) alpha / (c_s^2 D / v^2).
    const double common =
        material.E_star() / (2. * material.G() * speeds.shear * speeds.shear * f.D_over_v2);
    return {common * f.alpha_d, common * f.alpha_s};
  }

  SifPair running_crack_velocity_factors(const double speed, const ElasticConstants &material,
                                         const double density)
  {
    const WaveSpeeds speeds = wave_speeds(material, density);
    check_running_crack_speed(speed, speeds);
    return running_crack_velocity_factors(speed, material, speeds);
  }

  double running_crack_energy_release_rate(const SifPair &sif, const double speed,
                                           const ElasticConstants &material, const double density)
  {
    const SifPair A = running_crack_velocity_factors(speed, material, density);
    return (A.K_I * sif.K_I * sif.K_I + A.K_II * sif.K_II * sif.K_II) / material.E_star();
  }
} // namespace peridsif::fracture
