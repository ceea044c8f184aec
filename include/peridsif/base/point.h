#pragma once
/**
 * @file point.h
 * Small 2D value types shared by every module. They carry no deal.II
 * dependency so that the particle code stays light to compile.
 */
#include <array>
#include <cmath>

namespace peridsif
{
  /// A point or vector in the plane (m).
  struct Point2
  {
    double x = 0.;
    double y = 0.;

    constexpr Point2 operator+(const Point2 &o) const { return {x + o.x, y + o.y}; }
    constexpr Point2 operator-(const Point2 &o) const { return {x - o.x, y - o.y}; }
    constexpr Point2 operator*(const double s) const { return {x * s, y * s}; }
    constexpr bool   operator==(const Point2 &o) const { return x == o.x && y == o.y; }
    double           norm() const { return std::hypot(x, y); }
    constexpr double norm_square() const { return x * x + y * y; }
  };

  constexpr double dot(const Point2 &a, const Point2 &b) { return a.x * b.x + a.y * b.y; }
  /// z-component of the cross product a x b.
  constexpr double cross(const Point2 &a, const Point2 &b) { return a.x * b.y - a.y * b.x; }

  /// A straight segment from @p a to @p b.
  struct Segment2
  {
    Point2 a;
    Point2 b;
  };

  /// A symmetric or general 2x2 tensor, row-major: {xx, xy, yx, yy}.
  using Tensor2 = std::array<double, 4>;
} // namespace peridsif
