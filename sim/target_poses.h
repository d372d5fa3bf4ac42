// Target pose planner for intrinsic calibration (METHOD.md 1, step 2): views that place the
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

}  // namespace panoptes::sim
