#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "relay/laser/scip_codec.hpp"

namespace relay::sim_laser {

// What VV/PP/II report. Defaults are a UST-10LX's: PP values as the real sensor sends them.
struct SensorIdentity {
  std::string vendor = "Hokuyo Automatic Co., Ltd.";
  std::string product = "UST-10LX";
  std::string firmware = "simulated";
  std::string protocol = "SCIP 2.0";
  std::string serial = "SIM00001";
  std::string model = "UST-10LX";
  int dmin_mm = 20;
  int dmax_mm = 30000;
  int ares = 1440;
  int amin = 0;
  int amax = 1080;
  int afrt = 540;
  int scan_rpm = 2400;
};

// An accepted MD/MS/ME request.
struct StreamRequest {
  std::string command;  // as received, without CR/LF; data echoes derive from it
  relay::laser::ScanEncoding encoding = relay::laser::ScanEncoding::kThreeChar;
  int start_step = 0;
  int end_step = 0;
  int cluster_count = 1;
  int scan_interval = 0;
  int number_of_scans = 0;  // 0 = until QT/RS
};

// The full 1081-step scan, steps AMIN..AMAX, from the world.
using ScanSource = std::function<std::vector<std::uint32_t>()>;

// The sensor's command interpreter with no I/O: one command line in, the reply bytes out, plus
// what the session must do about streaming. Laser state persists across commands.
class ScipResponder {
 public:
  struct Outcome {
    std::string reply;
    std::optional<StreamRequest> start_stream;
    bool stop_stream = false;
  };

  explicit ScipResponder(SensorIdentity identity = {});

  Outcome handle(std::string_view line, std::uint32_t timestamp_ms, const ScanSource& scan);

  // One "99" data block of a stream; `remaining` is the count echoed (scans left after this one).
  std::string stream_block(const StreamRequest& request, int remaining, std::uint32_t timestamp_ms,
                           std::span<const std::uint32_t> full_scan) const;
  // Called by the session when a finite MD has sent its last scan: the sensor turns the laser
  // off after the requested number of scans.
  void stream_finished() { laser_on_ = false; }

  bool laser_on() const { return laser_on_; }
  const SensorIdentity& identity() const { return identity_; }

  // Steps start..end of a full scan merged by `cluster` (the minimum valid value of each group,
  // an error code only when the whole group is errors), as the sensor does.
  std::vector<std::uint32_t> select_steps(std::span<const std::uint32_t> full_scan, int start,
                                          int end, int cluster) const;

 private:
  struct ParsedMeasurement {
    std::string status;  // "00" when valid
    StreamRequest request;
  };
  ParsedMeasurement parse_measurement(std::string_view line) const;
  std::string encode_data(const StreamRequest& request,
                          std::span<const std::uint32_t> full_scan) const;

  SensorIdentity identity_;
  bool laser_on_ = false;
};

}  // namespace relay::sim_laser
