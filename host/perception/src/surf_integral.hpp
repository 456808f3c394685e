#pragma once

// The integral image SURF's box filters and Haar wavelets read, over a region of the frame.
#include <algorithm>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

namespace relay::perception::detail {

// 32-bit sums of 8-bit pixels overflow above this many pixels (255 * 2^23 < 2^31).
constexpr double kMaxPixels = 8.0 * 1024 * 1024;

struct IntegralImage {
  const int* data = nullptr;
  int stride = 0;  // in elements
  int width = 0;
  int height = 0;

  // `storage` is reused between calls and only ever grows: fresh multi-megabyte buffers per frame
  // cost more in page faults than the box filters themselves. It has a spare row and 16 spare
  // columns because the deinterleaving vector loads of the coarse layers read up to 15 elements
  // past the last corner they use.
  IntegralImage(const cv::Mat& gray, cv::Mat& storage) : width(gray.cols), height(gray.rows) {
    if (storage.rows < height + 2 || storage.cols < width + 1 + 16 || storage.type() != CV_32S) {
      storage.create(std::max(storage.rows, height + 2), std::max(storage.cols, width + 1 + 16),
                     CV_32S);
    }
    cv::Mat view = storage(cv::Rect(0, 0, width + 1, height + 1));
    cv::integral(gray, view, CV_32S);  // writes into the view: same size and type
    CV_Assert(view.data == storage.data);
    data = view.ptr<int>();
    stride = static_cast<int>(storage.step1());
  }

  // Sum over the clipped rectangle [x0, x1) x [y0, y1); returns the clipped area through *area.
  int clipped_sum(int x0, int y0, int x1, int y1, int* area) const {
    x0 = std::clamp(x0, 0, width);
    x1 = std::clamp(x1, 0, width);
    y0 = std::clamp(y0, 0, height);
    y1 = std::clamp(y1, 0, height);
    *area = std::max(0, x1 - x0) * std::max(0, y1 - y0);
    if (*area == 0) return 0;
    const int* r0 = data + y0 * stride;
    const int* r1 = data + y1 * stride;
    return r1[x1] - r0[x1] - r1[x0] + r0[x0];
  }
};

inline int ceil_div(int a, int b) {
  return (a + b - 1) / b;
}

inline int floor_div(int a, int b) {
  return a >= 0 ? a / b : -ceil_div(-a, b);
}

}  // namespace relay::perception::detail
