#pragma once

#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "relay/signing/command_signature.hpp"

namespace relay::signing {

struct KeyPair {
  std::string key_id;
  PublicKey public_key{};
  SecretKey secret_key{};
  ~KeyPair();  // wipes the secret key
};

inline constexpr std::string_view kSecretKeyFileHeader = "relay-ed25519-secret-v1";
inline constexpr std::string_view kPublicKeyFileHeader = "relay-ed25519-public-v1";

// A fresh Ed25519 key pair from libsodium's generator. Key ids are 1-64 characters of
// [A-Za-z0-9._-]; anything else is std::invalid_argument.
KeyPair generate_key_pair(const std::string& key_id);

// Key files are one line of text:
//   relay-ed25519-secret-v1 KEY_ID BASE64_64_BYTES   (KEY_ID.secret, mode 0600)
//   relay-ed25519-public-v1 KEY_ID BASE64_32_BYTES   (KEY_ID.pub, mode 0644)
// write_key_pair refuses to overwrite existing files. Every reader throws std::runtime_error
// naming the file and what is wrong with it (missing, wrong header, bad base64, wrong length,
// and for secret keys: readable by group or others).
void write_key_pair(const KeyPair& pair, const std::filesystem::path& directory);
CommandSigner load_signer(const std::filesystem::path& secret_key_file);
std::pair<std::string, PublicKey> load_public_key(const std::filesystem::path& public_key_file);

std::string to_base64(std::span<const std::uint8_t> bytes);
// Empty optional when `text` is not base64 of exactly `expected_bytes` bytes.
std::optional<std::vector<std::uint8_t>> from_base64(std::string_view text,
                                                     std::size_t expected_bytes);

}  // namespace relay::signing
