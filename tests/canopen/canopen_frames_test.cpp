#include <gtest/gtest.h>

#include <initializer_list>
#include <stdexcept>

#include "can_frames.hpp"
#include "relay/canopen/cia402.hpp"
#include "relay/canopen/cob_id.hpp"
#include "relay/canopen/emcy.hpp"
#include "relay/canopen/nmt.hpp"
#include "relay/canopen/pdo.hpp"
#include "relay/canopen/sdo.hpp"

namespace relay::canopen {
namespace {

// The encoders and decoders are checked against bytes written out by hand from CiA 301, never
// against themselves (see can_frames.hpp).
can::CanFrame frame(std::uint32_t id, std::initializer_list<std::uint8_t> bytes) {
  return relay::test::data_frame(id, bytes);
}

// A server response of this kind addressed to node:index:subindex.
void expect_response(const FrameResult<SdoResponse>& response, SdoResponse::Kind kind,
                     std::uint8_t node, std::uint16_t index, std::uint8_t subindex) {
  ASSERT_TRUE(response.has_value()) << to_string(response.error());
  EXPECT_EQ(response->kind, kind);
  EXPECT_EQ(response->node_id, node);
  EXPECT_EQ(response->index, index);
  EXPECT_EQ(response->subindex, subindex);
}

template <typename T>
FrameError error_of(const FrameResult<T>& result) {
  EXPECT_FALSE(result.has_value());
  return result.has_value() ? FrameError{} : result.error();
}

// ---- NMT / SYNC / heartbeat -------------------------------------------------------------

TEST(Nmt, CommandFramesAreCsThenNode) {
  EXPECT_EQ(make_nmt(NmtCommand::kStart, 1), frame(0x000, {0x01, 0x01}));
  EXPECT_EQ(make_nmt(NmtCommand::kStop, 2), frame(0x000, {0x02, 0x02}));
  EXPECT_EQ(make_nmt(NmtCommand::kEnterPreOperational, 3), frame(0x000, {0x80, 0x03}));
  EXPECT_EQ(make_nmt(NmtCommand::kResetNode, 4), frame(0x000, {0x81, 0x04}));
  EXPECT_EQ(make_nmt(NmtCommand::kResetCommunication, 0), frame(0x000, {0x82, 0x00}));
}

TEST(Nmt, ParseRoundTripsAndRejectsGarbage) {
  const auto parsed = parse_nmt(make_nmt(NmtCommand::kResetCommunication, 5));
  ASSERT_TRUE(parsed.has_value());
  EXPECT_EQ(parsed->command, NmtCommand::kResetCommunication);
  EXPECT_EQ(parsed->node_id, 5);
  EXPECT_EQ(error_of(parse_nmt(frame(0x000, {0x03, 0x01}))), FrameError::kBadCommand);
  EXPECT_EQ(error_of(parse_nmt(frame(0x000, {0x01}))), FrameError::kWrongLength);
  EXPECT_EQ(error_of(parse_nmt(frame(0x001, {0x01, 0x01}))), FrameError::kWrongCobId);
  EXPECT_EQ(error_of(parse_nmt(frame(0x000, {0x01, 0x80}))), FrameError::kNodeIdOutOfRange);
  EXPECT_EQ(error_of(parse_nmt(relay::test::as_remote(frame(0x000, {0x01, 0x01})))),
            FrameError::kRemoteFrame);
  EXPECT_THROW(make_nmt(NmtCommand::kStart, 128), std::invalid_argument);
}

TEST(Nmt, SyncIsEmptyFrameOn080) {
  EXPECT_EQ(make_sync(), frame(0x080, {}));
}

TEST(Heartbeat, StatesOnTheWire) {
  EXPECT_EQ(make_heartbeat(1, NmtState::kBootUp), frame(0x701, {0x00}));
  EXPECT_EQ(make_heartbeat(2, NmtState::kStopped), frame(0x702, {0x04}));
  EXPECT_EQ(make_heartbeat(3, NmtState::kOperational), frame(0x703, {0x05}));
  EXPECT_EQ(make_heartbeat(127, NmtState::kPreOperational), frame(0x77F, {0x7F}));
}

TEST(Heartbeat, ParseMasksToggleBitAndRejectsUnknown) {
  const auto parsed = parse_heartbeat(frame(0x704, {0x85}));  // toggle bit set, operational
  ASSERT_TRUE(parsed.has_value());
  EXPECT_EQ(parsed->node_id, 4);
  EXPECT_EQ(parsed->state, NmtState::kOperational);
  EXPECT_EQ(error_of(parse_heartbeat(frame(0x704, {0x06}))), FrameError::kUnknownState);
  EXPECT_EQ(error_of(parse_heartbeat(frame(0x700, {0x05}))), FrameError::kWrongCobId);
  EXPECT_EQ(error_of(parse_heartbeat(frame(0x704, {0x05, 0x00}))), FrameError::kWrongLength);
  EXPECT_EQ(error_of(parse_heartbeat(frame(0x604, {0x05}))), FrameError::kWrongCobId);
  EXPECT_THROW(make_heartbeat(0, NmtState::kBootUp), std::invalid_argument);
}

TEST(Heartbeat, MasterHeartbeatIsNode127Operational) {
  EXPECT_EQ(make_heartbeat(0x7F, NmtState::kOperational), frame(0x77F, {0x05}));
}

// 0x1016 entry: producer node in bits 16-23, time in ms in bits 0-15, bits 24-31 reserved.
TEST(Heartbeat, ConsumerEntryLayout) {
  EXPECT_EQ((ConsumerHeartbeatEntry{0x7F, 350}.encode()), 0x007F015Eu);
  EXPECT_EQ(ConsumerHeartbeatEntry::decode(0x007F015E), (ConsumerHeartbeatEntry{0x7F, 350}));
  EXPECT_FALSE(ConsumerHeartbeatEntry::decode(0x017F015E).has_value());
  EXPECT_FALSE((ConsumerHeartbeatEntry{0, 350}.in_use()));
  EXPECT_FALSE((ConsumerHeartbeatEntry{0x7F, 0}.in_use()));
  EXPECT_FALSE((ConsumerHeartbeatEntry{128, 350}.in_use()));
}

// ---- SDO --------------------------------------------------------------------------------

TEST(Sdo, DownloadModesOfOperationIsByteExact) {
  EXPECT_EQ(make_sdo_download(1, 0x6060, 0x00, 3, 1),
            frame(0x601, {0x2F, 0x60, 0x60, 0x00, 0x03, 0x00, 0x00, 0x00}));
}

TEST(Sdo, DownloadControlwordIsByteExact) {
  EXPECT_EQ(make_sdo_download(1, 0x6040, 0x00, 0x0F, 2),
            frame(0x601, {0x2B, 0x40, 0x60, 0x00, 0x0F, 0x00, 0x00, 0x00}));
}

TEST(Sdo, DownloadSizesAndLittleEndian) {
  EXPECT_EQ(make_sdo_download(2, 0x1A00, 0x01, 0x60410010, 4),
            frame(0x602, {0x23, 0x00, 0x1A, 0x01, 0x10, 0x00, 0x41, 0x60}));
  EXPECT_EQ(make_sdo_download(3, 0x2000, 0x05, 0x00ABCDEF, 3),
            frame(0x603, {0x27, 0x00, 0x20, 0x05, 0xEF, 0xCD, 0xAB, 0x00}));
  // Bytes beyond the size are zero even if the value has more.
  EXPECT_EQ(make_sdo_download(1, 0x1017, 0x00, 0xFFFF0064, 2),
            frame(0x601, {0x2B, 0x17, 0x10, 0x00, 0x64, 0x00, 0x00, 0x00}));
  EXPECT_THROW(make_sdo_download(1, 0x6060, 0, 3, 0), std::invalid_argument);
  EXPECT_THROW(make_sdo_download(1, 0x6060, 0, 3, 5), std::invalid_argument);
  EXPECT_THROW(make_sdo_download(0, 0x6060, 0, 3, 1), std::invalid_argument);
}

TEST(Sdo, UploadRequestIsByteExact) {
  EXPECT_EQ(make_sdo_upload_request(1, 0x6041, 0x00),
            frame(0x601, {0x40, 0x41, 0x60, 0x00, 0x00, 0x00, 0x00, 0x00}));
}

TEST(Sdo, ParsesDownloadAck) {
  expect_response(
      parse_sdo_response(frame(0x581, {0x60, 0x60, 0x60, 0x00, 0x00, 0x00, 0x00, 0x00})),
      SdoResponse::Kind::kDownloadAck, 1, 0x6060, 0);
}

TEST(Sdo, ParsesExpeditedUploadRepliesOfEverySize) {
  struct Case {
    std::uint8_t command;
    std::uint8_t size;
    std::uint32_t value;
  };
  // Garbage in the unused bytes must not leak into the value.
  for (const Case& c : {Case{0x4F, 1, 0x03}, Case{0x4B, 2, 0x0237}, Case{0x47, 3, 0x123456},
                        Case{0x43, 4, 0x89ABCDEF}, Case{0x42, 4, 0x89ABCDEF}}) {
    const auto response =
        parse_sdo_response(frame(0x582, {c.command, 0x41, 0x60, 0x00, 0xEF, 0xCD, 0xAB, 0x89}));
    ASSERT_TRUE(response.has_value()) << int(c.command);
    EXPECT_EQ(response->kind, SdoResponse::Kind::kUploadExpedited);
    EXPECT_EQ(response->node_id, 2);
    EXPECT_EQ(response->index, 0x6041);
    EXPECT_EQ(response->size_bytes, c.size);
    const std::uint32_t mask = c.size == 4 ? 0xFFFFFFFF : (1u << (8 * c.size)) - 1;
    EXPECT_EQ(response->value, 0x89ABCDEFu & mask) << int(c.command);
  }
  const auto segmented =
      parse_sdo_response(frame(0x581, {0x41, 0x08, 0x10, 0x00, 0x20, 0x00, 0x00, 0x00}));
  ASSERT_TRUE(segmented.has_value());
  EXPECT_EQ(segmented->kind, SdoResponse::Kind::kUploadSegmented);
  EXPECT_EQ(segmented->value, 0x20u);
}

TEST(Sdo, ParsesAbortWithCodeAndName) {
  const auto response =
      parse_sdo_response(frame(0x583, {0x80, 0x99, 0x20, 0x01, 0x00, 0x00, 0x02, 0x06}));
  expect_response(response, SdoResponse::Kind::kAbort, 3, 0x2099, 1);
  EXPECT_EQ(response->abort_code, sdo_abort::kObjectDoesNotExist);
  EXPECT_EQ(sdo_abort_description(0x06020000), "object does not exist in the object dictionary");
  EXPECT_EQ(sdo_abort_description(0x06090011), "sub-index does not exist");
  EXPECT_NE(sdo_abort_description(0x08000022).find("device state"), std::string_view::npos);
  EXPECT_EQ(sdo_abort_description(0x05040000), "SDO protocol timed out");
  EXPECT_EQ(sdo_abort_description(0x12345678), "unknown abort code");
}

TEST(Sdo, RejectsWhatIsNotAServerResponse) {
  EXPECT_EQ(error_of(parse_sdo_response(frame(0x601, {0x60, 0, 0, 0, 0, 0, 0, 0}))),
            FrameError::kWrongCobId);
  EXPECT_EQ(error_of(parse_sdo_response(frame(0x581, {0x60, 0, 0, 0}))), FrameError::kWrongLength);
  EXPECT_EQ(error_of(parse_sdo_response(frame(0x580, {0x60, 0, 0, 0, 0, 0, 0, 0}))),
            FrameError::kWrongCobId);
  EXPECT_EQ(error_of(parse_sdo_response(frame(0x581, {0x00, 0, 0, 0, 0, 0, 0, 0}))),
            FrameError::kBadCommand);
  EXPECT_EQ(error_of(parse_sdo_response(
                relay::test::as_remote(frame(0x581, {0x60, 0, 0, 0, 0, 0, 0, 0})))),
            FrameError::kRemoteFrame);
  can::CanFrame extended = frame(0x581, {0x60, 0, 0, 0, 0, 0, 0, 0});
  extended.extended = true;
  EXPECT_EQ(error_of(parse_sdo_response(extended)), FrameError::kExtendedId);
  EXPECT_EQ(to_string(FrameError::kWrongLength), "wrong data length");
}

TEST(Sdo, ServerSideBuildersMatchClientParsers) {
  EXPECT_EQ(make_sdo_download_ack(1, 0x6040, 0),
            frame(0x581, {0x60, 0x40, 0x60, 0x00, 0x00, 0x00, 0x00, 0x00}));
  EXPECT_EQ(make_sdo_upload_response(1, 0x6041, 0, 0x0237, 2),
            frame(0x581, {0x4B, 0x41, 0x60, 0x00, 0x37, 0x02, 0x00, 0x00}));
  EXPECT_EQ(make_sdo_server_abort(4, 0x6060, 0, 0x06090030),
            frame(0x584, {0x80, 0x60, 0x60, 0x00, 0x30, 0x00, 0x09, 0x06}));
  EXPECT_EQ(make_sdo_client_abort(4, 0x6060, 0, 0x05040000),
            frame(0x604, {0x80, 0x60, 0x60, 0x00, 0x00, 0x00, 0x04, 0x05}));

  const auto request = parse_sdo_request(make_sdo_download(7, 0x6083, 0, 1500, 4));
  ASSERT_TRUE(request.has_value());
  EXPECT_EQ(request->kind, SdoRequest::Kind::kDownloadExpedited);
  EXPECT_EQ(request->node_id, 7);
  EXPECT_EQ(request->index, 0x6083);
  EXPECT_EQ(request->value, 1500u);
  EXPECT_EQ(request->size_bytes, 4);
  EXPECT_TRUE(request->size_indicated);
  const auto upload = parse_sdo_request(make_sdo_upload_request(7, 0x6041, 0));
  ASSERT_TRUE(upload.has_value());
  EXPECT_EQ(upload->kind, SdoRequest::Kind::kUpload);
  const auto odd = parse_sdo_request(frame(0x607, {0xE0, 0, 0, 0, 0, 0, 0, 0}));
  ASSERT_TRUE(odd.has_value());
  EXPECT_EQ(odd->kind, SdoRequest::Kind::kUnsupported);
}

// ---- EMCY -------------------------------------------------------------------------------

TEST(Emcy, LayoutIsCodeRegisterManufacturer) {
  EmcyMessage message{2, 0x2310, 0x03, {0xA1, 0xA2, 0xA3, 0xA4, 0xA5}};
  EXPECT_EQ(make_emcy(message), frame(0x082, {0x10, 0x23, 0x03, 0xA1, 0xA2, 0xA3, 0xA4, 0xA5}));
  const auto parsed = parse_emcy(frame(0x083, {0x10, 0x32, 0x05, 1, 2, 3, 4, 5}));
  ASSERT_TRUE(parsed.has_value());
  EXPECT_EQ(parsed->node_id, 3);
  EXPECT_EQ(parsed->error_code, 0x3210);
  EXPECT_EQ(parsed->error_register, 0x05);
  EXPECT_EQ(parsed->manufacturer[4], 5);
  EXPECT_FALSE(parsed->is_error_reset());
  EXPECT_EQ(error_of(parse_emcy(frame(0x080, {0, 0, 0, 0, 0, 0, 0, 0}))),  // SYNC
            FrameError::kWrongCobId);
  EXPECT_EQ(error_of(parse_emcy(frame(0x083, {0x10, 0x32}))), FrameError::kWrongLength);
}

TEST(Emcy, DescriptionsExactThenByClass) {
  EXPECT_EQ(emcy_error_description(0x0000), "error reset or no error");
  EXPECT_EQ(emcy_error_description(0x3210), "DC link over-voltage");
  EXPECT_EQ(emcy_error_description(0x8130), "life guard error or heartbeat error");
  EXPECT_EQ(emcy_error_description(0x4201), "device temperature");
  EXPECT_EQ(emcy_error_description(0x5123), "device hardware");
  EXPECT_EQ(emcy_error_description(0xFF42), "device specific");
  EXPECT_EQ(emcy_error_description(0xA000), "unknown error code");
}

// ---- CiA 402 ----------------------------------------------------------------------------

TEST(Statusword, DecodesEveryStateWithTheStandardMasks) {
  struct Case {
    std::uint16_t statusword;
    Cia402State state;
  };
  // Base patterns plus noise in the bits the masks ignore (4 voltage, 7 warning, 8-15).
  for (const Case& c :
       {Case{0x0000, Cia402State::kNotReadyToSwitchOn},
        Case{0x0040, Cia402State::kSwitchOnDisabled}, Case{0x0060, Cia402State::kSwitchOnDisabled},
        Case{0x0021, Cia402State::kReadyToSwitchOn}, Case{0x0023, Cia402State::kSwitchedOn},
        Case{0x0027, Cia402State::kOperationEnabled}, Case{0x0007, Cia402State::kQuickStopActive},
        Case{0x000F, Cia402State::kFaultReactionActive},
        Case{0x002F, Cia402State::kFaultReactionActive}, Case{0x0008, Cia402State::kFault},
        Case{0x0028, Cia402State::kFault}}) {
    for (std::uint16_t noise : {0x0000, 0x0010, 0x0080, 0x1600, 0xFF90}) {
      const auto decoded = decode_statusword(c.statusword | noise);
      ASSERT_TRUE(decoded.has_value()) << std::hex << (c.statusword | noise);
      EXPECT_EQ(*decoded, c.state) << std::hex << (c.statusword | noise);
    }
  }
  EXPECT_FALSE(decode_statusword(0x0001).has_value());
  EXPECT_FALSE(decode_statusword(0x0041).has_value());
}

TEST(Statusword, EmulationBitsDecodeBackToTheirState) {
  for (Cia402State state :
       {Cia402State::kNotReadyToSwitchOn, Cia402State::kSwitchOnDisabled,
        Cia402State::kReadyToSwitchOn, Cia402State::kSwitchedOn, Cia402State::kOperationEnabled,
        Cia402State::kQuickStopActive, Cia402State::kFaultReactionActive, Cia402State::kFault}) {
    EXPECT_EQ(decode_statusword(statusword_bits(state)), state) << to_string(state);
  }
}

TEST(Controlword, CommandsDecodeByTheTableMasks) {
  EXPECT_EQ(decode_controlword(controlword::kShutdown), Cia402Command::kShutdown);
  EXPECT_EQ(decode_controlword(0x000E), Cia402Command::kShutdown);
  EXPECT_EQ(decode_controlword(controlword::kSwitchOn), Cia402Command::kSwitchOn);
  EXPECT_EQ(decode_controlword(controlword::kEnableOperation), Cia402Command::kEnableOperation);
  EXPECT_EQ(decode_controlword(0x010F),
            Cia402Command::kEnableOperation);  // halt bit is mode specific
  EXPECT_EQ(decode_controlword(controlword::kDisableVoltage), Cia402Command::kDisableVoltage);
  EXPECT_EQ(decode_controlword(0x000D), Cia402Command::kDisableVoltage);
  EXPECT_EQ(decode_controlword(controlword::kQuickStop), Cia402Command::kQuickStop);
  EXPECT_EQ(decode_controlword(0x000B), Cia402Command::kQuickStop);
  EXPECT_EQ(decode_controlword(controlword::kFaultReset), Cia402Command::kFaultReset);
}

// ---- PDO --------------------------------------------------------------------------------

TEST(Pdo, MappingEntriesEncodeIndexSubBits) {
  EXPECT_EQ((PdoMappingEntry{0x6040, 0, 16}.encode()), 0x60400010u);
  EXPECT_EQ((PdoMappingEntry{0x60FF, 0, 32}.encode()), 0x60FF0020u);
  EXPECT_EQ(PdoMappingEntry::decode(0x606C0020), (PdoMappingEntry{0x606C, 0, 32}));
  ASSERT_EQ(rpdo1_mapping().size(), 2u);
  EXPECT_EQ(rpdo1_mapping()[0].encode(), 0x60400010u);
  EXPECT_EQ(rpdo1_mapping()[1].encode(), 0x60FF0020u);
  ASSERT_EQ(tpdo1_mapping().size(), 2u);
  EXPECT_EQ(tpdo1_mapping()[0].encode(), 0x60410010u);
  EXPECT_EQ(tpdo1_mapping()[1].encode(), 0x606C0020u);
}

TEST(Pdo, Rpdo1IsControlwordThenTargetVelocity) {
  EXPECT_EQ(make_rpdo1(1, {0x000F, 1500}), frame(0x201, {0x0F, 0x00, 0xDC, 0x05, 0x00, 0x00}));
  EXPECT_EQ(make_rpdo1(4, {0x000F, -1}), frame(0x204, {0x0F, 0x00, 0xFF, 0xFF, 0xFF, 0xFF}));
  const auto parsed = parse_rpdo1(frame(0x202, {0x06, 0x00, 0x18, 0xFC, 0xFF, 0xFF}));
  ASSERT_TRUE(parsed.has_value());
  EXPECT_EQ(parsed->controlword, 0x0006);
  EXPECT_EQ(parsed->target_velocity, -1000);
  EXPECT_EQ(error_of(parse_rpdo1(frame(0x202, {0x06, 0x00}))), FrameError::kWrongLength);
}

TEST(Pdo, Tpdo1IsStatuswordThenVelocityActual) {
  EXPECT_EQ(make_tpdo1(2, {0x0237, -2000}), frame(0x182, {0x37, 0x02, 0x30, 0xF8, 0xFF, 0xFF}));
  const auto parsed = parse_tpdo1(frame(0x183, {0x27, 0x16, 0xE8, 0x03, 0x00, 0x00}));
  ASSERT_TRUE(parsed.has_value());
  EXPECT_EQ(parsed->statusword, 0x1627);
  EXPECT_EQ(parsed->velocity_actual, 1000);
  EXPECT_EQ(error_of(parse_tpdo1(frame(0x283, {0x27, 0x16, 0xE8, 0x03, 0x00, 0x00}))),
            FrameError::kWrongCobId);
  EXPECT_EQ(error_of(parse_tpdo1(frame(0x183, {0x27, 0x16}))), FrameError::kWrongLength);
}

TEST(Pdo, MappingProcedureFollowsCia301Order) {
  const auto writes = pdo_mapping_writes(0x1800, 0x1A00, 0x181, tpdo1_mapping(), 255, 100);
  const std::vector<SdoWrite> expected = {
      {0x1800, 1, 0x80000181, 4},  // invalidate
      {0x1A00, 0, 0, 1},           // no objects mapped
      {0x1A00, 1, 0x60410010, 4}, {0x1A00, 2, 0x606C0020, 4}, {0x1A00, 0, 2, 1},  // two objects
      {0x1800, 2, 255, 1},         // transmission type
      {0x1800, 5, 100, 2},         // event timer
      {0x1800, 1, 0x00000181, 4},  // valid again
  };
  EXPECT_EQ(writes, expected);
  const auto rpdo = pdo_mapping_writes(0x1400, 0x1600, 0x201, rpdo1_mapping(), 255);
  EXPECT_EQ(rpdo.size(), 7u);  // no event timer for an RPDO
  EXPECT_EQ(rpdo.front().value, 0x80000201u);
  EXPECT_EQ(rpdo.back().value, 0x00000201u);
}

TEST(CobId, NodeOfFunctionCode) {
  EXPECT_EQ(node_of(0x581, cob::kSdoTx), 1);
  EXPECT_EQ(node_of(0x5FF, cob::kSdoTx), 127);
  EXPECT_FALSE(node_of(0x580, cob::kSdoTx).has_value());
  EXPECT_FALSE(node_of(0x600, cob::kSdoTx).has_value());
  EXPECT_EQ(node_of(0x081, cob::kEmcy), 1);
  EXPECT_FALSE(node_of(0x080, cob::kEmcy).has_value());
}

}  // namespace
}  // namespace relay::canopen

