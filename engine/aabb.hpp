// Axis-aligned bounding boxes of contactors, as the broad phase sees them.
#pragma once

namespace granular {

struct Aabb {
  double lo_x, lo_y, hi_x, hi_y;
};

}  // namespace granular
