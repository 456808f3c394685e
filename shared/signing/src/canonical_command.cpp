// The byte string a command signature covers. Layout, version 1 (all integers big-endian):
//
//   "relay-command-v1" 0x00        domain tag: these bytes can never be mistaken for another
//                                  message signed with the same key, and v2 can change the rest
//   robot_id     int32             binds the signature to one robot ...
//   seq          int64             ... and to one slot of its command sequence
//   issued_at    int64             microseconds since the Unix epoch
//   expires_at   int64             microseconds since the Unix epoch
//   kind         uint32 length + bytes
//   mode_text    uint32 length + bytes
//   speed_mps    uint8 presence (0 or 1), then when present 8 bytes of IEEE-754 binary64
//   twist.vx_mps, twist.vy_mps, twist.wz_radps   8 bytes of IEEE-754 binary64 each
//   rule         uint32 length + bytes
//   key_id       uint32 length + bytes
//
// Every NaN is written as the quiet NaN 0x7ff8000000000000: the robot reads a NULL twist column
// as NaN and the payload it gets is not something the host controls. Text is length-prefixed so
// that moving bytes from one field into its neighbour changes the signed bytes. -0.0 and 0.0
// stay distinct: PostgreSQL keeps the sign, so both sides see the same bits.
//
// An arm command (schema/016_arm_commands.sql), version 1, with the same encodings:
//
//   "relay-arm-command-v1" 0x00    its own domain tag: a robot command's signature can never
//                                  verify as an arm command's, nor the reverse
//   arm_id       int32             binds the signature to one arm ...
//   seq          int64             ... and to one slot of its command sequence
//   issued_at    int64             microseconds since the Unix epoch
//   expires_at   int64             microseconds since the Unix epoch
//   at_pick_time int64             microseconds since the Unix epoch
//   base_deg, shoulder_deg, elbow_deg   8 bytes of IEEE-754 binary64 each
//   gripper      uint32 length + bytes
//   part_id      uint8 presence (0 or 1), then when present int64
//   rule         uint32 length + bytes
//   key_id       uint32 length + bytes
#include <bit>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "relay/signing/arm_command.hpp"
#include "relay/signing/command_signature.hpp"

namespace relay::signing {

namespace {

constexpr std::string_view kDomainTag = "relay-command-v1";
constexpr std::string_view kArmDomainTag = "relay-arm-command-v1";
constexpr std::uint64_t kCanonicalNan = 0x7ff8000000000000ULL;

class CanonicalWriter {
 public:
  void raw(std::string_view bytes) { out_.insert(out_.end(), bytes.begin(), bytes.end()); }
  void u8(std::uint8_t v) { out_.push_back(v); }
  void u32(std::uint32_t v) { big_endian(v, 4); }
  void u64(std::uint64_t v) { big_endian(v, 8); }
  void i32(std::int32_t v) { u32(static_cast<std::uint32_t>(v)); }
  void i64(std::int64_t v) { u64(static_cast<std::uint64_t>(v)); }
  void f64(double v) { u64(std::isnan(v) ? kCanonicalNan : std::bit_cast<std::uint64_t>(v)); }
  void text(std::string_view s) {
    if (s.size() > std::numeric_limits<std::uint32_t>::max()) {
      throw std::invalid_argument("command text field too long to sign");
    }
    u32(static_cast<std::uint32_t>(s.size()));
    raw(s);
  }
  std::vector<std::uint8_t> take() { return std::move(out_); }

 private:
  void big_endian(std::uint64_t v, int bytes) {
    for (int shift = 8 * (bytes - 1); shift >= 0; shift -= 8) {
      out_.push_back(static_cast<std::uint8_t>(v >> shift));
    }
  }
  std::vector<std::uint8_t> out_;
};

}  // namespace

std::vector<std::uint8_t> canonical_command_bytes(const Command& command, std::string_view key_id) {
  static_assert(std::numeric_limits<double>::is_iec559, "doubles must be IEEE-754 binary64");
  CanonicalWriter w;
  w.raw(kDomainTag);
  w.u8(0);
  w.i32(command.robot_id);
  w.i64(command.seq);
  w.i64(command.issued_at.time_since_epoch().count());
  w.i64(command.expires_at.time_since_epoch().count());
  w.text(command.kind);
  w.text(command.mode_text);
  w.u8(command.speed_mps ? 1 : 0);
  if (command.speed_mps) w.f64(*command.speed_mps);
  w.f64(command.twist.vx_mps);
  w.f64(command.twist.vy_mps);
  w.f64(command.twist.wz_radps);
  w.text(command.rule);
  w.text(key_id);
  return w.take();
}

std::vector<std::uint8_t> canonical_arm_command_bytes(const ArmCommand& command,
                                                      std::string_view key_id) {
  CanonicalWriter w;
  w.raw(kArmDomainTag);
  w.u8(0);
  w.i32(command.arm_id);
  w.i64(command.seq);
  w.i64(command.issued_at.time_since_epoch().count());
  w.i64(command.expires_at.time_since_epoch().count());
  w.i64(command.at_pick_time.time_since_epoch().count());
  w.f64(command.base_deg);
  w.f64(command.shoulder_deg);
  w.f64(command.elbow_deg);
  w.text(command.gripper);
  w.u8(command.part_id ? 1 : 0);
  if (command.part_id) w.i64(*command.part_id);
  w.text(command.rule);
  w.text(key_id);
  return w.take();
}

}  // namespace relay::signing
