#include <sodium.h>

#include <stdexcept>
#include <utility>

#include "relay/signing/arm_command.hpp"
#include "relay/signing/command_signature.hpp"
#include "sodium_init.hpp"

namespace relay::signing {

std::string_view to_string(Verification v) {
  switch (v) {
    case Verification::kValid:
      return "valid";
    case Verification::kUnsigned:
      return "unsigned";
    case Verification::kUnknownKey:
      return "unknown key id";
    case Verification::kMalformed:
      return "malformed signature";
    case Verification::kBadSignature:
      return "bad signature";
  }
  return "unknown";
}

void SignatureVerifier::add_key(std::string key_id, const PublicKey& public_key) {
  if (!is_valid_key_id(key_id)) {
    throw std::invalid_argument("key id \"" + key_id +
                                "\" is not 1-64 characters of [A-Za-z0-9._-]");
  }
  const auto [it, inserted] = keys_.emplace(key_id, public_key);
  if (!inserted && it->second != public_key) {
    throw std::invalid_argument("key id \"" + key_id + "\" is listed twice with different keys");
  }
}

namespace {

// The checks every kind of command gets, in the same order: shape first, then the key, and only
// then are the canonical bytes made (by `message`) and the signature checked.
template <class Keys, class Message>
Verification verify_signed(const Keys& keys, const std::string& key_id,
                           const std::vector<std::uint8_t>& signature, Message&& message) {
  if (key_id.empty() && signature.empty()) return Verification::kUnsigned;
  if (key_id.empty() || key_id.size() > kMaxKeyIdBytes || signature.size() != kSignatureBytes) {
    return Verification::kMalformed;
  }
  const auto it = keys.find(key_id);
  if (it == keys.end()) return Verification::kUnknownKey;
  detail::ensure_sodium();
  const std::vector<std::uint8_t> bytes = message();
  if (crypto_sign_verify_detached(signature.data(), bytes.data(), bytes.size(),
                                  it->second.data()) != 0) {
    return Verification::kBadSignature;
  }
  return Verification::kValid;
}

}  // namespace

Verification SignatureVerifier::verify(const Command& command) const {
  return verify_signed(keys_, command.key_id, command.signature,
                       [&] { return canonical_command_bytes(command, command.key_id); });
}

Verification SignatureVerifier::verify(const ArmCommand& command) const {
  return verify_signed(keys_, command.key_id, command.signature,
                       [&] { return canonical_arm_command_bytes(command, command.key_id); });
}

}  // namespace relay::signing
