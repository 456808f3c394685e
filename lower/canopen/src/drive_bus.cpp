#include "relay/canopen/drive_bus.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <boost/asio/post.hpp>
#include <cmath>
#include <set>
#include <stdexcept>
#include <string>

#include "relay/canopen/cob_id.hpp"
#include "relay/canopen/nmt.hpp"

namespace relay::canopen {

class DriveBus::DriveLink final : public can::CanTransport {
 public:
  explicit DriveLink(DriveBus& bus) : bus_(bus) {}
  void open(FrameHandler, ErrorHandler) override {
    throw std::logic_error("DriveBus: the drives do not open the transport");
  }
  void send(const can::CanFrame& frame) override {
    if (bus_.transport_failed_ || bus_.closed_) {
      ++bus_.frames_dropped_;
      return;
    }
    if (holding_) {
      held_.push_back(frame);
      return;
    }
    bus_.transport_.send(frame);
  }
  using can::CanTransport::send;
  void close() override {}
  std::string name() const override { return bus_.transport_.name(); }

  // What the drives send inside `body` is collected and handed to the transport as one batch:
  // the four wheels' new targets leave together.
  template <typename Body>
  void batch(Body&& body) {
    holding_ = true;
    try {
      body();
    } catch (...) {
      holding_ = false;
      held_.clear();
      throw;
    }
    holding_ = false;
    std::vector<can::CanFrame> frames;
    frames.swap(held_);
    if (frames.empty()) return;
    if (bus_.transport_failed_ || bus_.closed_) {
      bus_.frames_dropped_ += frames.size();
      return;
    }
    bus_.transport_.send(std::span<const can::CanFrame>(frames));
  }

