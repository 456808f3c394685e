// SlcanTransport against a scripted adapter on the master side of a real pseudo-terminal pair.
#include "relay/can/slcan_transport.hpp"

#include <fcntl.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <poll.h>
#include <pty.h>
#include <termios.h>
#include <unistd.h>

#include <atomic>
#include <boost/asio/io_context.hpp>
#include <chrono>
#include <functional>
#include <mutex>
#include <span>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "relay/can/slcan_codec.hpp"
#include "run_until.hpp"

namespace relay::can {
namespace {

using namespace std::chrono_literals;
using ::testing::ElementsAre;
using ::testing::HasSubstr;

// Plays the USB-CAN adapter: parses what the host sends with the adapter-side parser and answers
// what the script says (an empty answer means silence).
class ScriptedAdapter {
 public:
  using Script = std::function<std::string(const slcan::AdapterCommand&)>;

  static std::string well_behaved(const slcan::AdapterCommand& command) {
    if (command.kind == slcan::AdapterCommand::Kind::kTransmit) {
      return std::string(slcan::transmit_ack_reply(command.frame.extended));
    }
    return std::string(slcan::kOkReply);
  }

  explicit ScriptedAdapter(Script script = well_behaved) : script_(std::move(script)) {
    char name[128] = {};
    if (::openpty(&master_, &slave_, name, nullptr, nullptr) != 0) {
      throw std::runtime_error("openpty failed");
    }
    device_ = name;
    // No echo, no CR translation: the pty must behave like a USB CDC serial line.
    ::termios tio{};
    ::tcgetattr(slave_, &tio);
    ::cfmakeraw(&tio);
    ::tcsetattr(slave_, TCSANOW, &tio);
    thread_ = std::thread([this] { run(); });
  }

  ~ScriptedAdapter() {
    unplug();
    if (slave_ >= 0) ::close(slave_);
  }

  const std::string& device() const { return device_; }

  void write(std::string_view bytes) {
    std::lock_guard lock(write_mutex_);
    ASSERT_EQ(::write(master_, bytes.data(), bytes.size()), static_cast<ssize_t>(bytes.size()));
  }

  std::vector<std::string> lines() const {
    std::lock_guard lock(mutex_);
    return lines_;
  }
  std::size_t line_count() const {
    std::lock_guard lock(mutex_);
    return lines_.size();
  }

  // The adapter disappears: its side of the line closes.
  void unplug() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
    if (master_ >= 0) ::close(master_);
    master_ = -1;
  }

 private:
  void run() {
    slcan::LineSplitter splitter;
    char buffer[256];
    while (!stop_) {
      ::pollfd pfd{master_, POLLIN, 0};
      if (::poll(&pfd, 1, 20) <= 0 || !(pfd.revents & POLLIN)) continue;
      const ssize_t n = ::read(master_, buffer, sizeof(buffer));
      if (n <= 0) continue;
      for (const auto& line :
           splitter.feed(std::string_view(buffer, static_cast<std::size_t>(n)))) {
        {
          std::lock_guard lock(mutex_);
          lines_.push_back(line.text);
        }
        const auto command = slcan::parse_adapter_command(line.text);
        const std::string reply = command ? script_(*command) : std::string(slcan::kErrorReply);
        if (!reply.empty()) write(reply);
      }
    }
  }

  Script script_;
  int master_ = -1;
  int slave_ = -1;
  std::string device_;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  mutable std::mutex mutex_;
  std::mutex write_mutex_;
  std::vector<std::string> lines_;
};

struct ErrorRecord {
  std::error_code ec;
  std::string what;
};

class SlcanTransportTest : public ::testing::Test {
 protected:
  // Runs the io_context until the condition holds; the limit only stops a broken test hanging.
  template <typename Condition>
  bool run_until(Condition condition) {
    return relay::test::run_until(io_, condition);
  }

  void open(SlcanTransport& transport) {
    transport.open([this](const CanFrame& frame) { frames_.push_back(frame); },
                   [this](const std::error_code& ec, std::string_view what) {
                     errors_.push_back({ec, std::string(what)});
                   });
  }

  static CanFrame frame(std::uint32_t id, std::uint8_t first_byte, bool extended = false) {
    CanFrame f;
    f.id = id;
    f.extended = extended;
    f.dlc = 8;
    f.data = {first_byte, 0x41, 0x60, 0x00, 0x00, 0x00, 0x00, 0x00};
    return f;
  }

