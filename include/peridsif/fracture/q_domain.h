#pragma once
/**
 * @file q_domain.h
 * The weight function q of the domain form of the interaction integral
 * (seed Eq. 15, THEORY.md sec. 2): q = 1 inside S1, 0 outside S2, linear in
 * between. Circles (q = (r2 - r)/(r2 - r1) on the annulus) and rectangles
 * centred on the tip and aligned with the tip frame (q the product of two 1D
 * linear ramps [A]).
 */
#include <peridsif/base/point.h>

#include <string>

namespace peridsif::fracture
{
  /// The q-function of one integration domain, in the tip frame.
  struct QDomain
  {
    enum class Shape
    {
      circle,
      rectangle
    };

    std::string name; ///< label for output (e.g. "A")
    Shape       shape = Shape::circle;
    /// Circle: inner radius r1 (m). Rectangle: FULL inner side length along x'_1 (m).
    double inner = 0.;
    /// Circle: outer radius r2 (m). Rectangle: FULL outer side length along x'_1 (m).
    double outer = 0.;
    /// Rectangle only: FULL inner side length along x'_2 (m).
    double inner_height = 0.;
    /// Rectangle only: FULL outer side length along x'_2 (m).
    double outer_height = 0.;

    /// A circular domain with radii @p inner_radius < @p outer_radius (m).
    static QDomain make_circle(const std::string &name, double inner_radius, double outer_radius);
    /// A square domain with FULL side lengths @p inner_side < @p outer_side (m).
    static QDomain make_square(const std::string &name, double inner_side, double outer_side);
    /// A rectangular domain with FULL side lengths along x'_1 (width) and x'_2 (height) (m).
    static QDomain make_rectangle(const std::string &name, double inner_width, double inner_height,
                                  double outer_width, double outer_height);

    /// Throw peridsif::Error unless 0 < inner < outer (and likewise the heights).
    void validate() const;

    /// Whether @p local_point lies in the open support of q (inside S2).
    bool in_support(const Point2 &local_point) const;
    /// q at @p local_point (tip frame).
    double value(const Point2 &local_point) const;
    /**
     * grad q at @p local_point (tip frame), (dq/dx'_1, dq/dx'_2). On a kink
     * (r = r1, r = r2 or a rectangle side) the value of the outer side is
     * returned; quadrature points never lie there.
     */
    Point2 gradient(const Point2 &local_point) const;
    /// The radius of the smallest circle about the tip that holds the support (m).
    double support_radius() const;
    /// The radius of the largest circle about the tip inside the inner
    /// boundary, where q = 1 (m): r1, or half the smaller inner side.
    double inner_radius() const;
  };
} // namespace peridsif::fracture
