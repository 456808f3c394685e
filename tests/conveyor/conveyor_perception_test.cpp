#include "relay/conveyor/conveyor_perception.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <stdexcept>

#include "belt_scene.hpp"

namespace relay::conveyor {
namespace {

using test::BeltScene;
using test::BeltSceneConfig;
using test::SceneFrame;
using test::ScenePart;
using test::TruthPart;

ScenePart part_at(double u_at_zero, double v, double angle_deg, cv::Scalar bgr) {
  ScenePart p;
  p.u_px_at_zero = u_at_zero;
  p.v_px = v;
  p.angle_deg = angle_deg;
  p.bgr = bgr;
  return p;
}

// The truth part nearest to (u, v), and how far it is.
const TruthPart* truth_near(const SceneFrame& frame, double u, double v, double* distance) {
  const TruthPart* best = nullptr;
  *distance = INFINITY;
  for (const TruthPart& t : frame.parts) {
    const double d = std::hypot(t.u_px - u, t.v_px - v);
    if (d < *distance) {
      *distance = d;
      best = &t;
    }
  }
  return best;
}

struct RunLog {
  std::map<std::size_t, std::set<std::uint64_t>> ids_of_part;  // truth index -> track ids
  std::map<std::uint64_t, std::vector<TrackEventKind>> events_of_track;
  std::vector<PerceptionFrame> frames;
  double max_whole_error_px = 0.0;
};

RunLog run(ConveyorPerception& perception, const BeltScene& scene, int frames) {
  RunLog log;
  for (int f = 0; f < frames; ++f) {
    const SceneFrame frame = scene.render(f);
    InputResult<PerceptionFrame> r = perception.process(frame.image, frame.time_s);
    EXPECT_TRUE(r.has_value()) << (r ? "" : r.error().message);
    if (!r) break;
    for (std::size_t i = 0; i < r->parts.size(); ++i) {
      const std::uint64_t id = r->part_track_ids[i];
      if (id == 0) continue;
      double distance = 0.0;
      const TruthPart* t = truth_near(frame, r->parts[i].u_px, r->parts[i].v_px, &distance);
      EXPECT_NE(t, nullptr);
      if (!t) continue;
      EXPECT_LT(distance, 27.2 / 2.0) << "frame " << f;
      log.ids_of_part[t->index].insert(id);
      if (t->whole && !r->parts[i].partial) {
        log.max_whole_error_px = std::max(log.max_whole_error_px, distance);
      }
    }
    for (const TrackEvent& e : r->events) log.events_of_track[e.track_id].push_back(e.kind);
    log.frames.push_back(std::move(*r));
  }
  return log;
}

TEST(ConveyorPerception, PartsCrossingTheBeltKeepOneIdEachFromEntryToExit) {
  // Five parts entering on the left one after another at 240 px/s (8 px a frame) over a moving
  // textured belt, with noise and a slow brightening; part 2 is missed in one frame mid-image.
  BeltSceneConfig sc;
  sc.belt_speed_px_s = 240.0;
  sc.duration_s = 7.0;
  const double enter_s = 1.2;  // after the 30 warm-up frames
  const std::vector<double> v = {110.0, 200.0, 280.0, 340.0, 160.0};
  const std::vector<cv::Scalar> colours = {
      {40, 50, 200}, {190, 90, 40}, {40, 200, 210}, {88, 92, 90}, {200, 200, 200}};
  for (std::size_t i = 0; i < v.size(); ++i) {
    sc.parts.push_back(part_at(-20.0 - 240.0 * enter_s - 110.0 * static_cast<double>(i), v[i],
                               8.0 * static_cast<double>(i), colours[i]));
  }
  sc.parts[2].hidden_frames = {36 + 40};
  const BeltScene scene(sc);
  ConveyorPerceptionConfig config;
  config.warmup_frames = 30;
  ConveyorPerception perception(config);
  // The last part enters at about 3.5 s and is out at about 6.3 s.
  const RunLog log = run(perception, scene, 195);

  std::set<std::uint64_t> ids;
  for (std::size_t i = 0; i < v.size(); ++i) {
    ASSERT_EQ(log.ids_of_part.count(i), 1u) << "part " << i << " never tracked";
    EXPECT_EQ(log.ids_of_part.at(i).size(), 1u) << "part " << i;
    ids.insert(log.ids_of_part.at(i).begin(), log.ids_of_part.at(i).end());
  }
  EXPECT_EQ(ids.size(), v.size());
  for (const std::uint64_t id : ids) {
    const std::vector<TrackEventKind> expected = {
        TrackEventKind::kAppeared, TrackEventKind::kConfirmed, TrackEventKind::kLeft};
    EXPECT_EQ(log.events_of_track.at(id), expected) << "track " << id;
  }
  // No other tracks were started, not even tentative ones.
  EXPECT_EQ(log.events_of_track.size(), v.size());
  EXPECT_TRUE(perception.tracks().empty());
  // Centroids of whole parts: within 0.5 mm.
  EXPECT_LT(log.max_whole_error_px, 0.68);

  for (const PerceptionFrame& f : log.frames) {
    if (f.warming_up) {
      EXPECT_TRUE(f.events.empty());
      EXPECT_TRUE(std::all_of(f.part_track_ids.begin(), f.part_track_ids.end(),
                              [](std::uint64_t id) { return id == 0; }));
    }
    EXPECT_EQ(f.warming_up, f.frame_index < 30u);
    // Measured, on the steady clock.
    EXPECT_GT(f.gmm_ms, 0.0);
    EXPECT_GE(f.regions_ms, 0.0);
    EXPECT_GE(f.tracking_ms, 0.0);
  }
}

TEST(ConveyorPerception, TrackHistoriesGiveTheBeltSpeedAtEachResolution) {
  for (const cv::Size size : {cv::Size(320, 240), cv::Size(640, 480), cv::Size(1280, 720)}) {
    const double scale = size.width / 640.0;
    const double speed_px_s = 150.0 * scale;
    BeltSceneConfig sc;
    sc.frame_size = size;
    sc.belt_speed_px_s = speed_px_s;
    sc.duration_s = 3.0;
    // Put down at 1 s, near the right so the run is short at every size, at two heights.
    const std::vector<double> v = {size.height / 2.0, size.height / 2.0 + 80.0 * scale};
    ScenePart p = part_at(450.0 * scale - speed_px_s, v[0], 15.0, {40, 50, 200});
    ScenePart q = part_at(420.0 * scale - speed_px_s, v[1], -20.0, {190, 90, 40});
    p.visible_from_s = q.visible_from_s = 1.0;
    sc.parts = {p, q};
    const BeltScene scene(sc);
    ConveyorPerception perception;
    std::map<std::uint64_t, std::vector<TrackEventKind>> events;
    std::map<std::uint64_t, std::vector<TrackSample>> histories;  // the last one of each track
    // Until both are out on the right: q reaches u = 640 + 14 (scaled) at 2.56 s.
    for (int f = 0; f < 80; ++f) {
      const SceneFrame frame = scene.render(f);
      const InputResult<PerceptionFrame> r = perception.process(frame.image, frame.time_s);
      ASSERT_TRUE(r.has_value()) << r.error().message;
      for (const TrackEvent& e : r->events) events[e.track_id].push_back(e.kind);
      for (const Track& t : perception.tracks()) histories[t.id] = t.history;
    }
    ASSERT_EQ(events.size(), 2u) << size;
    ASSERT_EQ(histories.size(), 2u) << size;
    for (const auto& [id, kinds] : events) {
      EXPECT_EQ(kinds.back(), TrackEventKind::kLeft) << size << " track " << id;
      // The whole sightings lie on the belt's line: fit u(t) as the cell does.
      std::vector<TrackSample> whole;
      for (const TrackSample& s : histories.at(id)) {
        if (!s.partial) whole.push_back(s);
      }
      ASSERT_GE(whole.size(), 10u) << size;
      double mt = 0, mu = 0, mv = 0;
      for (const TrackSample& s : whole) {
        mt += s.time_s;
        mu += s.u_px;
        mv += s.v_px;
      }
      const double n = static_cast<double>(whole.size());
      mt /= n;
      mu /= n;
      mv /= n;
      double stt = 0, stu = 0, max_v_dev = 0;
      for (const TrackSample& s : whole) {
        stt += (s.time_s - mt) * (s.time_s - mt);
        stu += (s.time_s - mt) * (s.u_px - mu);
        max_v_dev = std::max(max_v_dev, std::abs(s.v_px - mv));
      }
      EXPECT_NEAR(stu / stt, speed_px_s, 0.01 * speed_px_s) << size << " track " << id;
      // The belt runs along +u: v stays put, to the mask's resolution.
      EXPECT_LT(max_v_dev, std::max(0.5 * 1.36 * scale, 0.6)) << size << " track " << id;
      const double v_truth = std::abs(mv - v[0]) < std::abs(mv - v[1]) ? v[0] : v[1];
      EXPECT_NEAR(mv, v_truth, std::max(0.5 * 1.36 * scale, 0.6)) << size << " track " << id;
    }
  }
}

TEST(ConveyorPerception, MergedBlobsAreNotTracked) {
  BeltSceneConfig sc;
  sc.duration_s = 2.0;
  ScenePart a = part_at(100.0, 240.0, 0.0, {40, 50, 200});
  ScenePart b = part_at(100.0 + 27.2, 240.0, 0.0, {190, 90, 40});
  a.visible_from_s = b.visible_from_s = 1.0;
  sc.parts = {a, b};
  const BeltScene scene(sc);
  ConveyorPerception perception;
  const RunLog log = run(perception, scene, 45);
  bool saw_merged = false;
  for (const PerceptionFrame& f : log.frames) {
    for (std::size_t i = 0; i < f.parts.size(); ++i) {
      if (f.parts[i].shape != PartShape::kMerged) continue;
      saw_merged = true;
      EXPECT_EQ(f.part_track_ids[i], 0u);
    }
  }
  EXPECT_TRUE(saw_merged);
  EXPECT_TRUE(log.events_of_track.empty());
}

TEST(ConveyorPerception, BadInputIsRefusedWithAClearErrorAndLeavesNoTrace) {
  BeltSceneConfig sc;
  sc.duration_s = 2.0;
  const BeltScene scene(sc);
  ConveyorPerception perception;
  ASSERT_TRUE(perception.process(scene.render(0).image, 0.0).has_value());
  ASSERT_TRUE(perception.process(scene.render(1).image, 0.1).has_value());
  const std::uint64_t frames_before = perception.detector().frames_seen();

  const auto refused = [&](const cv::Mat& frame, double t, InputErrorCode code,
                           const std::string& text) {
    const InputResult<PerceptionFrame> r = perception.process(frame, t);
    ASSERT_FALSE(r.has_value());
    EXPECT_EQ(r.error().code, code) << r.error().message;
    EXPECT_NE(r.error().message.find(text), std::string::npos) << r.error().message;
    EXPECT_EQ(perception.detector().frames_seen(), frames_before) << r.error().message;
  };
  refused(scene.render(2).image, 0.1, InputErrorCode::kTimeNotIncreasing, "not after");
  refused(scene.render(2).image, 0.05, InputErrorCode::kTimeNotIncreasing, "not after");
  refused(scene.render(2).image, std::nan(""), InputErrorCode::kTimeNotFinite, "not finite");
  refused(cv::Mat(), 0.2, InputErrorCode::kEmptyFrame, "empty");
  refused(cv::Mat::zeros(240, 320, CV_8UC3), 0.2, InputErrorCode::kFrameSizeChanged,
          "640x480 to 320x240");

  const InputResult<PerceptionFrame> next = perception.process(scene.render(2).image, 0.2);
  ASSERT_TRUE(next.has_value());
  EXPECT_EQ(next->frame_index, 2u);

  // A new run may change size and start its clock anew.
  perception.reset();
  const InputResult<PerceptionFrame> fresh =
      perception.process(cv::Mat(240, 320, CV_8UC3, cv::Scalar(70, 74, 72)), 0.0);
  ASSERT_TRUE(fresh.has_value());
  EXPECT_EQ(fresh->frame_index, 0u);
  EXPECT_NEAR(perception.detector().part_side_px(), 13.6, 1e-9);

  ConveyorPerceptionConfig bad;
  bad.warmup_frames = -1;
  EXPECT_THROW(ConveyorPerception{bad}, std::invalid_argument);
  bad = {};
  bad.tracker.confirm_hits = 0;
  EXPECT_THROW(ConveyorPerception{bad}, std::invalid_argument);
}

TEST(ConveyorPerception, IdsContinueAcrossReset) {
  BeltSceneConfig sc;
  sc.duration_s = 3.0;
  ScenePart p = part_at(100.0, 240.0, 0.0, {40, 50, 200});
  p.visible_from_s = 1.0;
  sc.parts = {p};
  const BeltScene scene(sc);
  ConveyorPerception perception;
  std::set<std::uint64_t> first_run, second_run;
  for (int f = 0; f < 36; ++f) {
    const InputResult<PerceptionFrame> r = perception.process(scene.render(f).image, f / 30.0);
    ASSERT_TRUE(r.has_value());
    for (const std::uint64_t id : r->part_track_ids) {
      if (id) first_run.insert(id);
    }
  }
  perception.reset();
  for (int f = 0; f < 36; ++f) {
    const InputResult<PerceptionFrame> r = perception.process(scene.render(f).image, f / 30.0);
    ASSERT_TRUE(r.has_value());
    for (const std::uint64_t id : r->part_track_ids) {
      if (id) second_run.insert(id);
    }
  }
  ASSERT_EQ(first_run.size(), 1u);
  ASSERT_EQ(second_run.size(), 1u);
  EXPECT_GT(*second_run.begin(), *first_run.begin());
}

}  // namespace
}  // namespace relay::conveyor
