#pragma once

#include <exception>
#include <string>
#include <utility>

namespace relay::laser {

// The completion handler for boost::asio::co_spawn of a coroutine that handles its own failures:
// an exception that still escapes it is a bug, and is logged with `source` ("laser",
// "sim-laser") rather than lost. The client and the simulator share it so both say it alike.
class LogIfEscaped {
 public:
  explicit LogIfEscaped(std::string source) : source_(std::move(source)) {}
  void operator()(std::exception_ptr escaped) const;

 private:
  std::string source_;
};

}  // namespace relay::laser
