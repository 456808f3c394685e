#pragma once

// Perception benchmark: detect+describe times for the grasping paper's Table 1 cases (full
// frame, background-subtracted region, window of attention) with our SURF, OpenCV SIFT and ORB;
// matching quality on graf1 -> graf3 against the ground-truth homography (the mobile-robot
// paper's Table 4) and box -> box_in_scene; and frames per second of the whole per-frame pipeline
// on one core. Prints a summary and writes CSV files and PNG bar charts to --out.
//
// Flags: --out DIR, --frames N, --threads N (0 = all), --data DIR (OpenCV sample data),
// --log-level trace|debug|info|warn|error, --help. Returns 0 on success, 2 on bad usage, 1 on
// failure.
namespace relay::perception {

int run_perception_bench(int argc, char** argv);

}  // namespace relay::perception
