#pragma once

// Minimum-cost assignment (Hungarian method, shortest augmenting paths with potentials) for the
// tracker's handful of tracks and detections: O(rows^2 cols).
#include <cstddef>
#include <vector>

namespace relay::conveyor {

// `cost` is rows x cols, row-major. Returns, per row, the column assigned to it, or -1 when there
// are more rows than columns and the row got none. Every column gets at most one row; the sum of
// the chosen costs is the smallest possible among assignments of min(rows, cols) pairs.
std::vector<int> assign_min_cost(const std::vector<double>& cost, std::size_t rows,
                                 std::size_t cols);

}  // namespace relay::conveyor
