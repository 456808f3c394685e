#include <sodium.h>

#include <stdexcept>
#include <utility>

#include "relay/signing/arm_command.hpp"
#include "relay/signing/command_signature.hpp"
#include "sodium_init.hpp"

namespace relay::signing {

CommandSigner::CommandSigner(std::string key_id, const SecretKey& secret_key)
    : key_id_(std::move(key_id)), secret_key_(secret_key) {
  // A signer with an id the verifier cannot accept would only ever produce rejected rows.
  if (!is_valid_key_id(key_id_)) {
    sodium_memzero(secret_key_.data(), secret_key_.size());
    throw std::invalid_argument("key id \"" + key_id_ +
                                "\" is not 1-64 characters of [A-Za-z0-9._-]");
  }
  detail::ensure_sodium();
}

CommandSigner::~CommandSigner() {
  sodium_memzero(secret_key_.data(), secret_key_.size());
}

namespace {

Signature sign_message(const std::vector<std::uint8_t>& message, const SecretKey& secret_key) {
  Signature signature{};
  crypto_sign_detached(signature.data(), nullptr, message.data(), message.size(),
                       secret_key.data());
  return signature;
}

}  // namespace

Signature CommandSigner::sign(const Command& command) const {
  return sign_message(canonical_command_bytes(command, key_id_), secret_key_);
}

void CommandSigner::sign_in_place(Command& command) const {
  const Signature signature = sign(command);
  command.key_id = key_id_;
  command.signature.assign(signature.begin(), signature.end());
}

Signature CommandSigner::sign(const ArmCommand& command) const {
  return sign_message(canonical_arm_command_bytes(command, key_id_), secret_key_);
}

void CommandSigner::sign_in_place(ArmCommand& command) const {
  const Signature signature = sign(command);
  command.key_id = key_id_;
  command.signature.assign(signature.begin(), signature.end());
}

PublicKey CommandSigner::public_key() const {
  PublicKey public_key{};
  crypto_sign_ed25519_sk_to_pk(public_key.data(), secret_key_.data());
  return public_key;
}

}  // namespace relay::signing
