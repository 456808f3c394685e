#include "base64.hpp"

#include <sodium.h>

#include "relay/signing/key_files.hpp"
#include "sodium_init.hpp"

namespace relay::signing {

namespace {
constexpr int kVariant = sodium_base64_VARIANT_ORIGINAL;
}  // namespace

std::string to_base64(std::span<const std::uint8_t> bytes) {
  detail::ensure_sodium();
  const std::size_t capacity = sodium_base64_ENCODED_LEN(bytes.size(), kVariant);
  std::string text(capacity, '\0');
  sodium_bin2base64(text.data(), capacity, bytes.data(), bytes.size(), kVariant);
  text.resize(capacity - 1);  // the capacity counts the terminating NUL
  return text;
}

std::optional<std::vector<std::uint8_t>> from_base64(std::string_view text,
                                                     std::size_t expected_bytes) {
  std::optional<std::vector<std::uint8_t>> bytes = detail::decode_base64(text);
  if (bytes && bytes->size() != expected_bytes) {
    sodium_memzero(bytes->data(), bytes->size());
    return std::nullopt;
  }
  return bytes;
}

namespace detail {

std::optional<std::vector<std::uint8_t>> decode_base64(std::string_view text) {
  ensure_sodium();
  // Four characters carry three bytes, so this always fits; the size is trimmed afterwards.
  std::vector<std::uint8_t> bytes(text.size() / 4 * 3 + 3);
  std::size_t length = 0;
  // No characters to ignore and no end pointer: anything but complete, canonically padded
  // base64 is rejected rather than partly decoded.
  if (sodium_base642bin(bytes.data(), bytes.size(), text.data(), text.size(), nullptr, &length,
                        nullptr, kVariant) != 0) {
    sodium_memzero(bytes.data(), bytes.size());
    return std::nullopt;
  }
  sodium_memzero(bytes.data() + length, bytes.size() - length);
  bytes.resize(length);
  return bytes;
}

}  // namespace detail

}  // namespace relay::signing
