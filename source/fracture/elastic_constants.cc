#include <peridsif/base/exceptions.h>
#include <peridsif/fracture/elastic_constants.h>

#include <cmath>
#include <string>

namespace peridsif::fracture
{
  ElasticConstants::ElasticConstants(const double youngs_modulus, const double poisson_ratio,
                                     const PlaneCondition condition)
      : E(youngs_modulus)
      , nu(poisson_ratio)
      , plane_condition(condition)
  {
    validate();
  }

  void ElasticConstants::validate() const
  {
    require(std::isfinite(E) && E > 0.,
            "Young's modulus must be positive, got E = " + std::to_string(E) + " Pa");
    require(std::isfinite(nu) && nu > -1. && nu < 0.5,
            "Poisson's ratio must satisfy -1 < nu < 0.5, got nu = " + std::to_string(nu));
  }
} // namespace peridsif::fracture
