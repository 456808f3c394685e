// SdoClient on its own, on a fake clock: what it sends, when it retries, what it reports.
#include "relay/canopen/sdo_client.hpp"

#include <gtest/gtest.h>
#include <spdlog/spdlog.h>

#include <optional>
#include <vector>

#include "can_frames.hpp"
#include "relay/canopen/cia402.hpp"

namespace relay::canopen {
namespace {

namespace frames = relay::test::frames;
using std::chrono::milliseconds;

constexpr std::uint8_t kServerNode = 3;

class SdoClientTest : public ::testing::Test {
 protected:
  SdoClientTest() { spdlog::set_level(spdlog::level::off); }

  // Feeds a server reply the way the master's router does.
  bool reply(const can::CanFrame& frame) {
    const auto response = parse_sdo_response(frame);
    EXPECT_TRUE(response.has_value());
    return response && client_.handle_response(*response, now_);
  }
  void advance(milliseconds duration) {
    now_ += duration;
    client_.tick(now_);
  }
  SdoClient::Completion record() {
    return [this](const SdoOutcome& outcome) { outcomes_.push_back(outcome); };
  }
  static SdoTransfer download(std::uint16_t index, std::uint8_t sub, std::uint32_t value,
                              std::uint8_t size) {
    return SdoTransfer{SdoTransfer::Kind::kDownload, index, sub, value, size, true};
  }
  static SdoTransfer upload(std::uint16_t index, std::uint8_t sub) {
    return SdoTransfer{SdoTransfer::Kind::kUpload, index, sub, 0, 4, true};
  }

