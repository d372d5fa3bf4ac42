#include "sim/target_poses.h"

#include <cmath>
#include <sstream>

#include "core/common/counter_rng.h"
#include "core/common/error.h"
#include "core/common/units.h"

namespace panoptes::sim {
namespace {


// Outline of the squares plus a quiet zone of `quiet` squares in the target frame, densely
// sampled so that distortion cannot bend an edge out of the frame between samples.
std::vector<Eigen::Vector3d> BoardOutline(const scenes::TargetOptions& t, double quiet) {
  const double q = std::min(quiet * t.square_m, t.border_m);
  const double x0 = -t.square_m - q, x1 = t.cols * t.square_m + q;
  const double y0 = -t.square_m - q, y1 = t.rows * t.square_m + q;
  std::vector<Eigen::Vector3d> pts;
  constexpr int n = 16;
  for (int i = 0; i <= n; ++i) {
    const double a = double(i) / n;
    for (auto [x, y] : {std::pair{x0 + a * (x1 - x0), y0}, {x0 + a * (x1 - x0), y1}, {x0, y0 + a * (y1 - y0)},
                        {x1, y0 + a * (y1 - y0)}})
      pts.push_back(scenes::TargetSurfacePoint(t, x, y));
  }
  return pts;
}

bool InsideFrame(const camera::CameraModel& cam, const geometry::Pose& T_cam_target,
                 const std::vector<Eigen::Vector3d>& outline, double margin) {
  for (const auto& p : outline) {
    Eigen::Vector2d uv;
    if (!cam.Project(T_cam_target * p, &uv)) return false;
    if (uv.x() < margin || uv.y() < margin || uv.x() > cam.width - 1 - margin || uv.y() > cam.height - 1 - margin)
      return false;
    // The lens model must also be invertible there (the renderer unprojects every pixel).
    Eigen::Vector3d ray;
    if (!cam.Unproject(uv, &ray)) return false;
  }
  return true;
}

}  // namespace

bool PosePlanOptions::IsValid(std::string* why) const {
  std::ostringstream os;
  if (views < 1 || views > 1000) os << "views = " << views << " must be in 1..1000";
  else if (!(board_fraction > 0.05 && board_fraction <= 1)) os << "board_fraction = " << board_fraction << " must be in (0.05, 1]";
  else if (!(close_board_fraction >= board_fraction && close_board_fraction <= 1))
    os << "close_board_fraction = " << close_board_fraction << " must be in [board_fraction, 1]";
  else if (!(max_tilt_deg >= 0 && max_tilt_deg < 80)) os << "max_tilt_deg = " << max_tilt_deg << " must be in [0, 80)";
  else if (!(margin_fraction >= 0 && margin_fraction < 0.3)) os << "margin_fraction = " << margin_fraction << " must be in [0, 0.3)";
  else return true;
  if (why) *why = os.str();
  return false;
}

std::vector<geometry::Pose> PlanTargetPoses(const camera::CameraModel& cam, const scenes::TargetOptions& target,
                                            const PosePlanOptions& o) {
  std::string why;
  PANOPTES_INPUT_CHECK(o.IsValid(&why), "pose planner", why);
  const double board_w = (target.cols + 1) * target.square_m;
  const double d0 = cam.fx() * board_w / (o.board_fraction * cam.width);
  const Eigen::Vector3d centre_target(0.5 * (target.cols - 1) * target.square_m,
                                      0.5 * (target.rows - 1) * target.square_m, 0.0);
  const auto outline = BoardOutline(target, o.quiet_zone_squares);
  const double margin = o.margin_fraction * cam.width;
  const CounterRng rng(o.seed, CounterRng::StreamId("pose_plan"));

  // Normalised image positions (0..1) of the board centre.
  std::vector<Eigen::Vector2d> anchors;
  if (o.plan == PosePlan::kCoverFrame) {
    const double e = 0.0;  // pushed outward as far as the frame allows by the fitting loop
    const std::vector<Eigen::Vector2d> ring = {{0.5, 0.5}, {e, e},     {1 - e, e},   {1 - e, 1 - e}, {e, 1 - e},
                                               {0.5, e},   {1 - e, 0.5}, {0.5, 1 - e}, {e, 0.5}};
    for (int k = 0; k < o.views; ++k) anchors.push_back(ring[k % ring.size()]);
  } else {
    const std::vector<Eigen::Vector2d> side = {{0.0, 0.5}, {0.0, 0.0}, {0.0, 1.0}, {0.15, 0.3}, {0.15, 0.7}};
    for (int k = 0; k < o.views; ++k) anchors.push_back(side[k % side.size()]);
  }

  std::vector<geometry::Pose> poses;
  for (int k = 0; k < o.views; ++k) {
    // Tilt about the image axis that makes the board recede away from the frame centre, so the
    // foreshortening constrains the focal length; alternate the sign and add a small roll.
    const double sign = k % 2 ? -1.0 : 1.0;
    const double tilt = o.max_tilt_deg * kDeg * (0.6 + 0.4 * rng.Uniform(k, 0)) * sign;
    const double roll = (rng.Uniform(k, 1) - 0.5) * 20.0 * kDeg;
    Eigen::Vector2d a = anchors[k];
    Eigen::Vector2d dir = a - Eigen::Vector2d(0.5, 0.5);
    // Tilt axis: perpendicular to the radial direction, turned by up to +-30 degrees so the
    // views do not share one axis (varied vanishing points fix the principal point).
    const double turn = (rng.Uniform(k, 3) - 0.5) * 60.0 * kDeg;
    const Eigen::Vector2d radial = dir.norm() > 1e-6 ? dir.normalized() : Eigen::Vector2d(std::cos(k * 1.1), std::sin(k * 1.1));
    const Eigen::Vector3d axis =
        Eigen::AngleAxisd(turn, Eigen::Vector3d::UnitZ()) * Eigen::Vector3d(-radial.y(), radial.x(), 0).normalized();
    const Eigen::Matrix3d R = (Eigen::AngleAxisd(tilt, axis) * Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitZ())).toRotationMatrix();
    // The one-sided plan keeps every board small enough to stay on its side of the frame.
    const bool close = k % 2 && o.plan == PosePlan::kCoverFrame;
    double d = d0 * (close ? o.board_fraction / o.close_board_fraction : 1.0) * (0.9 + 0.2 * rng.Uniform(k, 2));
    bool placed = false;
    for (int iter = 0; iter < 200 && !placed; ++iter) {
      const Eigen::Vector2d uv(a.x() * (cam.width - 1), a.y() * (cam.height - 1));
      Eigen::Vector3d ray;
      if (cam.Unproject(uv, &ray)) {
        geometry::Pose T = geometry::Pose::Identity();
        T.linear() = R;
        T.translation() = d * ray / ray.z() - R * centre_target;
        if (InsideFrame(cam, T, outline, margin)) {
          poses.push_back(T);
          placed = true;
          break;
        }
      }
      // Step the anchor toward the centre; after a while back off in distance as well.
      a = Eigen::Vector2d(0.5, 0.5) + 0.97 * (a - Eigen::Vector2d(0.5, 0.5));
      if (iter > 40) d *= 1.02;
    }
    PANOPTES_INPUT_CHECK(placed, "pose planner",
                         "view " << k << ": the " << target.cols << "x" << target.rows << " board of "
                                 << target.square_m << " m squares cannot be fitted into the " << cam.width
                                 << "x" << cam.height << " frame");
  }
  return poses;
}

