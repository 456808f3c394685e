// The SLCAN adapter emulation: pure (bytes in, bytes out) and over a real pseudo-terminal.
#include "relay/sim_drive/slcan_adapter.hpp"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <poll.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <boost/asio/io_context.hpp>
#include <boost/asio/post.hpp>
#include <filesystem>
#include <future>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "relay/can/slcan_codec.hpp"
#include "relay/can/slcan_transport.hpp"
#include "relay/canopen/drive_bus.hpp"
#include "relay/canopen/sdo.hpp"
#include "relay/sim_drive/drive_simulator.hpp"
#include "relay/sim_drive/slcan_pty_bridge.hpp"
#include "run_until.hpp"

namespace relay::sim_drive {
namespace {

class SlcanAdapterTest : public ::testing::Test {
 protected:
  SlcanAdapterTest() { spdlog::set_level(spdlog::level::warn); }
  SlcanAdapter adapter_{[this](const can::CanFrame& frame) { transmitted_.push_back(frame); }};
  std::vector<can::CanFrame> transmitted_;
};

TEST_F(SlcanAdapterTest, OpenCloseAndBitrate) {
  EXPECT_EQ(adapter_.feed("S6\r"), "\r");
  EXPECT_EQ(adapter_.bitrate_bps(), 500000u);
  EXPECT_EQ(adapter_.feed("C\r"), "\a");  // already closed
  EXPECT_EQ(adapter_.feed("O\r"), "\r");
  EXPECT_TRUE(adapter_.is_open());
  EXPECT_EQ(adapter_.feed("O\r"), "\a");   // already open
  EXPECT_EQ(adapter_.feed("S4\r"), "\a");  // no reconfiguration while open
  EXPECT_EQ(adapter_.feed("C\r"), "\r");
  EXPECT_FALSE(adapter_.is_open());
  EXPECT_EQ(adapter_.feed("S4\r"), "\r");
  EXPECT_EQ(adapter_.bitrate_bps(), 125000u);
  EXPECT_EQ(adapter_.feed("S9\r"), "\a");
}

TEST_F(SlcanAdapterTest, InformationCommands) {
  EXPECT_EQ(adapter_.feed("V\r"), can::slcan::version_reply(0x10, 0x13));
  EXPECT_EQ(adapter_.feed("N\r"), can::slcan::serial_number_reply("SIM1"));
  EXPECT_EQ(adapter_.feed("F\r"), "\a");  // status flags only while open
  adapter_.feed("O\r");
  EXPECT_EQ(adapter_.feed("F\r"), can::slcan::status_flags_reply(0));
}

TEST_F(SlcanAdapterTest, TransmitOnlyWhileOpenAndAcknowledged) {
  const can::CanFrame sdo = canopen::make_sdo_upload_request(1, 0x6041, 0);
  const std::string line = can::slcan::encode_frame(sdo);
  EXPECT_EQ(adapter_.feed(line), "\a");
  EXPECT_TRUE(transmitted_.empty());
  adapter_.feed("O\r");
  EXPECT_EQ(adapter_.feed(line), "z\r");
  ASSERT_EQ(transmitted_.size(), 1u);
  EXPECT_EQ(transmitted_[0], sdo);
  can::CanFrame extended;
  extended.id = 0x12345;
  extended.extended = true;
  extended.dlc = 1;
  EXPECT_EQ(adapter_.feed(can::slcan::encode_frame(extended)), "Z\r");
  EXPECT_EQ(adapter_.feed("t1239\r"), "\a");  // dlc 9
  EXPECT_EQ(adapter_.feed("X\r"), "\a");
  EXPECT_EQ(transmitted_.size(), 2u);
}

TEST_F(SlcanAdapterTest, ListenOnlyRefusesTransmit) {
  EXPECT_EQ(adapter_.feed("L\r"), "\r");
  EXPECT_EQ(adapter_.feed("t1230\r"), "\a");
  EXPECT_TRUE(transmitted_.empty());
}

TEST_F(SlcanAdapterTest, CommandsSplitAcrossReadsAndBatched) {
  EXPECT_EQ(adapter_.feed("S"), "");
  EXPECT_EQ(adapter_.feed("6\rO"), "\r");
  EXPECT_EQ(adapter_.feed("\rt12"), "\r");
  EXPECT_EQ(adapter_.feed("31AA\rt4560\r"), "z\rz\r");
  ASSERT_EQ(transmitted_.size(), 2u);
  EXPECT_EQ(transmitted_[0].id, 0x123u);
  EXPECT_EQ(transmitted_[0].data[0], 0xAA);
  EXPECT_EQ(adapter_.feed("\r"), "");  // bare CR flushes, no reply
}

TEST_F(SlcanAdapterTest, FramesReachTheHostOnlyWhileOpen) {
  const can::CanFrame reply = canopen::make_sdo_upload_response(1, 0x6041, 0, 0x0250, 2);
  EXPECT_FALSE(adapter_.frame_to_host(reply).has_value());
  adapter_.feed("O\r");
  EXPECT_EQ(adapter_.frame_to_host(reply), can::slcan::encode_frame(reply));
  adapter_.feed("C\r");
  EXPECT_FALSE(adapter_.frame_to_host(reply).has_value());
}

TEST(SlcanAdapterConfigTest, BareCarriageReturnAck) {
  SlcanAdapterConfig config;
  config.transmit_ack_z = false;
  SlcanAdapter adapter(nullptr, config);
  adapter.feed("O\r");
  EXPECT_EQ(adapter.feed("t1230\r"), "\r");
}

// ---- Over a real pseudo-terminal ----------------------------------------------------------

// Runs the simulator and the pty bridge on their own thread, as the relay-sim-drive process
// would: SlcanTransport::open blocks its caller while it waits for the adapter's replies.
class PtyAdapterFixture : public ::testing::Test {
 protected:
  void SetUp() override {
    spdlog::set_level(spdlog::level::warn);
    link_path_ = (std::filesystem::temp_directory_path() /
                  ("relay-a1-slcan-" + std::to_string(::getpid()) + ".link"))
                     .string();
    std::promise<std::string> slave;
    auto slave_future = slave.get_future();
    thread_ = std::thread([this, &slave] {
      try {
        DriveSimulatorConfig config;
        config.tick_period = std::chrono::milliseconds(2);
        config.drive.heartbeat_ms = 20;
        DriveSimulator simulator(sim_io_, config);
        SlcanPtyBridge bridge(sim_io_, simulator, link_path_);
        simulator.start();
        slave.set_value(bridge.slave_path());
        auto guard = boost::asio::make_work_guard(sim_io_);
        sim_io_.run();
        bridge.close();
      } catch (...) {
        slave.set_exception(std::current_exception());
      }
    });
    slave_path_ = slave_future.get();
  }
  void TearDown() override {
    sim_io_.stop();
    thread_.join();
  }

