// Extrinsics of a rig whose cameras barely overlap (docs/method.md 1 step 3, issue 8): each pair is
// calibrated through an auxiliary camera that sees both fields, T_cam1_cam2 = T_cam3_cam1^-1
// T_cam3_cam2, with the covariance propagated from both pair solves; then one joint refinement
// of every camera's pose (and every placement of the auxiliary camera) over all board views
// (Ceres, SE(3) blocks), the intrinsics held fixed.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "core/calib/camera_pair.h"
#include "core/estimation/pose_covariance.h"

namespace panoptes::calib {

using estimation::PoseEstimate;

// T_1_2 = T_3_1^-1 T_3_2 from the pair solves (camera 3, camera 1) and (camera 3, camera 2) of
// `CalibrateCameraPair` (each reports T_a_b with a = camera 3). The covariance is valid when
// both are.
PoseEstimate ChainThroughAuxiliary(const CameraPairSummary& aux_1, const CameraPairSummary& aux_2);

// One board pose and the cameras that saw it. Camera names are the rig's; each placement of the
// auxiliary camera is a camera of its own, named "<camera>@<placement>" (e.g. "aux0@left"),
// since it moves between sessions, with the intrinsics of <camera>. A view seen by one camera
// (an intrinsics view) adds information on its intrinsics when they are refined.
struct RigBoardView {
  std::vector<std::pair<std::string, CalibrationView>> seen;
};

struct RigRefinementOptions {
  int max_iterations = 200;
  // Refine every camera's intrinsics with the poses (mrcal's joint calibration: the intrinsics
  // views and the rig sessions in one problem, the covariance then marginal over the
  // intrinsics too); false holds them at the given values.
  bool refine_intrinsics = false;
  bool IsValid(std::string* why) const;
};

struct RigRefinementResult {
  std::map<std::string, PoseEstimate> T_ref_camera;  // every camera but the reference
  std::map<std::string, camera::CameraModel> intrinsics;  // as refined (or as given)
  std::string covariance_message;                     // why the covariance failed, when it did
  double rms_px_before = 0, rms_px_after = 0;         // over every corner of every view
  int views = 0, corners = 0;
};

// `intrinsics` names every physical camera, `T_ref_camera_init` every camera of the views (the reference's pose is
// the identity and may be omitted from the initial poses). Throws InputError("rig extrinsics")
// for a view with an unknown camera, a camera no view connects to the reference, or too few
// views; NumericalError when the solve fails.
RigRefinementResult RefineRigExtrinsics(const std::map<std::string, camera::CameraModel>& intrinsics,
                                        const std::string& reference,
                                        const std::map<std::string, geometry::Pose>& T_ref_camera_init,
                                        const std::vector<RigBoardView>& views,
                                        const RigRefinementOptions& options = {});

}  // namespace panoptes::calib
