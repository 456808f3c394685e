#include "relay/db/array_text.hpp"

#include <charconv>
#include <cmath>
#include <limits>
#include <type_traits>

#include "append_number.hpp"

namespace relay::db {

namespace {

// What a message shows of the text: enough to find it, never a whole scan.
std::string shown(std::string_view text) {
  return text.size() > 60 ? std::string(text.substr(0, 60)) + "..." : std::string(text);
}

template <typename T>
const char* type_name() {
  if constexpr (std::is_same_v<T, std::int32_t>) {
    return "integer";
  } else if constexpr (std::is_same_v<T, std::int64_t>) {
    return "bigint";
  } else if constexpr (std::is_same_v<T, std::uint32_t>) {
    return "unsigned 32-bit integer";
  } else if constexpr (std::is_same_v<T, double>) {
    return "double precision";
  } else {
    return "text";
  }
}

template <typename T>
[[noreturn]] void refuse(std::string_view text, const std::string& why) {
  throw ArrayTextError(std::string(type_name<T>()) + " array '" + shown(text) + "': " + why);
}

bool equals_ignoring_case(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const auto lower = [](char c) { return c >= 'A' && c <= 'Z' ? static_cast<char>(c + 32) : c; };
    if (lower(a[i]) != lower(b[i])) return false;
  }
  return true;
}

// The element as a T; nullopt when it is not one.
template <typename T>
std::optional<T> element_value(std::string_view item) {
  if constexpr (std::is_same_v<T, std::string>) {
    return std::string(item);
  } else if constexpr (std::is_same_v<T, double>) {
    // float8in's own spellings, before the digits from_chars reads.
    if (equals_ignoring_case(item, "NaN")) return std::numeric_limits<double>::quiet_NaN();
    if (equals_ignoring_case(item, "Infinity") || equals_ignoring_case(item, "inf")) {
      return std::numeric_limits<double>::infinity();
    }
    if (equals_ignoring_case(item, "-Infinity") || equals_ignoring_case(item, "-inf")) {
      return -std::numeric_limits<double>::infinity();
    }
    // from_chars would also take "nan(...)" and "infinity" spelled otherwise: digits only here.
    for (char c : item) {
      if (!((c >= '0' && c <= '9') || c == '-' || c == '+' || c == '.' || c == 'e' || c == 'E')) {
        return std::nullopt;
      }
    }
    double value = 0;
    const auto [ptr, ec] = std::from_chars(item.data(), item.data() + item.size(), value);
    if (item.empty() || ec != std::errc{} || ptr != item.data() + item.size()) return std::nullopt;
    return value;
  } else {
    T value = 0;
    const auto [ptr, ec] = std::from_chars(item.data(), item.data() + item.size(), value);
    if (item.empty() || ec != std::errc{} || ptr != item.data() + item.size()) return std::nullopt;
    return value;
  }
}

bool is_special(char c) {
  return c == '{' || c == '}' || c == ',' || c == '"' || c == '\\' || c == ' ' || c == '\t' ||
         c == '\n' || c == '\r' || c == '\v' || c == '\f';
}

}  // namespace

void ArrayText::separator() {
  if (elements_++ > 0) body_ += ',';
}

ArrayText& ArrayText::add(std::int64_t value) {
  separator();
  append_number(body_, value);
  return *this;
}

ArrayText& ArrayText::add(double value) {
  separator();
  // float8out's spellings; to_chars would write "nan", "-nan" and "inf".
  if (std::isnan(value)) {
    body_ += "NaN";
  } else if (std::isinf(value)) {
    body_ += value > 0 ? "Infinity" : "-Infinity";
  } else {
    append_number(body_, value);
  }
  return *this;
}

ArrayText& ArrayText::add(std::string_view text) {
  separator();
  body_ += '"';
  for (const char c : text) {
    if (c == '"' || c == '\\') body_ += '\\';
    body_ += c;
  }
  body_ += '"';
  return *this;
}

ArrayText& ArrayText::add_null() {
  separator();
  body_ += "NULL";
  return *this;
}

namespace {

template <typename T>
std::string format_all(std::span<const T> values) {
  ArrayText out;
  for (const T& v : values) out.add(v);
  return out.str();
}

}  // namespace

