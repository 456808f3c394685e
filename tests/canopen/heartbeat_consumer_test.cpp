// HeartbeatConsumer and EmcyHandler on their own, on a fake clock.
#include "relay/canopen/heartbeat_consumer.hpp"

#include <gtest/gtest.h>
#include <spdlog/spdlog.h>

#include "can_frames.hpp"
#include "relay/canopen/emcy_handler.hpp"

namespace relay::canopen {
namespace {

using std::chrono::milliseconds;

const SteadyTime kStart = SteadyTime{} + std::chrono::hours(1);

TEST(HeartbeatConsumer, RecordsStatesAndTheirChanges) {
  HeartbeatConsumer consumer(milliseconds(350));
  EXPECT_FALSE(consumer.state().has_value());
  HeartbeatEvent event = consumer.handle_heartbeat(NmtState::kBootUp, kStart);
  EXPECT_FALSE(event.previous.has_value());
  EXPECT_TRUE(event.changed());
  event = consumer.handle_heartbeat(NmtState::kBootUp, kStart);  // a second boot-up
  EXPECT_EQ(event.previous, NmtState::kBootUp);
  EXPECT_FALSE(event.changed());
  event = consumer.handle_heartbeat(NmtState::kOperational, kStart);
  EXPECT_TRUE(event.changed());
  EXPECT_EQ(consumer.state(), NmtState::kOperational);
  // Not supervising: no deadline, never lost.
  EXPECT_FALSE(consumer.deadline().has_value());
  EXPECT_FALSE(consumer.tick(kStart + std::chrono::hours(1)));
}

// The supervision drive_bus_test used to watch in real time (a silent drive is a heartbeat
// fault), here to the millisecond.
TEST(HeartbeatConsumer, LostExactlyWhenTheTimeoutRunsOut) {
  HeartbeatConsumer consumer(milliseconds(350));
  consumer.start(kStart);
  EXPECT_EQ(consumer.deadline(), kStart + milliseconds(350));
  // Heartbeats every 100 ms keep it alive for as long as they come.
  SteadyTime now = kStart;
  for (int i = 0; i < 20; ++i) {
    now += milliseconds(100);
    EXPECT_FALSE(consumer.tick(now));
    consumer.handle_heartbeat(NmtState::kOperational, now);
  }
  EXPECT_FALSE(consumer.tick(now + milliseconds(349)));
  EXPECT_TRUE(consumer.tick(now + milliseconds(350)));
  // Reported once; supervision is off until started again.
  EXPECT_FALSE(consumer.supervising());
  EXPECT_FALSE(consumer.tick(now + milliseconds(1000)));
  consumer.start(now + milliseconds(1000));
  EXPECT_TRUE(consumer.tick(now + milliseconds(1350)));
}

TEST(HeartbeatConsumer, StopEndsSupervision) {
  HeartbeatConsumer consumer(milliseconds(100));
  consumer.start(kStart);
  consumer.stop();
  EXPECT_FALSE(consumer.tick(kStart + milliseconds(500)));
}

TEST(EmcyHandler, ClassifiesResetsFaultsAndStaleMessages) {
  spdlog::set_level(spdlog::level::off);
  EmcyHandler handler(2);
  const auto message = [](const can::CanFrame& frame) { return *parse_emcy(frame); };
  EmcyReport report = handler.handle(message(test::frames::emcy(2, 0x2310, 0x03)), false);
  EXPECT_EQ(report.kind, EmcyReport::Kind::kFault);
  EXPECT_EQ(report.error_code, 0x2310);
  EXPECT_EQ(report.description, "EMCY 0x2310 continuous over-current (error register 0x03)");
  report = handler.handle(message(test::frames::emcy(2, 0x3210, 0x05)), true);
  EXPECT_EQ(report.kind, EmcyReport::Kind::kStale);
  report = handler.handle(message(test::frames::emcy_error_reset(2)), false);
  EXPECT_EQ(report.kind, EmcyReport::Kind::kErrorReset);
  EXPECT_EQ(handler.faults(), 1u);
  EXPECT_EQ(handler.error_resets(), 1u);
}

}  // namespace
}  // namespace relay::canopen
