#pragma once

// What every part of the perception benchmark shares: clocks, sample images, CSV files, the
// homography methods compared.
#include <chrono>
#include <filesystem>
#include <fstream>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace relay::bench::perception_bench {

using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point t0);
// CPU time of the whole process in ms. The machine is shared: next to wall time it shows what a
// step cost without the time other processes held the core (for 1-thread runs they coincide on an
// idle machine).
double cpu_ms();

// A grayscale sample from the OpenCV data directory; throws std::runtime_error naming the file.
cv::Mat load_gray(const std::string& data_dir, const std::string& name);
// A CSV file with its header line written; throws std::runtime_error when it cannot be created.
std::ofstream open_csv(const std::filesystem::path& path, const std::string& header);

std::string method_name(int method);
// RANSAC, USAC_DEFAULT, USAC_MAGSAC, USAC_ACCURATE.
const std::vector<int>& homography_methods();

}  // namespace relay::bench::perception_bench