bool SharedViewOptions::IsValid(std::string* why) const {
  std::ostringstream os;
  if (views < 1 || views > 1000) os << "views = " << views << " must be in 1..1000";
  else if (!(std::abs(look_rig.norm() - 1) < 1e-6)) os << "look_rig must be a unit vector";
  else if (!(distance_min_m > 0 && distance_max_m >= distance_min_m)) os << "distances must satisfy 0 < min <= max";
  else if (!(lateral_m >= 0)) os << "lateral_m must be >= 0";
  else if (!(max_tilt_deg >= 0 && max_tilt_deg < 80)) os << "max_tilt_deg = " << max_tilt_deg << " must be in [0, 80)";
  else if (!(margin_fraction >= 0 && margin_fraction < 0.3)) os << "margin_fraction = " << margin_fraction << " must be in [0, 0.3)";
  else return true;
  if (why) *why = os.str();
  return false;
}

std::vector<geometry::Pose> PlanSharedTargetPoses(const std::vector<RigCameraView>& cameras,
                                                  const scenes::TargetOptions& target, const SharedViewOptions& o) {
  std::string why;
  PANOPTES_INPUT_CHECK(o.IsValid(&why), "pose planner", why);
  PANOPTES_INPUT_CHECK(!cameras.empty(), "pose planner", "no cameras for the shared views");
  const Eigen::Vector3d centre_target(0.5 * (target.cols - 1) * target.square_m,
                                      0.5 * (target.rows - 1) * target.square_m, 0.0);
  const auto outline = BoardOutline(target, o.quiet_zone_squares);
  const CounterRng rng(o.seed, CounterRng::StreamId("shared_views"));
  // A frame about the look direction: the board faces back along it, its rows roughly level
  // (rig y is down).
  const Eigen::Vector3d z = o.look_rig;
  Eigen::Vector3d x = Eigen::Vector3d::UnitY().cross(z);
  if (x.norm() < 1e-6) x = Eigen::Vector3d::UnitX();
  x.normalize();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d R_rig_look;
  R_rig_look << x, y, z;
  std::vector<geometry::Pose> poses;
  constexpr int kTries = 20000;
  for (uint64_t k = 0; int(poses.size()) < o.views && k < uint64_t(kTries); ++k) {
    auto u = [&](int i) { return 2 * rng.Uniform(k, i) - 1; };  // [-1, 1)
    const Eigen::Vector3d axis(u(0), u(1), 0);
    const double tilt = o.max_tilt_deg * kDeg * std::abs(u(2));
    const Eigen::Matrix3d R_look_target =
        ((axis.norm() > 1e-9 ? Eigen::AngleAxisd(tilt, axis.normalized()) : Eigen::AngleAxisd::Identity()) *
         Eigen::AngleAxisd(20 * kDeg * u(3), Eigen::Vector3d::UnitZ())).toRotationMatrix();
    const double d = o.distance_min_m + 0.5 * (u(4) + 1) * (o.distance_max_m - o.distance_min_m);
    const Eigen::Vector3d centre_look(o.lateral_m * u(5), o.lateral_m * u(6), d);
    geometry::Pose T = geometry::Pose::Identity();
    T.linear() = R_rig_look * R_look_target;
    T.translation() = R_rig_look * centre_look - T.linear() * centre_target;
    bool inside = true;
    for (const auto& c : cameras)
      inside = inside && InsideFrame(*c.model, c.T_rig_cam.inverse() * T, outline, o.margin_fraction * c.model->width);
    if (inside) poses.push_back(T);
  }
  PANOPTES_INPUT_CHECK(int(poses.size()) == o.views, "pose planner",
                       "found " << poses.size() << " of " << o.views << " board views that all " << cameras.size()
                                << " cameras see entirely (look direction, distances or cameras incompatible)");
  return poses;
}

