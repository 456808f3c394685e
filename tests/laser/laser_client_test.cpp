// The client against the simulator over TCP on 127.0.0.1, both on one io_context.
#include <gtest/gtest.h>

#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/write.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <numbers>
#include <optional>
#include <vector>

#include "laser_test_world.hpp"
#include "relay/laser/scip_client.hpp"
#include "relay/laser/scip_codec.hpp"
#include "relay/sim_laser/laser_simulator.hpp"
#include "relay/sim_world/world.hpp"
#include "run_until.hpp"

namespace relay::laser {
namespace {

using relay::sim_laser::LaserSimulator;
using relay::sim_laser::LaserSimulatorOptions;

// Runs the io_context until `done` holds or a generous safety limit passes; the limit only keeps
// a broken build from hanging, it is not what the tests measure.
using relay::test::run_until;

void drain(boost::asio::io_context& io) {
  for (int i = 0; i < 20; ++i) {
    if (io.stopped()) io.restart();
    io.run_for(std::chrono::milliseconds(5));
  }
}

class ScipClientTest : public ::testing::Test {
 protected:
  ScipClientConfig config_for(const LaserSimulator& sim) const {
    ScipClientConfig config;
    config.address = "127.0.0.1";
    config.port = sim.port();
    config.connect_timeout = std::chrono::milliseconds(500);
    // Generous: the tests share two cores with builds; the mute test shortens it explicitly.
    config.reply_timeout = std::chrono::milliseconds(1500);
    config.reconnect_initial_backoff = std::chrono::milliseconds(10);
    config.reconnect_max_backoff = std::chrono::milliseconds(40);
    return config;
  }

  // Streams from `client` into scans_ and errors_, in the order delivered.
  void record_stream(ScipClient& client) {
    client.start_streaming([this](const LaserScan& s) { scans_.push_back(s); },
                           [this](const LaserError& e) { errors_.push_back(e); });
  }

  // Stops the client and lets its QT and socket close run.
  void stop(ScipClient& client) {
    client.stop();
    drain(io_);
  }

