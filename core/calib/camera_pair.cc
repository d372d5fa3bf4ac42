#include "core/calib/camera_pair.h"

#include <cmath>
#include <limits>
#include <sstream>

#include <ceres/ceres.h>

#include "core/calib/planar_target.h"
#include "core/common/error.h"
#include "core/estimation/covariance.h"
#include "core/estimation/pose_block.h"
#include "core/estimation/pose_covariance.h"
#include "core/estimation/residuals.h"
#include "core/estimation/solve.h"

namespace panoptes::calib {
namespace {

constexpr char kSource[] = "camera pair";
constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;

}  // namespace

CameraPairSummary CalibrateCameraPair(const camera::CameraModel& camera_a, const camera::CameraModel& camera_b,
                                      const std::vector<PairView>& all_pairs) {
  using camera::BrownConrady;
  PANOPTES_INPUT_CHECK(all_pairs.size() >= 2, kSource, "needs >= 2 views of the board seen by both cameras, got " << all_pairs.size());
  for (const auto& pv : all_pairs)
    PANOPTES_INPUT_CHECK(pv.a.object_points.size() == pv.a.image_points.size() && pv.b.object_points.size() == pv.b.image_points.size() &&
                             pv.a.object_points.size() >= 4 && pv.b.object_points.size() >= 4,
                         kSource, "view '" << pv.a.name << "': mismatched or too few points");
  // Initial values: each view's board pose from its homography in both cameras
  // (InitialBoardPose). A view whose own relative rotation T_b_a disagrees with the largest
  // consistent group by more than 5 deg (a detection numbered from the other end of the board,
  // frames that do not show one board pose) is left out and listed.
  // T_b_a from the rotation average of the rest (Markley) and their mean translation.
  std::vector<geometry::Pose> Ta_view, Tba_view;
  for (const auto& pv : all_pairs) {
    const geometry::Pose Ta = InitialBoardPose(camera_a, pv.a), Tb = InitialBoardPose(camera_b, pv.b);
    Ta_view.push_back(Ta);
    Tba_view.push_back(Tb * Ta.inverse());
  }
  constexpr double kConsistentRad = 5.0 / kRadToDeg;
  size_t best = 0, best_count = 0;
  for (size_t i = 0; i < all_pairs.size(); ++i) {
    size_t count = 0;
    for (size_t j = 0; j < all_pairs.size(); ++j)
      count += geometry::RotationAngleBetween(Tba_view[i].linear(), Tba_view[j].linear()) < kConsistentRad;
    if (count > best_count) best = i, best_count = count;
  }
  CameraPairSummary out;
  std::vector<PairView> pairs;
  std::vector<estimation::PoseBlock> T_a_target;
  std::vector<Eigen::Quaterniond> rotations;
  Eigen::Vector3d t_sum = Eigen::Vector3d::Zero();
  for (size_t v = 0; v < all_pairs.size(); ++v) {
    const double off = geometry::RotationAngleBetween(Tba_view[best].linear(), Tba_view[v].linear());
    if (off >= kConsistentRad) {
      std::ostringstream os;
      os << all_pairs[v].a.name << " / " << all_pairs[v].b.name << ": the relative pose of this view is " << off * kRadToDeg
         << " deg off the other views'";
      out.views_rejected.push_back(os.str());
      out.rejected_index.push_back(v);
      continue;
    }
    pairs.push_back(all_pairs[v]);
    T_a_target.push_back(estimation::PoseBlock::FromPose(Ta_view[v]));
    rotations.emplace_back(Tba_view[v].linear());
    t_sum += Tba_view[v].translation();
  }
  PANOPTES_INPUT_CHECK(pairs.size() >= 2, kSource, "only " << pairs.size() << " of " << all_pairs.size()
                                                           << " views agree on the relative pose (within 5 deg)");
  geometry::Pose T_b_a0 = geometry::Pose::Identity();
  T_b_a0.linear() = geometry::AverageRotation(rotations).toRotationMatrix();
  T_b_a0.translation() = t_sum / double(pairs.size());
  estimation::PoseBlock T_b_a = estimation::PoseBlock::FromPose(T_b_a0);

  std::array<double, BrownConrady::kNumParams> intr_a = camera_a.params, intr_b = camera_b.params;
  ceres::Problem problem;
  using ResA = estimation::TargetPointReprojection<BrownConrady>;
  using ResB = estimation::TargetPointReprojectionThroughPose<BrownConrady>;
  for (size_t v = 0; v < pairs.size(); ++v) {
    for (size_t i = 0; i < pairs[v].a.object_points.size(); ++i)
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<ResA, 2, BrownConrady::kNumParams, 7>(
                                   new ResA{pairs[v].a.object_points[i], pairs[v].a.image_points[i]}),
                               nullptr, intr_a.data(), T_a_target[v].data());
    for (size_t i = 0; i < pairs[v].b.object_points.size(); ++i)
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<ResB, 2, BrownConrady::kNumParams, 7, 7>(
                                   new ResB{pairs[v].b.object_points[i], pairs[v].b.image_points[i]}),
                               nullptr, intr_b.data(), T_b_a.data(), T_a_target[v].data());
  }
  problem.SetParameterBlockConstant(intr_a.data());
  problem.SetParameterBlockConstant(intr_b.data());
  problem.SetManifold(T_b_a.data(), new estimation::PoseManifold());
  for (auto& p : T_a_target) problem.SetManifold(p.data(), new estimation::PoseManifold());
  estimation::SolveOrThrow(problem, ceres::DENSE_SCHUR, kSource);

  out.pairs_used = int(pairs.size());
  const geometry::Pose Tba = T_b_a.ToPose();
  out.T_a_b = Tba.inverse();
  double total = 0;
  size_t n = 0;
  for (size_t v = 0; v < pairs.size(); ++v) {
    const geometry::Pose Ta = T_a_target[v].ToPose();
    double sq = 0;
    size_t m = 0;
    for (int cam = 0; cam < 2; ++cam) {
      const auto& view = cam == 0 ? pairs[v].a : pairs[v].b;
      const geometry::Pose T = cam == 0 ? Ta : Tba * Ta;
      const auto& model = cam == 0 ? camera_a : camera_b;
      for (size_t i = 0; i < view.object_points.size(); ++i) {
        Eigen::Vector2d q;
        const Eigen::Vector3d p = T * view.object_points[i];
        if (!BrownConrady::Project(model.params.data(), p.data(), q.data()))
          throw NumericalError(kSource, "view '" + view.name + "': a corner is behind the camera after the solve");
        sq += (q - view.image_points[i]).squaredNorm();
        ++m;
      }
    }
    out.view_rms_px.push_back(std::sqrt(sq / double(m)));
    total += sq;
    n += m;
  }
  out.rms_px = std::sqrt(total / double(n));
  estimation::CovarianceOptions co;
  co.tangent_space = true;
  const auto cov = estimation::EstimateCovariance(problem, {T_b_a.data()}, co);
  if (!cov.ok) {
    out.covariance_message = cov.message;
    out.rot_std_deg.setConstant(std::numeric_limits<double>::quiet_NaN());
    out.t_std_m.setConstant(std::numeric_limits<double>::quiet_NaN());
    return out;
  }
  out.covariance = estimation::InversePoseCovariance(Tba, estimation::PoseCovarianceFromCeresTangent(cov.matrix));
  out.covariance_ok = true;
  for (int i = 0; i < 3; ++i) {
    out.rot_std_deg[i] = std::sqrt(out.covariance(i, i)) * kRadToDeg;
    out.t_std_m[i] = std::sqrt(out.covariance(i + 3, i + 3));
  }
  return out;
}

}  // namespace panoptes::calib
