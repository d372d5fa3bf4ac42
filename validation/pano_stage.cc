#include "validation/pano_stage.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <map>
#include <memory>
#include <sstream>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/common/counter_rng.h"
#include "core/common/error.h"
#include "core/imu/gyro_attitude.h"
#include "core/pano/fusion.h"
#include "core/pano/roi_pipeline.h"
#include "scenes/gltf_loader.h"
#include "sim/embree_scene.h"
#include "validation/city_views.h"
#include "validation/flight_dataset.h"
#include "validation/pano_scoring.h"
#include "validation/plots.h"
#include "validation/rig_dataset.h"
#include "core/common/units.h"

namespace panoptes::validation {
namespace fs = std::filesystem;
namespace {


std::string Fmt(const nlohmann::json& v) {
  if (v.is_null()) return "n/a";
  std::ostringstream os;
  os << std::setprecision(3) << v.get<double>();
  return os.str();
}

// One way of building the ROI: its range sensor, depth method and view.
struct Variant {
  std::string key;
  pano::RangeSource range;
  pano::DepthMethod method;
  double max_edge_deg;
  bool flight;                // on the flight's one ROI path; else from the still view
  bool offset_view = false;   // the viewer-offset ROI, judged from the offset eye
  bool eye_ignored = false;   // ... rendered with eq. 11 (the eye at 0)
  bool true_depth = false;    // each pixel's true distance (what any range sensor's density approaches)
  int lrf_points = 0;         // the still view's first N aimed readings (0: rangefinder_points)
};

// The variants the stage runs: the headline ones (on the flight unless o.flight is false), the
// still view's, and the readings sweep (experiments).
std::vector<Variant> Variants(const PanoStageOptions& o) {
  using pano::DepthMethod;
  using pano::RangeSource;
  const bool f = o.flight;
  // The rangefinder's grid is ~2.5 deg; with readings missing, its continuous surface bridges up to 8 deg.
  std::vector<Variant> v = {{"with_range", RangeSource::kLidar, DepthMethod::kContinuous, o.max_edge_deg, f},
                            {"lidar_paper", RangeSource::kLidar, DepthMethod::kPaper, 180, f},
                            {"lrf", RangeSource::kRangefinder, DepthMethod::kPaper, 180, false},
                            {"lrf_continuous", RangeSource::kRangefinder, DepthMethod::kContinuous, 8, false},
                            {"no_range", RangeSource::kNone, DepthMethod::kPaper, 180, f},
                            {"true_depth", RangeSource::kNone, DepthMethod::kPaper, 180, false, false, false, true},
                            {"viewer_offset", RangeSource::kLidar, DepthMethod::kContinuous, o.max_edge_deg, f, true},
                            {"viewer_offset_ignored", RangeSource::kLidar, DepthMethod::kContinuous, o.max_edge_deg, f, true, true}};
  // The still view without range: what its rangefinder variants compare with (like with like).
  if (f) v.push_back({"still_no_range", RangeSource::kNone, DepthMethod::kPaper, 180, false});
  for (int n : o.rangefinder_sweep)
    if (o.experiments) v.push_back({"lrf_" + std::to_string(n), RangeSource::kRangefinder, DepthMethod::kPaper, 180, false, false, false, false, n});
  return v;
}

// The ROI a variant renders, and the one it is judged by (its eye). The viewer-offset
// experiment (docs/method.md 8): the paper's t_head = [0, 2, 2] (2 m up and 2 m back) at 60 x 45 deg,
// rendered with eq. 12 (the virtual camera at the eye) and with eq. 11 (the eye ignored), both
// against what the eye sees.
pano::RoiSpec JudgedSpec(const Variant& v, const PanoStageOptions& o) {
  pano::RoiSpec s = o.roi;
  if (v.offset_view) s.fov_w_deg = 60, s.fov_h_deg = 45, s.eye_H = Eigen::Vector3d(0, -2, -2);
  return s;
}
pano::RoiSpec RenderedSpec(const Variant& v, const PanoStageOptions& o) {
  pano::RoiSpec s = JudgedSpec(v, o);
  if (v.eye_ignored) s.eye_H.setZero();
  return s;
}

// One view of the city the layers are scored in: the rig's true pose, the horizon the ROI was
// rendered in, the true camera of each layer, and what the scoring found.
struct View {
  geometry::Pose T_world_rig;
  Eigen::Matrix3d R_ref_H;
  double horizon_err_arcmin = 0;
  std::map<std::string, TruthCamera> cams;  // by camera name
  std::map<std::string, cv::Mat> frames;    // the rig cameras' frames (images/pano/frame_*.png)
};

// The horizon's tilt: the computed H's up (-y) against the true H's (the true attitude and
// camera-IMU rotation).
double HorizonErrArcmin(const Scenario& s, const geometry::Pose& T_world_rig, const Eigen::Matrix3d& R_ref_H) {
  const Eigen::Matrix3d R_world_imu = ZupFromCity() * T_world_rig.linear() * s.rig.T_rig_imu.linear();
  const Eigen::Matrix3d R_world_H_true = T_world_rig.linear() * pano::HorizonToReference(R_world_imu, s.rig.T_rig_imu.linear());
  const Eigen::Vector3d up = T_world_rig.linear() * R_ref_H * Eigen::Vector3d::UnitY(), up_true = R_world_H_true * Eigen::Vector3d::UnitY();
  return std::acos(std::clamp(up.dot(up_true), -1.0, 1.0)) / kArcmin;
}

// One variant's layers, and what it took to make them.
struct Rendered {
  std::vector<pano::RoiLayer> layers;
  size_t range_points = 0;
  double seconds = 0;
};

// ---- The flight: steps 1 and 2 (the simulator's stream through the one ROI path) -------------

struct FlightRun {
  View view;
  std::map<std::string, Rendered> variants;
  nlohmann::json info;  // metrics.json pano.flight
};

FlightDatasetOptions FlightOptions(const PanoStageOptions& o, const std::string& city) {
  FlightDatasetOptions f;
  f.city_gltf = city;
  f.ground_s = o.flight_ground_s, f.trigger_delay_s = o.flight_delay_s, f.speed_mps = o.flight_speed_mps;
  f.camera_rate_hz = 5, f.flight_s = 0.2;  // one trigger
  f.start_along_m = o.along_m - o.flight_speed_mps * o.flight_delay_s, f.altitude_m = o.altitude_m;
  f.lidar = o.lidar, f.rangefinder = o.rangefinder;
  return f;
}

pano::RoiPipelineOptions PipelineOptions(const Variant& v, const PanoStageOptions& o, const sim::ImuModel& imu, double imu_rate_hz) {
  pano::RoiPipelineOptions p;
  p.roi = RenderedSpec(v, o);
  p.range = v.range, p.depth = v.method, p.max_edge_deg = v.max_edge_deg;
  p.registration = false;  // scored against the truth below instead
  p.gravity_mps2 = imu.gravity, p.imu_rate_hz = imu_rate_hz, p.lidar_rate_hz = o.lidar.rotation_hz;
  if (o.accel_calibration) p.accel_calibration = *o.accel_calibration, p.accel_gravity = imu.gravity;
  return p;
}

FlightRun RunFlight(const Scenario& s, const rig::Rig& est, const PanoStageOptions& o, const std::string& city,
                    const std::vector<Variant>& variants) {
  const sim::ImuModel imu = o.imu ? *o.imu : sim::ImuPreset("mpu9150", StreamSeed(s.seed, "imu/device"));
  FlightSource source(s, imu, FlightOptions(o, city));
  std::vector<std::pair<const Variant*, std::unique_ptr<pano::RoiPipeline>>> pipelines;
  for (const auto& v : variants)
    if (v.flight) pipelines.emplace_back(&v, std::make_unique<pano::RoiPipeline>(est, s.rig.reference, PipelineOptions(v, o, imu, ImuSensorYaml(s, imu).rate_hz)));
  FlightRun run;
  std::map<std::string, rig::ImageFrame> frames;  // the cameras' frames (one trigger)
  auto take = [&](const Variant& v, pano::RoiFrame&& f) {
    run.variants[v.key] = {std::move(f.layers), f.info["range_points"].get<size_t>(), f.info["seconds"].get<double>()};
    if (v.key == "with_range") run.view.R_ref_H = f.R_ref_H, run.info["frame"] = f.info, run.info["t_ns"] = f.t_ns;
  };
  while (auto m = source.Next()) {
    if (const auto* f = std::get_if<rig::ImageFrame>(&m->data)) frames[f->sensor] = *f;
    for (auto& [v, p] : pipelines)
      for (auto& f : p->Feed(*m)) take(*v, std::move(f));
  }
  for (auto& [v, p] : pipelines)
    for (auto& f : p->Finish()) take(*v, std::move(f));
  PANOPTES_INPUT_CHECK(run.info.contains("t_ns"), "pano stage", "the flight's ROI path gave no frame");
  const int64_t t = run.info["t_ns"].get<int64_t>();
  run.view.T_world_rig = source.T_city_rig(t);
  for (const auto& [name, f] : frames)  // each camera at its own (jittered) exposure
    run.view.cams[name] = {&s.Camera(name), source.T_city_rig(f.t_ns) * s.rig.T_rig_camera.at(name)}, run.view.frames[name] = f.image;
  run.view.horizon_err_arcmin = HorizonErrArcmin(s, run.view.T_world_rig, run.view.R_ref_H);
  const Eigen::Vector2d rp = imu::LevelFromGravity((ZupFromCity() * run.view.T_world_rig.linear() * s.rig.T_rig_imu.linear()).transpose() *
                                                   Eigen::Vector3d::UnitZ());
  run.info["true_roll_deg"] = rp.x() / kDeg, run.info["true_pitch_deg"] = rp.y() / kDeg;
  run.info["horizon_err_arcmin"] = run.view.horizon_err_arcmin;
  run.info["attitude"] = "the attitude filter (imu::AttitudeTracker) from a " + Fmt(o.flight_ground_s) + " s rest";
  return run;
}

// ---- The still view: steps 1 and 2 with the true attitude ---------------------------------------

struct StillView {
  View view;
  std::vector<pano::RoiSource> sources;
  std::vector<Eigen::Vector3d> lidar_H, lrf_order_H;  // range points in H; readings in farthest-point order
};

// The rig's true pose, and the horizon frame H the system computes from the IMU's attitude (the
// true one turned by attitude_error_rad) and its *estimated* camera-IMU rotation.
View StillPose(const Scenario& s, const rig::Rig& est, const PanoStageOptions& o) {
  View v;
  v.T_world_rig = geometry::Pose::Identity();
  v.T_world_rig.linear() = ZupFromCity().transpose() * BodyFromLevelRig() *
                           Eigen::AngleAxisd(o.pitch_deg * kDeg, Eigen::Vector3d::UnitX()).toRotationMatrix() *
                           Eigen::AngleAxisd(o.roll_deg * kDeg, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  v.T_world_rig.translation() = Eigen::Vector3d(o.along_m, o.altitude_m, 0);
  const Eigen::Matrix3d R_world_imu = ZupFromCity() * v.T_world_rig.linear() * s.rig.T_rig_imu.linear();
  v.R_ref_H = pano::HorizonToReference(R_world_imu * geometry::RotationFromVector(o.attitude_error_rad),
                                       est.Get("imu0", "pano stage").T_rig_sensor.linear());
  v.horizon_err_arcmin = HorizonErrArcmin(s, v.T_world_rig, v.R_ref_H);
  return v;
}

// The rangefinder aimed as the paper's operator aimed it, at surfaces within its reach: of a
// 64 x 48 grid of candidate directions over the ROI, those that return a reading, in
// farthest-point order in the image (every prefix spread over the ROI).
std::vector<Eigen::Vector3d> AimedReadings(const Scenario& s, const sim::EmbreeScene& scene, const View& v, const PanoStageOptions& o) {
  struct Reading {
    Eigen::Vector2d px;
    Eigen::Vector3d p_H;
  };
  const auto& roi = o.roi;
  std::vector<Reading> readings;
  for (int j = 0; j < 48; ++j)
    for (int i = 0; i < 64; ++i) {
      const Eigen::Vector2d px((i + 0.5) * roi.width / 64 - 0.5, (j + 0.5) * roi.height / 48 - 0.5);
      const Eigen::Vector3d d_H = (pano::RoiOrientation(roi) * pano::RoiPixelRay(roi, px.x(), px.y())).normalized();
      geometry::Pose T_world_lrf = geometry::Pose::Identity();
      T_world_lrf.linear() = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), v.T_world_rig.linear() * v.R_ref_H * d_H).toRotationMatrix();
      T_world_lrf.translation() = v.T_world_rig.translation();
      const auto r = sim::MeasureRange(scene, T_world_lrf, o.rangefinder, StreamSeed(s.seed, "pano/lrf"), uint64_t(j * 64 + i), 0, "range0");
      if (r.valid) readings.push_back({px, r.range_m * d_H});
    }
  int max_points = o.rangefinder_points;
  for (int n : o.rangefinder_sweep) max_points = std::max(max_points, n);
  std::vector<Eigen::Vector3d> order;
  std::vector<double> gap(readings.size(), 1e300);
  size_t next = 0;
  for (int k = 0; k < max_points && k < int(readings.size()); ++k) {
    order.push_back(readings[next].p_H);
    for (size_t i = 0; i < readings.size(); ++i) gap[i] = std::min(gap[i], (readings[i].px - readings[next].px).norm());
    next = size_t(std::max_element(gap.begin(), gap.end()) - gap.begin());
  }
  return order;
}

// Every rig camera's frame from its true pose, through its sensor (rendered once per pose with
// a cache); the ROI's sources carry the estimated model and pose. The lidar's revolution
// through the estimated lidar pose, and the aimed readings.
StillView MakeStillView(const Scenario& s, const rig::Rig& est, const PanoStageOptions& o, const std::string& city, const sim::EmbreeScene& scene) {
  StillView sv{StillPose(s, est, o), {}, {}, {}};
  const geometry::Pose& T_world_rig = sv.view.T_world_rig;
  for (const auto& c : s.cameras) {
    const rig::Sensor* e = est.Find(c.name);
    if (!e || !e->intrinsics || !s.rig.T_rig_camera.count(c.name)) continue;
    const geometry::Pose T_world_cam = T_world_rig * s.rig.T_rig_camera.at(c.name);
    std::ostringstream key;
    key << city << " " << s.seed << " " << c.name << std::setprecision(17);
    for (int k = 0; k < 12; ++k) key << " " << T_world_cam.matrix()(k % 3, k / 3);
    cv::Mat frame;
    if (o.frame_cache && o.frame_cache->count(key.str())) frame = o.frame_cache->at(key.str());
    else frame = RenderCityFrame(s, c, scene, T_world_cam, "pano/frame/" + c.name);
    if (o.frame_cache) (*o.frame_cache)[key.str()] = frame;
    sv.sources.push_back({c.name, *e->intrinsics, e->T_rig_sensor.inverse(), frame});
    sv.view.cams[c.name] = {&c, T_world_cam};
    sv.view.frames[c.name] = frame;
  }
  const auto scan = sim::SimulateVlp16Scan(scene, T_world_rig * s.rig.T_rig_lidar, o.lidar, StreamSeed(s.seed, "pano/lidar"), 0, 0, "lidar0");
  const geometry::Pose T_rig_lidar_est = est.Get("lidar0", "pano stage").T_rig_sensor;
  for (const auto& p : scan.points) sv.lidar_H.push_back(sv.view.R_ref_H.transpose() * (T_rig_lidar_est * p.xyz.cast<double>()));
  sv.lrf_order_H = AimedReadings(s, scene, sv.view, o);
  return sv;
}

Rendered RenderStill(const Variant& v, const PanoStageOptions& o, const StillView& sv, const RoiTruth& truth) {
  const pano::RoiSpec spec = RenderedSpec(v, o);
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<Eigen::Vector3d> points;
  if (v.range == pano::RangeSource::kLidar) points = sv.lidar_H;
  const size_t n = size_t(v.lrf_points > 0 ? v.lrf_points : o.rangefinder_points);
  if (v.range == pano::RangeSource::kRangefinder) points.assign(sv.lrf_order_H.begin(), sv.lrf_order_H.begin() + std::min(n, sv.lrf_order_H.size()));
  cv::Mat depth;
  if (v.true_depth) {
    depth.create(spec.height, spec.width, CV_64F);
    for (size_t i = 0; i < truth.dist.size(); ++i) depth.at<double>(int(i / size_t(spec.width)), int(i % size_t(spec.width))) = std::min(truth.dist[i], pano::kNoRangeDepthM);
  } else {
    depth = pano::RoiDepth(spec, points, v.method, pano::kNoRangeDepthM, v.max_edge_deg);
  }
  Rendered r{pano::RenderRoiLayers(spec, sv.view.R_ref_H, depth, sv.sources), points.size(), 0};
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

// ---- Step 3 and the outputs ---------------------------------------------------------------------

// The variant's metrics.json entry: what it was, and its errors against the truth.
nlohmann::json VariantJson(const Variant& v, const PanoStageOptions& o, const Rendered& r, const RoiScore& score) {
  const pano::RoiSpec spec = RenderedSpec(v, o);
  nlohmann::json j = {{"range_points", r.range_points},
                      {"depth", v.true_depth ? "truth" : v.method == pano::DepthMethod::kPaper ? "paper" : "continuous"},
                      {"attitude", v.flight ? "filter" : "truth"},
                      {"roi", {{"width", spec.width}, {"height", spec.height}, {"fov_deg", {spec.fov_w_deg, spec.fov_h_deg}},
                               {"eye_m", {spec.eye_H.x(), spec.eye_H.y(), spec.eye_H.z()}}}},
                      {"roi_seconds", r.seconds}};
  j.update(score.Summary());
  return j;
}

// The error map as a VTK heat map: per 8 x 8 px block the largest layer error (NaN where no
// layer shows anything).
std::string PlotErrorMap(const std::string& key, const nlohmann::json& j, const pano::RoiSpec& spec, const Rendered& r,
                         const RoiScore& score, const PanoStageOptions& o) {
  constexpr int kBlock = 8;
  plots::Grid grid{(spec.width + kBlock - 1) / kBlock, (spec.height + kBlock - 1) / kBlock, {}, "error (arcmin)"};
  grid.values.assign(size_t(grid.cols) * grid.rows, std::numeric_limits<double>::quiet_NaN());
  for (int v = 0; v < spec.height; ++v)
    for (int u = 0; u < spec.width; ++u) {
      bool any = false;
      for (const auto& L : r.layers) any |= L.valid.at<uint8_t>(v, u) != 0;
      if (!any) continue;
      double& cell = grid.values[size_t(v / kBlock) * grid.cols + size_t(u / kBlock)];
      cell = std::isnan(cell) ? score.err_map.at<float>(v, u) : std::max(cell, double(score.err_map.at<float>(v, u)));
    }
  fs::create_directories(fs::path(o.out_dir) / "plots");
  const std::string png = (fs::path(o.out_dir) / "plots" / ("pano_error_" + key + ".png")).string();
  plots::HeatMap(png, "ROI registration error, " + key + ": median " + Fmt(j["err_arcmin_median"]) + ", p95 " + Fmt(j["err_arcmin_p95"]) +
                          ", near median " + Fmt(j["near_err_arcmin_median"]) + " arcmin",
                 grid, spec.width, spec.height);
  return png;
}

// The visible layers blended, and the first LWIR layer (for the fused images).
struct Bands {
  cv::Mat vis, coverage;
  const pano::RoiLayer* lwir = nullptr;
};
Bands Blend(const Scenario& s, const std::vector<pano::RoiLayer>& layers) {
  Bands b;
  std::vector<const pano::RoiLayer*> vis;
  for (const auto& L : layers) {
    const auto band = s.Camera(L.name).sensor.band;
    if (band == sim::Band::kVis) vis.push_back(&L);
    if (band == sim::Band::kLwir && !b.lwir) b.lwir = &L;
  }
  b.vis = pano::BlendLayers(vis, &b.coverage);
  return b;
}

void WriteImages(const std::string& key, const Bands& b, const RoiScore& score, const fs::path& dir, PanoStageResult* result) {
  auto write = [&](const std::string& name, const cv::Mat& img) {
    const std::string png = (dir / (name + "_" + key + ".png")).string();
    cv::imwrite(png, img);
    result->image_files.push_back(png);
  };
  write("roi_vis", pano::Fuse(b.vis, b.coverage, cv::Mat(), cv::Mat(), pano::FusionMode::kVisible));
  cv::Mat em, colour;
  score.err_map.convertTo(em, CV_8U, 255.0 / 30.0);  // 0..30 arcmin
  cv::applyColorMap(em, colour, cv::COLORMAP_JET);
  write("err_arcmin", colour);
  if (b.lwir && (key == "with_range" || key == "no_range")) {
    write("roi_lwir", pano::StretchTo8Bit(b.lwir->image, b.lwir->valid, 0.01));
    write("fused_thermal_priority", pano::Fuse(b.vis, b.coverage, b.lwir->image, b.lwir->valid, pano::FusionMode::kThermalPriority));
    write("fused_alpha", pano::Fuse(b.vis, b.coverage, b.lwir->image, b.lwir->valid, pano::FusionMode::kAlpha));
  }
}

// The near zone against the number of rangefinder readings (the paper's method), beside the
// still view without range.
nlohmann::json LrfSweep(const nlohmann::json& m, const PanoStageOptions& o) {
  nlohmann::json sweep = nlohmann::json::array();
  const auto& none = m[o.flight ? "still_no_range" : "no_range"]["near_err_arcmin_median"];
  for (int n : o.rangefinder_sweep) {
    const auto& j = m["lrf_" + std::to_string(n)];
    const auto& near = j["near_err_arcmin_median"];
    sweep.push_back({{"points", j["range_points"]}, {"near_err_arcmin_median", near}, {"err_arcmin_p95", j["err_arcmin_p95"]},
                     {"no_range_over_near", none.is_null() || near.is_null() || near.get<double>() <= 0
                                                ? nlohmann::json(nullptr)
                                                : nlohmann::json(none.get<double>() / near.get<double>())}});
  }
  return sweep;
}

std::vector<std::string> ReportLines(const nlohmann::json& m, const std::vector<Variant>& variants, const PanoStageOptions& o) {
  std::vector<std::string> rep;
  const auto& roi = o.roi;
  rep.push_back("## Panorama ROI (docs/method.md 7-8): registration error against the truth, arcmin");
  rep.push_back("");
  rep.push_back("ROI " + std::to_string(roi.width) + "x" + std::to_string(roi.height) + " at " + Fmt(roi.fov_w_deg) + "x" + Fmt(roi.fov_h_deg) +
                " deg, the estimated calibration. attitude `filter`: the simulated flight through the one ROI path (pano::RoiPipeline) "
                "at " + Fmt(o.altitude_m) + " m; `truth`: the still view with the true attitude.");
  rep.push_back("");
  rep.push_back("| variant | attitude | depth | points | median | p95 | near (< " + Fmt(o.near_zone_m) + " m) median | VIS-VIS p95 | VIS-LWIR p95 |");
  rep.push_back("|---|---|---|---|---|---|---|---|---|");
  for (const auto& v : variants) {
    if (v.lrf_points > 0) continue;
    const auto& j = m[v.key];
    rep.push_back("| " + v.key + " | " + j["attitude"].get<std::string>() + " | " + j["depth"].get<std::string>() + " | " +
                  std::to_string(j["range_points"].get<size_t>()) + " | " + Fmt(j["err_arcmin_median"]) + " | " + Fmt(j["err_arcmin_p95"]) + " | " +
                  Fmt(j["near_err_arcmin_median"]) + " | " + Fmt(j["vis_vis_arcmin"]["p95"]) + " | " + Fmt(j["vis_lwir_arcmin"]["p95"]) + " |");
  }
  rep.push_back("");
  rep.push_back("Horizon error (computed H against the true, tilt): " + Fmt(m["horizon_err_arcmin"]) + " arcmin.");
  if (!o.experiments) return rep;
  rep.push_back("");
  rep.push_back("viewer_offset*: the eye 2 m up and 2 m back at 60x45 deg, rendered with eq. 12 and with the eye ignored (eq. 11).");
  rep.push_back("");
  rep.push_back("The paper's method against the number of rangefinder readings: near-zone median (no range / it)");
  for (const auto& e : m["lrf_sweep"])
    rep.push_back("- " + std::to_string(e["points"].get<size_t>()) + " readings: " + Fmt(e["near_err_arcmin_median"]) + " arcmin (" +
                  Fmt(e["no_range_over_near"]) + "x)");
  rep.push_back("");
  rep.push_back("Image-based registration estimate (phase correlation + ECC per 64 px tile) against the truth, arcmin:");
  rep.push_back("");
  rep.push_back("| variant | pair | tiles | per-tile error | true shift | consistent-shift error | error / own std |");
  rep.push_back("|---|---|---|---|---|---|---|");
  for (const auto& [key, pairs] : m["image_registration"].items())
    for (const auto& p : pairs)
      rep.push_back("| " + key + " | " + p["a"].get<std::string>() + "-" + p["b"].get<std::string>() + " | " + std::to_string(p["tiles"].get<size_t>()) +
                    " | " + Fmt(p["tile_err_arcmin_median"]) + " | " + Fmt(p.value("truth_arcmin", nlohmann::json())) + " | " +
                    Fmt(p["consistent_err_arcmin"]) + " | " + Fmt(p["consistent_err_sigma"]) + " |");
  return rep;
}

}  // namespace

bool PanoStageOptions::IsValid(std::string* why) const {
  std::ostringstream os;
  if (out_dir.empty() && write_images) os << "out_dir is empty";
  else if (!roi.IsValid(why)) return false;
  else if (!(altitude_m > 2 && altitude_m < 500)) os << "altitude must be within (2, 500) m";
  else if (!(std::abs(pitch_deg) < 60 && std::abs(roll_deg) < 60)) os << "pitch and roll must be within +-60 deg";
  else if (!(flight_ground_s >= 1 && flight_ground_s <= 600)) os << "the flight's rest must be within 1..600 s (the attitude filter starts at rest)";
  else if (!(flight_delay_s >= 0 && flight_delay_s <= 60)) os << "the flight's delay must be within 0..60 s";
  else if (!(flight_speed_mps >= 0 && flight_speed_mps <= 100)) os << "the flight's speed must be within 0..100 m/s";
  else if (rangefinder_points < 3 || rangefinder_points > 10000) os << "rangefinder_points must be within 3..10000";
  else if (std::any_of(rangefinder_sweep.begin(), rangefinder_sweep.end(), [](int n) { return n < 3 || n > 10000; }))
    os << "rangefinder_sweep entries must be within 3..10000";
  else if (!lidar.IsValid(why) || !rangefinder.IsValid(why)) return false;
  else return true;
  *why = os.str();
  return false;
}

PanoStageResult RunPanoStage(const Scenario& s, const rig::Rig& est, const PanoStageOptions& o) {
  std::string why;
  PANOPTES_INPUT_CHECK(o.IsValid(&why), "pano stage", why);
  const std::string city = o.city_gltf.empty() ? DefaultCityGltf() : o.city_gltf;
  const sim::EmbreeScene scene(scenes::LoadGltf(city).scene);
  const std::vector<Variant> variants = Variants(o);
  // Steps 1 and 2: the flight through the one ROI path; the still view through the renderer.
  std::optional<FlightRun> flight;
  if (o.flight) flight = RunFlight(s, est, o, city, variants);
  const StillView still = MakeStillView(s, est, o, city, scene);

  PanoStageResult result;
  auto& m = result.metrics;
  const View& headline = flight ? flight->view : still.view;
  m["horizon_err_arcmin"] = headline.horizon_err_arcmin;
  if (flight) m["flight"] = flight->info;
  const fs::path img_dir = fs::path(o.out_dir) / "images" / "pano";
  if (o.write_images) fs::create_directories(img_dir);
  std::map<std::string, cv::Mat> fused_vis;  // per variant, for the difference images
  std::map<std::pair<bool, bool>, RoiTruth> truths;  // by (flight, offset view)
  for (const auto& v : variants) {
    const View& view = v.flight ? flight->view : still.view;
    const pano::RoiSpec judged = JudgedSpec(v, o);
    auto t = truths.find({v.flight, v.offset_view});
    if (t == truths.end()) t = truths.emplace(std::make_pair(v.flight, v.offset_view), CastRoiTruth(scene, judged, view.T_world_rig, view.R_ref_H)).first;
    PANOPTES_INPUT_CHECK(!v.flight || flight->variants.count(v.key), "pano stage", "the flight's ROI path gave no frame for " << v.key);
    const Rendered r = v.flight ? flight->variants.at(v.key) : RenderStill(v, o, still, t->second);
    // Step 3: against the truth.
    std::vector<TruthCamera> cams;
    for (const auto& L : r.layers) cams.push_back(view.cams.at(L.name));
    const RoiScore score = ScoreRoiLayers(scene, t->second, r.layers, cams, o.near_zone_m);
    m[v.key] = VariantJson(v, o, r, score);
    if (v.key == "with_range") m["fps"] = 1.0 / r.seconds;
    if (o.experiments && (v.key == "with_range" || v.key == "no_range"))
      m["image_registration"][v.key] = ScoreRegistrationEstimate(RenderedSpec(v, o), r.layers, score);
    if (o.plots && (v.key == "with_range" || v.key == "no_range" || v.key == "lrf" || v.key == "viewer_offset"))
      result.plot_files.push_back(PlotErrorMap(v.key, m[v.key], RenderedSpec(v, o), r, score, o));
    const Bands b = Blend(s, r.layers);
    fused_vis[v.key] = pano::Fuse(b.vis, b.coverage, cv::Mat(), cv::Mat(), pano::FusionMode::kVisible);
    if (o.write_images) WriteImages(v.key, b, score, img_dir, &result);
  }
  if (o.experiments) m["lrf_sweep"] = LrfSweep(m, o);
  // The difference images of the viewer-offset experiment: eq. 12 against eq. 11, and with range
  // against without.
  if (o.write_images && o.experiments) {
    auto diff = [&](const std::string& a, const std::string& b, const std::string& name) {
      cv::Mat d;
      cv::absdiff(fused_vis[a], fused_vis[b], d);
      const std::string png = (img_dir / (name + ".png")).string();
      cv::imwrite(png, d);
      result.image_files.push_back(png);
    };
    diff("viewer_offset", "viewer_offset_ignored", "diff_viewer_offset_eq12_vs_eq11");
    diff("with_range", "no_range", "diff_with_range_vs_no_range");
  }
  for (const auto& [name, frame] : headline.frames)
    if (o.write_images) cv::imwrite((img_dir / ("frame_" + name + ".png")).string(), frame);
  result.report_lines = ReportLines(m, variants, o);
  return result;
}

}  // namespace panoptes::validation
