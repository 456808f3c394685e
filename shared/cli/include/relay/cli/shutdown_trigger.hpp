#pragma once

#include <boost/asio/io_context.hpp>
#include <boost/asio/signal_set.hpp>
#include <boost/asio/steady_timer.hpp>
#include <functional>
#include <optional>

namespace relay::cli {

// Calls `shutdown` once, on the io_context, at SIGINT/SIGTERM or after `duration_s` (demos and
// tests run daemons for a fixed time). Lives as long as the loop it guards.
class ShutdownTrigger {
 public:
  ShutdownTrigger(boost::asio::io_context& io, std::optional<double> duration_s,
                  std::function<void()> shutdown);

 private:
  void fire();

  boost::asio::signal_set signals_;
  boost::asio::steady_timer deadline_;
  std::function<void()> shutdown_;
  bool fired_ = false;
};

}  // namespace relay::cli
