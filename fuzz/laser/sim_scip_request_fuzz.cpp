// The simulator's request side on arbitrary bytes from a client: its line framing and the
// command interpreter. Whatever arrives, every answer is a well-formed SCIP reply with valid
// sums that echoes the line it answers.
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "relay/fuzz/check.hpp"
#include "relay/laser/scip_codec.hpp"
#include "relay/sim_laser/scip_line_framer.hpp"
#include "relay/sim_laser/scip_responder.hpp"

namespace relay::sim_laser {
namespace {

using laser::ScipCodec;
using laser::ScipLineFormat;

std::vector<std::uint32_t> full_scan() {
  std::vector<std::uint32_t> scan(1081);
  for (std::size_t i = 0; i < scan.size(); ++i)
    scan[i] = static_cast<std::uint32_t>(i * 37 % 70000);
  return scan;
}

std::vector<ReceivedLine> frame(std::string_view bytes, std::size_t chunk) {
  ScipLineFramer framer;
  std::vector<ReceivedLine> lines;
  for (std::size_t at = 0; at < bytes.size(); at += chunk) {
    framer.feed(bytes.substr(at, chunk));
    while (auto line = framer.next_line()) lines.push_back(std::move(*line));
    RELAY_FUZZ_CHECK(framer.pending_bytes() <= laser::kScipMaxCommandChars);
  }
  return lines;
}

void check_reply(const std::string& bytes, const std::string& echo) {
  const bool key_value = bytes.size() > 7 && (echo.rfind("VV", 0) == 0 ||
                                              echo.rfind("PP", 0) == 0 || echo.rfind("II", 0) == 0);
  const auto reply = ScipCodec::parse_reply(
      bytes, key_value ? ScipLineFormat::kKeyValue : ScipLineFormat::kEncoded);
  RELAY_FUZZ_CHECK(reply.has_value());
  RELAY_FUZZ_CHECK(reply.value().echo == echo);
  RELAY_FUZZ_CHECK(reply.value().status.size() == 2);
  if (key_value && reply.value().status == "00") {
    RELAY_FUZZ_CHECK(ScipCodec::parse_key_values(reply.value()).has_value());
  }
}

void check_scan_block(const std::string& bytes, const StreamRequest& request, bool stream) {
  const auto reply = ScipCodec::parse_reply(bytes);
  RELAY_FUZZ_CHECK(reply.has_value());
  RELAY_FUZZ_CHECK(reply.value().status == (stream ? "99" : "00"));
  const auto scan = ScipCodec::decode_scan(reply.value(), request.encoding);
  RELAY_FUZZ_CHECK(scan.has_value());
  const int cluster = request.cluster_count < 1 ? 1 : request.cluster_count;
  const auto expected =
      static_cast<std::size_t>((request.end_step - request.start_step + cluster) / cluster);
  RELAY_FUZZ_CHECK(scan.value().ranges_mm.size() == expected);
}

void check_requests(std::string_view bytes, std::size_t chunk) {
  const auto lines = frame(bytes, chunk);
  const auto whole = frame(bytes, bytes.size() + 1);
  RELAY_FUZZ_CHECK(lines.size() == whole.size());
  for (std::size_t i = 0; i < lines.size(); ++i) {
    RELAY_FUZZ_CHECK(lines[i].text == whole[i].text && lines[i].overlong == whole[i].overlong);
  }

  ScipResponder responder;
  const auto scan = full_scan();
  std::uint32_t now_ms = 16777000;  // wraps at 2^24 within a few hundred lines
  for (const auto& line : lines) {
    RELAY_FUZZ_CHECK(!line.text.empty());
    RELAY_FUZZ_CHECK(line.text.find_first_of("\r\n") == std::string::npos);
    RELAY_FUZZ_CHECK(line.text.size() <= laser::kScipMaxCommandChars);
    now_ms = (now_ms + 7) % laser::kScipTimestampModulus;
    const auto outcome =
        line.overlong ? responder.handle_overlong(line.text) : responder.handle(line.text, now_ms);
    if (outcome.single_scan) {
      RELAY_FUZZ_CHECK(outcome.reply.empty());
      check_scan_block(responder.single_block(*outcome.single_scan, now_ms, scan),
                       *outcome.single_scan, false);
      continue;
    }
    check_reply(outcome.reply, line.text);
    if (outcome.start_stream) {
      check_scan_block(responder.stream_block(*outcome.start_stream, 3, now_ms, scan),
                       *outcome.start_stream, true);
    }
  }
}

}  // namespace
}  // namespace relay::sim_laser

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::size_t chunk = 1 + data[0] % 64;
  relay::sim_laser::check_requests(
      std::string_view(reinterpret_cast<const char*>(data) + 1, size - 1), chunk);
  return 0;
}
