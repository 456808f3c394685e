#include "relay/sim_conveyor/overhead_camera.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <vector>

#include "belt_texture.hpp"
#include "footprint.hpp"
#include "relay/sim_conveyor/rng.hpp"
#include "surround.hpp"

namespace relay::sim_conveyor {

namespace {

constexpr int kNoiseTableBits = 16;
constexpr std::size_t kNoiseTableSize = std::size_t{1} << kNoiseTableBits;

// N(0, sigma) quantiles at the centres of kNoiseTableSize equal-probability bins: indexed by 16
// random bits they are a Gaussian draw at the cost of a table read, which is what lets a
// 1280x720 frame get its 2.8 million noise values in a few milliseconds.
std::vector<float> gaussian_table(double sigma) {
  std::vector<float> table(kNoiseTableSize, 0.0f);
  if (sigma <= 0.0) return table;
  double x = -4.3;
  for (std::size_t i = 0; i < kNoiseTableSize / 2; ++i) {
    const double p = (static_cast<double>(i) + 0.5) / static_cast<double>(kNoiseTableSize);
    for (int k = 0; k < 60; ++k) {  // Newton on Phi(x) = p, from the previous bin's quantile
      const double cdf = 0.5 * std::erfc(-x / std::sqrt(2.0));
      const double pdf = std::exp(-0.5 * x * x) / std::sqrt(2.0 * 3.14159265358979323846);
      const double dx = (cdf - p) / pdf;
      x -= dx;
      if (std::abs(dx) < 1e-12) break;
    }
    table[i] = static_cast<float>(sigma * x);
    table[kNoiseTableSize - 1 - i] = static_cast<float>(-sigma * x);
  }
  return table;
}

}  // namespace

struct OverheadCamera::State {
  explicit State(const ConveyorScenario& s)
      : scenario(validated_scenario(s)),
        width_px(scenario.camera.width_px),
        height_px(scenario.camera.height_px),
        px_per_mm(sim_conveyor::px_per_mm(width_px)),
        lighting(scenario.light, scenario.seed),
        surround(paint_surround(scenario, width_px, height_px)),
        rows(belt_rows(scenario.belt, px_per_mm, height_px)),
        texture(scenario.belt, px_per_mm, static_cast<int>(rows.weight.size()), width_px,
                scenario.seed),
        noise(gaussian_table(scenario.camera.noise_stddev_grey)) {
    // Vignetting as 1 - k * (du^2 + dv^2) / 2 with du, dv from -1 to 1 across the frame: the
    // corners lose k, the edges' middles k / 2. Split in its two terms so a row costs one add.
    const double k = scenario.light.vignetting_fraction;
    const double cu = (width_px - 1) / 2.0;
    const double cv_ = (height_px - 1) / 2.0;
    for (int c = 0; c < width_px; ++c) {
      const double d = (c - cu) / cu;
      vignette_u.push_back(static_cast<float>(k * d * d / 2.0));
    }
    for (int r = 0; r < height_px; ++r) {
      const double d = (r - cv_) / cv_;
      vignette_v.push_back(static_cast<float>(k * d * d / 2.0));
    }
  }

  void draw_belt(double travel_mm);
  void draw_part(const Part& part);
  void expose(const LightState& light, double time_s, cv::Mat& bgr) const;

