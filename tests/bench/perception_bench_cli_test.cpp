// relay-host bench perception, run as a user runs it: a short run (--frames 2) on opencv-doc's
// sample images in a fresh working directory. What it must claim about the window of attention
// (every detector under the same keypoint budget) is checked in the printed table, the CSV and
// the targets; where it writes by default, and how it refuses a bad command line.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "command_outcome.hpp"
#include "sample_data.hpp"

namespace {

namespace fs = std::filesystem;

// The window case as the bench names it: the tracker's budget, RecognizerConfig's 150.
const std::string kWindowCase = "window (150 kp each)";

using relay::test::Outcome;
using relay::test::slurp;

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

// Splits one CSV line, honouring double quotes (the bench quotes text that may hold commas).
std::vector<std::string> csv_fields(const std::string& line) {
  std::vector<std::string> fields(1);
  bool quoted = false;
  for (char c : line) {
    if (c == '"') {
      quoted = !quoted;
    } else if (c == ',' && !quoted) {
      fields.emplace_back();
    } else {
      fields.back() += c;
    }
  }
  return fields;
}

// Rows of a CSV file as header name -> value.
std::vector<std::map<std::string, std::string>> read_csv(const fs::path& file) {
  const std::vector<std::string> lines = lines_of(slurp(file));
  std::vector<std::map<std::string, std::string>> rows;
  if (lines.empty()) return rows;
  const std::vector<std::string> header = csv_fields(lines[0]);
  for (std::size_t i = 1; i < lines.size(); ++i) {
    const std::vector<std::string> fields = csv_fields(lines[i]);
    std::map<std::string, std::string> row;
    for (std::size_t k = 0; k < header.size() && k < fields.size(); ++k) row[header[k]] = fields[k];
    rows.push_back(row);
  }
  return rows;
}

class PerceptionBenchCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("bench_perception_cli_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_ / "cwd");
  }
  void TearDown() override { fs::remove_all(dir_); }

  // Runs relay-host in dir_/cwd.
  Outcome run(const std::string& args) const {
    return relay::test::run_shell("cd '" + (dir_ / "cwd").string() + "' && " +
                                      std::string(RELAY_HOST_EXE) + " bench perception " + args,
                                  dir_);
  }
  fs::path dir_;
};

TEST_F(PerceptionBenchCli, AShortRunLabelsTheWindowCaseEverywhereAndWritesUnderOut) {
  for (const char* name : {"box.png", "box_in_scene.png", "graf1.png", "graf3.png", "H1to3p.xml"}) {
    RELAY_REQUIRE_SAMPLE(name);
  }
  const Outcome o =
      run(std::string("--frames 2 --log-level warn --data ") + RELAY_OPENCV_SAMPLES_DIR);
  ASSERT_EQ(o.exit_code, 0) << o.err;

  // The default output folder, relative to the working directory.
  const fs::path out = dir_ / "cwd" / "out" / "perception-bench";
  for (const char* file : {"detect_describe.csv", "detect_describe_ms.png", "matching_graf.csv",
                           "matching_wrong_share.png", "recognition_box.csv", "pipeline.csv",
                           "pipeline_fps.png", "pipeline_overlay.png", "targets.csv"}) {
    EXPECT_TRUE(fs::is_regular_file(out / file)) << file;
  }
  EXPECT_FALSE(fs::exists(dir_ / "cwd" / "perception-bench"));
  for (const char* png :
       {"detect_describe_ms.png", "matching_wrong_share.png", "pipeline_fps.png"}) {
    EXPECT_FALSE(cv::imread((out / png).string()).empty()) << png;
  }

  // Printed table: a window row per detector and thread count, and the budget explained.
  const std::vector<std::string> detectors{"SURF (ours)", "SIFT (OpenCV)", "ORB (OpenCV)"};
  int window_rows = 0;
  for (const std::string& line : lines_of(o.out)) {
    for (const std::string& d : detectors) {
      if (line.rfind(d, 0) == 0 && line.find(kWindowCase) != std::string::npos) ++window_rows;
    }
    // No table row names a bare "window" case.
    if (line.rfind("SURF (ours) ", 0) == 0 || line.rfind("SIFT (OpenCV) ", 0) == 0 ||
        line.rfind("ORB (OpenCV) ", 0) == 0) {
      const auto at = line.find(" window");
      if (at != std::string::npos) {
        EXPECT_NE(line.find(kWindowCase), std::string::npos) << line;
      }
    }
  }
  EXPECT_EQ(window_rows, 6) << o.out;  // 3 detectors, 1 thread and all threads
  EXPECT_NE(o.out.find(kWindowCase + ": every detector keeps its 150 strongest keypoints"),
            std::string::npos)
      << o.out;
  EXPECT_NE(o.out.find("SIFT and ORB (nfeatures=150)"), std::string::npos) << o.out;

  // CSV: the window case under its labelled name, and every detector held to the budget.
  const auto timings = read_csv(out / "detect_describe.csv");
  std::map<std::string, int> window_by_detector;
  for (const auto& row : timings) {
    EXPECT_NE(row.at("case"), "window");
    if (row.at("case") != kWindowCase) continue;
    ++window_by_detector[row.at("detector")];
    const double keypoints = std::stod(row.at("median_keypoints"));
    EXPECT_GT(keypoints, 0.0) << row.at("detector");
    EXPECT_LE(keypoints, 150.0) << row.at("detector") << " describes more than the budget";
  }
  for (const std::string& d : detectors) EXPECT_EQ(window_by_detector[d], 2) << d;

  // Targets: the window target names the budget, printed and in targets.csv.
  const std::string window_target = "SURF " + kWindowCase + " 1T ms";
  EXPECT_NE(o.out.find(window_target), std::string::npos) << o.out;
  const auto targets = read_csv(out / "targets.csv");
  const bool listed = std::any_of(targets.begin(), targets.end(), [&](const auto& row) {
    return row.at("target") == window_target;
  });
  EXPECT_TRUE(listed) << slurp(out / "targets.csv");
  for (const auto& row : targets) {
    if (row.at("target").find("window") != std::string::npos) {
      EXPECT_NE(row.at("target").find(kWindowCase), std::string::npos) << row.at("target");
    }
  }
}

TEST_F(PerceptionBenchCli, BadCommandLinesExitTwoWithOneLine) {
  for (const std::string& args :
       {std::string("--bogus"), std::string("--frames 0"), std::string("--frames many"),
        std::string("--threads -1"), std::string("--malloc never"), std::string("--log-level loud"),
        std::string("extra")}) {
    const Outcome o = run(args);
    EXPECT_EQ(o.exit_code, 2) << args << "\n" << o.err;
    EXPECT_EQ(o.err.rfind("relay-host: error: ", 0), 0u) << args << "\n" << o.err;
    EXPECT_EQ(std::count(o.err.begin(), o.err.end(), '\n'), 1) << args << "\n" << o.err;
    EXPECT_FALSE(fs::exists(dir_ / "cwd" / "out")) << args;
  }
}

TEST_F(PerceptionBenchCli, HelpListsTheFlagsAndExitsZero) {
  const Outcome o = run("--help");
  EXPECT_EQ(o.exit_code, 0) << o.err;
  for (const char* flag : {"--out", "--frames", "--threads", "--data", "--malloc", "--log-level"}) {
    EXPECT_NE(o.out.find(flag), std::string::npos) << flag << "\n" << o.out;
  }
  EXPECT_NE(o.out.find("out/perception-bench"), std::string::npos) << o.out;
  EXPECT_FALSE(fs::exists(dir_ / "cwd" / "out"));
}

}  // namespace
