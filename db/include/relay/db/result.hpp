#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

struct pg_result;

namespace relay::db {

// Owns one PGresult. Values are text-format; accessors convert and throw DbError with the
// column name when a value does not convert.
class Result {
 public:
  Result() = default;
  explicit Result(pg_result* result) noexcept : result_(result) {}
  Result(Result&& other) noexcept : result_(other.release()) {}
  Result& operator=(Result&& other) noexcept;
  Result(const Result&) = delete;
  Result& operator=(const Result&) = delete;
  ~Result();

  int rows() const;
  int columns() const;
  std::string column_name(int column) const;
  int column_index(std::string_view name) const;  // throws if absent
  bool is_null(int row, int column) const;
  std::string_view text(int row, int column) const;  // empty for NULL
  std::optional<std::string> optional_text(int row, int column) const;
  std::int64_t int64(int row, int column) const;
  double float64(int row, int column) const;
  // Number of rows an INSERT/UPDATE/DELETE/COPY touched.
  std::int64_t affected_rows() const;

  pg_result* get() const noexcept { return result_; }
  pg_result* release() noexcept {
    pg_result* r = result_;
    result_ = nullptr;
    return r;
  }

 private:
  pg_result* result_ = nullptr;
};

}  // namespace relay::db
