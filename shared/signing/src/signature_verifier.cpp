#include <sodium.h>

#include <stdexcept>
#include <utility>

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

Verification SignatureVerifier::verify(const Command& command) const {
  if (command.key_id.empty() && command.signature.empty()) return Verification::kUnsigned;
  if (command.key_id.empty() || command.key_id.size() > kMaxKeyIdBytes ||
      command.signature.size() != kSignatureBytes) {
    return Verification::kMalformed;
  }
  const auto it = keys_.find(command.key_id);
  if (it == keys_.end()) return Verification::kUnknownKey;
  detail::ensure_sodium();
  const std::vector<std::uint8_t> message = canonical_command_bytes(command, command.key_id);
  if (crypto_sign_verify_detached(command.signature.data(), message.data(), message.size(),
                                  it->second.data()) != 0) {
    return Verification::kBadSignature;
  }
  return Verification::kValid;
}

}  // namespace relay::signing
