// Cia402StateMachine against the simulated drive, both on one fake clock: the bring-up, the
// enable sequence and the supervision to the millisecond, with no sleeping and no io_context.
#include "relay/canopen/cia402_state_machine.hpp"

#include <gtest/gtest.h>
#include <spdlog/spdlog.h>

#include <cmath>
#include <deque>
#include <functional>
#include <optional>
#include <vector>

#include "can_frames.hpp"
#include "relay/canopen/cia402.hpp"
#include "relay/canopen/cob_id.hpp"
#include "relay/sim_drive/simulated_drive.hpp"

namespace relay::canopen {
namespace {

namespace frames = relay::test::frames;
using std::chrono::milliseconds;

constexpr std::uint8_t kDriveNode = 2;

DriveConfig test_config() {
  DriveConfig config;
  config.heartbeat_producer_ms = 20;
  config.heartbeat_timeout = milliseconds(60);
  config.tpdo1_event_timer_ms = 20;
  config.sdo_timeout = milliseconds(100);
  config.state_timeout = milliseconds(300);
  return config;
}

// The master's state machine and a simulated drive on one bus and one fake clock. Frames are
// delivered in order, each side's after the other's, until the bus is quiet.
class Bench {
 public:
  explicit Bench(DriveConfig config = test_config())
      : drive_(
            kDriveNode, [this](const can::CanFrame& f) { to_master_.push_back(f); }, sim_config()),
        machine_(kDriveNode, config, [this](const can::CanFrame& f) {
          sent_.push_back(f);
          to_drive_.push_back(f);
        }) {
    machine_.set_fault_handler([this](const DriveFault& fault) { faults_.push_back(fault); });
    drive_.power_on(now_);
    pump();
  }

  static sim_drive::SimulatedDriveConfig sim_config() {
    sim_drive::SimulatedDriveConfig config;
    config.heartbeat_ms = 20;
    return config;
  }

  void pump() {
    while (!to_master_.empty() || !to_drive_.empty()) {
      while (!to_master_.empty()) {
        const can::CanFrame frame = to_master_.front();
        to_master_.pop_front();
        if (!drop_ || !drop_(frame)) machine_.handle_frame(frame, now_);
      }
      while (!to_drive_.empty()) {
        const can::CanFrame frame = to_drive_.front();
        to_drive_.pop_front();
        if (drive_connected_) drive_.receive(frame, now_);
      }
    }
  }
  void advance(milliseconds duration) {
    const SteadyTime end = now_ + duration;
    while (now_ < end) {
      now_ += milliseconds(1);
      drive_.tick(now_);
      pump();
      machine_.tick(now_);
      pump();
    }
  }
  bool advance_until(const std::function<bool()>& done, milliseconds limit = milliseconds(10000)) {
    const SteadyTime end = now_ + limit;
    while (!done()) {
      if (now_ >= end) return false;
      advance(milliseconds(1));
    }
    return true;
  }

  // Start a bring-up / fault reset whose outcome lands in result_.
  void start_bring_up() {
    result_.reset();
    machine_.bring_up(now_, [this](const std::optional<DriveFault>& f) { result_ = f; });
  }
  void start_fault_reset() {
    result_.reset();
    machine_.fault_reset(now_, [this](const std::optional<DriveFault>& f) { result_ = f; });
  }
  // Runs the bus until the sequence started last completes; its failure or nullopt.
  std::optional<DriveFault> finish() {
    pump();
    EXPECT_TRUE(advance_until([&] { return result_.has_value(); })) << "sequence never finished";
    return result_.value_or(std::nullopt);
  }
  std::optional<DriveFault> bring_up() {
    start_bring_up();
    return finish();
  }
  std::optional<DriveFault> fault_reset() {
    start_fault_reset();
    return finish();
  }

  std::vector<std::uint16_t> controlwords_sent() const {
    std::vector<std::uint16_t> words;
    for (const auto& frame : sent_) {
      if (frame.id != cob::kRpdo1 + kDriveNode) continue;
      const auto pdo = parse_rpdo1(frame);
      EXPECT_TRUE(pdo.has_value());
      if (pdo && (words.empty() || words.back() != pdo->controlword)) {
        words.push_back(pdo->controlword);
      }
    }
    return words;
  }

