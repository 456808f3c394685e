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
#include <string>
#include <thread>
#include <vector>

#include "relay/laser/scip_codec.hpp"
#include "relay/sim_laser/laser_simulator.hpp"
#include "relay/sim_laser/scip_responder.hpp"
#include "relay/sim_world/world.hpp"

namespace relay::sim_laser {
namespace {

using relay::laser::KeyValues;
using relay::laser::ScanEncoding;
using relay::laser::ScipCodec;
using relay::laser::ScipLineFormat;
using relay::laser::ScipReply;
using relay::sim_world::Scenario;
using relay::sim_world::Wall;
using relay::sim_world::World;

Scenario wall_one_metre_ahead() {
  Scenario s;
  s.walls.push_back(Wall{{1.3, -5.0}, {1.3, 5.0}});
  return s;
}

class ScipResponderTest : public ::testing::Test {
 protected:
  ScipReply reply(const std::string& command, ScipLineFormat format = ScipLineFormat::kEncoded) {
    const auto outcome = responder_.handle(command, 1234, source_);
    last_outcome_ = outcome;
    auto parsed = ScipCodec::parse_reply(outcome.reply, format);
    EXPECT_TRUE(parsed.ok()) << command << ": " << relay::laser::describe(parsed.failure());
    return parsed.ok() ? parsed.value() : ScipReply{};
  }
  KeyValues values(const std::string& command) {
    const ScipReply r = reply(command, ScipLineFormat::kKeyValue);
    EXPECT_EQ(r.status, "00");
    return ScipCodec::parse_key_values(r).value();
  }

  World world_{wall_one_metre_ahead()};
  ScanSource source_ = [this] { return world_.cast_scan(); };
  ScipResponder responder_;
  ScipResponder::Outcome last_outcome_;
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
  EXPECT_EQ(vv.at("PROT"), "SCIP 2.0");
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
  ASSERT_TRUE(scan.ok());
  EXPECT_EQ(scan.value().timestamp_ms, 1234U);
  ASSERT_EQ(scan.value().ranges_mm.size(), 1081U);
  EXPECT_EQ(scan.value().ranges_mm, world_.cast_scan());
  EXPECT_EQ(scan.value().ranges_mm[540], 1000U);
}

TEST_F(ScipResponderTest, ClustersKeepTheMinimumValidValue) {
  reply("BM");
  const ScipReply gd = reply("GD0530055003");
  const auto scan = ScipCodec::decode_scan(gd, ScanEncoding::kThreeChar);
  ASSERT_TRUE(scan.ok());
  ASSERT_EQ(scan.value().ranges_mm.size(), 7U);  // 21 steps / 3
  const auto full = world_.cast_scan();
  EXPECT_EQ(scan.value().ranges_mm[3], std::min({full[539], full[540], full[541]}));
}

TEST_F(ScipResponderTest, GsAndGeUseTheirEncodings) {
  reply("BM");
  const auto gs = ScipCodec::decode_scan(reply("GS0540054000"), ScanEncoding::kTwoChar);
  ASSERT_TRUE(gs.ok());
  EXPECT_EQ(gs.value().ranges_mm, (std::vector<std::uint32_t>{1000}));
  const auto ge = ScipCodec::decode_scan(reply("GE0539054100"), ScanEncoding::kThreeCharIntensity);
  ASSERT_TRUE(ge.ok());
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
  ASSERT_TRUE(parsed.ok());
  EXPECT_EQ(parsed.value().echo, "MD0000108001002;t");
  EXPECT_EQ(parsed.value().status, "99");
  const auto scan = ScipCodec::decode_scan(parsed.value(), ScanEncoding::kThreeChar);
  ASSERT_TRUE(scan.ok());
  EXPECT_EQ(scan.value().timestamp_ms, 77U);
  EXPECT_EQ(scan.value().ranges_mm, full);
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
  World world_{wall_one_metre_ahead()};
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
    ASSERT_TRUE(reply.ok()) << relay::laser::describe(reply.failure());
    EXPECT_EQ(reply.value().echo, std::string("MD00001080010") + remaining);
    EXPECT_EQ(reply.value().status, "99");
    const auto scan = ScipCodec::decode_scan(reply.value(), ScanEncoding::kThreeChar);
    ASSERT_TRUE(scan.ok());
    EXPECT_EQ(scan.value().ranges_mm.size(), 1081U);
    EXPECT_EQ(scan.value().ranges_mm[540], 1000U);
  }
  // After the last scan the laser is off again and the next command is answered normally.
  boost::asio::write(socket, boost::asio::buffer(std::string("GD0540054000\n")));
  const auto gd = ScipCodec::parse_reply(read_block(socket, buffer));
  ASSERT_TRUE(gd.ok());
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

TEST(RelaySimLaserExecutable, BadFlagsExitWithStatusTwo) {
  const std::string exe = RELAY_SIM_LASER_EXE;
  EXPECT_EQ(WEXITSTATUS(std::system((exe + " --bogus 2>/dev/null").c_str())), 2);
  EXPECT_EQ(WEXITSTATUS(std::system((exe + " --port -3 2>/dev/null").c_str())), 2);
  EXPECT_EQ(WEXITSTATUS(std::system((exe + " --log-level loud 2>/dev/null").c_str())), 2);
  EXPECT_EQ(WEXITSTATUS(std::system((exe + " --drop-after-scans 0 2>/dev/null").c_str())), 2);
  EXPECT_EQ(WEXITSTATUS(std::system((exe + " --help >/dev/null").c_str())), 0);
  EXPECT_EQ(WEXITSTATUS(std::system(
                (exe + " --port 0 --scenario /nonexistent.json >/dev/null 2>&1").c_str())),
            1);
}

}  // namespace
}  // namespace relay::sim_laser
