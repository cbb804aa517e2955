// vfkit/sim/statistics.h: the quantile every report uses, against numpy's default (type 7):
// numpy.quantile([1, 2, 3, 4], [0, 0.5, 0.99, 1]) = [1, 2.5, 3.97, 4].
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include <vfkit/sim/statistics.h>

namespace vfkit {
namespace {

TEST(Quantile, InterpolatesBetweenOrderStatisticsAsNumpy) {
  const std::vector<double> v = {1.0, 2.0, 3.0, 4.0};
  EXPECT_DOUBLE_EQ(quantile_of_sorted(v, 0.0), 1.0);
  EXPECT_DOUBLE_EQ(quantile_of_sorted(v, 0.5), 2.5);
  EXPECT_DOUBLE_EQ(quantile_of_sorted(v, 0.99), 3.97);
  EXPECT_DOUBLE_EQ(quantile_of_sorted(v, 1.0), 4.0);
  const std::vector<double> one = {7.0};
  EXPECT_DOUBLE_EQ(quantile_of_sorted(one, 0.99), 7.0);
  EXPECT_TRUE(std::isnan(quantile_of_sorted(std::vector<double>{}, 0.5)));
}

}  // namespace
}  // namespace vfkit
