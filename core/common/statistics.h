// The project's sample statistics, one definition each (issue 21): quantiles of a sample, the
// normal and chi-square quantiles.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <initializer_list>
#include <limits>
#include <vector>

namespace panoptes {

// The q-quantile (q in [0, 1]) of the values by linear interpolation between the order
// statistics at h = (n - 1) q (Hyndman & Fan 1996, type 7; R's and NumPy's default):
// x_(floor h) + (h - floor h) (x_(floor h + 1) - x_(floor h)). Reorders `v` (O(n), no sort).
// NaN for an empty sample.
template <class T>
double QuantileInPlace(std::vector<T>* v, double q) {
  if (v->empty()) return std::numeric_limits<double>::quiet_NaN();
  const double h = std::clamp(q, 0.0, 1.0) * double(v->size() - 1);
  const size_t lo = size_t(std::floor(h));
  std::nth_element(v->begin(), v->begin() + std::ptrdiff_t(lo), v->end());
  const double x_lo = double((*v)[lo]);
  if (lo + 1 >= v->size() || h == double(lo)) return x_lo;
  const double x_hi = double(*std::min_element(v->begin() + std::ptrdiff_t(lo) + 1, v->end()));  // the next order statistic
  return x_lo + (h - double(lo)) * (x_hi - x_lo);
}
// The order statistic of rank k (0-based) of `v` (reordering it).
template <class T>
T OrderStatistic(std::vector<T>* v, size_t k) {
  std::nth_element(v->begin(), v->begin() + std::ptrdiff_t(k), v->end());
  return (*v)[k];
}
template <class T>
double Quantile(std::vector<T> v, double q) {
  return QuantileInPlace(&v, q);
}
template <class T>
double Median(std::vector<T> v) {
  return QuantileInPlace(&v, 0.5);
}

// The same type-7 q-quantile of a sample of non-negative integers given by its counts (counts[v]:
// how many values equal v; n: their sum): exactly QuantileInPlace's value, in O(range) instead of
// O(n) with a selection (an 8- or 16-bit image's values, or their differences). NaN for n = 0.
template <class Count>
double QuantileOfCounts(const std::vector<Count>& counts, uint64_t n, double q) {
  if (n == 0) return std::numeric_limits<double>::quiet_NaN();
  const double h = std::clamp(q, 0.0, 1.0) * double(n - 1);
  const uint64_t lo = uint64_t(std::floor(h));
  uint64_t below = 0;  // values under v
  size_t v = 0;
  while (v < counts.size() && below + uint64_t(counts[v]) <= lo) below += uint64_t(counts[v++]);
  const double x_lo = double(v);  // the order statistic lo (0-based)
  if (lo + 1 >= n || h == double(lo)) return x_lo;
  size_t w = v;  // the order statistic lo + 1: v again, or the next value present
  if (below + uint64_t(counts[v]) <= lo + 1)
    do ++w;
    while (w < counts.size() && counts[w] == 0);
  return x_lo + (h - double(lo)) * (double(w) - x_lo);
}

// QuantileInPlace's values at each of `qs`, exactly, without reordering `v`: one histogram of
// the values between their extremes finds the bins holding the order statistics at floor h and
// floor h + 1 (the bin is a non-decreasing function of the value, so the bins keep the order),
// a selection among those bins' values alone gives them. O(n) in passes that move nothing: for
// the large float samples a display stretch takes its quantiles of. NaN for an empty sample; a
// sample with NaN or infinite values goes to the selection itself.
template <class T>
std::vector<double> QuantilesByHistogram(const std::vector<T>& v, std::initializer_list<double> qs) {
  std::vector<double> out;
  if (v.empty()) return std::vector<double>(qs.size(), std::numeric_limits<double>::quiet_NaN());
  double lo = double(v[0]), hi = lo;
  bool nan = false;
  for (const T& x : v) lo = std::min(lo, double(x)), hi = std::max(hi, double(x)), nan |= std::isnan(double(x));
  if (!nan && !(hi > lo)) return std::vector<double>(qs.size(), lo);
  constexpr int kBins = 4096;
  const double scale = kBins / (hi - lo);
  if (nan || !std::isfinite(lo) || !std::isfinite(hi) || !std::isfinite(scale)) {  // NaN, infinite extremes or a subnormal range: the selection itself
    std::vector<T> copy = v;
    for (double q : qs) out.push_back(QuantileInPlace(&copy, q));
    return out;
  }
  std::vector<uint16_t> bin(v.size());  // each value's, once
  for (size_t i = 0; i < v.size(); ++i) bin[i] = uint16_t(std::min(kBins - 1, int((double(v[i]) - lo) * scale)));
  std::vector<uint32_t> counts(kBins, 0);
  for (const uint16_t b : bin) ++counts[b];
  std::vector<T> in;
  for (double q : qs) {
    const double h = std::clamp(q, 0.0, 1.0) * double(v.size() - 1);
    const uint64_t k = uint64_t(std::floor(h));
    const uint64_t k_next = std::min<uint64_t>(k + 1, v.size() - 1);
    // The bins of order statistics k and k_next, and how many values lie below the first.
    uint64_t below = 0;
    int b = 0;
    while (below + counts[size_t(b)] <= k) below += counts[size_t(b++)];
    int b_next = b;
    for (uint64_t through = below + counts[size_t(b)]; through <= k_next;) through += counts[size_t(++b_next)];
    in.clear();
    for (size_t i = 0; i < v.size(); ++i)
      if (bin[i] >= b && bin[i] <= b_next) in.push_back(v[i]);
    const double x_k = double(OrderStatistic(&in, size_t(k - below)));
    const double x_next = k_next == k || h == double(k) ? x_k : double(OrderStatistic(&in, size_t(k_next - below)));
    out.push_back(x_k + (h - double(k)) * (x_next - x_k));
  }
  return out;
}

// The standard error of a sample's median under a normal model, sqrt(pi / 2) sigma / sqrt(n) (the
// median's asymptotic variance pi sigma^2 / (2 n)), sigma from the median absolute deviation as
// 1.4826 MAD x n / (n - 0.8), the MAD's small-sample bias (Croux & Rousseeuw 1992's approximation,
// for n > 9). What it leaves at smaller n is taken on where a test bounds an error by it
// (tests/e2e/pano_expectations.h draws the estimator itself).
// NaN for an empty sample; 0 for one value.
template <class T>
double MedianStandardError(const std::vector<T>& v) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  const double med = Median(v);
  std::vector<double> dev;
  dev.reserve(v.size());
  for (const T& x : v) dev.push_back(std::abs(double(x) - med));
  const double n = double(v.size());
  if (n < 2) return 0;
  return std::sqrt(std::acos(-1.0) / 2) * 1.4826 * Median(dev) * n / (n - 0.8) / std::sqrt(n);
}

// The standard normal's p-quantile, by bisection on erfc (|error| < 1e-12).
inline double NormalQuantile(double p) {
  double lo = -40, hi = 40;
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    (0.5 * std::erfc(-mid / std::sqrt(2.0)) < p ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

// The p-quantile of the chi-square distribution with `dof` degrees of freedom, by Wilson and
// Hilferty's cube-root normal approximation: relative error under 1 % for dof >= 3 in the upper
// tail and dof >= 10 in the lower (at 3 dof the 2.5 % point is 16 % low).
inline double ChiSquareQuantile(double p, double dof) {
  const double z = NormalQuantile(p), a = 2.0 / (9.0 * dof);
  const double c = 1.0 - a + z * std::sqrt(a);
  return dof * std::max(c * c * c, 1e-12);
}

}  // namespace panoptes
