// Arm commands (schema/016): their canonical bytes, pinned, and their signatures, which cover
// every field the arm acts on and never transfer to another arm, slot or kind of command.
#include <gtest/gtest.h>

#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "relay/signing/arm_command.hpp"
#include "relay/signing/command_signature.hpp"
#include "relay/signing/key_files.hpp"
#include "signing_test_support.hpp"

namespace relay::signing {
namespace {

using test::nan_with_bits;

// A pick with every field set to something other than its default.
ArmCommand sample_pick() {
  ArmCommand c;
  c.arm_id = 2;
  c.seq = 17;
  c.issued_at = TimePoint(std::chrono::microseconds(1'700'000'000'250'000));
  c.expires_at = c.issued_at + std::chrono::seconds(8);
  c.at_pick_time = c.issued_at + std::chrono::milliseconds(4'400);
  // The paper's pick of Tables 3 and 4: base 86.79 degrees, shoulder 41.70, elbow 32.01.
  c.base_deg = 86.79;
  c.shoulder_deg = 41.70;
  c.elbow_deg = 32.01;
  c.gripper = std::string(kGripperClosed);
  c.part_id = 5;
  c.rule = "pick_on_belt";
  return c;
}

void add_bytes(std::vector<std::uint8_t>& out, std::initializer_list<int> bytes) {
  for (int b : bytes) out.push_back(static_cast<std::uint8_t>(b));
}
void add_text(std::vector<std::uint8_t>& out, const std::string& text) {
  for (char ch : text) out.push_back(static_cast<std::uint8_t>(ch));
}

// A wire format like the robot's: whatever signs or verifies outside this library must produce
// these bytes.
TEST(CanonicalArmCommand, LayoutIsPinnedByteForByte) {
  ArmCommand c;
  c.arm_id = 3;
  c.seq = 258;
  c.issued_at = TimePoint(std::chrono::microseconds(1'000'000));
  c.expires_at = TimePoint(std::chrono::microseconds(2'000'000));
  c.at_pick_time = TimePoint(std::chrono::microseconds(1'500'000));
  c.base_deg = 90.0;
  c.shoulder_deg = -0.5;
  c.elbow_deg = 0.0;
  c.gripper = "open";
  c.part_id = 513;
  c.rule = "r";

  std::vector<std::uint8_t> expected;
  add_text(expected, "relay-arm-command-v1");
  add_bytes(expected, {0x00});
  add_bytes(expected, {0x00, 0x00, 0x00, 0x03});                          // arm_id
  add_bytes(expected, {0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x01, 0x02});  // seq 258
  add_bytes(expected, {0x00, 0x00, 0x00, 0x00, 0x00, 0x0f, 0x42, 0x40});  // issued_at 1 s
  add_bytes(expected, {0x00, 0x00, 0x00, 0x00, 0x00, 0x1e, 0x84, 0x80});  // expires_at 2 s
  add_bytes(expected, {0x00, 0x00, 0x00, 0x00, 0x00, 0x16, 0xe3, 0x60});  // at_pick_time 1.5 s
  add_bytes(expected, {0x40, 0x56, 0x80, 0x00, 0x00, 0x00, 0x00, 0x00});  // base 90.0
  add_bytes(expected, {0xbf, 0xe0, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00});  // shoulder -0.5
  add_bytes(expected, {0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00});  // elbow 0.0
  add_bytes(expected, {0x00, 0x00, 0x00, 0x04, 'o', 'p', 'e', 'n'});      // gripper
  add_bytes(expected, {0x01, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x02, 0x01});  // part 513
  add_bytes(expected, {0x00, 0x00, 0x00, 0x01, 'r'});                           // rule
  add_bytes(expected, {0x00, 0x00, 0x00, 0x02, 'k', '1'});                      // key id

  EXPECT_EQ(canonical_arm_command_bytes(c, "k1"), expected);
}

TEST(CanonicalArmCommand, AbsentPartIsOnePresenceByteAndNotPartZero) {
  ArmCommand with = sample_pick();
  ArmCommand without = with;
  without.part_id.reset();
  const auto a = canonical_arm_command_bytes(with, "k");
  const auto b = canonical_arm_command_bytes(without, "k");
  EXPECT_EQ(a.size(), b.size() + 8);
  ArmCommand zero = without;
  zero.part_id = 0;
  EXPECT_NE(canonical_arm_command_bytes(zero, "k"), b);
}

TEST(CanonicalArmCommand, NanTargetsAreWrittenAsTheCanonicalQuietNan) {
  ArmCommand a = sample_pick();
  a.elbow_deg = std::numeric_limits<double>::quiet_NaN();
  const auto reference = canonical_arm_command_bytes(a, "k");
  for (std::uint64_t bits : {0x7ff8000000000001ULL, 0xfff8000000000000ULL, 0x7ff0000000000001ULL}) {
    SCOPED_TRACE(bits);
    ArmCommand b = a;
    b.elbow_deg = nan_with_bits(bits);
    EXPECT_EQ(canonical_arm_command_bytes(b, "k"), reference);
  }
}

TEST(CanonicalArmCommand, HasItsOwnDomainTagAndTheRobotsBytesAreUnchanged) {
  const auto arm = canonical_arm_command_bytes(sample_pick(), "k");
  const std::string tag = "relay-arm-command-v1";
  ASSERT_GT(arm.size(), tag.size());
  EXPECT_EQ(std::string(arm.begin(), arm.begin() + static_cast<std::ptrdiff_t>(tag.size())), tag);
  EXPECT_EQ(arm[tag.size()], 0x00);
  // The robot's layout is pinned in canonical_command_test.cpp; its tag is still its own.
  const auto robot = canonical_command_bytes(test::sample_mode_command(), "k");
  EXPECT_EQ(std::string(robot.begin(), robot.begin() + 17), std::string("relay-command-v1\0", 17));
}

TEST(CanonicalArmCommand, LengthPrefixesKeepNeighbouringTextFieldsApart) {
  ArmCommand a = sample_pick();
  a.rule = "pick";
  ArmCommand b = a;
  b.rule = "pickk";
  EXPECT_NE(canonical_arm_command_bytes(a, "kk"), canonical_arm_command_bytes(b, "k"));
  ArmCommand c = a;
  c.gripper = "closedp";
  c.rule = "ick";
  EXPECT_NE(canonical_arm_command_bytes(a, "k"), canonical_arm_command_bytes(c, "k"));
}

class ArmCommandSignatureTest : public ::testing::Test {
 protected:
  ArmCommandSignatureTest()
      : pair_(generate_key_pair("cell-host")), signer_(pair_.key_id, pair_.secret_key) {
    verifier_.add_key(pair_.key_id, pair_.public_key);
  }

  ArmCommand signed_copy(ArmCommand c) const {
    signer_.sign_in_place(c);
    return c;
  }

  KeyPair pair_;
  CommandSigner signer_;
  SignatureVerifier verifier_;
};

TEST_F(ArmCommandSignatureTest, SignedArmCommandsVerify) {
  ArmCommand place = sample_pick();
  place.gripper = std::string(kGripperOpen);
  place.part_id.reset();
  for (const ArmCommand& c : {sample_pick(), place}) {
    const ArmCommand s = signed_copy(c);
    EXPECT_EQ(s.key_id, "cell-host");
    EXPECT_EQ(s.signature.size(), kSignatureBytes);
    EXPECT_EQ(verifier_.verify(s), Verification::kValid);
  }
  // sign() returns what sign_in_place stores and changes nothing; Ed25519 is deterministic.
  const ArmCommand c = sample_pick();
  const Signature signature = signer_.sign(c);
  EXPECT_TRUE(c.signature.empty());
  EXPECT_EQ(signed_copy(c).signature,
            std::vector<std::uint8_t>(signature.begin(), signature.end()));
}

TEST_F(ArmCommandSignatureTest, ChangingAnySingleFieldBreaksTheSignature) {
  verifier_.add_key("cell-host-b", pair_.public_key);  // a changed key id reaches the check
  struct Mutation {
    const char* name;
    std::function<void(ArmCommand&)> apply;
  };
  const std::vector<Mutation> mutations = {
      {"arm_id", [](ArmCommand& c) { c.arm_id += 1; }},
      {"seq", [](ArmCommand& c) { c.seq += 1; }},
      {"issued_at", [](ArmCommand& c) { c.issued_at += std::chrono::microseconds(1); }},
      {"expires_at", [](ArmCommand& c) { c.expires_at += std::chrono::seconds(60); }},
      {"at_pick_time", [](ArmCommand& c) { c.at_pick_time -= std::chrono::microseconds(1); }},
      {"base_deg", [](ArmCommand& c) { c.base_deg += 0.01; }},
      {"shoulder_deg", [](ArmCommand& c) { c.shoulder_deg = -c.shoulder_deg; }},
      {"elbow_deg", [](ArmCommand& c) { c.elbow_deg = 0.0; }},
      {"gripper", [](ArmCommand& c) { c.gripper = std::string(kGripperOpen); }},
      {"part changed", [](ArmCommand& c) { *c.part_id += 1; }},
      {"part absent", [](ArmCommand& c) { c.part_id.reset(); }},
      {"rule", [](ArmCommand& c) { c.rule = "manual"; }},
      {"key_id", [](ArmCommand& c) { c.key_id = "cell-host-b"; }},
      {"signature bit", [](ArmCommand& c) { c.signature[3] ^= 0x80; }},
  };
  const ArmCommand s = signed_copy(sample_pick());
  ASSERT_EQ(verifier_.verify(s), Verification::kValid);
  for (const Mutation& m : mutations) {
    SCOPED_TRACE(m.name);
    ArmCommand changed = s;
    m.apply(changed);
    EXPECT_EQ(verifier_.verify(changed), Verification::kBadSignature);
  }
}

TEST_F(ArmCommandSignatureTest, ASignatureDoesNotTransferToAnotherArmSlotOrRobotCommand) {
  ArmCommand for_arm_1 = sample_pick();
  for_arm_1.arm_id = 1;
  for_arm_1 = signed_copy(for_arm_1);
  ArmCommand for_arm_2 = for_arm_1;
  for_arm_2.arm_id = 2;
  for_arm_2 = signed_copy(for_arm_2);
  ASSERT_NE(for_arm_1.signature, for_arm_2.signature);

  ArmCommand replayed_arm = for_arm_2;
  replayed_arm.signature = for_arm_1.signature;
  EXPECT_EQ(verifier_.verify(replayed_arm), Verification::kBadSignature);
  ArmCommand replayed_seq = for_arm_1;
  replayed_seq.seq += 1;
  EXPECT_EQ(verifier_.verify(replayed_seq), Verification::kBadSignature);

  // The same key signs the robot's commands: neither kind's signature verifies as the other's.
  Command robot = test::sample_mode_command();
  signer_.sign_in_place(robot);
  ASSERT_EQ(verifier_.verify(robot), Verification::kValid);
  ArmCommand borrowed = for_arm_1;
  borrowed.signature = robot.signature;
  EXPECT_EQ(verifier_.verify(borrowed), Verification::kBadSignature);
  Command lent = robot;
  lent.signature = for_arm_1.signature;
  EXPECT_EQ(verifier_.verify(lent), Verification::kBadSignature);
}

TEST_F(ArmCommandSignatureTest, UnsignedUnknownAndMalformed) {
  const ArmCommand plain = sample_pick();
  EXPECT_EQ(verifier_.verify(plain), Verification::kUnsigned);
  const ArmCommand s = signed_copy(plain);
  ArmCommand unknown = s;
  unknown.key_id = "someone-else";
  EXPECT_EQ(verifier_.verify(unknown), Verification::kUnknownKey);
  for (std::size_t size : {std::size_t{0}, std::size_t{63}, std::size_t{65}}) {
    SCOPED_TRACE(size);
    ArmCommand wrong_size = s;
    wrong_size.signature.resize(size);
    EXPECT_EQ(verifier_.verify(wrong_size), Verification::kMalformed);
  }
  ArmCommand no_key_id = s;
  no_key_id.key_id.clear();
  EXPECT_EQ(verifier_.verify(no_key_id), Verification::kMalformed);
  ArmCommand long_key_id = s;
  long_key_id.key_id = std::string(kMaxKeyIdBytes + 1, 'k');
  EXPECT_EQ(verifier_.verify(long_key_id), Verification::kMalformed);
}

}  // namespace
}  // namespace relay::signing
