// DriveBus (CANopen master) against the drive simulator over an in-memory CAN bus.
#include "relay/canopen/drive_bus.hpp"

#include <gtest/gtest.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <optional>
#include <utility>
#include <vector>

#include "can_frames.hpp"
#include "loopback_transport.hpp"
#include "relay/canopen/cob_id.hpp"
#include "relay/canopen/sdo.hpp"
#include "relay/sim_drive/drive_simulator.hpp"
#include "run_until.hpp"

namespace relay::canopen {
namespace {

using relay::test::data_frame;
using relay::test::run_until;
using sim_drive::DriveSimulator;
using sim_drive::DriveSimulatorConfig;

DriveConfig fast_drive_config() {
  DriveConfig config;
  config.heartbeat_producer_ms = 20;
  // Supervision timeouts long beside the 20 ms heartbeats, so a test process the machine
  // stalls for a moment is not taken for a dead node; tests that want them to fire wait for it.
  config.heartbeat_timeout = std::chrono::milliseconds(400);
  config.tpdo1_event_timer_ms = 20;
  config.sdo_timeout = std::chrono::milliseconds(100);
  config.state_timeout = std::chrono::milliseconds(300);
  config.profile_acceleration_rpm_per_s = 50000.0;
  config.profile_deceleration_rpm_per_s = 50000.0;
  config.heartbeat_consumer_timeout_ms = 600;
  return config;
}

DriveBusConfig fast_bus_config() {
  DriveBusConfig config;
  config.drive = fast_drive_config();
  config.master_heartbeat_ms = 20;
  return config;
}

// Constructs (and destroys) a DriveBus with the default configuration as edited.
template <typename Edit>
void construct_bus(Edit edit) {
  boost::asio::io_context io;
  relay::test::LoopbackBus loop(io);
  DriveBusConfig config;
  edit(config);
  DriveBus bus(io, loop.master(), config);
}

// Index in the bus log of the first frame the master sent with this COB-ID, or the log size.
std::size_t first_sent_by_master(
    const relay::test::LoopbackBus& loop, std::uint32_t id,
    const std::function<bool(const can::CanFrame&)>& match = [](const can::CanFrame&) {
      return true;
    }) {
  const auto& log = loop.log();
  for (std::size_t i = 0; i < log.size(); ++i) {
    if (log[i].from_master && log[i].frame.id == id && match(log[i].frame)) return i;
  }
  return log.size();
}

class DriveBusTest : public ::testing::Test {
 protected:
  void SetUp() override {
    spdlog::set_level(spdlog::level::warn);
    DriveSimulatorConfig sim_config;
    sim_config.tick_period = std::chrono::milliseconds(2);
    sim_config.drive.heartbeat_ms = 20;
    simulator_.emplace(io_, sim_config);
    simulator_->attach(loop_.devices());
    simulator_->start();
    bus_.emplace(io_, loop_.master(), fast_bus_config());
    bus_->set_fault_handler([this](const DriveFault& fault) { reported_.push_back(fault); });
    bus_->open();
  }

  std::vector<DriveFault> bring_up() {
    std::optional<std::vector<DriveFault>> result;
    bus_->bring_up([&result](const std::vector<DriveFault>& failures) { result = failures; });
    EXPECT_TRUE(run_until(io_, [&] { return result.has_value(); })) << "bring-up never finished";
    return result.value_or(std::vector<DriveFault>{});
  }

  std::vector<DriveFault> fault_reset() {
    std::optional<std::vector<DriveFault>> result;
    bus_->fault_reset([&result](const std::vector<DriveFault>& failures) { result = failures; });
    EXPECT_TRUE(run_until(io_, [&] { return result.has_value(); })) << "fault reset never finished";
    return result.value_or(std::vector<DriveFault>{});
  }

  bool feedback_near(std::size_t index, double rpm) const {
    const auto& feedback = bus_->drive(index).feedback();
    return feedback && std::abs(feedback->actual_rpm - rpm) < 1.0;
  }

  void drive_at(const std::array<double, 4>& rpm) {
    ASSERT_TRUE(bus_->set_target_rpm(rpm));
    ASSERT_TRUE(run_until(io_, [&] {
      for (std::size_t i = 0; i < 4; ++i) {
        if (!feedback_near(i, rpm[i])) return false;
      }
      return true;
    })) << "drives never reached their targets";
  }

  // Frames on the bus with this COB-ID since the log was last cleared, from the master or not.
  std::size_t frames_on_bus(std::uint32_t id, bool from_master) const {
    return static_cast<std::size_t>(
        std::count_if(loop_.log().begin(), loop_.log().end(), [&](const auto& record) {
          return record.from_master == from_master && record.frame.id == id;
        }));
  }

  // Runs until every drive has sent `beats` more heartbeats of its own: the event that shows the
  // master had that long to send something (or to stop sending), counted on the bus instead of
  // slept, so a loaded machine makes the test slower, never wrong.
  void run_for_drive_heartbeats(std::size_t beats) {
    std::vector<std::pair<std::uint8_t, std::size_t>> until;
    for (std::uint8_t node : simulator_->node_ids()) {
      until.emplace_back(node, frames_on_bus(cob::kHeartbeat + node, false) + beats);
    }
    ASSERT_TRUE(run_until(io_, [&] {
      return std::all_of(until.begin(), until.end(), [&](const auto& node_until) {
        return frames_on_bus(cob::kHeartbeat + node_until.first, false) >= node_until.second;
      });
    })) << "the drives stopped sending heartbeats";
  }

