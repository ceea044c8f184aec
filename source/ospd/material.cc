#include <peridsif/base/exceptions.h>
#include <peridsif/ospd/material.h>

#include <cmath>

namespace peridsif::ospd
{
  Material::Material(const double E, const double nu, const double rho, const PlaneCondition plane)
    : youngs_modulus(E)
    , poissons_ratio(nu)
    , density(rho)
    , plane_condition(plane)
  {
    require(E > 0., "Young's modulus must be > 0");
    require(nu > -1. && nu < 0.5, "Poisson's ratio must satisfy -1 < nu < 0.5");
    require(rho > 0., "the density must be > 0");
  }

  Material::Material(const parameters::Material &p)
    : Material(p.youngs_modulus, p.poissons_ratio, p.density, p.plane_condition)
  {}

  double Material::lame_lambda() const
  {
    return youngs_modulus * poissons_ratio /
           ((1. + poissons_ratio) * (1. - 2. * poissons_ratio));
  }

  double Material::lambda_star() const
  {
    if (plane_condition == PlaneCondition::strain)
      return lame_lambda();
    return 2. * shear_modulus() * poissons_ratio / (1. - poissons_ratio);
  }

  double Material::dilatational_wave_speed() const
  {
    return std::sqrt((lambda_star() + 2. * shear_modulus()) / density);
  }
} // namespace peridsif::ospd
