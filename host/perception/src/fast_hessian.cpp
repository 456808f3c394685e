#include "fast_hessian.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <opencv2/core/hal/intrin.hpp>

#include "hessian_filter.hpp"
#include "surf_simd.hpp"

namespace relay::perception::detail {
namespace {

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
  // octaves). About one sample in 170 passes the threshold and its own layer's 3x3 test, so
  // their responses are computed only around those, with the same kernels: half of the finest
  // octave's work, and the same keypoints. Only with the AVX2 kernels; without them every layer
  // is computed in full.
  bool lazy_layer(int octave, int interval) const {
    return octave == 0 && (interval == 0 || interval == params_.intervals - 1) && have_avx2();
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
    // Scratch rows: three of each lazy layer around, the candidate columns of one row, and the
    // three-sample maxima of the middle layer's rows r - 1, r and r + 1.
    static_assert(sizeof(int) == sizeof(float));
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
        // time (about one in 170 on the bench's scene), then the other two layers for each of
        // those: a lazy layer's 3x3 computed for it alone.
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

}  // namespace

std::vector<cv::KeyPoint> detect_keypoints(const IntegralImage& ii, const SurfParams& params,
                                           const cv::Rect& roi, cv::Point origin, int octaves,
                                           SurfBuffers& buffers) {
  return FastHessian(ii, params, roi, origin, octaves, buffers).detect();
}

}  // namespace relay::perception::detail