  boost::asio::io_context io_;
  relay::test::LoopbackBus loop_{io_};
  std::optional<DriveSimulator> simulator_;
  std::optional<DriveBus> bus_;
  std::vector<DriveFault> reported_;
};

TEST_F(DriveBusTest, TheFourTargetsAndTheFourStopsEachLeaveAsOneBatch) {
  const auto failures = bring_up();
  ASSERT_TRUE(failures.empty()) << failures.front().description;
  loop_.clear_log();
  ASSERT_TRUE(bus_->set_target_rpm(std::array<double, 4>{100.0, -100.0, 100.0, -100.0}));
  // One batch of four RPDOs, in node order, nothing sent on its own in between.
  ASSERT_EQ(loop_.master_batches(), std::vector<std::size_t>{4});
  ASSERT_EQ(loop_.log().size(), 4u);
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_TRUE(loop_.log()[i].from_master);
    EXPECT_EQ(loop_.log()[i].frame.id, cob::kRpdo1 + simulator_->node_ids()[i]) << i;
  }
  loop_.clear_log();
  bus_->stop();
  EXPECT_EQ(loop_.master_batches(), std::vector<std::size_t>{4});
  EXPECT_EQ(loop_.log().size(), 4u);
}

TEST_F(DriveBusTest, BringUpConfiguresAndEnablesEveryDrive) {
  const auto failures = bring_up();
  ASSERT_TRUE(failures.empty()) << failures.front().description;
  EXPECT_TRUE(bus_->all_enabled());
  EXPECT_FALSE(bus_->fault_latched());
  for (std::uint8_t node : simulator_->node_ids()) {
    const auto& drive = simulator_->drive(node);
    EXPECT_EQ(drive.nmt_state(), NmtState::kOperational) << int(node);
    EXPECT_EQ(drive.state(), Cia402State::kOperationEnabled) << int(node);
    EXPECT_EQ(drive.mode_of_operation(), kModeProfileVelocity);
    EXPECT_EQ(drive.heartbeat_ms(), fast_drive_config().heartbeat_producer_ms);
    EXPECT_EQ(drive.rpdo1_mapping(), rpdo1_mapping());
    EXPECT_EQ(drive.tpdo1_mapping(), tpdo1_mapping());
  }
  for (const DriveStatus& status : bus_->status()) {
    EXPECT_EQ(status.phase, DrivePhase::kEnabled);
    EXPECT_EQ(status.nmt_state, NmtState::kOperational);
    ASSERT_TRUE(status.feedback.has_value());
    EXPECT_EQ(status.feedback->state, Cia402State::kOperationEnabled);
  }
  // The enable sequence went out in CiA 402 order on node 1's RPDO1.
  std::vector<std::uint16_t> controlwords;
  for (const auto& frame : loop_.sent_by_master(cob::kRpdo1 + 1)) {
    const auto pdo = parse_rpdo1(frame);
    ASSERT_TRUE(pdo.has_value());
    if (controlwords.empty() || controlwords.back() != pdo->controlword) {
      controlwords.push_back(pdo->controlword);
    }
  }
  EXPECT_EQ(controlwords,
            (std::vector<std::uint16_t>{0x0000, controlword::kFaultReset, controlword::kShutdown,
                                        controlword::kSwitchOn, controlword::kEnableOperation}));
}

TEST_F(DriveBusTest, TargetsReachTheDrivesAndFeedbackReturns) {
  ASSERT_TRUE(bring_up().empty());
  const std::array<double, 4> rpm{120.0, -240.0, 360.0, -480.0};
  drive_at(rpm);
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(simulator_->drive(simulator_->node_ids()[i]).target_velocity(),
              static_cast<std::int32_t>(rpm[i]));
  }
  const auto actual = simulator_->actual_rpm();
  for (std::size_t i = 0; i < 4; ++i) EXPECT_NEAR(actual[i], rpm[i], 1.0);

  bus_->stop();
  ASSERT_TRUE(run_until(io_, [&] {
    return feedback_near(0, 0) && feedback_near(1, 0) && feedback_near(2, 0) && feedback_near(3, 0);
  }));
  EXPECT_TRUE(bus_->all_enabled());  // stop keeps operation enabled
}

TEST_F(DriveBusTest, RejectsBadTargets) {
  ASSERT_TRUE(bring_up().empty());
  loop_.clear_log();
  EXPECT_FALSE(bus_->set_target_rpm(std::vector<double>{1.0, 2.0, 3.0}));
  EXPECT_FALSE(bus_->set_target_rpm(
      std::array<double, 4>{1.0, std::numeric_limits<double>::quiet_NaN(), 3.0, 4.0}));
  EXPECT_FALSE(bus_->set_target_rpm(
      std::array<double, 4>{1.0, 2.0, std::numeric_limits<double>::infinity(), 4.0}));
  EXPECT_TRUE(loop_.sent_by_master(cob::kRpdo1 + 1).empty());
}

