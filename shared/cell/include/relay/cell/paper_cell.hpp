#pragma once

#include "relay/cell/cell_points.hpp"

// The fixed figures of the conveyor pick cell paper (Table 1, Table 4 and its calibration text),
// for defaults and for tests that reproduce it. What the paper measured on its belt (Table 3's
// object positions) belongs to the tests, not here.
namespace relay::cell::paper {

inline constexpr double kCameraHeightMm = 700.0;
inline constexpr double kCalibrationWidthPx = 640.0;  // the scale below is for 640x480 frames
inline constexpr double kPxPerMm640 = 1.36;

inline constexpr ImagePoint kBaseA640{356.0, 336.0};  // robot base centre
inline constexpr ImagePoint kHomeC640{600.0, 336.0};  // reference point on the arm at home
inline constexpr ImagePoint kBinD640{500.0, 90.0};    // target bin

inline constexpr double kLink1M = 0.12;
inline constexpr double kLink2M = 0.14;

}  // namespace relay::cell::paper
