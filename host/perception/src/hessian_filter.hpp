#pragma once

// The second-order box filters of SURF's Fast-Hessian (Bay et al. 2008, section 3.1): Dxx, Dyy and
// Dxy of one filter side over an integral image, and det(H) for rows of filter centers.
namespace relay::perception::detail {

constexpr float kHessianDxyWeight = 0.9f;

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

// Bay et al. 2008: lobe = 2^(octave+1) * (interval+1) + 1, filter side = 3 * lobe, giving
// 9 15 21 27 | 15 27 39 51 | 27 51 75 99 | 51 99 147 195.
inline int filter_size(int octave, int interval) {
  return 3 * ((2 << octave) * (interval + 1) + 1);
}

}  // namespace relay::perception::detail
