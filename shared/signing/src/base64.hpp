#pragma once

#include <cstdint>
#include <optional>
#include <string_view>
#include <vector>

namespace relay::signing::detail {

// Decodes strict padded base64 of any length (nullopt when `text` is not base64), so that key
// file readers can tell "not base64" from "wrong length". Callers holding secrets wipe the result.
std::optional<std::vector<std::uint8_t>> decode_base64(std::string_view text);

}  // namespace relay::signing::detail