  // One frame to each of the four wheel drives' RPDO 1 (0x201-0x204), as a command sends them.
  static std::vector<CanFrame> four_wheels(std::uint8_t first_byte) {
    return {frame(0x201, first_byte), frame(0x202, first_byte), frame(0x203, first_byte),
            frame(0x204, first_byte)};
  }

  static std::string line_of(const CanFrame& f) {
    std::string line = slcan::encode_frame(f);
    line.pop_back();
    return line;
  }

  static SlcanOptions fast_timeout() {
    SlcanOptions options;
    options.reply_timeout = 200ms;
    return options;
  }

  boost::asio::io_context io_;
  std::vector<CanFrame> frames_;
  std::vector<ErrorRecord> errors_;
};

TEST_F(SlcanTransportTest, OpenSequenceClosesSetsBitrateDisablesTimestampsAndOpens) {
  ScriptedAdapter adapter;
  SlcanOptions options;
  options.bitrate_bps = 250'000;
  SlcanTransport transport(io_, adapter.device(), options);
  open(transport);
  EXPECT_THAT(adapter.lines(), ElementsAre("C", "S5", "Z0", "O"));
  EXPECT_EQ(transport.name(), "slcan:" + adapter.device() + "@250000");
  EXPECT_TRUE(errors_.empty());

  // Closing takes the adapter off the bus.
  transport.close();
  ASSERT_TRUE(run_until([&] { return adapter.line_count() == 5; }));
  EXPECT_EQ(adapter.lines().back(), "C");
}

TEST_F(SlcanTransportTest, StaleChannelCloseRejectionIsIgnored) {
  ScriptedAdapter adapter([](const slcan::AdapterCommand& command) {
    return command.kind == slcan::AdapterCommand::Kind::kClose
               ? std::string(slcan::kErrorReply)
               : ScriptedAdapter::well_behaved(command);
  });
  SlcanTransport transport(io_, adapter.device());
  EXPECT_NO_THROW(open(transport));
  EXPECT_THAT(adapter.lines(), ElementsAre("C", "S6", "Z0", "O"));
}

TEST_F(SlcanTransportTest, RejectedBitrateFailsOpenNamingTheCommand) {
  ScriptedAdapter adapter([](const slcan::AdapterCommand& command) {
    return command.kind == slcan::AdapterCommand::Kind::kSetBitrate
               ? std::string(slcan::kErrorReply)
               : ScriptedAdapter::well_behaved(command);
  });
  SlcanTransport transport(io_, adapter.device());
  try {
    open(transport);
    FAIL() << "open succeeded";
  } catch (const std::runtime_error& error) {
    EXPECT_THAT(error.what(), HasSubstr("adapter rejected 'S6' (BEL reply)"));
  }
}

TEST_F(SlcanTransportTest, SilentAdapterFailsOpenWithATimeout) {
  ScriptedAdapter adapter([](const slcan::AdapterCommand&) { return std::string(); });
  SlcanTransport transport(io_, adapter.device(), fast_timeout());
  try {
    open(transport);
    FAIL() << "open succeeded";
  } catch (const std::runtime_error& error) {
    EXPECT_THAT(error.what(), HasSubstr("adapter did not answer 'C' within 200 ms"));
  }
  EXPECT_THROW(transport.send(frame(0x601, 0x40)), std::logic_error);
}

TEST_F(SlcanTransportTest, MissingDeviceFailsOpen) {
  SlcanTransport transport(io_, "/dev/relay-no-such-adapter");
  try {
    open(transport);
    FAIL() << "open succeeded";
  } catch (const std::runtime_error& error) {
    EXPECT_THAT(error.what(), HasSubstr("slcan:/dev/relay-no-such-adapter@500000: cannot open"));
  }
}

TEST_F(SlcanTransportTest, UnsupportedBitrateIsRejectedAtConstruction) {
  SlcanOptions options;
  options.bitrate_bps = 83'333;
  EXPECT_THROW(SlcanTransport(io_, "/dev/null", options), std::invalid_argument);
}

TEST_F(SlcanTransportTest, SendsFramesInQueueOrder) {
  ScriptedAdapter adapter;
  SlcanTransport transport(io_, adapter.device());
  open(transport);
  const std::vector<CanFrame> sent = {frame(0x601, 0x40), frame(0x602, 0x40),
                                      frame(0x1234567, 0x2B, true), frame(0x000, 0x01)};
  for (const auto& f : sent) transport.send(f);
  ASSERT_TRUE(run_until([&] { return adapter.line_count() == 4 + sent.size(); }));
  const auto lines = adapter.lines();
  for (std::size_t i = 0; i < sent.size(); ++i) EXPECT_EQ(lines[4 + i], line_of(sent[i]));
  // Every acknowledgement was matched to a line; none was taken for an error.
  EXPECT_TRUE(errors_.empty());
}

TEST_F(SlcanTransportTest, ABatchIsWrittenWithinTheCallNotOneLinePerLoopTurn) {
  ScriptedAdapter adapter;
  SlcanTransport transport(io_, adapter.device());
  open(transport);
  const std::vector<CanFrame> targets = four_wheels(0x0F);
  transport.send(std::span<const CanFrame>(targets));
  // No handler has run: a write per frame would have put out only the first line by now.
  const auto limit = std::chrono::steady_clock::now() + 10s;
  while (adapter.line_count() < 4 + targets.size() && std::chrono::steady_clock::now() < limit) {
    std::this_thread::sleep_for(1ms);
  }
  const auto lines = adapter.lines();
  ASSERT_EQ(lines.size(), 4 + targets.size());
  for (std::size_t i = 0; i < targets.size(); ++i) EXPECT_EQ(lines[4 + i], line_of(targets[i]));
  // The four acknowledgements are matched to the four lines.
  io_.restart();
  io_.run_for(50ms);
  EXPECT_TRUE(errors_.empty());
  const std::vector<CanFrame> more = {frame(0x205, 0x0F)};
  transport.send(std::span<const CanFrame>(more));
  ASSERT_TRUE(run_until([&] { return adapter.line_count() == 4 + targets.size() + 1; }));
  EXPECT_TRUE(errors_.empty());
}

TEST_F(SlcanTransportTest, NoMoreThanTheWindowGoesAheadOfTheReplies) {
  // An adapter that never acknowledges frames: the window fills and the rest waits.
  ScriptedAdapter adapter([](const slcan::AdapterCommand& command) {
    return command.kind == slcan::AdapterCommand::Kind::kTransmit
               ? std::string()
               : ScriptedAdapter::well_behaved(command);
  });
  SlcanOptions options;
  options.reply_timeout = 3000ms;  // long beside the 100 ms looked at below, even on a busy machine
  options.max_in_flight = 3;
  SlcanTransport transport(io_, adapter.device(), options);
  open(transport);
  for (std::uint8_t i = 0; i < 5; ++i) transport.send(frame(0x601 + i, 0x40));
  ASSERT_TRUE(run_until([&] { return adapter.line_count() == 4 + 3; }));
  // Well within the reply timeout: nothing has released the window.
  io_.restart();
  io_.run_for(100ms);
  EXPECT_EQ(adapter.line_count(), 4u + 3u);
  EXPECT_TRUE(errors_.empty());
  // The oldest reply times out: the three unanswered lines are reported, the other two go.
  ASSERT_TRUE(run_until([&] { return adapter.line_count() == 4 + 5; }));
  ASSERT_EQ(errors_.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(errors_[i].ec, std::make_error_code(std::errc::timed_out));
    EXPECT_THAT(errors_[i].what,
                HasSubstr("no reply to '" +
                          line_of(frame(static_cast<std::uint32_t>(0x601 + i), 0x40)) + "'"));
  }
}

TEST_F(SlcanTransportTest, BelInsideABurstNamesTheLineItRejects) {
  ScriptedAdapter adapter([](const slcan::AdapterCommand& command) {
    if (command.kind == slcan::AdapterCommand::Kind::kTransmit && command.frame.id == 0x203) {
      return std::string(slcan::kErrorReply);
    }
    return ScriptedAdapter::well_behaved(command);
  });
  SlcanTransport transport(io_, adapter.device());
  open(transport);
  for (std::uint32_t id : {0x201u, 0x202u, 0x203u, 0x204u}) transport.send(frame(id, 0x0F));
  ASSERT_TRUE(run_until([&] { return adapter.line_count() == 4 + 4 && !errors_.empty(); }));
  // Let the last replies arrive: none of them may be taken for another error.
  io_.restart();
  io_.run_for(50ms);
  ASSERT_EQ(errors_.size(), 1u);
  EXPECT_EQ(errors_[0].ec, std::make_error_code(std::errc::protocol_error));
  EXPECT_THAT(errors_[0].what, HasSubstr("adapter rejected '" + line_of(frame(0x203, 0x0F)) + "'"));
}

TEST_F(SlcanTransportTest, CloseStillSendsTheQueuedFramesBeforeClosingTheChannel) {
  // A shutdown queues zero velocities and closes at once: none of them may be lost.
  ScriptedAdapter adapter;
  SlcanTransport transport(io_, adapter.device());
  open(transport);
  const std::vector<CanFrame> sent = four_wheels(0x00);
  for (const auto& f : sent) transport.send(f);
  transport.close();
  const auto limit = std::chrono::steady_clock::now() + 10s;
  while (adapter.line_count() < 4 + sent.size() + 1 && std::chrono::steady_clock::now() < limit) {
    std::this_thread::sleep_for(1ms);
  }
  const auto lines = adapter.lines();
  ASSERT_EQ(lines.size(), 4 + sent.size() + 1);
  for (std::size_t i = 0; i < sent.size(); ++i) EXPECT_EQ(lines[4 + i], line_of(sent[i]));
  EXPECT_EQ(lines.back(), "C");
}

TEST_F(SlcanTransportTest, DeliversReceivedFramesWithAndWithoutTimestamps) {
  ScriptedAdapter adapter;
  SlcanTransport transport(io_, adapter.device());
  open(transport);
  const CanFrame reply = frame(0x581, 0x4B);
  CanFrame extended;
  extended.id = 0x18FF0001;
  extended.extended = true;
  extended.dlc = 2;
  extended.data[0] = 0x11;
  extended.data[1] = 0x22;
  adapter.write(slcan::encode_frame(reply));
  // Split across writes, with a timestamp: the transport must reassemble the line.
  const std::string stamped = slcan::encode_frame(extended, 0x0100);
  adapter.write(stamped.substr(0, 5));
  adapter.write(stamped.substr(5));
  ASSERT_TRUE(run_until([&] { return frames_.size() == 2; }));
  EXPECT_EQ(frames_[0], reply);
  EXPECT_EQ(frames_[1], extended);
  EXPECT_TRUE(errors_.empty());
}

TEST_F(SlcanTransportTest, BelReplyToAFrameIsReportedAndLaterFramesStillGo) {
  ScriptedAdapter adapter([](const slcan::AdapterCommand& command) {
    if (command.kind == slcan::AdapterCommand::Kind::kTransmit && command.frame.id == 0x605) {
      return std::string(slcan::kErrorReply);
    }
    return ScriptedAdapter::well_behaved(command);
  });
  SlcanTransport transport(io_, adapter.device());
  open(transport);
  transport.send(frame(0x605, 0x40));
  transport.send(frame(0x606, 0x40));
  ASSERT_TRUE(run_until([&] { return !errors_.empty() && adapter.line_count() == 6; }));
  EXPECT_EQ(errors_[0].ec, std::make_error_code(std::errc::protocol_error));
  EXPECT_THAT(errors_[0].what, HasSubstr("adapter rejected '" + line_of(frame(0x605, 0x40)) + "'"));
  EXPECT_EQ(adapter.lines()[5], line_of(frame(0x606, 0x40)));
}

// Found by fuzz_slcan_stream (regressions/slcan_stream/bel_after_*): a BEL that followed stray
// characters was reported as a malformed line only, so the line it rejected stayed awaiting
// and took the next line's reply, and every later reply landed one line off.
TEST_F(SlcanTransportTest, BelAfterStrayCharactersStillRejectsTheOldestLine) {
  ScriptedAdapter adapter([](const slcan::AdapterCommand& command) {
    if (command.kind == slcan::AdapterCommand::Kind::kTransmit && command.frame.id == 0x605) {
      return std::string("q") + std::string(slcan::kErrorReply);  // line noise, then BEL
    }
    return ScriptedAdapter::well_behaved(command);
  });
  SlcanTransport transport(io_, adapter.device(), fast_timeout());
  open(transport);
  transport.send(frame(0x605, 0x40));
  transport.send(frame(0x606, 0x40));
  ASSERT_TRUE(run_until([&] { return errors_.size() >= 2 && adapter.line_count() == 6; }));
  // Let a reply timer that would wrongly still be armed fire: the second frame was answered.
  io_.restart();
  io_.run_for(300ms);
  ASSERT_EQ(errors_.size(), 2u) << errors_.back().what;
  EXPECT_EQ(errors_[0].ec, std::make_error_code(std::errc::bad_message));
  EXPECT_THAT(errors_[0].what, HasSubstr("in line \"q\""));
  EXPECT_EQ(errors_[1].ec, std::make_error_code(std::errc::protocol_error));
  EXPECT_THAT(errors_[1].what, HasSubstr("adapter rejected '" + line_of(frame(0x605, 0x40)) + "'"));
}

TEST_F(SlcanTransportTest, UnansweredFrameTimesOutAndTheQueueMovesOn) {
  ScriptedAdapter adapter([](const slcan::AdapterCommand& command) {
    return command.kind == slcan::AdapterCommand::Kind::kTransmit
               ? std::string()
               : ScriptedAdapter::well_behaved(command);
  });
  SlcanTransport transport(io_, adapter.device(), fast_timeout());
  open(transport);
  transport.send(frame(0x601, 0x40));
  transport.send(frame(0x602, 0x40));
  ASSERT_TRUE(run_until([&] { return errors_.size() == 2; }));
  EXPECT_EQ(errors_[0].ec, std::make_error_code(std::errc::timed_out));
  EXPECT_THAT(errors_[0].what,
              HasSubstr("no reply to '" + line_of(frame(0x601, 0x40)) + "' within 200 ms"));
  EXPECT_THAT(errors_[1].what, HasSubstr("no reply to '" + line_of(frame(0x602, 0x40)) + "'"));
}

TEST_F(SlcanTransportTest, MalformedAndUnsolicitedLinesAreReportedWithTheLine) {
  ScriptedAdapter adapter;
  SlcanTransport transport(io_, adapter.device());
  open(transport);
  adapter.write("t12G0\r");
  adapter.write("\a");
  adapter.write("t1239\r");
  ASSERT_TRUE(run_until([&] { return errors_.size() == 3; }));
  EXPECT_EQ(errors_[0].ec, std::make_error_code(std::errc::bad_message));
  EXPECT_THAT(errors_[0].what, HasSubstr("bad hex digit at offset 3 in line \"t12G0\""));
  EXPECT_EQ(errors_[1].ec, std::make_error_code(std::errc::protocol_error));
  EXPECT_THAT(errors_[1].what, HasSubstr("unsolicited error (BEL)"));
  EXPECT_THAT(errors_[2].what, HasSubstr("dlc greater than 8"));
  EXPECT_TRUE(frames_.empty());
}

TEST_F(SlcanTransportTest, AdapterGoneIsReportedAndClosesTheTransport) {
  ScriptedAdapter adapter;
  SlcanTransport transport(io_, adapter.device());
  open(transport);
  adapter.unplug();
  ASSERT_TRUE(run_until([&] { return !errors_.empty(); }));
  EXPECT_TRUE(errors_[0].ec);
  EXPECT_THAT(errors_[0].what, HasSubstr("serial port read failed"));
  EXPECT_THROW(transport.send(frame(0x601, 0x40)), std::logic_error);
}

TEST_F(SlcanTransportTest, SilentFirmwareModeAwaitsNothingAndStillReportsBel) {
  // The original CANable firmware answers nothing at all, not even the open sequence.
  ScriptedAdapter adapter([](const slcan::AdapterCommand&) { return std::string(); });
  SlcanOptions options = fast_timeout();
  options.adapter_replies = false;
  SlcanTransport transport(io_, adapter.device(), options);
  open(transport);
  const std::vector<CanFrame> sent = {frame(0x601, 0x40), frame(0x602, 0x40), frame(0x603, 0x40)};
  for (const auto& f : sent) transport.send(f);
  ASSERT_TRUE(run_until([&] { return adapter.line_count() == 4 + sent.size(); }));
  const auto lines = adapter.lines();
  EXPECT_THAT(std::vector<std::string>(lines.begin(), lines.begin() + 4),
              ElementsAre("C", "S6", "Z0", "O"));
  for (std::size_t i = 0; i < sent.size(); ++i) EXPECT_EQ(lines[4 + i], line_of(sent[i]));
  // Give a (wrongly) armed reply timer twice its period to fire: silence is not an error here.
  io_.restart();
  io_.run_for(2 * options.reply_timeout);
  EXPECT_TRUE(errors_.empty()) << errors_.front().what;

  adapter.write("\a");
  ASSERT_TRUE(run_until([&] { return !errors_.empty(); }));
  ASSERT_EQ(errors_.size(), 1u);
  EXPECT_THAT(errors_[0].what, HasSubstr("unsolicited error (BEL) from adapter (last line sent: '" +
                                         line_of(sent.back()) + "')"));
}

}  // namespace
}  // namespace relay::can