TEST_F(DriveBusTest, TargetsRefusedBeforeBringUp) {
  EXPECT_FALSE(bus_->set_target_rpm(std::array<double, 4>{1.0, 2.0, 3.0, 4.0}));
}

TEST_F(DriveBusTest, EmcyOnOneDriveStopsAllAndIsReported) {
  ASSERT_TRUE(bring_up().empty());
  drive_at({300.0, 300.0, 300.0, 300.0});
  simulator_->inject_emcy(2, 0x2310);
  ASSERT_TRUE(run_until(io_, [&] { return !reported_.empty(); }));
  const DriveFault& fault = reported_.front();
  EXPECT_EQ(fault.kind, DriveFault::Kind::kEmcy);
  EXPECT_EQ(fault.node_id, 2);
  EXPECT_EQ(fault.error_code, 0x2310);
  EXPECT_NE(fault.description.find("continuous over-current"), std::string::npos)
      << fault.description;
  EXPECT_TRUE(bus_->fault_latched());
  EXPECT_EQ(bus_->drive(1).phase(), DrivePhase::kFault);

  // Every drive comes to rest, the healthy ones by a commanded zero target.
  ASSERT_TRUE(run_until(io_, [&] {
    for (double rpm : simulator_->actual_rpm()) {
      if (std::abs(rpm) > 0.5) return false;
    }
    return true;
  }));
  for (std::uint8_t node : {1, 3, 4}) {
    EXPECT_EQ(simulator_->drive(node).target_velocity(), 0) << int(node);
    EXPECT_EQ(simulator_->drive(node).state(), Cia402State::kOperationEnabled) << int(node);
  }
  EXPECT_EQ(simulator_->drive(2).state(), Cia402State::kFault);
  EXPECT_FALSE(bus_->set_target_rpm(std::array<double, 4>{100.0, 100.0, 100.0, 100.0}));
}

TEST_F(DriveBusTest, FaultResetRecoversFromEmcy) {
  ASSERT_TRUE(bring_up().empty());
  simulator_->inject_emcy(3, 0x3210);
  ASSERT_TRUE(run_until(io_, [&] { return bus_->fault_latched(); }));
  ASSERT_TRUE(run_until(io_, [&] { return simulator_->drive(3).state() == Cia402State::kFault; }));

  const auto failures = fault_reset();
  ASSERT_TRUE(failures.empty()) << failures.front().description;
  EXPECT_FALSE(bus_->fault_latched());
  EXPECT_TRUE(bus_->all_enabled());
  EXPECT_EQ(simulator_->drive(3).state(), Cia402State::kOperationEnabled);
  // The reset edge went out: 0x80 after a controlword with bit 7 clear.
  const auto frames = loop_.sent_by_master(cob::kRpdo1 + 3);
  bool saw_edge = false;
  for (std::size_t i = 1; i < frames.size(); ++i) {
    const auto before = parse_rpdo1(frames[i - 1]);
    const auto now = parse_rpdo1(frames[i]);
    if (before && now && (before->controlword & 0x80) == 0 && now->controlword == 0x80) {
      saw_edge = true;
    }
  }
  EXPECT_TRUE(saw_edge);
  drive_at({50.0, 60.0, 70.0, 80.0});
}

TEST_F(DriveBusTest, SilentDriveIsAHeartbeatFaultThatStopsAll) {
  ASSERT_TRUE(bring_up().empty());
  drive_at({200.0, 200.0, 200.0, 200.0});
  simulator_->set_silent(4, true);
  ASSERT_TRUE(run_until(io_, [&] { return !reported_.empty(); }));
  EXPECT_EQ(reported_.front().kind, DriveFault::Kind::kHeartbeatTimeout);
  EXPECT_EQ(reported_.front().node_id, 4);
  ASSERT_TRUE(run_until(
      io_, [&] { return feedback_near(0, 0) && feedback_near(1, 0) && feedback_near(2, 0); }));
  EXPECT_FALSE(bus_->set_target_rpm(std::array<double, 4>{1.0, 1.0, 1.0, 1.0}));

  // A drive that stays silent cannot be reset...
  auto failures = fault_reset();
  ASSERT_EQ(failures.size(), 1u);
  EXPECT_EQ(failures.front().node_id, 4);
  EXPECT_TRUE(bus_->fault_latched());
  // ...one that talks again is brought up from the start.
  simulator_->set_silent(4, false);
  failures = fault_reset();
  ASSERT_TRUE(failures.empty()) << failures.front().description;
  EXPECT_FALSE(bus_->fault_latched());
  drive_at({10.0, 20.0, 30.0, 40.0});
}