bool BeamViewOptions::IsValid(std::string* why) const {
  std::ostringstream os;
  if (views < 1 || views > 1000) os << "views = " << views << " must be in 1..1000";
  else if (!(range_min_m > 0 && range_max_m >= range_min_m)) os << "ranges must satisfy 0 < min <= max";
  else if (!(max_tilt_deg >= 0 && max_tilt_deg < 80)) os << "max_tilt_deg = " << max_tilt_deg << " must be in [0, 80)";
  else if (!(margin_fraction >= 0 && margin_fraction < 0.3)) os << "margin_fraction = " << margin_fraction << " must be in [0, 0.3)";
  else return true;
  if (why) *why = os.str();
  return false;
}

std::vector<geometry::Pose> PlanBeamTargetPoses(const RigCameraView& camera, const geometry::Pose& T_rig_beam,
                                                const scenes::TargetOptions& target, const BeamViewOptions& o) {
  std::string why;
  PANOPTES_INPUT_CHECK(o.IsValid(&why), "pose planner", why);
  const auto outline = BoardOutline(target, o.quiet_zone_squares);
  const CounterRng rng(o.seed, CounterRng::StreamId("beam_views"));
  const Eigen::Vector3d origin = T_rig_beam.translation(), dir = T_rig_beam.linear().col(2);
  // The board faces back along the beam (its z along the beam), rows roughly level.
  Eigen::Vector3d x = Eigen::Vector3d::UnitY().cross(dir).normalized();
  Eigen::Matrix3d R_rig_beamview;
  R_rig_beamview << x, dir.cross(x), dir;
  std::vector<geometry::Pose> poses;
  for (int k = 0; k < o.views; ++k) {
    bool placed = false;
    for (uint64_t attempt = 0; attempt < 2000 && !placed; ++attempt) {
      auto u = [&](int i) { return rng.Uniform(uint64_t(k), attempt, uint64_t(i)); };  // [0, 1)
      const double range = o.range_min_m + (k + u(0)) / o.views * (o.range_max_m - o.range_min_m);
      const Eigen::Vector3d axis(2 * u(1) - 1, 2 * u(2) - 1, 0);
      const double tilt = o.max_tilt_deg * kDeg * u(3);
      const Eigen::Matrix3d R = R_rig_beamview * (axis.norm() > 1e-9 ? Eigen::AngleAxisd(tilt, axis.normalized())
                                                                      : Eigen::AngleAxisd::Identity()).toRotationMatrix();
      // Where on the squares the beam lands (inner corner coordinates, a square inside the edge).
      const Eigen::Vector3d on_board(target.square_m * (0.5 + u(4) * (target.cols - 2)),
                                     target.square_m * (0.5 + u(5) * (target.rows - 2)), 0);
      geometry::Pose T = geometry::Pose::Identity();
      T.linear() = R;
      T.translation() = origin + range * dir - R * on_board;
      if (InsideFrame(*camera.model, camera.T_rig_cam.inverse() * T, outline, o.margin_fraction * camera.model->width)) {
        poses.push_back(T);
        placed = true;
      }
    }
    PANOPTES_INPUT_CHECK(placed, "pose planner", "view " << k << ": no board pose where the beam hits the squares and the camera sees the whole board");
  }
  return poses;
}

}  // namespace panoptes::sim
