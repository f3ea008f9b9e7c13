// The few statistics the page shows, computed once here so the tables, the plots and the
// embedded data agree.
#pragma once

#include <nlohmann/json.hpp>
#include <vector>

namespace pickplace::report::internal {

// Of the finite values (NaN marks a missing value and is left out).
struct Stats {
  int count = 0;
  double mean = 0.0;
  double rms = 0.0;
  double median = 0.0;
  double p95 = 0.0;  // nearest rank: the smallest value with at least 95 % at or below it
  double max = 0.0;
  double min = 0.0;
};
Stats Describe(const std::vector<double>& values);
// {"count", "mean", "rms", "median", "p95", "max", "min"}; null numbers when count is 0.
nlohmann::json StatsJson(const Stats& s);

// Nearest-rank percentile (fraction in (0, 1]) of sorted finite values; NaN when empty.
double Percentile(const std::vector<double>& sorted, double fraction);

// A histogram of the finite values over [0, upper) in bins of a 1-2-5 step, the last bin
// holding everything at or beyond its lower edge: {"edges": [...], "counts": [...]}.
nlohmann::json Histogram(const std::vector<double>& values, int target_bins);

// Values binned by a second quantity (radius [px]) in `bins` equal bins over [0, max_key]:
// [{"from", "to", "count", "mean", "median", "p95", "max"}], keys beyond max_key in the last.
nlohmann::json BinnedBy(const std::vector<double>& keys, const std::vector<double>& values,
                        double max_key, int bins);

// 1, 2 or 5 times a power of ten, at least `raw` (a positive finite number).
double NiceStep(double raw);

}  // namespace pickplace::report::internal
