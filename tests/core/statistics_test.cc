// The one quantile definition (Hyndman & Fan type 7) against R's `quantile(x, p)` (its default
// type 7: the same numbers as NumPy's `np.quantile`), and the normal and chi-square quantiles
// against published tables (Abramowitz & Stegun 26.2 and 26.4).
#include "core/common/statistics.h"

#include <random>

#include <gtest/gtest.h>

namespace panoptes {
namespace {

TEST(Statistics, QuantileIsHyndmanFanType7) {
  // R: quantile(c(4, 1, 3, 2), c(0, 0.25, 0.5, 0.9, 1)) = 1, 1.75, 2.5, 3.7, 4.
  const std::vector<double> x = {4, 1, 3, 2};
  EXPECT_DOUBLE_EQ(Quantile(x, 0), 1);
  EXPECT_DOUBLE_EQ(Quantile(x, 0.25), 1.75);
  EXPECT_DOUBLE_EQ(Quantile(x, 0.5), 2.5);
  EXPECT_DOUBLE_EQ(Quantile(x, 0.9), 3.7);
  EXPECT_DOUBLE_EQ(Quantile(x, 1), 4);
  EXPECT_DOUBLE_EQ(Median(std::vector<int64_t>{7, 1, 5}), 5);
  EXPECT_DOUBLE_EQ(Quantile(std::vector<float>{2.5f}, 0.3), 2.5);
  EXPECT_TRUE(std::isnan(Quantile(std::vector<double>{}, 0.5)));
  // Against a full sort on random samples with ties.
  std::mt19937 g(5);
  std::uniform_int_distribution<int> U(0, 50);
  for (int n : {2, 3, 10, 101, 1000}) {
    std::vector<double> v(static_cast<size_t>(n));
    for (auto& e : v) e = U(g);
    std::vector<double> s = v;
    std::sort(s.begin(), s.end());
    for (double p : {0.01, 0.05, 0.5, 0.95, 0.999}) {
      const double h = p * (n - 1);
      const size_t lo = size_t(std::floor(h));
      const double want = s[lo] + (h - lo) * (s[std::min(lo + 1, s.size() - 1)] - s[lo]);
      EXPECT_DOUBLE_EQ(Quantile(v, p), want) << n << " " << p;
    }
  }
}

TEST(Statistics, NormalAndChiSquareQuantilesMatchTheTables) {
  EXPECT_NEAR(NormalQuantile(0.975), 1.959964, 1e-6);
  EXPECT_NEAR(NormalQuantile(0.5), 0, 1e-12);
  EXPECT_NEAR(NormalQuantile(0.025), -1.959964, 1e-6);
  // chi-square quantiles (dof, p, table value): Wilson-Hilferty within 1 % from 3 dof in the
  // upper tail and from 10 in the lower (at 3 dof its 2.5 % point is 0.181, the table's 0.2158).
  const struct { double dof, p, table; } rows[] = {{3, 0.975, 9.348}, {10, 0.975, 20.483},
                                                   {10, 0.025, 3.247}, {30, 0.95, 43.773}, {100, 0.05, 77.929}};
  for (const auto& r : rows) EXPECT_NEAR(ChiSquareQuantile(r.p, r.dof), r.table, 0.01 * r.table) << r.dof << " " << r.p;
  EXPECT_NEAR(ChiSquareQuantile(0.025, 3), 0.2158, 0.2 * 0.2158);  // the approximation's weak corner, as documented
}

}  // namespace
}  // namespace panoptes