TEST_F(DriveBusTest, SdoAbortDuringBringUpFailsThatDriveAndStopsTheRest) {
  simulator_->inject_sdo_abort(2, od::kModesOfOperation, 0, sdo_abort::kInvalidValue);
  const auto failures = bring_up();
  ASSERT_EQ(failures.size(), 1u);
  EXPECT_EQ(failures.front().kind, DriveFault::Kind::kBringUpFailed);
  EXPECT_EQ(failures.front().node_id, 2);
  EXPECT_EQ(failures.front().abort_code, sdo_abort::kInvalidValue);
  EXPECT_NE(failures.front().description.find("0x6060:00"), std::string::npos)
      << failures.front().description;
  EXPECT_NE(failures.front().description.find("invalid value"), std::string::npos);
  EXPECT_EQ(bus_->drive(1).phase(), DrivePhase::kFailed);
  EXPECT_TRUE(bus_->fault_latched());
  EXPECT_FALSE(bus_->set_target_rpm(std::array<double, 4>{1.0, 1.0, 1.0, 1.0}));
  EXPECT_NE(simulator_->drive(2).state(), Cia402State::kOperationEnabled);

  simulator_->drive(2).clear_sdo_aborts();
  const auto retry = fault_reset();
  ASSERT_TRUE(retry.empty()) << retry.front().description;
  EXPECT_TRUE(bus_->all_enabled());
}

TEST_F(DriveBusTest, BringUpClearsAFaultLeftFromBefore) {
  simulator_->inject_emcy(1, 0x7121);
  ASSERT_TRUE(run_until(io_, [&] { return simulator_->drive(1).state() == Cia402State::kFault; }));
  const auto failures = bring_up();
  ASSERT_TRUE(failures.empty()) << failures.front().description;
  EXPECT_TRUE(bus_->all_enabled());
  EXPECT_EQ(simulator_->drive(1).state(), Cia402State::kOperationEnabled);
}

TEST_F(DriveBusTest, EnableWorksWithoutTpdoEventTimer) {
  // Only state changes produce TPDO1 now; a step whose state is already reached is
  // confirmed by the statusword read that goes with it.
  DriveBusConfig config = fast_bus_config();
  config.drive.tpdo1_event_timer_ms = 0;
  bus_.reset();
  bus_.emplace(io_, loop_.master(), config);
  bus_->open();
  ASSERT_TRUE(bring_up().empty());
  ASSERT_TRUE(fault_reset().empty());  // nothing to reset: completes at once
  EXPECT_TRUE(bus_->all_enabled());
  drive_at({11.0, 22.0, 33.0, 44.0});
}

TEST_F(DriveBusTest, MissingDriveFailsBringUpWithClearReason) {
  DriveBusConfig config = fast_bus_config();
  config.node_ids = {1, 2, 3, 4, 9};  // node 9 is not on the bus
  config.drive.state_retries = 1;
  bus_.reset();
  bus_.emplace(io_, loop_.master(), config);
  loop_.master().close();
  bus_->open();
  const auto failures = bring_up();
  ASSERT_EQ(failures.size(), 1u);
  EXPECT_EQ(failures.front().node_id, 9);
  EXPECT_NE(failures.front().description.find("boot-up"), std::string::npos)
      << failures.front().description;
}

TEST_F(DriveBusTest, QuickStopHoldsUntilFaultReset) {
  ASSERT_TRUE(bring_up().empty());
  drive_at({400.0, 400.0, 400.0, 400.0});
  bus_->quick_stop();
  ASSERT_TRUE(run_until(io_, [&] {
    for (std::uint8_t node : simulator_->node_ids()) {
      if (simulator_->drive(node).state() != Cia402State::kQuickStopActive ||
          std::abs(simulator_->drive(node).actual_rpm()) > 0.5) {
        return false;
      }
    }
    return true;
  }));
  EXPECT_FALSE(bus_->set_target_rpm(std::array<double, 4>{1.0, 1.0, 1.0, 1.0}));
  ASSERT_TRUE(fault_reset().empty());
  EXPECT_TRUE(bus_->all_enabled());
  drive_at({-30.0, -30.0, -30.0, -30.0});
}

TEST_F(DriveBusTest, DriveRebootWhileEnabledIsAFault) {
  ASSERT_TRUE(bring_up().empty());
  simulator_->receive(make_nmt(NmtCommand::kResetNode, 1));  // as if node 1 lost power
  ASSERT_TRUE(run_until(io_, [&] { return !reported_.empty(); }));
  EXPECT_EQ(reported_.front().kind, DriveFault::Kind::kNmtState);
  EXPECT_EQ(reported_.front().node_id, 1);
  ASSERT_TRUE(fault_reset().empty());
  EXPECT_TRUE(bus_->all_enabled());
}

TEST_F(DriveBusTest, TransportErrorLatchesAFault) {
  ASSERT_TRUE(bring_up().empty());
  loop_.master().fail(std::make_error_code(std::errc::io_error), "adapter unplugged");
  ASSERT_EQ(reported_.size(), 1u);
  EXPECT_EQ(reported_.front().kind, DriveFault::Kind::kTransport);
  EXPECT_NE(reported_.front().description.find("adapter unplugged"), std::string::npos);
  EXPECT_FALSE(bus_->set_target_rpm(std::array<double, 4>{1.0, 1.0, 1.0, 1.0}));
}

