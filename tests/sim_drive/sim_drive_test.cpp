// The simulated CiA 402 drive on its own: frames in, frames out, time supplied by the test.
#include <gtest/gtest.h>
#include <spdlog/spdlog.h>

#include <optional>
#include <vector>

#include "can_frames.hpp"
#include "relay/canopen/cia402.hpp"
#include "relay/canopen/cob_id.hpp"
#include "relay/canopen/emcy.hpp"
#include "relay/canopen/nmt.hpp"
#include "relay/canopen/pdo.hpp"
#include "relay/canopen/sdo.hpp"
#include "relay/sim_drive/sim_drive_options.hpp"
#include "relay/sim_drive/simulated_drive.hpp"

namespace relay::sim_drive {
namespace {

using namespace canopen;
namespace frames = relay::test::frames;
using std::chrono::milliseconds;

class SimulatedDriveTest : public ::testing::Test {
 protected:
  SimulatedDriveTest()
      : drive_(
            kNode, [this](const can::CanFrame& f) { out_.push_back(f); }, config()) {
    spdlog::set_level(spdlog::level::warn);
  }

  static SimulatedDriveConfig config() {
    SimulatedDriveConfig c;
    c.heartbeat_ms = 50;
    c.profile_acceleration = 1000;
    c.profile_deceleration = 2000;
    return c;
  }

  void power_on() {
    drive_.power_on(now_);
    out_.clear();
  }
  void advance(milliseconds duration, milliseconds step = milliseconds(1)) {
    for (milliseconds t{0}; t < duration; t += step) {
      now_ += step;
      drive_.tick(now_);
    }
  }
  void send(const can::CanFrame& frame) { drive_.receive(frame, now_); }

  // Sends an SDO request and returns the drive's single reply.
  std::optional<SdoResponse> sdo(const can::CanFrame& request) {
    out_.clear();
    send(request);
    for (const auto& frame : out_) {
      if (frame.id != cob::kSdoTx + kNode) continue;
      const auto response = parse_sdo_response(frame);
      EXPECT_TRUE(response.has_value()) << to_string(response.error());
      if (response) return *response;
    }
    return std::nullopt;
  }
  std::uint32_t expect_abort(const can::CanFrame& request) {
    const auto response = sdo(request);
    EXPECT_TRUE(response.has_value());
    if (!response) return 0;
    EXPECT_EQ(response->kind, SdoResponse::Kind::kAbort);
    return response->abort_code;
  }
  void write(std::uint16_t index, std::uint8_t sub, std::uint32_t value, std::uint8_t size) {
    const auto response = sdo(frames::sdo_download(kNode, index, sub, value, size));
    ASSERT_TRUE(response.has_value());
    ASSERT_EQ(response->kind, SdoResponse::Kind::kDownloadAck)
        << std::hex << index << ":" << int(sub) << " abort " << response->abort_code;
  }
  std::uint32_t read(std::uint16_t index, std::uint8_t sub) {
    const auto response = sdo(frames::sdo_upload_request(kNode, index, sub));
    EXPECT_TRUE(response.has_value());
    if (!response) return 0;
    EXPECT_EQ(response->kind, SdoResponse::Kind::kUploadExpedited);
    return response->value;
  }
  std::vector<can::CanFrame> frames_with_id(std::uint32_t id) const {
    std::vector<can::CanFrame> result;
    for (const auto& frame : out_) {
      if (frame.id == id) result.push_back(frame);
    }
    return result;
  }
  void enable_by_sdo() {
    write(od::kModesOfOperation, 0, 3, 1);
    write(od::kControlword, 0, controlword::kShutdown, 2);
    write(od::kControlword, 0, controlword::kSwitchOn, 2);
    write(od::kControlword, 0, controlword::kEnableOperation, 2);
    ASSERT_EQ(drive_.state(), Cia402State::kOperationEnabled);
  }

