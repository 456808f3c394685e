#pragma once

// SURF's Fast-Hessian detector (Bay et al. 2008, section 3): response layers of box-filter
// determinants over octaves and intervals, 3x3x3 non-maximum suppression and quadratic
// interpolation of position and scale.
#include <opencv2/core.hpp>
#include <vector>

#include "relay/perception/surf.hpp"
#include "surf_integral.hpp"

namespace relay::perception::detail {

struct ResponseLayer {
  int octave = 0;
  int filter_size = 0;
  int step = 1;
  int cols = 0;  // samples over the whole integral region
  int rows = 0;
  // Sample index range whose filter lies fully inside the region: [first, last].
  int first_col = 0, last_col = -1, first_row = 0, last_row = -1;
  // Index of a finer layer with the same filter size whose samples this one takes every
  // (step / its step)-th of, or -1 when computed (Bay's sizes repeat across octaves: 15,
  // 27, 51...).
  int source = -1;
  // Pixels around the ROI whose responses are computed: two samples of this layer's step for the
  // 3x3x3 neighbourhoods of extrema up to one sample outside the ROI, or two samples of the step
  // of the coarsest layer that copies this one.
  int pad_px = 0;
  // Computed only around the candidates of its neighbouring middle layer, in the extremum test
  // (see FastHessian::lazy_layer).
  bool lazy = false;
  // Only the samples around the requested ROI are computed; the rest keeps stale values and is
  // never read (no clearing, so the buffers can be reused without touching every page).
  std::vector<float> det;

  float at(int r, int c) const { return det[static_cast<size_t>(r) * cols + c]; }
};

struct Band {
  int layer, row_begin, row_end;
};

// Buffers kept between calls (integral image, response layers, work lists): fresh multi-megabyte
// buffers per frame cost more in page faults than the box filters themselves.
struct SurfBuffers {
  cv::Mat integral;
  std::vector<ResponseLayer> layers;
  std::vector<Band> bands;
  std::vector<Band> tasks;
  std::vector<std::vector<cv::KeyPoint>> found;
  std::vector<std::vector<float>> scratch;  // per extremum task: rows of the lazy layers
};

// Keypoints (frame coordinates; angle 0, class_id the Laplacian sign) of the integral region `ii`
// whose top-left pixel is `origin` in the frame (a multiple of every layer's step), searched at
// the samples inside `roi` (region coordinates) of the first `octaves` octaves. Responses are
// computed only around the ROI, reading the region's pixels beyond it; `buffers` are reused.
std::vector<cv::KeyPoint> detect_keypoints(const IntegralImage& ii, const SurfParams& params,
                                           const cv::Rect& roi, cv::Point origin, int octaves,
                                           SurfBuffers& buffers);

}  // namespace relay::perception::detail
