#pragma once

#include "relay/cell/cell_points.hpp"
#include "relay/cell/pixel_scale.hpp"
#include "relay/cell/work_volume.hpp"

namespace relay::cell {

// Where the arm stands in the camera's image: the fixed points of the paper's Table 1 (A the
// base centre, C the arm's reference point at home), measured once per camera set-up, the scale
// and the work volume on the belt.
class CellLayout {
 public:
  // Throws std::invalid_argument when a point is not finite or A and C coincide (no home
  // direction).
  CellLayout(PixelScale scale, ImagePoint base_a, ImagePoint home_c, WorkVolume work_volume);

  const PixelScale& scale() const { return scale_; }
  ImagePoint base_a_px() const { return base_a_px_; }
  ImagePoint home_c_px() const { return home_c_px_; }
  PlanePoint base_a() const { return scale_.to_plane(base_a_px_); }
  PlanePoint home_c() const { return scale_.to_plane(home_c_px_); }
  const WorkVolume& work_volume() const { return work_volume_; }

 private:
  PixelScale scale_;
  ImagePoint base_a_px_;
  ImagePoint home_c_px_;
  WorkVolume work_volume_;
};

}  // namespace relay::cell
