#include <gtest/gtest.h>

#include <limits>

#include "relay/signing/command_signature.hpp"
#include "signing_test_support.hpp"

namespace relay::signing {
namespace {

using test::nan_with_bits;

// The layout is a wire format (anything that signs or verifies outside this library must
// produce the same bytes), so it is pinned byte for byte here.
TEST(CanonicalCommand, LayoutIsPinnedByteForByte) {
  Command c;
  c.robot_id = 7;
  c.seq = -2;
  c.issued_at = TimePoint(std::chrono::microseconds(1'000'000));
  c.expires_at = TimePoint(std::chrono::microseconds(2'000'000));
  c.kind = "mode";
  c.mode_text = "fwd";
  c.speed_mps = 0.5;
  c = as_stored(c);
  c.rule = "r1";

  std::vector<std::uint8_t> expected;
  auto add = [&](std::initializer_list<int> bytes) {
    for (int b : bytes) expected.push_back(static_cast<std::uint8_t>(b));
  };
  for (char ch : std::string("relay-command-v1")) expected.push_back(static_cast<std::uint8_t>(ch));
  add({0x00});
  add({0x00, 0x00, 0x00, 0x07});                                // robot_id
  add({0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xfe});        // seq -2
  add({0x00, 0x00, 0x00, 0x00, 0x00, 0x0f, 0x42, 0x40});        // issued_at 1 s in us
  add({0x00, 0x00, 0x00, 0x00, 0x00, 0x1e, 0x84, 0x80});        // expires_at 2 s in us
  add({0x00, 0x00, 0x00, 0x04, 'm', 'o', 'd', 'e'});            // kind
  add({0x00, 0x00, 0x00, 0x03, 'f', 'w', 'd'});                 // mode_text
  add({0x01, 0x3f, 0xe0, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00});  // speed present, 0.5
  for (int i = 0; i < 3; ++i) add({0x7f, 0xf8, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00});  // NaN twist
  add({0x00, 0x00, 0x00, 0x02, 'r', '1'});                                            // rule
  add({0x00, 0x00, 0x00, 0x05, 'h', 'o', 's', 't', '1'});                             // key id

  EXPECT_EQ(canonical_command_bytes(c, "host1"), expected);
}

TEST(CanonicalCommand, AbsentSpeedIsOnePresenceByte) {
  Command with = test::sample_mode_command();
  Command without = with;
  without.speed_mps.reset();
  const auto a = canonical_command_bytes(with, "k");
  const auto b = canonical_command_bytes(without, "k");
  EXPECT_EQ(a.size(), b.size() + 8);
  // Absent speed and a present 0.0 must not coincide.
  Command zero = without;
  zero.speed_mps = 0.0;
  EXPECT_NE(canonical_command_bytes(zero, "k"), b);
}

TEST(CanonicalCommand, EveryNanPayloadIsWrittenAsTheCanonicalQuietNan) {
  Command a = test::sample_twist_command();
  a.twist = {std::numeric_limits<double>::quiet_NaN(), 0.0, 0.0};
  a.speed_mps = std::numeric_limits<double>::quiet_NaN();
  const auto reference = canonical_command_bytes(a, "k");
  for (std::uint64_t bits : {0x7ff8000000000001ULL, 0xfff8000000000000ULL, 0x7ff0000000000001ULL,
                             0xffffffffffffffffULL}) {
    SCOPED_TRACE(bits);
    Command b = a;
    b.twist.vx_mps = nan_with_bits(bits);
    b.speed_mps = nan_with_bits(bits);
    EXPECT_EQ(canonical_command_bytes(b, "k"), reference);
  }
  Command zero = a;
  zero.twist.vx_mps = 0.0;
  EXPECT_NE(canonical_command_bytes(zero, "k"), reference);
}

TEST(CanonicalCommand, LengthPrefixesKeepNeighbouringTextFieldsApart) {
  Command a = test::sample_mode_command();
  a.kind = "mode";
  a.mode_text = "forward";
  Command b = a;
  b.kind = "modef";
  b.mode_text = "orward";
  EXPECT_NE(canonical_command_bytes(a, "k"), canonical_command_bytes(b, "k"));
  Command c = a;
  c.rule = a.rule + "k";
  EXPECT_NE(canonical_command_bytes(a, "kk"), canonical_command_bytes(c, "k"));
}

TEST(KeyId, AcceptsOnlyShortSafeNames) {
  EXPECT_TRUE(is_valid_key_id("host-2024.a_B9"));
  EXPECT_TRUE(is_valid_key_id(std::string(64, 'a')));
  EXPECT_FALSE(is_valid_key_id(""));
  EXPECT_FALSE(is_valid_key_id(std::string(65, 'a')));
  EXPECT_FALSE(is_valid_key_id("a b"));
  EXPECT_FALSE(is_valid_key_id("a/b"));
  EXPECT_FALSE(is_valid_key_id("caf\xc3\xa9"));
  EXPECT_FALSE(is_valid_key_id(std::string("a\0b", 3)));
}

}  // namespace
}  // namespace relay::signing
