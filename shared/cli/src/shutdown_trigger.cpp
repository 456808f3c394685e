#include "relay/cli/shutdown_trigger.hpp"

#include <algorithm>
#include <csignal>

namespace relay::cli {

ShutdownTrigger::ShutdownTrigger(boost::asio::io_context& io, std::optional<double> duration_s,
                                 std::function<void()> shutdown)
    : signals_(io, SIGINT, SIGTERM), deadline_(io), shutdown_(std::move(shutdown)) {
  signals_.async_wait([this](const boost::system::error_code& ec, int) {
    if (!ec) fire();
  });
  if (duration_s) {
    deadline_.expires_after(
        std::chrono::milliseconds(static_cast<long>(std::max(0.0, *duration_s) * 1000)));
    deadline_.async_wait([this](const boost::system::error_code& ec) {
      if (!ec) fire();
    });
  }
}

void ShutdownTrigger::fire() {
  if (fired_) return;
  fired_ = true;
  signals_.cancel();
  deadline_.cancel();
  shutdown_();
}

}  // namespace relay::cli
