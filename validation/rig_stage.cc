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

namespace panoptes::validation {
namespace fs = std::filesystem;
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;
using Vector6d = Eigen::Matrix<double, 6, 1>;

std::string Fmt(double v, int prec = 3) {
  std::ostringstream os;
  os << std::setprecision(prec) << v;
  return os.str();
}

// Renders and detects the target for the stage: one place for frame keys, image names and
// progress.
class Observer {
 public:
  Observer(const Scenario& s, const sim::EmbreeScene& scene, const RigStageOptions& o, int total)
      : s_(s), scene_(scene), o_(o), total_(total), dir_(fs::path(o.out_dir) / "images" / "rig") {
    if (o.write_images) fs::create_directories(dir_);
  }
  // The detection in `camera`'s image of the board at T_rig_target, the camera at T_rig_cam;
  // nothing (and a line in `failures`) when the board is not found.
  std::optional<calib::CalibrationView> See(const std::string& camera, const geometry::Pose& T_rig_cam,
                                            const geometry::Pose& T_rig_target, const std::string& view_id) {
    const SimCamera& cam = s_.Camera(camera);
    const std::string name = (dir_ / (view_id + ".png")).string();
    const cv::Mat image = RenderTargetView(s_, cam, scene_, T_rig_cam.inverse() * T_rig_target, StreamSeed(s_.seed, "rig/" + view_id));
    if (o_.write_images) cv::imwrite(name, image);
    last_image = image;
    if (o_.progress) o_.progress(++done_, total_, view_id);
    const auto det = calib::DetectBoardViews({{name, image}}, BoardDetection(s_, cam), s_.target.square_m);
    for (const auto& f : det.failures) failures.push_back(f);
    if (det.views.empty()) return std::nullopt;
    return det.views[0];
  }
  std::vector<std::string> failures;
  cv::Mat last_image;  // the latest view rendered

 private:
  const Scenario& s_;
  const sim::EmbreeScene& scene_;
  const RigStageOptions& o_;
  int total_, done_ = 0;
  fs::path dir_;
};

// A session: board views planned for the cameras (rig-frame name -> scenario camera, pose), each
// rendered in every camera; a view is kept where at least two cameras found the board.
struct SessionCamera {
  std::string entity, camera;  // the rig's name of it (a placement of the auxiliary camera), the scenario's
  geometry::Pose T_rig_cam;
};
std::vector<calib::RigBoardView> RunSession(const Scenario& s, Observer& obs, const std::string& session,
                                            const std::vector<SessionCamera>& cams, const Eigen::Vector3d& look) {
  sim::SharedViewOptions so;
  so.views = s.rig.views_per_session;
  so.look_rig = look.normalized();
  so.distance_min_m = s.rig.board_distance_m - 0.75;
  so.distance_max_m = s.rig.board_distance_m + 0.75;
  so.seed = StreamSeed(s.seed, "rig/plan/" + session);
  std::vector<sim::RigCameraView> rc;
  for (const auto& c : cams) rc.push_back({&s.Camera(c.camera).truth, c.T_rig_cam});
  const auto poses = sim::PlanSharedTargetPoses(rc, s.target, so);
  std::vector<calib::RigBoardView> views;
  for (size_t k = 0; k < poses.size(); ++k) {
    calib::RigBoardView v;
    for (const auto& c : cams) {
      std::ostringstream id;
      id << session << "_" << std::setw(2) << std::setfill('0') << k << "_" << c.entity.substr(0, c.entity.find('@'));
      if (auto seen = obs.See(c.camera, c.T_rig_cam, poses[k], id.str())) v.seen.emplace_back(c.entity, *seen);
    }
    if (v.seen.size() >= 2) views.push_back(v);
  }
  return views;
}

std::vector<calib::PairView> PairsOf(const std::vector<calib::RigBoardView>& views, const std::string& a, const std::string& b) {
  std::vector<calib::PairView> out;
  for (const auto& v : views) {
    const calib::CalibrationView *va = nullptr, *vb = nullptr;
    for (const auto& [name, view] : v.seen) {
      if (name == a) va = &view;
      if (name == b) vb = &view;
    }
    if (va && vb) out.push_back({*va, *vb});
  }
  return out;
}

calib::PoseEstimate FromPair(const calib::CameraPairSummary& p) {
  calib::PoseEstimate e;
  e.T = p.T_a_b;
  e.covariance = p.covariance;
  e.covariance_ok = p.covariance_ok;
  return e;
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
  axis("rangefinder beam estimated (x100)", magnified(lrf.translation(), r.rangefinder.origin_cam),
       magnified(lrf.linear().col(2), r.rangefinder.direction_cam), {255, 127, 14});
  const Eigen::Vector3d imu_forward = s.rig.T_rig_imu.linear().col(1);  // the IMU's y: forward
  axis("IMU forward axis true", s.rig.T_rig_imu.translation(), imu_forward, {148, 103, 189});
  axis("IMU forward axis estimated (x100)", s.rig.T_rig_imu.translation(),
       magnified(imu_forward, r.cam_imu.optimal.q_cam_imu.toRotationMatrix().col(1)), {140, 86, 75});
  fs::create_directories(dir);
  const std::string png = (fs::path(dir) / "rig_top_view.png").string();
  plots::Scatter(png, "Rig from above: true vs estimated (errors x100)", "x right (m)", "z forward (m)", series);
  return png;
}

}  // namespace