  boost::asio::io_context io_;
  sim_world::World world_{test::wall_one_metre_ahead()};
  std::vector<LaserScan> scans_;
  std::vector<LaserError> errors_;
};

TEST_F(ScipClientTest, HandshakeReadsTheUst10lxParameters) {
  LaserSimulator sim(io_, world_, 0);
  ScipClient client(io_, config_for(sim));
  record_stream(client);
  ASSERT_TRUE(run_until(io_, [&] { return !scans_.empty(); }));
  const auto& info = client.sensor_info();
  ASSERT_TRUE(info.has_value());
  EXPECT_EQ(info->vendor, "Hokuyo Automatic Co., Ltd.");
  EXPECT_EQ(info->protocol, "SCIP 2.2");
  EXPECT_EQ(info->parameters.model, "UST-10LX");
  EXPECT_EQ(info->parameters.min_range_mm, 20U);
  EXPECT_EQ(info->parameters.max_range_mm, 30000U);
  EXPECT_EQ(info->parameters.angular_resolution, 1440);
  EXPECT_EQ(info->parameters.min_step, 0);
  EXPECT_EQ(info->parameters.max_step, 1080);
  EXPECT_EQ(info->parameters.front_step, 540);
  EXPECT_EQ(info->parameters.scan_rpm, 2400);
  EXPECT_FALSE(info->status_text.empty());
  EXPECT_EQ(sim.commands_received("SC"), 1U);
  EXPECT_EQ(sim.commands_received("BM"), 1U);
  EXPECT_EQ(sim.commands_received("TM"), 12U);  // TM0, 10 x TM1, TM2
  stop(client);
}

TEST_F(ScipClientTest, StreamsMdScansOfTheWholeField) {
  LaserSimulator sim(io_, world_, 0);
  ScipClient client(io_, config_for(sim));
  record_stream(client);
  ASSERT_TRUE(run_until(io_, [&] { return scans_.size() >= 5; }));
  EXPECT_TRUE(errors_.empty());
  for (std::size_t i = 0; i < scans_.size(); ++i) {
    const LaserScan& scan = scans_[i];
    EXPECT_EQ(scan.scan_seq, i);
    ASSERT_EQ(scan.size(), 1081U);
    EXPECT_EQ(scan.start_step, 0);
    EXPECT_EQ(scan.end_step, 1080);
    EXPECT_NEAR(scan.angle_rad(0), -135.0 * std::numbers::pi / 180.0, 1e-9);
    EXPECT_NEAR(scan.angle_rad(540), 0.0, 1e-9);
    EXPECT_NEAR(scan.angle_rad(1080), 135.0 * std::numbers::pi / 180.0, 1e-9);
    EXPECT_TRUE(scan.is_valid(540));
    EXPECT_NEAR(static_cast<double>(scan.ranges_mm[540]), 1000.0, 1.0);
    // Straight right the wall is parallel and 5 m long: nothing returns, an error code is kept.
    EXPECT_FALSE(scan.is_valid(180));
    EXPECT_LT(scan.ranges_mm[180], kMinRangeValueMm);
    EXPECT_TRUE(scan.intensities.empty());
  }
  // The sensor clock moves forward between scans_ (no wrap within a test).
  EXPECT_GT(scans_.back().sensor_timestamp_ms, scans_.front().sensor_timestamp_ms);
  EXPECT_GE(scans_.back().host_time, scans_.front().host_time);
  stop(client);
  EXPECT_EQ(sim.commands_received("QT"), 1U);
  EXPECT_EQ(sim.commands_received("MD"), 1U);
}

TEST_F(ScipClientTest, StreamsIntensitiesWithMe) {
  LaserSimulator sim(io_, world_, 0);
  ScipClientConfig config = config_for(sim);
  config.intensities = true;
  config.start_step = 500;
  config.end_step = 580;
  config.cluster = 3;
  ScipClient client(io_, config);
  record_stream(client);
  ASSERT_TRUE(run_until(io_, [&] { return scans_.size() >= 2; }));
  ASSERT_EQ(scans_[0].size(), 27U);  // 81 steps in clusters of 3
  EXPECT_EQ(scans_[0].intensities.size(), 27U);
  // Cluster 13 covers steps 539..541; its angle is the middle step, straight ahead.
  EXPECT_NEAR(scans_[0].angle_rad(13), 0.0, 1e-9);
  EXPECT_GT(scans_[0].intensities[13], 0U);
  EXPECT_EQ(sim.commands_received("ME"), 1U);
  stop(client);
}

TEST_F(ScipClientTest, ReadsASingleScanWithGd) {
  LaserSimulator sim(io_, world_, 0);
  ScipClient client(io_, config_for(sim));
  std::optional<LaserScan> scan;
  std::optional<LaserError> error;
  bool done = false;
  client.read_single_scan(
      [&](const std::optional<LaserScan>& s, const std::optional<LaserError>& e) {
        scan = s;
        error = e;
        done = true;
      });
  ASSERT_TRUE(run_until(io_, [&] { return done; }));
  ASSERT_FALSE(error.has_value()) << error->message;
  ASSERT_TRUE(scan.has_value());
  EXPECT_EQ(scan->size(), 1081U);
  EXPECT_NEAR(static_cast<double>(scan->ranges_mm[540]), 1000.0, 1.0);
  EXPECT_EQ(sim.commands_received("GD"), 1U);

  // A second single scan reuses the connection.
  done = false;
  client.read_single_scan([&](const std::optional<LaserScan>& s, const std::optional<LaserError>&) {
    scan = s;
    done = true;
  });
  ASSERT_TRUE(run_until(io_, [&] { return done; }));
  EXPECT_TRUE(scan.has_value());
  EXPECT_EQ(client.connections_established(), 1U);
  stop(client);
}

TEST_F(ScipClientTest, ReconnectsAfterADroppedConnectionAndResumesStreaming) {
  LaserSimulatorOptions options;
  options.drop_after_scans = 3;
  LaserSimulator sim(io_, world_, 0, options);
  ScipClient client(io_, config_for(sim));
  record_stream(client);
  ASSERT_TRUE(run_until(io_, [&] { return scans_.size() >= 8; }));
  EXPECT_GE(client.connections_established(), 3U);
  EXPECT_GE(sim.connections_accepted(), 3U);
  ASSERT_FALSE(errors_.empty());
  EXPECT_EQ(errors_.front().kind, LaserErrorKind::kConnectionLost);
  // Sequence numbers continue across connections: consumers see one stream.
  for (std::size_t i = 0; i < scans_.size(); ++i) EXPECT_EQ(scans_[i].scan_seq, i);
  stop(client);
}

TEST_F(ScipClientTest, AScanWithABadChecksumIsReportedAndSkipped) {
  LaserSimulatorOptions options;
  options.corrupt_every_scans = 3;
  LaserSimulator sim(io_, world_, 0, options);
  ScipClient client(io_, config_for(sim));
  record_stream(client);
  ASSERT_TRUE(run_until(io_, [&] { return scans_.size() >= 6; }));
  ASSERT_GE(errors_.size(), 2U);
  for (const auto& e : errors_) {
    EXPECT_EQ(e.kind, LaserErrorKind::kProtocol);
    EXPECT_NE(e.message.find("checksum_mismatch"), std::string::npos) << e.message;
  }
  // The stream went on over the same connection; every delivered scan is intact.
  EXPECT_EQ(client.connections_established(), 1U);
  for (const auto& scan : scans_)
    EXPECT_NEAR(static_cast<double>(scan.ranges_mm[540]), 1000.0, 1.0);
  stop(client);
}

TEST_F(ScipClientTest, ASensorThatNeverAnswersTimesOut) {
  LaserSimulatorOptions options;
  options.mute = true;
  LaserSimulator sim(io_, world_, 0, options);
  ScipClientConfig config = config_for(sim);
  config.reconnect = false;
  config.reply_timeout = std::chrono::milliseconds(200);
  ScipClient client(io_, config);
  record_stream(client);
  ASSERT_TRUE(run_until(io_, [&] { return !errors_.empty() && !client.running(); }));
  ASSERT_EQ(errors_.size(), 1U);
  EXPECT_EQ(errors_[0].kind, LaserErrorKind::kTimeout);
  EXPECT_EQ(errors_[0].command, "SCIP2.0");
  EXPECT_EQ(sim.connections_accepted(), 1U);
  stop(client);
  EXPECT_TRUE(scans_.empty()) << "a mute sensor produced a scan";
}

TEST_F(ScipClientTest, ARefusedConnectionIsReportedAndRetried) {
  std::uint16_t closed_port = 0;
  {
    boost::asio::ip::tcp::acceptor probe(
        io_, boost::asio::ip::tcp::endpoint(boost::asio::ip::make_address("127.0.0.1"), 0));
    closed_port = probe.local_endpoint().port();
  }
  ScipClientConfig config;
  config.address = "127.0.0.1";
  config.port = closed_port;
  config.reconnect_initial_backoff = std::chrono::milliseconds(5);
  config.reconnect_max_backoff = std::chrono::milliseconds(10);
  config.max_reconnect_attempts = 2;
  ScipClient client(io_, config);
  record_stream(client);
  ASSERT_TRUE(run_until(io_, [&] { return !client.running(); }));
  ASSERT_EQ(errors_.size(), 3U);  // the first attempt and two retries
  for (const auto& e : errors_) EXPECT_EQ(e.kind, LaserErrorKind::kConnectFailed);
}

TEST_F(ScipClientTest, AnErrorStatusIsSurfacedWithItsMeaning) {
  LaserSimulator sim(io_, world_, 0);
  ScipClientConfig config = config_for(sim);
  config.end_step = 1200;  // beyond AMAX
  config.reconnect = false;
  ScipClient client(io_, config);
  record_stream(client);
  ASSERT_TRUE(run_until(io_, [&] { return !client.running(); }));
  ASSERT_EQ(errors_.size(), 1U);
  EXPECT_EQ(errors_[0].kind, LaserErrorKind::kSensorStatus);
  EXPECT_EQ(errors_[0].status, "04");
  EXPECT_NE(errors_[0].message.find("end step is out of range"), std::string::npos);
  stop(client);
}

TEST_F(ScipClientTest, ASingleScanWhileStreamingIsRefused) {
  LaserSimulator sim(io_, world_, 0);
  ScipClient client(io_, config_for(sim));
  record_stream(client);
  ASSERT_TRUE(run_until(io_, [&] { return !scans_.empty(); }));
  std::optional<LaserError> error;
  client.read_single_scan(
      [&](const std::optional<LaserScan>&, const std::optional<LaserError>& e) { error = e; });
  ASSERT_TRUE(run_until(io_, [&] { return error.has_value(); }));
  EXPECT_EQ(error->kind, LaserErrorKind::kBusy);
  stop(client);
}

double ms_between(std::chrono::system_clock::time_point a,
                  std::chrono::system_clock::time_point b) {
  return std::chrono::duration<double, std::milli>(a - b).count();
}

// The TM exchange at connect maps the sensor's clock (here 12345678 ms at power-on, 50 ppm fast)
// onto the host's; every scan's step-0 time lands on the simulator's truth.
TEST_F(ScipClientTest, MapsTheSensorClockOntoTheHostClock) {
  LaserSimulatorOptions options;
  options.clock_start_ms = 12345678.0;
  options.clock_drift_ppm = 50.0;
  LaserSimulator sim(io_, world_, 0, options);
  ScipClient client(io_, config_for(sim));
  record_stream(client);
  ASSERT_TRUE(run_until(io_, [&] { return scans_.size() >= 40; }));
  stop(client);
  double worst_ms = 0.0;
  double worst_offset_ms = 0.0;
  for (const auto& scan : scans_) {
    ASSERT_TRUE(scan.sensor_time.has_value());
    ASSERT_TRUE(scan.clock_offset_ms.has_value());
    ASSERT_TRUE(scan.clock_drift_ppm.has_value());
    const auto s = static_cast<double>(scan.sensor_timestamp_ms);  // no wrap below 2^24
    const auto truth = sim.sensor_clock().host_time_of(s);
    worst_ms = std::max(worst_ms, std::abs(ms_between(*scan.sensor_time, truth)));
    // The published line evaluated at this scan, against the true host time of s.
    const double mapped = *scan.clock_offset_ms + s * (1.0 + *scan.clock_drift_ppm / 1e6);
    const double true_ms =
        std::chrono::duration<double, std::milli>(truth.time_since_epoch()).count();
    worst_offset_ms = std::max(worst_offset_ms, std::abs(mapped - true_ms));
    // The mapped step-0 time precedes the arrival: the scan is sent once complete.
    EXPECT_LT(*scan.sensor_time, scan.host_time);
  }
  std::printf(
      "clock mapping over %zu scans: worst |sensor_time - truth| %.3f ms, "
      "worst |offset line - truth| %.3f ms, drift estimate %.1f ppm\n",
      scans_.size(), worst_ms, worst_offset_ms, *scans_.back().clock_drift_ppm);
  EXPECT_LT(worst_ms, 5.0);
  EXPECT_LT(worst_offset_ms, 5.0);
}

TEST_F(ScipClientTest, UnwrapsTheSensorClockPastTwentyFourBits) {
  LaserSimulatorOptions options;
  options.clock_start_ms = kScipTimestampModulus - 300.0;  // wraps 0.3 s after power-on
  LaserSimulator sim(io_, world_, 0, options);
  ScipClient client(io_, config_for(sim));
  record_stream(client);
  ASSERT_TRUE(run_until(io_, [&] {
    return !scans_.empty() && scans_.back().sensor_timestamp_ms < 1000U && scans_.size() > 5;
  }));
  stop(client);
  const LaserScan& last = scans_.back();
  ASSERT_TRUE(last.sensor_time.has_value());
  const auto truth = sim.sensor_clock().host_time_of(kScipTimestampModulus +
                                                     static_cast<double>(last.sensor_timestamp_ms));
  EXPECT_LT(std::abs(ms_between(*last.sensor_time, truth)), 5.0);
}

TEST_F(ScipClientTest, ASensorThatRefusesTimeAdjustStillStreams) {
  LaserSimulatorOptions options;
  options.identity.supports_time_adjust = false;
  LaserSimulator sim(io_, world_, 0, options);
  ScipClient client(io_, config_for(sim));
  record_stream(client);
  ASSERT_TRUE(run_until(io_, [&] { return scans_.size() >= 3; }));
  EXPECT_TRUE(errors_.empty());
  for (const auto& scan : scans_) {
    EXPECT_FALSE(scan.sensor_time.has_value());
    EXPECT_FALSE(scan.clock_offset_ms.has_value());
    EXPECT_FALSE(scan.clock_drift_ppm.has_value());
  }
  EXPECT_EQ(sim.commands_received("TM"), 1U);  // refused at TM0, not asked again
  stop(client);
}

TEST_F(ScipClientTest, APeerThatNeverEndsAReplyIsAProtocolError) {
  // A fake "sensor" that answers with endless bytes and no blank line.
  boost::asio::ip::tcp::acceptor acceptor(
      io_, boost::asio::ip::tcp::endpoint(boost::asio::ip::make_address("127.0.0.1"), 0));
  boost::asio::ip::tcp::socket peer(io_);
  const std::string junk(8192, 'x');
  bool writing = true;
  std::function<void()> pump = [&] {
    boost::asio::async_write(peer, boost::asio::buffer(junk),
                             [&](const boost::system::error_code& ec, std::size_t) {
                               if (!ec && writing) pump();
                             });
  };
  acceptor.async_accept(peer, [&](const boost::system::error_code& ec) {
    if (!ec) pump();
  });
  ScipClientConfig config;
  config.address = "127.0.0.1";
  config.port = acceptor.local_endpoint().port();
  config.reconnect = false;
  ScipClient client(io_, config);
  record_stream(client);
  ASSERT_TRUE(run_until(io_, [&] { return !client.running(); }));
  writing = false;
  ASSERT_EQ(errors_.size(), 1U);
  EXPECT_EQ(errors_[0].kind, LaserErrorKind::kProtocol);
  EXPECT_NE(errors_[0].message.find("blank line"), std::string::npos) << errors_[0].message;
  boost::system::error_code ignored;
  peer.close(ignored);
  drain(io_);
}

}  // namespace
}  // namespace relay::laser
