#pragma once

#include <cstddef>
#include <opencv2/core.hpp>

// The one set of colours every PNG the product writes draws with (BGR, as OpenCV takes them), so
// that a bar, a path and a scan point of the same role look alike in every chart.
namespace relay::report::palette {

inline const cv::Scalar kBackground(255, 255, 255);
inline const cv::Scalar kInk(40, 40, 40);             // text, axes, scale bars
inline const cv::Scalar kGrid(225, 225, 225);         // grid lines, range rings
inline const cv::Scalar kSolid(60, 60, 60);           // obstacles, walls, the platform
inline const cv::Scalar kFaint(225, 215, 205);        // where moving obstacles have been
inline const cv::Scalar kAccent(180, 110, 30);        // the measured thing: bars, a path, returns
inline const cv::Scalar kAccentLight(230, 170, 120);  // its outlines at intervals (footprints)
inline const cv::Scalar kMark(40, 40, 200);           // markers: percentiles, the end, back-off
inline const cv::Scalar kGo(40, 160, 40);             // the start, the turn threshold
inline const cv::Scalar kCaution(0, 150, 230);        // the lateral threshold

// Colour of series `index` in a chart with several (kAccent first, then distinct hues; repeats
// after eight).
const cv::Scalar& series(std::size_t index);

}  // namespace relay::report::palette
