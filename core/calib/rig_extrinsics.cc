#include "core/calib/rig_extrinsics.h"

#include <cmath>
#include <set>

#include <ceres/ceres.h>

#include "core/calib/planar_target.h"
#include "core/common/error.h"
#include "core/estimation/covariance.h"
#include "core/estimation/pose_block.h"
#include "core/estimation/residuals.h"
#include "core/estimation/solve.h"

namespace panoptes::calib {
namespace {

constexpr char kSource[] = "rig extrinsics";

// "aux0@left" -> "aux0": the physical camera of a placement.
std::string PhysicalCamera(const std::string& name) { return name.substr(0, name.find('@')); }

}  // namespace

bool RigRefinementOptions::IsValid(std::string* why) const {
  if (!(max_iterations >= 1)) {
    *why = "max_iterations must be >= 1";
    return false;
  }
  return true;
}

PoseEstimate ChainThroughAuxiliary(const CameraPairSummary& aux_1, const CameraPairSummary& aux_2) {
  PoseEstimate out;
  out.T = aux_1.T_a_b.inverse() * aux_2.T_a_b;
  out.covariance_ok = aux_1.covariance_ok && aux_2.covariance_ok;
  if (out.covariance_ok)
    out.covariance = estimation::RelativePoseCovariance(aux_1.T_a_b, aux_1.covariance, aux_2.T_a_b, aux_2.covariance);
  return out;
}

RigRefinementResult RefineRigExtrinsics(const std::map<std::string, camera::CameraModel>& intrinsics,
                                        const std::string& reference,
                                        const std::map<std::string, geometry::Pose>& T_ref_camera_init,
                                        const std::vector<RigBoardView>& views, const RigRefinementOptions& options) {
  using camera::BrownConrady;
  std::string why;
  PANOPTES_INPUT_CHECK(options.IsValid(&why), kSource, why);
  std::map<std::string, std::array<double, BrownConrady::kNumParams>> intr;
  for (const auto& [name, model] : intrinsics) intr[name] = model.params;
  PANOPTES_INPUT_CHECK(views.size() >= 2, kSource, "needs >= 2 board views, got " << views.size());
  PANOPTES_INPUT_CHECK(intrinsics.count(reference), kSource, "no intrinsics for the reference camera '" << reference << "'");
  auto intrinsics_of = [&](const std::string& name) -> std::array<double, BrownConrady::kNumParams>& {
    return intr.at(PhysicalCamera(name));
  };
  // Parameters: T_cam_ref per camera (the reference's held at the identity), T_ref_target per view.
  std::map<std::string, estimation::PoseBlock> T_cam_ref;
  T_cam_ref[reference] = estimation::PoseBlock::FromPose(geometry::Pose::Identity());
  for (const auto& v : views)
    for (const auto& [name, view] : v.seen) {
      PANOPTES_INPUT_CHECK(intrinsics.count(PhysicalCamera(name)), kSource, "view '" << view.name << "': no intrinsics for camera '" << PhysicalCamera(name) << "'");
      if (v.seen.size() == 1 || name == reference || T_cam_ref.count(name)) continue;
      const auto it = T_ref_camera_init.find(name);
      PANOPTES_INPUT_CHECK(it != T_ref_camera_init.end(), kSource, "no initial pose of camera '" << name << "'");
      T_cam_ref[name] = estimation::PoseBlock::FromPose(it->second.inverse());
    }
  // A view one camera saw (an intrinsics view) holds its board pose in that camera's frame:
  // its camera block is a constant identity.
  estimation::PoseBlock identity;
  auto camera_block = [&](size_t v, const std::string& name) -> estimation::PoseBlock& {
    return views[v].seen.size() == 1 ? identity : T_cam_ref.at(name);
  };
  std::vector<estimation::PoseBlock> T_ref_target(views.size());
  for (size_t v = 0; v < views.size(); ++v) {
    PANOPTES_INPUT_CHECK(!views[v].seen.empty(), kSource, "board view " << v << " is seen by no camera");
    const auto& [name, view] = views[v].seen.front();
    T_ref_target[v] = estimation::PoseBlock::FromPose(camera_block(v, name).ToPose().inverse() *
                                                      InitialBoardPose(intrinsics.at(PhysicalCamera(name)), view));
  }

  // Connectivity: every camera must reach the reference through shared views.
  std::set<std::string> reached{reference};
  for (bool grew = true; grew;) {
    grew = false;
    for (const auto& v : views) {
      bool touches = false;
      for (const auto& s : v.seen) touches |= reached.count(s.first) > 0;
      if (!touches) continue;
      for (const auto& s : v.seen) grew |= reached.insert(s.first).second;
    }
  }
  for (const auto& [name, block] : T_cam_ref)
    PANOPTES_INPUT_CHECK(reached.count(name), kSource, "camera '" << name << "' shares no board view with the reference's chain");

  ceres::Problem problem;
  using Res = estimation::TargetPointReprojectionThroughPose<BrownConrady>;
  RigRefinementResult out;
  out.views = int(views.size());
  auto rms = [&] {
    double sq = 0;
    size_t n = 0;
    for (size_t v = 0; v < views.size(); ++v)
      for (const auto& [name, view] : views[v].seen) {
        const geometry::Pose T = camera_block(v, name).ToPose() * T_ref_target[v].ToPose();
        for (size_t i = 0; i < view.object_points.size(); ++i) {
          Eigen::Vector2d q;
          const Eigen::Vector3d p = T * view.object_points[i];
          if (!BrownConrady::Project(intrinsics_of(name).data(), p.data(), q.data()))
            throw NumericalError(kSource, "view '" + view.name + "': a corner is behind camera '" + name + "'");
          sq += (q - view.image_points[i]).squaredNorm();
          ++n;
        }
      }
    out.corners = int(n);
    return std::sqrt(sq / double(std::max<size_t>(1, n)));
  };
  out.rms_px_before = rms();
  for (size_t v = 0; v < views.size(); ++v)
    for (const auto& [name, view] : views[v].seen) {
      PANOPTES_INPUT_CHECK(view.object_points.size() == view.image_points.size(), kSource,
                           "view '" << view.name << "': " << view.object_points.size() << " object points, "
                                    << view.image_points.size() << " image points");
      for (size_t i = 0; i < view.object_points.size(); ++i)
        problem.AddResidualBlock(new ceres::AutoDiffCostFunction<Res, 2, BrownConrady::kNumParams, 7, 7>(
                                     new Res{view.object_points[i], view.image_points[i]}),
                                 nullptr, intrinsics_of(name).data(), camera_block(v, name).data(), T_ref_target[v].data());
    }
  for (auto& [name, p] : intr)
    if (problem.HasParameterBlock(p.data()) && !options.refine_intrinsics) problem.SetParameterBlockConstant(p.data());
  PANOPTES_INPUT_CHECK(T_cam_ref.size() >= 2 && problem.HasParameterBlock(T_cam_ref[reference].data()), kSource,
                       "no board view is seen by the reference camera '" << reference << "' and another camera together");
  for (auto& [name, b] : T_cam_ref) problem.SetManifold(b.data(), new estimation::PoseManifold());
  problem.SetParameterBlockConstant(T_cam_ref[reference].data());
  if (problem.HasParameterBlock(identity.data())) problem.SetParameterBlockConstant(identity.data());
  for (auto& b : T_ref_target) problem.SetManifold(b.data(), new estimation::PoseManifold());
  estimation::SolveOrThrow(problem, ceres::DENSE_SCHUR, kSource, int(options.max_iterations));
  out.rms_px_after = rms();
  for (const auto& [name, model] : intrinsics) {
    camera::CameraModel m = model;
    m.params = intr[name];
    out.intrinsics[name] = m;
  }

  std::vector<const double*> blocks;
  std::vector<std::string> names;
  for (const auto& [name, b] : T_cam_ref)
    if (name != reference) {
      blocks.push_back(b.data());
      names.push_back(name);
    }
  estimation::CovarianceOptions co;
  co.tangent_space = true;
  const auto cov = estimation::EstimateCovariance(problem, blocks, co);
  if (!cov.ok) out.covariance_message = cov.message;
  for (size_t k = 0; k < names.size(); ++k) {
    PoseEstimate& e = out.T_ref_camera[names[k]];
    const geometry::Pose T_c_r = T_cam_ref[names[k]].ToPose();
    e.T = T_c_r.inverse();
    if (!cov.ok) continue;
    const estimation::Matrix6d c = cov.matrix.block<6, 6>(cov.offsets[k], cov.offsets[k]);
    e.covariance = estimation::InversePoseCovariance(T_c_r, estimation::PoseCovarianceFromCeresTangent(c));
    e.covariance_ok = true;
  }
  return out;
}

}  // namespace panoptes::calib
