#include "validation/rig_stage.h"

#include <cmath>
#include <filesystem>
#include <iomanip>
#include <limits>
#include <optional>
#include <sstream>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/common/counter_rng.h"
#include "core/common/error.h"
#include "core/imu/gyro_attitude.h"
#include "core/io/pcd.h"
#include "core/io/rig_yaml.h"
#include "core/io/vlp16_pcap.h"
#include "scenes/gltf_loader.h"
#include "sim/embree_scene.h"
#include "sim/imu_trajectory.h"
#include "sim/target_poses.h"
#include "validation/imu_stage.h"
#include "validation/intrinsics_stage.h"
#include "validation/plots.h"
#include "core/common/units.h"

namespace panoptes::validation {
namespace fs = std::filesystem;
namespace {

using Vector6d = Eigen::Matrix<double, 6, 1>;

std::string Fmt(double v, int prec = 3) {
  std::ostringstream os;
  os << std::setprecision(prec) << v;
  return os.str();
}

// Errors of a pose estimate against the truth: rotation angle (deg), translation (mm), and the
// largest |error| / sd over the six components of pose_covariance.h (null without covariance).
nlohmann::json ScorePose(const calib::PoseEstimate& e, const geometry::Pose& truth) {
  const Vector6d err = estimation::PoseError(e.T, truth);
  nlohmann::json j = {{"rot_err_deg", err.head<3>().norm() / kDeg}, {"trans_err_mm", err.tail<3>().norm() * 1e3}};
  if (e.covariance_ok) {
    const Vector6d sd = e.covariance.diagonal().cwiseSqrt();
    j["rot_std_deg"] = std::vector<double>{sd[0] / kDeg, sd[1] / kDeg, sd[2] / kDeg};
    j["t_std_mm"] = std::vector<double>{sd[3] * 1e3, sd[4] * 1e3, sd[5] * 1e3};
    j["err_over_std_max"] = err.cwiseQuotient(sd).cwiseAbs().maxCoeff();
  } else {
    j["rot_std_deg"] = j["t_std_mm"] = j["err_over_std_max"] = nullptr;
  }
  return j;
}

// The rig seen from above (rig frame: x right, z forward): each sensor's true position and axis
// beside the estimate, whose errors are magnified so that they show.
std::string PlotRigTopView(const RigStageResult& r, const Scenario& s, const std::string& dir) {
  constexpr double kMagnify = 100, kAxis = 0.25;
  std::vector<plots::Series> series;
  auto axis = [&](const std::string& label, const Eigen::Vector3d& c, const Eigen::Vector3d& d, plots::Rgb color) {
    plots::Series ser{label, {}, {}, color};
    for (int i = 0; i <= 12; ++i) {
      const Eigen::Vector3d p = c + (kAxis * i / 12.0) * d.normalized();
      ser.x.push_back(p.x());
      ser.y.push_back(p.z());
    }
    series.push_back(ser);
  };
  auto magnified = [&](const Eigen::Vector3d& truth, const Eigen::Vector3d& est) { return truth + kMagnify * (est - truth); };
  const plots::Rgb kTrue{31, 119, 180}, kEst{214, 39, 40};
  axis("reference " + s.rig.reference, Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitZ(), {0, 0, 0});
  for (const auto& c : r.cameras) {
    axis(c.name + " true", c.truth.translation(), c.truth.linear().col(2), kTrue);
    axis(c.name + " estimated (errors x100)", magnified(c.truth.translation(), c.joint.T.translation()),
         magnified(c.truth.linear().col(2), c.joint.T.linear().col(2)), kEst);
  }
  const auto& lrf = s.rig.T_rig_rangefinder;
  axis("rangefinder beam true", lrf.translation(), lrf.linear().col(2), {44, 160, 44});
  axis("rangefinder beam estimated (x100)", magnified(lrf.translation(), r.calibration.rangefinder->origin_cam),
       magnified(lrf.linear().col(2), r.calibration.rangefinder->direction_cam), {255, 127, 14});
  const Eigen::Vector3d imu_forward = s.rig.T_rig_imu.linear().col(1);  // the IMU's y: forward
  axis("IMU forward axis true", s.rig.T_rig_imu.translation(), imu_forward, {148, 103, 189});
  axis("IMU forward axis estimated (x100)", s.rig.T_rig_imu.translation(),
       magnified(imu_forward, r.calibration.cam_imu->optimal.q_cam_imu.toRotationMatrix().col(1)), {140, 86, 75});
  fs::create_directories(dir);
  const std::string png = (fs::path(dir) / "rig_top_view.png").string();
  plots::Scatter(png, "Rig from above: true vs estimated (errors x100)", "x right (m)", "z forward (m)", series);
  return png;
}

}  // namespace

RigStageInputs RigInputsFrom(const Scenario& s, const IntrinsicsStageResult& intrinsics, const ImuStageResult& imu) {
  RigStageInputs in;
  in.imu_model = imu.model;
  for (const auto& c : intrinsics.cameras) {
    auto& k = in.intrinsics[c.name];
    k.camera = c.summary.camera;
    if (c.summary.covariance_ok) k.covariance = c.summary.covariance;
    for (size_t v = 0; v < c.views.size(); ++v)
      k.views.push_back({c.name + "/intrinsics_" + std::to_string(v), c.views[v].object_points, c.views[v].image_points});
  }
  return in;
}

bool RigStageOptions::IsValid(std::string* why) const {
  if (out_dir.empty()) {
    *why = "out_dir is empty";
    return false;
  }
  RigDatasetOptions d = dataset;
  d.dir = out_dir;
  return d.IsValid(why);
}

RigStageResult RunRigStage(const Scenario& s, const RigStageInputs& in, const RigStageOptions& o) {
  std::string why;
  PANOPTES_INPUT_CHECK(o.IsValid(&why), "rig stage", why);
  for (const auto& c : s.cameras)
    PANOPTES_INPUT_CHECK(in.intrinsics.count(c.name), "rig stage", "no estimated intrinsics for camera '" << c.name << "'");
  const auto& R = s.rig;
  const auto& ref = R.reference;
  // The dataset, written as a recording rig would write it, then calibrated from the data.
  RigDatasetOptions dso = o.dataset;
  dso.dir = (fs::path(o.out_dir) / "dataset").string();
  dso.intrinsics_sequence = false;
  // Progress: the renders, then the detections of as many frames.
  if (o.progress) dso.progress = [&](int d, int t, const std::string& w) { o.progress(d, 2 * t, w); };
  fs::remove_all(dso.dir);
  const int rendered = SimulateRigDataset(s, in.imu_model, dso);
  calib::RigCalibrationOptions co;
  co.known_intrinsics = in.intrinsics;
  co.seed = StreamSeed(s.seed, "rig/lidar/ransac");
  if (o.progress) co.progress = [&](int d, int t, const std::string& w) { o.progress(rendered + d, rendered + t, "calibrate " + w); };
  RigStageResult result;
  result.calibration = calib::CalibrateRigDataset(io::DatasetReader(dso.dir), co);
  const auto& cal = result.calibration;
  for (const auto& c : cal.cameras) result.cameras.push_back({c.name, c.via, c.pairwise, c.joint, R.T_rig_camera.at(c.name)});
  PANOPTES_CHECK(cal.cam_imu && cal.rangefinder && cal.lidar);  // the simulated dataset has every sequence
  fs::create_directories(fs::path(o.out_dir) / "calib");
  io::WriteRigYaml((fs::path(o.out_dir) / "calib" / "rig.yaml").string(), cal.rig);

  const Eigen::Matrix3d R_cam_imu_true = R.T_rig_camera.at(ref).linear().transpose() * R.T_rig_imu.linear();
  auto cam_imu_err = [&](const calib::CamImuRotationEstimate& e) {
    return geometry::RotationAngleBetween(e.q_cam_imu.toRotationMatrix(), R_cam_imu_true) / kDeg;
  };
  const geometry::Pose T_cam_lrf_true = R.T_rig_camera.at(ref).inverse() * R.T_rig_rangefinder;
  const double lrf_dir_err = std::acos(std::clamp(cal.rangefinder->direction_cam.dot(T_cam_lrf_true.linear().col(2)), -1.0, 1.0)) / kDeg;
  const double lrf_origin_err = (cal.rangefinder->origin_cam - T_cam_lrf_true.translation()).norm();
  const geometry::Pose T_cam_lidar_true = R.T_rig_camera.at(ref).inverse() * R.T_rig_lidar;

  // Metrics and report.
  auto& m = result.metrics;
  auto& rep = result.report_lines;
  rep.push_back("## Rig (extrinsics, camera-IMU, rangefinder, lidar)");
  rep.push_back("");
  rep.push_back("| camera | via | pairwise rot / trans err | joint rot / trans err | joint std (rot, trans) | joint err / std max |");
  rep.push_back("|---|---|---|---|---|---|");
  for (const auto& c : result.cameras) {
    auto j = ScorePose(c.joint, c.truth);
    j["via"] = c.via;
    j["pairwise"] = ScorePose(c.pairwise, c.truth);
    const auto& pw = j["pairwise"];
    rep.push_back("| " + c.name + " | " + c.via + " | " + Fmt(pw["rot_err_deg"].get<double>()) + " deg / " +
                  Fmt(pw["trans_err_mm"].get<double>()) + " mm | " + Fmt(j["rot_err_deg"].get<double>()) + " deg / " +
                  Fmt(j["trans_err_mm"].get<double>()) + " mm | " +
                  (c.joint.covariance_ok ? Fmt(std::sqrt(c.joint.covariance.topLeftCorner<3, 3>().trace()) / kDeg) + " deg, " +
                                               Fmt(std::sqrt(c.joint.covariance.bottomRightCorner<3, 3>().trace()) * 1e3) + " mm"
                                         : std::string("n/a")) +
                  " | " + (j["err_over_std_max"].is_null() ? std::string("n/a") : Fmt(j["err_over_std_max"].get<double>())) + " |");
    m["rig"][c.name] = j;
  }
  m["rig"]["refinement"] = {{"rms_px_before", cal.refinement.rms_px_before},
                            {"rms_px_after", cal.refinement.rms_px_after},
                            {"views", cal.refinement.views},
                            {"corners", cal.refinement.corners}};
  m["rig"]["detection_failures"] = cal.detection_failures;
  m["rig"]["warnings"] = cal.warnings;
  rep.push_back("");
  rep.push_back("Joint refinement of every pose and intrinsics over " + std::to_string(cal.refinement.views) +
                " board views (the intrinsics views included): RMS " +
                Fmt(cal.refinement.rms_px_before) + " px (pairwise poses) -> " + Fmt(cal.refinement.rms_px_after) + " px.");
  const auto& ci = *cal.cam_imu;
  m["cam_imu"] = {{"positions", ci.positions},
                  {"paper_rot_err_deg", cam_imu_err(ci.paper)},
                  {"aligned_rot_err_deg", cam_imu_err(ci.sign_aligned)},
                  {"optimal_rot_err_deg", cam_imu_err(ci.optimal)},
                  {"optimal_std_deg", ci.optimal.std_deg.norm()},
                  {"optimal_scatter_std_deg", ci.optimal.scatter_std_deg.norm()},
                  {"optimal_levelling_std_deg", ci.optimal.levelling_std_deg.norm()},
                  {"optimal_err_over_std", cam_imu_err(ci.optimal) / ci.optimal.std_deg.norm()},
                  {"residual_rms_deg", ci.optimal.residual_rms_deg},
                  {"message", ci.message}};
  rep.push_back("");
  rep.push_back("Camera-IMU rotation from " + std::to_string(ci.positions) + " target positions (docs/method.md 5): error paper " +
                Fmt(cam_imu_err(ci.paper)) + " deg, sign-aligned " + Fmt(cam_imu_err(ci.sign_aligned)) + " deg, optimal " +
                Fmt(cam_imu_err(ci.optimal)) + " deg (std " + Fmt(ci.optimal.std_deg.norm()) + " deg: the positions' scatter " +
                Fmt(ci.optimal.scatter_std_deg.norm()) + ", the accelerometer's levelling " + Fmt(ci.optimal.levelling_std_deg.norm()) + ").");
  const auto& rf = *cal.rangefinder;
  m["lrf_cam"] = {{"hits", rf.hits},
                  {"no_return", cal.rangefinder_no_return},
                  {"rot_err_deg", lrf_dir_err},
                  {"trans_err_mm", lrf_origin_err * 1e3},
                  {"direction_std_deg", rf.covariance_ok ? nlohmann::json(rf.direction_std_deg) : nlohmann::json(nullptr)},
                  {"origin_std_mm", rf.covariance_ok ? nlohmann::json(std::vector<double>{rf.origin_std_m[0] * 1e3, rf.origin_std_m[1] * 1e3,
                                                                                         rf.origin_std_m[2] * 1e3})
                                                     : nlohmann::json(nullptr)},
                  {"residual_rms_mm", rf.residual_rms_m * 1e3}};
  rep.push_back("");
  rep.push_back("Rangefinder to reference camera from " + std::to_string(rf.hits) + " readings on the board: direction error " +
                Fmt(lrf_dir_err) + " deg (std " + Fmt(rf.direction_std_deg) + "), origin error " + Fmt(lrf_origin_err * 1e3) +
                " mm, plane residual RMS " + Fmt(rf.residual_rms_m * 1e3) + " mm.");
  m["lidar_cam"] = ScorePose(cal.lidar->T_cam_lidar, T_cam_lidar_true);
  m["lidar_cam"]["views"] = cal.lidar->views;
  m["lidar_cam"]["points"] = cal.lidar->points;
  m["lidar_cam"]["residual_rms_mm"] = cal.lidar->residual_rms_m * 1e3;
  rep.push_back("");
  rep.push_back("VLP-16 lidar to reference camera from " + std::to_string(cal.lidar->views) + " board planes (" +
                std::to_string(cal.lidar->points) + " points): rotation error " + Fmt(m["lidar_cam"]["rot_err_deg"].get<double>()) +
                " deg, translation error " + Fmt(m["lidar_cam"]["trans_err_mm"].get<double>()) + " mm, point-to-plane RMS " +
                Fmt(cal.lidar->residual_rms_m * 1e3) + " mm.");
  if (o.plots && !cal.lidar_example_image.empty()) {
    const cv::Mat example_image = cv::imread(cal.lidar_example_image, cv::IMREAD_UNCHANGED);
    // The first lidar view's scan over the reference camera's image, through the estimated
    // extrinsics and intrinsics, coloured by range.
    cv::Mat img;
    cv::Mat img8 = example_image;
    if (img8.depth() != CV_8U) cv::normalize(example_image, img8, 0, 255, cv::NORM_MINMAX, CV_8U);
    cv::cvtColor(img8, img, cv::COLOR_GRAY2BGR);
    const auto& cam = cal.refinement.intrinsics.at(ref);
    for (const auto& p : cal.lidar_example_scan.points) {
      Eigen::Vector2d uv;
      const Eigen::Vector3d pc = cal.lidar->T_cam_lidar.T * p.xyz.cast<double>();
      if (!cam.Project(pc, &uv)) continue;
      const double a = std::clamp((pc.norm() - 3.0) / 4.0, 0.0, 1.0);
      cv::circle(img, cv::Point(int(std::lround(uv.x())), int(std::lround(uv.y()))), 2,
                 cv::Scalar(255 * (1 - a), 80, 255 * a), cv::FILLED);
    }
    fs::create_directories(fs::path(o.out_dir) / "plots");
    const std::string png = (fs::path(o.out_dir) / "plots" / "lidar_over_camera.png").string();
    cv::imwrite(png, img);
    result.plot_files.push_back(png);
  }
  if (o.plots) result.plot_files.push_back(PlotRigTopView(result, s, (fs::path(o.out_dir) / "plots").string()));
  if (!o.write_images) fs::remove_all(dso.dir);
  return result;
}

}  // namespace panoptes::validation
