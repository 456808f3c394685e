#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "relay/command.hpp"

namespace relay::signing {

inline constexpr std::size_t kPublicKeyBytes = 32;
inline constexpr std::size_t kSecretKeyBytes = 64;  // libsodium's seed + public key form
inline constexpr std::size_t kSignatureBytes = 64;
inline constexpr std::size_t kMaxKeyIdBytes = 64;

using PublicKey = std::array<std::uint8_t, kPublicKeyBytes>;
using SecretKey = std::array<std::uint8_t, kSecretKeyBytes>;
using Signature = std::array<std::uint8_t, kSignatureBytes>;

struct ArmCommand;  // relay/signing/arm_command.hpp

// The bytes a command signature covers: a domain tag and version, then robot id, seq,
// issued_at and expires_at (microseconds since the epoch), kind, mode, speed_mps, the three
// twist components, rule and the key id, each fixed-width big-endian or length-prefixed, with
// every NaN written as one canonical quiet NaN. Nothing of the row is left out, so no field can
// change under a valid signature, and the robot id and seq bind it to one robot and one slot.
std::vector<std::uint8_t> canonical_command_bytes(const Command& command, std::string_view key_id);

// The bytes an arm command signature covers: its own domain tag and version (so that no robot
// command's signature can ever verify as an arm command's, or the reverse), then arm id, seq,
// issued_at, expires_at and at_pick_time (microseconds since the epoch), the base, shoulder and
// elbow targets in degrees, the gripper state, the part id (a presence byte, then the id),
// rule and the key id; the same encodings as canonical_command_bytes.
std::vector<std::uint8_t> canonical_arm_command_bytes(const ArmCommand& command,
                                                      std::string_view key_id);

// Key ids are 1-64 characters of [A-Za-z0-9._-]: safe as a file name and in one line of text.
bool is_valid_key_id(std::string_view key_id);

// A key the host (or an operator) signs with.
class CommandSigner {
 public:
  // A key id that is not is_valid_key_id is std::invalid_argument.
  CommandSigner(std::string key_id, const SecretKey& secret_key);
  CommandSigner(const CommandSigner&) = default;
  CommandSigner(CommandSigner&&) = default;
  CommandSigner& operator=(const CommandSigner&) = default;
  CommandSigner& operator=(CommandSigner&&) = default;
  ~CommandSigner();  // wipes the secret key

  // Signs as_stored-form `command` under this key; returns the signature and sets nothing.
  Signature sign(const Command& command) const;
  // Sets command.key_id and command.signature.
  void sign_in_place(Command& command) const;
  // The same for an arm command (canonical_arm_command_bytes).
  Signature sign(const ArmCommand& command) const;
  void sign_in_place(ArmCommand& command) const;
  const std::string& key_id() const { return key_id_; }
  // The public half, to hand to the robots' verifiers.
  PublicKey public_key() const;

 private:
  std::string key_id_;
  SecretKey secret_key_;
};

enum class Verification {
  kValid,
  kUnsigned,     // no key id and no signature
  kUnknownKey,   // a key id the robot does not list
  kMalformed,    // a signature that is not 64 bytes
  kBadSignature  // does not verify under the listed key: forged, or a field changed
};
std::string_view to_string(Verification v);

// The public keys a robot trusts, by key id. Rotation: list the new key beside the old one,
// switch the host to the new key, then remove the old one.
class SignatureVerifier {
 public:
  // An invalid key id, or a listed id with a different key, is std::invalid_argument: a
  // configuration that names one id twice is a mistake, never silently resolved.
  void add_key(std::string key_id, const PublicKey& public_key);
  bool empty() const { return keys_.empty(); }
  std::size_t size() const { return keys_.size(); }

  Verification verify(const Command& command) const;
  Verification verify(const ArmCommand& command) const;

 private:
  std::map<std::string, PublicKey, std::less<>> keys_;
};

}  // namespace relay::signing
