#include "target_frames.hpp"

#include <charconv>
#include <fstream>
#include <string>
#include <string_view>

namespace relay::e2e {

namespace {

template <typename T>
bool parse(std::string_view text, T& value, int base = 10) {
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value, base);
  return ec == std::errc() && end == text.data() + text.size();
}

}  // namespace

std::vector<TargetFrame> read_target_frames(const std::filesystem::path& frame_log) {
  std::ifstream in(frame_log);
  std::vector<TargetFrame> frames;
  std::string line;
  while (std::getline(in, line)) {
    // host_time_us,cob_id,dlc,data (hex)
    const std::string_view l(line);
    const std::size_t a = l.find(',');
    const std::size_t b = a == std::string_view::npos ? a : l.find(',', a + 1);
    const std::size_t c = b == std::string_view::npos ? b : l.find(',', b + 1);
    if (c == std::string_view::npos) continue;
    TargetFrame f;
    std::uint32_t cob = 0;
    unsigned dlc = 0;
    const std::string_view data = l.substr(c + 1);
    if (!parse(l.substr(0, a), f.host_time_us) || !parse(l.substr(a + 1, b - a - 1), cob, 16) ||
        !parse(l.substr(b + 1, c - b - 1), dlc) || cob <= 0x200 || cob > 0x27F || dlc != 6 ||
        data.size() != 12) {
      continue;
    }
    std::uint32_t target = 0;
    bool hex = true;
    for (std::size_t i = 0; i < 4; ++i) {
      std::uint32_t byte = 0;
      hex = hex && parse(data.substr(4 + 2 * i, 2), byte, 16);
      target |= byte << (8 * i);  // little-endian, bytes 2..5
    }
    if (!hex) continue;
    f.node = static_cast<int>(cob - 0x200);
    f.target = static_cast<std::int32_t>(target);
    frames.push_back(f);
  }
  return frames;
}

std::int64_t count_nonzero_targets(const std::vector<TargetFrame>& frames, std::int64_t from_us,
                                   std::int64_t to_us) {
  std::int64_t n = 0;
  for (const TargetFrame& f : frames) {
    if (f.host_time_us >= from_us && f.host_time_us <= to_us && f.target != 0) ++n;
  }
  return n;
}

}  // namespace relay::e2e