  boost::asio::io_context sim_io_;
  std::thread thread_;
  std::string link_path_;
  std::string slave_path_;
};

// Reads until the accumulated text satisfies done() or a safety deadline passes.
std::string read_until(int fd, const std::function<bool(const std::string&)>& done) {
  std::string text;
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (!done(text) && std::chrono::steady_clock::now() < end) {
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, 50) <= 0) continue;
    char buffer[256];
    const ssize_t n = ::read(fd, buffer, sizeof buffer);
    if (n > 0) text.append(buffer, static_cast<std::size_t>(n));
  }
  return text;
}

// Reads until the line has been quiet for 100 ms (bounded by a safety deadline).
void drain(int fd) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (std::chrono::steady_clock::now() < end) {
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, 100) <= 0) return;
    char buffer[256];
    if (::read(fd, buffer, sizeof buffer) <= 0) return;
  }
}

std::string exchange(int fd, const std::string& command, std::size_t reply_bytes) {
  EXPECT_EQ(::write(fd, command.data(), command.size()), static_cast<ssize_t>(command.size()));
  return read_until(fd, [reply_bytes](const std::string& t) { return t.size() >= reply_bytes; });
}

TEST_F(PtyAdapterFixture, RawSerialSessionAndSdoUpload) {
  EXPECT_EQ(std::filesystem::read_symlink(link_path_).string(), slave_path_);
  const int fd = ::open(link_path_.c_str(), O_RDWR | O_NOCTTY);
  ASSERT_GE(fd, 0) << link_path_;
  EXPECT_EQ(exchange(fd, "S6\r", 1), "\r");
  EXPECT_EQ(exchange(fd, "O\r", 1), "\r");
  EXPECT_EQ(exchange(fd, "S6\r", 1), "\a");  // refused while open

  // SDO upload of 0x6041 (statusword) from node 1: acknowledgement, then the drive's reply.
  const std::string request =
      can::slcan::encode_frame(canopen::make_sdo_upload_request(1, 0x6041, 0));
  ASSERT_EQ(::write(fd, request.data(), request.size()), static_cast<ssize_t>(request.size()));
  const std::string text = read_until(fd, [](const std::string& t) {
    return t.find("t5818") != std::string::npos &&
           t.find('\r', t.find("t5818")) != std::string::npos;
  });
  EXPECT_NE(text.find("z\r"), std::string::npos) << text;
  const std::size_t start = text.find("t5818");
  ASSERT_NE(start, std::string::npos) << text;
  const std::string line = text.substr(start, text.find('\r', start) - start);
  const auto decoded = can::slcan::decode_frame(line);
  ASSERT_TRUE(decoded.has_value()) << can::slcan::describe(decoded.error(), line);
  const auto response = canopen::parse_sdo_response(decoded->frame);
  ASSERT_TRUE(response.has_value());
  EXPECT_EQ(response->kind, canopen::SdoResponse::Kind::kUploadExpedited);
  EXPECT_EQ(response->index, 0x6041);
  EXPECT_EQ(response->size_bytes, 2);
  EXPECT_EQ(canopen::decode_statusword(static_cast<std::uint16_t>(response->value)),
            canopen::Cia402State::kSwitchOnDisabled);

  // Close: OK, and the stream of heartbeats stops (a reply to V is the last thing we see).
  EXPECT_NE(exchange(fd, "C\r", 1).find('\r'), std::string::npos);
  drain(fd);  // what was already in flight before the close
  const std::string version = exchange(fd, "V\r", 6);
  EXPECT_EQ(version, can::slcan::version_reply(0x10, 0x13));
  ::close(fd);
}

