#include "validation/pano_stage.h"

#include "validation/city_views.h"
#include "validation/plots.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <map>
#include <sstream>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/common/counter_rng.h"
#include "core/common/error.h"
#include "core/pano/fusion.h"
#include "core/pano/registration.h"
#include "scenes/gltf_loader.h"
#include "sim/embree_scene.h"
#include "sim/renderer.h"
#include "sim/sensor_model.h"

namespace panoptes::validation {
namespace fs = std::filesystem;
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;
constexpr double kArcmin = kDeg / 60;

// Where each ROI pixel's ray, or each layer's source pixel, lands in the scene: the direction
// from the eye to the point it hits (the ray's own direction where it meets only sky), and the
// point's distance (infinity for sky).
struct Seen {
  std::vector<Eigen::Vector3d> dir;
  std::vector<double> dist;
};

Eigen::Vector3d Cast(const sim::EmbreeScene& scene, const Eigen::Vector3d& org, const Eigen::Vector3d& dir, double* t) {
  sim::SurfaceHit h;
  if (scene.Intersect(org.cast<float>(), dir.normalized().cast<float>(), 0.01f, 1e5f, &h)) {
    *t = h.t;
    return org + double(h.t) * dir.normalized();
  }
  *t = std::numeric_limits<double>::infinity();
  return org + 1e9 * dir.normalized();
}

nlohmann::json Stats(std::vector<double> v) {
  if (v.empty()) return {{"median", nullptr}, {"p95", nullptr}, {"max", nullptr}, {"samples", 0}};
  std::sort(v.begin(), v.end());
  auto q = [&](double p) { return v[std::min(v.size() - 1, size_t(p * double(v.size() - 1) + 0.5))]; };
  return {{"median", q(0.5)}, {"p95", q(0.95)}, {"max", v.back()}, {"samples", v.size()}};
}

std::string Fmt(const nlohmann::json& v) {
  if (v.is_null()) return "n/a";
  std::ostringstream os;
  os << std::setprecision(3) << v.get<double>();
  return os.str();
}

}  // namespace