  ConveyorScenario scenario;
  int width_px;
  int height_px;
  double px_per_mm;
  Lighting lighting;
  cv::Mat surround;  // CV_32FC3 reflectance
  BeltRows rows;
  BeltTexture texture;
  std::vector<float> noise;
  std::vector<float> vignette_u;
  std::vector<float> vignette_v;
  cv::Mat work;  // the frame's reflectance, before light and noise
  cv::Mat belt;  // the belt band's rows
};

void OverheadCamera::State::draw_belt(double travel_mm) {
  if (rows.weight.empty()) return;
  texture.draw(travel_mm, belt);
  for (std::size_t i = 0; i < rows.weight.size(); ++i) {
    const int r = rows.first_row + static_cast<int>(i);
    const float w = rows.weight[i];
    const auto* in = belt.ptr<float>(static_cast<int>(i));
    auto* out = work.ptr<float>(r);
    if (w >= 1.0f) {
      std::memcpy(out, in, sizeof(float) * 3 * static_cast<std::size_t>(width_px));
    } else {
      for (int k = 0; k < 3 * width_px; ++k) out[k] += w * (in[k] - out[k]);
    }
  }
}

void OverheadCamera::State::draw_part(const Part& part) {
  const Footprint f = Footprint::of(part, scenario.parts.size_mm, px_per_mm);
  const double reach = f.half_px * (std::abs(f.cos) + std::abs(f.sin)) + 1.0;
  const int c0 = std::max(0, static_cast<int>(std::floor(f.centre.u_px - reach)));
  const int c1 = std::min(width_px - 1, static_cast<int>(std::ceil(f.centre.u_px + reach)));
  const int r0 = std::max(0, static_cast<int>(std::floor(f.centre.v_px - reach)));
  const int r1 = std::min(height_px - 1, static_cast<int>(std::ceil(f.centre.v_px + reach)));
  const float colour[3] = {static_cast<float>(part.colour.b), static_cast<float>(part.colour.g),
                           static_cast<float>(part.colour.r)};
  for (int r = r0; r <= r1; ++r) {
    auto* row = work.ptr<float>(r);
    for (int c = c0; c <= c1; ++c) {
      const float cover = static_cast<float>(f.coverage(c, r));
      if (cover <= 0.0f) continue;
      float* px = row + 3 * c;
      for (int k = 0; k < 3; ++k) px[k] += cover * (colour[k] - px[k]);
    }
  }
}

void OverheadCamera::State::expose(const LightState& light, double time_s, cv::Mat& bgr) const {
  std::uint64_t time_bits = 0;
  std::memcpy(&time_bits, &time_s, sizeof time_bits);
  Rng rng(stream_seed(scenario.seed, Stream::kFrameNoise, time_bits));
  const bool noisy = scenario.camera.noise_stddev_grey > 0.0;
  const float gain = static_cast<float>(light.gain);
  const float offset = static_cast<float>(light.offset_grey) + 0.5f;  // + 0.5: round, not floor
  for (int r = 0; r < height_px; ++r) {
    const auto* in = work.ptr<float>(r);
    auto* out = bgr.ptr<std::uint8_t>(r);
    const float vr = vignette_v[static_cast<std::size_t>(r)];
    for (int c = 0; c < width_px; ++c) {
      const float g = gain * (1.0f - vignette_u[static_cast<std::size_t>(c)] - vr);
      // One draw per pixel: 16 bits for each of its three channels.
      const std::uint64_t bits = noisy ? rng.next() : 0;
      for (int k = 0; k < 3; ++k) {
        float value = in[3 * c + k] * g + offset;
        if (noisy) value += noise[(bits >> (kNoiseTableBits * k)) & (kNoiseTableSize - 1)];
        out[3 * c + k] = static_cast<std::uint8_t>(std::clamp(value, 0.0f, 255.0f));
      }
    }
  }
}

OverheadCamera::OverheadCamera(const ConveyorScenario& scenario)
    : state_(std::make_unique<State>(scenario)) {}
OverheadCamera::~OverheadCamera() = default;
OverheadCamera::OverheadCamera(OverheadCamera&&) noexcept = default;
OverheadCamera& OverheadCamera::operator=(OverheadCamera&&) noexcept = default;

int OverheadCamera::width_px() const {
  return state_->width_px;
}
int OverheadCamera::height_px() const {
  return state_->height_px;
}
double OverheadCamera::px_per_mm() const {
  return state_->px_per_mm;
}
const Lighting& OverheadCamera::lighting() const {
  return state_->lighting;
}

FrameTruth OverheadCamera::truth(const BeltWorld& world, double time_s) const {
  return frame_truth(world, state_->lighting, time_s, state_->width_px, state_->height_px);
}

FrameTruth OverheadCamera::render_into(const BeltWorld& world, double time_s, cv::Mat& bgr) {
  State& s = *state_;
  FrameTruth t = truth(world, time_s);
  s.surround.copyTo(s.work);
  s.draw_belt(world.belt_travel_mm());
  // Lifted parts are above the belt's: drawn last.
  for (const PartInFrame& p : t.parts) {
    if (p.visible && p.part.on_belt) s.draw_part(p.part);
  }
  for (const PartInFrame& p : t.parts) {
    if (p.visible && !p.part.on_belt) s.draw_part(p.part);
  }
  bgr.create(s.height_px, s.width_px, CV_8UC3);
  s.expose(t.light, time_s, bgr);
  return t;
}

RenderedFrame OverheadCamera::render(const BeltWorld& world, double time_s) {
  RenderedFrame frame;
  frame.truth = render_into(world, time_s, frame.image);
  return frame;
}

}  // namespace relay::sim_conveyor