// A host that closes the port without reading everything (here: SlcanTransport::close sends
// C without awaiting it) must not leave replies behind for the next session. The emulation
// notices the detach (EIO on the master) and drops them. A host that reopens within the
// emulation's detach polling (about 10 ms) can still see the previous session's last reply;
// a real host process restarts far slower, and the test leaves a realistic gap.
TEST_F(PtyAdapterFixture, SecondSessionIsNotConfusedByTheFirst) {
  for (int session = 0; session < 3; ++session) {
    boost::asio::io_context io;
    can::SlcanTransport transport(io, link_path_);
    ASSERT_NO_THROW(transport.open([](const can::CanFrame&) {},
                                   [](const std::error_code&, std::string_view) {}))
        << "session " << session;
    relay::test::run_for(io, std::chrono::milliseconds(60));  // heartbeats arrive meanwhile
    transport.close();
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
}

TEST_F(PtyAdapterFixture, DriveBusBringsUpDrivesThroughSlcanTransport) {
  boost::asio::io_context io;
  can::SlcanTransport transport(io, link_path_);
  canopen::DriveBusConfig config;
  config.drive.heartbeat_producer_ms = 20;
  config.drive.heartbeat_timeout = std::chrono::milliseconds(200);
  config.drive.tpdo1_event_timer_ms = 20;
  config.drive.profile_acceleration_rpm_per_s = 50000.0;
  canopen::DriveBus bus(io, transport, config);
  bus.open();  // C, S6, Z0, O against the emulated adapter

  std::optional<std::vector<canopen::DriveFault>> result;
  bus.bring_up([&result](const std::vector<canopen::DriveFault>& failures) { result = failures; });
  ASSERT_TRUE(relay::test::run_until(io, [&] { return result.has_value(); }));
  ASSERT_TRUE(result->empty()) << result->front().description;
  ASSERT_TRUE(bus.set_target_rpm(std::array<double, 4>{100.0, -100.0, 200.0, -200.0}));
  ASSERT_TRUE(relay::test::run_until(io, [&] {
    const auto& feedback = bus.drive(3).feedback();
    return feedback && std::abs(feedback->actual_rpm + 200.0) < 1.0;
  }));
  EXPECT_FALSE(bus.fault_latched());
  bus.stop();
  relay::test::run_for(io, std::chrono::milliseconds(50));
  bus.close();
}

}  // namespace
}  // namespace relay::sim_drive