bool PanoStageOptions::IsValid(std::string* why) const {
  std::ostringstream os;
  if (out_dir.empty() && write_images) os << "out_dir is empty";
  else if (!roi.IsValid(why)) return false;
  else if (!(altitude_m > 1 && altitude_m < 2000)) os << "altitude must be within 1..2000 m";
  else if (!(std::abs(pitch_deg) < 60 && std::abs(roll_deg) < 60)) os << "pitch and roll must be within +-60 deg";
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
  const auto& R = s.rig;
  const auto& roi = o.roi;

  // The rig's true pose (world: glTF's, x along the line, y up, z right; rig: the reference
  // camera's, x right, y down, z forward), and the horizon frame H the system computes from the
  // IMU's attitude (here the true one) and its *estimated* camera-IMU rotation.
  geometry::Pose T_world_rig = geometry::Pose::Identity();
  T_world_rig.linear() = ZupFromCity().transpose() * BodyFromLevelRig() *
                         Eigen::AngleAxisd(o.pitch_deg * kDeg, Eigen::Vector3d::UnitX()).toRotationMatrix() *
                         Eigen::AngleAxisd(o.roll_deg * kDeg, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  T_world_rig.translation() = Eigen::Vector3d(o.along_m, o.altitude_m, 0);
  const Eigen::Matrix3d R_world_imu = ZupFromCity() * T_world_rig.linear() * R.T_rig_imu.linear();
  const Eigen::Matrix3d R_ref_H = pano::HorizonToReference(
      R_world_imu * geometry::RotationFromVector(o.attitude_error_rad),
      est.Get("imu0", "pano stage").T_rig_sensor.linear());
  const Eigen::Matrix3d R_world_H = T_world_rig.linear() * R_ref_H;
  // The horizon error: the tilt between the computed H's up (-y) and the true H's (the true
  // attitude and camera-IMU rotation).
  const Eigen::Matrix3d R_world_H_true = T_world_rig.linear() * pano::HorizonToReference(R_world_imu, R.T_rig_imu.linear());
  const double horizon_err_arcmin =
      std::acos(std::clamp((R_world_H * Eigen::Vector3d::UnitY()).dot(R_world_H_true * Eigen::Vector3d::UnitY()), -1.0, 1.0)) / kArcmin;

  // Every rig camera's frame from its true pose, through its sensor; the ROI's sources carry the
  // estimated model and pose.
  std::vector<pano::RoiSource> sources;
  std::vector<const SimCamera*> cams;
  for (const auto& c : s.cameras) {
    const rig::Sensor* e = est.Find(c.name);
    if (!e || !e->intrinsics || !R.T_rig_camera.count(c.name)) continue;
    const geometry::Pose T_world_cam = T_world_rig * R.T_rig_camera.at(c.name);
    std::ostringstream key;
    key << city << " " << s.seed << " " << c.name << std::setprecision(17);
    for (int k = 0; k < 12; ++k) key << " " << T_world_cam.matrix()(k % 3, k / 3);
    cv::Mat frame;
    if (o.frame_cache && o.frame_cache->count(key.str())) frame = o.frame_cache->at(key.str());
    else frame = RenderCityFrame(s, c, scene, T_world_cam, "pano/frame/" + c.name);
    if (o.frame_cache) (*o.frame_cache)[key.str()] = frame;
    sources.push_back({c.name, *e->intrinsics, e->T_rig_sensor.inverse(), frame});
    cams.push_back(&c);
  }

  // Range points in H: the VLP-16's revolution through the estimated lidar pose; the paper's
  // sparse rangefinder readings along a grid of directions over the ROI, from the reference
  // camera (R_L = E, t_L = 0, METHOD.md 8).
  std::vector<Eigen::Vector3d> lidar_H, lrf_H;
  const auto scan = sim::SimulateVlp16Scan(scene, T_world_rig * R.T_rig_lidar, o.lidar, StreamSeed(s.seed, "pano/lidar"), 0, 0, "lidar0");
  const geometry::Pose T_rig_lidar_est = est.Get("lidar0", "pano stage").T_rig_sensor;
  for (const auto& p : scan.points) lidar_H.push_back(R_ref_H.transpose() * (T_rig_lidar_est * p.xyz.cast<double>()));
  // The rangefinder aimed as the paper's operator aimed it, at surfaces within its reach: of a
  // 64 x 48 grid of candidate directions over the ROI, those that return a reading, thinned to
  // `rangefinder_points` spread over the ROI (farthest-point sampling in the image).
  struct Reading {
    Eigen::Vector2d px;
    Eigen::Vector3d p_H;
  };
  std::vector<Reading> readings;
  for (int j = 0; j < 48; ++j)
    for (int i = 0; i < 64; ++i) {
      const Eigen::Vector2d px((i + 0.5) * roi.width / 64 - 0.5, (j + 0.5) * roi.height / 48 - 0.5);
      const Eigen::Vector3d d_H = (pano::RoiOrientation(roi) * pano::RoiPixelRay(roi, px.x(), px.y())).normalized();
      geometry::Pose T_world_lrf = geometry::Pose::Identity();
      T_world_lrf.linear() = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), R_world_H * d_H).toRotationMatrix();
      T_world_lrf.translation() = T_world_rig.translation();
      const auto r = sim::MeasureRange(scene, T_world_lrf, o.rangefinder, StreamSeed(s.seed, "pano/lrf"), uint64_t(j * 64 + i), 0, "range0");
      if (r.valid) readings.push_back({px, r.range_m * d_H});
    }
  // Farthest-point order: every prefix is spread over the ROI.
  std::vector<Eigen::Vector3d> lrf_order;
  const int max_points = std::max(o.rangefinder_points, o.rangefinder_sweep.empty() ? 0 :
                                  *std::max_element(o.rangefinder_sweep.begin(), o.rangefinder_sweep.end()));
  if (!readings.empty()) {
    std::vector<double> gap(readings.size(), 1e300);
    size_t next = 0;
    for (int k = 0; k < max_points && k < int(readings.size()); ++k) {
      lrf_order.push_back(readings[next].p_H);
      for (size_t i = 0; i < readings.size(); ++i) gap[i] = std::min(gap[i], (readings[i].px - readings[next].px).norm());
      next = size_t(std::max_element(gap.begin(), gap.end()) - gap.begin());
    }
  }
  auto first = [&](int n) { return std::vector<Eigen::Vector3d>(lrf_order.begin(), lrf_order.begin() + std::min<size_t>(size_t(n), lrf_order.size())); };
  lrf_H = first(o.rangefinder_points);
  std::vector<std::vector<Eigen::Vector3d>> sweep_points;
  for (int n : o.rangefinder_sweep) sweep_points.push_back(first(n));

  // The truth of each ROI pixel: where its ray from the eye meets the scene.
  auto truth_of = [&](const pano::RoiSpec& spec) {
    const size_t n = size_t(spec.width) * spec.height;
    const Eigen::Vector3d eye = T_world_rig * (R_ref_H * spec.eye_H);
    Seen t{std::vector<Eigen::Vector3d>(n), std::vector<double>(n)};
    cv::parallel_for_(cv::Range(0, spec.height), [&](const cv::Range& rows) {
      for (int v = rows.start; v < rows.end; ++v)
        for (int u = 0; u < spec.width; ++u) {
          const size_t i = size_t(v) * spec.width + u;
          const Eigen::Vector3d p = Cast(scene, eye, R_world_H * (pano::RoiOrientation(spec) * pano::RoiPixelRay(spec, u, v)), &t.dist[i]);
          t.dir[i] = (p - eye).normalized();
        }
    });
    return t;
  };
  // The viewer-offset experiment (METHOD.md 8): the paper's t_head = [0, 2, 2] (2 m up and 2 m
  // back) at 60 x 45 deg, rendered with eq. 12 (the virtual camera at the eye) and with eq. 11
  // (the eye ignored), both against what the eye sees.
  pano::RoiSpec offset = roi;
  offset.fov_w_deg = 60, offset.fov_h_deg = 45;
  offset.eye_H = Eigen::Vector3d(0, -2, -2);
  pano::RoiSpec offset_ignored = offset;
  offset_ignored.eye_H.setZero();
  const std::vector<Seen> truths = {truth_of(roi), truth_of(offset)};

  PanoStageResult result;
  auto& m = result.metrics;
  m["horizon_err_arcmin"] = horizon_err_arcmin;
  struct Variant {
    std::string key;
    const std::vector<Eigen::Vector3d>* points;
    pano::DepthMethod method;
    double max_edge_deg;
    const pano::RoiSpec* render;  // the ROI rendered
    size_t truth;                 // the eye it is judged from: truths[truth]
    bool true_depth = false;      // each pixel's true distance (what any range sensor's density approaches)
  };
  // The rangefinder's grid is ~2.5 deg; with readings missing, its continuous surface bridges
  // up to 8 deg.
  std::vector<Variant> variants = {{"with_range", &lidar_H, pano::DepthMethod::kContinuous, o.max_edge_deg, &roi, 0},
                                   {"lidar_paper", &lidar_H, pano::DepthMethod::kPaper, 180, &roi, 0},
                                   {"lrf", &lrf_H, pano::DepthMethod::kPaper, 180, &roi, 0},
                                   {"lrf_continuous", &lrf_H, pano::DepthMethod::kContinuous, 8, &roi, 0},
                                   {"no_range", nullptr, pano::DepthMethod::kPaper, 180, &roi, 0},
                                   {"true_depth", nullptr, pano::DepthMethod::kPaper, 180, &roi, 0, true},
                                   {"viewer_offset", &lidar_H, pano::DepthMethod::kContinuous, o.max_edge_deg, &offset, 1},
                                   {"viewer_offset_ignored", &lidar_H, pano::DepthMethod::kContinuous, o.max_edge_deg, &offset_ignored, 1}};
  if (!o.experiments)
    variants.erase(std::remove_if(variants.begin(), variants.end(),
                                  [](const Variant& v) { return v.key != "with_range" && v.key != "lrf" && v.key != "no_range" && v.key != "true_depth"; }),
                   variants.end());
  std::vector<Variant> all_variants = variants;
  for (size_t i = 0; i < sweep_points.size() && o.experiments; ++i)
    all_variants.push_back({"lrf_" + std::to_string(o.rangefinder_sweep[i]), &sweep_points[i], pano::DepthMethod::kPaper, 180, &roi, 0});
  const fs::path img_dir = fs::path(o.out_dir) / "images" / "pano";
  if (o.write_images) fs::create_directories(img_dir);
  std::map<std::string, cv::Mat> fused_vis;  // per variant, for the difference images
  for (const auto& var : all_variants) {
    const pano::RoiSpec& spec = *var.render;
    const Seen& truth = truths[var.truth];
    const Eigen::Vector3d eye_world = T_world_rig * (R_ref_H * (var.truth ? offset.eye_H : roi.eye_H));
    const size_t N = size_t(spec.width) * spec.height;
    const auto t0 = std::chrono::steady_clock::now();
    cv::Mat depth;
    if (var.true_depth) {
      depth.create(spec.height, spec.width, CV_64F);
      for (size_t i = 0; i < N; ++i) depth.at<double>(int(i / size_t(spec.width)), int(i % size_t(spec.width))) = std::min(truth.dist[i], pano::kNoRangeDepthM);
    } else {
      depth = pano::RoiDepth(spec, var.points ? *var.points : std::vector<Eigen::Vector3d>{}, var.method, pano::kNoRangeDepthM,
                             var.max_edge_deg);
    }
    const auto layers = pano::RenderRoiLayers(spec, R_ref_H, depth, sources);
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    // What each layer shows at each pixel: the true camera's ray through the sampled pixel.
    std::vector<Seen> shown(layers.size(), Seen{std::vector<Eigen::Vector3d>(N), std::vector<double>(N)});
    for (size_t l = 0; l < layers.size(); ++l) {
      const geometry::Pose T_world_cam = T_world_rig * R.T_rig_camera.at(cams[l]->name);
      cv::parallel_for_(cv::Range(0, spec.height), [&](const cv::Range& rows) {
        for (int v = rows.start; v < rows.end; ++v)
          for (int u = 0; u < spec.width; ++u) {
            if (!layers[l].valid.at<uint8_t>(v, u)) continue;
            const size_t i = size_t(v) * spec.width + u;
            Eigen::Vector3d ray;
            if (!cams[l]->truth.Unproject(Eigen::Vector2d(layers[l].map_u.at<float>(v, u), layers[l].map_v.at<float>(v, u)), &ray)) continue;
            const Eigen::Vector3d p = Cast(scene, T_world_cam.translation(), T_world_cam.linear() * ray, &shown[l].dist[i]);
            shown[l].dir[i] = (p - eye_world).normalized();
          }
      });
    }
    std::vector<double> all, near, far;
    std::vector<double> vis_vis, vis_lwir;
    cv::Mat err_map(spec.height, spec.width, CV_32F, cv::Scalar(0));
    // Per pair of layers (a, b), at each pixel: how far b's content lies from a's, in ROI pixels
    // (NaN where not both): the ROI pixel where the eye sees a's point, less b's.
    const Eigen::Matrix3d R_roi_world = (R_world_H * pano::RoiOrientation(spec)).transpose();
    auto roi_pixel = [&](const Eigen::Vector3d& d_world) {
      const Eigen::Vector3d q = R_roi_world * d_world;
      return Eigen::Vector2d(spec.fx() * q.x() / q.z() + spec.width / 2.0 - 0.5, spec.fy() * q.y() / q.z() + spec.height / 2.0 - 0.5);
    };
    std::map<std::pair<size_t, size_t>, cv::Mat> pair_shift;
    for (size_t l = 0; l < layers.size(); ++l)
      for (size_t k = l + 1; k < layers.size(); ++k)
        pair_shift[{l, k}] = cv::Mat(spec.height, spec.width, CV_32FC2, cv::Scalar::all(std::numeric_limits<float>::quiet_NaN()));
    for (size_t i = 0; i < N; ++i) {
      const int v = int(i / size_t(spec.width)), u = int(i % size_t(spec.width));
      for (size_t l = 0; l < layers.size(); ++l) {
        if (!layers[l].valid.at<uint8_t>(v, u) || shown[l].dir[i].isZero()) continue;
        const double e = std::acos(std::clamp(truth.dir[i].dot(shown[l].dir[i]), -1.0, 1.0)) / kArcmin;
        all.push_back(e);
        (truth.dist[i] < o.near_zone_m ? near : far).push_back(e);
        err_map.at<float>(v, u) = std::max(err_map.at<float>(v, u), float(e));
        for (size_t k = l + 1; k < layers.size(); ++k) {
          if (!layers[k].valid.at<uint8_t>(v, u) || shown[k].dir[i].isZero()) continue;
          const double pair = std::acos(std::clamp(shown[k].dir[i].dot(shown[l].dir[i]), -1.0, 1.0)) / kArcmin;
          const Eigen::Vector2d shift = roi_pixel(shown[l].dir[i]) - roi_pixel(shown[k].dir[i]);
          pair_shift[{l, k}].at<cv::Vec2f>(v, u) = cv::Vec2f(float(shift.x()), float(shift.y()));
          const bool lwir = cams[l]->sensor.band == sim::Band::kLwir || cams[k]->sensor.band == sim::Band::kLwir;
          const bool vis = cams[l]->sensor.band == sim::Band::kVis || cams[k]->sensor.band == sim::Band::kVis;
          if (cams[l]->sensor.band == sim::Band::kVis && cams[k]->sensor.band == sim::Band::kVis) vis_vis.push_back(pair);
          else if (lwir && vis) vis_lwir.push_back(pair);
        }
      }
    }
    auto& j = m[var.key];
    const auto st = Stats(all), sn = Stats(near), sf = Stats(far);
    j = {{"range_points", var.points ? var.points->size() : 0},
         {"depth", var.method == pano::DepthMethod::kPaper ? "paper" : "continuous"},
         {"roi", {{"width", spec.width}, {"height", spec.height}, {"fov_deg", {spec.fov_w_deg, spec.fov_h_deg}},
                  {"eye_m", {spec.eye_H.x(), spec.eye_H.y(), spec.eye_H.z()}}}},
         {"err_arcmin_median", st["median"]}, {"err_arcmin_p95", st["p95"]}, {"err_arcmin_max", st["max"]},
         {"near_err_arcmin_median", sn["median"]}, {"near_err_arcmin_p95", sn["p95"]}, {"near_samples", sn["samples"]},
         {"far_err_arcmin_median", sf["median"]}, {"far_err_arcmin_p95", sf["p95"]},
         {"vis_vis_arcmin", Stats(vis_vis)}, {"vis_lwir_arcmin", Stats(vis_lwir)},
         {"roi_seconds", secs}};
    if (var.key == "with_range") m["fps"] = 1.0 / secs;

    // The image-based estimate (core/pano/registration.h) against the truth, pair by pair: each
    // kept tile's shift beside the true shift of its structure, and the consistent
    // (median) shift beside the median of the tiles' true shifts, with the estimate's own std.
    if (o.experiments && (var.key == "with_range" || var.key == "no_range")) {
      nlohmann::json pairs = nlohmann::json::array();
      const double arcmin_per_px = 1 / spec.fx() / kArcmin;  // at the ROI centre
      for (const auto& [lk, shift] : pair_shift) {
        if (cv::countNonZero(layers[lk.first].valid & layers[lk.second].valid) == 0) continue;
        const auto reg = pano::EstimatePairRegistration(spec, layers[lk.first], layers[lk.second]);
        // The true shift of a tile's structure: the per-pixel shifts weighted as the estimate
        // weighs them, by the product of the two layers' features (edges).
        const cv::Mat weight = pano::RegistrationFeature(layers[lk.first].image).mul(pano::RegistrationFeature(layers[lk.second].image));
        std::vector<double> tile_err, tx, ty, ex, ey;
        for (const auto& t : reg.tiles) {
          double sw = 0, swx = 0, swy = 0, covered = 0;
          for (int v = t.tile.y; v < t.tile.y + t.tile.height; ++v)
            for (int u = t.tile.x; u < t.tile.x + t.tile.width; ++u) {
              const cv::Vec2f sh = shift.at<cv::Vec2f>(v, u);
              if (!std::isfinite(sh[0])) continue;
              const double w = weight.at<float>(v, u);
              sw += w, swx += w * sh[0], swy += w * sh[1], ++covered;
            }
          if (covered < t.tile.area() / 2.0 || !(sw > 0)) continue;  // the truth covers too little of it
          const cv::Point2d truth_shift(swx / sw, swy / sw);
          tile_err.push_back(std::hypot(t.shift_px.x - truth_shift.x, t.shift_px.y - truth_shift.y) * arcmin_per_px);
          tx.push_back(truth_shift.x), ty.push_back(truth_shift.y), ex.push_back(t.shift_px.x), ey.push_back(t.shift_px.y);
        }
        nlohmann::json pj = {{"a", reg.a}, {"b", reg.b}, {"tiles", tile_err.size()}, {"tiles_in_overlap", reg.tiles_in_overlap}};
        if (tile_err.empty()) {
          pj["why_null"] = reg.why_null.empty() ? "no kept tile has the truth over half of it" : reg.why_null;
          pj["tile_err_arcmin_median"] = pj["consistent_err_arcmin"] = pj["consistent_err_sigma"] = nullptr;
        } else {
          auto med = [](std::vector<double> v) { return Stats(std::move(v))["median"].get<double>(); };
          const cv::Point2d est(med(ex), med(ey)), tru(med(tx), med(ty));
          pj["tile_err_arcmin_median"] = med(tile_err);
          pj["estimate_shift_px"] = {est.x, est.y};
          pj["truth_shift_px"] = {tru.x, tru.y};
          pj["estimate_std_px"] = {reg.consistent_shift_std_px->x, reg.consistent_shift_std_px->y};
          pj["consistent_err_arcmin"] = std::hypot(est.x - tru.x, est.y - tru.y) * arcmin_per_px;
          pj["truth_arcmin"] = std::hypot(tru.x, tru.y) * arcmin_per_px;
          // The error over its reported std, the larger axis (a std of 0 from one tile: null).
          const double sx = reg.consistent_shift_std_px->x, sy = reg.consistent_shift_std_px->y;
          pj["consistent_err_sigma"] = tile_err.size() >= 3 && sx > 0 && sy > 0
                                           ? nlohmann::json(std::max(std::abs(est.x - tru.x) / sx, std::abs(est.y - tru.y) / sy))
                                           : nlohmann::json(nullptr);
        }
        pairs.push_back(pj);
      }
      m["image_registration"][var.key] = pairs;
    }

    // The error map as a VTK heat map: per 8 x 8 px block the largest layer error (NaN where no
    // layer shows anything).
    if (o.plots && (var.key == "with_range" || var.key == "no_range" || var.key == "lrf" || var.key == "viewer_offset")) {
      constexpr int kBlock = 8;
      plots::Grid grid{(spec.width + kBlock - 1) / kBlock, (spec.height + kBlock - 1) / kBlock, {}, "error (arcmin)"};
      grid.values.assign(size_t(grid.cols) * grid.rows, std::numeric_limits<double>::quiet_NaN());
      for (size_t i = 0; i < N; ++i) {
        const int v = int(i / size_t(spec.width)), u = int(i % size_t(spec.width));
        bool any = false;
        for (const auto& L : layers) any |= L.valid.at<uint8_t>(v, u) != 0;
        if (!any) continue;
        double& cell = grid.values[size_t(v / kBlock) * grid.cols + size_t(u / kBlock)];
        cell = std::isnan(cell) ? err_map.at<float>(v, u) : std::max(cell, double(err_map.at<float>(v, u)));
      }
      fs::create_directories(fs::path(o.out_dir) / "plots");
      const std::string png = (fs::path(o.out_dir) / "plots" / ("pano_error_" + var.key + ".png")).string();
      plots::HeatMap(png, "ROI registration error, " + var.key + ": median " + Fmt(j["err_arcmin_median"]) + ", p95 " +
                              Fmt(j["err_arcmin_p95"]) + ", near median " + Fmt(j["near_err_arcmin_median"]) + " arcmin",
                     grid, spec.width, spec.height);
      result.plot_files.push_back(png);
    }

    std::vector<const pano::RoiLayer*> vis_layers;
    const pano::RoiLayer* lwir_layer = nullptr;
    for (size_t l = 0; l < layers.size(); ++l) {
      if (cams[l]->sensor.band == sim::Band::kVis) vis_layers.push_back(&layers[l]);
      if (cams[l]->sensor.band == sim::Band::kLwir && !lwir_layer) lwir_layer = &layers[l];
    }
    cv::Mat coverage;
    const cv::Mat vis = pano::BlendLayers(vis_layers, &coverage);
    fused_vis[var.key] = pano::Fuse(vis, coverage, cv::Mat(), cv::Mat(), pano::FusionMode::kVisible);
    if (o.write_images) {
      auto write = [&](const std::string& name, const cv::Mat& img) {
        const std::string png = (img_dir / (name + "_" + var.key + ".png")).string();
        cv::imwrite(png, img);
        result.image_files.push_back(png);
      };
      write("roi_vis", fused_vis[var.key]);
      cv::Mat em;
      err_map.convertTo(em, CV_8U, 255.0 / 30.0);  // 0..30 arcmin
      cv::Mat colour;
      cv::applyColorMap(em, colour, cv::COLORMAP_JET);
      write("err_arcmin", colour);
      if (lwir_layer && (var.key == "with_range" || var.key == "no_range")) {
        write("roi_lwir", pano::StretchTo8Bit(lwir_layer->image, lwir_layer->valid, 0.01));
        write("fused_thermal_priority", pano::Fuse(vis, coverage, lwir_layer->image, lwir_layer->valid, pano::FusionMode::kThermalPriority));
        write("fused_alpha", pano::Fuse(vis, coverage, lwir_layer->image, lwir_layer->valid, pano::FusionMode::kAlpha));
      }
    }
  }
  // The near zone against the number of rangefinder readings (the paper's method).
  if (o.experiments) m["lrf_sweep"] = nlohmann::json::array();
  for (size_t i = 0; i < sweep_points.size() && o.experiments; ++i) {
    const auto& j = m["lrf_" + std::to_string(o.rangefinder_sweep[i])];
    const auto& none = m["no_range"]["near_err_arcmin_median"];
    m["lrf_sweep"].push_back({{"points", j["range_points"]}, {"near_err_arcmin_median", j["near_err_arcmin_median"]},
                              {"err_arcmin_p95", j["err_arcmin_p95"]},
                              {"no_range_over_near", none.is_null() || j["near_err_arcmin_median"].is_null() || j["near_err_arcmin_median"].get<double>() <= 0
                                                         ? nlohmann::json(nullptr)
                                                         : nlohmann::json(none.get<double>() / j["near_err_arcmin_median"].get<double>())}});
  }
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
  for (size_t l = 0; l < sources.size() && o.write_images; ++l) {
    const std::string png = (img_dir / ("frame_" + sources[l].name + ".png")).string();
    cv::imwrite(png, sources[l].image);
  }
  auto& rep = result.report_lines;
  rep.push_back("## Panorama ROI (METHOD.md 7-8): registration error against the truth, arcmin");
  rep.push_back("");
  rep.push_back("ROI " + std::to_string(roi.width) + "x" + std::to_string(roi.height) + " at " + Fmt(roi.fov_w_deg) + "x" +
                Fmt(roi.fov_h_deg) + " deg, the rig at " + Fmt(o.altitude_m) + " m above the street, estimated calibration.");
  rep.push_back("");
  rep.push_back("| range | depth | points | median | p95 | near (< " + Fmt(o.near_zone_m) + " m) median | VIS-VIS p95 | VIS-LWIR p95 |");
  rep.push_back("|---|---|---|---|---|---|---|---|");
  for (const auto& var : variants) {
    const auto& j = m[var.key];
    rep.push_back("| " + var.key + " | " + j["depth"].get<std::string>() + " | " + std::to_string(j["range_points"].get<size_t>()) + " | " +
                  Fmt(j["err_arcmin_median"]) + " | " + Fmt(j["err_arcmin_p95"]) + " | " + Fmt(j["near_err_arcmin_median"]) + " | " +
                  Fmt(j["vis_vis_arcmin"]["p95"]) + " | " + Fmt(j["vis_lwir_arcmin"]["p95"]) + " |");
  }
  rep.push_back("");
  rep.push_back("Horizon error (computed H against the true, tilt): " + Fmt(m["horizon_err_arcmin"]) + " arcmin.");
  if (!o.experiments) return result;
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
  return result;
}

}  // namespace panoptes::validation