TEST_F(DriveBusTest, UnpluggedAdapterStopsAllSendingAndFaultResetReopensIt) {
  ASSERT_TRUE(bring_up().empty());
  drive_at({100.0, 100.0, 100.0, 100.0});
  loop_.master().unplug("serial port read failed: End of file");
  ASSERT_EQ(reported_.size(), 1u);
  EXPECT_EQ(reported_.front().kind, DriveFault::Kind::kTransport);
  EXPECT_TRUE(bus_->transport_failed());
  EXPECT_FALSE(bus_->heartbeat_running());
  loop_.clear_log();
  // The drives' timers go on (heartbeat supervision of the drives, which now see no master):
  // nothing may be sent, and nothing may throw. The drives notice the silent master and stop
  // by themselves.
  ASSERT_TRUE(run_until(io_, [&] {
    for (std::uint8_t node : simulator_->node_ids()) {
      if (simulator_->drive(node).state() != Cia402State::kFault) return false;
    }
    return true;
  }));
  run_for_drive_heartbeats(10);  // more of the drives' own timers
  for (const auto& record : loop_.log()) EXPECT_FALSE(record.from_master);
  EXPECT_FALSE(bus_->set_target_rpm(std::array<double, 4>{1.0, 1.0, 1.0, 1.0}));

  // Still unplugged: the reset says so and changes nothing.
  loop_.master().refuse_open(true);
  auto failures = fault_reset();
  ASSERT_EQ(failures.size(), 1u);
  EXPECT_EQ(failures.front().kind, DriveFault::Kind::kTransport);
  EXPECT_NE(failures.front().description.find("no such device"), std::string::npos)
      << failures.front().description;
  EXPECT_TRUE(bus_->fault_latched());
  // Plugged in again: reopened, brought up from the start, driving.
  loop_.master().refuse_open(false);
  failures = fault_reset();
  ASSERT_TRUE(failures.empty()) << failures.front().description;
  EXPECT_FALSE(bus_->transport_failed());
  EXPECT_FALSE(bus_->fault_latched());
  EXPECT_TRUE(bus_->heartbeat_running());
  drive_at({30.0, 30.0, 30.0, 30.0});
}

TEST_F(DriveBusTest, PerFrameTransportErrorIsOnlyCounted) {
  ASSERT_TRUE(bring_up().empty());
  loop_.master().fail(std::make_error_code(std::errc::protocol_error), "adapter BEL for t2016...");
  loop_.master().fail(std::make_error_code(std::errc::timed_out), "no reply to t2016...");
  EXPECT_TRUE(reported_.empty());
  EXPECT_FALSE(bus_->fault_latched());
  EXPECT_EQ(bus_->transport_warnings(), 2u);
  EXPECT_TRUE(bus_->set_target_rpm(std::array<double, 4>{1.0, 1.0, 1.0, 1.0}));
}

TEST_F(DriveBusTest, InvertedNodesGetTheOppositeDriveVelocity) {
  DriveBusConfig config = fast_bus_config();
  config.inverted_nodes = {2, 4};
  bus_.reset();
  bus_.emplace(io_, loop_.master(), config);
  bus_->open();
  ASSERT_TRUE(bring_up().empty());
  drive_at({100.0, 100.0, 100.0, 100.0});  // feedback is in our convention again
  EXPECT_EQ(simulator_->drive(1).target_velocity(), 100);
  EXPECT_EQ(simulator_->drive(2).target_velocity(), -100);
  EXPECT_EQ(simulator_->drive(3).target_velocity(), 100);
  EXPECT_EQ(simulator_->drive(4).target_velocity(), -100);
}

// ---- Master heartbeat and the drives' supervision of it ------------------------------------