  SteadyTime now_ = SteadyTime{} + std::chrono::hours(1);
  std::vector<can::CanFrame> sent_;
  std::vector<SdoOutcome> outcomes_;
  SdoClient client_{kServerNode, [this](const can::CanFrame& f) { sent_.push_back(f); },
                    milliseconds(100), 2};
};

TEST_F(SdoClientTest, DownloadIsAcknowledged) {
  ASSERT_TRUE(client_.start(download(od::kProfileAcceleration, 0, 1500, 4), now_, record()));
  ASSERT_EQ(sent_, std::vector<can::CanFrame>{
                       frames::sdo_download(kServerNode, od::kProfileAcceleration, 0, 1500, 4)});
  EXPECT_TRUE(client_.busy());
  EXPECT_EQ(client_.deadline(), now_ + milliseconds(100));
  EXPECT_TRUE(reply(frames::sdo_download_ack(kServerNode, od::kProfileAcceleration, 0)));
  ASSERT_EQ(outcomes_.size(), 1u);
  EXPECT_EQ(outcomes_[0].status, SdoOutcome::Status::kDone);
  EXPECT_EQ(outcomes_[0].attempts, 1);
  EXPECT_FALSE(client_.busy());
  EXPECT_FALSE(client_.deadline().has_value());
}

TEST_F(SdoClientTest, UploadDeliversTheValue) {
  ASSERT_TRUE(client_.start(upload(od::kErrorCode, 0), now_, record()));
  EXPECT_EQ(sent_.back(), frames::sdo_upload_request(kServerNode, od::kErrorCode, 0));
  // An acknowledgement is no answer to an upload: still waiting.
  EXPECT_TRUE(reply(frames::sdo_download_ack(kServerNode, od::kErrorCode, 0)));
  EXPECT_TRUE(outcomes_.empty());
  EXPECT_TRUE(reply(frames::sdo_upload_reply(kServerNode, od::kErrorCode, 0, 0x2310, 2)));
  ASSERT_EQ(outcomes_.size(), 1u);
  EXPECT_EQ(outcomes_[0].status, SdoOutcome::Status::kDone);
  EXPECT_EQ(outcomes_[0].value, 0x2310u);
  EXPECT_EQ(outcomes_[0].size_bytes, 2);
}

TEST_F(SdoClientTest, OneTransferAtATime) {
  ASSERT_TRUE(client_.start(upload(od::kStatusword, 0), now_, record()));
  EXPECT_FALSE(client_.start(upload(od::kErrorCode, 0), now_, record()));
  EXPECT_EQ(sent_.size(), 1u);  // the refused one sent nothing
  // A reply for another object is not the pending transfer's: left to the caller.
  EXPECT_FALSE(reply(frames::sdo_upload_reply(kServerNode, od::kErrorCode, 0, 1, 2)));
  EXPECT_TRUE(client_.busy());
  EXPECT_TRUE(reply(frames::sdo_upload_reply(kServerNode, od::kStatusword, 0, 0x0237, 2)));
  EXPECT_TRUE(client_.start(upload(od::kErrorCode, 0), now_, record()));
}

TEST_F(SdoClientTest, NothingPendingMeansUnsolicited) {
  EXPECT_FALSE(reply(frames::sdo_download_ack(kServerNode, 0x6040, 0)));
  EXPECT_TRUE(outcomes_.empty());
}

// Moved from drive_bus_test (Cia402DriveTest.SdoTimeoutRetriesThenFails, which keeps checking
// the same through the whole master): exactly `retries` retries, each timed-out request
// aborted with 0x05040000 before the next, then a timeout failure.
TEST_F(SdoClientTest, TimeoutRetriesThenFails) {
  ASSERT_TRUE(client_.start(download(od::kRpdo1Communication, 1, 0x80000201, 4), now_, record()));
  const can::CanFrame request =
      frames::sdo_download(kServerNode, od::kRpdo1Communication, 1, 0x80000201, 4);
  const can::CanFrame abort =
      frames::sdo_client_abort(kServerNode, od::kRpdo1Communication, 1, sdo_abort::kTimeout);
  advance(milliseconds(99));
  EXPECT_EQ(sent_.size(), 1u);  // not yet
  advance(milliseconds(1));
  EXPECT_EQ(sent_, (std::vector<can::CanFrame>{request, abort, request}));
  advance(milliseconds(100));
  EXPECT_TRUE(outcomes_.empty());
  advance(milliseconds(100));
  EXPECT_EQ(sent_, (std::vector<can::CanFrame>{request, abort, request, abort, request, abort}));
  ASSERT_EQ(outcomes_.size(), 1u);
  EXPECT_EQ(outcomes_[0].status, SdoOutcome::Status::kTimedOut);
  EXPECT_EQ(outcomes_[0].abort_code, sdo_abort::kTimeout);
  EXPECT_EQ(outcomes_[0].attempts, 3);
  EXPECT_FALSE(client_.busy());
  advance(milliseconds(1000));
  EXPECT_EQ(sent_.size(), 6u);
}

TEST_F(SdoClientTest, AnswerToARetryCompletes) {
  ASSERT_TRUE(client_.start(upload(od::kModesOfOperationDisplay, 0), now_, record()));
  advance(milliseconds(100));
  EXPECT_TRUE(reply(frames::sdo_upload_reply(kServerNode, od::kModesOfOperationDisplay, 0, 3, 1)));
  ASSERT_EQ(outcomes_.size(), 1u);
  EXPECT_EQ(outcomes_[0].attempts, 2);
  EXPECT_EQ(outcomes_[0].value, 3u);
}

TEST_F(SdoClientTest, ServerAbortEndsTheTransfer) {
  ASSERT_TRUE(client_.start(download(od::kModesOfOperation, 0, 3, 1), now_, record()));
  EXPECT_TRUE(
      reply(frames::sdo_abort(kServerNode, od::kModesOfOperation, 0, sdo_abort::kInvalidValue)));
  ASSERT_EQ(outcomes_.size(), 1u);
  EXPECT_EQ(outcomes_[0].status, SdoOutcome::Status::kAborted);
  EXPECT_EQ(outcomes_[0].abort_code, sdo_abort::kInvalidValue);
  EXPECT_EQ(sent_.size(), 1u);  // nothing sent back
}

TEST_F(SdoClientTest, SegmentedUploadIsAbortedTowardsTheServer) {
  ASSERT_TRUE(client_.start(upload(0x1008, 0), now_, record()));
  // scs 2, e = 0, s = 1: a segmented upload of 0x20 bytes.
  EXPECT_TRUE(reply(relay::test::wire::sdo(0x580 + kServerNode, 0x41, 0x1008, 0, 0x20)));
  ASSERT_EQ(outcomes_.size(), 1u);
  EXPECT_EQ(outcomes_[0].status, SdoOutcome::Status::kSegmented);
  EXPECT_EQ(sent_.back(),
            frames::sdo_client_abort(kServerNode, 0x1008, 0, sdo_abort::kUnknownCommand));
}

TEST_F(SdoClientTest, UnsupervisedTransferHasNoDeadline) {
  SdoTransfer probe = upload(od::kStatusword, 0);
  probe.supervised = false;
  ASSERT_TRUE(client_.start(probe, now_, record()));
  EXPECT_FALSE(client_.deadline().has_value());
  advance(milliseconds(10000));
  EXPECT_EQ(sent_.size(), 1u);
  EXPECT_TRUE(outcomes_.empty());
}

TEST_F(SdoClientTest, CancelForgetsWithoutSendingOrCompleting) {
  ASSERT_TRUE(client_.start(upload(od::kStatusword, 0), now_, record()));
  client_.cancel();
  EXPECT_FALSE(client_.busy());
  advance(milliseconds(1000));
  EXPECT_EQ(sent_.size(), 1u);
  EXPECT_FALSE(reply(frames::sdo_upload_reply(kServerNode, od::kStatusword, 0, 0x0237, 2)));
  EXPECT_TRUE(outcomes_.empty());
}

TEST_F(SdoClientTest, RejectsBadSettings) {
  const SendFrame sink = [](const can::CanFrame&) {};
  EXPECT_THROW(SdoClient(0, sink, milliseconds(100), 1), std::invalid_argument);
  EXPECT_THROW(SdoClient(1, sink, milliseconds(0), 1), std::invalid_argument);
  EXPECT_THROW(SdoClient(1, sink, milliseconds(100), -1), std::invalid_argument);
}

}  // namespace
}  // namespace relay::canopen
