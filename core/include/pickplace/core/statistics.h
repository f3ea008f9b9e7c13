// Order statistics of a sample, for robust estimates (median absolute deviations) and reports.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <utility>
#include <vector>

namespace pickplace {

// The value of nearest rank q in [0, 1] of `values`: the element at index round(q (n - 1)) of
// the sorted values (q = 0 the smallest, q = 1 the largest). No interpolation, so the result is
// always one of the values. NaN when there are none. Linear in n (partial sort of the copy).
inline double Percentile(std::vector<double> values, double q) {
  if (values.empty()) return std::numeric_limits<double>::quiet_NaN();
  const double rank = std::clamp(q, 0.0, 1.0) * static_cast<double>(values.size() - 1);
  const auto k = static_cast<std::ptrdiff_t>(std::floor(rank + 0.5));
  std::nth_element(values.begin(), values.begin() + k, values.end());
  return values[k];
}

// Percentile(values, 0.5): the middle value; of an even count, the upper of the two middle ones.
inline double Median(std::vector<double> values) { return Percentile(std::move(values), 0.5); }

}  // namespace pickplace