RigStageInputs RigInputsFrom(const Scenario& s, const IntrinsicsStageResult& intrinsics, const ImuStageResult& imu) {
  RigStageInputs in;
  in.imu_model = imu.model;
  in.accel = imu.accel;
  const auto object = calib::ChessboardObjectPoints(s.target.cols, s.target.rows, s.target.square_m);
  for (const auto& c : intrinsics.cameras) {
    in.intrinsics[c.name] = c.summary.camera;
    for (size_t v = 0; v < c.corners.size(); ++v)
      in.intrinsics_views[c.name].push_back({c.name + "/intrinsics_" + std::to_string(v), object, c.corners[v]});
  }
  return in;
}

bool RigStageOptions::IsValid(std::string* why) const {
  std::ostringstream os;
  if (out_dir.empty()) os << "out_dir is empty";
  else if (cam_imu_positions < 1 || cam_imu_positions > 100) os << "cam_imu_positions = " << cam_imu_positions << " must be in 1..100";
  else if (!(imu_hold_s > 0.1)) os << "imu_hold_s must be > 0.1 s";
  else if (rangefinder_views < 6 || rangefinder_views > 200) os << "rangefinder_views = " << rangefinder_views << " must be in 6..200";
  else if (lidar_views < 3 || lidar_views > 200) os << "lidar_views = " << lidar_views << " must be in 3..200";
  else if (!rangefinder.IsValid(why) || !lidar.IsValid(why)) return false;
  else return true;
  *why = os.str();
  return false;
}

