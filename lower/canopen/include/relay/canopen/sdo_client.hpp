#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>

#include "relay/canopen/sdo.hpp"
#include "relay/canopen/service_time.hpp"

namespace relay::canopen {

// One expedited SDO upload or download.
struct SdoTransfer {
  enum class Kind : std::uint8_t { kDownload, kUpload };
  Kind kind = Kind::kUpload;
  std::uint16_t index = 0;
  std::uint8_t subindex = 0;
  std::uint32_t value = 0;      // downloads only
  std::uint8_t size_bytes = 4;  // downloads only, 1..4
  // false: the client sends the request once and waits without a deadline of its own (no
  // retry, no abort); for a caller that supervises the answer by other means and re-sends.
  bool supervised = true;
};

struct SdoOutcome {
  enum class Status : std::uint8_t {
    kDone,       // download acknowledged, or upload value in value/size_bytes
    kAborted,    // the server aborted the transfer: abort_code
    kTimedOut,   // no answer after `attempts` requests, each abandoned with abort 0x05040000
    kSegmented,  // the server answered with a segmented upload; aborted with 0x05040001
  };
  Status status = Status::kDone;
  std::uint32_t value = 0;
  std::uint8_t size_bytes = 0;
  std::uint32_t abort_code = 0;  // kAborted: the server's; kTimedOut: 0x05040000
  int attempts = 1;
};

// The client end of a node's SDO channel (CiA 301 expedited transfers, COB-IDs 0x600/0x580 +
// node): one transfer at a time, each request answered within `timeout` or sent again up to
// `retries` more times, a transfer the client gives up on aborted towards the server first.
// No timer, no clock: see service_time.hpp.
class SdoClient {
 public:
  using Completion = std::function<void(const SdoOutcome&)>;

  SdoClient(std::uint8_t node_id, SendFrame send, std::chrono::milliseconds timeout, int retries);

  std::uint8_t node_id() const { return node_id_; }

  // Sends the request. Refused (false, nothing sent) while another transfer is pending: the
  // channel carries one at a time. `done` runs once, from handle_response() or tick(), unless
  // the transfer is cancelled. `what` names the transfer in logs.
  bool start(const SdoTransfer& transfer, SteadyTime now, Completion done, std::string what = {});
  // Forgets the pending transfer: nothing is sent and its completion never runs; a late
  // answer to it is then unsolicited.
  void cancel();
  bool busy() const { return pending_.has_value(); }
  const std::optional<SdoTransfer>& pending() const { return pending_; }

  // A server response of this node. Returns true when it answered the pending transfer (same
  // index and sub-index) and was consumed; false for an unsolicited or mismatching response,
  // which the caller may look at itself.
  bool handle_response(const SdoResponse& response, SteadyTime now);
  // Retries or fails the pending transfer once its answer is overdue.
  void tick(SteadyTime now);
  // When tick() next has something to do; nullopt while idle or unsupervised.
  std::optional<SteadyTime> deadline() const { return deadline_; }

 private:
  void send_request(SteadyTime now);
  void complete(const SdoOutcome& outcome);

  std::uint8_t node_id_;
  SendFrame send_;
  std::chrono::milliseconds timeout_;
  int retries_;

  std::optional<SdoTransfer> pending_;
  std::string what_;
  Completion done_;
  int attempts_ = 0;  // retries made so far
  std::optional<SteadyTime> deadline_;
};

}  // namespace relay::canopen
