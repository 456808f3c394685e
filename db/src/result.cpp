#include "relay/db/result.hpp"

#include <libpq-fe.h>

#include <charconv>
#include <cstdlib>

#include "relay/db/error.hpp"

namespace relay::db {

Result& Result::operator=(Result&& other) noexcept {
  if (this != &other) {
    if (result_ != nullptr) PQclear(result_);
    result_ = other.release();
  }
  return *this;
}

Result::~Result() {
  if (result_ != nullptr) PQclear(result_);
}

int Result::rows() const {
  return result_ ? PQntuples(result_) : 0;
}
int Result::columns() const {
  return result_ ? PQnfields(result_) : 0;
}
std::string Result::column_name(int column) const {
  return PQfname(result_, column);
}

int Result::column_index(std::string_view name) const {
  const int index = PQfnumber(result_, std::string(name).c_str());
  if (index < 0) throw DbError("result has no column \"" + std::string(name) + "\"");
  return index;
}

bool Result::is_null(int row, int column) const {
  return PQgetisnull(result_, row, column) != 0;
}

std::string_view Result::text(int row, int column) const {
  return {PQgetvalue(result_, row, column),
          static_cast<std::size_t>(PQgetlength(result_, row, column))};
}

std::optional<std::string> Result::optional_text(int row, int column) const {
  if (is_null(row, column)) return std::nullopt;
  return std::string(text(row, column));
}

std::int64_t Result::int64(int row, int column) const {
  const std::string_view value = text(row, column);
  std::int64_t out = 0;
  const auto [end, ec] = std::from_chars(value.data(), value.data() + value.size(), out);
  if (ec != std::errc{} || end != value.data() + value.size() || is_null(row, column)) {
    throw DbError("column " + column_name(column) + ": \"" + std::string(value) +
                  "\" is not an integer");
  }
  return out;
}

double Result::float64(int row, int column) const {
  const std::string value(text(row, column));
  char* end = nullptr;
  const double out = std::strtod(value.c_str(), &end);
  if (value.empty() || end != value.c_str() + value.size()) {
    throw DbError("column " + column_name(column) + ": \"" + value + "\" is not a number");
  }
  return out;
}

std::int64_t Result::affected_rows() const {
  const char* n = PQcmdTuples(result_);
  return (n == nullptr || *n == '\0') ? 0 : std::strtoll(n, nullptr, 10);
}

}  // namespace relay::db