TEST_F(DriveBusTest, MasterHeartbeatRunsFromOpenAndDrivesConsumeIt) {
  ASSERT_TRUE(bring_up().empty());
  const std::uint8_t master = fast_bus_config().master_node_id;
  ASSERT_EQ(master, 0x7F);
  // Heartbeat of node 127, one byte "operational".
  const auto beats = loop_.sent_by_master(cob::kHeartbeat + master);
  ASSERT_FALSE(beats.empty());
  for (const auto& beat : beats) EXPECT_EQ(beat, data_frame(0x77F, {0x05}));

  for (std::uint8_t node : simulator_->node_ids()) {
    // 0x1016:01 = producer node 0x7F in bits 16-23, 600 ms (0x0258) in bits 0-15: expedited
    // download of 4 bytes (0x23), index little-endian, then the value little-endian.
    const can::CanFrame consumer_write =
        data_frame(cob::kSdoRx + node, {0x23, 0x16, 0x10, 0x01, 0x58, 0x02, 0x7F, 0x00});
    const std::size_t write_at = first_sent_by_master(
        loop_, cob::kSdoRx + node, [&](const can::CanFrame& f) { return f == consumer_write; });
    ASSERT_LT(write_at, loop_.log().size()) << "no 0x1016:01 write to node " << int(node);
    EXPECT_EQ(simulator_->drive(node).consumer_heartbeat_entry(), 0x007F0258u);
    // Supervision is in place before the drive is started and enabled, and the master
    // heartbeat was already running then.
    const std::size_t start_at = first_sent_by_master(
        loop_, cob::kNmt,
        [&](const can::CanFrame& f) { return f == make_nmt(NmtCommand::kStart, node); });
    const std::size_t enable_at =
        first_sent_by_master(loop_, cob::kRpdo1 + node, [](const can::CanFrame& f) {
          const auto pdo = parse_rpdo1(f);
          return pdo && pdo->controlword == controlword::kEnableOperation;
        });
    EXPECT_LT(write_at, start_at) << int(node);
    EXPECT_LT(start_at, enable_at) << int(node);
    EXPECT_LT(first_sent_by_master(loop_, cob::kHeartbeat + master), enable_at);
    EXPECT_EQ(simulator_->drive(node).heartbeat_events(), 0u);
  }
  EXPECT_TRUE(bus_->heartbeat_running());
  // Drives keep running while the master's heartbeat keeps coming: for more of its beats than
  // fit in their consumer timeout (600 ms of 20 ms beats), counted on the bus, not slept.
  drive_at({100.0, 100.0, 100.0, 100.0});
  const std::size_t beats_per_timeout = 600 / 20;
  const std::size_t beats_until =
      frames_on_bus(cob::kHeartbeat + master, true) + beats_per_timeout + beats_per_timeout / 2;
  ASSERT_TRUE(run_until(io_, [&] {
    return frames_on_bus(cob::kHeartbeat + master, true) >= beats_until;
  })) << "the master's heartbeat stopped";
  EXPECT_TRUE(bus_->all_enabled());
  EXPECT_FALSE(bus_->fault_latched());
  for (std::uint8_t node : simulator_->node_ids()) {
    EXPECT_EQ(simulator_->drive(node).state(), Cia402State::kOperationEnabled) << int(node);
  }
}

TEST_F(DriveBusTest, DrivesBrakeToStandstillWhenTheMasterDiesWithoutStop) {
  ASSERT_TRUE(bring_up().empty());
  drive_at({300.0, -300.0, 300.0, -300.0});
  // The daemon is killed: nothing more leaves the master, in particular no stop. close()
  // first, so that the destructor has nothing left to send.
  bus_->close();
  EXPECT_FALSE(bus_->heartbeat_running());
  bus_.reset();
  loop_.clear_log();

  ASSERT_TRUE(run_until(io_, [&] {
    for (std::uint8_t node : simulator_->node_ids()) {
      const auto& drive = simulator_->drive(node);
      if (drive.state() != Cia402State::kFault || drive.actual_rpm() != 0.0) return false;
    }
    return true;
  })) << "the drives did not stop by themselves";
  for (const auto& record : loop_.log()) EXPECT_FALSE(record.from_master);
  for (std::uint8_t node : simulator_->node_ids()) {
    const auto& drive = simulator_->drive(node);
    EXPECT_EQ(drive.heartbeat_events(), 1u) << int(node);
    EXPECT_EQ(drive.target_velocity(), node % 2 == 1 ? 300 : -300) << "no stop was sent";
    // EMCY 0x8130 (heartbeat error), error register 0x11 (generic + communication).
    std::size_t emcys = 0;
    for (const auto& record : loop_.log()) {
      if (record.frame.id == cob::kEmcy + node) {
        EXPECT_EQ(record.frame, data_frame(cob::kEmcy + node, {0x30, 0x81, 0x11, 0, 0, 0, 0, 0}));
        ++emcys;
      }
    }
    EXPECT_EQ(emcys, 1u) << int(node);
  }
}

TEST_F(DriveBusTest, DrivesFaultedByMasterLossComeBackWithTheNextBringUp) {
  ASSERT_TRUE(bring_up().empty());
  drive_at({50.0, 50.0, 50.0, 50.0});
  bus_->stop_heartbeat();  // the io thread of the master stalls: frames, but no heartbeat
  ASSERT_TRUE(run_until(io_, [&] { return bus_->fault_latched(); }));
  EXPECT_EQ(reported_.front().kind, DriveFault::Kind::kEmcy);
  EXPECT_EQ(reported_.front().error_code, 0x8130);
  ASSERT_TRUE(run_until(io_, [&] {
    for (double rpm : simulator_->actual_rpm()) {
      if (rpm != 0.0) return false;
    }
    return true;
  }));
  // A restarted daemon: open() starts the heartbeat again, bring-up clears the fault.
  bus_->close();
  bus_->open();
  EXPECT_TRUE(bus_->heartbeat_running());
  ASSERT_TRUE(bring_up().empty());
  drive_at({20.0, 20.0, 20.0, 20.0});
}

TEST_F(DriveBusTest, EmcySentBeforeTheResetDoesNotFailTheBringUp) {
  // The EMCY is on the bus ahead of the NMT reset, as when every drive reports the same
  // fault at once and the bring-up that follows starts before all of them were read. The
  // power-on boot-ups are read first, so only the reset's boot-up can end the wait.
  ASSERT_TRUE(run_until(io_, [&] {
    for (const DriveStatus& status : bus_->status()) {
      if (!status.nmt_state) return false;
    }
    return true;
  }));
  simulator_->inject_emcy(2, 0x2310);
  const auto failures = bring_up();
  ASSERT_TRUE(failures.empty()) << failures.front().description;
  EXPECT_TRUE(bus_->all_enabled());
  EXPECT_FALSE(bus_->fault_latched());
  EXPECT_EQ(simulator_->drive(2).state(), Cia402State::kOperationEnabled);
  EXPECT_TRUE(reported_.empty());
}

