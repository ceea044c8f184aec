#pragma once
/**
 * @file elastic_constants.h
 * Isotropic linear elastic constants of a 2D (plane strain or plane stress)
 * solid, and the in-plane Hooke law.
 */
#include <peridsif/base/point.h>

namespace peridsif::fracture
{
  /// The 2D idealisation of the plate.
  enum class PlaneCondition
  {
    strain, ///< eps_33 = 0
    stress  ///< sigma_33 = 0
  };

  /**
   * Young's modulus, Poisson's ratio and the plane condition, with the
   * derived constants that the fracture formulas need.
   */
  struct ElasticConstants
  {
    double         E               = 0.; ///< Young's modulus (Pa)
    double         nu              = 0.; ///< Poisson's ratio (-)
    PlaneCondition plane_condition = PlaneCondition::strain;

    /**
     * Set and validate the constants.
     * @param[in] youngs_modulus E (Pa), must be > 0
     * @param[in] poisson_ratio nu, must satisfy -1 < nu < 0.5
     * @param[in] condition plane strain or plane stress
     * @throws peridsif::Error on invalid values
     */
    ElasticConstants(double youngs_modulus, double poisson_ratio, PlaneCondition condition);

    /// Throw peridsif::Error unless E > 0 and -1 < nu < 0.5.
    void validate() const;

    /// Shear modulus G = E / (2 (1 + nu)) (Pa).
    double G() const { return E / (2. * (1. + nu)); }
    /// 3D Lame constant lambda = E nu / ((1 + nu)(1 - 2 nu)) (Pa).
    double lambda() const { return E * nu / ((1. + nu) * (1. - 2. * nu)); }
    /**
     * The lambda of the in-plane Hooke law sigma = lambda* tr(eps) I + 2 G eps:
     * lambda (plane strain), 2 G nu / (1 - nu) (plane stress) (Pa).
     */
    double lambda_in_plane() const
    {
      return plane_condition == PlaneCondition::strain ? lambda() : 2. * G() * nu / (1. - nu);
    }
    /// Kolosov constant: 3 - 4 nu (plane strain), (3 - nu)/(1 + nu) (plane stress).
    double kappa() const
    {
      return plane_condition == PlaneCondition::strain ? 3. - 4. * nu : (3. - nu) / (1. + nu);
    }
    /// E* = E (plane stress), E / (1 - nu^2) (plane strain) (Pa).
    double E_star() const
    {
      return plane_condition == PlaneCondition::strain ? E / (1. - nu * nu) : E;
    }

    /**
     * In-plane Hooke stress C : eps with eps = sym(@p grad_u) for the plane
     * condition: sigma = lambda_in_plane() tr(eps) I + 2 G eps.
     * @param[in] grad_u displacement gradient du_i/dx_j, row-major {11, 12, 21, 22}
     * @return the (symmetric) in-plane stress, row-major (Pa)
     */
    Tensor2 stress(const Tensor2 &grad_u) const
    {
      const double lambda_star = lambda_in_plane();
      const double two_G       = 2. * G();
      const double shear       = 0.5 * (grad_u[1] + grad_u[2]);
      const double trace       = grad_u[0] + grad_u[3];
      return {{lambda_star * trace + two_G * grad_u[0], two_G * shear, two_G * shear,
               lambda_star * trace + two_G * grad_u[3]}};
    }
  };
} // namespace peridsif::fracture
