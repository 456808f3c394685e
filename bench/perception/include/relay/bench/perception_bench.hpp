#pragma once

#include <optional>
#include <string>
#include <vector>

// Perception benchmark: detect+describe times for the grasping paper's Table 1 cases (full
// frame, background-subtracted region, window of attention with every detector capped at the
// tracker's 150 keypoints) with our SURF, OpenCV SIFT and ORB; matching quality on graf1 -> graf3
// against the ground-truth homography (the mobile-robot paper's Table 4) and box ->
// box_in_scene; and frames per second of the whole per-frame pipeline on one core. Prints a
// summary and writes CSV files and PNG bar charts to --out.
namespace relay::bench {

struct PerceptionBenchOptions {
  std::string out = "out/perception-bench";
  int frames = 20;  // timed frames
  int threads = 0;  // for the multi-threaded runs; 0 = all cores
  std::string data = "/usr/share/doc/opencv-doc/examples/data";
  std::string malloc_mode = "keep";  // keep | default: for the caller to apply, see below
};

// The flags after `relay-host bench perception`: --out DIR, --frames N, --threads N, --data DIR,
// --malloc keep|default, --log-level, --help. nullopt after --help (printed); a bad flag or value
// is a cli::UsageError (exit 2).
std::optional<PerceptionBenchOptions> parse_perception_bench_options(
    const std::vector<std::string>& args);

// Runs the benchmark. `allocation` says how the process's allocator was set up (the caller's
// main does it, --malloc): printed and written to every CSV. Throws std::runtime_error when a
// sample image is missing or an output cannot be written.
int run_perception_bench(const PerceptionBenchOptions& options, const std::string& allocation);

}  // namespace relay::bench
