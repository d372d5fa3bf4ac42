// The pano stage's third step (issue 9, docs/method.md 8): an ROI's registration error against the
// truth, per ROI pixel and layer. The truth of a pixel is where its ray from the eye (through
// the horizon the ROI was rendered in, from the rig's true pose) meets the scene; what a layer
// shows there is where the true camera's ray through the source pixel the layer samples meets
// it (both cast by Embree). The error is the angle between the two, seen from the eye; between
// two layers, the angle between their points.
#pragma once

#include <map>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "core/geometry/pose.h"
#include "core/pano/roi.h"
#include "sim/embree_scene.h"
#include "validation/scenario.h"

namespace panoptes::validation {

// median, p95, max and samples of `v` (nulls and 0 samples when empty).
nlohmann::json ErrorStats(std::vector<double> v);

// Where each ROI pixel's ray from the eye meets the scene: the unit direction from the eye to
// the point (the ray's own where it meets only sky) and the distance (infinity for sky).
struct RoiTruth {
  pano::RoiSpec spec;                      // the ROI judged: its geometry and eye
  geometry::Pose T_world_rig;              // the rig's true pose (world: the city's)
  Eigen::Matrix3d R_ref_H;                 // the horizon the ROI was rendered in
  Eigen::Vector3d eye_world;
  std::vector<Eigen::Vector3d> dir;
  std::vector<double> dist;
};
RoiTruth CastRoiTruth(const sim::EmbreeScene& scene, const pano::RoiSpec& spec, const geometry::Pose& T_world_rig,
                      const Eigen::Matrix3d& R_ref_H);

struct TruthCamera {
  const SimCamera* camera;
  geometry::Pose T_world_cam;  // its true pose
};

struct RoiScore {
  std::vector<double> all, near, far;  // every layer's error at every pixel it covers, arcmin
  std::vector<double> vis_vis, vis_lwir;  // between two layers of those bands, arcmin
  cv::Mat err_map;                        // CV_32F: per pixel, the largest layer error
  // Per pair of layers (a, b), at each pixel: the ROI pixel where the eye sees a's point, less
  // b's (CV_32FC2, NaN where not both).
  std::map<std::pair<size_t, size_t>, cv::Mat> pair_shift;
  // err_arcmin_* over every pixel, near_* / far_* split at `near_zone_m`, vis_vis_arcmin, vis_lwir_arcmin.
  nlohmann::json Summary() const;
};

// `cams[l]` is the true camera of layers[l]; `near_zone_m` splits near and far by the truth's distance.
RoiScore ScoreRoiLayers(const sim::EmbreeScene& scene, const RoiTruth& truth, const std::vector<pano::RoiLayer>& layers,
                        const std::vector<TruthCamera>& cams, double near_zone_m);

// The image-based estimate (core/pano/registration.h) against the truth, pair by pair: each
// kept tile's shift beside the true shift of its structure (the per-pixel true shifts weighted
// as the estimate weighs them), and the consistent shift beside the median of the tiles' true
// shifts, with the estimate's own std.
nlohmann::json ScoreRegistrationEstimate(const pano::RoiSpec& spec, const std::vector<pano::RoiLayer>& layers, const RoiScore& score);

}  // namespace panoptes::validation
