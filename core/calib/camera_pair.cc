#include "core/calib/camera_pair.h"

#include <cmath>
#include <limits>
#include <sstream>

#include <Eigen/Eigenvalues>
#include <ceres/ceres.h>

#include "core/calib/planar_target.h"
#include "core/common/error.h"
#include "core/estimation/covariance.h"
#include "core/estimation/pose_block.h"
#include "core/estimation/pose_covariance.h"
#include "core/estimation/residuals.h"
#include "core/estimation/solve.h"
#include "core/common/units.h"

namespace panoptes::calib {
namespace {

constexpr char kSource[] = "camera pair";

// A camera of `like`'s size with the parameters p = [fx fy cx cy k1 k2 p1 p2 k3].
camera::CameraModel WithParams(const camera::CameraModel& like, const std::array<double, camera::BrownConrady::kNumParams>& p) {
  return camera::CameraModel::FromPinhole(like.width, like.height, p[0], p[1], p[2], p[3], {p[4], p[5], p[6], p[7], p[8]});
}

}  // namespace

CameraPairSummary CalibrateCameraPair(const camera::CameraModel& camera_a, const camera::CameraModel& camera_b,
                                      const std::vector<PairView>& all_pairs, const CameraPairOptions& options) {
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
  constexpr double kConsistentRad = 5.0 * kDeg;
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
      os << all_pairs[v].a.name << " / " << all_pairs[v].b.name << ": the relative pose of this view is " << off / kDeg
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

  // The solve over every corner of both cameras; with `priors`, the intrinsics are free under
  // their calibration's Gaussian priors and the corners weighted by 1 / sigma_px (their noise
  // as the first solve measured it), so that the covariance needs no rescaling.
  std::array<double, BrownConrady::kNumParams> intr_a = camera_a.params, intr_b = camera_b.params;
  auto solve = [&](ceres::Problem& problem, double sigma_px, bool priors) {
    using ResA = estimation::TargetPointReprojection<BrownConrady>;
    using ResB = estimation::TargetPointReprojectionThroughPose<BrownConrady>;
    for (size_t v = 0; v < pairs.size(); ++v) {
      for (size_t i = 0; i < pairs[v].a.object_points.size(); ++i)
        problem.AddResidualBlock(new ceres::AutoDiffCostFunction<ResA, 2, BrownConrady::kNumParams, 7>(
                                     new ResA{pairs[v].a.object_points[i], pairs[v].a.image_points[i], sigma_px}),
                                 nullptr, intr_a.data(), T_a_target[v].data());
      for (size_t i = 0; i < pairs[v].b.object_points.size(); ++i)
        problem.AddResidualBlock(new ceres::AutoDiffCostFunction<ResB, 2, BrownConrady::kNumParams, 7, 7>(
                                     new ResB{pairs[v].b.object_points[i], pairs[v].b.image_points[i], sigma_px}),
                                 nullptr, intr_b.data(), T_b_a.data(), T_a_target[v].data());
    }
    for (int cam = 0; cam < 2; ++cam) {
      double* intr = cam == 0 ? intr_a.data() : intr_b.data();
      const auto& cov = cam == 0 ? options.intrinsics_covariance_a : options.intrinsics_covariance_b;
      if (!priors || !cov) {
        problem.SetParameterBlockConstant(intr);
        continue;
      }
      // The prior's square-root information on the parameters the calibration left free; the
      // fixed ones (zero variance) stay constant.
      std::vector<int> fixed, free;
      for (int i = 0; i < BrownConrady::kNumParams; ++i) ((*cov)(i, i) > 0 ? free : fixed).push_back(i);
      Eigen::MatrixXd sub(free.size(), free.size());
      for (size_t r = 0; r < free.size(); ++r)
        for (size_t c = 0; c < free.size(); ++c) sub(Eigen::Index(r), Eigen::Index(c)) = (*cov)(free[r], free[c]);
      const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(sub);
      PANOPTES_INPUT_CHECK(eig.eigenvalues().minCoeff() > 0, kSource, "the intrinsics covariance of camera " << (cam == 0 ? "a" : "b")
                                                                          << " is singular on its free parameters");
      const Eigen::MatrixXd W_sub = eig.eigenvalues().cwiseSqrt().cwiseInverse().asDiagonal() * eig.eigenvectors().transpose();
      auto* prior = new estimation::GaussianPrior<BrownConrady::kNumParams>;
      prior->W.setZero();
      for (size_t r = 0; r < free.size(); ++r)
        for (size_t c = 0; c < free.size(); ++c) prior->W(Eigen::Index(r), free[c]) = W_sub(Eigen::Index(r), Eigen::Index(c));
      prior->x0 = Eigen::Map<const Eigen::Matrix<double, BrownConrady::kNumParams, 1>>((cam == 0 ? camera_a : camera_b).params.data());
      problem.AddResidualBlock(
          new ceres::AutoDiffCostFunction<estimation::GaussianPrior<BrownConrady::kNumParams>, BrownConrady::kNumParams,
                                          BrownConrady::kNumParams>(prior),
          nullptr, intr);
      if (!fixed.empty()) problem.SetManifold(intr, new ceres::SubsetManifold(BrownConrady::kNumParams, fixed));
    }
    problem.SetManifold(T_b_a.data(), new estimation::PoseManifold());
    for (auto& p : T_a_target) problem.SetManifold(p.data(), new estimation::PoseManifold());
    estimation::SolveOrThrow(problem, ceres::DENSE_SCHUR, kSource);
  };
  ceres::Problem corners_only;
  solve(corners_only, 1.0, false);

  out.pairs_used = int(pairs.size());
  double total = 0;
  size_t n = 0;
  auto residuals = [&](bool per_view) {
    const geometry::Pose Tba = T_b_a.ToPose();
    const camera::CameraModel cams[2] = {WithParams(camera_a, intr_a), WithParams(camera_b, intr_b)};
    total = 0, n = 0;
    if (per_view) out.view_rms_px.clear();
    for (size_t v = 0; v < pairs.size(); ++v) {
      const geometry::Pose Ta = T_a_target[v].ToPose();
      double sq = 0;
      size_t m = 0;
      for (int cam = 0; cam < 2; ++cam) {
        const auto& view = cam == 0 ? pairs[v].a : pairs[v].b;
        const geometry::Pose T = cam == 0 ? Ta : Tba * Ta;
        for (size_t i = 0; i < view.object_points.size(); ++i) {
          Eigen::Vector2d q;
          const Eigen::Vector3d p = T * view.object_points[i];
          if (!BrownConrady::Project(cams[cam].params.data(), p.data(), q.data()))
            throw NumericalError(kSource, "view '" + view.name + "': a corner is behind the camera after the solve");
          sq += (q - view.image_points[i]).squaredNorm();
          ++m;
        }
      }
      if (per_view) out.view_rms_px.push_back(std::sqrt(sq / double(m)));
      total += sq;
      n += m;
    }
  };
  residuals(false);
  const bool priors = options.intrinsics_covariance_a || options.intrinsics_covariance_b;
  // The corners' noise: the residual variance of the fit with the intrinsics exact.
  const double dof = double(n) * 2 - 6.0 * double(pairs.size() + 1);
  const double sigma_px = dof > 0 ? std::sqrt(total / dof) : 1.0;
  ceres::Problem joint;
  if (priors) {
    solve(joint, sigma_px, true);
    out.uncertainty_sources = "corners+intrinsics";
  }
  residuals(true);
  out.rms_px = std::sqrt(total / double(n));
  const geometry::Pose Tba = T_b_a.ToPose();
  out.T_a_b = Tba.inverse();
  out.camera_a = WithParams(camera_a, intr_a);
  out.camera_b = WithParams(camera_b, intr_b);
  estimation::CovarianceOptions co;
  co.tangent_space = true;
  co.scale_by_residual_variance = !priors;  // with priors, every residual is whitened already
  const auto cov = estimation::EstimateCovariance(priors ? joint : corners_only, {T_b_a.data()}, co);
  if (!cov.ok) {
    out.covariance_message = cov.message;
    out.rot_std_deg.setConstant(std::numeric_limits<double>::quiet_NaN());
    out.t_std_m.setConstant(std::numeric_limits<double>::quiet_NaN());
    return out;
  }
  out.covariance = estimation::InversePoseCovariance(Tba, estimation::PoseCovarianceFromCeresTangent(cov.matrix));
  out.covariance_ok = true;
  for (int i = 0; i < 3; ++i) {
    out.rot_std_deg[i] = std::sqrt(out.covariance(i, i)) / kDeg;
    out.t_std_m[i] = std::sqrt(out.covariance(i + 3, i + 3));
  }
  return out;
}

}  // namespace panoptes::calib
