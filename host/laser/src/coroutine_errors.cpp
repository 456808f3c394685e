#include "relay/laser/coroutine_errors.hpp"

#include <spdlog/spdlog.h>

#include <stdexcept>

namespace relay::laser {

void LogIfEscaped::operator()(std::exception_ptr escaped) const {
  if (!escaped) return;
  try {
    std::rethrow_exception(escaped);
  } catch (const std::exception& ex) {
    spdlog::error("{}: coroutine ended with an unexpected exception: {}", source_, ex.what());
  }
}

}  // namespace relay::laser
