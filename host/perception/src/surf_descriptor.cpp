#include "surf_descriptor.hpp"

#include <array>
#include <cmath>
#include <opencv2/core/hal/intrin.hpp>

#include "surf_simd.hpp"

namespace relay::perception::detail {
namespace {

constexpr int kOrientationBins = 72;        // 5 degree bins
constexpr int kOrientationSectorBins = 12;  // pi/3 sliding sector
// Orientation samples are weighted with a Gaussian of this sigma in units of s. Bay et al. give 2s;
// OpenCV's SURF uses 2.5s, which on graf1 -> graf3 gave 84 instead of 77 correct inliers here.
constexpr float kOrientationSigma = 2.5f;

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
// The weighted responses of every orientation sample (and of the padding) of a keypoint, eight at
// a time, as the scalar loop computes them (see haar8_at_avx2 for kChecked).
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
float orientation_deg(const IntegralImage& ii, float kx, float ky, float s) {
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
// The descriptor's 24 x 24 samples of a keypoint, as the scalar loop in describe_at() computes
// them, eight at a time along each row (see haar8_at_avx2 for kChecked).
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
void describe_at(const IntegralImage& ii, float kx, float ky, float s, float angle_deg,
                 float* out) {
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

bool inside(const IntegralImage& ii, float kx, float ky, float r) {
  return kx - r >= 0.f && ky - r >= 0.f && kx + r <= static_cast<float>(ii.width - 1) &&
         ky + r <= static_cast<float>(ii.height - 1);
}

// Orientation samples reach 6s, plus the 4s wavelet's half side and rounding.
float orientation_radius(float s) {
  return 8.f * s + 2.f;
}

}  // namespace

// The 24s window's corner at 12 sqrt(2) s, the wavelet's half side and rounding.
float footprint_radius(float s) {
  return 12.f * std::sqrt(2.f) * s + std::max(1.f, s) + 2.f;
}

float dominant_orientation_deg(const IntegralImage& ii, float kx, float ky, float s) {
  return inside(ii, kx, ky, orientation_radius(s)) ? orientation_deg<false>(ii, kx, ky, s)
                                                   : orientation_deg<true>(ii, kx, ky, s);
}

void describe(const IntegralImage& ii, float kx, float ky, float s, float angle_deg, float* out) {
  if (inside(ii, kx, ky, footprint_radius(s))) {
    describe_at<false>(ii, kx, ky, s, angle_deg, out);
  } else {
    describe_at<true>(ii, kx, ky, s, angle_deg, out);
  }
}

}  // namespace relay::perception::detail
