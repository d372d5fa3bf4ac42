// Target pose planner for intrinsic calibration (docs/method.md 1, step 2): views that place the
// board over the whole frame, centre and periphery, tilted (the paper's Fig. 2), or, for the
// coverage comparison, all on one side of the frame (Fig. 3, typical of stereo pairs).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/camera/brown_conrady.h"
#include "core/geometry/pose.h"
#include "scenes/target_generator.h"

namespace panoptes::sim {

enum class PosePlan {
  kCoverFrame,  // Fig. 2: centre, corners and edges of the frame
  kOneSided,    // Fig. 3: the left part of the frame only
};

struct PosePlanOptions {
  int views = 15;
  PosePlan plan = PosePlan::kCoverFrame;
  // Board width (outer squares) as a fraction of the frame width at the nominal distance.
  // The paper: at least half the frame at the near limit of sharp imaging.
  double board_fraction = 0.5;
  // In the whole-frame plan every other view brings the board closer, to this fraction: large,
  // steeply tilted views fix focal length and principal point, the far views reach the frame
  // corners for distortion.
  double close_board_fraction = 0.75;
  double max_tilt_deg = 45;      // largest tilt of the board away from fronto-parallel
  double margin_fraction = 0.01; // keep the board outline this far (of the width) inside the frame
  double quiet_zone_squares = 0.3;  // plate margin beyond the squares that must stay in view
  uint64_t seed = 1;             // small deterministic variations of tilt and roll

  bool IsValid(std::string* why) const;
};

// T_cam_target of each view. The squares and their quiet zone project inside the frame.
// Throws InputError("pose planner") when the board cannot be fitted into the frame.
std::vector<geometry::Pose> PlanTargetPoses(const camera::CameraModel& camera,
                                            const scenes::TargetOptions& target,
                                            const PosePlanOptions& options);

// Board views shared by several cameras of a rig (the extrinsics sessions, docs/method.md 1 step 3):
// each camera is given with its T_rig_cam; every view's board, with its quiet zone, lies
// entirely inside every camera's frame. Views are drawn about the direction `look_rig` (a unit
// vector in the rig frame, from the rig origin) at distances in [distance_min_m, distance_max_m],
// tilted up to max_tilt_deg about random axes, rolled up to +-20 deg. Returns T_rig_target of
// each view; throws InputError("pose planner") when no such view is found.
struct SharedViewOptions {
  int views = 10;
  Eigen::Vector3d look_rig = Eigen::Vector3d::UnitZ();
  double distance_min_m = 4.0, distance_max_m = 5.5;
  double lateral_m = 0.4;  // board centre offset from the look line, up to this much
  double max_tilt_deg = 30;
  double margin_fraction = 0.01;
  double quiet_zone_squares = 0.3;
  uint64_t seed = 1;

  bool IsValid(std::string* why) const;
};
struct RigCameraView {
  const camera::CameraModel* model;
  geometry::Pose T_rig_cam;
};
std::vector<geometry::Pose> PlanSharedTargetPoses(const std::vector<RigCameraView>& cameras,
                                                  const scenes::TargetOptions& target,
                                                  const SharedViewOptions& options);

// Board views for a rangefinder's calibration (docs/method.md 6): the beam (from T_rig_beam's origin
// along its +z) hits the board's squares at ranges stratified over [range_min_m, range_max_m],
// the board tilted up to max_tilt_deg, entirely inside the camera's frame. Returns T_rig_target.
struct BeamViewOptions {
  int views = 12;
  double range_min_m = 2.0, range_max_m = 7.0;
  double max_tilt_deg = 35;
  double margin_fraction = 0.01;
  double quiet_zone_squares = 0.3;
  uint64_t seed = 1;

  bool IsValid(std::string* why) const;
};
std::vector<geometry::Pose> PlanBeamTargetPoses(const RigCameraView& camera, const geometry::Pose& T_rig_beam,
                                                const scenes::TargetOptions& target, const BeamViewOptions& options);

}  // namespace panoptes::sim
