#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

// PostgreSQL's text form of one-dimensional arrays ("{1,2,3}", "{}", "{\"a b\",NULL}"), the one
// place the program writes or reads it: as a parameter ($1::integer[]), inside COPY text, or
// from a result column. Binary COPY has its own encoding (BinaryCopyWriter::int4_array).
namespace relay::db {

// Array text that is not a one-dimensional array of the element type asked for. The message
// quotes (the start of) the text and says what is wrong with it.
class ArrayTextError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

// Builds one array literal element by element. Numbers are written as the server writes them
// (float8: shortest round-trip digits, NaN, Infinity, -Infinity); text is always quoted, with
// backslash before '"' and '\', so any string survives, including "NULL", "" and "{,}".
class ArrayText {
 public:
  ArrayText& add(std::int64_t value);
  ArrayText& add(std::int32_t value) { return add(static_cast<std::int64_t>(value)); }
  ArrayText& add(std::uint32_t value) { return add(static_cast<std::int64_t>(value)); }
  ArrayText& add(double value);
  ArrayText& add(std::string_view text);
  ArrayText& add(const std::string& text) { return add(std::string_view(text)); }
  ArrayText& add(const char* text) { return add(std::string_view(text)); }
  ArrayText& add_null();
  // The value, or NULL when there is none.
  template <typename T>
  ArrayText& add(const std::optional<T>& value) {
    return value ? add(*value) : add_null();
  }

  std::size_t size() const { return elements_; }
  // The literal: "{" elements "}".
  std::string str() const { return body_ + '}'; }

 private:
  void separator();

  std::string body_ = "{";
  std::size_t elements_ = 0;
};

// Whole sequences, for the common case.
std::string format_array(std::span<const std::int32_t> values);
std::string format_array(std::span<const std::int64_t> values);
std::string format_array(std::span<const double> values);
std::string format_array(std::span<const std::string> values);
std::string format_array(std::span<const std::optional<std::string>> values);

// Reads what the server writes for a one-dimensional array (array_out): '{', elements separated
// by ',', '}'; an element is bare or double-quoted with backslash escapes; bare NULL (any case)
// is a NULL element. Whitespace around elements, which array_in would skip, is refused: the
// server never writes it, so it means the text came from elsewhere. Also refused, with an
// ArrayTextError saying which element: missing braces, empty elements, nested arrays
// (more than one dimension), explicit bounds ("[0:2]={...}"), and elements that are not a T:
// integers out of T's range or with a sign T cannot hold, floats other than decimal digits,
// NaN, Infinity, -Infinity (any case, as float8in reads them).
// T: std::int32_t, std::int64_t, std::uint32_t, double, std::string.
template <typename T>
std::vector<std::optional<T>> parse_array_with_nulls(std::string_view text);
// The same, refusing NULL elements.
template <typename T>
std::vector<T> parse_array(std::string_view text);

}  // namespace relay::db