TEST_F(DriveBusTest, EmcyAfterTheBootUpFailsTheBringUp) {
  std::optional<std::vector<DriveFault>> result;
  bus_->bring_up([&result](const std::vector<DriveFault>& failures) { result = failures; });
  // Node 2 has booted and is being configured: its first SDO write is on the bus.
  ASSERT_TRUE(run_until(
      io_, [&] { return first_sent_by_master(loop_, cob::kSdoRx + 2) < loop_.log().size(); }));
  ASSERT_FALSE(result.has_value());
  simulator_->inject_emcy(2, 0x2310);
  ASSERT_TRUE(run_until(io_, [&] { return result.has_value(); }));
  ASSERT_EQ(result->size(), 1u);
  EXPECT_EQ(result->front().node_id, 2);
  EXPECT_EQ(result->front().kind, DriveFault::Kind::kEmcy);
  EXPECT_EQ(result->front().error_code, 0x2310);
  EXPECT_TRUE(bus_->fault_latched());
}

TEST_F(DriveBusTest, DestructorOfAnOpenBusSendsZeroVelocity) {
  ASSERT_TRUE(bring_up().empty());
  drive_at({200.0, 200.0, 200.0, 200.0});
  loop_.clear_log();
  bus_.reset();
  for (std::uint8_t node : simulator_->node_ids()) {
    // RPDO1: controlword 0x000F (enable operation) and target velocity 0, little-endian.
    const auto frames = loop_.sent_by_master(cob::kRpdo1 + node);
    ASSERT_EQ(frames.size(), 1u) << int(node);
    EXPECT_EQ(frames[0], data_frame(cob::kRpdo1 + node, {0x0F, 0x00, 0x00, 0x00, 0x00, 0x00}));
  }
  EXPECT_FALSE(loop_.master().is_open());
  ASSERT_TRUE(run_until(io_, [&] {
    for (double rpm : simulator_->actual_rpm()) {
      if (std::abs(rpm) > 0.5) return false;
    }
    return true;
  }));
}

TEST_F(DriveBusTest, NoHeartbeatAfterClose) {
  ASSERT_TRUE(bring_up().empty());
  bus_->close();
  loop_.clear_log();
  run_for_drive_heartbeats(5);  // five master periods (20 ms each) for a heartbeat to slip out
  EXPECT_TRUE(loop_.sent_by_master(cob::kHeartbeat + 0x7F).empty());
}

TEST(DriveBusConfigTest, MasterHeartbeatOffConfiguresNoConsumer) {
  spdlog::set_level(spdlog::level::warn);
  boost::asio::io_context io;
  relay::test::LoopbackBus loop(io);
  DriveSimulatorConfig sim_config;
  sim_config.tick_period = std::chrono::milliseconds(2);
  DriveSimulator simulator(io, sim_config);
  simulator.attach(loop.devices());
  simulator.start();
  DriveBusConfig config = fast_bus_config();
  config.master_heartbeat_ms = 0;
  DriveBus bus(io, loop.master(), config);
  bus.open();
  EXPECT_FALSE(bus.heartbeat_running());
  std::optional<std::vector<DriveFault>> result;
  bus.bring_up([&result](const std::vector<DriveFault>& failures) { result = failures; });
  ASSERT_TRUE(run_until(io, [&] { return result.has_value(); }));
  EXPECT_TRUE(result->empty());
  for (const auto& record : loop.log()) {
    EXPECT_NE(record.frame.id, cob::kHeartbeat + 0x7F);
    if (const auto request = parse_sdo_request(record.frame)) {
      EXPECT_NE(request->index, od::kConsumerHeartbeatTime);
    }
  }
}

TEST(DriveBusConfigTest, BadMasterHeartbeatSettingsAreRejected) {
  const auto make = [](auto edit) { construct_bus(edit); };
  EXPECT_THROW(make([](DriveBusConfig& c) { c.master_node_id = 3; }), std::invalid_argument);
  EXPECT_THROW(make([](DriveBusConfig& c) { c.master_node_id = 0; }), std::invalid_argument);
  EXPECT_THROW(make([](DriveBusConfig& c) { c.master_node_id = 128; }), std::invalid_argument);
  EXPECT_THROW(make([](DriveBusConfig& c) {
                 c.drive.heartbeat_consumer_timeout_ms = c.master_heartbeat_ms;
               }),
               std::invalid_argument);
  // With the master heartbeat off, its settings do not matter.
  EXPECT_NO_THROW(make([](DriveBusConfig& c) {
    c.master_heartbeat_ms = 0;
    c.master_node_id = 3;
  }));
  EXPECT_NO_THROW(make([](DriveBusConfig& c) { c.master_node_id = 100; }));
  // A Cia402Drive on its own: the producer it consumes must be another, valid node.
  boost::asio::io_context io;
  relay::test::LoopbackBus loop(io);
  DriveConfig drive_config;
  drive_config.heartbeat_consumer_node_id = 1;
  EXPECT_THROW(Cia402Drive(io, loop.master(), 1, drive_config), std::invalid_argument);
  drive_config.heartbeat_consumer_node_id = 200;
  EXPECT_THROW(Cia402Drive(io, loop.master(), 1, drive_config), std::invalid_argument);
  drive_config.heartbeat_consumer_node_id = 0x7F;
  drive_config.heartbeat_consumer_timeout_ms = 0;
  EXPECT_THROW(Cia402Drive(io, loop.master(), 1, drive_config), std::invalid_argument);
}

