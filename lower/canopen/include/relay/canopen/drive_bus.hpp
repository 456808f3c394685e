#pragma once

#include <array>
#include <boost/asio/io_context.hpp>
#include <boost/asio/steady_timer.hpp>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <vector>

#include "relay/can/can_transport.hpp"
#include "relay/canopen/cia402_drive.hpp"
#include "relay/canopen/drive_config.hpp"
#include "relay/canopen/drive_status.hpp"

namespace relay::canopen {

struct DriveBusConfig {
  // CANopen node ids in motor order: node_ids[i] drives motor i + 1 of the Mecanum table.
  std::vector<std::uint8_t> node_ids{1, 2, 3, 4};
  // Nodes whose motors are mounted mirrored: DriveConfig::invert_direction is set for them.
  std::vector<std::uint8_t> inverted_nodes;
  DriveConfig drive;

  // Master heartbeat producer: COB-ID 0x700 + master_node_id, one byte 0x05 (operational),
  // every master_heartbeat_ms from open() to close(). Each drive is configured (0x1016:01) to
  // consume it with DriveConfig::heartbeat_consumer_timeout_ms, so the drives brake to a stop
  // by themselves when this process dies without sending stop (crash, kill -9, cable pulled).
  // 127 is the node id left to the master by convention here: drives must not use it.
  // master_heartbeat_ms = 0 turns both the producer and the drives' consumer off.
  std::uint8_t master_node_id = 0x7F;
  std::uint16_t master_heartbeat_ms = 100;
};

// The drives of the platform on one CAN bus. Owns one Cia402Drive per node, routes received
// frames to them and applies the system-level safety rule: a fault on any drive (EMCY, fault
// state, lost heartbeat, failed bring-up) or on the transport stops every drive and latches;
// targets are refused until fault_reset() succeeds. Single-threaded on the io_context.
class DriveBus {
 public:
  using Completion = std::function<void(const std::vector<DriveFault>& failures)>;
  using FaultHandler = std::function<void(const DriveFault&)>;
  using FeedbackHandler = std::function<void(std::uint8_t node_id, const DriveFeedback&)>;

  // Throws std::invalid_argument for an empty, duplicate or out-of-range node id list, an
  // inverted node that is not in node_ids, a DriveConfig that Cia402Drive rejects, and (with
  // the master heartbeat on) a master node id outside 1..127 or used by a drive, or a consumer
  // timeout not longer than master_heartbeat_ms.
  DriveBus(boost::asio::io_context& io, can::CanTransport& transport, DriveBusConfig config = {});
  // Still open: stop() (zero velocity) first, best effort, then close().
  ~DriveBus();
  DriveBus(const DriveBus&) = delete;
  DriveBus& operator=(const DriveBus&) = delete;

  void set_fault_handler(FaultHandler handler) { on_fault_ = std::move(handler); }
  void set_feedback_handler(FeedbackHandler handler) { on_feedback_ = std::move(handler); }

  // Opens the transport with this bus as its receiver (throws what the transport throws) and
  // starts the master heartbeat.
  void open();
  // Stops the master heartbeat and closes the transport. Sends no stop: a caller that wants
  // the wheels stopped calls stop() first; otherwise the drives' heartbeat consumer stops them.
  void close();
  bool is_open() const { return open_; }
  // Also usable by an owner that opened the transport itself and forwards frames.
  void handle_frame(const can::CanFrame& frame);
  // A device failure (port or socket gone) latches a kTransport fault and stops all drives;
  // a per-frame problem (timed_out, bad_message, protocol_error, no_buffer_space) is logged
  // and counted only, because the protocol supervision already covers a lost frame.
  void handle_transport_error(const std::error_code& error, std::string_view what);
  std::uint64_t transport_warnings() const { return transport_warnings_; }
  // After a device failure the transport has closed itself; whatever the drives' timers still
  // want to send (SDO retries, stops) is dropped and counted here until the next open(). The
  // same after close().
  bool transport_failed() const { return transport_failed_; }
  std::uint64_t frames_dropped() const { return frames_dropped_; }

  // The master heartbeat on its own, for an owner that opened the transport itself. Starting
  // sends one heartbeat at once; both are idempotent; no-ops when master_heartbeat_ms is 0.
  void start_heartbeat();
  void stop_heartbeat();
  bool heartbeat_running() const { return heartbeat_running_; }

  // Brings every drive up in parallel; done receives the failures (empty on success).
  void bring_up(Completion done);
  // Clears faults on every drive that has one and re-enables it; clears the latch when all
  // drives end up enabled. done receives the failures (empty on success). After a transport
  // failure it first reopens the transport (a re-plugged adapter) and brings every drive up
  // from the start; a transport that cannot be opened is the failure.
  void fault_reset(Completion done);

  // One target per drive, in node_ids order. Returns false (and sends nothing) unless every
  // drive is enabled, no fault is latched, the size matches and all values are finite.
  bool set_target_rpm(const std::vector<double>& motor_rpm);
  bool set_target_rpm(const std::array<double, 4>& motor_rpm);
  // Zero velocity on every drive, operation stays enabled.
  void stop();
  // Controlword quick stop on every drive; targets are refused until fault_reset().
  void quick_stop();

  std::size_t size() const { return drives_.size(); }
  const Cia402Drive& drive(std::size_t index) const { return *drives_.at(index); }
  std::vector<DriveStatus> status() const;
  // Faults since the last successful fault_reset(), oldest first.
  const std::vector<DriveFault>& faults() const { return faults_; }
  bool fault_latched() const { return !faults_.empty(); }
  bool all_enabled() const;

 private:
  void on_drive_fault(const DriveFault& fault);
  void run_on_all(bool reset, Completion done);
  void schedule_heartbeat();

  // The drives' view of the transport: sends pass through while the transport works.
  class DriveLink;

  boost::asio::io_context& io_;
  can::CanTransport& transport_;
  DriveBusConfig config_;
  std::unique_ptr<DriveLink> link_;
  std::vector<std::unique_ptr<Cia402Drive>> drives_;
  std::vector<DriveFault> faults_;
  bool open_ = false;
  std::uint64_t transport_warnings_ = 0;
  bool transport_failed_ = false;
  bool closed_ = false;  // by close(); an owner-opened transport is never closed here
  std::uint64_t frames_dropped_ = 0;
  boost::asio::steady_timer heartbeat_timer_;
  bool heartbeat_running_ = false;
  std::shared_ptr<int> alive_;
  FaultHandler on_fault_;
  FeedbackHandler on_feedback_;
};

}  // namespace relay::canopen
