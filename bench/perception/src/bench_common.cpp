#include "bench_common.hpp"

#include <ctime>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <stdexcept>

namespace relay::bench::perception_bench {

double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

double cpu_ms() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) * 1e3 + static_cast<double>(t.tv_nsec) / 1e6;
}

cv::Mat load_gray(const std::string& data_dir, const std::string& name) {
  const std::string path = (std::filesystem::path(data_dir) / name).string();
  cv::Mat img = cv::imread(path, cv::IMREAD_GRAYSCALE);
  if (img.empty()) throw std::runtime_error("cannot read sample image '" + path + "'");
  return img;
}

std::ofstream open_csv(const std::filesystem::path& path, const std::string& header) {
  std::ofstream out(path);
  if (!out) throw std::runtime_error("cannot write '" + path.string() + "'");
  out << header << '\n';
  return out;
}

std::string method_name(int method) {
  switch (method) {
    case cv::RANSAC:
      return "RANSAC";
    case cv::USAC_DEFAULT:
      return "USAC_DEFAULT";
    case cv::USAC_MAGSAC:
      return "USAC_MAGSAC";
    case cv::USAC_ACCURATE:
      return "USAC_ACCURATE";
    default:
      return std::to_string(method);
  }
}

const std::vector<int>& homography_methods() {
  static const std::vector<int> methods{cv::RANSAC, cv::USAC_DEFAULT, cv::USAC_MAGSAC,
                                        cv::USAC_ACCURATE};
  return methods;
}

}  // namespace relay::bench::perception_bench
