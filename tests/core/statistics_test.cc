// The one quantile definition (Hyndman & Fan type 7) against R's `quantile(x, p)` (its default
// type 7: the same numbers as NumPy's `np.quantile`), and the normal and chi-square quantiles
// against published tables (Abramowitz & Stegun 26.2 and 26.4).
#include "core/common/statistics.h"

#include <cstdio>
#include <limits>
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

// Counted quantiles of integer samples are the selection's, to the bit (8- and 16-bit ranges,
// ties, a single value, the extreme q).
TEST(Statistics, QuantileOfCountsIsTheSelectionsQuantile) {
  std::mt19937 g(7);
  for (int range : {1, 3, 256, 65536})
    for (int n : {1, 2, 5, 100, 10001}) {
      std::uniform_int_distribution<int> U(0, range - 1);
      std::vector<uint32_t> counts(size_t(range), 0);
      std::vector<float> v;
      for (int i = 0; i < n; ++i) {
        const int x = U(g);
        ++counts[size_t(x)], v.push_back(float(x));
      }
      for (double q : {0.0, 0.005, 0.25, 0.5, 0.7311, 0.995, 1.0}) EXPECT_EQ(QuantileOfCounts(counts, uint64_t(n), q), Quantile(v, q)) << range << " " << n << " " << q;
    }
  EXPECT_TRUE(std::isnan(QuantileOfCounts(std::vector<uint32_t>(4, 0), 0, 0.5)));
}

// The histogram's quantiles of float samples are the selection's, to the bit: continuous values,
// heavy ties, one outlier that crowds every other value into the first bin, a constant sample,
// an infinite value, the extreme q; the sample is left as it was.
TEST(Statistics, QuantilesByHistogramAreTheSelectionsQuantiles) {
  std::mt19937 g(13);
  std::normal_distribution<float> N(100.f, 30.f);
  std::uniform_int_distribution<int> few(0, 4);
  for (int kind = 0; kind < 5; ++kind)
    for (int n : {1, 2, 7, 1000, 196608}) {
      std::vector<float> v;
      for (int i = 0; i < n; ++i) v.push_back(kind == 0 ? N(g) : kind == 1 ? float(few(g)) * 0.25f : kind == 2 ? N(g) : 42.f);
      if (kind == 2) v[size_t(n / 2)] = 1e30f;
      if (kind == 4) v[size_t(n / 2)] = std::numeric_limits<float>::infinity();  // to the selection
      const std::vector<float> before = v;
      const std::vector<double> q = QuantilesByHistogram(v, {0.0, 0.01, 0.25, 0.5, 0.7311, 0.99, 1.0});
      int at = 0;
      for (double p : {0.0, 0.01, 0.25, 0.5, 0.7311, 0.99, 1.0}) EXPECT_EQ(q[size_t(at++)], Quantile(v, p)) << kind << " " << n << " " << p;
      EXPECT_EQ(v, before);
    }
  EXPECT_TRUE(std::isnan(QuantilesByHistogram(std::vector<float>{}, {0.5})[0]));
}

// The median's standard error from the MAD against the scatter of medians of normal samples
// (20,000 of each size): within 5 % from 11 values on (the MAD's own scatter is what the e2e
// registration bound takes on; tests/e2e/pano_expectations.h).
TEST(Statistics, MedianStandardErrorIsTheMediansScatter) {
  std::mt19937_64 g(11);
  std::normal_distribution<double> N(3.0, 2.0);
  for (int n : {11, 51, 201}) {
    double sum_est = 0, sum_sq = 0;
    constexpr int kDraws = 20000;
    std::vector<double> x(static_cast<size_t>(n));
    for (int d = 0; d < kDraws; ++d) {
      for (auto& v : x) v = N(g);
      const double m = Median(x) - 3.0;
      sum_sq += m * m;
      sum_est += MedianStandardError(x);
    }
    const double scatter = std::sqrt(sum_sq / kDraws), estimate = sum_est / kDraws;
    std::printf("n %d: median's scatter %.4f, MedianStandardError %.4f (ratio %.3f)\n", n, scatter, estimate, estimate / scatter);
    EXPECT_NEAR(estimate / scatter, 1.0, 0.05) << n;
  }
  EXPECT_TRUE(std::isnan(MedianStandardError(std::vector<double>{})));
  EXPECT_EQ(MedianStandardError(std::vector<double>{4.0}), 0.0);
}

}  // namespace
}  // namespace panoptes
