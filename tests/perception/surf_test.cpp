#include "relay/perception/surf.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>
#include <thread>
#include <vector>

#include "sample_data.hpp"

namespace relay::perception {
namespace {

using test::load_gray;

struct Features {
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;
};

Features run(cv::Feature2D& f, const cv::Mat& image, const cv::Mat& mask = {}) {
  Features out;
  f.detectAndCompute(image, mask, out.keypoints, out.descriptors);
  return out;
}

TEST(Surf, BehavesAsAFeature2D) {
  const cv::Ptr<cv::Feature2D> f = Surf::create();
  EXPECT_EQ(f->descriptorSize(), 64);
  EXPECT_EQ(f->descriptorType(), CV_32F);
  EXPECT_EQ(f->defaultNorm(), cv::NORM_L2);
  EXPECT_EQ(f->getDefaultName(), "relay.perception.Surf");
}

TEST(Surf, KeypointCountAndFieldsAreSaneOnBox) {
  RELAY_REQUIRE_SAMPLE("box.png");
  const cv::Mat box = load_gray("box.png");
  auto surf = Surf::create();
  const Features f = run(*surf, box);
  EXPECT_GE(f.keypoints.size(), 20u);
  EXPECT_LE(f.keypoints.size(), 2000u);
  ASSERT_EQ(f.descriptors.rows, static_cast<int>(f.keypoints.size()));
  EXPECT_EQ(f.descriptors.cols, 64);
  for (const cv::KeyPoint& kp : f.keypoints) {
    EXPECT_GE(kp.pt.x, 0.f);
    EXPECT_GE(kp.pt.y, 0.f);
    EXPECT_LT(kp.pt.x, static_cast<float>(box.cols));
    EXPECT_LT(kp.pt.y, static_cast<float>(box.rows));
    EXPECT_GE(kp.size, 9.f * 0.5f);
    EXPECT_TRUE(kp.class_id == 0 || kp.class_id == 1);
    EXPECT_GT(kp.response, surf->params().hessian_threshold);
    EXPECT_GE(kp.angle, 0.f);
    EXPECT_LT(kp.angle, 360.f);
  }
  // Both Laplacian signs occur on a real image.
  const auto positive = std::count_if(f.keypoints.begin(), f.keypoints.end(),
                                      [](const cv::KeyPoint& k) { return k.class_id == 1; });
  EXPECT_GT(positive, 0);
  EXPECT_LT(positive, static_cast<long>(f.keypoints.size()));
}

TEST(Surf, LowerThresholdGivesMoreKeypoints) {
  RELAY_REQUIRE_SAMPLE("box.png");
  const cv::Mat box = load_gray("box.png");
  const Features strict = run(*Surf::create(1000.0), box);
  const Features loose = run(*Surf::create(100.0), box);
  EXPECT_GT(loose.keypoints.size(), strict.keypoints.size());
}

TEST(Surf, DescriptorsHaveUnitNorm) {
  RELAY_REQUIRE_SAMPLE("box_in_scene.png");
  const Features f = run(*Surf::create(), load_gray("box_in_scene.png"));
  ASSERT_GT(f.descriptors.rows, 0);
  for (int r = 0; r < f.descriptors.rows; ++r) {
    EXPECT_NEAR(cv::norm(f.descriptors.row(r), cv::NORM_L2), 1.0, 1e-4) << "row " << r;
  }
}

// Repeatability (cv::evaluateFeatureDetector: keypoints whose regions overlap by at least 60% after
// mapping through the known homography) of our SURF and of OpenCV's SIFT between an image and its
// transformed copy.
struct Repeatability {
  float surf = 0.f, sift = 0.f;
  int surf_correspondences = 0;
};

Repeatability repeatability_under(const cv::Mat& image, const cv::Mat& transformed,
                                  const cv::Mat& H) {
  Repeatability out;
  for (const bool ours : {true, false}) {
    const cv::Ptr<cv::Feature2D> f =
        ours ? cv::Ptr<cv::Feature2D>(Surf::create()) : cv::Ptr<cv::Feature2D>(cv::SIFT::create());
    std::vector<cv::KeyPoint> k1, k2;
    f->detect(image, k1);
    f->detect(transformed, k2);
    float rep = 0.f;
    int correspondences = 0;
    cv::evaluateFeatureDetector(image, transformed, H, &k1, &k2, rep, correspondences);
    (ours ? out.surf : out.sift) = rep;
    if (ours) out.surf_correspondences = correspondences;
  }
  return out;
}

TEST(Surf, RepeatabilityOnGrafAtLeastComparableToSift) {
  RELAY_REQUIRE_SAMPLE("graf1.png");
  RELAY_REQUIRE_SAMPLE("graf3.png");
  RELAY_REQUIRE_SAMPLE("H1to3p.xml");
  const Repeatability rep = repeatability_under(load_gray("graf1.png"), load_gray("graf3.png"),
                                                cv::Mat(test::load_graf_homography()));
  RecordProperty("surf_repeatability", std::to_string(rep.surf));
  RecordProperty("sift_repeatability", std::to_string(rep.sift));
  EXPECT_GT(rep.surf, 0.35f);
  EXPECT_GE(rep.surf, 0.8f * rep.sift);
  EXPECT_GT(rep.surf_correspondences, 50);
}

// The floors: a 90 degree rotation maps the box filters' sampling grid onto itself and the filters
// are symmetric under it, so nearly the same blobs come out (0.94 here); doubling the size moves
// every blob one octave up, where the sampling step doubles too and interpolation between the
// coarser samples loses a few (0.87 here). SIFT gives 0.93 and 0.84 on the same pairs; ours must
// stay within 90% of it.
TEST(Surf, RepeatabilityHoldsUnderRotationBy90DegreesAndScalingBy2) {
  RELAY_REQUIRE_SAMPLE("box_in_scene.png");
  const cv::Mat image = load_gray("box_in_scene.png");
  cv::Mat rotated;
  cv::rotate(image, rotated, cv::ROTATE_90_CLOCKWISE);
  // (x, y) -> (rows - 1 - y, x)
  const cv::Mat H_rot = (cv::Mat_<double>(3, 3) << 0, -1, image.rows - 1, 1, 0, 0, 0, 0, 1);
  const Repeatability rot = repeatability_under(image, rotated, H_rot);
  cv::Mat doubled;
  cv::resize(image, doubled, cv::Size(), 2.0, 2.0, cv::INTER_CUBIC);
  // Pixel centers: x' + 0.5 = 2 (x + 0.5).
  const cv::Mat H_scale = (cv::Mat_<double>(3, 3) << 2, 0, 0.5, 0, 2, 0.5, 0, 0, 1);
  const Repeatability scale = repeatability_under(image, doubled, H_scale);
  RecordProperty("rotation_surf", std::to_string(rot.surf));
  RecordProperty("rotation_sift", std::to_string(rot.sift));
  RecordProperty("scale_surf", std::to_string(scale.surf));
  RecordProperty("scale_sift", std::to_string(scale.sift));
  std::printf("repeatability: rotation 90 SURF %.3f SIFT %.3f; scale 2 SURF %.3f SIFT %.3f\n",
              rot.surf, rot.sift, scale.surf, scale.sift);
  EXPECT_GT(rot.surf, 0.85f);
  EXPECT_GE(rot.surf, 0.9f * rot.sift);
  EXPECT_GT(rot.surf_correspondences, 100);
  EXPECT_GT(scale.surf, 0.7f);
  EXPECT_GE(scale.surf, 0.9f * scale.sift);
  EXPECT_GT(scale.surf_correspondences, 50);
}

// Maps a point of the original image into the image rotated 90 degrees clockwise.
cv::Point2f rotate_cw(const cv::Point2f& p, int rows) {
  return {static_cast<float>(rows - 1) - p.y, p.x};
}

TEST(Surf, DescriptorsAreRotationInvariant) {
  RELAY_REQUIRE_SAMPLE("box_in_scene.png");
  const cv::Mat image = load_gray("box_in_scene.png");
  cv::Mat rotated;
  cv::rotate(image, rotated, cv::ROTATE_90_CLOCKWISE);
  auto surf = Surf::create();
  const Features a = run(*surf, image);
  const Features b = run(*surf, rotated);
  ASSERT_GT(a.keypoints.size(), 30u);
  int pairs = 0, nearest_is_corresponding = 0, angle_ok = 0;
  std::vector<double> distances;
  for (std::size_t i = 0; i < a.keypoints.size(); ++i) {
    const cv::KeyPoint& ka = a.keypoints[i];
    const cv::Point2f expected = rotate_cw(ka.pt, image.rows);
    int corr = -1;
    float best = 1.5f;
    for (std::size_t j = 0; j < b.keypoints.size(); ++j) {
      const float d = static_cast<float>(cv::norm(b.keypoints[j].pt - expected));
      const float size_ratio = b.keypoints[j].size / ka.size;
      if (d < best && size_ratio > 0.8f && size_ratio < 1.25f) {
        best = d;
        corr = static_cast<int>(j);
      }
    }
    if (corr < 0) continue;
    ++pairs;
    const double d_corr = cv::norm(a.descriptors.row(static_cast<int>(i)), b.descriptors.row(corr));
    distances.push_back(d_corr);
    double d_min = 1e9;
    int arg_min = -1;
    for (int j = 0; j < b.descriptors.rows; ++j) {
      const double d = cv::norm(a.descriptors.row(static_cast<int>(i)), b.descriptors.row(j));
      if (d < d_min) {
        d_min = d;
        arg_min = j;
      }
    }
    if (arg_min == corr) ++nearest_is_corresponding;
    float delta = std::fmod(b.keypoints[corr].angle - ka.angle + 720.f, 360.f);
    if (std::abs(delta - 90.f) < 15.f) ++angle_ok;
  }
  ASSERT_GT(pairs, 20) << "too few repeated keypoints after a 90 degree rotation";
  std::nth_element(distances.begin(), distances.begin() + distances.size() / 2, distances.end());
  EXPECT_LT(distances[distances.size() / 2], 0.25);
  EXPECT_GT(static_cast<double>(nearest_is_corresponding) / pairs, 0.7);
  EXPECT_GT(static_cast<double>(angle_ok) / pairs, 0.7);
}

TEST(Surf, UprightModeHasZeroAnglesAndSameKeypoints) {
  RELAY_REQUIRE_SAMPLE("box.png");
  const cv::Mat box = load_gray("box.png");
  SurfParams p;
  const Features oriented = run(*Surf::create(p), box);
  p.upright = true;
  const Features upright = run(*Surf::create(p), box);
  ASSERT_EQ(upright.keypoints.size(), oriented.keypoints.size());
  bool any_descriptor_differs = false;
  for (std::size_t i = 0; i < upright.keypoints.size(); ++i) {
    EXPECT_EQ(upright.keypoints[i].angle, 0.f);
    EXPECT_EQ(upright.keypoints[i].pt, oriented.keypoints[i].pt);
    EXPECT_NEAR(cv::norm(upright.descriptors.row(static_cast<int>(i))), 1.0, 1e-4);
    if (cv::norm(upright.descriptors.row(static_cast<int>(i)),
                 oriented.descriptors.row(static_cast<int>(i))) > 1e-3) {
      any_descriptor_differs = true;
    }
  }
  EXPECT_TRUE(any_descriptor_differs);
}

TEST(Surf, MaskIsRespected) {
  RELAY_REQUIRE_SAMPLE("box_in_scene.png");
  const cv::Mat image = load_gray("box_in_scene.png");
  cv::Mat mask = cv::Mat::zeros(image.size(), CV_8U);
  const cv::Rect allowed(image.cols / 4, image.rows / 4, image.cols / 2, image.rows / 2);
  mask(allowed).setTo(255);
  auto surf = Surf::create();
  const Features all = run(*surf, image);
  const Features masked = run(*surf, image, mask);
  ASSERT_GT(masked.keypoints.size(), 0u);
  EXPECT_LT(masked.keypoints.size(), all.keypoints.size());
  EXPECT_EQ(masked.descriptors.rows, static_cast<int>(masked.keypoints.size()));
  for (const cv::KeyPoint& kp : masked.keypoints) {
    EXPECT_NE(mask.at<uchar>(cvRound(kp.pt.y), cvRound(kp.pt.x)), 0) << kp.pt;
  }
  // Every unmasked keypoint inside the allowed area is still found with the mask.
  int inside = 0;
  for (const cv::KeyPoint& kp : all.keypoints) {
    if (mask.at<uchar>(cvRound(kp.pt.y), cvRound(kp.pt.x)) != 0) ++inside;
  }
  EXPECT_EQ(inside, static_cast<int>(masked.keypoints.size()));

  const Features none = run(*surf, image, cv::Mat::zeros(image.size(), CV_8U));
  EXPECT_TRUE(none.keypoints.empty());
  std::vector<cv::KeyPoint> kps;
  EXPECT_THROW(surf->detect(image, kps, cv::Mat::zeros(10, 10, CV_8U)), cv::Exception);
}

TEST(Surf, ComputeOnProvidedKeypointsMatchesDetectAndCompute) {
  RELAY_REQUIRE_SAMPLE("box.png");
  const cv::Mat box = load_gray("box.png");
  auto surf = Surf::create();
  const Features both = run(*surf, box);
  std::vector<cv::KeyPoint> kps = both.keypoints;
  cv::Mat desc;
  surf->compute(box, kps, desc);
  ASSERT_EQ(kps.size(), both.keypoints.size());
  EXPECT_LT(cv::norm(desc, both.descriptors, cv::NORM_INF), 1e-5);
  for (std::size_t i = 0; i < kps.size(); ++i) {
    EXPECT_EQ(kps[i].class_id, both.keypoints[i].class_id);
  }
}

TEST(Surf, SingleAndMultiThreadedResultsAreIdentical) {
  RELAY_REQUIRE_SAMPLE("graf1.png");
  const cv::Mat g1 = load_gray("graf1.png");
  auto surf = Surf::create();
  const int threads = cv::getNumThreads();
  cv::setNumThreads(1);
  const Features one = run(*surf, g1);
  cv::setNumThreads(threads);
  const Features many = run(*surf, g1);
  ASSERT_EQ(one.keypoints.size(), many.keypoints.size());
  EXPECT_EQ(cv::norm(one.descriptors, many.descriptors, cv::NORM_INF), 0.0);
}

// cv::setUseOptimized(false) for the lifetime of a scope.
class PortableKernels {
 public:
  PortableKernels() : was_(cv::useOptimized()) { cv::setUseOptimized(false); }
  ~PortableKernels() { cv::setUseOptimized(was_); }
  PortableKernels(const PortableKernels&) = delete;
  PortableKernels& operator=(const PortableKernels&) = delete;

