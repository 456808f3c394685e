#include "relay/perception/surf.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <mutex>
#include <opencv2/core/hal/intrin.hpp>
#if defined(__GNUC__) && defined(__x86_64__)
#include <immintrin.h>
#endif
#include <opencv2/imgproc.hpp>
#include <vector>

namespace relay::perception {
namespace {

constexpr int kOrientationBins = 72;        // 5 degree bins
constexpr int kOrientationSectorBins = 12;  // pi/3 sliding sector
// Orientation samples are weighted with a Gaussian of this sigma in units of s. Bay et al. give 2s;
// OpenCV's SURF uses 2.5s, which on graf1 -> graf3 gave 84 instead of 77 correct inliers here.
constexpr float kOrientationSigma = 2.5f;
constexpr float kHessianDxyWeight = 0.9f;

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
  // Each lobe is normalized by its own area, as in OpenCV's xfeatures2d SURF, so that det(H) and
  // hence hessian_threshold are on the same scale as there (see SurfParams::hessian_threshold).
  float inv_area = 0.f;     // 1 / (lobe * (2 lobe - 1)): one lobe of Dxx or Dyy
  float inv_area_xy = 0.f;  // 1 / lobe^2: one quadrant of Dxy
  int half = 0;             // pixels the filter reaches from its center
  int lobe = 0;
  int stride = 0;  // of the integral image, in elements

  HessianFilter(int stride_elements, int size) : lobe(size / 3), stride(stride_elements) {
    const int b = (size - 1) / 2;
    half = b;
    inv_area = 1.f / static_cast<float>(lobe * (2 * lobe - 1));
    inv_area_xy = 1.f / static_cast<float>(lobe * lobe);
    xx_all = BoxOffsets(stride, -lobe + 1, -b, 2 * lobe - 1, size);
    xx_mid = BoxOffsets(stride, -lobe + 1, -lobe / 2, 2 * lobe - 1, lobe);
    yy_all = BoxOffsets(stride, -b, -lobe + 1, size, 2 * lobe - 1);
    yy_mid = BoxOffsets(stride, -lobe / 2, -lobe + 1, lobe, 2 * lobe - 1);
    xy_a = BoxOffsets(stride, -lobe, 1, lobe, lobe);
    xy_b = BoxOffsets(stride, 1, -lobe, lobe, lobe);
    xy_c = BoxOffsets(stride, -lobe, -lobe, lobe, lobe);
    xy_d = BoxOffsets(stride, 1, 1, lobe, lobe);
  }

  // Responses at every `step`-th center of columns [c0, c1] of one row (row points at the integral
  // element of column 0); det[c] is the response at column c * step.
  void eval_row(const int* row, int c0, int c1, int step, float* det) const;

  float det_at(const int* p) const {
    const float dxx = static_cast<float>(xx_all.sum(p) - 3 * xx_mid.sum(p)) * inv_area;
    const float dyy = static_cast<float>(yy_all.sum(p) - 3 * yy_mid.sum(p)) * inv_area;
    const float dxy =
        static_cast<float>(xy_a.sum(p) + xy_b.sum(p) - xy_c.sum(p) - xy_d.sum(p)) * inv_area_xy;
    // The vector kernels' operation order, so every path gives bit-identical responses and a
    // sample does not change with the column alignment of the range it is computed in.
    return dxx * dyy - kHessianDxyWeight * kHessianDxyWeight * dxy * dxy;
  }

