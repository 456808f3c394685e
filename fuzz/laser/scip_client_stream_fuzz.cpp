// The client's side of the wire: the bytes a "sensor" sends, in arbitrary TCP chunks, through
// the reply framer the client uses, then what the client does with each block (parse, check
// the sums, decode MD/ME scans, map timestamps with the clock estimator).
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "relay/fuzz/check.hpp"
#include "relay/laser/scip_codec.hpp"
#include "relay/laser/scip_reply_framer.hpp"
#include "relay/laser/sensor_clock_estimator.hpp"

namespace relay::laser {
namespace {

// A small budget so that the overflow path is reached by short inputs too.
constexpr std::size_t kMaxBlockBytes = 4096;

struct Framed {
  std::vector<std::string> blocks;
  std::string rest;
  bool overflowed = false;
};

// Chunk sizes come from the input's first byte, so one input explores one chunking and the
// comparison with whole-input framing shows that chunking never matters.
Framed frame(std::string_view bytes, unsigned seed) {
  ScipReplyFramer framer(kMaxBlockBytes);
  Framed out;
  std::size_t at = 0;
  unsigned state = seed * 2654435761U + 1U;
  while (at < bytes.size()) {
    state = state * 1103515245U + 12345U;
    const std::size_t chunk = seed == 0 ? bytes.size() : 1 + (state >> 16) % 97;
    framer.feed(bytes.substr(at, chunk));
    at += chunk;
    while (auto block = framer.next_block()) out.blocks.push_back(std::move(*block));
    RELAY_FUZZ_CHECK(framer.buffered_bytes() <= kMaxBlockBytes + 97 || framer.overflowed());
    if (framer.overflowed()) {
      out.overflowed = true;
      RELAY_FUZZ_CHECK(framer.buffered_bytes() == 0);
      return out;
    }
  }
  const std::size_t used = bytes.size() - framer.buffered_bytes();
  out.rest = std::string(bytes.substr(used));
  return out;
}

void handle_block(const std::string& block, SensorClockEstimator& clock, double& host_ms) {
  RELAY_FUZZ_CHECK(block.size() >= 2 && block.size() <= kMaxBlockBytes);
  RELAY_FUZZ_CHECK(block.compare(block.size() - 2, 2, "\n\n") == 0);
  RELAY_FUZZ_CHECK(block.find("\n\n") == block.size() - 2);  // the first blank line ends it
  const auto reply = ScipCodec::parse_reply(block, ScipLineFormat::kEncoded);
  if (!reply) {
    (void)describe(reply.error());
    return;
  }
  const std::string& echo = reply.value().echo;
  if (echo.rfind("TM1", 0) == 0) {
    if (const auto time = ScipCodec::decode_time_reply(reply.value())) {
      clock.begin_exchange();
      clock.add_time_sample(host_ms, host_ms + 0.5, time.value());
      RELAY_FUZZ_CHECK(clock.end_exchange());
    }
    return;
  }
  const auto command = ScipCodec::parse_scan_command(echo);
  if (!command) return;
  const ScanEncoding encoding = command->symbol[1] == 'E'   ? ScanEncoding::kThreeCharIntensity
                                : command->symbol[1] == 'S' ? ScanEncoding::kTwoChar
                                                            : ScanEncoding::kThreeChar;
  const auto scan = ScipCodec::decode_scan(reply.value(), encoding);
  if (!scan) return;
  for (auto range : scan.value().ranges_mm) {
    RELAY_FUZZ_CHECK(range <= ScipCodec::max_value(encoding == ScanEncoding::kTwoChar ? 2 : 3));
  }
  host_ms += 25.0;
  const std::int64_t s = clock.unwrap(scan.value().timestamp_ms);
  clock.add_scan(s, host_ms);
  if (const auto mapping = clock.mapping()) {
    RELAY_FUZZ_CHECK(std::isfinite(mapping->offset_ms));
    RELAY_FUZZ_CHECK(std::abs(mapping->drift_ppm) <= SensorClockEstimator::kMaxDriftPpm);
    RELAY_FUZZ_CHECK(std::isfinite(mapping->host_ms(static_cast<double>(s))));
  }
}

void check_stream(std::string_view bytes, unsigned seed) {
  const Framed chunked = frame(bytes, seed);
  const Framed whole = frame(bytes, 0);
  RELAY_FUZZ_CHECK(chunked.overflowed == whole.overflowed);
  RELAY_FUZZ_CHECK(chunked.blocks == whole.blocks);
  if (!whole.overflowed) {
    std::string joined;
    for (const auto& block : whole.blocks) joined += block;
    RELAY_FUZZ_CHECK(joined + whole.rest == bytes);  // nothing lost, nothing invented
    RELAY_FUZZ_CHECK(whole.rest.find("\n\n") == std::string::npos);
  }
  SensorClockEstimator clock;
  double host_ms = 1.7e12;
  for (const auto& block : whole.blocks) handle_block(block, clock, host_ms);
}

}  // namespace
}  // namespace relay::laser

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  relay::laser::check_stream(std::string_view(reinterpret_cast<const char*>(data) + 1, size - 1),
                             data[0]);
  return 0;
}
