#include "relay/conveyor/part_tracker.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <set>
#include <stdexcept>

namespace relay::conveyor {
namespace {

constexpr double kSidePx = 27.2;
constexpr int kWidth = 640;
constexpr int kHeight = 480;
constexpr double kFps = 30.0;

// A detection as the detector reports it: the box of a part of kSidePx centred at (u, v),
// clipped to the image, and the centroid of what is visible.
std::optional<Part> detection_at(double u, double v) {
  const double half = kSidePx / 2.0;
  const double left = std::max(0.0, u - half), right = std::min<double>(kWidth - 1, u + half);
  const double top = std::max(0.0, v - half), bottom = std::min<double>(kHeight - 1, v + half);
  if (right - left < 0.15 * kSidePx || bottom - top < 0.15 * kSidePx) return std::nullopt;
  Part p;
  p.u_px = (left + right) / 2.0;
  p.v_px = (top + bottom) / 2.0;
  p.box = PixelBox{static_cast<int>(left), static_cast<int>(top),
                   static_cast<int>(right - left) + 1, static_cast<int>(bottom - top) + 1};
  p.area_px = p.box.width_px * p.box.height_px;
  p.partial = p.box.u_px <= 1 || p.box.v_px <= 1 || p.box.u_px + p.box.width_px >= kWidth - 1 ||
              p.box.v_px + p.box.height_px >= kHeight - 1;
  return p;
}

struct MovingPart {
  double u_at_zero_px;
  double v_px;
};

// Runs parts moving at speed_px_s along +u through `frames` frames, with centroid noise;
// frames listed in `skip` miss the part of that index. Returns, per part index, the track ids
// its detections went to, and every event.
struct RunResult {
  std::map<std::size_t, std::set<std::uint64_t>> ids_of_part;
  std::vector<TrackEvent> events;
};

RunResult run(PartTracker& tracker, const std::vector<MovingPart>& parts, double speed_px_s,
              int frames, const std::map<std::size_t, std::set<int>>& skip = {},
              double noise_px = 0.3) {
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, noise_px);
  RunResult result;
  for (int f = 0; f < frames; ++f) {
    const double t = f / kFps;
    std::vector<Part> detections;
    std::vector<std::size_t> owner;
    for (std::size_t i = 0; i < parts.size(); ++i) {
      const auto it = skip.find(i);
      if (it != skip.end() && it->second.count(f)) continue;
      std::optional<Part> d = detection_at(parts[i].u_at_zero_px + speed_px_s * t, parts[i].v_px);
      if (!d) continue;
      d->u_px += noise(rng);
      d->v_px += noise(rng);
      detections.push_back(*d);
      owner.push_back(i);
    }
    const InputResult<TrackUpdate> update = tracker.update(t, detections);
    EXPECT_TRUE(update.has_value()) << (update ? "" : update.error().message);
    if (!update) break;
    for (std::size_t k = 0; k < owner.size(); ++k) {
      result.ids_of_part[owner[k]].insert(update->detection_track_ids[k]);
    }
    result.events.insert(result.events.end(), update->events.begin(), update->events.end());
  }
  return result;
}

int count(const std::vector<TrackEvent>& events, TrackEventKind kind) {
  return static_cast<int>(std::count_if(events.begin(), events.end(),
                                        [kind](const TrackEvent& e) { return e.kind == kind; }));
}

TEST(PartTracker, IdsStayTheSameOverACrossingFreeRunOfSeveralParts) {
  PartTracker tracker;
  // Four parts in a row along the belt and at different heights, 70 to 120 px apart.
  const std::vector<MovingPart> parts = {
      {100.0, 120.0}, {30.0, 200.0}, {-60.0, 260.0}, {-150.0, 330.0}};
  const RunResult r = run(tracker, parts, 90.0, 150);
  std::set<std::uint64_t> all_ids;
  for (std::size_t i = 0; i < parts.size(); ++i) {
    ASSERT_EQ(r.ids_of_part.at(i).size(), 1u) << "part " << i;
    all_ids.insert(*r.ids_of_part.at(i).begin());
  }
  EXPECT_EQ(all_ids.size(), parts.size());
  EXPECT_EQ(count(r.events, TrackEventKind::kAppeared), 4);
  EXPECT_EQ(count(r.events, TrackEventKind::kConfirmed), 4);
  EXPECT_EQ(count(r.events, TrackEventKind::kLost), 0);
  ASSERT_EQ(tracker.tracks().size(), 4u);
  for (const Track& t : tracker.tracks()) {
    EXPECT_EQ(t.status, TrackStatus::kConfirmed);
    EXPECT_NEAR(t.velocity_u_px_s, 90.0, 3.0) << t.id;
    EXPECT_NEAR(t.velocity_v_px_s, 0.0, 3.0) << t.id;
    // One sample per frame seen, with the frame's time.
    EXPECT_EQ(static_cast<int>(t.history.size()), t.hits);
    EXPECT_TRUE(std::is_sorted(
        t.history.begin(), t.history.end(),
        [](const TrackSample& a, const TrackSample& b) { return a.time_s < b.time_s; }));
  }
  const std::optional<BeltVelocity> belt = tracker.belt_velocity();
  ASSERT_TRUE(belt.has_value());
  EXPECT_EQ(belt->tracks, 4);
  EXPECT_NEAR(belt->u_px_s, 90.0, 2.0);
}

TEST(PartTracker, ATrackIsConfirmedAfterConfirmHitsAndNoiseIsNot) {
  PartTrackerConfig config;
  config.confirm_hits = 3;
  config.drop_after_misses = 2;
  PartTracker tracker(config);
  std::vector<TrackEvent> events;
  for (int f = 0; f < 6; ++f) {
    std::vector<Part> detections = {*detection_at(200.0 + 3.0 * f, 240.0)};
    // A speck far from the part, seen once.
    if (f == 1) detections.push_back(*detection_at(500.0, 100.0));
    const InputResult<TrackUpdate> u = tracker.update(f / kFps, detections);
    ASSERT_TRUE(u.has_value());
    const Track* part = tracker.find(1);
    ASSERT_NE(part, nullptr);
    EXPECT_EQ(part->status, f >= 2 ? TrackStatus::kConfirmed : TrackStatus::kTentative) << f;
    events.insert(events.end(), u->events.begin(), u->events.end());
  }
  ASSERT_EQ(events.size(), 4u);
  EXPECT_EQ(events[0].kind, TrackEventKind::kAppeared);
  EXPECT_EQ(events[0].track_id, 1u);
  EXPECT_EQ(events[1].kind, TrackEventKind::kAppeared);
  EXPECT_EQ(events[1].track_id, 2u);
  EXPECT_EQ(events[2].kind, TrackEventKind::kConfirmed);
  EXPECT_EQ(events[2].track_id, 1u);
  EXPECT_EQ(events[3].kind, TrackEventKind::kLost);
  EXPECT_EQ(events[3].track_id, 2u);
  EXPECT_FALSE(events[3].was_confirmed);
  EXPECT_EQ(tracker.find(2), nullptr);
}

TEST(PartTracker, APartMissedForAFrameKeepsItsId) {
  PartTracker tracker;
  const std::vector<MovingPart> parts = {{150.0, 200.0}, {60.0, 300.0}};
  // Part 0 is missed in frame 20, part 1 in frames 30 and 31 (drop_after_misses = 3 bridges 2).
  const RunResult r = run(tracker, parts, 120.0, 60, {{0, {20}}, {1, {30, 31}}});
  EXPECT_EQ(r.ids_of_part.at(0).size(), 1u);
  EXPECT_EQ(r.ids_of_part.at(1).size(), 1u);
  EXPECT_EQ(count(r.events, TrackEventKind::kLost), 0);
  EXPECT_EQ(count(r.events, TrackEventKind::kAppeared), 2);
  for (const Track& t : tracker.tracks()) EXPECT_EQ(t.hits, t.id == 1 ? 59 : 58);
}

TEST(PartTracker, ATrackMissedDropAfterMissesTimesInsideTheImageIsLost) {
  PartTracker tracker;
  std::vector<TrackEvent> events;
  for (int f = 0; f < 10; ++f) {
    std::vector<Part> detections;
    if (f < 5) detections.push_back(*detection_at(300.0 + 3.0 * f, 240.0));
    const InputResult<TrackUpdate> u = tracker.update(f / kFps, detections);
    ASSERT_TRUE(u.has_value());
    events.insert(events.end(), u->events.begin(), u->events.end());
    // Misses in frames 5, 6 and 7: still there after two, gone on the third.
    EXPECT_EQ(tracker.tracks().size(), f < 7 ? 1u : 0u) << f;
  }
  ASSERT_EQ(count(events, TrackEventKind::kLost), 1);
  const TrackEvent& lost = events.back();
  EXPECT_EQ(lost.kind, TrackEventKind::kLost);
  EXPECT_TRUE(lost.was_confirmed);
  EXPECT_DOUBLE_EQ(lost.time_s, 7 / kFps);
  // Where it was predicted to be when it was given up: 3 px a frame on from frame 4.
  EXPECT_NEAR(lost.u_px, 300.0 + 3.0 * 7, 1.0);
}

TEST(PartTracker, APartLeavingTheImageEndsItsTrackAsLeft) {
  PartTracker tracker;
  // From u = 560 at 150 px/s: the right edge (639) is reached by its centre after about 0.53 s.
  const RunResult r = run(tracker, {{560.0, 240.0}}, 150.0, 30);
  EXPECT_EQ(r.ids_of_part.at(0).size(), 1u);
  EXPECT_EQ(count(r.events, TrackEventKind::kLeft), 1);
  EXPECT_EQ(count(r.events, TrackEventKind::kLost), 0);
  EXPECT_TRUE(tracker.tracks().empty());
  const auto left = std::find_if(r.events.begin(), r.events.end(), [](const TrackEvent& e) {
    return e.kind == TrackEventKind::kLeft;
  });
  ASSERT_NE(left, r.events.end());
  EXPECT_TRUE(left->was_confirmed);
  EXPECT_GT(left->u_px, kWidth - kSidePx);
}

TEST(PartTracker, APartMissedAtTheBorderItEntersThroughIsNotLeaving) {
  PartTracker tracker;
  // Entering from the left at 90 px/s; missed in frames 3 and 4 while still cut by the border.
  const RunResult r = run(tracker, {{-8.0, 240.0}}, 90.0, 20, {{0, {3, 4}}});
  EXPECT_EQ(r.ids_of_part.at(0).size(), 1u);
  EXPECT_EQ(count(r.events, TrackEventKind::kLeft), 0);
  EXPECT_EQ(count(r.events, TrackEventKind::kLost), 0);
  ASSERT_EQ(tracker.tracks().size(), 1u);
  EXPECT_EQ(tracker.tracks()[0].status, TrackStatus::kConfirmed);
  EXPECT_TRUE(tracker.tracks()[0].history.front().partial);
  EXPECT_FALSE(tracker.tracks()[0].history.back().partial);
}

TEST(PartTracker, TwoPartsCloseTogetherKeepTheirOwnIds) {
  PartTracker tracker;
  // 31 px between centres: 4 px between the squares' edges.
  const RunResult r =
      run(tracker, {{200.0, 240.0}, {231.0, 240.0}, {215.0, 271.0}}, 90.0, 80, {}, 0.8);
  std::set<std::uint64_t> ids;
  for (std::size_t i = 0; i < 3; ++i) {
    ASSERT_EQ(r.ids_of_part.at(i).size(), 1u) << i;
    ids.insert(*r.ids_of_part.at(i).begin());
  }
  EXPECT_EQ(ids.size(), 3u);
}

TEST(PartTracker, AssociationKeepsEveryTrackInsideItsGateWhenItCan) {
  PartTrackerConfig config;
  config.gate_px = 20.0;
  config.new_track_gate_px = 20.0;
  PartTracker tracker(config);
  // Two still tracks 20 px apart.
  for (int f = 0; f < 3; ++f) {
    ASSERT_TRUE(tracker.update(f / kFps, {*detection_at(300.0, 200.0), *detection_at(320.0, 200.0)})
                    .has_value());
  }
  // Detections at 312 and 335: the nearest pair is track 2 (320) with 312, 8 px, but then 335
  // is 35 px from track 1, outside its gate. The assignment with both inside their gates (12 and
  // 15 px) is the one to take; pairing greedily by distance would lose track 1 for a frame and
  // start a new track at 335.
  const InputResult<TrackUpdate> u =
      tracker.update(3 / kFps, {*detection_at(312.0, 200.0), *detection_at(335.0, 200.0)});
  ASSERT_TRUE(u.has_value());
  ASSERT_EQ(u->detection_track_ids.size(), 2u);
  EXPECT_EQ(u->detection_track_ids[0], 1u);
  EXPECT_EQ(u->detection_track_ids[1], 2u);
  EXPECT_TRUE(u->events.empty());
}

TEST(PartTracker, IdsAreNeverReused) {
  PartTracker tracker;
  std::set<std::uint64_t> seen;
  double t = 0.0;
  for (int round = 0; round < 3; ++round) {
    for (int f = 0; f < 4; ++f, t += 1 / kFps) {
      const InputResult<TrackUpdate> u = tracker.update(t, {*detection_at(300.0, 200.0)});
      ASSERT_TRUE(u.has_value());
      for (const std::uint64_t id : u->detection_track_ids) seen.insert(id);
    }
    // Nothing for three frames: the track is lost; the next part at the same place is new.
    for (int f = 0; f < 3; ++f, t += 1 / kFps) ASSERT_TRUE(tracker.update(t, {}).has_value());
    EXPECT_TRUE(tracker.tracks().empty());
  }
  EXPECT_EQ(seen, (std::set<std::uint64_t>{1, 2, 3}));
  tracker.reset();
  EXPECT_FALSE(tracker.last_time_s().has_value());
  const InputResult<TrackUpdate> after = tracker.update(0.0, {*detection_at(300.0, 200.0)});
  ASSERT_TRUE(after.has_value());
  EXPECT_EQ(after->detection_track_ids.at(0), 4u);
}

TEST(PartTracker, TimesThatDoNotIncreaseAreRefusedAndChangeNothing) {
  PartTracker tracker;
  ASSERT_TRUE(tracker.update(1.0, {*detection_at(300.0, 200.0)}).has_value());
  for (const double bad : {1.0, 0.5}) {
    const InputResult<TrackUpdate> u = tracker.update(bad, {*detection_at(303.0, 200.0)});
    ASSERT_FALSE(u.has_value());
    EXPECT_EQ(u.error().code, InputErrorCode::kTimeNotIncreasing);
    EXPECT_NE(u.error().message.find("not after the previous"), std::string::npos)
        << u.error().message;
  }
  const InputResult<TrackUpdate> nan = tracker.update(std::nan(""), {});
  ASSERT_FALSE(nan.has_value());
  EXPECT_EQ(nan.error().code, InputErrorCode::kTimeNotFinite);
  EXPECT_FALSE(tracker.update(INFINITY, {}).has_value());
  ASSERT_EQ(tracker.tracks().size(), 1u);
  EXPECT_EQ(tracker.tracks()[0].hits, 1);
  EXPECT_EQ(tracker.last_time_s(), 1.0);
  EXPECT_TRUE(tracker.update(1.1, {*detection_at(303.0, 200.0)}).has_value());
  EXPECT_EQ(tracker.tracks()[0].hits, 2);
}

TEST(PartTracker, InconsistentSettingsAreRefused) {
  const auto refused = [](auto change) {
    PartTrackerConfig c;
    change(c);
    EXPECT_THROW(PartTracker{c}, std::invalid_argument);
  };
  refused([](PartTrackerConfig& c) { c.image_width_px = 0; });
  refused([](PartTrackerConfig& c) { c.gate_px = 0.0; });
  refused([](PartTrackerConfig& c) { c.new_track_gate_px = -1.0; });
  refused([](PartTrackerConfig& c) { c.gate_growth_px_per_miss = -1.0; });
  refused([](PartTrackerConfig& c) { c.confirm_hits = 0; });
  refused([](PartTrackerConfig& c) { c.drop_after_misses = 0; });
  refused([](PartTrackerConfig& c) { c.velocity_window_samples = 1; });
  refused([](PartTrackerConfig& c) { c.max_history_samples = 5; });
  refused([](PartTrackerConfig& c) { c.prior_velocity_u_px_s = std::nan(""); });
  EXPECT_THROW(PartTracker({}, 0), std::invalid_argument);
}

TEST(PartTracker, HistoryKeepsTheNewestSamplesUpToItsLimit) {
  PartTrackerConfig config;
  config.velocity_window_samples = 4;
  config.max_history_samples = 8;
  PartTracker tracker(config);
  for (int f = 0; f < 20; ++f) {
    ASSERT_TRUE(tracker.update(f / kFps, {*detection_at(100.0 + 2.0 * f, 200.0)}).has_value());
  }
  ASSERT_EQ(tracker.tracks().size(), 1u);
  const Track& t = tracker.tracks()[0];
  ASSERT_EQ(t.history.size(), 8u);
  EXPECT_DOUBLE_EQ(t.history.front().time_s, 12 / kFps);
  EXPECT_DOUBLE_EQ(t.history.back().time_s, 19 / kFps);
  EXPECT_EQ(t.hits, 20);
}

}  // namespace
}  // namespace relay::conveyor
