#include "hessian_filter.hpp"

#include <opencv2/core/hal/intrin.hpp>

#include "surf_simd.hpp"

namespace relay::perception::detail {
namespace {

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

#ifdef RELAY_SURF_AVX2
// The coarse octaves need the 8-wide kernels as much as the finest: with 128-bit deinterleaving
// loads a step-2 sample cost about five times a step-1 one.

// det(H) of eight centers from their box sums (the whole Dxx and Dyy filters, their middle lobes,
// and Dxy), in the operation order of HessianFilter::det_at.
__attribute__((target("avx2"), always_inline)) inline __m256 hessian_det8_avx2(
    __m256i all_x, __m256i mid_x, __m256i all_y, __m256i mid_y, __m256i xy, __m256 v_inv,
    __m256 v_inv_xy, __m256 v_w2) {
  const __m256i three_x = _mm256_add_epi32(_mm256_add_epi32(mid_x, mid_x), mid_x);
  const __m256i three_y = _mm256_add_epi32(_mm256_add_epi32(mid_y, mid_y), mid_y);
  const __m256 dxx = _mm256_mul_ps(_mm256_cvtepi32_ps(_mm256_sub_epi32(all_x, three_x)), v_inv);
  const __m256 dyy = _mm256_mul_ps(_mm256_cvtepi32_ps(_mm256_sub_epi32(all_y, three_y)), v_inv);
  const __m256 dxy = _mm256_mul_ps(_mm256_cvtepi32_ps(xy), v_inv_xy);
  return _mm256_sub_ps(_mm256_mul_ps(dxx, dyy), _mm256_mul_ps(_mm256_mul_ps(v_w2, dxy), dxy));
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
    const __m256i xy = _mm256_sub_epi32(
        _mm256_sub_epi32(_mm256_add_epi32(RELAY_SURF_BOX8(p, f.xy_a), RELAY_SURF_BOX8(p, f.xy_b)),
                         RELAY_SURF_BOX8(p, f.xy_c)),
        RELAY_SURF_BOX8(p, f.xy_d));
    _mm256_storeu_ps(det + c, unpermute_avx2<kStep>(hessian_det8_avx2(
                                  RELAY_SURF_BOX8(p, f.xx_all), RELAY_SURF_BOX8(p, f.xx_mid),
                                  RELAY_SURF_BOX8(p, f.yy_all), RELAY_SURF_BOX8(p, f.yy_mid), xy,
                                  v_inv, v_inv_xy, v_w2)));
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
// The box between integral rows `top` and `bottom` and columns `left` and `right` (relative to the
// centers): br - tr - bl + tl, as RELAY_SURF_BOX8.
#define RELAY_SURF_FIXED_BOX(top, bottom, left, right)                                            \
  _mm256_add_epi32(                                                                               \
      _mm256_sub_epi32(_mm256_sub_epi32(RELAY_SURF_AT(bottom, right), RELAY_SURF_AT(top, right)), \
                       RELAY_SURF_AT(bottom, left)),                                              \
      RELAY_SURF_AT(top, left))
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
    const __m256i mid_x = RELAY_SURF_FIXED_BOX(xx_top, xx_bottom, -L / 2, -L / 2 + L);
    const __m256i mid_y = RELAY_SURF_FIXED_BOX(ym_top, ym_bottom, -L + 1, L);
    const __m256i all_x = RELAY_SURF_FIXED_BOX(xx_top, xx_bottom, -B, B + 1);
    const __m256i all_y = RELAY_SURF_FIXED_BOX(yy_top, yy_bottom, -L + 1, L);
    const __m256i xy_a = RELAY_SURF_FIXED_BOX(xy_top, xy_mid0, 1, L + 1);
    const __m256i xy_b = RELAY_SURF_FIXED_BOX(xy_mid1, xy_bottom, -L, 0);
    const __m256i xy_c = RELAY_SURF_FIXED_BOX(xy_top, xy_mid0, -L, 0);
    const __m256i xy_d = RELAY_SURF_FIXED_BOX(xy_mid1, xy_bottom, 1, L + 1);
    const __m256i xy = _mm256_sub_epi32(_mm256_sub_epi32(_mm256_add_epi32(xy_a, xy_b), xy_c), xy_d);
    _mm256_storeu_ps(det + c, unpermute_avx2<kStep>(hessian_det8_avx2(all_x, mid_x, all_y, mid_y,
                                                                      xy, v_inv, v_inv_xy, v_w2)));
  }
  return c;
}
#undef RELAY_SURF_FIXED_BOX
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
#endif

}  // namespace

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

}  // namespace relay::perception::detail
