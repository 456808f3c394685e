#include <gtest/gtest.h>

#include <boost/asio/connect.hpp>
#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/read_until.hpp>
#include <boost/asio/streambuf.hpp>
#include <boost/asio/write.hpp>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <future>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "laser_test_world.hpp"
#include "relay/laser/scip_codec.hpp"
#include "relay/sim_laser/laser_simulator.hpp"
#include "relay/sim_laser/scip_line_framer.hpp"
#include "relay/sim_laser/scip_responder.hpp"
#include "relay/sim_laser/sensor_clock.hpp"
#include "relay/sim_world/world.hpp"

namespace relay::sim_laser {
namespace {

using relay::laser::KeyValues;
using relay::laser::ScanEncoding;
using relay::laser::ScipCodec;
using relay::laser::ScipLineFormat;
using relay::laser::ScipReply;

class ScipResponderTest : public ::testing::Test {
 protected:
  ScipReply reply(const std::string& command, ScipLineFormat format = ScipLineFormat::kEncoded) {
    auto outcome = responder_.handle(command, now_ms_);
    if (outcome.single_scan) {
      // The session answers a single scan with the next scan; here that scan is at now_ms_.
      outcome.reply = responder_.single_block(*outcome.single_scan, now_ms_, source_());
    }
    last_outcome_ = outcome;
    auto parsed = ScipCodec::parse_reply(outcome.reply, format);
    EXPECT_TRUE(parsed.has_value()) << command << ": " << relay::laser::describe(parsed.error());
    return parsed.value_or(ScipReply{});
  }
  KeyValues values(const std::string& command) {
    const ScipReply r = reply(command, ScipLineFormat::kKeyValue);
    EXPECT_EQ(r.status, "00");
    return ScipCodec::parse_key_values(r).value();
  }

