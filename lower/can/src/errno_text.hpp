#pragma once

#include <string>
#include <system_error>

namespace relay::can {

// The system's words for an errno value, for the one-line errors the transports throw.
inline std::string errno_text(int error) {
  return std::error_code(error, std::system_category()).message();
}

}  // namespace relay::can