 private:
  bool was_;
};

void expect_identical(const Features& a, const Features& b) {
  ASSERT_EQ(a.keypoints.size(), b.keypoints.size());
  for (std::size_t k = 0; k < a.keypoints.size(); ++k) {
    const cv::KeyPoint& p = a.keypoints[k];
    const cv::KeyPoint& q = b.keypoints[k];
    ASSERT_EQ(p.pt, q.pt) << "keypoint " << k;
    EXPECT_EQ(p.size, q.size) << "keypoint " << k;
    EXPECT_EQ(p.angle, q.angle) << "keypoint " << k;
    EXPECT_EQ(p.response, q.response) << "keypoint " << k;
    EXPECT_EQ(p.class_id, q.class_id) << "keypoint " << k;
  }
  ASSERT_EQ(a.descriptors.size(), b.descriptors.size());
  if (!a.descriptors.empty()) {
    EXPECT_EQ(cv::norm(a.descriptors, b.descriptors, cv::NORM_INF), 0.0);
  }
}

// The AVX2 kernels (responses with the filter sizes compiled in, extremum test, layer copies,
// orientation and descriptor sampling by gathers, with lane-by-lane clipping at the borders) and
// the portable code give the same keypoints and descriptors to the bit: full frame, a window
// reaching the image border, and keypoints given on the border itself.
TEST(Surf, OptimizedAndPortableKernelsGiveIdenticalResults) {
  RELAY_REQUIRE_SAMPLE("graf1.png");
  const cv::Mat image = test::load_gray("graf1.png");
  auto surf = Surf::create();
  const cv::Rect window(0, 300, 330, image.rows - 300);
  std::vector<cv::KeyPoint> edge;
  for (int x = 0; x < image.cols; x += 37) {
    edge.emplace_back(static_cast<float>(x), 1.5f, 27.f);
    edge.emplace_back(static_cast<float>(x) + 0.5f, static_cast<float>(image.rows) - 2.f, 51.f);
  }
  Features fast_full, fast_window, fast_edge;
  fast_full = run(*surf, image);
  surf->detect_and_compute_in(image, window, fast_window.keypoints, fast_window.descriptors);
  fast_edge.keypoints = edge;
  surf->detectAndCompute(image, cv::noArray(), fast_edge.keypoints, fast_edge.descriptors, true);
  Features portable_full, portable_window, portable_edge;
  {
    const PortableKernels portable;
    portable_full = run(*surf, image);
    surf->detect_and_compute_in(image, window, portable_window.keypoints,
                                portable_window.descriptors);
    portable_edge.keypoints = edge;
    surf->detectAndCompute(image, cv::noArray(), portable_edge.keypoints, portable_edge.descriptors,
                           true);
  }
  ASSERT_GT(fast_full.keypoints.size(), 1000u);
  ASSERT_GT(fast_window.keypoints.size(), 100u);
  ASSERT_EQ(fast_edge.keypoints.size(), edge.size());
  expect_identical(fast_full, portable_full);
  expect_identical(fast_window, portable_window);
  expect_identical(fast_edge, portable_edge);

  // Windows narrower than one vector take the narrow paths of the extremum test: around every
  // full-frame keypoint of the first octave, a 5 x 5 window must find it again either way.
  int tiny = 0;
  for (std::size_t k = 0; k < fast_full.keypoints.size(); k += 17) {
    const cv::KeyPoint& kp = fast_full.keypoints[k];
    if (kp.octave != 0) continue;
    const cv::Rect w(cvRound(kp.pt.x) - 2, cvRound(kp.pt.y) - 2, 5, 5);
    Features fast, portable;
    surf->detect_and_compute_in(image, w, fast.keypoints, fast.descriptors);
    {
      const PortableKernels portable_kernels;
      surf->detect_and_compute_in(image, w, portable.keypoints, portable.descriptors);
    }
    EXPECT_TRUE(std::any_of(fast.keypoints.begin(), fast.keypoints.end(),
                            [&](const cv::KeyPoint& q) { return q.pt == kp.pt; }))
        << "keypoint at " << kp.pt;
    expect_identical(fast, portable);
    ++tiny;
  }
  EXPECT_GT(tiny, 20);
}

TEST(Surf, ConvertsColorAndSixteenBitInput) {
  RELAY_REQUIRE_SAMPLE("box.png");
  const cv::Mat gray = load_gray("box.png");
  auto surf = Surf::create();
  const Features ref = run(*surf, gray);
  cv::Mat bgr;
  cv::cvtColor(gray, bgr, cv::COLOR_GRAY2BGR);
  EXPECT_EQ(run(*surf, bgr).keypoints.size(), ref.keypoints.size());
  cv::Mat wide;
  gray.convertTo(wide, CV_16U, 257.0);
  EXPECT_EQ(run(*surf, wide).keypoints.size(), ref.keypoints.size());
}

TEST(Surf, RejectsUnsupportedInputClearly) {
  auto surf = Surf::create();
  std::vector<cv::KeyPoint> kps;
  cv::Mat desc;
  EXPECT_THROW(surf->detectAndCompute(cv::Mat::zeros(64, 64, CV_32F), cv::noArray(), kps, desc),
               cv::Exception);
  EXPECT_THROW(surf->detectAndCompute(cv::Mat::zeros(64, 64, CV_8UC2), cv::noArray(), kps, desc),
               cv::Exception);
  EXPECT_THROW(Surf::create(-1.0), cv::Exception);
  EXPECT_THROW(Surf::create(100.0, 0), cv::Exception);
  EXPECT_THROW(Surf::create(100.0, 4, 2), cv::Exception);
}

TEST(Surf, EmptyAndTinyImagesGiveNoKeypoints) {
  auto surf = Surf::create();
  std::vector<cv::KeyPoint> kps{cv::KeyPoint(1.f, 1.f, 9.f)};
  cv::Mat desc;
  surf->detectAndCompute(cv::Mat(), cv::noArray(), kps, desc);
  EXPECT_TRUE(kps.empty());
  EXPECT_TRUE(desc.empty());
  cv::Mat tiny(5, 5, CV_8U);
  cv::randu(tiny, 0, 255);
  surf->detectAndCompute(tiny, cv::noArray(), kps, desc);
  EXPECT_TRUE(kps.empty());
  // Provided keypoints on a tiny image are still described (clipped wavelets), not crashed on.
  std::vector<cv::KeyPoint> given{cv::KeyPoint(2.f, 2.f, 9.f), cv::KeyPoint(50.f, 50.f, 9.f)};
  surf->compute(tiny, given, desc);
  ASSERT_EQ(given.size(), 1u);
  EXPECT_EQ(desc.rows, 1);
}

TEST(Surf, FlatImageHasNoKeypoints) {
  auto surf = Surf::create(1.0);
  std::vector<cv::KeyPoint> kps;
  surf->detect(cv::Mat(240, 320, CV_8U, cv::Scalar(128)), kps);
  EXPECT_TRUE(kps.empty());
}

}  // namespace
}  // namespace relay::perception

