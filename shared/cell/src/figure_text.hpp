#pragma once

#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

namespace relay::cell::detail {

// Six significant digits: enough to see why a figure was refused, short enough for one line.
inline std::string figure(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.6g", value);
  return text;
}

// The configuration check the cell's types share: `owner` names the type ("ArmParams.",
// "PixelScale: ") so the one-line error says where the value came from.
inline void require_positive(double value, const std::string& owner, const char* name) {
  if (!std::isfinite(value) || value <= 0.0) {
    throw std::invalid_argument(owner + name + " must be finite and > 0, got " + figure(value));
  }
}

}  // namespace relay::cell::detail
