#pragma once

// SURF's orientation assignment and 64-d descriptor (Bay et al. 2008, section 4), both from Haar
// wavelets read straight from the integral image.
#include "surf_integral.hpp"

namespace relay::perception::detail {

// Dominant orientation in degrees [0, 360) of a keypoint at (kx, ky) (region coordinates) of
// scale s: Haar responses in a radius-6s circle summed over a sliding pi/3 sector.
float dominant_orientation_deg(const IntegralImage& ii, float kx, float ky, float s);

// The 64 floats of the keypoint's descriptor, unit norm (zero where the window is flat).
void describe(const IntegralImage& ii, float kx, float ky, float s, float angle_deg, float* out);

// Pixels from the keypoint center that descriptor sampling may touch.
float footprint_radius(float s);

}  // namespace relay::perception::detail
