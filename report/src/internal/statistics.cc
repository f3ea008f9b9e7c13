#include "internal/statistics.h"

#include <algorithm>
#include <cmath>

namespace pickplace::report::internal {
namespace {

constexpr double kPercentile = 0.95;

nlohmann::json NumberOrNull(double v) { return std::isfinite(v) ? nlohmann::json(v) : nullptr; }

}  // namespace

double Percentile(const std::vector<double>& sorted, double fraction) {
  if (sorted.empty()) return std::nan("");
  const size_t rank = static_cast<size_t>(std::ceil(fraction * sorted.size()));
  return sorted[std::clamp<size_t>(rank, 1, sorted.size()) - 1];
}

Stats Describe(const std::vector<double>& values) {
  std::vector<double> v;
  for (double x : values)
    if (std::isfinite(x)) v.push_back(x);
  Stats s;
  s.count = static_cast<int>(v.size());
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  double sum = 0.0, sum2 = 0.0;
  for (double x : v) {
    sum += x;
    sum2 += x * x;
  }
  s.mean = sum / v.size();
  s.rms = std::sqrt(sum2 / v.size());
  const size_t n = v.size();
  s.median = n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
  s.p95 = Percentile(v, kPercentile);
  s.max = v.back();
  s.min = v.front();
  return s;
}

nlohmann::json StatsJson(const Stats& s) {
  if (s.count == 0) {
    return {{"count", 0},     {"mean", nullptr}, {"rms", nullptr}, {"median", nullptr},
            {"p95", nullptr}, {"max", nullptr},  {"min", nullptr}};
  }
  return {{"count", s.count}, {"mean", s.mean}, {"rms", s.rms}, {"median", s.median},
          {"p95", s.p95},     {"max", s.max},   {"min", s.min}};
}

double NiceStep(double raw) {
  const double decade = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0, 10.0}) {
    if (m * decade >= raw * (1.0 - 1e-12)) return m * decade;
  }
  return 10.0 * decade;
}

nlohmann::json Histogram(const std::vector<double>& values, int target_bins) {
  std::vector<double> v;
  for (double x : values)
    if (std::isfinite(x)) v.push_back(std::max(0.0, x));
  nlohmann::json edges = nlohmann::json::array(), counts = nlohmann::json::array();
  if (v.empty() || target_bins < 1) return {{"edges", edges}, {"counts", counts}};
  std::sort(v.begin(), v.end());
  // The range covers all but the farthest 0.5 % (those land in the last bin), so one outlier
  // does not squeeze the rest into a bin or two.
  const double upper = std::max(Percentile(v, 0.995), v.front());
  const double step = upper > 0.0 ? NiceStep(upper / target_bins) : 1.0;
  const int bins = std::max(1, static_cast<int>(std::floor(upper / step)) + 1);
  std::vector<int> c(bins, 0);
  for (double x : v) ++c[std::min(bins - 1, static_cast<int>(std::floor(x / step)))];
  for (int b = 0; b <= bins; ++b) edges.push_back(b * step);
  for (int n : c) counts.push_back(n);
  return {{"edges", edges}, {"counts", counts}, {"step", step}};
}

nlohmann::json BinnedBy(const std::vector<double>& keys, const std::vector<double>& values,
                        double max_key, int bins) {
  nlohmann::json out = nlohmann::json::array();
  if (bins < 1 || !(max_key > 0.0)) return out;
  std::vector<std::vector<double>> in(bins);
  for (size_t i = 0; i < keys.size() && i < values.size(); ++i) {
    if (!std::isfinite(keys[i]) || !std::isfinite(values[i])) continue;
    const int b = std::clamp(static_cast<int>(std::floor(keys[i] / max_key * bins)), 0, bins - 1);
    in[b].push_back(values[i]);
  }
  for (int b = 0; b < bins; ++b) {
    const Stats s = Describe(in[b]);
    out.push_back({{"from", max_key * b / bins},
                   {"to", max_key * (b + 1) / bins},
                   {"count", s.count},
                   {"mean", s.count ? NumberOrNull(s.mean) : nullptr},
                   {"median", s.count ? NumberOrNull(s.median) : nullptr},
                   {"p95", s.count ? NumberOrNull(s.p95) : nullptr},
                   {"max", s.count ? NumberOrNull(s.max) : nullptr}});
  }
  return out;
}

}  // namespace pickplace::report::internal
