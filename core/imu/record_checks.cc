#include "core/imu/record_checks.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "core/common/error.h"
#include "core/common/statistics.h"

namespace panoptes::imu {

size_t CountSaturatedSamples(const std::vector<Eigen::Vector3d>& r, std::string* message) {
  size_t total = 0;
  std::ostringstream os;
  for (int a = 0; a < 3; ++a) {
    if (r.empty()) break;
    double lo = r[0][a], hi = r[0][a];
    for (const auto& v : r) {
      lo = std::min(lo, v[a]);
      hi = std::max(hi, v[a]);
    }
    size_t count = 0;
    for (double extreme : {lo, hi}) {
      size_t run = 0;
      for (size_t i = 0; i <= r.size(); ++i) {
        if (i < r.size() && r[i][a] == extreme) { ++run; continue; }
        if (run >= 3) count += run;
        run = 0;
      }
    }
    if (count) os << (total ? ", " : "") << count << " on axis " << "xyz"[a];
    total += count;
  }
  if (total && message) *message = "saturated samples (clipped at full scale): " + os.str() + "; they bias the calibration";
  return total;
}

void CheckRecord(const std::vector<double>& t, const std::vector<Eigen::Vector3d>& v) {
  const char* src = "recording";
  PANOPTES_INPUT_CHECK(t.size() == v.size() && t.size() >= 3, src, "needs >= 3 samples with timestamps, got " << t.size());
  for (size_t i = 0; i < t.size(); ++i) {
    PANOPTES_INPUT_CHECK(std::isfinite(t[i]) && v[i].allFinite(), src, "sample " << i << " is not finite");
    if (i)
      PANOPTES_INPUT_CHECK(t[i] > t[i - 1], src, "timestamps not strictly increasing at sample " << i << " ("
                                                    << t[i - 1] << " then " << t[i] << ")");
  }
}

RestStatistics StatisticsAtRest(const std::vector<double>& t, const std::vector<Eigen::Vector3d>& v, double init_s) {
  RestStatistics r;
  for (; r.samples < t.size() && t[r.samples] - t[0] <= init_s; ++r.samples) r.mean += v[r.samples];
  PANOPTES_INPUT_CHECK(r.samples >= 10, "recording",
                       "fewer than 10 samples in the first " << init_s << " s at rest (got " << r.samples << ")");
  r.mean /= double(r.samples);
  for (size_t i = 0; i < r.samples; ++i) r.sigma += (v[i] - r.mean).cwiseAbs2();
  r.sigma = (r.sigma / double(r.samples - 1)).cwiseSqrt();
  return r;
}

Eigen::Vector3d RobustRestMean(const std::vector<Eigen::Vector3d>& v, double k, size_t* left_out) {
  PANOPTES_INPUT_CHECK(!v.empty(), "recording", "no readings at rest");
  Eigen::Vector3d centre, bound;
  for (int a = 0; a < 3; ++a) {
    std::vector<double> x, dev;
    for (const auto& r : v) x.push_back(r[a]);
    centre[a] = Median(x);
    double step = std::numeric_limits<double>::infinity();  // the smallest non-zero deviation
    for (double xi : x) {
      dev.push_back(std::abs(xi - centre[a]));
      if (dev.back() > 0) step = std::min(step, dev.back());
    }
    const double sd = 1.4826 * Median(dev);
    bound[a] = k * (sd > 0 ? sd : (std::isfinite(step) ? step : 0.0));
  }
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  size_t kept = 0;
  for (const auto& r : v)
    if (((r - centre).cwiseAbs().array() <= bound.array()).all()) sum += r, ++kept;
  if (left_out) *left_out = v.size() - kept;
  return kept ? Eigen::Vector3d(sum / double(kept)) : centre;
}

}  // namespace panoptes::imu
