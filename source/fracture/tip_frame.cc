#include <peridsif/base/exceptions.h>
#include <peridsif/fracture/tip_frame.h>

#include <cmath>

namespace peridsif::fracture
{
  TipFrame::TipFrame(const Point2 &tip_position, const Point2 &advance_direction)
      : tip(tip_position)
  {
    const double length = advance_direction.norm();
    require(std::isfinite(tip_position.x) && std::isfinite(tip_position.y),
            "crack tip position must be finite");
    require(std::isfinite(length) && length > 0.,
            "crack advance direction must be a non-zero, finite vector");
    direction = advance_direction * (1. / length);
  }
} // namespace peridsif::fracture
