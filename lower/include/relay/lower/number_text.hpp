#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace relay::lower {

// Numbers as PostgreSQL sends them in text, read without locale and without ever throwing: a
// value the robot cannot represent is an empty optional, which rejects the row it came from
// instead of failing the fetch it arrived in.

// Decimal digits with an optional leading '-', nothing else, within int64. "Infinity",
// fractions, exponents and out-of-range values are empty.
std::optional<std::int64_t> parse_int64(std::string_view text);

// A float8 as PostgreSQL prints it, including "NaN", "Infinity" and "-Infinity" (which parse,
// so that the validator can reject them with their name). Out-of-range text is empty.
std::optional<double> parse_float8(std::string_view text);

// The shortest text that reads back as exactly `value` (std::to_chars), so a reason never says
// "0.6 exceeds the limit 0.6" for 0.6000001.
std::string format_number(double value);

// Microseconds as milliseconds, e.g. "500.001 ms", exact.
std::string format_ms(std::int64_t microseconds);

}  // namespace relay::lower
