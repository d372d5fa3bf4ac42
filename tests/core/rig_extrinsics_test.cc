// Rig extrinsics through an auxiliary camera (issue 8, docs/method.md 1 step 3): two cameras 45 deg
// apart that share no view, each calibrated against an auxiliary camera placed between them;
// the chained pose T_1_2 = T_3_1^-1 T_3_2 and its propagated covariance against a Monte Carlo
// spread (the issue's +-25 %), and the joint refinement against the truth.
#include "core/calib/rig_extrinsics.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "core/calib/chessboard.h"
#include "core/common/error.h"
#include "core/common/units.h"

namespace panoptes::calib {
namespace {

using estimation::Matrix6d;
using Vector6d = Eigen::Matrix<double, 6, 1>;

geometry::Pose MakePose(const Eigen::Vector3d& rot_deg, const Eigen::Vector3d& t) {
  geometry::Pose T = geometry::Pose::Identity();
  if (rot_deg.norm() > 0) T.linear() = Eigen::AngleAxisd(rot_deg.norm() * kDeg, rot_deg.normalized()).toRotationMatrix();
  T.translation() = t;
  return T;
}

// cam0 (reference), cam1 yawed 45 deg to the right; aux placed 0.5 m behind, looking between.
struct AuxRig {
  camera::CameraModel vis = camera::CameraModel::FromPinhole(1280, 1024, 1400, 1399.2, 641.3, 509.8, {-0.28, 0.11, 4e-4, -3e-4, -0.02});
  camera::CameraModel aux = camera::CameraModel::FromPinhole(1280, 1024, 700, 700.4, 640.2, 511.7, {-0.3, 0.1, 0, 0, -0.015});
  std::map<std::string, geometry::Pose> T_ref;  // truth T_cam0_<camera>
  std::map<std::string, camera::CameraModel> models;
  AuxRig() {
    T_ref["cam0"] = geometry::Pose::Identity();
    T_ref["cam1"] = MakePose({0.4, 45, 0.7}, {0.09, 0.004, -0.012});
    T_ref["aux"] = MakePose({0, 22.5, 0}, {0.05, -0.05, -0.5});
    models = {{"cam0", vis}, {"cam1", vis}, {"aux", aux}};
  }
  // `count` board views that `cameras` all see entirely, about 1.6 m away from cam0 toward
  // `yaw_deg` (about cam0's y axis).
  std::vector<RigBoardView> Views(const std::vector<std::string>& cameras, double yaw_deg, int count, double noise_px,
                                  std::mt19937_64& g) const {
    std::normal_distribution<double> N(0, noise_px);
    std::uniform_real_distribution<double> U(-1, 1);
    const auto object = ChessboardObjectPoints(9, 6, 0.06);
    const Eigen::Vector3d centre(0.24, 0.15, 0);
    std::vector<RigBoardView> out;
    while (int(out.size()) < count) {
      const Eigen::Matrix3d R_ref_view = Eigen::AngleAxisd(yaw_deg * kDeg, Eigen::Vector3d::UnitY()).toRotationMatrix();
      geometry::Pose T_ref_target = geometry::Pose::Identity();
      T_ref_target.linear() = R_ref_view * (Eigen::AngleAxisd(0.5 * U(g), Eigen::Vector3d::UnitX()) *
                                            Eigen::AngleAxisd(0.5 * U(g), Eigen::Vector3d::UnitY()) *
                                            Eigen::AngleAxisd(0.4 * U(g), Eigen::Vector3d::UnitZ())).toRotationMatrix();
      T_ref_target.translation() = R_ref_view * Eigen::Vector3d(0.1 * U(g), 0.15 * U(g), 1.6 + 0.3 * U(g)) - T_ref_target.linear() * centre;
      RigBoardView v;
      bool inside = true;
      for (const auto& c : cameras) {
        CalibrationView cv{c + "/" + std::to_string(out.size()), object, {}};
        const geometry::Pose T = T_ref.at(c).inverse() * T_ref_target;
        const auto& m = models.at(c);
        for (const auto& p : object) {
          Eigen::Vector2d q;
          inside &= m.Project(T * p, &q) && q.x() > 5 && q.y() > 5 && q.x() < m.width - 6 && q.y() < m.height - 6;
          cv.image_points.push_back(q + Eigen::Vector2d(N(g), N(g)));
        }
        v.seen.emplace_back(c, cv);
      }
      if (inside) out.push_back(v);
    }
    return out;
  }
};

std::vector<PairView> AsPairs(const std::vector<RigBoardView>& views) {
  std::vector<PairView> out;
  for (const auto& v : views) out.push_back({v.seen[0].second, v.seen[1].second});
  return out;
}

// The analytic Jacobians of pose_covariance.h against central differences.
TEST(PoseCovariance, MatchesNumericalPropagation) {
  const geometry::Pose A = MakePose({10, -20, 5}, {0.3, -0.2, 1.0}), B = MakePose({-5, 30, 12}, {-0.4, 0.1, 0.5});
  auto perturb = [](const geometry::Pose& T, const Vector6d& d) {
    geometry::Pose P = T;
    P.linear() = Eigen::AngleAxisd(d.head<3>().norm(), d.head<3>().norm() > 0 ? d.head<3>().normalized() : Eigen::Vector3d::UnitX())
                     .toRotationMatrix() * T.linear();
    P.translation() += d.tail<3>();
    return P;
  };
  Eigen::Matrix<double, 6, 12> J;
  const double h = 1e-6;
  for (int i = 0; i < 12; ++i) {
    Vector6d da = Vector6d::Zero(), db = Vector6d::Zero();
    (i < 6 ? da : db)[i % 6] = h;
    const geometry::Pose Cp = perturb(A, da).inverse() * perturb(B, db), Cm = perturb(A, -da).inverse() * perturb(B, -db);
    const geometry::Pose C = A.inverse() * B;
    J.col(i) = (estimation::PoseError(Cp, C) - estimation::PoseError(Cm, C)) / (2 * h);
  }
  Matrix6d covA = Matrix6d::Identity() * 1e-4, covB = Matrix6d::Identity() * 2e-4;
  covA(0, 4) = covA(4, 0) = 5e-5;
  Eigen::Matrix<double, 12, 12> cov = Eigen::Matrix<double, 12, 12>::Zero();
  cov.topLeftCorner<6, 6>() = covA;
  cov.bottomRightCorner<6, 6>() = covB;
  const Matrix6d numeric = J * cov * J.transpose();
  EXPECT_LT((estimation::RelativePoseCovariance(A, covA, B, covB) - numeric).norm(), 1e-9 * numeric.norm() + 1e-12);
  // The inverse is the relative pose with B = identity held exact.
  EXPECT_LT((estimation::InversePoseCovariance(A, covA) - estimation::RelativePoseCovariance(A, covA, geometry::Pose::Identity(), Matrix6d::Zero())).norm(),
            1e-12);
}

TEST(RigExtrinsics, ExactCornersChainToTheTruth) {
  const AuxRig rig;
  std::mt19937_64 g(1);
  const auto s0 = rig.Views({"aux", "cam0"}, 8, 10, 0.0, g), s1 = rig.Views({"aux", "cam1"}, 37, 10, 0.0, g);
  const auto p0 = CalibrateCameraPair(rig.aux, rig.vis, AsPairs(s0)), p1 = CalibrateCameraPair(rig.aux, rig.vis, AsPairs(s1));
  const auto chained = ChainThroughAuxiliary(p0, p1);
  const Vector6d e = estimation::PoseError(chained.T, rig.T_ref.at("cam1"));
  EXPECT_LT(e.head<3>().norm(), 1e-8);
  EXPECT_LT(e.tail<3>().norm(), 1e-8);
}

// Monte Carlo at 0.1 px: the chain's propagated std and the joint refinement's std against the
// spread of their errors over the trials, per component, within +-25 %.
TEST(RigExtrinsics, PropagatedStdMatchesTheSpread) {
  constexpr int kTrials = 80;
  const AuxRig rig;
  Vector6d sq_chain = Vector6d::Zero(), sd_chain = Vector6d::Zero(), sq_joint = Vector6d::Zero(), sd_joint = Vector6d::Zero();
  for (int t = 0; t < kTrials; ++t) {
    std::mt19937_64 g(100 + t);
    const auto s0 = rig.Views({"aux", "cam0"}, 8, 10, 0.1, g), s1 = rig.Views({"aux", "cam1"}, 37, 10, 0.1, g);
    const auto p0 = CalibrateCameraPair(rig.aux, rig.vis, AsPairs(s0)), p1 = CalibrateCameraPair(rig.aux, rig.vis, AsPairs(s1));
    const auto chained = ChainThroughAuxiliary(p0, p1);
    ASSERT_TRUE(chained.covariance_ok);
    sq_chain += estimation::PoseError(chained.T, rig.T_ref.at("cam1")).cwiseAbs2();
    sd_chain += chained.covariance.diagonal().cwiseSqrt();

    std::vector<RigBoardView> all = s0;
    all.insert(all.end(), s1.begin(), s1.end());
    const auto joint = RefineRigExtrinsics(rig.models, "cam0", {{"aux", p0.T_a_b.inverse()}, {"cam1", chained.T}}, all);
    ASSERT_TRUE(joint.T_ref_camera.at("cam1").covariance_ok) << joint.covariance_message;
    EXPECT_LE(joint.rms_px_after, joint.rms_px_before + 1e-9);
    sq_joint += estimation::PoseError(joint.T_ref_camera.at("cam1").T, rig.T_ref.at("cam1")).cwiseAbs2();
    sd_joint += joint.T_ref_camera.at("cam1").covariance.diagonal().cwiseSqrt();
  }
  for (int i = 0; i < 6; ++i) {
    const double chain = std::sqrt(sq_chain[i] / kTrials) / (sd_chain[i] / kTrials);
    const double joint = std::sqrt(sq_joint[i] / kTrials) / (sd_joint[i] / kTrials);
    EXPECT_GT(chain, 0.75) << "chain component " << i;
    EXPECT_LT(chain, 1.25) << "chain component " << i;
    EXPECT_GT(joint, 0.75) << "joint component " << i;
    EXPECT_LT(joint, 1.25) << "joint component " << i;
  }
}

// A camera that shares no view with the reference's chain is refused, named.
TEST(RigExtrinsics, DisconnectedCameraIsRefused) {
  const AuxRig rig;
  std::mt19937_64 g(7);
  auto s0 = rig.Views({"aux", "cam0"}, 8, 4, 0.1, g);
  auto s1 = rig.Views({"aux", "cam1"}, 37, 4, 0.1, g);
  for (auto& v : s1) v.seen[0].first = "aux@elsewhere";
  std::vector<RigBoardView> all = s0;
  all.insert(all.end(), s1.begin(), s1.end());
  auto models = rig.models;
  models["aux@elsewhere"] = rig.aux;
  try {
    RefineRigExtrinsics(models, "cam0", {{"aux", rig.T_ref.at("aux")}, {"aux@elsewhere", rig.T_ref.at("aux")}, {"cam1", rig.T_ref.at("cam1")}}, all);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("aux@elsewhere"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace panoptes::calib
