#include <peridsif/fracture/williams.h>

#include <cmath>
#include <complex>

namespace peridsif::fracture
{
  WilliamsField williams_field_local(const Point2 &local_point, const SifPair &sif,
                                     const ElasticConstants &material)
  {
    const double r     = local_point.norm();
    const double theta = std::atan2(local_point.y, local_point.x);
    const double kappa = material.kappa();
    const double A     = 1. / (2. * material.G() * std::sqrt(2. * M_PI));

    const double c = std::cos(theta), s = std::sin(theta);
    const double ch = std::cos(0.5 * theta), sh = std::sin(0.5 * theta);
    const double c3h = std::cos(1.5 * theta), s3h = std::sin(1.5 * theta);
    const double KI = sif.K_I, KII = sif.K_II;

    // u_i = A sqrt(r) f_i(theta), f_i' = d f_i / d theta (THEORY.md sec. 2).
    const double f1 = KI * ch * (kappa - c) + KII * sh * (kappa + 2. + c);
    const double f2 = KI * sh * (kappa - c) - KII * ch * (kappa - 2. + c);
    const double df1 =
        KI * (-0.5 * sh * (kappa - c) + ch * s) + KII * (0.5 * ch * (kappa + 2. + c) - sh * s);
    const double df2 =
        KI * (0.5 * ch * (kappa - c) + sh * s) - KII * (-0.5 * sh * (kappa - 2. + c) - ch * s);

    WilliamsField field;
    const double  sqrt_r = std::sqrt(r);
    field.displacement   = {A * sqrt_r * f1, A * sqrt_r * f2};

    // d/dx_1 = cos th d/dr - (sin th / r) d/dth; d/dx_2 = sin th d/dr + (cos th / r) d/dth.
    const double B              = A / sqrt_r;
    field.displacement_gradient = {{B * (0.5 * c * f1 - s * df1), B * (0.5 * s * f1 + c * df1),
                                    B * (0.5 * c * f2 - s * df2), B * (0.5 * s * f2 + c * df2)}};
    const Tensor2 &g            = field.displacement_gradient;
    const double   e12          = 0.5 * (g[1] + g[2]);
    field.strain                = {{g[0], e12, e12, g[3]}};

    // Closed-form Williams stress, c = 1/sqrt(2 pi r).
    const double cr  = 1. / std::sqrt(2. * M_PI * r);
    const double s11 = cr * (KI * ch * (1. - sh * s3h) - KII * sh * (2. + ch * c3h));
    const double s22 = cr * (KI * ch * (1. + sh * s3h) + KII * sh * ch * c3h);
    const double s12 = cr * (KI * sh * ch * c3h + KII * ch * (1. - sh * s3h));
    field.stress     = {{s11, s12, s12, s22}};
    return field;
  }

  Tensor2 williams_displacement_x1_gradient_local(const Point2 &local_point, const SifPair &sif,
                                                  const ElasticConstants &material)
  {
    // Kolosov-Muskhelishvili form of the same field (see the header): phi = a sqrt(z),
    // psi = b sqrt(z), principal roots (theta in (-pi, pi], as atan2 above).
    using Complex        = std::complex<double>;
    const Complex z      = {local_point.x, local_point.y};
    const Complex a      = Complex(sif.K_I, -sif.K_II) / std::sqrt(2. * M_PI);
    const Complex b      = std::conj(a) - 0.5 * a;
    const Complex z_m3_2 = 1. / (z * std::sqrt(z)); // z^(-3/2)
    const Complex phi_2  = -0.25 * a * z_m3_2;      // phi''
    const Complex phi_3  = -1.5 * phi_2 / z;        // phi'''
    const Complex psi_2  = -0.25 * b * z_m3_2;      // psi''
    const double  kappa  = material.kappa();
    const double  two_G  = 2. * material.G();
    const Complex u_11 =
        (kappa * phi_2 - 2. * std::conj(phi_2) - z * std::conj(phi_3) - std::conj(psi_2)) / two_G;
    const Complex u_12 =
        Complex(0., 1.) * (kappa * phi_2 + z * std::conj(phi_3) + std::conj(psi_2)) / two_G;
    return {{u_11.real(), u_12.real(), u_11.imag(), u_12.imag()}};
  }

  WilliamsField williams_field(const Point2 &point, const TipFrame &frame, const SifPair &sif,
                               const ElasticConstants &material)
  {
    const WilliamsField local = williams_field_local(frame.to_local(point), sif, material);
    WilliamsField       global;
    global.displacement          = frame.vector_to_global(local.displacement);
    global.displacement_gradient = frame.tensor_to_global(local.displacement_gradient);
    global.stress                = frame.tensor_to_global(local.stress);
    global.strain                = frame.tensor_to_global(local.strain);
    return global;
  }
} // namespace peridsif::fracture
