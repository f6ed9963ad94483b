#include "engine/waves/basin.hpp"

#include "engine/waves/validation.hpp"

namespace basintwin::waves {

void Basin::validate() const {
  detail::require_positive("basin.depth [m]", depth);
  detail::require_range("basin.hinge_height [m]", hinge_height, 0.0, depth, false, true);
  detail::require_positive("basin.width [m]", width);
  detail::require_positive("basin.length [m]", length);
}

}  // namespace basintwin::waves
