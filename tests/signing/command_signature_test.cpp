#include "relay/signing/command_signature.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>

#include "relay/signing/key_files.hpp"
#include "signing_test_support.hpp"

namespace relay::signing {
namespace {

using test::nan_with_bits;

class CommandSignatureTest : public ::testing::Test {
 protected:
  CommandSignatureTest()
      : pair_(generate_key_pair("host-a")), signer_(pair_.key_id, pair_.secret_key) {
    verifier_.add_key(pair_.key_id, pair_.public_key);
  }

  Command signed_copy(Command c) const {
    signer_.sign_in_place(c);
    return c;
  }

  KeyPair pair_;
  CommandSigner signer_;
  SignatureVerifier verifier_;
};

TEST_F(CommandSignatureTest, SignedCommandsVerify) {
  for (const Command& c : {test::sample_twist_command(), test::sample_mode_command()}) {
    const Command s = signed_copy(c);
    EXPECT_EQ(s.key_id, "host-a");
    EXPECT_EQ(s.signature.size(), kSignatureBytes);
    EXPECT_EQ(verifier_.verify(s), Verification::kValid);
  }
}

TEST_F(CommandSignatureTest, SignReturnsWhatSignInPlaceStoresAndLeavesTheCommandAlone) {
  const Command c = test::sample_twist_command();
  const Signature signature = signer_.sign(c);
  EXPECT_TRUE(c.key_id.empty());
  EXPECT_TRUE(c.signature.empty());
  const Command s = signed_copy(c);
  EXPECT_EQ(s.signature, std::vector<std::uint8_t>(signature.begin(), signature.end()));
  // Ed25519 is deterministic: the same bytes sign to the same signature.
  EXPECT_EQ(signer_.sign(c), signature);
}

TEST_F(CommandSignatureTest, SignerReportsItsPublicKey) {
  EXPECT_EQ(signer_.public_key(), pair_.public_key);
  EXPECT_EQ(signer_.key_id(), "host-a");
}

TEST_F(CommandSignatureTest, ChangingAnySingleFieldBreaksTheSignature) {
  // The same public key listed under a second id, so that a changed key id reaches the
  // signature check instead of stopping at "unknown key".
  verifier_.add_key("host-b", pair_.public_key);

  struct Mutation {
    const char* name;
    std::function<void(Command&)> apply;
  };
  const std::vector<Mutation> mutations = {
      {"robot_id", [](Command& c) { c.robot_id += 1; }},
      {"seq", [](Command& c) { c.seq += 1; }},
      {"issued_at", [](Command& c) { c.issued_at += std::chrono::microseconds(1); }},
      {"expires_at", [](Command& c) { c.expires_at += std::chrono::seconds(60); }},
      {"kind", [](Command& c) { c.kind = c.kind == "twist" ? "mode" : "twist"; }},
      {"mode_text", [](Command& c) { c.mode_text += "x"; }},
      {"speed absent", [](Command& c) { c.speed_mps.reset(); }},
      {"speed changed", [](Command& c) { *c.speed_mps += 0.01; }},
      {"speed to 0", [](Command& c) { c.speed_mps = 0.0; }},
      {"twist.vx", [](Command& c) { c.twist.vx_mps = 1.0; }},
      {"twist.vy", [](Command& c) { c.twist.vy_mps = 1.0; }},
      {"twist.wz", [](Command& c) { c.twist.wz_radps = 1.0; }},
      {"rule", [](Command& c) { c.rule = "manual"; }},
      {"key_id", [](Command& c) { c.key_id = "host-b"; }},
      {"signature bit", [](Command& c) { c.signature[10] ^= 0x01; }},
  };
  for (const Command& base : {test::sample_twist_command(), test::sample_mode_command()}) {
    const Command s = signed_copy(base);
    ASSERT_EQ(verifier_.verify(s), Verification::kValid);
    for (const Mutation& m : mutations) {
      SCOPED_TRACE(std::string(base.kind) + ": " + m.name);
      Command changed = s;
      m.apply(changed);
      EXPECT_EQ(verifier_.verify(changed), Verification::kBadSignature);
    }
  }
}

TEST_F(CommandSignatureTest, AddingASpeedToACommandWithoutOneBreaksTheSignature) {
  Command c = test::sample_mode_command();
  c.speed_mps.reset();
  const Command s = signed_copy(c);
  ASSERT_EQ(verifier_.verify(s), Verification::kValid);
  for (double speed : {0.0, 0.5}) {
    Command changed = s;
    changed.speed_mps = speed;
    EXPECT_EQ(verifier_.verify(changed), Verification::kBadSignature) << speed;
  }
}

TEST_F(CommandSignatureTest, ASignatureDoesNotTransferToAnotherRobotOrSlot) {
  Command for_robot_1 = test::sample_mode_command();
  for_robot_1.robot_id = 1;
  for_robot_1 = signed_copy(for_robot_1);

  Command for_robot_2 = for_robot_1;
  for_robot_2.robot_id = 2;
  for_robot_2.signature.clear();
  for_robot_2 = signed_copy(for_robot_2);
  ASSERT_EQ(verifier_.verify(for_robot_2), Verification::kValid);
  ASSERT_NE(for_robot_1.signature, for_robot_2.signature);

  Command replayed_robot = for_robot_2;
  replayed_robot.signature = for_robot_1.signature;
  EXPECT_EQ(verifier_.verify(replayed_robot), Verification::kBadSignature);

  Command replayed_seq = for_robot_1;
  replayed_seq.seq = for_robot_1.seq + 1;  // a copy of the row into the next slot
  EXPECT_EQ(verifier_.verify(replayed_seq), Verification::kBadSignature);
}

TEST_F(CommandSignatureTest, UnsignedUnknownAndMalformed) {
  const Command plain = test::sample_mode_command();
  EXPECT_EQ(verifier_.verify(plain), Verification::kUnsigned);

  const Command s = signed_copy(plain);
  Command unknown = s;
  unknown.key_id = "someone-else";
  EXPECT_EQ(verifier_.verify(unknown), Verification::kUnknownKey);

  for (std::size_t size : {std::size_t{0}, std::size_t{63}, std::size_t{65}}) {
    SCOPED_TRACE(size);
    Command wrong_size = s;
    wrong_size.signature.resize(size);
    EXPECT_EQ(verifier_.verify(wrong_size), Verification::kMalformed);
  }
  Command no_key_id = s;
  no_key_id.key_id.clear();
  EXPECT_EQ(verifier_.verify(no_key_id), Verification::kMalformed);

  Command long_key_id = s;
  long_key_id.key_id = std::string(kMaxKeyIdBytes + 1, 'k');
  EXPECT_EQ(verifier_.verify(long_key_id), Verification::kMalformed);

  // Malformed wins over unknown: a 63-byte signature under an unlisted key is still malformed.
  Command both = unknown;
  both.signature.pop_back();
  EXPECT_EQ(verifier_.verify(both), Verification::kMalformed);
}

TEST_F(CommandSignatureTest, AnEmptyVerifierKnowsNoKey) {
  const SignatureVerifier none;
  EXPECT_TRUE(none.empty());
  EXPECT_EQ(none.verify(signed_copy(test::sample_mode_command())), Verification::kUnknownKey);
  EXPECT_EQ(none.verify(test::sample_mode_command()), Verification::kUnsigned);
}

TEST_F(CommandSignatureTest, NanPayloadsVerifyAlikeButNanIsNotZero) {
  // Signed over the quiet NaN as_stored writes; the robot may read another payload.
  const Command s = signed_copy(test::sample_mode_command());
  ASSERT_TRUE(std::isnan(s.twist.vx_mps));
  for (std::uint64_t bits : {0x7ff8000000000001ULL, 0xfff8000000000000ULL, 0x7ff4000000000000ULL}) {
    SCOPED_TRACE(bits);
    Command read_back = s;
    read_back.twist = {nan_with_bits(bits), nan_with_bits(bits), nan_with_bits(bits)};
    EXPECT_EQ(verifier_.verify(read_back), Verification::kValid);
  }
  Command zeroed = s;
  zeroed.twist = {0.0, 0.0, 0.0};
  EXPECT_EQ(verifier_.verify(zeroed), Verification::kBadSignature);

  Command nan_speed = test::sample_twist_command();
  nan_speed.speed_mps = std::numeric_limits<double>::quiet_NaN();
  Command signed_nan_speed = signed_copy(nan_speed);
  signed_nan_speed.speed_mps = nan_with_bits(0xfff0000000000123ULL);
  EXPECT_EQ(verifier_.verify(signed_nan_speed), Verification::kValid);
  signed_nan_speed.speed_mps = 0.0;
  EXPECT_EQ(verifier_.verify(signed_nan_speed), Verification::kBadSignature);
}

TEST(KeyRotation, BothKeysVerifyDuringRotationAndTheOldOneIsUnknownAfter) {
  const KeyPair old_pair = generate_key_pair("host-2024");
  const KeyPair new_pair = generate_key_pair("host-2025");
  const CommandSigner old_signer(old_pair.key_id, old_pair.secret_key);
  const CommandSigner new_signer(new_pair.key_id, new_pair.secret_key);

  Command by_old = test::sample_mode_command();
  old_signer.sign_in_place(by_old);
  Command by_new = test::sample_mode_command();
  by_new.seq += 1;
  new_signer.sign_in_place(by_new);

  SignatureVerifier during;
  during.add_key(old_pair.key_id, old_pair.public_key);
  during.add_key(new_pair.key_id, new_pair.public_key);
  EXPECT_EQ(during.size(), 2u);
  EXPECT_EQ(during.verify(by_old), Verification::kValid);
  EXPECT_EQ(during.verify(by_new), Verification::kValid);

  // A row claiming the new key id but signed by the old key is a forgery, not a rotation.
  Command mislabelled = test::sample_mode_command();
  mislabelled.key_id = new_pair.key_id;
  const Signature sig = old_signer.sign(mislabelled);
  mislabelled.signature.assign(sig.begin(), sig.end());
  EXPECT_EQ(during.verify(mislabelled), Verification::kBadSignature);

  SignatureVerifier after;
  after.add_key(new_pair.key_id, new_pair.public_key);
  EXPECT_EQ(after.verify(by_old), Verification::kUnknownKey);
  EXPECT_EQ(after.verify(by_new), Verification::kValid);
}

TEST(SignatureVerifier, RefusesInvalidIdsAndConflictingDuplicates) {
  const KeyPair a = generate_key_pair("a");
  const KeyPair b = generate_key_pair("b");
  SignatureVerifier v;
  EXPECT_THROW(v.add_key("", a.public_key), std::invalid_argument);
  EXPECT_THROW(v.add_key("bad id", a.public_key), std::invalid_argument);
  v.add_key("a", a.public_key);
  EXPECT_NO_THROW(v.add_key("a", a.public_key));  // the same key twice is harmless
  EXPECT_THROW(v.add_key("a", b.public_key), std::invalid_argument);
  EXPECT_EQ(v.size(), 1u);
}

TEST(CommandSigner, RefusesAnInvalidKeyId) {
  const KeyPair pair = generate_key_pair("ok");
  EXPECT_THROW(CommandSigner("", pair.secret_key), std::invalid_argument);
  EXPECT_THROW(CommandSigner(std::string(65, 'x'), pair.secret_key), std::invalid_argument);
}

TEST(Verification, ToStringIsShortText) {
  EXPECT_EQ(to_string(Verification::kValid), "valid");
  EXPECT_EQ(to_string(Verification::kUnsigned), "unsigned");
  EXPECT_EQ(to_string(Verification::kUnknownKey), "unknown key id");
  EXPECT_EQ(to_string(Verification::kMalformed), "malformed signature");
  EXPECT_EQ(to_string(Verification::kBadSignature), "bad signature");
}

}  // namespace
}  // namespace relay::signing