  sim_world::World world_{test::wall_one_metre_ahead()};
  ScanSource source_ = [this] { return world_.cast_scan(); };
  ScipResponder responder_;
  ScipResponder::Outcome last_outcome_;
  std::uint32_t now_ms_ = 1234;
};

TEST_F(ScipResponderTest, PpReportsTheUst10lxParameters) {
  const KeyValues pp = values("PP");
  EXPECT_EQ(pp.at("MODL"), "UST-10LX");
  EXPECT_EQ(pp.at("DMIN"), "20");
  EXPECT_EQ(pp.at("DMAX"), "30000");
  EXPECT_EQ(pp.at("ARES"), "1440");
  EXPECT_EQ(pp.at("AMIN"), "0");
  EXPECT_EQ(pp.at("AMAX"), "1080");
  EXPECT_EQ(pp.at("AFRT"), "540");
  EXPECT_EQ(pp.at("SCAN"), "2400");
}

TEST_F(ScipResponderTest, VvAndIiDecode) {
  const KeyValues vv = values("VV");
  EXPECT_EQ(vv.at("PROD"), "UST-10LX");
  EXPECT_EQ(vv.at("PROT"), "SCIP 2.2");
  EXPECT_EQ(values("II").at("LASR"), "OFF");
  reply("BM");
  const KeyValues ii = values("II");
  EXPECT_EQ(ii.at("LASR"), "ON");
  EXPECT_EQ(ScipCodec::decode_value(ii.at("TIME")), 1234U);
}

TEST_F(ScipResponderTest, LaserCommandsAnswerWithTheirStatus) {
  EXPECT_EQ(reply("SCIP2.0").status, "0E");
  EXPECT_EQ(reply("BM").status, "00");
  EXPECT_EQ(reply("BM").status, "02");
  EXPECT_EQ(reply("QT").status, "00");
  EXPECT_TRUE(last_outcome_.stop_stream);
  EXPECT_FALSE(responder_.laser_on());
  EXPECT_EQ(reply("RS").status, "00");
  EXPECT_EQ(reply("BM;tag1").echo, "BM;tag1");
  EXPECT_EQ(reply("XX").status, "0E");
}

TEST_F(ScipResponderTest, GdNeedsTheLaserOnAndReturnsTheWorld) {
  EXPECT_EQ(reply("GD0000108001").status, "10");
  reply("BM");
  const ScipReply gd = reply("GD0000108001");
  ASSERT_EQ(gd.status, "00");
  const auto scan = ScipCodec::decode_scan(gd, ScanEncoding::kThreeChar);
  ASSERT_TRUE(scan.has_value());
  EXPECT_EQ(scan.value().timestamp_ms, 1234U);
  ASSERT_EQ(scan.value().ranges_mm.size(), 1081U);
  EXPECT_EQ(scan.value().ranges_mm, world_.cast_scan());
  EXPECT_EQ(scan.value().ranges_mm[540], 1000U);
}

TEST_F(ScipResponderTest, ClustersKeepTheMinimumValidValue) {
  reply("BM");
  const ScipReply gd = reply("GD0530055003");
  const auto scan = ScipCodec::decode_scan(gd, ScanEncoding::kThreeChar);
  ASSERT_TRUE(scan.has_value());
  ASSERT_EQ(scan.value().ranges_mm.size(), 7U);  // 21 steps / 3
  const auto full = world_.cast_scan();
  EXPECT_EQ(scan.value().ranges_mm[3], std::min({full[539], full[540], full[541]}));
}

TEST_F(ScipResponderTest, GsAndGeUseTheirEncodings) {
  reply("BM");
  const auto gs = ScipCodec::decode_scan(reply("GS0540054000"), ScanEncoding::kTwoChar);
  ASSERT_TRUE(gs.has_value());
  EXPECT_EQ(gs.value().ranges_mm, (std::vector<std::uint32_t>{1000}));
  const auto ge = ScipCodec::decode_scan(reply("GE0539054100"), ScanEncoding::kThreeCharIntensity);
  ASSERT_TRUE(ge.has_value());
  EXPECT_EQ(ge.value().ranges_mm.size(), 3U);
  EXPECT_EQ(ge.value().intensities.size(), 3U);
}

TEST_F(ScipResponderTest, MeasurementParametersAreValidated) {
  EXPECT_EQ(reply("MD00001080010").status, "0C");  // scans field missing
  EXPECT_EQ(reply("MDx000108001000").status, "01");
  EXPECT_EQ(reply("MD0000x08001000").status, "02");
  EXPECT_EQ(reply("MD00001080x1000").status, "03");
  EXPECT_EQ(reply("MD0000120001000").status, "04");
  EXPECT_EQ(reply("MD0500040001000").status, "05");
  EXPECT_EQ(reply("MD000010800100x").status, "07");
  EXPECT_EQ(reply("MD0000108001x00").status, "06");
  EXPECT_EQ(reply("MD0000108001000;aaaaaaaaaaaaaaaaa").status, "0G");
  EXPECT_EQ(reply("MD0000108001000;a%b").status, "0H");
  EXPECT_FALSE(last_outcome_.start_stream.has_value());
}

TEST_F(ScipResponderTest, MdIsAcceptedThenStreamsWithRemainingCounts) {
  const ScipReply accepted = reply("MD0000108001003;t");
  EXPECT_EQ(accepted.status, "00");
  EXPECT_EQ(accepted.echo, "MD0000108001003;t");
  ASSERT_TRUE(last_outcome_.start_stream.has_value());
  const StreamRequest request = *last_outcome_.start_stream;
  EXPECT_EQ(request.number_of_scans, 3);
  EXPECT_TRUE(responder_.laser_on());
  const auto full = world_.cast_scan();
  const std::string block = responder_.stream_block(request, 2, 77, full);
  const auto parsed = ScipCodec::parse_reply(block);
  ASSERT_TRUE(parsed.has_value());
  EXPECT_EQ(parsed.value().echo, "MD0000108001002;t");
  EXPECT_EQ(parsed.value().status, "99");
  const auto scan = ScipCodec::decode_scan(parsed.value(), ScanEncoding::kThreeChar);
  ASSERT_TRUE(scan.has_value());
  EXPECT_EQ(scan.value().timestamp_ms, 77U);
  EXPECT_EQ(scan.value().ranges_mm, full);
}

// C-42-03320B section 8.6, statuses 00..04; in adjust mode the laser is off and other
// commands are refused.
TEST_F(ScipResponderTest, TimeAdjustModeFollowsTheSpecification) {
  EXPECT_EQ(reply("TM1").status, "04");  // time asked outside the mode
  EXPECT_EQ(reply("TM2").status, "03");  // already off
  EXPECT_EQ(reply("TM3").status, "01");  // invalid control code
  EXPECT_EQ(reply("TM").status, "0C");
  EXPECT_EQ(reply("TM01").status, "0D");
  reply("BM");
  EXPECT_EQ(reply("TM0").status, "00");
  EXPECT_TRUE(responder_.time_adjust_mode());
  EXPECT_FALSE(responder_.laser_on());   // adjust mode switches the laser off
  EXPECT_EQ(reply("TM0").status, "02");  // already on
  now_ms_ = 16000000;
  const ScipReply tm1 = reply("TM1;probe");
  EXPECT_EQ(tm1.echo, "TM1;probe");
  EXPECT_EQ(tm1.status, "00");
  const auto time = ScipCodec::decode_time_reply(tm1);
  ASSERT_TRUE(time.has_value()) << relay::laser::describe(time.error());
  EXPECT_EQ(time.value(), 16000000U);
  for (const char* refused : {"GD0000108001", "MD0000108001000", "BM", "VV", "II", "QT"}) {
    EXPECT_EQ(reply(refused).status, "10") << refused;
  }
  EXPECT_FALSE(last_outcome_.start_stream.has_value());
  EXPECT_EQ(reply("TM2").status, "00");
  EXPECT_FALSE(responder_.time_adjust_mode());
  EXPECT_EQ(reply("VV", ScipLineFormat::kKeyValue).status, "00");
}

TEST_F(ScipResponderTest, TimeAdjustIsRefusedWhileStreamingAndLeftByReset) {
  reply("MD0000108001000");
  EXPECT_EQ(reply("TM0").status, "10");
  reply("QT");
  EXPECT_EQ(reply("TM0").status, "00");
  EXPECT_EQ(reply("RS").status, "00");  // a reset leaves adjust mode
  EXPECT_EQ(reply("TM1").status, "04");
}

TEST(ScipResponder, ASensorWithoutTimeAdjustAnswersTmAsUnknown) {
  SensorIdentity identity;
  identity.supports_time_adjust = false;
  ScipResponder responder(identity);
  for (const char* tm : {"TM0", "TM1", "TM2"}) {
    const auto parsed = ScipCodec::parse_reply(responder.handle(tm, 0).reply);
    ASSERT_TRUE(parsed.has_value());
    EXPECT_EQ(parsed.value().status, "0E") << tm;
  }
}

TEST_F(ScipResponderTest, RebootNeedsASecondRbWithinOneSecond) {
  now_ms_ = 100;
  EXPECT_EQ(reply("RB").status, "01");
  EXPECT_FALSE(last_outcome_.reboot);
  now_ms_ = 1500;  // 1.4 s later: the first request lapsed, this one arms again
  EXPECT_EQ(reply("RB").status, "01");
  EXPECT_FALSE(last_outcome_.reboot);
  now_ms_ = 2300;
  EXPECT_EQ(reply("RB").status, "00");
  EXPECT_TRUE(last_outcome_.reboot);
  EXPECT_EQ(reply("RT").status, "00");
  EXPECT_TRUE(last_outcome_.stop_stream);
}

TEST_F(ScipResponderTest, CommandsAUstDoesNotOfferAreUndefined) {
  for (const char* unknown : {"SS115200", "CR01", "HS1", "DB02", "XX", "S", "md0000108001000"}) {
    EXPECT_EQ(reply(unknown).status, "0E") << unknown;
  }
  EXPECT_EQ(reply("BM1").status, "0D");  // parameters where none are taken
  EXPECT_EQ(reply("VV;12345678901234567").status, "0G");
  EXPECT_EQ(reply("PP;a#b").status, "0H");
  EXPECT_EQ(values("II;tag.1_+@ x").at("MODL"), "UST-10LX");
}

TEST_F(ScipResponderTest, VvPpIiUseTheUstFormats) {
  const KeyValues vv = values("VV");
  EXPECT_EQ(vv.at("VEND"), "Hokuyo Automatic Co., Ltd.");
  EXPECT_EQ(vv.at("PROT"), "SCIP 2.2");
  EXPECT_EQ(vv.at("SERI").size(), 8U);
  EXPECT_EQ(vv.at("SERI")[0], 'H');
  EXPECT_NE(vv.at("FIRM").find(" ("), std::string::npos);
  const KeyValues ii = values("II");
  EXPECT_EQ(ii.at("MESM"), "Measuring by Sensitive Mode");
  EXPECT_EQ(ii.at("STAT"), "sensor is working normally");
  EXPECT_EQ(ii.at("SBPS"), "Ethernet 100 [Mbps]");
  EXPECT_EQ(ii.at("TIME").size(), 4U);
}

// The framer alone: the same bytes in any chunking give the same lines.
std::vector<ReceivedLine> frame(const std::string& bytes, std::size_t chunk) {
  ScipLineFramer framer;
  std::vector<ReceivedLine> lines;
  for (std::size_t at = 0; at < bytes.size(); at += chunk) {
    framer.feed(std::string_view(bytes).substr(at, chunk));
    while (auto line = framer.next_line()) lines.push_back(*line);
    EXPECT_LE(framer.pending_bytes(), relay::laser::kScipMaxCommandChars);
  }
  return lines;
}

TEST(ScipLineFramer, AnOverlongLineIsOneBadLineWhateverTheChunking) {
  const std::string junk(1536, 'x');
  const std::string tag(2000, 'a');
  const std::string bytes = junk + "QT\nVV\r\nMD0000108001000;" + tag + "\rII\n\n";
  for (std::size_t chunk : {std::size_t{1}, std::size_t{3}, std::size_t{31}, std::size_t{32},
                            std::size_t{33}, std::size_t{512}, bytes.size()}) {
    const auto lines = frame(bytes, chunk);
    ASSERT_EQ(lines.size(), 4U) << chunk;
    EXPECT_TRUE(lines[0].overlong);
    EXPECT_EQ(lines[0].text, junk.substr(0, relay::laser::kScipMaxCommandChars));
    EXPECT_FALSE(lines[1].overlong);
    EXPECT_EQ(lines[1].text, "VV");
    EXPECT_TRUE(lines[2].overlong);
    EXPECT_EQ(lines[2].text.substr(0, 16), "MD0000108001000;");
    EXPECT_EQ(lines[3].text, "II");
  }
  // Exactly the longest valid command is not over-long.
  const std::string longest = "MD0000108001000;" + std::string(16, 't');
  ASSERT_EQ(longest.size(), relay::laser::kScipMaxCommandChars);
  const auto lines = frame(longest + "\n", 5);
  ASSERT_EQ(lines.size(), 1U);
  EXPECT_FALSE(lines[0].overlong);
  EXPECT_EQ(lines[0].text, longest);
}

TEST(ScipResponder, AnOverlongLineIsAnsweredWithItsStatus) {
  ScipResponder responder;
  const auto parsed = ScipCodec::parse_reply(responder.handle_overlong("xxxx").reply);
  ASSERT_TRUE(parsed.has_value());
  EXPECT_EQ(parsed.value().echo, "xxxx");
  EXPECT_EQ(parsed.value().status, "0G");
}

TEST(SensorClock, RunsWithItsOffsetAndDriftAndScansOnItsOwnSchedule) {
  const auto power_on = std::chrono::steady_clock::time_point{} + std::chrono::hours(1);
  const auto power_on_system = std::chrono::system_clock::time_point{} + std::chrono::hours(2);
  const SensorClock clock(12345678.0, 50.0, std::chrono::milliseconds(25), power_on,
                          power_on_system);
  EXPECT_EQ(clock.timestamp_at(power_on), 12345678U);
  // 100 s of host time are 100.005 s of sensor time at +50 ppm.
  EXPECT_EQ(clock.timestamp_at(power_on + std::chrono::seconds(100)), 12345678U + 100005U);
  const auto error =
      clock.host_time_of(12345678.0 + 100005.0) - (power_on_system + std::chrono::seconds(100));
  EXPECT_LE(std::chrono::abs(error), std::chrono::microseconds(1));
  EXPECT_EQ(clock.next_scan_after(power_on), 1);
  EXPECT_EQ(clock.next_scan_after(power_on + std::chrono::milliseconds(25)), 2);
  EXPECT_EQ(clock.scan_start(4), power_on + std::chrono::milliseconds(100));
  // The reported value wraps at 2^24 ms.
  const SensorClock wrapping(16777215.0, 0.0, std::chrono::milliseconds(25), power_on,
                             power_on_system);
  EXPECT_EQ(wrapping.timestamp_at(power_on + std::chrono::milliseconds(3)), 2U);
}

// The simulator over TCP: its io_context runs on a thread, the test talks with blocking sockets.
class LaserSimulatorTcpTest : public ::testing::Test {
 protected:
  void start(LaserSimulatorOptions options = {}) {
    sim_ = std::make_unique<LaserSimulator>(io_, world_, 0, options);
    thread_ = std::thread([this] { io_.run(); });
  }
  void TearDown() override {
    if (sim_) {
      boost::asio::post(io_, [this] { sim_->stop(); });
      guard_.reset();
    }
    if (thread_.joinable()) thread_.join();
  }
  boost::asio::ip::tcp::socket connect() {
    boost::asio::ip::tcp::socket socket(client_io_);
    socket.connect({boost::asio::ip::make_address("127.0.0.1"), sim_->port()});
    return socket;
  }
  // Reads simulator state on its own thread.
  template <typename T>
  T query(const std::function<T()>& read) {
    std::promise<T> result;
    boost::asio::post(io_, [&] { result.set_value(read()); });
    return result.get_future().get();
  }
  // Polls until the simulator reaches a state; the limit only keeps a broken build from hanging.
  bool wait_for(const std::function<bool()>& condition) {
    for (int i = 0; i < 2000; ++i) {
      if (query<bool>(condition)) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    return false;
  }
  std::string read_block(boost::asio::ip::tcp::socket& socket, boost::asio::streambuf& buffer) {
    const std::size_t n = boost::asio::read_until(socket, buffer, "\n\n");
    std::string block(boost::asio::buffers_begin(buffer.data()),
                      boost::asio::buffers_begin(buffer.data()) + static_cast<std::ptrdiff_t>(n));
    buffer.consume(n);
    return block;
  }

  boost::asio::io_context io_;
  boost::asio::executor_work_guard<boost::asio::io_context::executor_type> guard_ =
      boost::asio::make_work_guard(io_);
  boost::asio::io_context client_io_;
  sim_world::World world_{test::wall_one_metre_ahead()};
  std::unique_ptr<LaserSimulator> sim_;
  std::thread thread_;
};

TEST_F(LaserSimulatorTcpTest, StreamsTheRequestedNumberOfScans) {
  start();
  auto socket = connect();
  boost::asio::write(socket, boost::asio::buffer(std::string("MD0000108001003\r\n")));
  boost::asio::streambuf buffer;
  EXPECT_EQ(read_block(socket, buffer), "MD0000108001003\n00P\n\n");
  for (const char* remaining : {"02", "01", "00"}) {
    const auto reply = ScipCodec::parse_reply(read_block(socket, buffer));
    ASSERT_TRUE(reply.has_value()) << relay::laser::describe(reply.error());
    EXPECT_EQ(reply.value().echo, std::string("MD00001080010") + remaining);
    EXPECT_EQ(reply.value().status, "99");
    const auto scan = ScipCodec::decode_scan(reply.value(), ScanEncoding::kThreeChar);
    ASSERT_TRUE(scan.has_value());
    EXPECT_EQ(scan.value().ranges_mm.size(), 1081U);
    EXPECT_EQ(scan.value().ranges_mm[540], 1000U);
  }
  // After the last scan the laser is off again and the next command is answered normally.
  boost::asio::write(socket, boost::asio::buffer(std::string("GD0540054000\n")));
  const auto gd = ScipCodec::parse_reply(read_block(socket, buffer));
  ASSERT_TRUE(gd.has_value());
  EXPECT_EQ(gd.value().status, "10");
}

TEST_F(LaserSimulatorTcpTest, ServesSeveralClientsAndCleansUpDroppedOnes) {
  start();
  {
    auto first = connect();
    auto second = connect();
    boost::asio::streambuf b1;
    boost::asio::streambuf b2;
    boost::asio::write(first, boost::asio::buffer(std::string("BM\n")));
    boost::asio::write(second, boost::asio::buffer(std::string("BM\n")));
    // Each session has its own laser state: both see "laser was off".
    EXPECT_EQ(read_block(first, b1), "BM\n00P\n\n");
    EXPECT_EQ(read_block(second, b2), "BM\n00P\n\n");
  }  // both clients drop
  auto third = connect();
  boost::asio::streambuf b3;
  boost::asio::write(third, boost::asio::buffer(std::string("QT\n")));
  EXPECT_EQ(read_block(third, b3), "QT\n00P\n\n");
  EXPECT_TRUE(wait_for([this] { return sim_->session_count() == 1U; }));
  EXPECT_EQ(query<std::uint64_t>([this] { return sim_->connections_accepted(); }), 3U);
}

TEST_F(LaserSimulatorTcpTest, DropsTheConnectionAfterNScans) {
  LaserSimulatorOptions options;
  options.drop_after_scans = 2;
  start(options);
  auto socket = connect();
  boost::asio::write(socket, boost::asio::buffer(std::string("MD0000108001000\n")));
  boost::asio::streambuf buffer;
  EXPECT_EQ(ScipCodec::parse_reply(read_block(socket, buffer)).value().status, "00");
  EXPECT_EQ(ScipCodec::parse_reply(read_block(socket, buffer)).value().status, "99");
  EXPECT_EQ(ScipCodec::parse_reply(read_block(socket, buffer)).value().status, "99");
  EXPECT_THROW(read_block(socket, buffer), boost::system::system_error);  // EOF
}

TEST_F(LaserSimulatorTcpTest, AMuteSensorAcceptsButNeverAnswers) {
  LaserSimulatorOptions options;
  options.mute = true;
  start(options);
  auto socket = connect();
  boost::asio::write(socket, boost::asio::buffer(std::string("VV\nPP\n")));
  ASSERT_TRUE(wait_for([this] { return sim_->connections_accepted() == 1U; }));
  // A normal sensor answers VV within a few milliseconds; give the mute one ample time.
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  EXPECT_EQ(socket.available(), 0U);
  EXPECT_EQ(query<std::size_t>([this] { return sim_->session_count(); }), 1U);
}

TEST_F(LaserSimulatorTcpTest, AnOverlongLineGetsItsErrorWhateverTheChunking) {
  start();
  auto socket = connect();
  boost::asio::streambuf buffer;
  const std::string junk(1536, 'j');
  const std::string request = junk + "QT\nMD0000108001000;" + std::string(2000, 'a') + "\nBM\n";
  for (std::size_t chunk : {std::size_t{1}, std::size_t{7}, std::size_t{512}, request.size()}) {
    if (chunk == 1) {
      // One byte at a time is slow over TCP; the prefix alone shows it.
      for (std::size_t i = 0; i < 64; ++i) {
        boost::asio::write(socket, boost::asio::buffer(request.substr(i, 1)));
      }
      boost::asio::write(socket, boost::asio::buffer(request.substr(64)));
    } else {
      for (std::size_t at = 0; at < request.size(); at += chunk) {
        boost::asio::write(socket, boost::asio::buffer(request.substr(at, chunk)));
      }
    }
    const auto first = ScipCodec::parse_reply(read_block(socket, buffer));
    ASSERT_TRUE(first.has_value()) << chunk;
    EXPECT_EQ(first.value().status, "0G") << chunk;
    EXPECT_EQ(first.value().echo, junk.substr(0, relay::laser::kScipMaxCommandChars));
    const auto second = ScipCodec::parse_reply(read_block(socket, buffer));
    ASSERT_TRUE(second.has_value()) << chunk;
    EXPECT_EQ(second.value().status, "0G") << chunk;
    const auto third = ScipCodec::parse_reply(read_block(socket, buffer));
    ASSERT_TRUE(third.has_value()) << chunk;
    EXPECT_EQ(third.value().echo, "BM");
    boost::asio::write(socket, boost::asio::buffer(std::string("QT\n")));  // laser off again
    EXPECT_EQ(read_block(socket, buffer), "QT\n00P\n\n");
  }
  // The QT and the MD behind the junk never ran: only the explicit QTs did.
  EXPECT_EQ(query<std::uint64_t>([this] { return sim_->commands_received("QT"); }), 4U);
  EXPECT_EQ(query<std::uint64_t>([this] { return sim_->commands_received("MD"); }), 0U);
}

TEST_F(LaserSimulatorTcpTest, ScansKeepTheSensorScheduleAcrossClientsAndRequests) {
  start();
  auto first = connect();
  auto second = connect();
  boost::asio::streambuf b1;
  boost::asio::streambuf b2;
  boost::asio::write(first, boost::asio::buffer(std::string("MD0540054000005\n")));
  boost::asio::write(second, boost::asio::buffer(std::string("MD0540054000005\n")));
  read_block(first, b1);
  read_block(second, b2);
  auto stamps = [&](boost::asio::ip::tcp::socket& s, boost::asio::streambuf& b) {
    std::vector<std::uint32_t> out;
    for (int i = 0; i < 5; ++i) {
      const auto scan = ScipCodec::decode_scan(ScipCodec::parse_reply(read_block(s, b)).value(),
                                               ScanEncoding::kThreeChar);
      out.push_back(scan.value().timestamp_ms);
    }
    return out;
  };
  const auto a = stamps(first, b1);
  const auto b = stamps(second, b2);
  for (std::size_t i = 0; i < a.size(); ++i) {
    // Clock 0 at power-on, no drift: scan k starts at exactly 25 k ms.
    EXPECT_EQ(a[i] % 25U, 0U) << a[i];
    if (i > 0) {
      EXPECT_EQ(a[i] - a[i - 1], 25U);
    }
  }
  // Both clients receive the same scans of the one sensor, whatever their stream started on.
  const std::set<std::uint32_t> shared_a(a.begin(), a.end());
  std::size_t common = 0;
  for (auto stamp : b) common += shared_a.count(stamp);
  EXPECT_GE(common, 3U);

  // Repeated GD: each returns a later scan with that scan's own step-0 time.
  boost::asio::write(first, boost::asio::buffer(std::string("BM\n")));
  read_block(first, b1);
  std::uint32_t previous = a.back();
  for (int i = 0; i < 4; ++i) {
    boost::asio::write(first, boost::asio::buffer(std::string("GD0540054000\n")));
    const auto gd = ScipCodec::parse_reply(read_block(first, b1));
    ASSERT_TRUE(gd.has_value());
    ASSERT_EQ(gd.value().status, "00");
    const auto stamp =
        ScipCodec::decode_scan(gd.value(), ScanEncoding::kThreeChar).value().timestamp_ms;
    EXPECT_EQ(stamp % 25U, 0U);
    EXPECT_GE(stamp, previous + 25U);
    previous = stamp;
  }
}

TEST_F(LaserSimulatorTcpTest, ASecondRbRebootsTheSensor) {
  LaserSimulatorOptions options;
  options.clock_start_ms = 5000000;
  start(options);
  auto socket = connect();
  auto bystander = connect();
  boost::asio::streambuf buffer;
  boost::asio::streambuf other;
  boost::asio::write(bystander, boost::asio::buffer(std::string("BM\n")));
  EXPECT_EQ(read_block(bystander, other), "BM\n00P\n\n");
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  boost::asio::write(socket, boost::asio::buffer(std::string("RB\n")));
  EXPECT_EQ(read_block(socket, buffer), "RB\n01Q\n\n");
  boost::asio::write(socket, boost::asio::buffer(std::string("RB\n")));
  EXPECT_EQ(read_block(socket, buffer), "RB\n00P\n\n");
  EXPECT_THROW(read_block(socket, buffer), boost::system::system_error);    // dropped
  EXPECT_THROW(read_block(bystander, other), boost::system::system_error);  // everyone is
  EXPECT_EQ(query<std::uint64_t>([this] { return sim_->reboots(); }), 1U);
  // Back up: laser off, clock restarted from its power-on reading.
  auto again = connect();
  boost::asio::streambuf b3;
  boost::asio::write(again, boost::asio::buffer(std::string("II\n")));
  const auto ii = ScipCodec::parse_key_values(
      ScipCodec::parse_reply(read_block(again, b3), ScipLineFormat::kKeyValue).value());
  EXPECT_EQ(ii.value().at("LASR"), "OFF");
  const auto time = ScipCodec::decode_value(ii.value().at("TIME"));
  ASSERT_TRUE(time.has_value());
  EXPECT_GE(*time, 5000000U);
  EXPECT_LT(*time, 5000000U + 250U);  // restarted, not 300 ms and more into the old cycle
}

TEST_F(LaserSimulatorTcpTest, AClientThatStopsReadingIsBoundedAndItsScansDropped) {
  LaserSimulatorOptions options;
  options.scan_period = std::chrono::milliseconds(2);  // fills the kernel's buffers quickly
  options.max_queued_bytes = 32 * 1024;
  start(options);
  boost::asio::ip::tcp::socket socket(client_io_);
  socket.open(boost::asio::ip::tcp::v4());
  socket.set_option(boost::asio::socket_base::receive_buffer_size(4096));
  socket.connect({boost::asio::ip::make_address("127.0.0.1"), sim_->port()});
  boost::asio::write(socket, boost::asio::buffer(std::string("ME0000108001000\n")));
  // Never read. The bound is for a hung test only; dropping starts within a second or two.
  bool dropping = false;
  for (int i = 0; i < 3000 && !dropping; ++i) {
    dropping = query<std::uint64_t>([this] { return sim_->scans_dropped(); }) >= 100U;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ASSERT_TRUE(dropping);
  const auto dropped_before = query<std::uint64_t>([this] { return sim_->scans_dropped(); });
  for (int i = 0; i < 20; ++i) {
    EXPECT_LE(query<std::size_t>([this] { return sim_->queued_bytes(); }),
              options.max_queued_bytes);
    std::this_thread::sleep_for(std::chrono::milliseconds(25));
  }
  EXPECT_GT(query<std::uint64_t>([this] { return sim_->scans_dropped(); }), dropped_before);
  EXPECT_EQ(query<std::size_t>([this] { return sim_->session_count(); }), 1U);  // still served
}

TEST(RelaySimLaserExecutable, BadFlagsExitWithStatusTwo) {
  const std::string exe = RELAY_SIM_LASER_EXE;
  EXPECT_EQ(WEXITSTATUS(std::system((exe + " --bogus 2>/dev/null").c_str())), 2);
  EXPECT_EQ(WEXITSTATUS(std::system((exe + " --port -3 2>/dev/null").c_str())), 2);
  EXPECT_EQ(WEXITSTATUS(std::system((exe + " --log-level loud 2>/dev/null").c_str())), 2);
  EXPECT_EQ(WEXITSTATUS(std::system((exe + " --drop-after-scans 0 2>/dev/null").c_str())), 2);
  EXPECT_EQ(WEXITSTATUS(std::system((exe + " --clock-start-ms -1 2>/dev/null").c_str())), 2);
  EXPECT_EQ(WEXITSTATUS(std::system((exe + " --clock-drift-ppm 1e6 2>/dev/null").c_str())), 2);
  EXPECT_EQ(WEXITSTATUS(std::system((exe + " --help >/dev/null").c_str())), 0);
  // A scenario that cannot be read or is not a scenario is bad input, like a bad flag.
  EXPECT_EQ(WEXITSTATUS(std::system(
                (exe + " --port 0 --scenario /nonexistent.json >/dev/null 2>&1").c_str())),
            2);
  EXPECT_EQ(WEXITSTATUS(std::system((exe + " --port 0 --scenario /tmp >/dev/null 2>&1").c_str())),
            2);
}

}  // namespace
}  // namespace relay::sim_laser