std::string format_array(std::span<const std::int32_t> values) {
  return format_all(values);
}
std::string format_array(std::span<const std::int64_t> values) {
  return format_all(values);
}
std::string format_array(std::span<const double> values) {
  return format_all(values);
}
std::string format_array(std::span<const std::string> values) {
  return format_all(values);
}
std::string format_array(std::span<const std::optional<std::string>> values) {
  return format_all(values);
}

namespace {

// One parser for both forms: with kNulls a NULL element is kept as nullopt, without it refused.
template <typename T, bool kNulls>
auto parse_elements(std::string_view text) {
  using Element = std::conditional_t<kNulls, std::optional<T>, T>;
  if (!text.empty() && text.front() == '[') {
    refuse<T>(text, "explicit bounds (a lower bound other than 1) are not supported");
  }
  if (text.size() < 2 || text.front() != '{' || text.back() != '}') {
    refuse<T>(text, "expected {v1,v2,...}");
  }
  std::vector<Element> values;
  const std::string_view body = text.substr(1, text.size() - 2);
  if (body.empty()) return values;
  values.reserve(body.size() / 4 + 1);
  const auto position = [&values] { return "element " + std::to_string(values.size()); };
  const auto take = [&](std::string_view item, char quote) {
    std::optional<T> value = element_value<T>(item);
    if (!value) {
      refuse<T>(text, position() + " " + quote + shown(item) + quote + " is not of type " +
                          type_name<T>());
    }
    values.push_back(std::move(*value));
  };
  std::size_t at = 0;
  std::string unescaped;
  while (true) {
    if (at < body.size() && body[at] == '{') {
      refuse<T>(text, "nested arrays (more than one dimension) are not supported");
    }
    if (at < body.size() && body[at] == '"') {
      unescaped.clear();
      ++at;
      bool closed = false;
      while (at < body.size()) {
        const char c = body[at++];
        if (c == '"') {
          closed = true;
          break;
        }
        if (c == '\\') {
          if (at == body.size()) break;
          unescaped += body[at++];
        } else {
          unescaped += c;
        }
      }
      if (!closed) refuse<T>(text, position() + ": unterminated quoted element");
      take(unescaped, '"');
    } else {
      std::size_t end = at;
      while (end < body.size() && !is_special(body[end])) ++end;
      const std::string_view item = body.substr(at, end - at);
      if (end < body.size() && body[end] != ',') {
        refuse<T>(text, position() + ": unexpected '" + std::string(1, body[end]) +
                            "' (the server writes no spaces, quotes or braces in a bare element)");
      }
      if (item.empty()) refuse<T>(text, position() + " is empty");
      if (equals_ignoring_case(item, "NULL")) {
        if constexpr (kNulls) {
          values.emplace_back(std::nullopt);
        } else {
          refuse<T>(text, "NULL element at position " + std::to_string(values.size()));
        }
      } else {
        take(item, '\'');
      }
      at = end;
    }
    if (at == body.size()) break;
    if (body[at] != ',') {
      refuse<T>(text, "after element " + std::to_string(values.size() - 1) +
                          ": expected ',' or '}', not '" + std::string(1, body[at]) + "'");
    }
    ++at;
  }
  return values;
}

}  // namespace

template <typename T>
std::vector<std::optional<T>> parse_array_with_nulls(std::string_view text) {
  return parse_elements<T, true>(text);
}

template <typename T>
std::vector<T> parse_array(std::string_view text) {
  return parse_elements<T, false>(text);
}

template std::vector<std::optional<std::int32_t>> parse_array_with_nulls(std::string_view);
template std::vector<std::optional<std::int64_t>> parse_array_with_nulls(std::string_view);
template std::vector<std::optional<std::uint32_t>> parse_array_with_nulls(std::string_view);
template std::vector<std::optional<double>> parse_array_with_nulls(std::string_view);
template std::vector<std::optional<std::string>> parse_array_with_nulls(std::string_view);
template std::vector<std::int32_t> parse_array(std::string_view);
template std::vector<std::int64_t> parse_array(std::string_view);
template std::vector<std::uint32_t> parse_array(std::string_view);
template std::vector<double> parse_array(std::string_view);
template std::vector<std::string> parse_array(std::string_view);

}  // namespace relay::db
