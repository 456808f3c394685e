#include "assignment.hpp"

#include <limits>
#include <stdexcept>

namespace relay::conveyor {
namespace {

// Rows <= cols. Potentials u (rows) and v (cols) keep every reduced cost c - u - v >= 0; each
// row is added by a Dijkstra-like search for the cheapest augmenting path in reduced costs.
std::vector<int> solve(const std::vector<double>& cost, std::size_t rows, std::size_t cols) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  // 1-based internally; column 0 is the virtual start of each augmenting path.
  std::vector<double> u(rows + 1, 0.0), v(cols + 1, 0.0);
  std::vector<std::size_t> row_of_col(cols + 1, 0), previous_col(cols + 1, 0);
  for (std::size_t r = 1; r <= rows; ++r) {
    row_of_col[0] = r;
    std::size_t col = 0;
    std::vector<double> slack(cols + 1, kInf);
    std::vector<bool> used(cols + 1, false);
    do {
      used[col] = true;
      const std::size_t row = row_of_col[col];
      double delta = kInf;
      std::size_t next = 0;
      for (std::size_t c = 1; c <= cols; ++c) {
        if (used[c]) continue;
        const double reduced = cost[(row - 1) * cols + (c - 1)] - u[row] - v[c];
        if (reduced < slack[c]) {
          slack[c] = reduced;
          previous_col[c] = col;
        }
        if (slack[c] < delta) {
          delta = slack[c];
          next = c;
        }
      }
      for (std::size_t c = 0; c <= cols; ++c) {
        if (used[c]) {
          u[row_of_col[c]] += delta;
          v[c] -= delta;
        } else {
          slack[c] -= delta;
        }
      }
      col = next;
    } while (row_of_col[col] != 0);
    // Flip the path back to its start.
    do {
      const std::size_t prev = previous_col[col];
      row_of_col[col] = row_of_col[prev];
      col = prev;
    } while (col != 0);
  }
  std::vector<int> col_of_row(rows, -1);
  for (std::size_t c = 1; c <= cols; ++c) {
    if (row_of_col[c] != 0) col_of_row[row_of_col[c] - 1] = static_cast<int>(c - 1);
  }
  return col_of_row;
}

}  // namespace

std::vector<int> assign_min_cost(const std::vector<double>& cost, std::size_t rows,
                                 std::size_t cols) {
  if (cost.size() != rows * cols) {
    throw std::invalid_argument("assign_min_cost: cost matrix size does not match rows x cols");
  }
  if (rows == 0 || cols == 0) return std::vector<int>(rows, -1);
  if (rows <= cols) return solve(cost, rows, cols);
  std::vector<double> transposed(cost.size());
  for (std::size_t r = 0; r < rows; ++r) {
    for (std::size_t c = 0; c < cols; ++c) transposed[c * rows + r] = cost[r * cols + c];
  }
  const std::vector<int> row_of_col = solve(transposed, cols, rows);
  std::vector<int> col_of_row(rows, -1);
  for (std::size_t c = 0; c < cols; ++c) {
    if (row_of_col[c] >= 0)
      col_of_row[static_cast<std::size_t>(row_of_col[c])] = static_cast<int>(c);
  }
  return col_of_row;
}

}  // namespace relay::conveyor
