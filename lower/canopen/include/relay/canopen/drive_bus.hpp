#pragma once

#include <array>
#include <boost/asio/io_context.hpp>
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
  // inverted node that is not in node_ids, or a DriveConfig that Cia402Drive rejects.
  DriveBus(boost::asio::io_context& io, can::CanTransport& transport, DriveBusConfig config = {});
  ~DriveBus();
  DriveBus(const DriveBus&) = delete;
  DriveBus& operator=(const DriveBus&) = delete;

  void set_fault_handler(FaultHandler handler) { on_fault_ = std::move(handler); }
  void set_feedback_handler(FeedbackHandler handler) { on_feedback_ = std::move(handler); }

  // Opens the transport with this bus as its receiver (throws what the transport throws).
  void open();
  void close();
  bool is_open() const { return open_; }
  // Also usable by an owner that opened the transport itself and forwards frames.
  void handle_frame(const can::CanFrame& frame);
  // A device failure (port or socket gone) latches a kTransport fault and stops all drives;
  // a per-frame problem (timed_out, bad_message, protocol_error, no_buffer_space) is logged
  // and counted only, because the protocol supervision already covers a lost frame.
  void handle_transport_error(const std::error_code& error, std::string_view what);
  std::uint64_t transport_warnings() const { return transport_warnings_; }

  // Brings every drive up in parallel; done receives the failures (empty on success).
  void bring_up(Completion done);
  // Clears faults on every drive that has one and re-enables it; clears the latch when all
  // drives end up enabled. done receives the failures (empty on success).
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

  boost::asio::io_context& io_;
  can::CanTransport& transport_;
  DriveBusConfig config_;
  std::vector<std::unique_ptr<Cia402Drive>> drives_;
  std::vector<DriveFault> faults_;
  bool open_ = false;
  std::uint64_t transport_warnings_ = 0;
  std::shared_ptr<int> alive_;
  FaultHandler on_fault_;
  FeedbackHandler on_feedback_;
};

}  // namespace relay::canopen
