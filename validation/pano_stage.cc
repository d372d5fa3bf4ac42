#include "validation/pano_stage.h"

#include "validation/city_views.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <sstream>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/common/counter_rng.h"
#include "core/common/error.h"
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

cv::Mat To8Bit(const cv::Mat& image, const cv::Mat& mask) {
  cv::Mat one = image;
  if (image.channels() == 3) cv::cvtColor(image, one, cv::COLOR_BGR2GRAY);
  double lo = 0, hi = 1;
  cv::minMaxLoc(one, &lo, &hi, nullptr, nullptr, mask);
  cv::Mat out;
  image.convertTo(out, CV_8U, hi > lo ? 255.0 / (hi - lo) : 1.0, hi > lo ? -lo * 255.0 / (hi - lo) : 0.0);
  return out;
}

}  // namespace

bool PanoStageOptions::IsValid(std::string* why) const {
  std::ostringstream os;
  if (out_dir.empty() && write_images) os << "out_dir is empty";
  else if (!roi.IsValid(why)) return false;
  else if (!(altitude_m > 1 && altitude_m < 2000)) os << "altitude must be within 1..2000 m";
  else if (!(std::abs(pitch_deg) < 60 && std::abs(roll_deg) < 60)) os << "pitch and roll must be within +-60 deg";
  else if (rangefinder_points < 3 || rangefinder_points > 10000) os << "rangefinder_points must be within 3..10000";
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
  const Eigen::Matrix3d R_ref_H = pano::HorizonToReference(ZupFromCity() * T_world_rig.linear() * R.T_rig_imu.linear(),
                                                           est.Get("imu0", "pano stage").T_rig_sensor.linear());
  const Eigen::Matrix3d R_world_H = T_world_rig.linear() * R_ref_H;
  const Eigen::Vector3d eye_world = T_world_rig * (R_ref_H * roi.eye_H);

  // Every rig camera's frame from its true pose, through its sensor; the ROI's sources carry the
  // estimated model and pose.
  std::vector<pano::RoiSource> sources;
  std::vector<const SimCamera*> cams;
  for (const auto& c : s.cameras) {
    const rig::Sensor* e = est.Find(c.name);
    if (!e || !e->intrinsics || !R.T_rig_camera.count(c.name)) continue;
    sources.push_back({c.name, *e->intrinsics, e->T_rig_sensor.inverse(),
                       RenderCityFrame(s, c, scene, T_world_rig * R.T_rig_camera.at(c.name), "pano/frame/" + c.name)});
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
  if (!readings.empty()) {
    std::vector<double> gap(readings.size(), 1e300);
    size_t next = 0;
    for (int k = 0; k < o.rangefinder_points && k < int(readings.size()); ++k) {
      lrf_H.push_back(readings[next].p_H);
      for (size_t i = 0; i < readings.size(); ++i) gap[i] = std::min(gap[i], (readings[i].px - readings[next].px).norm());
      next = size_t(std::max_element(gap.begin(), gap.end()) - gap.begin());
    }
  }

  // The truth of each ROI pixel: where its ray from the eye meets the scene.
  const size_t N = size_t(roi.width) * roi.height;
  Seen truth{std::vector<Eigen::Vector3d>(N), std::vector<double>(N)};
  cv::parallel_for_(cv::Range(0, roi.height), [&](const cv::Range& rows) {
    for (int v = rows.start; v < rows.end; ++v)
      for (int u = 0; u < roi.width; ++u) {
        const size_t i = size_t(v) * roi.width + u;
        const Eigen::Vector3d p = Cast(scene, eye_world, R_world_H * (pano::RoiOrientation(roi) * pano::RoiPixelRay(roi, u, v)), &truth.dist[i]);
        truth.dir[i] = (p - eye_world).normalized();
      }
  });

  PanoStageResult result;
  auto& m = result.metrics;
  struct Variant {
    std::string key;
    const std::vector<Eigen::Vector3d>* points;
    pano::DepthMethod method;
    double max_edge_deg;
  };
  // The rangefinder's grid is ~2.5 deg; with readings missing, its continuous surface bridges
  // up to 8 deg.
  const std::vector<Variant> variants = {{"with_range", &lidar_H, pano::DepthMethod::kContinuous, o.max_edge_deg},
                                         {"lidar_paper", &lidar_H, pano::DepthMethod::kPaper, 180},
                                         {"lrf", &lrf_H, pano::DepthMethod::kPaper, 180},
                                         {"lrf_continuous", &lrf_H, pano::DepthMethod::kContinuous, 8},
                                         {"no_range", nullptr, pano::DepthMethod::kPaper, 180}};
  const fs::path img_dir = fs::path(o.out_dir) / "images" / "pano";
  if (o.write_images) fs::create_directories(img_dir);
  for (const auto& var : variants) {
    const auto t0 = std::chrono::steady_clock::now();
    const cv::Mat depth = pano::RoiDepth(roi, var.points ? *var.points : std::vector<Eigen::Vector3d>{}, var.method,
                                         pano::kNoRangeDepthM, var.max_edge_deg);
    const auto layers = pano::RenderRoiLayers(roi, R_ref_H, depth, sources);
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    // What each layer shows at each pixel: the true camera's ray through the sampled pixel.
    std::vector<Seen> shown(layers.size(), Seen{std::vector<Eigen::Vector3d>(N), std::vector<double>(N)});
    for (size_t l = 0; l < layers.size(); ++l) {
      const geometry::Pose T_world_cam = T_world_rig * R.T_rig_camera.at(cams[l]->name);
      cv::parallel_for_(cv::Range(0, roi.height), [&](const cv::Range& rows) {
        for (int v = rows.start; v < rows.end; ++v)
          for (int u = 0; u < roi.width; ++u) {
            if (!layers[l].valid.at<uint8_t>(v, u)) continue;
            const size_t i = size_t(v) * roi.width + u;
            Eigen::Vector3d ray;
            if (!cams[l]->truth.Unproject(Eigen::Vector2d(layers[l].map_u.at<float>(v, u), layers[l].map_v.at<float>(v, u)), &ray)) continue;
            const Eigen::Vector3d p = Cast(scene, T_world_cam.translation(), T_world_cam.linear() * ray, &shown[l].dist[i]);
            shown[l].dir[i] = (p - eye_world).normalized();
          }
      });
    }
    std::vector<double> all, near, far;
    std::vector<double> vis_vis, vis_lwir;
    cv::Mat err_map(roi.height, roi.width, CV_32F, cv::Scalar(0));
    for (size_t i = 0; i < N; ++i) {
      const int v = int(i / size_t(roi.width)), u = int(i % size_t(roi.width));
      for (size_t l = 0; l < layers.size(); ++l) {
        if (!layers[l].valid.at<uint8_t>(v, u) || shown[l].dir[i].isZero()) continue;
        const double e = std::acos(std::clamp(truth.dir[i].dot(shown[l].dir[i]), -1.0, 1.0)) / kArcmin;
        all.push_back(e);
        (truth.dist[i] < o.near_zone_m ? near : far).push_back(e);
        err_map.at<float>(v, u) = std::max(err_map.at<float>(v, u), float(e));
        for (size_t k = l + 1; k < layers.size(); ++k) {
          if (!layers[k].valid.at<uint8_t>(v, u) || shown[k].dir[i].isZero()) continue;
          const double pair = std::acos(std::clamp(shown[k].dir[i].dot(shown[l].dir[i]), -1.0, 1.0)) / kArcmin;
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
         {"err_arcmin_median", st["median"]}, {"err_arcmin_p95", st["p95"]}, {"err_arcmin_max", st["max"]},
         {"near_err_arcmin_median", sn["median"]}, {"near_err_arcmin_p95", sn["p95"]}, {"near_samples", sn["samples"]},
         {"far_err_arcmin_median", sf["median"]}, {"far_err_arcmin_p95", sf["p95"]},
         {"vis_vis_arcmin", Stats(vis_vis)}, {"vis_lwir_arcmin", Stats(vis_lwir)},
         {"roi_seconds", secs}};
    if (var.key == "with_range") m["fps"] = 1.0 / secs;
    if (o.write_images) {
      std::vector<const pano::RoiLayer*> vis_layers;
      for (size_t l = 0; l < layers.size(); ++l)
        if (cams[l]->sensor.band == sim::Band::kVis) vis_layers.push_back(&layers[l]);
      cv::Mat coverage;
      const cv::Mat vis = pano::BlendLayers(vis_layers, &coverage);
      const std::string vis_png = (img_dir / ("roi_vis_" + var.key + ".png")).string();
      cv::imwrite(vis_png, To8Bit(vis, coverage));
      result.image_files.push_back(vis_png);
      cv::Mat em;
      err_map.convertTo(em, CV_8U, 255.0 / 30.0);  // 0..30 arcmin
      cv::Mat colour;
      cv::applyColorMap(em, colour, cv::COLORMAP_JET);
      const std::string err_png = (img_dir / ("err_arcmin_" + var.key + ".png")).string();
      cv::imwrite(err_png, colour);
      result.image_files.push_back(err_png);
      for (size_t l = 0; l < layers.size(); ++l)
        if (cams[l]->sensor.band == sim::Band::kLwir) {
          const std::string lwir_png = (img_dir / ("roi_lwir_" + var.key + ".png")).string();
          cv::imwrite(lwir_png, To8Bit(layers[l].image, layers[l].valid));
          result.image_files.push_back(lwir_png);
        }
    }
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
  return result;
}

}  // namespace panoptes::validation
