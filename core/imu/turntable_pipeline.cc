#include "core/imu/turntable_pipeline.h"

#include <sstream>

#include "core/common/error.h"

namespace panoptes::imu {

bool TurntableOptions::IsValid(std::string* why) const {
  std::ostringstream os;
  if (!(turn_angle_rad > 0)) os << "turn angle " << turn_angle_rad << " rad must be > 0";
  else if (!(init_s > 0)) os << "initial rest " << init_s << " s must be > 0";
  else if (!(threshold >= 0)) os << "threshold " << threshold << " must be >= 0 (0: from the rest noise)";
  else if (!(threshold_noise_factor > 0)) os << "threshold_noise_factor " << threshold_noise_factor << " must be > 0";
  else if (!(margin_s >= 0)) os << "margin " << margin_s << " s must be >= 0";
  else return true;
  if (why) *why = os.str();
  return false;
}

TurntableSummary CalibrateGyroTurntable(const std::vector<double>& t, const std::vector<Eigen::Vector3d>& w,
                                        const TurntableOptions& o, const std::vector<RotationSegment>* given) {
  std::string why;
  PANOPTES_CHECK_MSG(o.IsValid(&why), why);
  TurntableSummary s;
  CheckRecord(t, w);
  s.rest = StatisticsAtRest(t, w, o.init_s);
  if (given) {
    s.segments = *given;
    s.segments_detected = false;
  } else {
    s.threshold = o.threshold > 0 ? o.threshold : o.threshold_noise_factor * s.rest.sigma.maxCoeff();
    s.segments = DetectRotationSegments(t, w, s.rest.mean, s.threshold, o.margin_s);
  }
  s.scale = GyroScaleFromTurntable(t, w, s.segments, s.rest.mean, o.turn_angle_rad, s.rest.sigma, &s.scale_std);
  return s;
}

}  // namespace panoptes::imu
