#include "sim/radiometry.h"

#include <cmath>
#include <string>

#include "core/common/error.h"

namespace panoptes::sim {

double PlanckSpectralRadiance(double lambda_m, double T_K) {
  constexpr double h = 6.62607015e-34, c = 299792458.0, k = 1.380649e-23;
  const double l5 = std::pow(lambda_m, 5);
  return 2.0 * h * c * c / (l5 * std::expm1(h * c / (lambda_m * k * T_K)));
}

double BlackbodyBandRadiance(double T_K, double lo, double hi) {
  constexpr int n = 512;
  const double dl = (hi - lo) / n;
  double s = PlanckSpectralRadiance(lo, T_K) + PlanckSpectralRadiance(hi, T_K);
  for (int i = 1; i < n; ++i) s += (i % 2 ? 4.0 : 2.0) * PlanckSpectralRadiance(lo + i * dl, T_K);
  return s * dl / 3.0;
}

double LwirBlackbodyRadiance(double T_K) { return BlackbodyBandRadiance(T_K, kLwirLoM, kLwirHiM); }

double LwirRadianceSlope(double T_K) {
  const double dT = 0.01;
  return (LwirBlackbodyRadiance(T_K + dT) - LwirBlackbodyRadiance(T_K - dT)) / (2 * dT);
}

}  // namespace panoptes::sim