  // p points at the integral element (y, x) of the filter center.
  void eval(const int* p, float* det, float* trace) const {
    const float dxx = static_cast<float>(xx_all.sum(p) - 3 * xx_mid.sum(p)) * inv_area;
    const float dyy = static_cast<float>(yy_all.sum(p) - 3 * yy_mid.sum(p)) * inv_area;
    const float dxy =
        static_cast<float>(xy_a.sum(p) + xy_b.sum(p) - xy_c.sum(p) - xy_d.sum(p)) * inv_area_xy;
    const float wdxy = kHessianDxyWeight * dxy;
    *det = dxx * dyy - wdxy * wdxy;
    *trace = dxx + dyy;
  }
};

#if CV_SIMD128
// Four centers `kStep` apart: one (deinterleaving) vector load per filter corner.
template <int kStep>
inline cv::v_int32x4 load_every(const int* p) {
  if constexpr (kStep == 1) {
    return cv::v_load(p);
  } else if constexpr (kStep == 2) {
    cv::v_int32x4 a, b;
    cv::v_load_deinterleave(p, a, b);
    return a;
  } else {
    static_assert(kStep == 4);
    cv::v_int32x4 a, b, c, d;
    cv::v_load_deinterleave(p, a, b, c, d);
    return a;
  }
}

template <int kStep>
int eval_row_simd128(const HessianFilter& f, const int* row, int c, int c1, float* det) {
  const cv::v_float32x4 v_inv = cv::v_setall_f32(f.inv_area);
  const cv::v_float32x4 v_inv_xy = cv::v_setall_f32(f.inv_area_xy);
  const cv::v_float32x4 v_w2 = cv::v_setall_f32(kHessianDxyWeight * kHessianDxyWeight);
  for (; c + 4 <= c1 + 1; c += 4) {
    const int* p = row + c * kStep;
    const auto box = [p](const BoxOffsets& b) {
      return load_every<kStep>(p + b.br) - load_every<kStep>(p + b.tr) -
             load_every<kStep>(p + b.bl) + load_every<kStep>(p + b.tl);
    };
    const cv::v_int32x4 mid_x = box(f.xx_mid);
    const cv::v_int32x4 mid_y = box(f.yy_mid);
    const cv::v_float32x4 dxx = cv::v_cvt_f32(box(f.xx_all) - (mid_x + mid_x + mid_x)) * v_inv;
    const cv::v_float32x4 dyy = cv::v_cvt_f32(box(f.yy_all) - (mid_y + mid_y + mid_y)) * v_inv;
    const cv::v_float32x4 dxy =
        cv::v_cvt_f32(box(f.xy_a) + box(f.xy_b) - box(f.xy_c) - box(f.xy_d)) * v_inv_xy;
    cv::v_store(det + c, dxx * dyy - v_w2 * dxy * dxy);
  }
  return c;
}
#endif

#if defined(__GNUC__) && defined(__x86_64__)
#define RELAY_SURF_AVX2 1
// The build targets baseline x86-64, so the 8-wide kernels are compiled for AVX2 separately and
// chosen at run time. The coarse octaves need them as much as the finest: with 128-bit
// deinterleaving loads a step-2 sample cost about five times a step-1 one, so octave 1's two
// computed layers took 60 % of the time of octave 0's four on the bench's window.
// __m256i crosses no function boundary between code compiled for different targets (that would
// change the ABI): the helpers below are always inlined into the AVX2 kernel.

// Eight centers kStep apart from p, in the lane order of unpermute_avx2<kStep>: gathering each
// 4-lane half through shuffles leaves the samples permuted, and the same permutation for every
// box, so it is undone once per result instead of once per corner.
__attribute__((target("avx2"), always_inline)) inline __m256i load(const int* p) {
  return _mm256_loadu_si256(reinterpret_cast<const __m256i*>(p));
}

template <int kStep>
__attribute__((target("avx2"), always_inline)) inline __m256i load8_every(const int* p) {
  if constexpr (kStep == 1) {
    return load(p);
  } else if constexpr (kStep == 2) {
    // Per 128-bit half: p0 p2 p8 p10 | p4 p6 p12 p14, i.e. samples 0 1 4 5 | 2 3 6 7.
    return _mm256_castps_si256(_mm256_shuffle_ps(
        _mm256_castsi256_ps(load(p)), _mm256_castsi256_ps(load(p + 8)), _MM_SHUFFLE(2, 0, 2, 0)));
  } else if constexpr (kStep == 4) {
    // p0 p8 p16 p24 | p4 p12 p20 p28, i.e. samples 0 2 4 6 | 1 3 5 7.
    const __m256i ab = _mm256_unpacklo_epi32(load(p), load(p + 8));
    const __m256i cd = _mm256_unpacklo_epi32(load(p + 16), load(p + 24));
    return _mm256_unpacklo_epi64(ab, cd);
  } else {
    static_assert(kStep == 8);
    return _mm256_i32gather_epi32(p, _mm256_setr_epi32(0, 8, 16, 24, 32, 40, 48, 56), 4);
  }
}

template <int kStep>
__attribute__((target("avx2"), always_inline)) inline __m256 unpermute_avx2(__m256 v) {
  if constexpr (kStep == 2) {
    return _mm256_castpd_ps(_mm256_permute4x64_pd(_mm256_castps_pd(v), _MM_SHUFFLE(3, 1, 2, 0)));
  } else if constexpr (kStep == 4) {
    return _mm256_permutevar8x32_ps(v, _mm256_setr_epi32(0, 4, 1, 5, 2, 6, 3, 7));
  } else {
    return v;
  }
}

#define RELAY_SURF_BOX8(p, b)                                                           \
  _mm256_add_epi32(_mm256_sub_epi32(_mm256_sub_epi32(load8_every<kStep>((p) + (b).br),  \
                                                     load8_every<kStep>((p) + (b).tr)), \
                                    load8_every<kStep>((p) + (b).bl)),                  \
                   load8_every<kStep>((p) + (b).tl))

// The loads reach at most 3 elements past the last center's corner (kStep 4), within the
// integral image's spare columns.
template <int kStep>
__attribute__((target("avx2"))) int eval_row_avx2(const HessianFilter& f, const int* row, int c,
                                                  int c1, float* det) {
  const __m256 v_inv = _mm256_set1_ps(f.inv_area);
  const __m256 v_inv_xy = _mm256_set1_ps(f.inv_area_xy);
  const __m256 v_w2 = _mm256_set1_ps(kHessianDxyWeight * kHessianDxyWeight);
  for (; c + 8 <= c1 + 1; c += 8) {
    const int* p = row + c * kStep;
    const __m256i mid_x = RELAY_SURF_BOX8(p, f.xx_mid);
    const __m256i mid_y = RELAY_SURF_BOX8(p, f.yy_mid);
    const __m256i three_x = _mm256_add_epi32(_mm256_add_epi32(mid_x, mid_x), mid_x);
    const __m256i three_y = _mm256_add_epi32(_mm256_add_epi32(mid_y, mid_y), mid_y);
    const __m256 dxx = _mm256_mul_ps(
        _mm256_cvtepi32_ps(_mm256_sub_epi32(RELAY_SURF_BOX8(p, f.xx_all), three_x)), v_inv);
    const __m256 dyy = _mm256_mul_ps(
        _mm256_cvtepi32_ps(_mm256_sub_epi32(RELAY_SURF_BOX8(p, f.yy_all), three_y)), v_inv);
    const __m256i xy = _mm256_sub_epi32(
        _mm256_sub_epi32(_mm256_add_epi32(RELAY_SURF_BOX8(p, f.xy_a), RELAY_SURF_BOX8(p, f.xy_b)),
                         RELAY_SURF_BOX8(p, f.xy_c)),
        RELAY_SURF_BOX8(p, f.xy_d));
    const __m256 dxy = _mm256_mul_ps(_mm256_cvtepi32_ps(xy), v_inv_xy);
    _mm256_storeu_ps(det + c,
                     unpermute_avx2<kStep>(_mm256_sub_ps(
                         _mm256_mul_ps(dxx, dyy), _mm256_mul_ps(_mm256_mul_ps(v_w2, dxy), dxy))));
  }
  return c;
}
#undef RELAY_SURF_BOX8

// eval_row_avx2 for a filter size known at compile time. The generic kernel keeps its 32 corner
// offsets in memory and spends a scalar load on each before the vector load it addresses; here
// the ten integral rows a filter touches are base registers and the columns are immediates, which
// halves the loads per eight centers. Same operations in the same order, so the responses are
// bit-identical to the generic kernel's.
#define RELAY_SURF_AT(r, dx) load8_every<kStep>((r) + i + (dx))
template <int kStep, int kLobe>
__attribute__((target("avx2"))) int eval_row_avx2_fixed(const HessianFilter& f, const int* row,
                                                        int stride, int c, int c1, float* det) {
  constexpr int L = kLobe;
  constexpr int B = (3 * L - 1) / 2;
  const int* const xx_top = row + (-L + 1) * stride;
  const int* const xx_bottom = row + L * stride;
  const int* const yy_top = row - B * stride;
  const int* const yy_bottom = row + (B + 1) * stride;
  const int* const ym_top = row - (L / 2) * stride;
  const int* const ym_bottom = row + (L - L / 2) * stride;
  const int* const xy_top = row - L * stride;
  const int* const xy_mid0 = row;
  const int* const xy_mid1 = row + stride;
  const int* const xy_bottom = row + (L + 1) * stride;
  const __m256 v_inv = _mm256_set1_ps(f.inv_area);
  const __m256 v_inv_xy = _mm256_set1_ps(f.inv_area_xy);
  const __m256 v_w2 = _mm256_set1_ps(kHessianDxyWeight * kHessianDxyWeight);
  for (; c + 8 <= c1 + 1; c += 8) {
    const std::ptrdiff_t i = static_cast<std::ptrdiff_t>(c) * kStep;
    // box(tl, tr, bl, br) = br - tr - bl + tl, as RELAY_SURF_BOX8.
    const __m256i mid_x =
        _mm256_add_epi32(_mm256_sub_epi32(_mm256_sub_epi32(RELAY_SURF_AT(xx_bottom, -L / 2 + L),
                                                           RELAY_SURF_AT(xx_top, -L / 2 + L)),
                                          RELAY_SURF_AT(xx_bottom, -L / 2)),
                         RELAY_SURF_AT(xx_top, -L / 2));
    const __m256i mid_y = _mm256_add_epi32(
        _mm256_sub_epi32(_mm256_sub_epi32(RELAY_SURF_AT(ym_bottom, L), RELAY_SURF_AT(ym_top, L)),
                         RELAY_SURF_AT(ym_bottom, -L + 1)),
        RELAY_SURF_AT(ym_top, -L + 1));
    const __m256i all_x = _mm256_add_epi32(
        _mm256_sub_epi32(
            _mm256_sub_epi32(RELAY_SURF_AT(xx_bottom, B + 1), RELAY_SURF_AT(xx_top, B + 1)),
            RELAY_SURF_AT(xx_bottom, -B)),
        RELAY_SURF_AT(xx_top, -B));
    const __m256i all_y = _mm256_add_epi32(
        _mm256_sub_epi32(_mm256_sub_epi32(RELAY_SURF_AT(yy_bottom, L), RELAY_SURF_AT(yy_top, L)),
                         RELAY_SURF_AT(yy_bottom, -L + 1)),
        RELAY_SURF_AT(yy_top, -L + 1));
    const __m256i xy_a = _mm256_add_epi32(
        _mm256_sub_epi32(
            _mm256_sub_epi32(RELAY_SURF_AT(xy_mid0, L + 1), RELAY_SURF_AT(xy_top, L + 1)),
            RELAY_SURF_AT(xy_mid0, 1)),
        RELAY_SURF_AT(xy_top, 1));
    const __m256i xy_b = _mm256_add_epi32(
        _mm256_sub_epi32(_mm256_sub_epi32(RELAY_SURF_AT(xy_bottom, 0), RELAY_SURF_AT(xy_mid1, 0)),
                         RELAY_SURF_AT(xy_bottom, -L)),
        RELAY_SURF_AT(xy_mid1, -L));
    const __m256i xy_c = _mm256_add_epi32(
        _mm256_sub_epi32(_mm256_sub_epi32(RELAY_SURF_AT(xy_mid0, 0), RELAY_SURF_AT(xy_top, 0)),
                         RELAY_SURF_AT(xy_mid0, -L)),
        RELAY_SURF_AT(xy_top, -L));
    const __m256i xy_d = _mm256_add_epi32(
        _mm256_sub_epi32(
            _mm256_sub_epi32(RELAY_SURF_AT(xy_bottom, L + 1), RELAY_SURF_AT(xy_mid1, L + 1)),
            RELAY_SURF_AT(xy_bottom, 1)),
        RELAY_SURF_AT(xy_mid1, 1));
    const __m256i three_x = _mm256_add_epi32(_mm256_add_epi32(mid_x, mid_x), mid_x);
    const __m256i three_y = _mm256_add_epi32(_mm256_add_epi32(mid_y, mid_y), mid_y);
    const __m256 dxx = _mm256_mul_ps(_mm256_cvtepi32_ps(_mm256_sub_epi32(all_x, three_x)), v_inv);
    const __m256 dyy = _mm256_mul_ps(_mm256_cvtepi32_ps(_mm256_sub_epi32(all_y, three_y)), v_inv);
    const __m256i xy = _mm256_sub_epi32(_mm256_sub_epi32(_mm256_add_epi32(xy_a, xy_b), xy_c), xy_d);
    const __m256 dxy = _mm256_mul_ps(_mm256_cvtepi32_ps(xy), v_inv_xy);
    _mm256_storeu_ps(det + c,
                     unpermute_avx2<kStep>(_mm256_sub_ps(
                         _mm256_mul_ps(dxx, dyy), _mm256_mul_ps(_mm256_mul_ps(v_w2, dxy), dxy))));
  }
  return c;
}
#undef RELAY_SURF_AT

using RowKernel = int (*)(const HessianFilter&, const int*, int, int, int, float*);

// The compiled filter sizes: Bay's octaves at the default first step, lobe = step * 2 (interval +
// 1) + 1 for the layers that are computed rather than copied (9 15 21 27 | 39 51 | 75 99 | 147
// 195), plus the copied sizes so that a first octave starting at step 2 is covered too.
RowKernel fixed_row_kernel(int step, int lobe) {
  switch (step * 1000 + lobe) {
    case 1003:
      return eval_row_avx2_fixed<1, 3>;
    case 1005:
      return eval_row_avx2_fixed<1, 5>;
    case 1007:
      return eval_row_avx2_fixed<1, 7>;
    case 1009:
      return eval_row_avx2_fixed<1, 9>;
    case 2005:
      return eval_row_avx2_fixed<2, 5>;
    case 2009:
      return eval_row_avx2_fixed<2, 9>;
    case 2013:
      return eval_row_avx2_fixed<2, 13>;
    case 2017:
      return eval_row_avx2_fixed<2, 17>;
    case 4025:
      return eval_row_avx2_fixed<4, 25>;
    case 4033:
      return eval_row_avx2_fixed<4, 33>;
    case 8049:
      return eval_row_avx2_fixed<8, 49>;
    case 8065:
      return eval_row_avx2_fixed<8, 65>;
    default:
      return nullptr;
  }
}

// cv::setUseOptimized(false) turns the AVX2 kernels off as it does OpenCV's own dispatched code;
// the tests compare both paths.
bool have_avx2() {
  static const bool cpu = __builtin_cpu_supports("avx2");
  return cpu && cv::useOptimized();
}
#endif

void HessianFilter::eval_row(const int* row, int c0, int c1, int step, float* det) const {
  int c = c0;
#ifdef RELAY_SURF_AVX2
  if (have_avx2() && (step == 1 || step == 2 || step == 4 || step == 8)) {
    const RowKernel fixed = fixed_row_kernel(step, lobe);
    const auto avx2 = [&](int from) {
      if (fixed != nullptr) return fixed(*this, row, stride, from, c1, det);
      switch (step) {
        case 1:
          return eval_row_avx2<1>(*this, row, from, c1, det);
        case 2:
          return eval_row_avx2<2>(*this, row, from, c1, det);
        case 4:
          return eval_row_avx2<4>(*this, row, from, c1, det);
        default:
          return eval_row_avx2<8>(*this, row, from, c1, det);
      }
    };
    c = avx2(c);
    // The last samples of the row as one more vector overlapping the previous one, instead of up
    // to seven scalar ones: a sample's response does not depend on the vector it is computed in.
    if (c <= c1 && c1 + 1 - c0 >= 8) c = avx2(c1 - 7);
  }
#endif
#if CV_SIMD128
  if (step == 1) {
    c = eval_row_simd128<1>(*this, row, c, c1, det);
  } else if (step == 2) {
    c = eval_row_simd128<2>(*this, row, c, c1, det);
  } else if (step == 4) {
    c = eval_row_simd128<4>(*this, row, c, c1, det);
  }
#endif
  for (; c <= c1; ++c) det[c] = det_at(row + c * step);
}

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

// Bay et al. 2008: lobe = 2^(octave+1) * (interval+1) + 1, filter side = 3 * lobe, giving
// 9 15 21 27 | 15 27 39 51 | 27 51 75 99 | 51 99 147 195.
int filter_size(int octave, int interval) {
  return 3 * ((2 << octave) * (interval + 1) + 1);
}

int ceil_div(int a, int b) {
  return (a + b - 1) / b;
}

int floor_div(int a, int b) {
  return a >= 0 ? a / b : -ceil_div(-a, b);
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
    // Most samples of a keypoint near the border still lie inside: those take the plain path,
    // which gives the same values there.
    if (x - h >= 0 && y - h >= 0 && x + h <= ii.width && y + h <= ii.height) {
      haar<false>(ii, x, y, h, dx, dy);
      return;
    }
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

#ifdef RELAY_SURF_AVX2
// Haar wavelets of side 2h at eight positions, `tl` being the integral-image index of each
// wavelet's top-left corner: haar<false> for eight samples, one gather per corner. The keypoint's
// samples lie on a rotated grid, so no two share a row of the integral image; as scalar code the
// sampling was three quarters of a descriptor's instructions.
__attribute__((target("avx2"), always_inline)) inline void haar8_avx2(const int* data, int stride,
                                                                      int h, __m256i tl, __m256* dx,
                                                                      __m256* dy) {
  const int hs = h * stride;
  const __m256i a00 = _mm256_i32gather_epi32(data, tl, 4);
  const __m256i a01 = _mm256_i32gather_epi32(data + h, tl, 4);
  const __m256i a02 = _mm256_i32gather_epi32(data + 2 * h, tl, 4);
  const __m256i a10 = _mm256_i32gather_epi32(data + hs, tl, 4);
  const __m256i a12 = _mm256_i32gather_epi32(data + hs + 2 * h, tl, 4);
  const __m256i a20 = _mm256_i32gather_epi32(data + 2 * hs, tl, 4);
  const __m256i a21 = _mm256_i32gather_epi32(data + 2 * hs + h, tl, 4);
  const __m256i a22 = _mm256_i32gather_epi32(data + 2 * hs + 2 * h, tl, 4);
  // right - left = (a22 - a02 - a21 + a01) - (a21 - a01 - a20 + a00), exact in integers.
  const __m256i left = _mm256_add_epi32(_mm256_sub_epi32(_mm256_sub_epi32(a21, a01), a20), a00);
  const __m256i right = _mm256_add_epi32(_mm256_sub_epi32(_mm256_sub_epi32(a22, a02), a21), a01);
  const __m256i top = _mm256_add_epi32(_mm256_sub_epi32(_mm256_sub_epi32(a12, a02), a10), a00);
  const __m256i bottom = _mm256_add_epi32(_mm256_sub_epi32(_mm256_sub_epi32(a22, a12), a20), a10);
  *dx = _mm256_cvtepi32_ps(_mm256_sub_epi32(right, left));
  *dy = _mm256_cvtepi32_ps(_mm256_sub_epi32(bottom, top));
}

// Haar wavelets of half side h centered at pixels (ix + round(x), iy + round(y)); the conversion
// rounds to nearest even, as cvRound does. Unchecked, every wavelet must lie inside the integral
// image; checked, a vector with a wavelet outside takes haar<true> lane by lane.
template <bool kChecked>
__attribute__((target("avx2"), always_inline)) inline void haar8_at_avx2(const IntegralImage& ii,
                                                                         int ix, int iy, int h,
                                                                         __m256 x, __m256 y,
                                                                         __m256* dx, __m256* dy) {
  const __m256i px = _mm256_add_epi32(_mm256_cvtps_epi32(x), _mm256_set1_epi32(ix));
  const __m256i py = _mm256_add_epi32(_mm256_cvtps_epi32(y), _mm256_set1_epi32(iy));
  const __m256i vh = _mm256_set1_epi32(h);
  if constexpr (kChecked) {
    const __m256i outside =
        _mm256_or_si256(_mm256_or_si256(_mm256_cmpgt_epi32(vh, px), _mm256_cmpgt_epi32(vh, py)),
                        _mm256_or_si256(_mm256_cmpgt_epi32(px, _mm256_set1_epi32(ii.width - h)),
                                        _mm256_cmpgt_epi32(py, _mm256_set1_epi32(ii.height - h))));
    if (!_mm256_testz_si256(outside, outside)) {
      alignas(32) std::array<int, 8> xs, ys;
      alignas(32) std::array<float, 8> rx, ry;
      _mm256_store_si256(reinterpret_cast<__m256i*>(xs.data()), px);
      _mm256_store_si256(reinterpret_cast<__m256i*>(ys.data()), py);
      for (int k = 0; k < 8; ++k) haar<true>(ii, xs[k], ys[k], h, &rx[k], &ry[k]);
      *dx = _mm256_load_ps(rx.data());
      *dy = _mm256_load_ps(ry.data());
      return;
    }
  }
  const __m256i tl =
      _mm256_add_epi32(_mm256_mullo_epi32(_mm256_sub_epi32(py, vh), _mm256_set1_epi32(ii.stride)),
                       _mm256_sub_epi32(px, vh));
  haar8_avx2(ii.data, ii.stride, h, tl, dx, dy);
}
#endif

// atan2 in degrees [0, 360) of four samples, max error about 0.02 degrees; it only picks a 5 degree
// bin. Branch-free: as scalar code its quadrant tests mispredicted on most orientation samples.
// Zero vectors give 0.
inline cv::v_float32x4 fast_atan2_deg(const cv::v_float32x4& y, const cv::v_float32x4& x) {
  const cv::v_float32x4 zero = cv::v_setzero_f32();
  const cv::v_float32x4 ax = cv::v_abs(x), ay = cv::v_abs(y);
  const cv::v_float32x4 mx = cv::v_max(ax, ay);
  const cv::v_float32x4 t = cv::v_min(ax, ay) / mx;
  const cv::v_float32x4 t2 = t * t;
  // Separate multiplies and adds (no FMA), as the scalar version computed them.
  cv::v_float32x4 a =
      ((cv::v_setall_f32(-0.0464964749f) * t2 + cv::v_setall_f32(0.15931422f)) * t2 -
       cv::v_setall_f32(0.327622764f)) *
          t2 * t +
      t;  // radians
  a = a * cv::v_setall_f32(57.2957795f);
  a = cv::v_select(ay > ax, cv::v_setall_f32(90.f) - a, a);
  a = cv::v_select(x < zero, cv::v_setall_f32(180.f) - a, a);
  a = cv::v_select(y < zero, cv::v_setall_f32(360.f) - a, a);
  return cv::v_select((mx == zero) | (a >= cv::v_setall_f32(360.f)), zero, a);
}

// The orientation grid has 109 samples; the vector passes read them in fours and eights.
constexpr int kMaxOrientationSamples = 112;

// Sample grid of the orientation assignment: radius 6s at step s, as offsets in units of s and
// Gaussian weights. The entries past `count` are (0, 0) with weight 0, so that vector passes can
// read whole vectors at the keypoint's own pixel.
struct OrientationGrid {
  int count = 0;
  alignas(32) std::array<float, kMaxOrientationSamples> i{};
  alignas(32) std::array<float, kMaxOrientationSamples> j{};
  alignas(32) std::array<float, kMaxOrientationSamples> weight{};
};

const OrientationGrid& orientation_grid() {
  static const OrientationGrid grid = [] {
    OrientationGrid out;
    for (int i = -6; i <= 6; ++i) {
      for (int j = -6; j <= 6; ++j) {
        if (i * i + j * j < 36) {
          CV_Assert(out.count < kMaxOrientationSamples);
          out.i[out.count] = static_cast<float>(i);
          out.j[out.count] = static_cast<float>(j);
          out.weight[out.count] = std::exp(-static_cast<float>(i * i + j * j) /
                                           (2.f * kOrientationSigma * kOrientationSigma));
          ++out.count;
        }
      }
    }
    return out;
  }();
  return grid;
}

#ifdef RELAY_SURF_AVX2
// The weighted responses of every orientation sample (and of the padding) of a keypoint whose
// samples all lie inside the integral image, as the scalar loop computes them.
template <bool kChecked>
__attribute__((target("avx2"))) void orientation_responses_avx2(const IntegralImage& ii, int ix,
                                                                int iy, float fx, float fy, float s,
                                                                int h, const OrientationGrid& grid,
                                                                float* wx, float* wy) {
  const __m256 vs = _mm256_set1_ps(s);
  const __m256 vfx = _mm256_set1_ps(fx), vfy = _mm256_set1_ps(fy);
  for (int k = 0; k < kMaxOrientationSamples; k += 8) {
    const __m256 x = _mm256_add_ps(vfx, _mm256_mul_ps(_mm256_load_ps(&grid.i[k]), vs));
    const __m256 y = _mm256_add_ps(vfy, _mm256_mul_ps(_mm256_load_ps(&grid.j[k]), vs));
    __m256 dx, dy;
    haar8_at_avx2<kChecked>(ii, ix, iy, h, x, y, &dx, &dy);
    const __m256 w = _mm256_load_ps(&grid.weight[k]);
    _mm256_store_ps(wx + k, _mm256_mul_ps(dx, w));
    _mm256_store_ps(wy + k, _mm256_mul_ps(dy, w));
  }
}
#endif

template <bool kChecked>
float dominant_orientation_deg(const IntegralImage& ii, float kx, float ky, float s) {
  // Positions are rounded relative to the keypoint's pixel, so a keypoint gets the same samples
  // whatever the integral image's origin (ROI searches); kx - ix is exact in float.
  const int ix = static_cast<int>(std::floor(kx)), iy = static_cast<int>(std::floor(ky));
  const float fx = kx - static_cast<float>(ix), fy = ky - static_cast<float>(iy);
  const int h = std::max(1, cvRound(2.f * s));  // wavelet side 4s
  // The weighted responses of every sample first, then their bins four at a time, then the sums
  // in sample order (so the floats are those of a plain loop).
  const OrientationGrid& grid = orientation_grid();
  const int n = grid.count;
  alignas(32) std::array<float, kMaxOrientationSamples> wx{};
  alignas(32) std::array<float, kMaxOrientationSamples> wy{};
  alignas(16) std::array<int, kMaxOrientationSamples> bins{};
  bool done = false;
#ifdef RELAY_SURF_AVX2
  if (have_avx2()) {
    orientation_responses_avx2<kChecked>(ii, ix, iy, fx, fy, s, h, grid, wx.data(), wy.data());
    done = true;
  }
#endif
  for (int k = 0; k < n && !done; ++k) {
    const int x = ix + cvRound(fx + grid.i[k] * s);
    const int y = iy + cvRound(fy + grid.j[k] * s);
    float dx = 0.f, dy = 0.f;
    haar<kChecked>(ii, x, y, h, &dx, &dy);
    wx[k] = dx * grid.weight[k];
    wy[k] = dy * grid.weight[k];
  }
  const cv::v_float32x4 bin_width = cv::v_setall_f32(5.f);
  const cv::v_int32x4 last_bin = cv::v_setall_s32(kOrientationBins - 1);
  for (int k = 0; k < n; k += 4) {
    const cv::v_float32x4 angle = fast_atan2_deg(cv::v_load(&wy[k]), cv::v_load(&wx[k]));
    cv::v_store(&bins[k], cv::v_min(cv::v_trunc(angle / bin_width), last_bin));
  }
  std::array<float, kOrientationBins> bin_x{};
  std::array<float, kOrientationBins> bin_y{};
  for (int k = 0; k < n; ++k) {
    // A zero wavelet response has no direction (and a nonzero one stays nonzero once weighted).
    if (wx[k] == 0.f && wy[k] == 0.f) continue;
    bin_x[bins[k]] += wx[k];
    bin_y[bins[k]] += wy[k];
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

// Descriptor: M-SURF of Agrawal, Konolige and Blas (CenSurE, ECCV 2008) rather than the plain
// 20s window of Bay et al.: 24 x 24 Haar samples of side 2s at spacing s, 4 x 4 subregions of
// 9 x 9 samples that overlap their neighbours by 4 samples, each sample weighted by a Gaussian of
// sigma 2.5s around its subregion's center, and the subregions by a Gaussian of sigma 1.5
// subregions around the keypoint. The overlap removes the boundary effects of hard subregion edges;
// on graf1 -> graf3 at 640x480 it raised the ratio-test matches from 78 to 108. Samples are read
// straight from the integral image at rotated positions and the responses rotated into the
// keypoint frame (Bay et al. 2008, section 4.2).
constexpr int kDescriptorSamples = 24;
constexpr int kSubregionSamples = 9;
constexpr int kSubregionStride = 5;

// The sample weights are separable, exp(-(a^2 + b^2) / 2 sigma^2) = g(a) g(b), and |g du| = g |du|,
// so each subregion's four sums are a 9-tap pass along rows and one along columns.
struct DescriptorWeights {
  std::array<float, kSubregionSamples> sample{};  // sigma 2.5 samples, per axis
  std::array<float, 16> subregion{};              // sigma 1.5 subregions
};

const DescriptorWeights& descriptor_weights() {
  static const DescriptorWeights w = [] {
    DescriptorWeights out;
    for (int a = 0; a < kSubregionSamples; ++a) {
      const float da = static_cast<float>(a) - 4.f;
      out.sample[a] = std::exp(-(da * da) / (2.f * 2.5f * 2.5f));
    }
    for (int a = 0; a < 4; ++a) {
      for (int b = 0; b < 4; ++b) {
        const float da = static_cast<float>(a) - 1.5f, db = static_cast<float>(b) - 1.5f;
        out.subregion[a * 4 + b] = std::exp(-(da * da + db * db) / (2.f * 1.5f * 1.5f));
      }
    }
    return out;
  }();
  return w;
}

#ifdef RELAY_SURF_AVX2
// The descriptor's 24 x 24 samples of a keypoint whose window lies inside the integral image, as
// the scalar loop in describe() computes them, eight at a time along each row.
template <bool kChecked>
__attribute__((target("avx2"))) void descriptor_samples_avx2(const IntegralImage& ii, int ix,
                                                             int iy, int h, const float* x0,
                                                             const float* y0, float step_x,
                                                             float step_y, float c, float sn,
                                                             float* samples) {
  constexpr int n = kDescriptorSamples;
  static_assert(n % 8 == 0);
  const __m256 vc = _mm256_set1_ps(c), vsn = _mm256_set1_ps(sn), vnsn = _mm256_set1_ps(-sn);
  const __m256 vsx = _mm256_set1_ps(step_x), vsy = _mm256_set1_ps(step_y);
  const __m256 sign = _mm256_set1_ps(-0.f);
  for (int v = 0; v < n; ++v) {
    const __m256 vx0 = _mm256_set1_ps(x0[v]), vy0 = _mm256_set1_ps(y0[v]);
    for (int u = 0; u < n; u += 8) {
      const __m256 fu = _mm256_add_ps(_mm256_set1_ps(static_cast<float>(u)),
                                      _mm256_setr_ps(0.f, 1.f, 2.f, 3.f, 4.f, 5.f, 6.f, 7.f));
      const __m256 x = _mm256_add_ps(vx0, _mm256_mul_ps(fu, vsx));
      const __m256 y = _mm256_add_ps(vy0, _mm256_mul_ps(fu, vsy));
      __m256 rx, ry;
      haar8_at_avx2<kChecked>(ii, ix, iy, h, x, y, &rx, &ry);
      const __m256 du = _mm256_add_ps(_mm256_mul_ps(vc, rx), _mm256_mul_ps(vsn, ry));
      const __m256 dv = _mm256_add_ps(_mm256_mul_ps(vnsn, rx), _mm256_mul_ps(vc, ry));
      const __m256 adu = _mm256_andnot_ps(sign, du);
      const __m256 adv = _mm256_andnot_ps(sign, dv);
      // Eight (du, dv, |du|, |dv|) quadruples in sample order.
      const __m256 t0 = _mm256_unpacklo_ps(du, dv);    // 0 1 | 4 5
      const __m256 t1 = _mm256_unpackhi_ps(du, dv);    // 2 3 | 6 7
      const __m256 t2 = _mm256_unpacklo_ps(adu, adv);  // 0 1 | 4 5
      const __m256 t3 = _mm256_unpackhi_ps(adu, adv);  // 2 3 | 6 7
      const __m256 q0 = _mm256_castpd_ps(
          _mm256_unpacklo_pd(_mm256_castps_pd(t0), _mm256_castps_pd(t2)));  // 0 | 4
      const __m256 q1 = _mm256_castpd_ps(
          _mm256_unpackhi_pd(_mm256_castps_pd(t0), _mm256_castps_pd(t2)));  // 1 | 5
      const __m256 q2 = _mm256_castpd_ps(
          _mm256_unpacklo_pd(_mm256_castps_pd(t1), _mm256_castps_pd(t3)));  // 2 | 6
      const __m256 q3 = _mm256_castpd_ps(
          _mm256_unpackhi_pd(_mm256_castps_pd(t1), _mm256_castps_pd(t3)));  // 3 | 7
      float* out = samples + (v * n + u) * 4;
      _mm256_store_ps(out, _mm256_permute2f128_ps(q0, q1, 0x20));
      _mm256_store_ps(out + 8, _mm256_permute2f128_ps(q2, q3, 0x20));
      _mm256_store_ps(out + 16, _mm256_permute2f128_ps(q0, q1, 0x31));
      _mm256_store_ps(out + 24, _mm256_permute2f128_ps(q2, q3, 0x31));
    }
  }
}
#endif

template <bool kChecked>
void describe(const IntegralImage& ii, float kx, float ky, float s, float angle_deg, float* out) {
  const DescriptorWeights& weights = descriptor_weights();
  const int h = std::max(1, cvRound(s));  // wavelet side 2s
  const float theta = angle_deg * static_cast<float>(CV_PI / 180.0);
  const float c = std::cos(theta);
  const float sn = std::sin(theta);
  // Relative to the keypoint's pixel, as in dominant_orientation_deg.
  const int ix = static_cast<int>(std::floor(kx)), iy = static_cast<int>(std::floor(ky));
  const float fx = kx - static_cast<float>(ix), fy = ky - static_cast<float>(iy);
  constexpr int n = kDescriptorSamples;
  // Per sample (du, dv, |du|, |dv|): responses along the keypoint's axes and their magnitudes.
  alignas(32) std::array<float, n * n * 4> samples;
  {
    const float start = -0.5f * static_cast<float>(n - 1) * s;  // sample centers at (k - 11.5) s
    const float step_x = c * s, step_y = sn * s;
    // Position of sample (0, v) of each row, then steps of s along the keypoint's x axis.
    std::array<float, n> x0{}, y0{};
    for (int v = 0; v < n; ++v) {
      const float fv = start + static_cast<float>(v) * s;
      x0[v] = fx + c * start - sn * fv;
      y0[v] = fy + sn * start + c * fv;
    }
    bool done = false;
#ifdef RELAY_SURF_AVX2
    if (have_avx2()) {
      descriptor_samples_avx2<kChecked>(ii, ix, iy, h, x0.data(), y0.data(), step_x, step_y, c, sn,
                                        samples.data());
      done = true;
    }
#endif
    for (int v = 0; v < n && !done; ++v) {
      float* row = samples.data() + v * n * 4;
      for (int u = 0; u < n; ++u) {
        const float x = x0[v] + static_cast<float>(u) * step_x;
        const float y = y0[v] + static_cast<float>(u) * step_y;
        float rx = 0.f, ry = 0.f;
        haar<kChecked>(ii, ix + cvRound(x), iy + cvRound(y), h, &rx, &ry);
        const float du = c * rx + sn * ry;
        const float dv = -sn * rx + c * ry;
        row[4 * u] = du;
        row[4 * u + 1] = dv;
        row[4 * u + 2] = std::abs(du);
        row[4 * u + 3] = std::abs(dv);
      }
    }
  }
  // Rows: each of the 24 rows filtered at the 4 subregion columns.
  alignas(16) std::array<float, n * 4 * 4> rows;
  for (int v = 0; v < n; ++v) {
    const float* row = samples.data() + v * n * 4;
    for (int ru = 0; ru < 4; ++ru) {
      cv::v_float32x4 acc = cv::v_setzero_f32();
      const float* q = row + ru * kSubregionStride * 4;
      for (int b = 0; b < kSubregionSamples; ++b) {
        acc = cv::v_fma(cv::v_setall_f32(weights.sample[b]), cv::v_load(q + 4 * b), acc);
      }
      cv::v_store(rows.data() + (v * 4 + ru) * 4, acc);
    }
  }
  // Columns, then the subregion weight.
  cv::v_float32x4 norm = cv::v_setzero_f32();
  for (int rv = 0; rv < 4; ++rv) {
    for (int ru = 0; ru < 4; ++ru) {
      cv::v_float32x4 acc = cv::v_setzero_f32();
      for (int a = 0; a < kSubregionSamples; ++a) {
        const float* q = rows.data() + ((rv * kSubregionStride + a) * 4 + ru) * 4;
        acc = cv::v_fma(cv::v_setall_f32(weights.sample[a]), cv::v_load(q), acc);
      }
      acc = acc * cv::v_setall_f32(weights.subregion[rv * 4 + ru]);
      cv::v_store(out + rv * 16 + ru * 4, acc);
      norm = cv::v_fma(acc, acc, norm);
    }
  }
  const float norm2 = cv::v_reduce_sum(norm);
  if (norm2 > 0.f) {
    const float inv = 1.f / std::sqrt(norm2);
    for (int k = 0; k < 64; ++k) out[k] *= inv;
  } else {
    std::fill(out, out + 64, 0.f);
  }
}

// Pixels from the keypoint center that descriptor sampling may touch: the 24s window's corner
// at 12 sqrt(2) s, the wavelet's half side and rounding.
float footprint_radius(float s) {
  return 12.f * std::sqrt(2.f) * s + std::max(1.f, s) + 2.f;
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

// What cv::solve(A, b, x, DECOMP_LU) computes for a 3x3 double system (Cramer's rule, in its
// operation order, so keypoints are unchanged) without its Mat wrappers, which made a call cost
// several times the arithmetic; it runs for every extremum (about 900 per window search).
bool solve_3x3(const cv::Matx33d& a, const cv::Vec3d& b, cv::Vec3d* x) {
  const double det = a(0, 0) * (a(1, 1) * a(2, 2) - a(1, 2) * a(2, 1)) -
                     a(0, 1) * (a(1, 0) * a(2, 2) - a(1, 2) * a(2, 0)) +
                     a(0, 2) * (a(1, 0) * a(2, 1) - a(1, 1) * a(2, 0));
  if (det == 0.) return false;
  const double d = 1. / det;
  (*x)[0] = ((a(1, 1) * a(2, 2) - a(1, 2) * a(2, 1)) * b[0] +
             (a(0, 2) * a(2, 1) - a(0, 1) * a(2, 2)) * b[1] +
             (a(0, 1) * a(1, 2) - a(0, 2) * a(1, 1)) * b[2]) *
            d;
  (*x)[1] = ((a(1, 2) * a(2, 0) - a(1, 0) * a(2, 2)) * b[0] +
             (a(0, 0) * a(2, 2) - a(0, 2) * a(2, 0)) * b[1] +
             (a(0, 2) * a(1, 0) - a(0, 0) * a(1, 2)) * b[2]) *
            d;
  (*x)[2] = ((a(1, 0) * a(2, 1) - a(1, 1) * a(2, 0)) * b[0] +
             (a(0, 1) * a(2, 0) - a(0, 0) * a(2, 1)) * b[1] +
             (a(0, 0) * a(1, 1) - a(0, 1) * a(1, 0)) * b[2]) *
            d;
  return true;
}

#ifdef RELAY_SURF_AVX2
// Lanes where v is above the three samples of a row centered on each lane's column.
__attribute__((target("avx2"), always_inline)) inline __m256 above_row3_avx2(__m256 v,
                                                                             const float* p) {
  return _mm256_and_ps(_mm256_and_ps(_mm256_cmp_ps(v, _mm256_loadu_ps(p - 1), _CMP_GT_OQ),
                                     _mm256_cmp_ps(v, _mm256_loadu_ps(p), _CMP_GT_OQ)),
                       _mm256_cmp_ps(v, _mm256_loadu_ps(p + 1), _CMP_GT_OQ));
}

// Maximum of each sample of a row and its left and right neighbours, for columns [c0, c1] (at
// least eight; the last vector overlaps the one before).
__attribute__((target("avx2"))) void row_max3_avx2(const float* row, int c0, int c1, float* out) {
  for (int x = c0; x <= c1;) {
    const int start = std::min(x, c1 - 7);
    const float* p = row + start;
    _mm256_storeu_ps(out + start,
                     _mm256_max_ps(_mm256_max_ps(_mm256_loadu_ps(p - 1), _mm256_loadu_ps(p)),
                                   _mm256_loadu_ps(p + 1)));
    x = start + 8;
  }
}

// The columns in [c0, c1] (at least eight) of a row of a middle layer whose sample is above the
// threshold and above its eight neighbours in the layer, in column order; returns their number.
// `max_above` holds row_max3 of the row before; row_max3 of the row after goes to `max_below`,
// for the next row's test. (Above the maximum of three is above each of them: responses are
// finite.) The last vector overlaps the one before, its lanes already tested masked off.
__attribute__((target("avx2"))) int same_layer_maxima_avx2(const float* row, int cols,
                                                           float threshold, int c0, int c1,
                                                           const float* max_above, float* max_below,
                                                           int* columns) {
  const __m256 v_threshold = _mm256_set1_ps(threshold);
  int found = 0;
  for (int x = c0; x <= c1;) {
    const int start = std::min(x, c1 - 7);
    const float* p = row + start;
    const float* q = p + cols;
    const __m256 below = _mm256_max_ps(_mm256_max_ps(_mm256_loadu_ps(q - 1), _mm256_loadu_ps(q)),
                                       _mm256_loadu_ps(q + 1));
    _mm256_storeu_ps(max_below + start, below);
    const __m256 v = _mm256_loadu_ps(p);
    const __m256 keep = _mm256_and_ps(
        _mm256_and_ps(_mm256_and_ps(_mm256_cmp_ps(v, v_threshold, _CMP_GT_OQ),
                                    _mm256_cmp_ps(v, _mm256_loadu_ps(p - 1), _CMP_GT_OQ)),
                      _mm256_cmp_ps(v, _mm256_loadu_ps(p + 1), _CMP_GT_OQ)),
        _mm256_and_ps(_mm256_cmp_ps(v, _mm256_loadu_ps(max_above + start), _CMP_GT_OQ),
                      _mm256_cmp_ps(v, below, _CMP_GT_OQ)));
    unsigned mask = static_cast<unsigned>(_mm256_movemask_ps(keep)) & (0xffu << (x - start));
    while (mask != 0) {
      columns[found++] = start + __builtin_ctz(mask);
      mask &= mask - 1;
    }
    x = start + 8;
  }
  return found;
}
#endif

#ifdef RELAY_SURF_AVX2
// out[c] = in[c * kStep] for c in [c, c1], eight at a time; returns the first column left.
template <int kStep>
__attribute__((target("avx2"))) int copy_every_avx2(const float* in, int c, int c1, float* out) {
  const int* src = reinterpret_cast<const int*>(in);
  for (; c + 8 <= c1 + 1; c += 8) {
    _mm256_storeu_ps(
        out + c, unpermute_avx2<kStep>(_mm256_castsi256_ps(load8_every<kStep>(src + c * kStep))));
  }
  return c;
}
#endif

// A coarser layer's samples taken from a finer layer with the same filter: every f-th sample of
// columns [c0 * f, c1 * f] of a row. The vector loads read up to 3 (f = 4) samples past the last
// one taken, still within the row: a layer's last sample is half a filter (at least 4 samples of
// the finer layer) before the row's end.
void copy_every(const float* in, int f, int c0, int c1, float* out) {
  int c = c0;
#ifdef RELAY_SURF_AVX2
  if (have_avx2()) {
    if (f == 2) c = copy_every_avx2<2>(in, c, c1, out);
    if (f == 4) c = copy_every_avx2<4>(in, c, c1, out);
  }
#endif
  for (; c <= c1; ++c) out[c] = in[c * f];
}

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

// Fast-Hessian detector over an integral image of a region of the frame. Keypoints are searched
// at samples inside `roi` (region coordinates) only; responses are computed there plus one sample
// of border for the 3x3x3 neighbourhood, reading the region's pixels around the ROI.
class FastHessian {
 public:
  // `origin`: frame coordinates of the region's top-left pixel, a multiple of every layer's step;
  // keypoints come out in frame coordinates.
  FastHessian(const IntegralImage& ii, const SurfParams& p, const cv::Rect& roi, cv::Point origin,
              int octaves, SurfBuffers& ws)
      : ii_(ii), params_(p), roi_(roi), origin_(origin), octaves_(octaves), ws_(ws) {}

  std::vector<cv::KeyPoint> detect() {
    build_layers();
    return find_extrema();
  }

 private:
  // Samples searched for extrema in a layer of sampling step `step`: the ROI grown by one sample,
  // since interpolation moves a keypoint by up to one sample (the caller keeps those that end up
  // inside the ROI).
  void roi_samples(int step, int* c0, int* c1, int* r0, int* r1) const {
    *c0 = ceil_div(std::max(0, roi_.x - step), step);
    *c1 = floor_div(roi_.x + roi_.width - 1 + step, step);
    *r0 = ceil_div(std::max(0, roi_.y - step), step);
    *r1 = floor_div(roi_.y + roi_.height - 1 + step, step);
  }

  // The outer layers of the first octave (filters 9 and 27 by default) are read only by the
  // extremum test of the middle layer next to them (27 is computed again at step 2 for the coarser
  // octaves). Roughly one sample in sixty passes the threshold and its own layer's 3x3 test, so
  // their responses are computed only around those, with the same kernels: half of the finest
  // octave's work, and the same keypoints. Only with the AVX2 extremum test, which computes them.
  bool lazy_layer(int octave, int interval) const {
#ifdef RELAY_SURF_AVX2
    return octave == 0 && (interval == 0 || interval == params_.intervals - 1) && have_avx2();
#else
    (void)octave;
    (void)interval;
    return false;
#endif
  }

  void build_layers() {
    std::vector<ResponseLayer>& layers = ws_.layers;
    std::size_t used = 0;
    for (int o = 0; o < octaves_; ++o) {
      const int step = params_.initial_sampling_step << o;
      for (int l = 0; l < params_.intervals; ++l) {
        if (used == layers.size()) layers.emplace_back();
        ResponseLayer& layer = layers[used++];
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
        // Never shrunk: the region changes size from frame to frame, and growing a vector again
        // value-initializes the regained elements.
        const std::size_t samples = static_cast<size_t>(layer.rows) * layer.cols;
        if (layer.det.size() < samples) layer.det.resize(samples);
        layer.lazy = lazy_layer(o, l);
      }
    }
    count_ = static_cast<int>(used);
    if (count_ == 0) return;

    for (int li = 0; li < count_; ++li) {
      layers[li].source = -1;
      layers[li].pad_px = 2 * layers[li].step;
      if (layers[li].lazy) continue;
      for (int lj = 0; lj < li && layers[li].source < 0; ++lj) {
        if (layers[lj].filter_size == layers[li].filter_size && layers[lj].source < 0 &&
            !layers[lj].lazy) {
          layers[li].source = lj;
          layers[lj].pad_px = std::max(layers[lj].pad_px, layers[li].pad_px);
        }
      }
    }

    // Work items are bands of rows of every layer so the coarse layers spread across threads too.
    // First the computed layers, then the subsampled copies of them.
    std::vector<Band>& bands = ws_.bands;
    for (const bool copies : {false, true}) {
      bands.clear();
      constexpr int kBandRows = 16;
      for (int li = 0; li < count_; ++li) {
        const ResponseLayer& layer = layers[li];
        if (layer.lazy || (layer.source >= 0) != copies) continue;
        int c0, c1, r0, r1;
        computed_samples(layer, &c0, &c1, &r0, &r1);
        for (int r = r0; r <= r1; r += kBandRows) {
          bands.push_back({li, r, std::min(r1 + 1, r + kBandRows)});
        }
      }
      cv::parallel_for_(cv::Range(0, static_cast<int>(bands.size())), [&](const cv::Range& range) {
        for (int k = range.start; k < range.end; ++k) {
          const Band& band = bands[k];
          ResponseLayer& layer = layers[band.layer];
          int c0, c1, r0, r1;
          computed_samples(layer, &c0, &c1, &r0, &r1);
          if (layer.source >= 0) {
            const ResponseLayer& src = layers[layer.source];
            const int f = layer.step / src.step;
            for (int r = band.row_begin; r < band.row_end; ++r) {
              const float* in = src.det.data() + static_cast<size_t>(r) * f * src.cols;
              float* out = layer.det.data() + static_cast<size_t>(r) * layer.cols;
              copy_every(in, f, c0, c1, out);
            }
            continue;
          }
          const HessianFilter filter(ii_.stride, layer.filter_size);
          for (int r = band.row_begin; r < band.row_end; ++r) {
            const int* row = ii_.data + r * layer.step * ii_.stride;
            float* det = layer.det.data() + static_cast<size_t>(r) * layer.cols;
            filter.eval_row(row, c0, c1, layer.step, det);
          }
        }
      });
    }
  }

  // Samples of a layer that are computed: the ROI grown by the layer's pad_px.
  void computed_samples(const ResponseLayer& layer, int* c0, int* c1, int* r0, int* r1) const {
    const int pad = layer.pad_px;
    *c0 = std::max(layer.first_col, ceil_div(std::max(0, roi_.x - pad), layer.step));
    *c1 = std::min(layer.last_col, floor_div(roi_.x + roi_.width - 1 + pad, layer.step));
    *r0 = std::max(layer.first_row, ceil_div(std::max(0, roi_.y - pad), layer.step));
    *r1 = std::min(layer.last_row, floor_div(roi_.y + roi_.height - 1 + pad, layer.step));
  }

  std::vector<cv::KeyPoint> find_extrema() {
    std::vector<Band>& tasks = ws_.tasks;
    tasks.clear();
    constexpr int kBandRows = 32;
    for (int li = 0; li < count_; ++li) {
      const int l = li % params_.intervals;
      if (l == 0 || l == params_.intervals - 1) continue;
      const ResponseLayer& above = ws_.layers[li + 1];
      int c0, c1, r0, r1;
      roi_samples(above.step, &c0, &c1, &r0, &r1);
      const int rb = std::max(above.first_row + 1, r0);
      const int re = std::min(above.last_row - 1, r1);
      for (int r = rb; r <= re; r += kBandRows) {
        tasks.push_back({li, r, std::min(re + 1, r + kBandRows)});
      }
    }
    std::vector<std::vector<cv::KeyPoint>>& found = ws_.found;
    if (found.size() < tasks.size()) found.resize(tasks.size());
    if (ws_.scratch.size() < tasks.size()) ws_.scratch.resize(tasks.size());
    for (std::size_t k = 0; k < tasks.size(); ++k) found[k].clear();
    cv::parallel_for_(cv::Range(0, static_cast<int>(tasks.size())), [&](const cv::Range& range) {
      for (int k = range.start; k < range.end; ++k)
        scan(tasks[k].layer, tasks[k].row_begin, tasks[k].row_end, found[k], ws_.scratch[k]);
    });
    std::size_t total = 0;
    for (std::size_t k = 0; k < tasks.size(); ++k) total += found[k].size();
    std::vector<cv::KeyPoint> keypoints;
    keypoints.reserve(total);
    for (std::size_t k = 0; k < tasks.size(); ++k) {
      keypoints.insert(keypoints.end(), found[k].begin(), found[k].end());
    }
    return keypoints;
  }

  // Three rows of a layer around a sample: at(dr, dc) is the response at (r + dr, c + dc), dr and
  // dc in -1..1.
  struct Neighbourhood {
    std::array<const float*, 3> rows{};
    float at(int dr, int dc) const { return rows[1 + dr][dc]; }
    Neighbourhood shifted(int dc) const { return {{rows[0] + dc, rows[1] + dc, rows[2] + dc}}; }
  };

  // Rows r - 1..r + 1 around column c of a layer whose responses are stored.
  static Neighbourhood stored(const ResponseLayer& layer, int r, int c) {
    Neighbourhood n;
    for (int k = 0; k < 3; ++k) {
      n.rows[k] = layer.det.data() + static_cast<std::size_t>(r - 1 + k) * layer.cols + c;
    }
    return n;
  }

  // The same for any layer: a lazy layer's responses at columns c - 1..c + 1 + extra are computed
  // with `filter` into `scratch` (three rows of the layer's width) first.
  Neighbourhood neighbourhood(const ResponseLayer& layer, const HessianFilter& filter, int r, int c,
                              int extra, float* scratch) const {
    if (!layer.lazy) return stored(layer, r, c);
    Neighbourhood n;
    for (int k = 0; k < 3; ++k) {
      float* out = scratch + static_cast<std::size_t>(k) * layer.cols;
      filter.eval_row(ii_.data + (r - 1 + k) * layer.step * ii_.stride, c - 1, c + 1 + extra,
                      layer.step, out);
      n.rows[k] = out + c;
    }
    return n;
  }

  void scan(int li, int row_begin, int row_end, std::vector<cv::KeyPoint>& out,
            std::vector<float>& scratch) const {
    const ResponseLayer& below = ws_.layers[li - 1];
    const ResponseLayer& mid = ws_.layers[li];
    const ResponseLayer& above = ws_.layers[li + 1];
    const float threshold = static_cast<float>(params_.hessian_threshold);
    const int cols = mid.cols;
    int c0, c1, r0, r1;
    roi_samples(above.step, &c0, &c1, &r0, &r1);
    c0 = std::max(above.first_col + 1, c0);
    c1 = std::min(above.last_col - 1, c1);
    const bool any_lazy = below.lazy || above.lazy;
    // Three rows of each of the layers around, and the candidate columns of one row.
    static_assert(sizeof(int) == sizeof(float));
    // and three rows of three-sample maxima of the middle layer (rows r - 1, r, r + 1).
    if (scratch.size() < 10u * cols) scratch.resize(10u * cols);
    float* const below_rows = scratch.data();
    float* const above_rows = scratch.data() + 3 * cols;
    int* const candidates = reinterpret_cast<int*>(scratch.data() + 6 * cols);
    std::array<float*, 3> max3{scratch.data() + 7 * cols, scratch.data() + 8 * cols,
                               scratch.data() + 9 * cols};
    const HessianFilter below_filter(ii_.stride, below.filter_size);
    const HessianFilter above_filter(ii_.stride, above.filter_size);
    for (int r = row_begin; r < row_end; ++r) {
      const float* row = mid.det.data() + static_cast<size_t>(r) * cols;
      int c = c0;
#ifdef RELAY_SURF_AVX2
      if (have_avx2() && c1 + 1 - c0 >= 8) {
        // The samples above the threshold and their own layer's eight neighbours, eight at a
        // time (about one in sixty), then the other two layers for each of those: a lazy layer's
        // 3x3 computed for it alone.
        if (r == row_begin) {
          row_max3_avx2(row - cols, c0, c1, max3[0]);
          row_max3_avx2(row, c0, c1, max3[1]);
        }
        const int n =
            same_layer_maxima_avx2(row, cols, threshold, c0, c1, max3[0], max3[2], candidates);
        std::rotate(max3.begin(), max3.begin() + 1, max3.end());
        for (int k = 0; k < n; ++k) {
          const int cc = candidates[k];
          const float v = row[cc];
          const Neighbourhood nb = neighbourhood(below, below_filter, r, cc, 5, below_rows);
          if (!is_strict_max(v, nb, false)) continue;
          const Neighbourhood na = neighbourhood(above, above_filter, r, cc, 5, above_rows);
          if (!is_strict_max(v, na, false)) continue;
          interpolate(li, r, cc, nb, na, out);
        }
        c = c1 + 1;
      }
#endif
#if CV_SIMD128
      // On a textured target a good share of the samples clears the threshold, but only about
      // one in thirteen of those is also above its eight neighbours in the same layer: the tests
      // run four samples at a time, the other two layers only for the few that pass. (Testing the
      // threshold alone left the neighbour loop a third of the window search.)
      const cv::v_float32x4 v_threshold = cv::v_setall_f32(threshold);
      for (; !any_lazy && c + 4 <= c1 + 1; c += 4) {
        const cv::v_float32x4 v = cv::v_load(row + c);
        const std::size_t at = static_cast<std::size_t>(r) * cols + c;
        cv::v_float32x4 keep =
            (v > v_threshold) & (v > cv::v_load(row + c - 1)) & (v > cv::v_load(row + c + 1)) &
            above_3x3(v, mid.det.data() + at - cols) & above_3x3(v, mid.det.data() + at + cols);
        if (!cv::v_check_any(keep)) continue;
        for (const ResponseLayer* layer : {&below, &above}) {
          const float* p = layer->det.data() + at;
          keep = keep & above_3x3(v, p - cols) & above_3x3(v, p) & above_3x3(v, p + cols);
        }
        const int lanes = cv::v_signmask(keep);
        for (int k = 0; k < 4; ++k) {
          if ((lanes >> k) & 1) {
            interpolate(li, r, c + k, stored(below, r, c + k), stored(above, r, c + k), out);
          }
        }
      }
#endif
      for (; c <= c1; ++c) {
        const float v = row[c];
        if (v <= threshold) continue;
        if (!is_strict_max(v, stored(mid, r, c), true)) continue;
        const Neighbourhood nb = neighbourhood(below, below_filter, r, c, 0, below_rows);
        if (!is_strict_max(v, nb, false)) continue;
        const Neighbourhood na = neighbourhood(above, above_filter, r, c, 0, above_rows);
        if (!is_strict_max(v, na, false)) continue;
        interpolate(li, r, c, nb, na, out);
      }
    }
  }

#if CV_SIMD128
  // Lanes where v is above the three samples of a row centered on each lane's column.
  static cv::v_float32x4 above_3x3(const cv::v_float32x4& v, const float* p) {
    return (v > cv::v_load(p - 1)) & (v > cv::v_load(p)) & (v > cv::v_load(p + 1));
  }
#endif

  // v above the nine samples of a neighbourhood (eight when it is v's own layer's).
  static bool is_strict_max(float v, const Neighbourhood& n, bool own_layer) {
    for (int dr = -1; dr <= 1; ++dr) {
      for (int dc = -1; dc <= 1; ++dc) {
        if (own_layer && dr == 0 && dc == 0) continue;
        if (n.at(dr, dc) >= v) return false;
      }
    }
    return true;
  }

  // b and a: the neighbourhoods of (r, c) in the layers below and above.
  void interpolate(int li, int r, int c, const Neighbourhood& b, const Neighbourhood& a,
                   std::vector<cv::KeyPoint>& out) const {
    const ResponseLayer& m = ws_.layers[li];
    const ResponseLayer& above = ws_.layers[li + 1];
    const double v = m.at(r, c);
    const cv::Vec3d grad((m.at(r, c + 1) - m.at(r, c - 1)) / 2.0,
                         (m.at(r + 1, c) - m.at(r - 1, c)) / 2.0, (a.at(0, 0) - b.at(0, 0)) / 2.0);
    const double dxx = m.at(r, c + 1) + m.at(r, c - 1) - 2.0 * v;
    const double dyy = m.at(r + 1, c) + m.at(r - 1, c) - 2.0 * v;
    const double dss = a.at(0, 0) + b.at(0, 0) - 2.0 * v;
    const double dxy =
        (m.at(r + 1, c + 1) - m.at(r + 1, c - 1) - m.at(r - 1, c + 1) + m.at(r - 1, c - 1)) / 4.0;
    const double dxs = (a.at(0, 1) - a.at(0, -1) - b.at(0, 1) + b.at(0, -1)) / 4.0;
    const double dys = (a.at(1, 0) - a.at(-1, 0) - b.at(1, 0) + b.at(-1, 0)) / 4.0;
    const cv::Matx33d hessian(dxx, dxy, dxs, dxy, dyy, dys, dxs, dys, dss);
    cv::Vec3d offset;
    if (!solve_3x3(hessian, -grad, &offset)) return;
    if (std::abs(offset[0]) > 1.0 || std::abs(offset[1]) > 1.0 || std::abs(offset[2]) > 1.0) {
      return;
    }
    // From the frame's sample index, so a ROI search computes the very same float as a full-frame
    // one.
    const float x = static_cast<float>((c + origin_.x / m.step + offset[0]) * m.step);
    const float y = static_cast<float>((r + origin_.y / m.step + offset[1]) * m.step);
    const float size =
        static_cast<float>(m.filter_size + offset[2] * (above.filter_size - m.filter_size));
    // The Laplacian's sign only at keypoints, not for every sample.
    const HessianFilter filter(ii_.stride, m.filter_size);
    float det = 0.f, trace = 0.f;
    filter.eval(ii_.data + r * m.step * ii_.stride + c * m.step, &det, &trace);
    const int positive = trace > 0.f ? 1 : 0;
    out.emplace_back(x, y, size, 0.f, static_cast<float>(v), m.octave, positive);
  }

  const IntegralImage& ii_;
  const SurfParams& params_;
  cv::Rect roi_;
  cv::Point origin_;
  int octaves_;
  SurfBuffers& ws_;
  int count_ = 0;  // the first count_ entries of ws_.layers are this image's layers
};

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
  if (have_avx2()) return "AVX2, 8 samples per step in every octave";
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
    FastHessian hessian(ii, params_, local_roi, region.tl(), octaves, buffers);
    keypoints = hessian.detect();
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
      if (upright) {
        kp.angle = 0.f;
      } else if (inside(ii, p.x, p.y, orientation_radius(s))) {
        kp.angle = dominant_orientation_deg<false>(ii, p.x, p.y, s);
      } else {
        kp.angle = dominant_orientation_deg<true>(ii, p.x, p.y, s);
      }
      if (!want_descriptors) continue;
      float* out = desc.ptr<float>(k);
      if (inside(ii, p.x, p.y, footprint_radius(s))) {
        describe<false>(ii, p.x, p.y, s, kp.angle, out);
      } else {
        describe<true>(ii, p.x, p.y, s, kp.angle, out);
      }
    }
  });
}

}  // namespace relay::perception
