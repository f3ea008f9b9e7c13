#include "pickplace/core/statistics.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "pickplace/testing/test_support.h"

namespace pickplace {
namespace {

TEST(StatisticsTest, KnownAnswers) {
  EXPECT_EQ(Median({3.0, 1.0, 2.0}), 2.0);
  EXPECT_EQ(Median({4.0, 1.0, 3.0, 2.0}), 3.0);  // the upper middle value
  EXPECT_EQ(Median({7.0}), 7.0);
  const std::vector<double> v = {5.0, 0.0, 4.0, 1.0, 3.0, 2.0, 10.0, 9.0, 8.0, 7.0, 6.0};
  EXPECT_EQ(Percentile(v, 0.0), 0.0);
  EXPECT_EQ(Percentile(v, 1.0), 10.0);
  EXPECT_EQ(Percentile(v, 0.9), 9.0);
  EXPECT_EQ(Percentile(v, 0.94), 9.0);   // rank 9.4 rounds down
  EXPECT_EQ(Percentile(v, 0.96), 10.0);  // rank 9.6 rounds up
  EXPECT_EQ(Percentile(v, -1.0), 0.0);   // q is clamped to [0, 1]
  EXPECT_EQ(Percentile(v, 2.0), 10.0);
}

TEST(StatisticsTest, NoValuesGiveNaN) {
  EXPECT_TRUE(std::isnan(Median({})));
  EXPECT_TRUE(std::isnan(Percentile({}, 0.99)));
}

TEST(StatisticsTest, MatchesTheSortedElementOfNearestRank) {
  std::mt19937_64 rng(testing::TestSeed());
  std::uniform_int_distribution<int> size(1, 200);
  std::normal_distribution<double> value(0.0, 10.0);
  std::uniform_real_distribution<double> quantile(0.0, 1.0);
  for (int trial = 0; trial < 500; ++trial) {
    std::vector<double> v(size(rng));
    for (double& x : v) x = std::round(value(rng));  // ties included
    std::vector<double> sorted = v;
    std::sort(sorted.begin(), sorted.end());
    const double q = quantile(rng);
    const auto k = static_cast<size_t>(std::floor(q * (v.size() - 1) + 0.5));
    ASSERT_EQ(Percentile(v, q), sorted[k]) << "n " << v.size() << " q " << q;
    ASSERT_EQ(Median(v), sorted[v.size() / 2]) << "n " << v.size();
  }
}

}  // namespace
}  // namespace pickplace
