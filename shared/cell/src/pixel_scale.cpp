#include "relay/cell/pixel_scale.hpp"

#include <cmath>
#include <stdexcept>

#include "figure_text.hpp"

namespace relay::cell {

using detail::figure;

PixelScale::PixelScale(double px_per_mm) : px_per_mm_(px_per_mm) {
  detail::require_positive(px_per_mm, "PixelScale: ", "px_per_mm");
}

CellResult<PixelScale> PixelScale::from_marks(ImagePoint first, ImagePoint second,
                                              double distance_mm) {
  if (!std::isfinite(first.u_px) || !std::isfinite(first.v_px) || !std::isfinite(second.u_px) ||
      !std::isfinite(second.v_px) || !std::isfinite(distance_mm)) {
    return cell_error(CellErrorCode::kNonFinite,
                      "scale from marks: a mark or the distance is "
                      "not finite");
  }
  if (distance_mm <= 0.0) {
    return cell_error(
        CellErrorCode::kNotPositive,
        "scale from marks: known distance must be > 0 mm, got " + figure(distance_mm));
  }
  const double length_px = distance_px(first, second);
  if (length_px <= 0.0) {
    return cell_error(CellErrorCode::kZeroLength, "scale from marks: the two marks coincide at (" +
                                                      figure(first.u_px) + ", " +
                                                      figure(first.v_px) + ") px");
  }
  return PixelScale(length_px / distance_mm);
}

PixelScale PixelScale::at_width(double calibrated_width_px, double width_px) const {
  detail::require_positive(calibrated_width_px, "PixelScale: ", "calibrated_width_px");
  detail::require_positive(width_px, "PixelScale: ", "width_px");
  return PixelScale(px_per_mm_ * width_px / calibrated_width_px);
}

PlanePoint PixelScale::to_plane(ImagePoint point) const {
  return {point.u_px / px_per_mm_, point.v_px / px_per_mm_};
}

ImagePoint PixelScale::to_image(PlanePoint point) const {
  return {point.x_mm * px_per_mm_, point.y_mm * px_per_mm_};
}

}  // namespace relay::cell
