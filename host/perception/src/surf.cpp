#include "relay/perception/surf.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <mutex>
#include <opencv2/core/hal/intrin.hpp>
#include <opencv2/imgproc.hpp>
#include <vector>

namespace relay::perception {
namespace {

constexpr int kOrientationBins = 72;        // 5 degree bins
constexpr int kOrientationSectorBins = 12;  // pi/3 sliding sector
constexpr int kDescriptorSamples = 20;      // 20 x 20 samples of spacing s over the 20s window
constexpr float kHessianDxyWeight = 0.9f;

// 32-bit sums of 8-bit pixels overflow above this many pixels (255 * 2^23 < 2^31).
constexpr double kMaxPixels = 8.0 * 1024 * 1024;

struct IntegralImage {
  const int* data = nullptr;
  int stride = 0;  // in elements
  int width = 0;
  int height = 0;

  // `storage` is reused between calls: fresh multi-megabyte buffers per frame cost more in page
  // faults than the box filters themselves.
  IntegralImage(const cv::Mat& gray, cv::Mat& storage) : width(gray.cols), height(gray.rows) {
    cv::integral(gray, storage, CV_32S);  // (height + 1) x (width + 1)
    data = storage.ptr<int>();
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

// A box as four corner offsets relative to the integral-image element of the filter center.
struct BoxOffsets {
  int tl = 0, tr = 0, bl = 0, br = 0;

  BoxOffsets() = default;
  BoxOffsets(int stride, int dy, int dx, int rows, int cols)
      : tl(dy * stride + dx),
        tr(dy * stride + dx + cols),
        bl((dy + rows) * stride + dx),
        br((dy + rows) * stride + dx + cols) {}

  int sum(const int* p) const { return p[br] - p[tr] - p[bl] + p[tl]; }
};

// The eight boxes of the three second-order box filters of side `size` (= 3 lobes).
struct HessianFilter {
  BoxOffsets xx_all, xx_mid, yy_all, yy_mid, xy_a, xy_b, xy_c, xy_d;
  float inv_area = 0.f;
  int half = 0;  // pixels the filter reaches from its center

  HessianFilter(int stride, int size) {
    const int lobe = size / 3;
    const int b = (size - 1) / 2;
    half = b;
    inv_area = 1.f / static_cast<float>(size * size);
    xx_all = BoxOffsets(stride, -lobe + 1, -b, 2 * lobe - 1, size);
    xx_mid = BoxOffsets(stride, -lobe + 1, -lobe / 2, 2 * lobe - 1, lobe);
    yy_all = BoxOffsets(stride, -b, -lobe + 1, size, 2 * lobe - 1);
    yy_mid = BoxOffsets(stride, -lobe / 2, -lobe + 1, lobe, 2 * lobe - 1);
    xy_a = BoxOffsets(stride, -lobe, 1, lobe, lobe);
    xy_b = BoxOffsets(stride, 1, -lobe, lobe, lobe);
    xy_c = BoxOffsets(stride, -lobe, -lobe, lobe, lobe);
    xy_d = BoxOffsets(stride, 1, 1, lobe, lobe);
  }

  // Responses at columns [c0, c1] of one row (row points at the integral element of column 0).
  // kStep 1 gives unit-stride loads the compiler can vectorize; kStep 0 uses `step`.
  template <int kStep>
  void eval_row(const int* row, int c0, int c1, float* det, uint8_t* sign, int step = 1) const {
    const int s = kStep == 0 ? step : kStep;
    const float w2 = kHessianDxyWeight * kHessianDxyWeight;
    int c = c0;
#if CV_SIMD128
    if constexpr (kStep == 1) {
      // Four neighbouring centers share every corner offset, so each corner is one vector load.
      const cv::v_float32x4 v_inv = cv::v_setall_f32(inv_area);
      const cv::v_float32x4 v_w2 = cv::v_setall_f32(w2);
      alignas(16) float trace[4];
      for (; c + 4 <= c1 + 1; c += 4) {
        const int* p = row + c;
        const auto box = [p](const BoxOffsets& b) {
          return cv::v_load(p + b.br) - cv::v_load(p + b.tr) - cv::v_load(p + b.bl) +
                 cv::v_load(p + b.tl);
        };
        const cv::v_int32x4 mid_x = box(xx_mid);
        const cv::v_int32x4 mid_y = box(yy_mid);
        const cv::v_float32x4 dxx = cv::v_cvt_f32(box(xx_all) - (mid_x + mid_x + mid_x)) * v_inv;
        const cv::v_float32x4 dyy = cv::v_cvt_f32(box(yy_all) - (mid_y + mid_y + mid_y)) * v_inv;
        const cv::v_float32x4 dxy =
            cv::v_cvt_f32(box(xy_a) + box(xy_b) - box(xy_c) - box(xy_d)) * v_inv;
        cv::v_store(det + c, dxx * dyy - v_w2 * dxy * dxy);
        cv::v_store_aligned(trace, dxx + dyy);
        for (int k = 0; k < 4; ++k) sign[c + k] = trace[k] > 0.f ? 1 : 0;
      }
    }
#endif
    for (; c <= c1; ++c) {
      const int* p = row + c * s;
      const float dxx = static_cast<float>(xx_all.sum(p) - 3 * xx_mid.sum(p)) * inv_area;
      const float dyy = static_cast<float>(yy_all.sum(p) - 3 * yy_mid.sum(p)) * inv_area;
      const float dxy =
          static_cast<float>(xy_a.sum(p) + xy_b.sum(p) - xy_c.sum(p) - xy_d.sum(p)) * inv_area;
      det[c] = dxx * dyy - w2 * dxy * dxy;
      sign[c] = (dxx + dyy) > 0.f ? 1 : 0;
    }
  }

  // p points at the integral element (y, x) of the filter center.
  void eval(const int* p, float* det, float* trace) const {
    const float dxx = static_cast<float>(xx_all.sum(p) - 3 * xx_mid.sum(p)) * inv_area;
    const float dyy = static_cast<float>(yy_all.sum(p) - 3 * yy_mid.sum(p)) * inv_area;
    const float dxy =
        static_cast<float>(xy_a.sum(p) + xy_b.sum(p) - xy_c.sum(p) - xy_d.sum(p)) * inv_area;
    const float wdxy = kHessianDxyWeight * dxy;
    *det = dxx * dyy - wdxy * wdxy;
    *trace = dxx + dyy;
  }
};

struct ResponseLayer {
  int octave = 0;
  int filter_size = 0;
  int step = 1;
  int cols = 0;
  int rows = 0;
  // Sample index range whose filter lies fully inside the image: [first, last].
  int first_col = 0, last_col = -1, first_row = 0, last_row = -1;
  std::vector<float> det;
  std::vector<uint8_t> positive_trace;

  float at(int r, int c) const { return det[static_cast<size_t>(r) * cols + c]; }
};

// Bay et al. 2008: lobe = 2^(octave+1) * (interval+1) + 1, filter side = 3 * lobe, giving
// 9 15 21 27 | 15 27 39 51 | 27 51 75 99 | 51 99 147 195.
int filter_size(int octave, int interval) {
  return 3 * ((2 << octave) * (interval + 1) + 1);
}

int ceil_div(int a, int b) {
  return (a + b - 1) / b;
}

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

// Haar wavelet responses of side 2h centered at (x, y), from 9 integral-image reads. The checked
// variant clips the wavelet at the image border and compares mean intensities of the halves,
// which behaves like a replicated border instead of inventing an edge at the border.
template <bool kChecked>
inline void haar(const IntegralImage& ii, int x, int y, int h, float* dx, float* dy) {
  if constexpr (!kChecked) {
    const int s = ii.stride;
    const int* p = ii.data + (y - h) * s + (x - h);
    const int a00 = p[0], a01 = p[h], a02 = p[2 * h];
    const int* q = p + h * s;
    const int a10 = q[0], a12 = q[2 * h];
    const int* r = p + 2 * h * s;
    const int a20 = r[0], a21 = r[h], a22 = r[2 * h];
    const int left = a21 - a01 - a20 + a00;
    const int right = a22 - a02 - a21 + a01;
    const int top = a12 - a02 - a10 + a00;
    const int bottom = a22 - a12 - a20 + a10;
    *dx = static_cast<float>(right - left);
    *dy = static_cast<float>(bottom - top);
  } else {
    const float half_area = static_cast<float>(2 * h * h);
    int al = 0, ar = 0, at = 0, ab = 0;
    const int left = ii.clipped_sum(x - h, y - h, x, y + h, &al);
    const int right = ii.clipped_sum(x, y - h, x + h, y + h, &ar);
    const int top = ii.clipped_sum(x - h, y - h, x + h, y, &at);
    const int bottom = ii.clipped_sum(x - h, y, x + h, y + h, &ab);
    *dx = (al > 0 && ar > 0) ? (static_cast<float>(right) / static_cast<float>(ar) -
                                static_cast<float>(left) / static_cast<float>(al)) *
                                   half_area
                             : 0.f;
    *dy = (at > 0 && ab > 0) ? (static_cast<float>(bottom) / static_cast<float>(ab) -
                                static_cast<float>(top) / static_cast<float>(at)) *
                                   half_area
                             : 0.f;
  }
}

// atan2 in degrees [0, 360), max error about 0.02 degrees; it only picks a 5 degree bin, and is
// inline because it runs for every orientation sample.
inline float fast_atan2_deg(float y, float x) {
  const float ax = std::abs(x), ay = std::abs(y);
  const float mx = std::max(ax, ay);
  if (mx == 0.f) return 0.f;
  const float t = std::min(ax, ay) / mx;
  const float t2 = t * t;
  float a = ((-0.0464964749f * t2 + 0.15931422f) * t2 - 0.327622764f) * t2 * t + t;  // radians
  a *= 57.2957795f;
  if (ay > ax) a = 90.f - a;
  if (x < 0.f) a = 180.f - a;
  if (y < 0.f) a = 360.f - a;
  return a >= 360.f ? 0.f : a;
}

struct OrientationSample {
  int i, j;
  float weight;
};

// Sample grid of the orientation assignment: radius 6s at step s, Gaussian sigma 2s.
const std::vector<OrientationSample>& orientation_samples() {
  static const std::vector<OrientationSample> samples = [] {
    std::vector<OrientationSample> out;
    for (int i = -6; i <= 6; ++i) {
      for (int j = -6; j <= 6; ++j) {
        if (i * i + j * j < 36) {
          out.push_back({i, j, std::exp(-static_cast<float>(i * i + j * j) / (2.f * 2.f * 2.f))});
        }
      }
    }
    return out;
  }();
  return samples;
}

// Gaussian sigma 3.3s over the 20 x 20 descriptor samples, centers at (k - 9.5) s.
const std::array<float, kDescriptorSamples * kDescriptorSamples>& descriptor_weights() {
  static const auto weights = [] {
    std::array<float, kDescriptorSamples * kDescriptorSamples> w{};
    constexpr float sigma = 3.3f;
    for (int v = 0; v < kDescriptorSamples; ++v) {
      for (int u = 0; u < kDescriptorSamples; ++u) {
        const float fu = static_cast<float>(u) - 9.5f;
        const float fv = static_cast<float>(v) - 9.5f;
        w[v * kDescriptorSamples + u] = std::exp(-(fu * fu + fv * fv) / (2.f * sigma * sigma));
      }
    }
    return w;
  }();
  return weights;
}

template <bool kChecked>
float dominant_orientation_deg(const IntegralImage& ii, float kx, float ky, float s) {
  const int h = std::max(1, cvRound(2.f * s));  // wavelet side 4s
  std::array<float, kOrientationBins> bin_x{};
  std::array<float, kOrientationBins> bin_y{};
  for (const OrientationSample& smp : orientation_samples()) {
    const int x = cvRound(kx + static_cast<float>(smp.i) * s);
    const int y = cvRound(ky + static_cast<float>(smp.j) * s);
    float dx = 0.f, dy = 0.f;
    haar<kChecked>(ii, x, y, h, &dx, &dy);
    if (dx == 0.f && dy == 0.f) continue;
    dx *= smp.weight;
    dy *= smp.weight;
    const int bin = std::min(kOrientationBins - 1, static_cast<int>(fast_atan2_deg(dy, dx) / 5.f));
    bin_x[bin] += dx;
    bin_y[bin] += dy;
  }
  float best = -1.f, best_x = 0.f, best_y = 0.f;
  float sx = 0.f, sy = 0.f;
  for (int b = 0; b < kOrientationSectorBins; ++b) {
    sx += bin_x[b];
    sy += bin_y[b];
  }
  for (int start = 0; start < kOrientationBins; ++start) {
    const float mag = sx * sx + sy * sy;
    if (mag > best) {
      best = mag;
      best_x = sx;
      best_y = sy;
    }
    const int leaving = start;
    const int entering = (start + kOrientationSectorBins) % kOrientationBins;
    sx += bin_x[entering] - bin_x[leaving];
    sy += bin_y[entering] - bin_y[leaving];
  }
  if (best <= 0.f) return 0.f;
  float angle = cv::fastAtan2(best_y, best_x);
  if (angle >= 360.f) angle -= 360.f;
  return angle;
}

// The 20 x 20 Haar responses are sampled straight from the integral image at rotated positions and
// the responses themselves are rotated into the keypoint frame (Bay et al. 2008, section 4.2).
template <bool kChecked>
void describe(const IntegralImage& ii, float kx, float ky, float s, float angle_deg, float* out) {
  const auto& weights = descriptor_weights();
  const int h = std::max(1, cvRound(s));  // wavelet side 2s
  const float theta = angle_deg * static_cast<float>(CV_PI / 180.0);
  const float c = std::cos(theta);
  const float sn = std::sin(theta);
  std::fill(out, out + 64, 0.f);
  for (int v = 0; v < kDescriptorSamples; ++v) {
    const float fv = (static_cast<float>(v) - 9.5f) * s;
    float* region_row = out + (v / 5) * 16;
    for (int u = 0; u < kDescriptorSamples; ++u) {
      const float fu = (static_cast<float>(u) - 9.5f) * s;
      const int x = cvRound(kx + c * fu - sn * fv);
      const int y = cvRound(ky + sn * fu + c * fv);
      float rx = 0.f, ry = 0.f;
      haar<kChecked>(ii, x, y, h, &rx, &ry);
      const float w = weights[v * kDescriptorSamples + u];
      const float du = w * (c * rx + sn * ry);
      const float dv = w * (-sn * rx + c * ry);
      float* cell = region_row + (u / 5) * 4;
      cell[0] += du;
      cell[1] += dv;
      cell[2] += std::abs(du);
      cell[3] += std::abs(dv);
    }
  }
  float norm2 = 0.f;
  for (int k = 0; k < 64; ++k) norm2 += out[k] * out[k];
  if (norm2 > 0.f) {
    const float inv = 1.f / std::sqrt(norm2);
    for (int k = 0; k < 64; ++k) out[k] *= inv;
  }
}

// Pixels from the keypoint center that orientation and descriptor sampling may touch.
float footprint_radius(float s) {
  return 10.f * std::sqrt(2.f) * s + std::max(1.f, s) + 2.f;
}

bool inside(const IntegralImage& ii, float kx, float ky, float r) {
  return kx - r >= 0.f && ky - r >= 0.f && kx + r <= static_cast<float>(ii.width - 1) &&
         ky + r <= static_cast<float>(ii.height - 1);
}

// Orientation samples reach 6s, plus the 4s wavelet's half side and rounding.
float orientation_radius(float s) {
  return 8.f * s + 2.f;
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

class FastHessian {
 public:
  FastHessian(const IntegralImage& ii, const SurfParams& p, const cv::Rect& roi,
              std::vector<ResponseLayer>& layers)
      : ii_(ii), params_(p), roi_(roi), layers_(layers) {}

  std::vector<cv::KeyPoint> detect() {
    build_layers();
    return find_extrema();
  }

 private:
  void build_layers() {
    const int min_side = std::min(ii_.width, ii_.height);
    std::size_t used = 0;
    for (int o = 0; o < params_.octaves; ++o) {
      if (filter_size(o, params_.intervals - 1) > min_side) break;
      const int step = params_.initial_sampling_step << o;
      for (int l = 0; l < params_.intervals; ++l) {
        if (used == layers_.size()) layers_.emplace_back();
        ResponseLayer& layer = layers_[used++];
        layer.octave = o;
        layer.filter_size = filter_size(o, l);
        layer.step = step;
        layer.cols = (ii_.width - 1) / step + 1;
        layer.rows = (ii_.height - 1) / step + 1;
        const int b = (layer.filter_size - 1) / 2;
        layer.first_col = ceil_div(b, step);
        layer.last_col = (ii_.width - 1 - b) / step;
        layer.first_row = ceil_div(b, step);
        layer.last_row = (ii_.height - 1 - b) / step;
        layer.det.assign(static_cast<size_t>(layer.rows) * layer.cols, 0.f);
        layer.positive_trace.assign(layer.det.size(), 0);
      }
    }
    count_ = static_cast<int>(used);
    if (count_ == 0) return;

    // Work items are bands of rows of every layer so the coarse layers spread across threads too.
    struct Band {
      int layer, row_begin, row_end;
    };
    std::vector<Band> bands;
    constexpr int kBandRows = 16;
    for (int li = 0; li < count_; ++li) {
      const ResponseLayer& layer = layers_[li];
      const int r0 = std::max(layer.first_row, roi_.y / layer.step);
      const int r1 = std::min(layer.last_row, (roi_.y + roi_.height - 1) / layer.step);
      for (int r = r0; r <= r1; r += kBandRows) {
        bands.push_back({li, r, std::min(r1 + 1, r + kBandRows)});
      }
    }
    cv::parallel_for_(cv::Range(0, static_cast<int>(bands.size())), [&](const cv::Range& range) {
      for (int k = range.start; k < range.end; ++k) {
        const Band& band = bands[k];
        ResponseLayer& layer = layers_[band.layer];
        const HessianFilter filter(ii_.stride, layer.filter_size);
        const int c0 = std::max(layer.first_col, roi_.x / layer.step);
        const int c1 = std::min(layer.last_col, (roi_.x + roi_.width - 1) / layer.step);
        for (int r = band.row_begin; r < band.row_end; ++r) {
          const int* row = ii_.data + r * layer.step * ii_.stride;
          float* det = layer.det.data() + static_cast<size_t>(r) * layer.cols;
          uint8_t* sign = layer.positive_trace.data() + static_cast<size_t>(r) * layer.cols;
          if (layer.step == 1) {
            filter.eval_row<1>(row, c0, c1, det, sign);
          } else {
            filter.eval_row<0>(row, c0, c1, det, sign, layer.step);
          }
        }
      }
    });
  }

  std::vector<cv::KeyPoint> find_extrema() {
    struct Task {
      int layer, row_begin, row_end;
    };
    std::vector<Task> tasks;
    constexpr int kBandRows = 32;
    for (int li = 0; li < count_; ++li) {
      const int l = li % params_.intervals;
      if (l == 0 || l == params_.intervals - 1) continue;
      const ResponseLayer& above = layers_[li + 1];
      for (int r = above.first_row + 1; r <= above.last_row - 1; r += kBandRows) {
        tasks.push_back({li, r, std::min(above.last_row, r + kBandRows)});
      }
    }
    std::vector<std::vector<cv::KeyPoint>> found(tasks.size());
    cv::parallel_for_(cv::Range(0, static_cast<int>(tasks.size())), [&](const cv::Range& range) {
      for (int k = range.start; k < range.end; ++k)
        scan(tasks[k].layer, tasks[k].row_begin, tasks[k].row_end, found[k]);
    });
    std::vector<cv::KeyPoint> keypoints;
    for (auto& part : found) keypoints.insert(keypoints.end(), part.begin(), part.end());
    return keypoints;
  }

  void scan(int li, int row_begin, int row_end, std::vector<cv::KeyPoint>& out) const {
    const ResponseLayer& below = layers_[li - 1];
    const ResponseLayer& mid = layers_[li];
    const ResponseLayer& above = layers_[li + 1];
    const float threshold = static_cast<float>(params_.hessian_threshold);
    const int cols = mid.cols;
    for (int r = row_begin; r < row_end; ++r) {
      for (int c = above.first_col + 1; c <= above.last_col - 1; ++c) {
        const float v = mid.at(r, c);
        if (v <= threshold) continue;
        if (!is_strict_max(v, r, c, below, mid, above, cols)) continue;
        interpolate(li, r, c, out);
      }
    }
  }

  static bool is_strict_max(float v, int r, int c, const ResponseLayer& below,
                            const ResponseLayer& mid, const ResponseLayer& above, int cols) {
    // The same layer first: most candidates fail against their own neighbours.
    for (const ResponseLayer* layer : {&mid, &below, &above}) {
      const float* p = layer->det.data() + static_cast<size_t>(r - 1) * cols + (c - 1);
      for (int dr = 0; dr < 3; ++dr, p += cols) {
        for (int dc = 0; dc < 3; ++dc) {
          if (layer == &mid && dr == 1 && dc == 1) continue;
          if (p[dc] >= v) return false;
        }
      }
    }
    return true;
  }

  void interpolate(int li, int r, int c, std::vector<cv::KeyPoint>& out) const {
    const ResponseLayer& b = layers_[li - 1];
    const ResponseLayer& m = layers_[li];
    const ResponseLayer& a = layers_[li + 1];
    const double v = m.at(r, c);
    const cv::Vec3d grad((m.at(r, c + 1) - m.at(r, c - 1)) / 2.0,
                         (m.at(r + 1, c) - m.at(r - 1, c)) / 2.0, (a.at(r, c) - b.at(r, c)) / 2.0);
    const double dxx = m.at(r, c + 1) + m.at(r, c - 1) - 2.0 * v;
    const double dyy = m.at(r + 1, c) + m.at(r - 1, c) - 2.0 * v;
    const double dss = a.at(r, c) + b.at(r, c) - 2.0 * v;
    const double dxy =
        (m.at(r + 1, c + 1) - m.at(r + 1, c - 1) - m.at(r - 1, c + 1) + m.at(r - 1, c - 1)) / 4.0;
    const double dxs = (a.at(r, c + 1) - a.at(r, c - 1) - b.at(r, c + 1) + b.at(r, c - 1)) / 4.0;
    const double dys = (a.at(r + 1, c) - a.at(r - 1, c) - b.at(r + 1, c) + b.at(r - 1, c)) / 4.0;
    const cv::Matx33d hessian(dxx, dxy, dxs, dxy, dyy, dys, dxs, dys, dss);
    cv::Vec3d offset;
    if (!cv::solve(hessian, -grad, offset, cv::DECOMP_LU)) return;
    if (std::abs(offset[0]) > 1.0 || std::abs(offset[1]) > 1.0 || std::abs(offset[2]) > 1.0) {
      return;
    }
    const float x = static_cast<float>((c + offset[0]) * m.step);
    const float y = static_cast<float>((r + offset[1]) * m.step);
    const float size =
        static_cast<float>(m.filter_size + offset[2] * (a.filter_size - m.filter_size));
    const int positive = m.positive_trace[static_cast<size_t>(r) * m.cols + c];
    out.emplace_back(x, y, size, 0.f, static_cast<float>(v), m.octave, positive);
  }

  const IntegralImage& ii_;
  const SurfParams& params_;
  cv::Rect roi_;
  std::vector<ResponseLayer>& layers_;  // the first count_ entries are this image's layers
  int count_ = 0;
};

// Per calling thread, so one Surf object stays usable from several threads at once.
struct Scratch {
  cv::Mat integral;
  std::vector<ResponseLayer> layers;
};

Scratch& scratch() {
  thread_local Scratch s;
  return s;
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

}  // namespace

Surf::Surf(const SurfParams& params) : params_(params) {
  validate(params_);
}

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

void Surf::set_params(const SurfParams& params) {
  validate(params);
  params_ = params;
}

void Surf::detectAndCompute(cv::InputArray image, cv::InputArray mask,
                            std::vector<cv::KeyPoint>& keypoints, cv::OutputArray descriptors,
                            bool useProvidedKeypoints) {
  if (image.empty()) {
    keypoints.clear();  // nothing can be detected or described in an empty image
    if (descriptors.needed()) descriptors.release();
    return;
  }
  const cv::Mat gray = to_gray8(image);
  if (static_cast<double>(gray.total()) > kMaxPixels) {
    CV_Error(cv::Error::StsOutOfRange,
             "relay::perception::Surf: image larger than 8 Mpixel would overflow the integral");
  }
  cv::Mat mask_mat;
  if (!mask.empty()) {
    mask_mat = mask.getMat();
    if (mask_mat.type() != CV_8UC1 || mask_mat.size() != gray.size()) {
      CV_Error(cv::Error::StsBadSize,
               "relay::perception::Surf: mask must be CV_8UC1 of the image size");
    }
  }
  Scratch& buffers = scratch();
  const IntegralImage ii(gray, buffers.integral);

  if (!useProvidedKeypoints) {
    cv::Rect roi(0, 0, gray.cols, gray.rows);
    if (!mask_mat.empty()) {
      // Responses outside the mask's bounding box (grown by the largest filter reach) cannot
      // produce keypoints inside the mask, so they are not computed at all.
      const cv::Rect box = cv::boundingRect(mask_mat);
      if (box.empty()) {
        keypoints.clear();
        if (descriptors.needed()) descriptors.release();
        return;
      }
      const int grow = filter_size(params_.octaves - 1, params_.intervals - 1) / 2 +
                       (params_.initial_sampling_step << (params_.octaves - 1));
      roi = cv::Rect(box.x - grow, box.y - grow, box.width + 2 * grow, box.height + 2 * grow) &
            cv::Rect(0, 0, gray.cols, gray.rows);
    }
    FastHessian hessian(ii, params_, roi, buffers.layers);
    keypoints = hessian.detect();
    if (!mask_mat.empty()) cv::KeyPointsFilter::runByPixelsMask(keypoints, mask_mat);
  } else {
    const float w = static_cast<float>(gray.cols);
    const float h = static_cast<float>(gray.rows);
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

  const bool want_descriptors = descriptors.needed();
  cv::Mat desc;
  if (want_descriptors) desc.create(static_cast<int>(keypoints.size()), 64, CV_32F);
  const bool upright = params_.upright;
  cv::parallel_for_(cv::Range(0, static_cast<int>(keypoints.size())), [&](const cv::Range& range) {
    for (int k = range.start; k < range.end; ++k) {
      cv::KeyPoint& kp = keypoints[k];
      const float s = 1.2f * kp.size / 9.f;
      if (upright) {
        kp.angle = 0.f;
      } else if (inside(ii, kp.pt.x, kp.pt.y, orientation_radius(s))) {
        kp.angle = dominant_orientation_deg<false>(ii, kp.pt.x, kp.pt.y, s);
      } else {
        kp.angle = dominant_orientation_deg<true>(ii, kp.pt.x, kp.pt.y, s);
      }
      if (!want_descriptors) continue;
      float* out = desc.ptr<float>(k);
      if (inside(ii, kp.pt.x, kp.pt.y, footprint_radius(s))) {
        describe<false>(ii, kp.pt.x, kp.pt.y, s, kp.angle, out);
      } else {
        describe<true>(ii, kp.pt.x, kp.pt.y, s, kp.angle, out);
      }
    }
  });
  if (want_descriptors) desc.copyTo(descriptors);
}

}  // namespace relay::perception