// A node that boots but never answers SDO: the client retries exactly sdo_retries times,
// aborts each timed-out transfer (0x05040000) and fails with a timeout. Through the asio
// wrapper on the wall clock; sdo_client_test and cia402_state_machine_test check the same on a
// fake clock to the millisecond.
TEST(Cia402DriveTest, SdoTimeoutRetriesThenFails) {
  spdlog::set_level(spdlog::level::off);
  boost::asio::io_context io;
  relay::test::LoopbackBus loop(io);
  loop.devices().open(
      [&loop](const can::CanFrame& frame) {
        if (const auto nmt = parse_nmt(frame);
            nmt && nmt->command == NmtCommand::kResetCommunication) {
          loop.devices().send(relay::test::frames::boot_up(1));
        }
      },
      nullptr);
  DriveConfig config = fast_drive_config();
  config.sdo_timeout = std::chrono::milliseconds(20);
  config.sdo_retries = 2;
  Cia402Drive drive(io, loop.master(), 1, config);
  loop.master().open([&drive](const can::CanFrame& frame) { drive.handle_frame(frame); }, nullptr);
  std::optional<std::optional<DriveFault>> result;
  drive.bring_up([&result](const std::optional<DriveFault>& failure) { result = failure; });
  ASSERT_TRUE(run_until(io, [&] { return result.has_value(); }));
  ASSERT_TRUE(result->has_value());
  EXPECT_EQ((*result)->abort_code, sdo_abort::kTimeout);
  EXPECT_NE((*result)->description.find("3 attempt(s)"), std::string::npos)
      << (*result)->description;
  const auto traffic = relay::test::sdo_client_traffic(loop.sent_by_master(cob::kSdoRx + 1), 1);
  EXPECT_EQ(traffic.malformed, 0u);
  ASSERT_EQ(traffic.requests.size(), std::size_t(1 + config.sdo_retries));
  ASSERT_EQ(traffic.aborts.size(), std::size_t(1 + config.sdo_retries));
  for (const auto& request : traffic.requests) {
    EXPECT_EQ(request.index, od::kRpdo1Communication);  // the first configuration write
  }
  for (const auto& abort : traffic.aborts) EXPECT_EQ(abort.abort_code, sdo_abort::kTimeout);
  EXPECT_EQ(drive.phase(), DrivePhase::kFailed);
}

TEST(DriveBusConfigTest, InvalidDriveConfigIsRejected) {
  const auto make = [](auto edit) { construct_bus(edit); };
  EXPECT_THROW(make([](DriveBusConfig& c) { c.inverted_nodes = {5}; }), std::invalid_argument);
  EXPECT_THROW(make([](DriveBusConfig& c) { c.drive.sdo_retries = -1; }), std::invalid_argument);
  EXPECT_THROW(make([](DriveBusConfig& c) { c.drive.sdo_timeout = std::chrono::milliseconds(0); }),
               std::invalid_argument);
  EXPECT_THROW(make([](DriveBusConfig& c) {
                 c.drive.profile_acceleration_rpm_per_s = std::numeric_limits<double>::quiet_NaN();
               }),
               std::invalid_argument);
  EXPECT_THROW(make([](DriveBusConfig& c) {
                 c.drive.heartbeat_timeout =
                     std::chrono::milliseconds(c.drive.heartbeat_producer_ms);
               }),
               std::invalid_argument);
  EXPECT_NO_THROW(make([](DriveBusConfig& c) { c.inverted_nodes = {2, 4}; }));
}

TEST(DriveBusConfigTest, InvalidNodeListsAreRejected) {
  boost::asio::io_context io;
  relay::test::LoopbackBus loop(io);
  DriveBusConfig config;
  config.node_ids = {};
  EXPECT_THROW(DriveBus(io, loop.master(), config), std::invalid_argument);
  config.node_ids = {1, 1};
  EXPECT_THROW(DriveBus(io, loop.master(), config), std::invalid_argument);
  config.node_ids = {0};
  EXPECT_THROW(DriveBus(io, loop.master(), config), std::invalid_argument);
  config.node_ids = {128};
  EXPECT_THROW(DriveBus(io, loop.master(), config), std::invalid_argument);
  config.node_ids = {1};
  config.drive.velocity_units_per_rpm = 0.0;
  EXPECT_THROW(DriveBus(io, loop.master(), config), std::invalid_argument);
}

}  // namespace
}  // namespace relay::canopen
