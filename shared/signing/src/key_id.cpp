#include <algorithm>

#include "relay/signing/command_signature.hpp"

namespace relay::signing {

bool is_valid_key_id(std::string_view key_id) {
  if (key_id.empty() || key_id.size() > kMaxKeyIdBytes) return false;
  // Spelled out rather than <cctype>, whose answers depend on the locale.
  return std::all_of(key_id.begin(), key_id.end(), [](char c) {
    return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '.' ||
           c == '_' || c == '-';
  });
}

}  // namespace relay::signing
