#pragma once

#include <iomanip>
#include <sstream>
#include <string>

namespace relay::dbcli {

// A figure with a fixed number of decimals, as the benchmarks print and write them: locale-free,
// so a CSV read elsewhere parses the same way.
inline std::string fixed(double v, int digits) {
  std::ostringstream o;
  o.imbue(std::locale::classic());
  o << std::fixed << std::setprecision(digits) << v;
  return o.str();
}

}  // namespace relay::dbcli
