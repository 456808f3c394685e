#include "relay/report/plot_canvas.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

namespace relay::report {

WorldToPixel WorldToPixel::x_right_y_up(double min_x_m, double max_y_m, double px_per_m) {
  return {{-min_x_m * px_per_m, max_y_m * px_per_m}, {px_per_m, 0.0, 0.0, -px_per_m}, px_per_m};
}

WorldToPixel WorldToPixel::x_up_y_left(cv::Point2d centre_px, double px_per_m) {
  return {centre_px, {0.0, -px_per_m, -px_per_m, 0.0}, px_per_m};
}

cv::Point WorldToPixel::operator()(double x_m, double y_m) const {
  const cv::Vec2d p = m_ * cv::Vec2d(x_m, y_m);
  return {static_cast<int>(std::lround(origin_px_.x + p[0])),
          static_cast<int>(std::lround(origin_px_.y + p[1]))};
}

PlotCanvas::PlotCanvas(cv::Size size_px, WorldToPixel axes)
    : axes_(axes), image_(size_px, CV_8UC3, palette::kBackground) {}

void PlotCanvas::line(cv::Point2d from_m, cv::Point2d to_m, const cv::Scalar& colour,
                      int thickness) {
  cv::line(image_, to_px(from_m), to_px(to_m), colour, thickness, cv::LINE_AA);
}

void PlotCanvas::polygon(const std::vector<cv::Point2d>& corners_m, const cv::Scalar& colour,
                         bool filled, int thickness) {
  std::vector<cv::Point> points;
  points.reserve(corners_m.size());
  for (const cv::Point2d& c : corners_m) points.push_back(to_px(c));
  if (filled) {
    cv::fillConvexPoly(image_, points, colour, cv::LINE_AA);
  } else {
    cv::polylines(image_, points, true, colour, thickness, cv::LINE_AA);
  }
}

void PlotCanvas::circle(cv::Point2d centre_m, double radius_m, const cv::Scalar& colour,
                        int thickness) {
  cv::circle(image_, to_px(centre_m),
             std::max(1, static_cast<int>(std::lround(radius_m * axes_.px_per_m()))), colour,
             thickness, cv::LINE_AA);
}

void PlotCanvas::text(const std::string& text, cv::Point origin_px, double scale,
                      const cv::Scalar& colour, int thickness) {
  put_text(image_, text, origin_px, scale, colour, thickness);
}

void PlotCanvas::save(const std::filesystem::path& file, const std::string& what) const {
  save_png(image_, file, what);
}

cv::Mat titled_chart(int width_px, int height_px, const std::string& title,
                     cv::Point title_origin) {
  cv::Mat image(height_px, width_px, CV_8UC3, palette::kBackground);
  put_text(image, title, title_origin, 0.7, palette::kInk, 2);
  return image;
}

void put_text(cv::Mat& image, const std::string& text, cv::Point origin, double scale,
              const cv::Scalar& colour, int thickness) {
  cv::putText(image, text, origin, cv::FONT_HERSHEY_SIMPLEX, scale, colour, thickness, cv::LINE_AA);
}

int text_width(const std::string& text, double scale, int thickness) {
  int baseline = 0;
  return cv::getTextSize(text, cv::FONT_HERSHEY_SIMPLEX, scale, thickness, &baseline).width;
}

std::string format_value(double value) {
  char buf[32];
  const double a = std::fabs(value);
  if (a >= 1000) {
    std::snprintf(buf, sizeof buf, "%.0f", value);
  } else if (a >= 10) {
    std::snprintf(buf, sizeof buf, "%.1f", value);
  } else if (a >= 0.1) {
    std::snprintf(buf, sizeof buf, "%.2f", value);
  } else {
    std::snprintf(buf, sizeof buf, "%.3g", value);
  }
  return buf;
}

void save_png(const cv::Mat& image, const std::filesystem::path& file, const std::string& what) {
  const std::string name = what.empty() ? file.string() : "the " + what + " " + file.string();
  bool written = false;
  try {
    written = cv::imwrite(file.string(), image);
  } catch (const cv::Exception& e) {
    throw std::runtime_error("cannot write " + name + ": " + e.what());
  }
  if (!written) throw std::runtime_error("cannot write " + name);
}

}  // namespace relay::report
