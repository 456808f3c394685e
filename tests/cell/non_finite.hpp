#pragma once

#include <limits>

namespace relay::cell::test {

// The values every refusal test feeds in where a finite number belongs.
inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
inline constexpr double kInf = std::numeric_limits<double>::infinity();

}  // namespace relay::cell::test
