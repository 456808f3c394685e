#pragma once

#include <filesystem>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "relay/report/palette.hpp"

namespace relay::report {

// World metres to image pixels: px = origin + M (x, y), rounded to the nearest pixel. Public so
// that a test can find where a plot drew a point of the world.
class WorldToPixel {
 public:
  // A top view: x to the right, y up, (min_x_m, max_y_m) at the top-left corner.
  static WorldToPixel x_right_y_up(double min_x_m, double max_y_m, double px_per_m);
  // A robot's base frame: x forward pointing up, y left pointing left, the origin at centre_px.
  static WorldToPixel x_up_y_left(cv::Point2d centre_px, double px_per_m);

  cv::Point operator()(double x_m, double y_m) const;
  double px_per_m() const { return px_per_m_; }

 private:
  WorldToPixel(cv::Point2d origin_px, cv::Matx22d m, double px_per_m)
      : origin_px_(origin_px), m_(m), px_per_m_(px_per_m) {}
  cv::Point2d origin_px_;
  cv::Matx22d m_;
  double px_per_m_;
};

// An image on the palette's background with a world-to-pixel mapping: what the path and scan
// plots draw on. Shapes take world metres, text takes pixels.
class PlotCanvas {
 public:
  PlotCanvas(cv::Size size_px, WorldToPixel axes);

  const WorldToPixel& axes() const { return axes_; }
  cv::Mat& image() { return image_; }
  const cv::Mat& image() const { return image_; }
  cv::Point to_px(cv::Point2d p_m) const { return axes_(p_m.x, p_m.y); }

  void line(cv::Point2d from_m, cv::Point2d to_m, const cv::Scalar& colour, int thickness);
  void polygon(const std::vector<cv::Point2d>& corners_m, const cv::Scalar& colour, bool filled,
               int thickness = 1);
  // A radius below one pixel is drawn as one pixel.
  void circle(cv::Point2d centre_m, double radius_m, const cv::Scalar& colour, int thickness);
  void text(const std::string& text, cv::Point origin_px, double scale = 0.5,
            const cv::Scalar& colour = palette::kInk, int thickness = 1);
  // Throws std::runtime_error "cannot write the <what> <file>[: reason]".
  void save(const std::filesystem::path& file, const std::string& what) const;

 private:
  WorldToPixel axes_;
  cv::Mat image_;
};

// A chart's blank image on the palette's background with its title in the top-left corner.
cv::Mat titled_chart(int width_px, int height_px, const std::string& title,
                     cv::Point title_origin = {20, 30});
// Text in the charts' font (Hershey simplex, anti-aliased).
void put_text(cv::Mat& image, const std::string& text, cv::Point origin, double scale = 0.5,
              const cv::Scalar& colour = palette::kInk, int thickness = 1);
int text_width(const std::string& text, double scale = 0.5, int thickness = 1);
// A value as a chart labels it: no decimals from 1000, one from 10, two from 0.1, else 3 digits.
std::string format_value(double value);
// Throws std::runtime_error "cannot write the <what> <file>[: reason]".
void save_png(const cv::Mat& image, const std::filesystem::path& file, const std::string& what);

}  // namespace relay::report
