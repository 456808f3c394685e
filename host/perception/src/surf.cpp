#include "relay/perception/surf.hpp"

#include <algorithm>
#include <cmath>
#include <mutex>
#include <opencv2/core/hal/intrin.hpp>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "fast_hessian.hpp"
#include "hessian_filter.hpp"
#include "surf_descriptor.hpp"
#include "surf_integral.hpp"
#include "surf_simd.hpp"

namespace relay::perception {
namespace {

using detail::filter_size;
using detail::floor_div;
using detail::footprint_radius;
using detail::HessianFilter;
using detail::IntegralImage;
using detail::kMaxPixels;
using detail::SurfBuffers;

cv::Mat to_gray8(cv::InputArray input) {
  const cv::Mat image = input.getMat();
  const int depth = image.depth();
  const int channels = image.channels();
  if (depth != CV_8U && depth != CV_16U) {
    CV_Error(cv::Error::StsUnsupportedFormat,
             "relay::perception::Surf: expects an 8-bit or 16-bit image, got depth " +
                 std::to_string(depth));
  }
  if (channels != 1 && channels != 3 && channels != 4) {
    CV_Error(
        cv::Error::StsUnsupportedFormat,
        "relay::perception::Surf: expects 1, 3 or 4 channels, got " + std::to_string(channels));
  }
  cv::Mat gray;
  if (channels == 3) {
    cv::cvtColor(image, gray, cv::COLOR_BGR2GRAY);
  } else if (channels == 4) {
    cv::cvtColor(image, gray, cv::COLOR_BGRA2GRAY);
  } else {
    gray = image;
  }
  if (depth == CV_16U) {
    cv::Mat eight;
    gray.convertTo(eight, CV_8U, 1.0 / 257.0);
    gray = eight;
  }
  return gray;
}

bool laplacian_positive(const IntegralImage& ii, const cv::KeyPoint& kp) {
  int lobe = std::max(3, cvRound(kp.size / 3.f));
  if (lobe % 2 == 0) ++lobe;
  const int size = 3 * lobe;
  const int x = cvRound(kp.pt.x);
  const int y = cvRound(kp.pt.y);
  const int b = (size - 1) / 2;
  if (x - b < 0 || y - b < 0 || x + b >= ii.width || y + b >= ii.height) return false;
  const HessianFilter filter(ii.stride, size);
  float det = 0.f, trace = 0.f;
  filter.eval(ii.data + y * ii.stride + x, &det, &trace);
  return trace > 0.f;
}

void validate(const SurfParams& p) {
  if (p.hessian_threshold < 0.0) {
    CV_Error(cv::Error::StsBadArg, "relay::perception::Surf: hessian_threshold must be >= 0");
  }
  if (p.octaves < 1 || p.octaves > 8) {
    CV_Error(cv::Error::StsBadArg, "relay::perception::Surf: octaves must be in [1, 8]");
  }
  if (p.intervals < 3 || p.intervals > 8) {
    CV_Error(cv::Error::StsBadArg, "relay::perception::Surf: intervals must be in [3, 8]");
  }
  if (p.initial_sampling_step < 1 || p.initial_sampling_step > 8) {
    CV_Error(cv::Error::StsBadArg,
             "relay::perception::Surf: initial_sampling_step must be in [1, 8]");
  }
}

// Octaves whose largest filter fits the frame's shorter side; from the whole frame, not a ROI, so
// a ROI search looks at the same scales as a full-frame one.
int usable_octaves(const SurfParams& p, cv::Size frame) {
  const int min_side = std::min(frame.width, frame.height);
  int o = 0;
  while (o < p.octaves && filter_size(o, p.intervals - 1) <= min_side) ++o;
  return o;
}

// Pixels around a ROI that the integral region must include so that responses, their 3x3x3
// neighbourhood and the descriptors of the finer scales equal those of a full-frame run.
int roi_reach(const SurfParams& p, int octaves) {
  if (octaves == 0) return 0;
  const int top_step = p.initial_sampling_step << (octaves - 1);
  const int filter_reach = filter_size(octaves - 1, p.intervals - 1) / 2 + 2 * top_step;
  // Descriptors of the first octave (s <= 1.2 * 27 / 9) stay unclipped; coarser keypoints near the
  // region's edge fall back to clipped wavelets.
  const float s0 = 1.2f * static_cast<float>(filter_size(0, p.intervals - 1)) / 9.f;
  const int descriptor_reach = static_cast<int>(std::ceil(footprint_radius(s0)));
  return std::max(filter_reach, descriptor_reach);
}

}  // namespace

struct Surf::Workspace {
  SurfBuffers buffers;
};

Surf::Surf(const SurfParams& params) : params_(params), workspace_(std::make_unique<Workspace>()) {
  validate(params_);
}

Surf::~Surf() = default;

cv::Ptr<Surf> Surf::create(const SurfParams& params) {
  return cv::makePtr<Surf>(params);
}

cv::Ptr<Surf> Surf::create(double hessian_threshold, int octaves, int intervals, bool upright,
                           int initial_sampling_step) {
  SurfParams p;
  p.hessian_threshold = hessian_threshold;
  p.octaves = octaves;
  p.intervals = intervals;
  p.upright = upright;
  p.initial_sampling_step = initial_sampling_step;
  return create(p);
}

const char* Surf::response_kernels() {
#ifdef RELAY_SURF_AVX2
  if (detail::have_avx2()) return "AVX2, 8 samples per step in every octave";
#endif
#if CV_SIMD128
  return "128-bit, 4 samples per step";
#else
  return "scalar";
#endif
}

void Surf::set_params(const SurfParams& params) {
  validate(params);
  params_ = params;
}

void Surf::detectAndCompute(cv::InputArray image, cv::InputArray mask,
                            std::vector<cv::KeyPoint>& keypoints, cv::OutputArray descriptors,
                            bool useProvidedKeypoints) {
  run(image, cv::Rect(), mask, keypoints, descriptors, useProvidedKeypoints);
}

void Surf::detect_and_compute_in(cv::InputArray image, const cv::Rect& roi,
                                 std::vector<cv::KeyPoint>& keypoints, cv::OutputArray descriptors,
                                 int max_keypoints) {
  const cv::Rect clipped = roi & cv::Rect(0, 0, image.cols(), image.rows());
  if (clipped.empty()) {
    keypoints.clear();
    if (descriptors.needed()) descriptors.release();
    return;
  }
  run(image, clipped, cv::noArray(), keypoints, descriptors, false, max_keypoints);
}

void Surf::run(cv::InputArray image, cv::Rect roi, cv::InputArray mask,
               std::vector<cv::KeyPoint>& keypoints, cv::OutputArray descriptors,
               bool useProvidedKeypoints, int max_keypoints) {
  if (image.empty()) {
    keypoints.clear();  // nothing can be detected or described in an empty image
    if (descriptors.needed()) descriptors.release();
    return;
  }
  const cv::Mat input = image.getMat();
  const cv::Rect full(0, 0, input.cols, input.rows);
  if (static_cast<double>(full.area()) > kMaxPixels) {
    CV_Error(cv::Error::StsOutOfRange,
             "relay::perception::Surf: image larger than 8 Mpixel would overflow the integral");
  }
  cv::Mat mask_mat;
  if (!mask.empty()) {
    mask_mat = mask.getMat();
    if (mask_mat.type() != CV_8UC1 || mask_mat.size() != full.size()) {
      CV_Error(cv::Error::StsBadSize,
               "relay::perception::Surf: mask must be CV_8UC1 of the image size");
    }
    // Responses outside the mask's bounding box cannot produce keypoints inside the mask.
    roi = cv::boundingRect(mask_mat);
    if (roi.empty()) {
      keypoints.clear();
      if (descriptors.needed()) descriptors.release();
      return;
    }
  }
  if (roi.empty() || useProvidedKeypoints) roi = full;

  // One workspace per Surf; a second thread calling the same object meanwhile gets temporary
  // buffers instead of waiting (correct, only slower).
  std::unique_lock<std::mutex> lock(workspace_mutex_, std::try_to_lock);
  std::unique_ptr<Workspace> temporary;
  Workspace* ws = workspace_.get();
  if (!lock.owns_lock()) {
    temporary = std::make_unique<Workspace>();
    ws = temporary.get();
  }
  SurfBuffers& buffers = ws->buffers;

  const int octaves = usable_octaves(params_, full.size());
  // The integral image covers the ROI plus what its filters and descriptors reach, with an origin
  // on the coarsest sampling grid so that every layer samples the same pixels as a full-frame run.
  cv::Rect region = full;
  if (roi != full) {
    const int reach = roi_reach(params_, octaves);
    const int align = params_.initial_sampling_step << std::max(0, octaves - 1);
    const int x0 = std::max(0, floor_div(roi.x - reach, align) * align);
    const int y0 = std::max(0, floor_div(roi.y - reach, align) * align);
    const int x1 = std::min(full.width, roi.x + roi.width + reach);
    const int y1 = std::min(full.height, roi.y + roi.height + reach);
    region = cv::Rect(x0, y0, x1 - x0, y1 - y0);
  }
  // Only the region is converted (a color frame's window search converts the window, not all).
  const cv::Mat gray = to_gray8(input(region));
  const IntegralImage ii(gray, buffers.integral);
  const cv::Point2f origin(static_cast<float>(region.x), static_cast<float>(region.y));

  if (!useProvidedKeypoints) {
    const cv::Rect local_roi(roi.x - region.x, roi.y - region.y, roi.width, roi.height);
    keypoints = detail::detect_keypoints(ii, params_, local_roi, region.tl(), octaves, buffers);
    // Keep the keypoints whose rounded position (the pixel a mask would be read at) is in the ROI.
    if (roi != full && mask_mat.empty()) {
      keypoints.erase(std::remove_if(keypoints.begin(), keypoints.end(),
                                     [&](const cv::KeyPoint& kp) {
                                       const cv::Point p(static_cast<int>(kp.pt.x + 0.5f),
                                                         static_cast<int>(kp.pt.y + 0.5f));
                                       return !roi.contains(p);
                                     }),
                      keypoints.end());
    }
    if (!mask_mat.empty()) {
      keypoints.erase(std::remove_if(keypoints.begin(), keypoints.end(),
                                     [&](const cv::KeyPoint& kp) {
                                       const int x = static_cast<int>(kp.pt.x + 0.5f);
                                       const int y = static_cast<int>(kp.pt.y + 0.5f);
                                       return mask_mat.at<uchar>(y, x) == 0;
                                     }),
                      keypoints.end());
    }
  } else {
    const float w = static_cast<float>(full.width);
    const float h = static_cast<float>(full.height);
    keypoints.erase(std::remove_if(keypoints.begin(), keypoints.end(),
                                   [&](const cv::KeyPoint& kp) {
                                     return !(kp.pt.x >= 0.f && kp.pt.y >= 0.f && kp.pt.x < w &&
                                              kp.pt.y < h && kp.size > 0.f);
                                   }),
                    keypoints.end());
    for (cv::KeyPoint& kp : keypoints) {
      if (kp.class_id != 0 && kp.class_id != 1) kp.class_id = laplacian_positive(ii, kp) ? 1 : 0;
    }
  }

  // The strongest responses first: orientation and descriptor cost the same for every keypoint.
  if (max_keypoints > 0) cv::KeyPointsFilter::retainBest(keypoints, max_keypoints);
  const bool want_descriptors = descriptors.needed();
  cv::Mat desc;
  if (want_descriptors) {
    descriptors.create(static_cast<int>(keypoints.size()), 64, CV_32F);
    desc = descriptors.getMat();
  }
  const bool upright = params_.upright;
  cv::parallel_for_(cv::Range(0, static_cast<int>(keypoints.size())), [&](const cv::Range& range) {
    for (int k = range.start; k < range.end; ++k) {
      cv::KeyPoint& kp = keypoints[k];
      const float s = 1.2f * kp.size / 9.f;
      // Region coordinates; exact, as the origin is integral and well below 2^24.
      const cv::Point2f p = kp.pt - origin;
      kp.angle = upright ? 0.f : detail::dominant_orientation_deg(ii, p.x, p.y, s);
      if (want_descriptors) detail::describe(ii, p.x, p.y, s, kp.angle, desc.ptr<float>(k));
    }
  });
}

}  // namespace relay::perception
