#include "relay/report/palette.hpp"

#include <vector>

namespace relay::report::palette {

const cv::Scalar& series(std::size_t index) {
  static const std::vector<cv::Scalar> colours{kAccent,         {14, 127, 255},  {44, 160, 44},
                                               {40, 39, 214},   {189, 103, 148}, {75, 86, 140},
                                               {194, 119, 227}, {127, 127, 127}};
  return colours[index % colours.size()];
}

}  // namespace relay::report::palette
