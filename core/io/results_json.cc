#include "core/io/results_json.h"

#include <cmath>

namespace panoptes::io {

nlohmann::json NumberOrNull(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

nlohmann::json ToJson(const calib::IntrinsicsSummary& s) {
  const auto& sd = s.stddev;
  nlohmann::json j;
  j["rms_px"] = s.rms_px;
  j["fx"] = s.camera.fx();
  j["fy"] = s.camera.fy();
  j["cx"] = s.camera.cx();
  j["cy"] = s.camera.cy();
  const auto d = s.camera.distortion();
  j["dist"] = std::vector<double>(d.begin(), d.end());
  j["std"] = {{"fx", NumberOrNull(sd[0])}, {"fy", NumberOrNull(sd[1])}, {"cx", NumberOrNull(sd[2])},
              {"cy", NumberOrNull(sd[3])},
              {"dist", {NumberOrNull(sd[4]), NumberOrNull(sd[5]), NumberOrNull(sd[6]), NumberOrNull(sd[7]), NumberOrNull(sd[8])}}};
  if (s.covariance_ok) {
    nlohmann::json rows = nlohmann::json::array();
    for (int r = 0; r < s.covariance.rows(); ++r) {
      std::vector<double> row(size_t(s.covariance.cols()));
      for (int c = 0; c < s.covariance.cols(); ++c) row[size_t(c)] = s.covariance(r, c);
      rows.push_back(row);
    }
    j["covariance"] = rows;
    j["projection_std_px_max"] = NumberOrNull(s.projection.max_px);
    j["projection_std_px_rms"] = NumberOrNull(s.projection.rms_px);
    j["projection_std_aligned_px_max"] = NumberOrNull(s.projection_aligned.max_px);
    j["projection_std_aligned_px_rms"] = NumberOrNull(s.projection_aligned.rms_px);
    j["projection_std_board_frame_px_max"] = NumberOrNull(s.projection_board_frame.max_px);
    j["projection_std_board_frame_px_rms"] = NumberOrNull(s.projection_board_frame.rms_px);
    j["projection_grid_invalid"] = s.projection.invalid;
  } else {
    j["covariance"] = nullptr;
    j["projection_std_px_max"] = nullptr;
    j["projection_std_px_rms"] = nullptr;
    j["projection_std_aligned_px_max"] = nullptr;
    j["projection_std_aligned_px_rms"] = nullptr;
    j["projection_std_board_frame_px_max"] = nullptr;
    j["projection_std_board_frame_px_rms"] = nullptr;
    j["covariance_failure"] = s.covariance_message;
  }
  j["views_used"] = s.views_used;
  j["views_rejected"] = s.views_rejected;
  j["coverage"] = s.coverage;
  j["k3_fixed_by_selection"] = s.k3_fixed_by_selection;
  j["solver_iterations"] = s.solver_iterations;
  j["initial_rms_px"] = s.initial_rms_px;
  j["warnings"] = s.warnings;
  return j;
}

}  // namespace panoptes::io