  static constexpr std::uint8_t kNode = 5;
  std::vector<can::CanFrame> out_;
  SimTime now_{};
  SimulatedDrive drive_;
};

TEST_F(SimulatedDriveTest, BootsWithBootUpThenHeartbeats) {
  drive_.power_on(now_);
  ASSERT_EQ(out_.size(), 1u);
  EXPECT_EQ(out_[0], make_heartbeat(kNode, NmtState::kBootUp));
  EXPECT_EQ(drive_.nmt_state(), NmtState::kPreOperational);
  EXPECT_EQ(drive_.state(), Cia402State::kSwitchOnDisabled);
  out_.clear();
  advance(milliseconds(config().heartbeat_ms * 3));
  const auto beats = frames_with_id(cob::kHeartbeat + kNode);
  ASSERT_EQ(beats.size(), 3u);
  EXPECT_EQ(parse_heartbeat(beats[0])->state, NmtState::kPreOperational);
}

TEST_F(SimulatedDriveTest, HeartbeatFollowsObject1017) {
  power_on();
  write(od::kHeartbeatProducerTime, 0, 0, 2);
  advance(milliseconds(500));
  EXPECT_TRUE(frames_with_id(cob::kHeartbeat + kNode).empty());
  write(od::kHeartbeatProducerTime, 0, 10, 2);
  out_.clear();
  advance(milliseconds(100));
  EXPECT_EQ(frames_with_id(cob::kHeartbeat + kNode).size(), 10u);
}

TEST_F(SimulatedDriveTest, SdoAbortsForUnknownObjectsAndWrongAccess) {
  power_on();
  EXPECT_EQ(expect_abort(frames::sdo_upload_request(kNode, 0x2000, 0)),
            sdo_abort::kObjectDoesNotExist);
  EXPECT_EQ(expect_abort(frames::sdo_upload_request(kNode, od::kStatusword, 1)),
            sdo_abort::kSubIndexDoesNotExist);
  EXPECT_EQ(expect_abort(frames::sdo_download(kNode, od::kStatusword, 0, 0x27, 2)),
            sdo_abort::kReadOnly);
  EXPECT_EQ(expect_abort(frames::sdo_download(kNode, od::kControlword, 0, 6, 4)),
            sdo_abort::kLengthTooHigh);
  EXPECT_EQ(expect_abort(frames::sdo_download(kNode, od::kModesOfOperation, 0, 1, 1)),
            sdo_abort::kInvalidValue);
  // Mapping a valid PDO is refused because of the device state (CiA 301 procedure).
  EXPECT_EQ(expect_abort(frames::sdo_download(kNode, od::kTpdo1Mapping, 0, 0, 1)),
            sdo_abort::kCannotStoreDeviceState);
  EXPECT_EQ(read(od::kDeviceType, 0) & 0xFFFF, 0x0192u);  // CiA 402 profile number
}

TEST_F(SimulatedDriveTest, InjectedSdoAbortAnswersThatObjectOnly) {
  power_on();
  drive_.inject_sdo_abort(od::kProfileAcceleration, 0, sdo_abort::kHardwareError);
  EXPECT_EQ(expect_abort(frames::sdo_download(kNode, od::kProfileAcceleration, 0, 10, 4)),
            sdo_abort::kHardwareError);
  EXPECT_EQ(expect_abort(frames::sdo_upload_request(kNode, od::kProfileAcceleration, 0)),
            sdo_abort::kHardwareError);
  write(od::kProfileDeceleration, 0, 10, 4);
}

TEST_F(SimulatedDriveTest, PdoRemappingByTheCia301Procedure) {
  power_on();
  EXPECT_EQ(drive_.tpdo1_mapping(), (std::vector<PdoMappingEntry>{{od::kStatusword, 0, 16}}));
  for (const SdoWrite& w : pdo_mapping_writes(od::kTpdo1Communication, od::kTpdo1Mapping,
                                              cob::kTpdo1 + kNode, tpdo1_mapping(), 255, 20)) {
    write(w.index, w.subindex, w.value, w.size_bytes);
  }
  EXPECT_EQ(drive_.tpdo1_mapping(), tpdo1_mapping());
  EXPECT_TRUE(drive_.tpdo1_valid());
  // Entries cannot change while the count is non-zero, unmappable objects are refused.
  write(od::kTpdo1Communication, 1, kPdoInvalidBit | (cob::kTpdo1 + kNode), 4);
  EXPECT_EQ(expect_abort(frames::sdo_download(kNode, od::kTpdo1Mapping, 1, 0x60FF0020, 4)),
            sdo_abort::kCannotStoreDeviceState);
  write(od::kTpdo1Mapping, 0, 0, 1);
  EXPECT_EQ(expect_abort(frames::sdo_download(kNode, od::kTpdo1Mapping, 1, 0x60FF0020, 4)),
            sdo_abort::kNotMappable);
  EXPECT_EQ(expect_abort(frames::sdo_download(kNode, od::kTpdo1Mapping, 1, 0x60410020, 4)),
            sdo_abort::kNotMappable);  // wrong length for a u16
}

TEST_F(SimulatedDriveTest, StateMachineFollowsControlword) {
  power_on();
  struct Step {
    std::uint16_t controlword;
    Cia402State expected;
  };
  for (const Step& step : {Step{controlword::kSwitchOn, Cia402State::kSwitchOnDisabled},  // no-op
                           Step{controlword::kShutdown, Cia402State::kReadyToSwitchOn},
                           Step{controlword::kSwitchOn, Cia402State::kSwitchedOn},
                           Step{controlword::kEnableOperation, Cia402State::kOperationEnabled},
                           Step{controlword::kDisableOperation, Cia402State::kSwitchedOn},
                           Step{controlword::kEnableOperation, Cia402State::kOperationEnabled},
                           Step{controlword::kQuickStop, Cia402State::kQuickStopActive},
                           Step{controlword::kDisableVoltage, Cia402State::kSwitchOnDisabled},
                           Step{controlword::kShutdown, Cia402State::kReadyToSwitchOn},
                           Step{controlword::kDisableVoltage, Cia402State::kSwitchOnDisabled}}) {
    write(od::kControlword, 0, step.controlword, 2);
    EXPECT_EQ(drive_.state(), step.expected)
        << "after controlword 0x" << std::hex << step.controlword;
    EXPECT_EQ(decode_statusword(static_cast<std::uint16_t>(read(od::kStatusword, 0))),
              step.expected);
  }
}

TEST_F(SimulatedDriveTest, VelocityRampsAtProfileAcceleration) {
  power_on();
  enable_by_sdo();
  write(od::kTargetVelocity, 0, 1000, 4);
  advance(milliseconds(500));
  // 0.5 s at the configured acceleration.
  EXPECT_NEAR(drive_.actual_rpm(), 0.5 * config().profile_acceleration, 2.0);
  advance(milliseconds(600));
  EXPECT_DOUBLE_EQ(drive_.actual_rpm(), 1000.0);
  EXPECT_NE(read(od::kStatusword, 0) & statusword::kTargetReached, 0u);
  EXPECT_EQ(static_cast<std::int32_t>(read(od::kVelocityActualValue, 0)), 1000);
  write(od::kTargetVelocity, 0, 0, 4);
  advance(milliseconds(250));
  EXPECT_NEAR(drive_.actual_rpm(), 1000.0 - 0.25 * config().profile_deceleration, 2.0);
}

TEST_F(SimulatedDriveTest, PdosOnlyInOperational) {
  power_on();
  for (const SdoWrite& w : pdo_mapping_writes(od::kRpdo1Communication, od::kRpdo1Mapping,
                                              cob::kRpdo1 + kNode, rpdo1_mapping(), 255)) {
    write(w.index, w.subindex, w.value, w.size_bytes);
  }
  write(od::kModesOfOperation, 0, 3, 1);
  send(make_rpdo1(kNode, {controlword::kShutdown, 0}));
  EXPECT_EQ(drive_.state(), Cia402State::kSwitchOnDisabled);  // pre-operational: ignored
  out_.clear();
  send(make_nmt(NmtCommand::kStart, kNode));
  EXPECT_EQ(drive_.nmt_state(), NmtState::kOperational);
  ASSERT_EQ(frames_with_id(cob::kTpdo1 + kNode).size(), 1u);  // state published on start
  send(make_rpdo1(kNode, {controlword::kShutdown, 0}));
  send(make_rpdo1(kNode, {controlword::kEnableOperation, 250}));
  EXPECT_EQ(drive_.state(), Cia402State::kOperationEnabled);
  EXPECT_EQ(drive_.target_velocity(), 250);
  // A too short RPDO is not processed and is reported by EMCY 0x8210.
  out_.clear();
  can::CanFrame short_pdo = make_rpdo1(kNode, {controlword::kEnableOperation, 999});
  short_pdo.dlc = 2;
  send(short_pdo);
  EXPECT_EQ(drive_.target_velocity(), 250);
  const auto emcy = frames_with_id(cob::kEmcy + kNode);
  ASSERT_EQ(emcy.size(), 1u);
  EXPECT_EQ(parse_emcy(emcy[0])->error_code, 0x8210);
  // Stopped: nothing but NMT.
  send(make_nmt(NmtCommand::kStop, 0));
  EXPECT_FALSE(sdo(frames::sdo_upload_request(kNode, od::kStatusword, 0)).has_value());
}

TEST_F(SimulatedDriveTest, EmcyInjectionFaultsTheDriveUntilReset) {
  power_on();
  enable_by_sdo();
  write(od::kTargetVelocity, 0, 500, 4);
  advance(milliseconds(600));
  out_.clear();
  drive_.inject_emcy(0x4210, now_);
  const auto emcy = frames_with_id(cob::kEmcy + kNode);
  ASSERT_EQ(emcy.size(), 1u);
  EXPECT_EQ(parse_emcy(emcy[0])->error_code, 0x4210);
  EXPECT_EQ(parse_emcy(emcy[0])->error_register, 0x09);  // generic + temperature
  EXPECT_EQ(drive_.state(), Cia402State::kFaultReactionActive);
  advance(milliseconds(100));
  EXPECT_EQ(drive_.state(), Cia402State::kFault);
  EXPECT_EQ(drive_.actual_rpm(), 0.0);
  EXPECT_EQ(read(od::kErrorCode, 0), 0x4210u);
  write(od::kControlword, 0, controlword::kEnableOperation, 2);  // ignored in fault
  EXPECT_EQ(drive_.state(), Cia402State::kFault);
  out_.clear();
  write(od::kControlword, 0, controlword::kFaultReset, 2);
  EXPECT_EQ(drive_.state(), Cia402State::kSwitchOnDisabled);
  const auto reset = frames_with_id(cob::kEmcy + kNode);
  ASSERT_EQ(reset.size(), 1u);
  EXPECT_TRUE(parse_emcy(reset[0])->is_error_reset());
}

TEST_F(SimulatedDriveTest, SilentDriveSendsNothing) {
  power_on();
  drive_.set_silent(true);
  advance(milliseconds(300));
  send(frames::sdo_upload_request(kNode, od::kStatusword, 0));
  EXPECT_TRUE(out_.empty());
  drive_.set_silent(false);
  advance(milliseconds(100));
  EXPECT_FALSE(frames_with_id(cob::kHeartbeat + kNode).empty());
}

TEST_F(SimulatedDriveTest, ResetCommunicationRestoresPowerOnMapping) {
  power_on();
  write(od::kHeartbeatProducerTime, 0, 7, 2);
  write(od::kModesOfOperation, 0, 3, 1);
  out_.clear();
  send(make_nmt(NmtCommand::kResetCommunication, kNode));
  ASSERT_FALSE(out_.empty());
  EXPECT_EQ(out_[0], make_heartbeat(kNode, NmtState::kBootUp));
  EXPECT_EQ(drive_.heartbeat_ms(), config().heartbeat_ms);
  EXPECT_EQ(drive_.mode_of_operation(), 3);  // application area survives
  send(make_nmt(NmtCommand::kResetNode, 0));
  EXPECT_EQ(drive_.mode_of_operation(), 0);
  // Other nodes' NMT commands are not for us.
  send(make_nmt(NmtCommand::kStart, kNode + 1));
  EXPECT_EQ(drive_.nmt_state(), NmtState::kPreOperational);
}

// ---- Heartbeat consumer (0x1016) -----------------------------------------------------------

constexpr std::uint8_t kMaster = 0x7F;

TEST_F(SimulatedDriveTest, ConsumerHeartbeatObjectFollowsCia301) {
  power_on();
  EXPECT_EQ(read(od::kConsumerHeartbeatTime, 0), 1u);  // one entry
  EXPECT_EQ(read(od::kConsumerHeartbeatTime, 1), 0u);  // unused after power-on
  EXPECT_EQ(expect_abort(frames::sdo_download(kNode, od::kConsumerHeartbeatTime, 0, 2, 1)),
            sdo_abort::kReadOnly);
  EXPECT_EQ(expect_abort(frames::sdo_download(kNode, od::kConsumerHeartbeatTime, 2, 0x007F0064, 4)),
            sdo_abort::kSubIndexDoesNotExist);
  EXPECT_EQ(expect_abort(frames::sdo_download(kNode, od::kConsumerHeartbeatTime, 1, 0x017F0064, 4)),
            sdo_abort::kInvalidValue);  // reserved bits 24-31 set
  EXPECT_EQ(expect_abort(frames::sdo_download(kNode, od::kConsumerHeartbeatTime, 1, 0x7F0064, 2)),
            sdo_abort::kLengthTooLow);
  write(od::kConsumerHeartbeatTime, 1, 0x007F0064, 4);
  EXPECT_EQ(read(od::kConsumerHeartbeatTime, 1), 0x007F0064u);
  EXPECT_EQ(drive_.consumer_heartbeat_entry(), 0x007F0064u);
  // Communication area: reset communication clears it.
  send(make_nmt(NmtCommand::kResetCommunication, kNode));
  EXPECT_EQ(drive_.consumer_heartbeat_entry(), 0u);
}

TEST_F(SimulatedDriveTest, MasterHeartbeatLossWhileEnabledBrakesIntoFault) {
  power_on();
  write(od::kConsumerHeartbeatTime, 1, ConsumerHeartbeatEntry{kMaster, 100}.encode(), 4);
  send(make_nmt(NmtCommand::kStart, kNode));
  enable_by_sdo();
  write(od::kTargetVelocity, 0, 500, 4);
  // Not supervised before the first heartbeat arrives (CiA 301).
  advance(milliseconds(300));
  EXPECT_EQ(drive_.heartbeat_events(), 0u);
  EXPECT_EQ(drive_.state(), Cia402State::kOperationEnabled);
  // Heartbeats within the timeout keep it running.
  for (int i = 0; i < 5; ++i) {
    send(frames::heartbeat(kMaster, NmtState::kOperational));
    advance(milliseconds(60));
  }
  EXPECT_EQ(drive_.heartbeat_events(), 0u);
  EXPECT_NEAR(drive_.actual_rpm(), 500.0, 0.5);
  // Another node's heartbeat does not count.
  out_.clear();
  for (int i = 0; i < 3; ++i) {
    send(frames::heartbeat(kNode + 1, NmtState::kOperational));
    advance(milliseconds(50));
  }
  EXPECT_EQ(drive_.heartbeat_events(), 1u);
  const auto emcy = frames_with_id(cob::kEmcy + kNode);
  ASSERT_EQ(emcy.size(), 1u);
  can::CanFrame expected;
  expected.id = cob::kEmcy + kNode;
  expected.dlc = 8;
  expected.data = {0x30, 0x81, 0x11, 0, 0, 0, 0, 0};  // 0x8130, generic + communication error
  EXPECT_EQ(emcy[0], expected);
  advance(milliseconds(100));  // 500 rpm at the quick-stop deceleration of 20000 rpm/s
  EXPECT_EQ(drive_.state(), Cia402State::kFault);
  EXPECT_EQ(drive_.actual_rpm(), 0.0);
  EXPECT_EQ(drive_.nmt_state(), NmtState::kOperational);  // 0x1029: no NMT state change
  EXPECT_EQ(read(od::kErrorCode, 0), 0x8130u);
  // Silence goes on: still one event. The master comes back: fault reset clears it.
  advance(milliseconds(300));
  EXPECT_EQ(drive_.heartbeat_events(), 1u);
  send(frames::heartbeat(kMaster, NmtState::kOperational));
  EXPECT_EQ(drive_.state(), Cia402State::kFault);
  write(od::kControlword, 0, 0, 2);
  write(od::kControlword, 0, controlword::kFaultReset, 2);
  EXPECT_EQ(drive_.state(), Cia402State::kSwitchOnDisabled);
}

TEST_F(SimulatedDriveTest, MasterHeartbeatLossWhileDisabledIsOnlyReported) {
  power_on();
  write(od::kConsumerHeartbeatTime, 1, ConsumerHeartbeatEntry{kMaster, 100}.encode(), 4);
  send(frames::heartbeat(kMaster, NmtState::kOperational));
  out_.clear();
  advance(milliseconds(150));
  EXPECT_EQ(drive_.heartbeat_events(), 1u);
  auto emcy = frames_with_id(cob::kEmcy + kNode);
  ASSERT_EQ(emcy.size(), 1u);
  EXPECT_EQ(parse_emcy(emcy[0])->error_code, 0x8130);
  EXPECT_EQ(drive_.state(), Cia402State::kSwitchOnDisabled);
  out_.clear();
  send(frames::heartbeat(kMaster, NmtState::kOperational));
  emcy = frames_with_id(cob::kEmcy + kNode);
  ASSERT_EQ(emcy.size(), 1u);
  EXPECT_TRUE(parse_emcy(emcy[0])->is_error_reset());
}

TEST(SimulatedDriveConstruction, RejectsInvalidNode) {
  EXPECT_THROW(SimulatedDrive(0, nullptr), std::invalid_argument);
  EXPECT_THROW(SimulatedDrive(128, nullptr), std::invalid_argument);
}

// ---- Command-line value syntax ----------------------------------------------------------

TEST(SimDriveOptions, NodeList) {
  EXPECT_EQ(parse_node_list("1,2,3,4"), (std::vector<std::uint8_t>{1, 2, 3, 4}));
  EXPECT_EQ(parse_node_list("127"), (std::vector<std::uint8_t>{127}));
  for (const char* bad : {"", "0", "128", "1,,2", "1,1", "a", "1,2,", "-1"}) {
    EXPECT_THROW(parse_node_list(bad), std::invalid_argument) << bad;
  }
}

TEST(SimDriveOptions, EmcyFault) {
  const auto spec = parse_emcy_fault("2:0x2310@1.5");
  EXPECT_EQ(spec.node_id, 2);
  EXPECT_EQ(spec.error_code, 0x2310);
  EXPECT_EQ(spec.at, milliseconds(1500));
  EXPECT_EQ(parse_emcy_fault("4:FF00@0").error_code, 0xFF00);
  for (const char* bad : {"2:2310", "2@1", "2:0@1", "2:10000@1", "0:2310@1", "2:xyz@1", "2:2310@-1",
                          "2:2310@nan", "2:2310@1s"}) {
    EXPECT_THROW(parse_emcy_fault(bad), std::invalid_argument) << bad;
  }
}

TEST(SimDriveOptions, SilentAndSdoAbort) {
  const auto silent = parse_silent("3@2");
  EXPECT_EQ(silent.node_id, 3);
  EXPECT_EQ(silent.at, milliseconds(2000));
  EXPECT_THROW(parse_silent("3"), std::invalid_argument);
  EXPECT_THROW(parse_silent("@2"), std::invalid_argument);
  const auto abort = parse_sdo_abort("1:6060:0:06090030");
  EXPECT_EQ(abort.node_id, 1);
  EXPECT_EQ(abort.index, 0x6060);
  EXPECT_EQ(abort.subindex, 0);
  EXPECT_EQ(abort.abort_code, 0x06090030u);
  for (const char* bad : {"1:6060:0", "1:6060:0:0", "1:16060:0:1", "1:6060:100:1", "x:6060:0:1"}) {
    EXPECT_THROW(parse_sdo_abort(bad), std::invalid_argument) << bad;
  }
}

}  // namespace
}  // namespace relay::sim_drive
