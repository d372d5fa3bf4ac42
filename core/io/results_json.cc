#include "core/io/results_json.h"

#include <cmath>
#include <fstream>

#include "core/common/error.h"
#include "core/geometry/pose.h"
#include "core/common/units.h"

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

namespace {
std::vector<double> Vec(const Eigen::Vector3d& v, double scale = 1) { return {v.x() * scale, v.y() * scale, v.z() * scale}; }
std::vector<double> Quat(const Eigen::Quaterniond& q) { return {q.w(), q.x(), q.y(), q.z()}; }
}  // namespace

nlohmann::json ToJson(const calib::BoardDetections& d, int cols) {
  nlohmann::json dropped = nlohmann::json::array(), defects = nlohmann::json::array();
  for (const auto& c : d.dropped_corners)
    dropped.push_back({{"view", c.view}, {"corner", {c.corner.index % cols, c.corner.index / cols}}, {"residual_px", c.corner.residual_px}});
  for (const auto& b : d.board_defects)
    defects.push_back({{"corner", {b.index % cols, b.index / cols}}, {"views_flagged", b.views_flagged}, {"median_residual_px", b.median_residual_px}});
  return {{"views_found", d.views.size()}, {"failures", d.failures}, {"dropped_corners", dropped}, {"board_defects", defects}, {"warnings", d.warnings}};
}

nlohmann::json ToJson(const estimation::PoseEstimate& e) {
  nlohmann::json j = {{"T", geometry::PoseToRowMajor(e.T)},
                      {"rot_deg", Eigen::AngleAxisd(e.T.linear()).angle() / kDeg},
                      {"t_m", Vec(e.T.translation())}};
  if (e.covariance_ok) {
    const Eigen::Matrix<double, 6, 1> sd = e.covariance.diagonal().cwiseSqrt();
    j["std"] = {{"rot_deg", Vec(sd.head<3>(), 1 / kDeg)}, {"t_mm", Vec(sd.tail<3>(), 1e3)}};
  } else {
    j["std"] = nullptr;
  }
  return j;
}

nlohmann::json ToJson(const calib::RigCalibrationSummary& s) {
  nlohmann::json j;
  j["intrinsics"] = nlohmann::json::object();
  for (const auto& [name, summary] : s.intrinsics) j["intrinsics"][name] = ToJson(summary);
  j["cameras"] = nlohmann::json::object();
  for (const auto& c : s.cameras)
    j["cameras"][c.name] = {{"via", c.via}, {"joint", ToJson(c.joint)}, {"pairwise", ToJson(c.pairwise)}};
  const auto& r = s.refinement;
  j["refinement"] = {{"rms_px_before", r.rms_px_before}, {"rms_px_after", r.rms_px_after}, {"views", r.views},
                     {"corners", r.corners}, {"covariance_message", r.covariance_message}};
  j["accel"] = nullptr;
  if (s.accel) {
    const auto& M = s.accel->misalignment;
    j["accel"] = {{"scale", Vec(s.accel->scale)}, {"bias", Vec(s.accel->bias)},
                  {"misalignment", {Vec(M.row(0).transpose()), Vec(M.row(1).transpose()), Vec(M.row(2).transpose())}},
                  {"bias_std", Vec(s.accel->bias_std)}, {"scale_std", Vec(s.accel->scale_std)},
                  {"gravity", s.accel_gravity}};
  }
  j["cam_imu"] = nullptr;
  if (s.cam_imu) {
    const auto& ci = *s.cam_imu;
    j["cam_imu"] = {{"positions", ci.positions},
                    {"paper_q_cam_imu", Quat(ci.paper.q_cam_imu)},
                    {"aligned_q_cam_imu", Quat(ci.sign_aligned.q_cam_imu)},
                    {"optimal_q_cam_imu", Quat(ci.optimal.q_cam_imu)},
                    {"optimal_std_deg", Vec(ci.optimal.std_deg)},
                    {"optimal_scatter_std_deg", Vec(ci.optimal.scatter_std_deg)},
                    {"optimal_levelling_std_deg", Vec(ci.optimal.levelling_std_deg)},
                    {"residual_rms_deg", ci.optimal.residual_rms_deg},
                    {"message", ci.message}};
  }
  j["lrf_cam"] = nullptr;
  if (s.rangefinder) {
    const auto& rf = *s.rangefinder;
    j["lrf_cam"] = {{"hits", rf.hits},
                    {"no_return", s.rangefinder_no_return},
                    {"origin_m", Vec(rf.origin_cam)},
                    {"direction", Vec(rf.direction_cam)},
                    {"origin_std_mm", rf.covariance_ok ? nlohmann::json(Vec(rf.origin_std_m, 1e3)) : nlohmann::json(nullptr)},
                    {"direction_std_deg", rf.covariance_ok ? nlohmann::json(rf.direction_std_deg) : nlohmann::json(nullptr)},
                    {"residual_rms_mm", rf.residual_rms_m * 1e3}};
  }
  j["lidar_cam"] = nullptr;
  if (s.lidar) {
    j["lidar_cam"] = ToJson(s.lidar->T_cam_lidar);
    j["lidar_cam"]["views"] = s.lidar->views;
    j["lidar_cam"]["points"] = s.lidar->points;
    j["lidar_cam"]["residual_rms_mm"] = s.lidar->residual_rms_m * 1e3;
  }
  j["detection_failures"] = s.detection_failures;
  j["warnings"] = s.warnings;
  return j;
}

AccelCalibrationFile ReadAccelCalibrationJson(const std::string& path) {
  std::ifstream f(path);
  PANOPTES_INPUT_CHECK(f.good(), path, "cannot be read");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(f);
  } catch (const nlohmann::json::exception& e) {
    throw InputError(path, std::string("not JSON: ") + e.what());
  }
  const std::string where = j.contains("accel") ? path + ": accel" : path;
  if (j.contains("accel")) j = j["accel"];
  PANOPTES_INPUT_CHECK(j.is_object(), where, "is not an accelerometer calibration (null: the dataset had no accel sequence)");
  auto vec3 = [&](const nlohmann::json& v, const std::string& key) {
    PANOPTES_INPUT_CHECK(v.is_array() && v.size() == 3, where, key << " must be 3 numbers");
    Eigen::Vector3d out;
    for (int k = 0; k < 3; ++k) {
      PANOPTES_INPUT_CHECK(v[size_t(k)].is_number() && std::isfinite(v[size_t(k)].get<double>()), where, key << " must be 3 finite numbers");
      out[k] = v[size_t(k)].get<double>();
    }
    return out;
  };
  AccelCalibrationFile out;
  for (const char* key : {"bias", "scale", "gravity"}) PANOPTES_INPUT_CHECK(j.contains(key), where, "has no " << key);
  out.calibration.bias = vec3(j["bias"], "bias");
  out.calibration.scale = vec3(j["scale"], "scale");
  PANOPTES_INPUT_CHECK(out.calibration.scale.minCoeff() > 0, where, "scale must be > 0");
  if (j.contains("misalignment")) {
    const auto& m = j["misalignment"];
    PANOPTES_INPUT_CHECK(m.is_array() && m.size() == 3, where, "misalignment must be 3 rows of 3");
    for (int r = 0; r < 3; ++r) out.calibration.misalignment.row(r) = vec3(m[size_t(r)], "misalignment row").transpose();
  }
  PANOPTES_INPUT_CHECK(j["gravity"].is_number() && j["gravity"].get<double>() > 0, where, "gravity must be a number > 0");
  out.gravity = j["gravity"].get<double>();
  return out;
}

}  // namespace panoptes::io
