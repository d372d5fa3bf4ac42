// The project's sample statistics, one definition each (issue 21): quantiles of a sample, the
// normal and chi-square quantiles.
#pragma once

#include <algorithm>
#include <cmath>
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
template <class T>
double Quantile(std::vector<T> v, double q) {
  return QuantileInPlace(&v, q);
}
template <class T>
double Median(std::vector<T> v) {
  return QuantileInPlace(&v, 0.5);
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
