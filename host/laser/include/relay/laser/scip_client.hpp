#pragma once

#include <boost/asio/io_context.hpp>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "relay/laser/laser_scan.hpp"

namespace relay::laser {

struct ScipClientConfig {
  std::string address = "192.168.0.10";  // the UST-10LX factory address
  std::uint16_t port = 10940;
  std::chrono::milliseconds connect_timeout{2000};
  // Longest wait for any reply block; a scan arrives every 25 ms, so one second means the sensor
  // has stopped talking, not that it is slow.
  std::chrono::milliseconds reply_timeout{1000};
  std::chrono::milliseconds reconnect_initial_backoff{100};
  std::chrono::milliseconds reconnect_max_backoff{2000};
  bool reconnect = true;
  int max_reconnect_attempts = 0;  // consecutive failures before giving up; 0 = never give up
  int start_step = 0;
  int end_step = 1080;
  int cluster = 1;
  int scan_interval = 0;     // scans skipped between two transmitted scans
  bool intensities = false;  // ME/GE instead of MD/GD
};

enum class LaserErrorKind {
  kConnectFailed,   // TCP connect refused or unreachable
  kTimeout,         // connect or reply did not complete in time
  kConnectionLost,  // EOF or socket error while running
  kProtocol,        // bad framing, checksum, echo or payload
  kSensorStatus,    // the sensor answered with an error status
  kBusy,            // a single scan was asked while streaming
  kStopped,         // stop() was called before the operation finished
};

std::string_view to_string(LaserErrorKind kind);

struct LaserError {
  LaserErrorKind kind = LaserErrorKind::kProtocol;
  std::string command;  // the command concerned, without LF, may be empty
  std::string status;   // the sensor's status code for kSensorStatus
  std::string message;  // human-readable, includes the status meaning
};

// Asynchronous SCIP 2.0 client for one Hokuyo UST-10LX, on the caller's io_context and thread:
// every callback runs inside io_context::run(), none of them concurrently.
//
// Streaming: connect -> SCIP2.0 -> VV -> PP -> II -> BM -> MD (or ME) with an unlimited scan
// count; every block is checksum-verified, a block that fails is reported through on_error and
// skipped, a connection that fails is re-established with exponential backoff and streaming
// resumes. stop() sends QT and closes. The io_context must outlive the client.
class ScipClient {
 public:
  using ScanHandler = std::function<void(const LaserScan&)>;
  using ErrorHandler = std::function<void(const LaserError&)>;
  using SingleScanHandler =
      std::function<void(const std::optional<LaserScan>&, const std::optional<LaserError>&)>;

  ScipClient(boost::asio::io_context& io, ScipClientConfig config);
  ~ScipClient();
  ScipClient(const ScipClient&) = delete;
  ScipClient& operator=(const ScipClient&) = delete;

  void start_streaming(ScanHandler on_scan, ErrorHandler on_error);
  // One GD (or GE) scan; connects and handshakes first when not connected. Not while streaming.
  void read_single_scan(SingleScanHandler done);
  // Sends QT (best effort), closes the connection and cancels reconnects. Idempotent.
  void stop();

  // Filled after the first successful handshake.
  const std::optional<SensorInfo>& sensor_info() const;
  // True from start_streaming() until the client stops or gives up reconnecting.
  bool running() const;
  // True while MD/ME data is flowing on the current connection.
  bool streaming() const;
  std::uint64_t connections_established() const;
  std::uint64_t scans_received() const;

 private:
  struct Impl;
  std::shared_ptr<Impl> impl_;
};

}  // namespace relay::laser