namespace relay::canopen {
namespace {

// The test builders of can_frames.hpp: the production-backed ones (frames::) agree with the
// hand-written CiA 301 layouts (wire::), so a test using either builds the same bytes.
TEST(TestFrameBuilders, ProductionBackedBuildersMatchTheCia301Oracle) {
  namespace frames = relay::test::frames;
  namespace wire = relay::test::wire;
  for (std::uint8_t size = 1; size <= 4; ++size) {
    const std::uint32_t value = 0x89ABCDEFu & (size == 4 ? 0xFFFFFFFFu : (1u << (8 * size)) - 1);
    EXPECT_EQ(frames::sdo_upload_reply(5, 0x6041, 0, value, size),
              wire::sdo_upload_reply(5, 0x6041, 0, value, size))
        << int(size);
    EXPECT_EQ(frames::sdo_download(5, 0x6083, 1, value, size),
              wire::sdo_download(5, 0x6083, 1, value, size))
        << int(size);
  }
  EXPECT_EQ(frames::sdo_download_ack(5, 0x6040, 0), wire::sdo_download_ack(5, 0x6040, 0));
  EXPECT_EQ(frames::sdo_abort(5, 0x6060, 0, 0x06090030), wire::sdo_abort(5, 0x6060, 0, 0x06090030));
  EXPECT_EQ(frames::sdo_upload_request(5, 0x603F, 0), wire::sdo_upload_request(5, 0x603F, 0));
  EXPECT_EQ(frames::heartbeat(5, NmtState::kOperational), wire::heartbeat(5, 0x05));
  EXPECT_EQ(frames::boot_up(5), wire::heartbeat(5, 0x00));
  EXPECT_EQ(frames::nmt(NmtCommand::kResetCommunication, 5), wire::nmt(0x82, 5));
  EXPECT_EQ(frames::emcy(5, 0x2310, 0x03), wire::emcy(5, 0x2310, 0x03));
  EXPECT_EQ(frames::tpdo1(5, 0x0627, -1000), wire::word_plus_velocity(0x185, 0x0627, -1000));
  EXPECT_EQ(frames::rpdo1(5, 0x000F, 1000), wire::word_plus_velocity(0x205, 0x000F, 1000));
}

}  // namespace
}  // namespace relay::canopen