namespace relay::perception {
namespace {

TEST(Surf, CoarserInitialSamplingStillDetectsAndDescribes) {
  RELAY_REQUIRE_SAMPLE("box_in_scene.png");
  const cv::Mat image = test::load_gray("box_in_scene.png");
  SurfParams p;
  p.initial_sampling_step = 2;
  auto surf = Surf::create(p);
  std::vector<cv::KeyPoint> kps;
  cv::Mat desc;
  surf->detectAndCompute(image, cv::noArray(), kps, desc);
  ASSERT_GT(kps.size(), 20u);
  ASSERT_EQ(desc.rows, static_cast<int>(kps.size()));
  for (int r = 0; r < desc.rows; ++r) EXPECT_NEAR(cv::norm(desc.row(r)), 1.0, 1e-4);
  EXPECT_THROW(Surf::create(100.0, 4, 4, false, 0), cv::Exception);
}

}  // namespace
}  // namespace relay::perception

namespace relay::perception {
namespace {

bool same_keypoint(const cv::KeyPoint& a, const cv::KeyPoint& b) {
  return a.pt == b.pt && a.size == b.size && a.response == b.response && a.class_id == b.class_id &&
         a.octave == b.octave && a.angle == b.angle;
}

TEST(Surf, RoiSearchFindsTheFullFrameKeypointsInsideTheRoi) {
  RELAY_REQUIRE_SAMPLE("graf1.png");
  const cv::Mat image = test::load_gray("graf1.png");
  auto surf = Surf::create();
  const Features full = run(*surf, image);
  for (const cv::Rect roi : {cv::Rect(217, 141, 301, 237), cv::Rect(0, 0, 260, 200),
                             cv::Rect(image.cols - 333, image.rows - 251, 333, 251)}) {
    Features in;
    surf->detect_and_compute_in(image, roi, in.keypoints, in.descriptors);
    ASSERT_EQ(in.descriptors.rows, static_cast<int>(in.keypoints.size()));
    std::vector<int> expected;
    for (int i = 0; i < static_cast<int>(full.keypoints.size()); ++i) {
      const cv::KeyPoint& k = full.keypoints[i];
      if (roi.contains(cv::Point(static_cast<int>(k.pt.x + 0.5f), static_cast<int>(k.pt.y + 0.5f))))
        expected.push_back(i);
    }
    ASSERT_GT(expected.size(), 50u);
    ASSERT_EQ(in.keypoints.size(), expected.size()) << roi;
    int compared = 0;
    for (const int i : expected) {
      const cv::KeyPoint& k = full.keypoints[i];
      const auto found = std::find_if(in.keypoints.begin(), in.keypoints.end(),
                                      [&](const cv::KeyPoint& q) { return q.pt == k.pt; });
      ASSERT_NE(found, in.keypoints.end()) << roi << " lost " << k.pt;
      EXPECT_EQ(found->size, k.size);
      EXPECT_EQ(found->response, k.response);
      EXPECT_EQ(found->class_id, k.class_id);
      EXPECT_EQ(found->octave, k.octave);
      // Fine-scale orientation and descriptor windows stay inside the pixels the ROI search reads.
      if (k.octave == 0) {
        const int j = static_cast<int>(found - in.keypoints.begin());
        EXPECT_EQ(found->angle, k.angle);
        EXPECT_EQ(cv::norm(in.descriptors.row(j), full.descriptors.row(i), cv::NORM_INF), 0.0);
        ++compared;
      }
    }
    EXPECT_GT(compared, 20);
  }
  std::vector<cv::KeyPoint> none;
  cv::Mat desc;
  surf->detect_and_compute_in(image, cv::Rect(-50, -50, 20, 20), none, desc);
  EXPECT_TRUE(none.empty());
}

TEST(Surf, AWindowSearchWithACapKeepsItsStrongestKeypointsUnchanged) {
  RELAY_REQUIRE_SAMPLE("graf1.png");
  const cv::Mat image = test::load_gray("graf1.png");
  auto surf = Surf::create();
  const cv::Rect roi(217, 141, 301, 237);
  Features all;
  surf->detect_and_compute_in(image, roi, all.keypoints, all.descriptors);
  ASSERT_GT(all.keypoints.size(), 150u);
  Features capped;
  surf->detect_and_compute_in(image, roi, capped.keypoints, capped.descriptors, 150);
  ASSERT_EQ(capped.keypoints.size(), 150u);
  ASSERT_EQ(capped.descriptors.rows, 150);
  std::vector<float> responses;
  for (const cv::KeyPoint& k : all.keypoints) responses.push_back(k.response);
  std::sort(responses.begin(), responses.end(), std::greater<>());
  for (int j = 0; j < 150; ++j) {
    const cv::KeyPoint& k = capped.keypoints[j];
    // Among the strongest (ties at the cut may go either way) ...
    EXPECT_GE(k.response, responses[149]);
    // ... and described exactly as without the cap.
    const auto found = std::find_if(all.keypoints.begin(), all.keypoints.end(),
                                    [&](const cv::KeyPoint& q) { return q.pt == k.pt; });
    ASSERT_NE(found, all.keypoints.end());
    const int i = static_cast<int>(found - all.keypoints.begin());
    EXPECT_EQ(found->angle, k.angle);
    EXPECT_EQ(cv::norm(capped.descriptors.row(j), all.descriptors.row(i), cv::NORM_INF), 0.0);
  }
}

// det(H) of the box-filter Hessian of side `size` centered on pixel (x, y), straight from the
// definition (SurfParams::hessian_threshold: each lobe normalized by its own area), in the
// operation order the detector documents for all of its kernels.
struct ReferenceHessian {
  float det = 0.f;
  float trace = 0.f;
};

ReferenceHessian reference_hessian(const cv::Mat& integral, int x, int y, int size) {
  const int lobe = size / 3;
  const int b = (size - 1) / 2;
  const auto box = [&](int dy, int dx, int rows, int cols) {
    const int y0 = y + dy, x0 = x + dx;
    return integral.at<int>(y0 + rows, x0 + cols) - integral.at<int>(y0, x0 + cols) -
           integral.at<int>(y0 + rows, x0) + integral.at<int>(y0, x0);
  };
  const float inv_area = 1.f / static_cast<float>(lobe * (2 * lobe - 1));
  const float inv_area_xy = 1.f / static_cast<float>(lobe * lobe);
  const int xx =
      box(-lobe + 1, -b, 2 * lobe - 1, size) - 3 * box(-lobe + 1, -lobe / 2, 2 * lobe - 1, lobe);
  const int yy =
      box(-b, -lobe + 1, size, 2 * lobe - 1) - 3 * box(-lobe / 2, -lobe + 1, lobe, 2 * lobe - 1);
  const int xy = box(-lobe, 1, lobe, lobe) + box(1, -lobe, lobe, lobe) -
                 box(-lobe, -lobe, lobe, lobe) - box(1, 1, lobe, lobe);
  const float dxx = static_cast<float>(xx) * inv_area;
  const float dyy = static_cast<float>(yy) * inv_area;
  const float dxy = static_cast<float>(xy) * inv_area_xy;
  return {dxx * dyy - 0.9f * 0.9f * dxy * dxy, dxx + dyy};
}

float reference_det(const cv::Mat& integral, int x, int y, int size) {
  return reference_hessian(integral, x, y, size).det;
}

// Every keypoint is a strict 3x3x3 maximum above the threshold of responses computed from the
// definition, at a sample at most one step from it, in whichever octave it reports. The response
// kernels (AVX2 at every sampling step where the CPU has it, 128-bit or scalar otherwise) and the
// vectorized extremum test must agree with that to the bit.
TEST(Surf, KeypointsAreStrictMaximaOfTheDefinitionsResponsesInEveryOctave) {
  RELAY_REQUIRE_SAMPLE("graf1.png");
  const cv::Mat image = test::load_gray("graf1.png");
  cv::Mat integral;
  cv::integral(image, integral, CV_32S);
  for (const int step0 : {1, 2}) {
    SurfParams p;
    p.initial_sampling_step = step0;
    auto surf = Surf::create(p);
    Features full = run(*surf, image);
    Features window;
    surf->detect_and_compute_in(image, cv::Rect(217, 141, 301, 237), window.keypoints,
                                window.descriptors);
    ASSERT_GT(window.keypoints.size(), 50u);
    std::vector<int> per_octave(p.octaves, 0);
    for (const Features* f : {&full, &window}) {
      for (const cv::KeyPoint& k : f->keypoints) {
        const int o = k.octave;
        ASSERT_GE(o, 0);
        ASSERT_LT(o, p.octaves);
        const int step = step0 << o;
        const auto size_of = [&](int l) { return 3 * ((2 << o) * (l + 1) + 1); };
        // Whether the filter of side `size` centered on sample (r, c) lies inside the image.
        const auto fits = [&](int r, int c, int size) {
          const int reach = (size - 1) / 2;
          return c * step - reach >= 0 && r * step - reach >= 0 && c * step + reach < image.cols &&
                 r * step + reach < image.rows;
        };
        bool found = false;
        const int rc = static_cast<int>(std::lround(k.pt.y / static_cast<float>(step)));
        const int cc = static_cast<int>(std::lround(k.pt.x / static_cast<float>(step)));
        for (int l = 1; l + 1 < p.intervals && !found; ++l) {
          for (int r = rc - 1; r <= rc + 1 && !found; ++r) {
            for (int c = cc - 1; c <= cc + 1 && !found; ++c) {
              // The layer above has the largest filter of the neighbourhood.
              if (!fits(r - 1, c - 1, size_of(l + 1)) || !fits(r + 1, c + 1, size_of(l + 1))) {
                continue;
              }
              if (reference_det(integral, c * step, r * step, size_of(l)) != k.response) continue;
              found = true;
              EXPECT_GT(k.response, p.hessian_threshold);
              // The Laplacian sign is the sign of the trace of the same Hessian.
              const bool dark_blob =
                  reference_hessian(integral, c * step, r * step, size_of(l)).trace > 0.f;
              EXPECT_EQ(k.class_id, dark_blob ? 1 : 0) << "at " << k.pt;
              for (int dl = -1; dl <= 1; ++dl) {
                for (int dr = -1; dr <= 1; ++dr) {
                  for (int dc = -1; dc <= 1; ++dc) {
                    if (dl == 0 && dr == 0 && dc == 0) continue;
                    EXPECT_LT(
                        reference_det(integral, (c + dc) * step, (r + dr) * step, size_of(l + dl)),
                        k.response)
                        << "step " << step0 << " octave " << o << " at " << k.pt;
                  }
                }
              }
            }
          }
        }
        EXPECT_TRUE(found) << "step " << step0 << ": no sample of octave " << o << " near " << k.pt
                           << " has response " << k.response;
        ++per_octave[o];
      }
    }
    for (int o = 0; o < p.octaves; ++o) EXPECT_GT(per_octave[o], 0) << "octave " << o;
  }
}

TEST(Surf, ReusedBuffersGiveIdenticalResultsAcrossCalls) {
  RELAY_REQUIRE_SAMPLE("graf1.png");
  RELAY_REQUIRE_SAMPLE("box.png");
  const cv::Mat big = test::load_gray("graf1.png");
  const cv::Mat small = test::load_gray("box.png");
  auto surf = Surf::create();
  const Features first = run(*surf, small);
  run(*surf, big);  // grows every buffer and leaves other values in them
  Features window;
  surf->detect_and_compute_in(big, cv::Rect(100, 80, 200, 150), window.keypoints,
                              window.descriptors);
  const Features again = run(*surf, small);
  const Features fresh = run(*Surf::create(), small);
  for (const Features* f : {&again, &fresh}) {
    ASSERT_EQ(f->keypoints.size(), first.keypoints.size());
    for (std::size_t i = 0; i < first.keypoints.size(); ++i) {
      EXPECT_TRUE(same_keypoint(f->keypoints[i], first.keypoints[i])) << i;
    }
    EXPECT_EQ(cv::norm(f->descriptors, first.descriptors, cv::NORM_INF), 0.0);
  }
}

TEST(Surf, ConcurrentCallsOnOneObjectAgree) {
  RELAY_REQUIRE_SAMPLE("box_in_scene.png");
  const cv::Mat image = test::load_gray("box_in_scene.png");
  auto surf = Surf::create();
  const Features reference = run(*Surf::create(), image);
  std::vector<Features> results(4);
  std::vector<std::thread> threads;
  for (Features& r : results) {
    threads.emplace_back([&surf, &image, &r] { r = run(*surf, image); });
  }
  for (std::thread& t : threads) t.join();
  for (const Features& r : results) {
    ASSERT_EQ(r.keypoints.size(), reference.keypoints.size());
    EXPECT_EQ(cv::norm(r.descriptors, reference.descriptors, cv::NORM_INF), 0.0);
  }
}

TEST(Surf, DefaultThresholdGivesAbout2000KeypointsOnGraf1At640x480) {
  RELAY_REQUIRE_SAMPLE("graf1.png");
  cv::Mat g1;
  cv::resize(test::load_gray("graf1.png"), g1, cv::Size(640, 480), 0, 0, cv::INTER_AREA);
  std::vector<cv::KeyPoint> kps;
  Surf::create()->detect(g1, kps);
  // The reference SURF's count at its threshold 400 (see SurfParams::hessian_threshold).
  EXPECT_GT(kps.size(), 1700u);
  EXPECT_LT(kps.size(), 2300u);
}

}  // namespace
}  // namespace relay::perception
