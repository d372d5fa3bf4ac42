#include "core/imu/record_checks.h"

#include <algorithm>
#include <sstream>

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

}  // namespace panoptes::imu