  SteadyTime now_ = SteadyTime{} + std::chrono::hours(1);
  std::deque<can::CanFrame> to_master_;
  std::deque<can::CanFrame> to_drive_;
  std::vector<can::CanFrame> sent_;
  std::vector<DriveFault> faults_;
  std::optional<std::optional<DriveFault>> result_;  // of the last bring-up / fault reset
  std::function<bool(const can::CanFrame&)> drop_;   // frames the master does not get
  bool drive_connected_ = true;
  sim_drive::SimulatedDrive drive_;
  Cia402StateMachine machine_;
};

class Cia402StateMachineTest : public ::testing::Test {
 protected:
  void SetUp() override { spdlog::set_level(spdlog::level::off); }
};

TEST_F(Cia402StateMachineTest, BringUpConfiguresAndEnables) {
  Bench bench;
  EXPECT_EQ(bench.machine_.phase(), DrivePhase::kIdle);
  const auto failure = bench.bring_up();
  ASSERT_FALSE(failure.has_value()) << failure->description;
  EXPECT_EQ(bench.machine_.phase(), DrivePhase::kEnabled);
  EXPECT_EQ(bench.drive_.state(), Cia402State::kOperationEnabled);
  EXPECT_EQ(bench.drive_.mode_of_operation(), kModeProfileVelocity);
  EXPECT_EQ(bench.drive_.rpdo1_mapping(), rpdo1_mapping());
  EXPECT_EQ(bench.drive_.tpdo1_mapping(), tpdo1_mapping());
  EXPECT_EQ(bench.sent_.front(), frames::nmt(NmtCommand::kResetCommunication, kDriveNode));
  EXPECT_EQ(bench.controlwords_sent(),
            (std::vector<std::uint16_t>{0x0000, controlword::kFaultReset, controlword::kShutdown,
                                        controlword::kSwitchOn, controlword::kEnableOperation}));
  EXPECT_TRUE(bench.faults_.empty());
  // Supervised from now on: the heartbeat consumer waits.
  EXPECT_TRUE(bench.machine_.heartbeat().supervising());
  EXPECT_EQ(bench.machine_.status().nmt_state, NmtState::kOperational);
}

TEST_F(Cia402StateMachineTest, TargetsAreSentOnlyWhenEnabled) {
  Bench bench;
  EXPECT_FALSE(bench.machine_.set_target_rpm(100.0));
  ASSERT_FALSE(bench.bring_up().has_value());
  EXPECT_TRUE(bench.machine_.set_target_rpm(100.0));
  EXPECT_EQ(bench.sent_.back(), frames::rpdo1(kDriveNode, controlword::kEnableOperation, 100));
  bench.pump();
  ASSERT_TRUE(bench.advance_until([&] {
    return bench.machine_.feedback() && std::abs(bench.machine_.feedback()->actual_rpm - 100) < 1;
  }));
  // Feedback is stamped with the time passed in.
  EXPECT_EQ(bench.machine_.feedback()->received_at, bench.now_);
}

// The same as drive_bus_test's Cia402DriveTest.SdoTimeoutRetriesThenFails (kept there through
// the asio wrapper), here with the exact times.
TEST_F(Cia402StateMachineTest, SdoTimeoutRetriesThenFailsAtTheExactTime) {
  Bench bench;
  // The drive boots but never answers SDO.
  bench.drive_connected_ = false;
  bench.start_bring_up();
  bench.machine_.handle_frame(frames::boot_up(kDriveNode), bench.now_);
  const auto& result = bench.result_;
  const SteadyTime first_request = bench.now_;
  bench.advance(milliseconds(299));
  EXPECT_FALSE(result.has_value());
  bench.advance(milliseconds(1));  // 3 x sdo_timeout
  ASSERT_TRUE(result.has_value());
  ASSERT_TRUE(result->has_value());
  EXPECT_EQ((*result)->abort_code, sdo_abort::kTimeout);
  EXPECT_EQ((*result)->at, first_request + milliseconds(300));
  EXPECT_NE((*result)->description.find("3 attempt(s)"), std::string::npos)
      << (*result)->description;
  const auto traffic = relay::test::sdo_client_traffic(bench.sent_, kDriveNode);
  EXPECT_EQ(traffic.malformed, 0u);
  ASSERT_EQ(traffic.requests.size(), 3u);
  ASSERT_EQ(traffic.aborts.size(), 3u);
  for (const auto& request : traffic.requests) EXPECT_EQ(request.index, od::kRpdo1Communication);
  for (const auto& abort : traffic.aborts) EXPECT_EQ(abort.abort_code, sdo_abort::kTimeout);
  EXPECT_EQ(bench.machine_.phase(), DrivePhase::kFailed);
  ASSERT_EQ(bench.faults_.size(), 1u);
}

TEST_F(Cia402StateMachineTest, MissingBootUpFailsAfterTheStateRetries) {
  DriveConfig config = test_config();
  config.state_retries = 1;
  Bench bench(config);
  bench.drive_connected_ = false;
  bench.start_bring_up();
  const auto& result = bench.result_;
  bench.advance(milliseconds(599));
  EXPECT_FALSE(result.has_value());
  bench.advance(milliseconds(1));
  ASSERT_TRUE(result.has_value() && result->has_value());
  EXPECT_NE((*result)->description.find("boot-up"), std::string::npos);
  EXPECT_NE((*result)->description.find("2 attempt(s)"), std::string::npos);
  EXPECT_EQ(bench.sent_,
            (std::vector<can::CanFrame>{frames::nmt(NmtCommand::kResetCommunication, kDriveNode),
                                        frames::nmt(NmtCommand::kResetCommunication, kDriveNode)}));
}

TEST_F(Cia402StateMachineTest, SilentDriveIsLostAfterTheHeartbeatTimeout) {
  Bench bench;
  ASSERT_FALSE(bench.bring_up().has_value());
  bench.drive_.set_silent(true);
  ASSERT_TRUE(bench.advance_until([&] { return !bench.faults_.empty(); }, milliseconds(200)));
  EXPECT_EQ(bench.faults_.front().kind, DriveFault::Kind::kHeartbeatTimeout);
  EXPECT_EQ(bench.machine_.phase(), DrivePhase::kFault);
  // The last heartbeat came at most one producer period before the silence.
  EXPECT_FALSE(bench.machine_.heartbeat().supervising());
  EXPECT_FALSE(bench.machine_.set_target_rpm(1.0));
  // fault_reset brings a lost drive up from the start once it talks again.
  bench.drive_.set_silent(false);
  bench.sent_.clear();
  bench.start_fault_reset();
  EXPECT_EQ(bench.sent_.front(), frames::nmt(NmtCommand::kResetCommunication, kDriveNode));
  EXPECT_FALSE(bench.finish().has_value());
  EXPECT_EQ(bench.machine_.phase(), DrivePhase::kEnabled);
}

TEST_F(Cia402StateMachineTest, HeartbeatsKeepTheDriveSupervisedAndEnabled) {
  Bench bench;
  ASSERT_FALSE(bench.bring_up().has_value());
  bench.advance(milliseconds(2000));  // many heartbeat timeouts long
  EXPECT_TRUE(bench.faults_.empty());
  EXPECT_EQ(bench.machine_.phase(), DrivePhase::kEnabled);
}

TEST_F(Cia402StateMachineTest, FaultResetOfAnEnabledDriveCompletesAtTheNextTick) {
  Bench bench;
  ASSERT_FALSE(bench.bring_up().has_value());
  int calls = 0;
  bench.machine_.fault_reset(bench.now_, [&calls](const std::optional<DriveFault>& f) {
    EXPECT_FALSE(f.has_value());
    ++calls;
  });
  EXPECT_EQ(calls, 0);  // never inside the call
  EXPECT_EQ(bench.machine_.deadline(), bench.now_);
  bench.machine_.tick(bench.now_);
  EXPECT_EQ(calls, 1);
  bench.machine_.tick(bench.now_);
  EXPECT_EQ(calls, 1);
}

// A fault seen only in the statusword (its EMCY lost) is reported at once and stops the
// target; the drive's 0x603F is read afterwards and added to the fault.
TEST_F(Cia402StateMachineTest, FaultStateIsReportedThenCompletedWithTheErrorCode) {
  Bench bench;
  ASSERT_FALSE(bench.bring_up().has_value());
  std::vector<DriveFault> updates;
  bench.machine_.set_fault_update_handler(
      [&updates](const DriveFault& fault) { updates.push_back(fault); });
  std::size_t sent_at_report = 0;
  bench.machine_.set_fault_handler([&](const DriveFault& fault) {
    bench.faults_.push_back(fault);
    bench.machine_.stop();  // what DriveBus does on every fault
    sent_at_report = bench.sent_.size();
  });
  bench.drop_ = [](const can::CanFrame& f) { return f.id == cob::kEmcy + kDriveNode; };
  bench.drive_.inject_emcy(0x4310, bench.now_);
  bench.pump();
  ASSERT_TRUE(bench.advance_until([&] { return !updates.empty(); }, milliseconds(500)));
  ASSERT_EQ(bench.faults_.size(), 1u);
  EXPECT_EQ(bench.faults_[0].kind, DriveFault::Kind::kFaultState);
  EXPECT_EQ(bench.faults_[0].error_code, 0);  // not known yet when reported
  // The stop went out before the read of 0x603F.
  ASSERT_GT(bench.sent_.size(), sent_at_report);
  EXPECT_EQ(bench.sent_[sent_at_report - 1].id, cob::kRpdo1 + kDriveNode);
  EXPECT_EQ(bench.sent_[sent_at_report], frames::sdo_upload_request(kDriveNode, od::kErrorCode, 0));
  ASSERT_EQ(updates.size(), 1u);
  EXPECT_EQ(updates[0].error_code, 0x4310);
  EXPECT_EQ(updates[0].at, bench.faults_[0].at);
  EXPECT_NE(updates[0].description.find("0x603F = 0x4310"), std::string::npos)
      << updates[0].description;
  ASSERT_TRUE(bench.machine_.last_fault().has_value());
  EXPECT_EQ(bench.machine_.last_fault()->error_code, 0x4310);
}

TEST_F(Cia402StateMachineTest, UnansweredErrorCodeReadLeavesTheFaultAsReported) {
  Bench bench;
  ASSERT_FALSE(bench.bring_up().has_value());
  bench.drop_ = [](const can::CanFrame& f) {
    return f.id == cob::kEmcy + kDriveNode || f.id == cob::kSdoTx + kDriveNode;
  };
  bench.drive_.inject_emcy(0x4310, bench.now_);
  bench.pump();
  bench.advance(milliseconds(1000));
  ASSERT_EQ(bench.faults_.size(), 1u);
  EXPECT_EQ(bench.machine_.last_fault()->error_code, 0);
  EXPECT_FALSE(bench.machine_.sdo().busy());  // given up after its retries
  // The fault reset that follows is not held up by it.
  bench.drop_ = nullptr;
  EXPECT_FALSE(bench.fault_reset().has_value());
}

TEST_F(Cia402StateMachineTest, EmcySentBeforeTheResetDoesNotFailTheBringUp) {
  Bench bench;
  bench.drive_.inject_emcy(0x2310, bench.now_);  // queued to the master ahead of the reset
  const auto failure = bench.bring_up();
  ASSERT_FALSE(failure.has_value()) << failure->description;
  EXPECT_TRUE(bench.faults_.empty());
  EXPECT_EQ(bench.machine_.emcy().faults(), 0u);
}

TEST_F(Cia402StateMachineTest, EmcyWhileEnabledIsAFault) {
  Bench bench;
  ASSERT_FALSE(bench.bring_up().has_value());
  bench.drive_.inject_emcy(0x2310, bench.now_);
  bench.pump();
  ASSERT_EQ(bench.faults_.size(), 1u);
  EXPECT_EQ(bench.faults_[0].kind, DriveFault::Kind::kEmcy);
  EXPECT_EQ(bench.faults_[0].error_code, 0x2310);
  EXPECT_EQ(bench.faults_[0].at, bench.now_);
  EXPECT_EQ(bench.machine_.phase(), DrivePhase::kFault);
}

TEST_F(Cia402StateMachineTest, QuickStopHoldsUntilFaultReset) {
  Bench bench;
  ASSERT_FALSE(bench.bring_up().has_value());
  bench.machine_.quick_stop();
  EXPECT_EQ(bench.sent_.back(), frames::rpdo1(kDriveNode, controlword::kQuickStop, 0));
  EXPECT_EQ(bench.machine_.phase(), DrivePhase::kQuickStop);
  EXPECT_FALSE(bench.machine_.set_target_rpm(1.0));
  bench.pump();
  EXPECT_FALSE(bench.fault_reset().has_value());
  EXPECT_EQ(bench.machine_.phase(), DrivePhase::kEnabled);
}

TEST_F(Cia402StateMachineTest, FramesOfOtherNodesAreNotClaimed) {
  Bench bench;
  EXPECT_FALSE(bench.machine_.handle_frame(
      frames::heartbeat(kDriveNode + 1, NmtState::kOperational), bench.now_));
  EXPECT_TRUE(bench.machine_.handle_frame(frames::heartbeat(kDriveNode, NmtState::kOperational),
                                          bench.now_));
  // Claimed but malformed: logged, no state change.
  EXPECT_TRUE(bench.machine_.handle_frame(relay::test::data_frame(cob::kTpdo1 + kDriveNode, {0x27}),
                                          bench.now_));
  EXPECT_FALSE(bench.machine_.feedback().has_value());
}

}  // namespace
}  // namespace relay::canopen