RigStageResult RunRigStage(const Scenario& s, const RigStageInputs& in, const RigStageOptions& o) {
  std::string why;
  PANOPTES_INPUT_CHECK(o.IsValid(&why), "rig stage", why);
  for (const auto& c : s.cameras)
    PANOPTES_INPUT_CHECK(in.intrinsics.count(c.name), "rig stage", "no estimated intrinsics for camera '" << c.name << "'");
  const sim::EmbreeScene scene(scenes::LoadGltf(s.target_gltf).scene);
  const auto& R = s.rig;
  const int per = R.views_per_session;
  Observer obs(s, scene, o, per * (1 + int(R.direct.size())) + int(R.placements.size()) * 4 * per + o.cam_imu_positions +
                                o.rangefinder_views + o.lidar_views);
  RigStageResult result;
  const auto& ref = R.reference;
  const auto& K = in.intrinsics;  // the earlier stages' estimates, per physical camera
  std::map<std::string, geometry::Pose> init;
  std::vector<calib::RigBoardView> all_views;

  // 1. Cameras that share the reference's field: one session seen by all, a pair solve each.
  std::vector<SessionCamera> front{{ref, ref, R.T_rig_camera.at(ref)}};
  for (const auto& d : R.direct) front.push_back({d, d, R.T_rig_camera.at(d)});
  const auto front_views = RunSession(s, obs, "front", front, Eigen::Vector3d::UnitZ());
  all_views.insert(all_views.end(), front_views.begin(), front_views.end());
  for (const auto& d : R.direct) {
    const auto pair = calib::CalibrateCameraPair(K.at(ref), K.at(d), PairsOf(front_views, ref, d));
    result.cameras.push_back({d, "direct", FromPair(pair), {}, R.T_rig_camera.at(d)});
    init[d] = pair.T_a_b;
  }
  // 2. Cameras beside the reference: through the auxiliary camera at its placement.
  for (const auto& p : R.placements) {
    const std::string side = p.name.substr(p.name.find('@') + 1);
    const auto to_ref = RunSession(s, obs, side + "_ref", {{p.name, R.auxiliary, p.T_rig_aux}, {ref, ref, R.T_rig_camera.at(ref)}},
                                   p.look_reference);
    const auto to_cam = RunSession(s, obs, side + "_cam", {{p.name, R.auxiliary, p.T_rig_aux}, {p.camera, p.camera, R.T_rig_camera.at(p.camera)}},
                                   p.look_camera);
    const auto aux_ref = calib::CalibrateCameraPair(K.at(R.auxiliary), K.at(ref), PairsOf(to_ref, p.name, ref));
    const auto aux_cam = calib::CalibrateCameraPair(K.at(R.auxiliary), K.at(p.camera), PairsOf(to_cam, p.name, p.camera));
    const auto chained = calib::ChainThroughAuxiliary(aux_ref, aux_cam);
    result.cameras.push_back({p.camera, p.name, chained, {}, R.T_rig_camera.at(p.camera)});
    init[p.name] = aux_ref.T_a_b.inverse();
    init[p.camera] = chained.T;
    all_views.insert(all_views.end(), to_ref.begin(), to_ref.end());
    all_views.insert(all_views.end(), to_cam.begin(), to_cam.end());
  }
  // 3. One joint refinement of every pose and every camera's intrinsics over all views.
  for (const auto& [camera, views] : in.intrinsics_views)
    for (const auto& v : views) all_views.push_back({{{camera, v}}});
  calib::RigRefinementOptions rro;
  rro.refine_intrinsics = true;
  result.refinement = calib::RefineRigExtrinsics(K, ref, init, all_views, rro);
  for (auto& c : result.cameras) c.joint = result.refinement.T_ref_camera.at(c.name);

  // 4. Camera-IMU rotation (METHOD.md 5). The rig stands still, tilted; the target is set to M
  // known angular positions in front of the reference camera. The IMU levels itself from its
  // calibrated accelerometer (eq. 4; heading 0), so the world frame of the known positions is
  // the level frame with the IMU's heading — W below.
  const Eigen::Matrix3d R_world_rig = (Eigen::AngleAxisd(-1.5 * kDeg, Eigen::Vector3d::UnitX()) *
                                       Eigen::AngleAxisd(2.5 * kDeg, Eigen::Vector3d::UnitY())).toRotationMatrix() *
                                      (Eigen::Matrix3d() << 1, 0, 0, 0, 0, 1, 0, -1, 0).finished();
  const Eigen::Matrix3d R_world_imu = R_world_rig * R.T_rig_imu.linear();
  imu::MahonyFilter level;
  level.Initialise(R_world_imu.transpose() * Eigen::Vector3d::UnitZ());  // the true specific force, up
  const Eigen::Matrix3d R_W_world = level.q_world_imu().toRotationMatrix() * R_world_imu.transpose();
  PANOPTES_CHECK((R_W_world * Eigen::Vector3d::UnitZ() - Eigen::Vector3d::UnitZ()).norm() < 1e-9);  // a heading turn
  sim::PosePlanOptions po = s.poses;
  po.views = o.cam_imu_positions;
  po.seed = StreamSeed(s.seed, "rig/cam_imu/positions");
  const auto positions = sim::PlanTargetPoses(s.Camera(ref).truth, s.target, po);
  const double g0 = in.imu_model.gravity;
  std::vector<calib::CamImuObservation> cam_imu_obs;
  for (size_t n = 0; n < positions.size(); ++n) {
    const geometry::Pose T_rig_target = R.T_rig_camera.at(ref) * positions[n];
    auto seen = obs.See(ref, R.T_rig_camera.at(ref), T_rig_target, "cam_imu_" + std::to_string(n));
    if (!seen) continue;
    const geometry::Pose T_cam_target = calib::BoardPoseByPnP(result.refinement.intrinsics.at(ref), *seen);
    const auto still = sim::MakeStatic(R_world_imu, o.imu_hold_s, g0);
    const auto rec = sim::SimulateImu(*still, in.imu_model, StreamSeed(s.seed, "rig/cam_imu/imu", n));
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (const auto& smp : rec.samples) mean += smp.accel;
    mean /= double(rec.samples.size());
    imu::MahonyFilter filter;
    filter.Initialise(in.accel.Apply(mean));
    cam_imu_obs.push_back({Eigen::Quaterniond(T_cam_target.linear()),
                           Eigen::Quaterniond(R_W_world * R_world_rig * (R.T_rig_camera.at(ref).linear() * positions[n].linear())),
                           filter.q_world_imu()});
  }
  result.cam_imu = calib::EstimateCamImuRotation(cam_imu_obs);
  const Eigen::Matrix3d R_cam_imu_true = R.T_rig_camera.at(ref).linear().transpose() * R.T_rig_imu.linear();
  auto cam_imu_err = [&](const calib::CamImuRotationEstimate& e) {
    return geometry::RotationAngleBetween(e.q_cam_imu.toRotationMatrix(), R_cam_imu_true) / kDeg;
  };

  // 5. Rangefinder to reference camera (METHOD.md 6): readings on the board at stratified ranges.
  sim::BeamViewOptions bo;
  bo.views = o.rangefinder_views;
  bo.range_min_m = 2.5;
  bo.range_max_m = 8.0;
  bo.max_tilt_deg = 50;  // steep planes fix the hit's position across the beam (the origin)
  bo.seed = StreamSeed(s.seed, "rig/lrf/positions");
  const auto beam_poses = sim::PlanBeamTargetPoses({&s.Camera(ref).truth, R.T_rig_camera.at(ref)}, R.T_rig_rangefinder, s.target, bo);
  std::vector<calib::BeamHit> hits;
  int lrf_no_return = 0;
  for (size_t k = 0; k < beam_poses.size(); ++k) {
    const auto reading = sim::MeasureRange(scene, beam_poses[k].inverse() * R.T_rig_rangefinder, o.rangefinder,
                                           StreamSeed(s.seed, "rig/lrf/noise"), k, 0, "range0");
    auto seen = obs.See(ref, R.T_rig_camera.at(ref), beam_poses[k], "lrf_" + std::to_string(k));
    if (!reading.valid) ++lrf_no_return;
    if (!seen || !reading.valid) continue;
    // The plane n . p = h and its uncertainty at the hit, from the board pose's covariance
    // (calib::PlaneCovariance, over [b1 . dn, b2 . dn, dh]): d(n . p - h) = g . [..] with
    // g = [b1 . p, b2 . p, -1], at p where the optical axis meets the plane (the beam runs
    // within centimetres of it); with the rangefinder's specified noise.
    const auto board = calib::RefineBoardPose(result.refinement.intrinsics.at(ref), *seen);
    const Eigen::Vector3d n = board.T.linear().col(2);
    const double h = n.dot(board.T.translation());
    const Eigen::Vector3d p = (h / n.z()) * Eigen::Vector3d::UnitZ();
    const auto [b1, b2] = calib::PlaneTangentBasis(n);
    const Eigen::Vector3d g(b1.dot(p), b2.dot(p), -1);
    const double plane_var = board.covariance_ok ? g.dot(calib::PlaneCovariance(board) * g) : 0.0;
    hits.push_back({seen->name, n, h, reading.range_m, std::sqrt(plane_var + std::pow(o.rangefinder.noise_sigma_m, 2))});
  }
  result.rangefinder = calib::CalibrateRangefinder(hits);
  const geometry::Pose T_cam_lrf_true = R.T_rig_camera.at(ref).inverse() * R.T_rig_rangefinder;
  const double lrf_dir_err = std::acos(std::clamp(result.rangefinder.direction_cam.dot(T_cam_lrf_true.linear().col(2)), -1.0, 1.0)) / kDeg;
  const double lrf_origin_err = (result.rangefinder.origin_cam - T_cam_lrf_true.translation()).norm();

  // 6. Lidar to reference camera (METHOD.md 6): boards at 3-6 m tilted about both axes; per
  // view the camera's board plane with its covariance and the lidar's scan, segmented by the
  // dominant plane (RANSAC), each point's noise along the normal from the sensor's model.
  sim::SharedViewOptions lo;
  lo.views = o.lidar_views;
  lo.distance_min_m = 3.0;
  lo.distance_max_m = 6.0;
  lo.max_tilt_deg = 40;
  lo.seed = StreamSeed(s.seed, "rig/lidar/positions");
  const auto lidar_poses = sim::PlanSharedTargetPoses({{&s.Camera(ref).truth, R.T_rig_camera.at(ref)}}, s.target, lo);
  std::vector<calib::LidarPlaneView> planes;
  rig::LidarScan example_scan;
  cv::Mat example_image;
  for (size_t k = 0; k < lidar_poses.size(); ++k) {
    // The simulated revolution goes through the VLP-16's UDP packets and the decoder a real
    // capture takes (2 mm ranges, 0.01 deg azimuths); kept as PCAP and PCD beside the images.
    const auto simulated = sim::SimulateVlp16Scan(scene, lidar_poses[k].inverse() * R.T_rig_lidar, o.lidar,
                                                  StreamSeed(s.seed, "rig/lidar/noise"), k, 0, "lidar0");
    rig::LidarScan scan{simulated.t_ns, simulated.sensor, {}};
    const auto packets = io::EncodeVlp16Packets(simulated, o.lidar.rotation_hz, o.lidar.mode);
    for (size_t i = 0; i < packets.size(); ++i) {
      const auto pts = io::DecodeVlp16Packet(packets[i].data(), packets[i].size(), 0, "lidar packet " + std::to_string(i));
      scan.points.insert(scan.points.end(), pts.begin(), pts.end());
    }
    if (o.write_images) {
      const fs::path stem = fs::path(o.out_dir) / "images" / "rig" / ("lidar_" + std::to_string(k));
      io::WriteVlp16Pcap(stem.string() + ".pcap", {simulated}, o.lidar.rotation_hz, o.lidar.mode);
      io::WritePcd(stem.string() + ".pcd", scan);
    }
    auto seen = obs.See(ref, R.T_rig_camera.at(ref), lidar_poses[k], "lidar_" + std::to_string(k));
    if (!seen) continue;
    std::vector<Eigen::Vector3d> pts;
    for (const auto& p : scan.points) pts.push_back(p.xyz.cast<double>());
    auto on_board = calib::DominantPlanePoints(pts, 0.1, 30, StreamSeed(s.seed, "rig/lidar/ransac", k));
    if (on_board.empty()) continue;
    const auto board = calib::RefineBoardPose(result.refinement.intrinsics.at(ref), *seen);
    if (!board.covariance_ok) continue;
    calib::LidarPlaneView v;
    v.name = seen->name;
    v.normal_cam = board.T.linear().col(2);
    v.offset_m = v.normal_cam.dot(board.T.translation());
    v.plane_covariance = calib::PlaneCovariance(board);
    for (const auto& p : on_board) v.point_sigma_m.push_back(o.lidar.range_sigma_m * (1 + p.norm() / o.lidar.range_max_m));
    v.points_lidar = std::move(on_board);
    planes.push_back(std::move(v));
    if (example_scan.points.empty()) {
      example_scan = scan;
      example_image = obs.last_image.clone();
    }
  }
  result.lidar = calib::CalibrateLidarCamera(planes);
  const geometry::Pose T_cam_lidar_true = R.T_rig_camera.at(ref).inverse() * R.T_rig_lidar;

  // The calibrated rig.
  rig::Rig& est = result.estimated;
  for (const auto& c : s.cameras) {
    if (c.name == R.auxiliary) continue;
    rig::Sensor sensor;
    sensor.name = c.name;
    sensor.band = c.sensor.band;
    sensor.intrinsics = result.refinement.intrinsics.at(c.name);
    if (c.name == ref) sensor.role = "reference";
    else sensor.T_rig_sensor = result.refinement.T_ref_camera.at(c.name).T;
    est.sensors.push_back(sensor);
  }
  rig::Sensor imu0;
  imu0.name = "imu0";
  imu0.kind = rig::SensorKind::kImu;
  imu0.T_rig_sensor.linear() = result.cam_imu.optimal.q_cam_imu.toRotationMatrix();
  imu0.T_rig_sensor.translation() = R.T_rig_imu.translation();  // the mechanical design value: not calibrated
  est.sensors.push_back(imu0);
  rig::Sensor lidar0;
  lidar0.name = "lidar0";
  lidar0.kind = rig::SensorKind::kLidar;
  lidar0.T_rig_sensor = R.T_rig_camera.at(ref) * result.lidar.T_cam_lidar.T;
  est.sensors.push_back(lidar0);
  rig::Sensor lrf;
  lrf.name = "range0";
  lrf.kind = rig::SensorKind::kRangefinder;
  lrf.T_rig_sensor.linear() = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), result.rangefinder.direction_cam).toRotationMatrix();
  lrf.T_rig_sensor.translation() = result.rangefinder.origin_cam;
  est.sensors.push_back(lrf);
  fs::create_directories(fs::path(o.out_dir) / "calib");
  io::WriteRigYaml((fs::path(o.out_dir) / "calib" / "rig.yaml").string(), est);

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
  m["rig"]["refinement"] = {{"rms_px_before", result.refinement.rms_px_before},
                            {"rms_px_after", result.refinement.rms_px_after},
                            {"views", result.refinement.views},
                            {"corners", result.refinement.corners}};
  m["rig"]["detection_failures"] = obs.failures;
  rep.push_back("");
  rep.push_back("Joint refinement of every pose and intrinsics over " + std::to_string(result.refinement.views) +
                " board views (the intrinsics views included): RMS " +
                Fmt(result.refinement.rms_px_before) + " px (pairwise poses) -> " + Fmt(result.refinement.rms_px_after) + " px.");
  const auto& ci = result.cam_imu;
  m["cam_imu"] = {{"positions", ci.positions},
                  {"paper_rot_err_deg", cam_imu_err(ci.paper)},
                  {"aligned_rot_err_deg", cam_imu_err(ci.sign_aligned)},
                  {"optimal_rot_err_deg", cam_imu_err(ci.optimal)},
                  {"optimal_std_deg", ci.optimal.std_deg.norm()},
                  {"residual_rms_deg", ci.optimal.residual_rms_deg},
                  {"message", ci.message}};
  rep.push_back("");
  rep.push_back("Camera-IMU rotation from " + std::to_string(ci.positions) + " target positions (METHOD.md 5): error paper " +
                Fmt(cam_imu_err(ci.paper)) + " deg, sign-aligned " + Fmt(cam_imu_err(ci.sign_aligned)) + " deg, optimal " +
                Fmt(cam_imu_err(ci.optimal)) + " deg (scatter std " + Fmt(ci.optimal.std_deg.norm()) + " deg).");
  const auto& rf = result.rangefinder;
  m["lrf_cam"] = {{"hits", rf.hits},
                  {"no_return", lrf_no_return},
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
  m["lidar_cam"] = ScorePose(result.lidar.T_cam_lidar, T_cam_lidar_true);
  m["lidar_cam"]["views"] = result.lidar.views;
  m["lidar_cam"]["points"] = result.lidar.points;
  m["lidar_cam"]["residual_rms_mm"] = result.lidar.residual_rms_m * 1e3;
  rep.push_back("");
  rep.push_back("VLP-16 lidar to reference camera from " + std::to_string(result.lidar.views) + " board planes (" +
                std::to_string(result.lidar.points) + " points): rotation error " + Fmt(m["lidar_cam"]["rot_err_deg"].get<double>()) +
                " deg, translation error " + Fmt(m["lidar_cam"]["trans_err_mm"].get<double>()) + " mm, point-to-plane RMS " +
                Fmt(result.lidar.residual_rms_m * 1e3) + " mm.");
  if (o.plots && !example_image.empty()) {
    // The first lidar view's scan over the reference camera's image, through the estimated
    // extrinsics and intrinsics, coloured by range.
    cv::Mat img;
    cv::Mat img8 = example_image;
    if (img8.depth() != CV_8U) cv::normalize(example_image, img8, 0, 255, cv::NORM_MINMAX, CV_8U);
    cv::cvtColor(img8, img, cv::COLOR_GRAY2BGR);
    const auto& cam = result.refinement.intrinsics.at(ref);
    for (const auto& p : example_scan.points) {
      Eigen::Vector2d uv;
      const Eigen::Vector3d pc = result.lidar.T_cam_lidar.T * p.xyz.cast<double>();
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
  return result;
}

}  // namespace panoptes::validation
