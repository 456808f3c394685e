#include "relay/cell/cell_layout.hpp"

#include <cmath>
#include <stdexcept>

namespace relay::cell {

CellLayout::CellLayout(PixelScale scale, ImagePoint base_a, ImagePoint home_c,
                       WorkVolume work_volume)
    : scale_(scale), base_a_px_(base_a), home_c_px_(home_c), work_volume_(work_volume) {
  if (!std::isfinite(base_a.u_px) || !std::isfinite(base_a.v_px) || !std::isfinite(home_c.u_px) ||
      !std::isfinite(home_c.v_px)) {
    throw std::invalid_argument("CellLayout: base A and home C must be finite pixel positions");
  }
  if (distance_px(base_a, home_c) <= 0.0) {
    throw std::invalid_argument(
        "CellLayout: home point C coincides with base A, which leaves no home direction");
  }
}

}  // namespace relay::cell