 private:
  DriveBus& bus_;
  bool holding_ = false;
  std::vector<can::CanFrame> held_;
};

DriveBus::DriveBus(boost::asio::io_context& io, can::CanTransport& transport, DriveBusConfig config)
    : io_(io),
      transport_(transport),
      config_(std::move(config)),
      link_(std::make_unique<DriveLink>(*this)),
      heartbeat_timer_(io),
      alive_(std::make_shared<int>(0)) {
  if (config_.node_ids.empty()) throw std::invalid_argument("DriveBus: no node ids configured");
  std::set<std::uint8_t> seen;
  for (std::uint8_t node : config_.node_ids) {
    if (!is_valid_node_id(node)) {
      throw std::invalid_argument("DriveBus: node id " + std::to_string(node) +
                                  " is outside 1..127");
    }
    if (!seen.insert(node).second) {
      throw std::invalid_argument("DriveBus: node id " + std::to_string(node) + " appears twice");
    }
  }
  for (std::uint8_t node : config_.inverted_nodes) {
    if (!seen.contains(node)) {
      throw std::invalid_argument("DriveBus: inverted node " + std::to_string(node) +
                                  " is not one of the node ids");
    }
  }
  config_.drive.heartbeat_consumer_node_id = 0;
  if (config_.master_heartbeat_ms != 0) {
    if (!is_valid_node_id(config_.master_node_id) || seen.contains(config_.master_node_id)) {
      throw std::invalid_argument("DriveBus: master node id " +
                                  std::to_string(config_.master_node_id) +
                                  " must be in 1..127 and not one of the drives' node ids");
    }
    if (config_.drive.heartbeat_consumer_timeout_ms <= config_.master_heartbeat_ms) {
      throw std::invalid_argument(
          "DriveBus: heartbeat_consumer_timeout_ms must be longer than master_heartbeat_ms");
    }
    config_.drive.heartbeat_consumer_node_id = config_.master_node_id;
  }
  for (std::uint8_t node : config_.node_ids) {
    DriveConfig drive_config = config_.drive;
    drive_config.invert_direction =
        std::find(config_.inverted_nodes.begin(), config_.inverted_nodes.end(), node) !=
        config_.inverted_nodes.end();
    auto drive = std::make_unique<Cia402Drive>(io_, *link_, node, drive_config);
    drive->set_fault_handler([this](const DriveFault& fault) { on_drive_fault(fault); });
    // The drive's 0x603F error code read after the report: the latched fault gets it too.
    drive->set_fault_update_handler([this](const DriveFault& updated) {
      for (DriveFault& fault : faults_) {
        if (fault.node_id == updated.node_id && fault.kind == updated.kind &&
            fault.at == updated.at) {
          fault = updated;
        }
      }
    });
    drive->set_feedback_handler([this, node](const DriveFeedback& feedback) {
      if (on_feedback_) on_feedback_(node, feedback);
    });
    drives_.push_back(std::move(drive));
  }
}

DriveBus::~DriveBus() {
  stop_heartbeat();
  if (open_) {
    // An owner that forgot stop() must not leave the wheels turning until the drives' own
    // heartbeat supervision reacts. Best effort: a destructor cannot report a failed send.
    try {
      stop();
      transport_.close();
    } catch (const std::exception& e) {
      spdlog::error("drive bus: {}: stop on destruction failed: {}", transport_.name(), e.what());
    }
    open_ = false;
  }
  alive_.reset();
}

void DriveBus::open() {
  transport_.open(
      [this, alive = std::weak_ptr<int>(alive_)](const can::CanFrame& frame) {
        if (!alive.expired()) handle_frame(frame);
      },
      [this, alive = std::weak_ptr<int>(alive_)](const std::error_code& error,
                                                 std::string_view what) {
        if (!alive.expired()) handle_transport_error(error, what);
      });
  open_ = true;
  closed_ = false;
  transport_failed_ = false;
  start_heartbeat();
}

void DriveBus::close() {
  stop_heartbeat();
  if (!open_) return;
  transport_.close();
  closed_ = true;
  open_ = false;
}

void DriveBus::start_heartbeat() {
  if (heartbeat_running_ || config_.master_heartbeat_ms == 0) return;
  heartbeat_running_ = true;
  link_->send(make_heartbeat(config_.master_node_id, NmtState::kOperational));
  heartbeat_timer_.expires_after(std::chrono::milliseconds(config_.master_heartbeat_ms));
  schedule_heartbeat();
}

void DriveBus::stop_heartbeat() {
  heartbeat_running_ = false;
  heartbeat_timer_.cancel();
}

void DriveBus::schedule_heartbeat() {
  heartbeat_timer_.async_wait(
      [this, alive = std::weak_ptr<int>(alive_)](const boost::system::error_code& ec) {
        if (ec || alive.expired() || !heartbeat_running_) return;
        link_->send(make_heartbeat(config_.master_node_id, NmtState::kOperational));
        // From the previous deadline, not from now: late wake-ups do not add up and stretch
        // the period towards the drives' consumer timeout. After a longer stall, no burst.
        const auto period = std::chrono::milliseconds(config_.master_heartbeat_ms);
        auto next = heartbeat_timer_.expiry() + period;
        const auto now = boost::asio::steady_timer::clock_type::now();
        if (next <= now) next = now + period;
        heartbeat_timer_.expires_at(next);
        schedule_heartbeat();
      });
}

void DriveBus::handle_frame(const can::CanFrame& frame) {
  for (const auto& drive : drives_) {
    if (drive->handle_frame(frame)) return;
  }
}

namespace {

// relay::can transports report two kinds of error through one handler: per-frame problems
// (adapter BEL, reply timeout, malformed line, tx queue full) after which the transport stays
// open, and device failures after which it has closed itself. The per-frame codes are the
// std::errc values the transports use for them; everything else counts as a device failure.
bool is_per_frame_error(const std::error_code& error) {
  return error == std::errc::timed_out || error == std::errc::bad_message ||
         error == std::errc::protocol_error || error == std::errc::no_buffer_space;
}

}  // namespace

void DriveBus::handle_transport_error(const std::error_code& error, std::string_view what) {
  if (is_per_frame_error(error)) {
    // A lost frame is covered by the protocol: SDOs are retried, targets are resent by the
    // caller's next cycle, a drive that really went away trips its heartbeat timeout.
    ++transport_warnings_;
    spdlog::warn("drive bus: {}: {} ({})", transport_.name(), what, error.message());
    return;
  }
  // The transport has closed itself: nothing can be sent until it is opened again, and the
  // drives' heartbeat consumers stop the wheels once the master heartbeat is gone.
  transport_failed_ = true;
  stop_heartbeat();
  DriveFault fault;
  fault.kind = DriveFault::Kind::kTransport;
  fault.node_id = 0;
  fault.description = transport_.name() + ": " + std::string(what) +
                      (error ? " (" + error.message() + ")" : std::string());
  fault.at = std::chrono::steady_clock::now();
  on_drive_fault(fault);
}

void DriveBus::on_drive_fault(const DriveFault& fault) {
  faults_.push_back(fault);
  spdlog::error("drive bus: {} -> stopping all drives", fault.description);
  // Stop the healthy drives too: one motor missing turns a Mecanum translation into a spin.
  stop();
  if (on_fault_) on_fault_(fault);
}

void DriveBus::run_on_all(bool reset, Completion done) {
  struct Pending {
    std::size_t remaining;
    std::vector<DriveFault> failures;
    Completion done;
  };
  auto pending = std::make_shared<Pending>(Pending{drives_.size(), {}, std::move(done)});
  auto finish_one = [this, pending,
                     alive = std::weak_ptr<int>(alive_)](const std::optional<DriveFault>& failure) {
    if (failure) pending->failures.push_back(*failure);
    if (--pending->remaining != 0) return;
    if (!alive.expired() && pending->failures.empty()) {
      faults_.clear();
    }
    if (pending->done) pending->done(pending->failures);
  };
  for (const auto& drive : drives_) {
    if (reset) {
      drive->fault_reset(finish_one);
    } else {
      drive->bring_up(finish_one);
    }
  }
}

void DriveBus::bring_up(Completion done) {
  run_on_all(/*reset=*/false, std::move(done));
}

void DriveBus::fault_reset(Completion done) {
  if (!transport_failed_) {
    run_on_all(/*reset=*/true, std::move(done));
    return;
  }
  try {
    transport_.close();
    open_ = false;
    open();
  } catch (const std::exception& e) {
    DriveFault fault;
    fault.kind = DriveFault::Kind::kTransport;
    fault.description = transport_.name() + ": cannot reopen: " + e.what();
    fault.at = std::chrono::steady_clock::now();
    faults_.push_back(fault);
    spdlog::error("drive bus: {}", fault.description);
    // Asio convention: a completion never runs inside the call that started the operation.
    boost::asio::post(io_, [done = std::move(done), fault, alive = std::weak_ptr<int>(alive_)] {
      if (!alive.expired() && done) done({fault});
    });
    return;
  }
  spdlog::info("drive bus: {} reopened, bringing the drives up again", transport_.name());
  run_on_all(/*reset=*/false, std::move(done));
}

bool DriveBus::all_enabled() const {
  return std::all_of(drives_.begin(), drives_.end(),
                     [](const auto& drive) { return drive->phase() == DrivePhase::kEnabled; });
}

bool DriveBus::set_target_rpm(const std::vector<double>& motor_rpm) {
  if (motor_rpm.size() != drives_.size() || fault_latched() || !all_enabled()) return false;
  if (!std::all_of(motor_rpm.begin(), motor_rpm.end(), [](double v) { return std::isfinite(v); })) {
    return false;
  }
  link_->batch([&] {
    for (std::size_t i = 0; i < drives_.size(); ++i) drives_[i]->set_target_rpm(motor_rpm[i]);
  });
  return true;
}

bool DriveBus::set_target_rpm(const std::array<double, 4>& motor_rpm) {
  return set_target_rpm(std::vector<double>(motor_rpm.begin(), motor_rpm.end()));
}

void DriveBus::stop() {
  link_->batch([&] {
    for (const auto& drive : drives_) drive->stop();
  });
}

void DriveBus::quick_stop() {
  link_->batch([&] {
    for (const auto& drive : drives_) drive->quick_stop();
  });
}

std::vector<DriveStatus> DriveBus::status() const {
  std::vector<DriveStatus> result;
  result.reserve(drives_.size());
  for (const auto& drive : drives_) result.push_back(drive->status());
  return result;
}

}  // namespace relay::canopen
