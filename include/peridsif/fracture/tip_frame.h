#pragma once
/**
 * @file tip_frame.h
 * The crack-tip frame of THEORY.md sec. 2: x' = R (x - x_tip) with
 * R = [[cos phi, sin phi], [-sin phi, cos phi]], phi the direction of crack
 * advance. The crack lies along -x'_1.
 */
#include <peridsif/base/point.h>

namespace peridsif::fracture
{
  /// A crack tip and the unit direction in which the crack would advance.
  struct TipFrame
  {
    Point2 tip;       ///< tip position, global frame (m)
    Point2 direction; ///< unit vector (cos phi, sin phi) of crack advance

    /**
     * @param[in] tip_position the crack tip (m)
     * @param[in] advance_direction direction of crack advance, any non-zero
     *   length (it is normalised)
     * @throws peridsif::Error if @p advance_direction is zero or not finite
     */
    TipFrame(const Point2 &tip_position, const Point2 &advance_direction);

    /// R v: a global vector in the tip frame.
    Point2 vector_to_local(const Point2 &v) const
    {
      return {direction.x * v.x + direction.y * v.y, -direction.y * v.x + direction.x * v.y};
    }
    /// R^T v: a tip-frame vector in the global frame.
    Point2 vector_to_global(const Point2 &v) const
    {
      return {direction.x * v.x - direction.y * v.y, direction.y * v.x + direction.x * v.y};
    }
    /// x' = R (x - x_tip).
    Point2 to_local(const Point2 &point) const { return vector_to_local(point - tip); }
    /// x = x_tip + R^T x'.
    Point2 to_global(const Point2 &local_point) const
    {
      return tip + vector_to_global(local_point);
    }
    /// T' = R T R^T (stress, strain or displacement gradient), row-major.
    Tensor2 tensor_to_local(const Tensor2 &t) const { return rotate(t, direction.x, direction.y); }
    /// T = R^T T' R, row-major.
    Tensor2 tensor_to_global(const Tensor2 &t) const
    {
      return rotate(t, direction.x, -direction.y);
    }

  private:
    /// Q T Q^T with Q = [[c, s], [-s, c]].
    static Tensor2 rotate(const Tensor2 &t, const double c, const double s)
    {
      // Q T: rows (c t0 + s t2, c t1 + s t3), (-s t0 + c t2, -s t1 + c t3).
      const double a0 = c * t[0] + s * t[2], a1 = c * t[1] + s * t[3];
      const double a2 = -s * t[0] + c * t[2], a3 = -s * t[1] + c * t[3];
      // (Q T) Q^T: Q^T = [[c, -s], [s, c]].
      return {{a0 * c + a1 * s, -a0 * s + a1 * c, a2 * c + a3 * s, -a2 * s + a3 * c}};
    }
  };
} // namespace peridsif::fracture
