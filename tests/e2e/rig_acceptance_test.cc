// Acceptance of the rig stage on the default rig at preset noise (issue 8): the intrinsics and
// IMU stages' estimates feed the extrinsics, camera-IMU and rangefinder calibrations, every one
// scored against the truth with the bounds and against its own reported std.
#include <cmath>

#include <gtest/gtest.h>

#include "core/io/rig_yaml.h"
#include "tests/common/headline.h"
#include "tests/e2e/default_scenario_runs.h"
#include "tests/e2e/pano_expectations.h"
#include "validation/pano_stage.h"
#include "validation/rig_stage.h"
#include "core/common/units.h"

namespace panoptes::validation {
namespace {

using panoptes::testing::HeadlinesHold;
using panoptes::testing::WithinHeadlineBound;

class DefaultRig : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    const auto& s = DefaultScenarioForTests();
    RigStageOptions o;
    o.out_dir = TestOutDir("rig");
    o.write_images = false;
    o.plots = false;
    result_ = new RigStageResult(RunRigStage(s, RigInputsFrom(s, DefaultIntrinsicsRun(), DefaultImuRun()), o));
  }
  static void TearDownTestSuite() { delete result_; }
  static RigStageResult* result_;
};
RigStageResult* DefaultRig::result_ = nullptr;

// Camera extrinsics within 0.02 deg and 2 mm after the joint refinement, each of the six
// components within 3 of the refinement's std (which, with the intrinsics refined too, carries
// their uncertainty).
TEST_F(DefaultRig, ExtrinsicsAfterTheJointRefinement) {
  ASSERT_EQ(result_->cameras.size(), 4u);
  for (const auto& c : result_->cameras) {
    const auto e = estimation::PoseError(c.joint.T, c.truth);
    EXPECT_TRUE(WithinHeadlineBound("rig." + c.name + ".rot_err_deg", e.head<3>().norm() / kDeg));
    EXPECT_TRUE(WithinHeadlineBound("rig." + c.name + ".trans_err_mm", e.tail<3>().norm() * 1e3));
    ASSERT_TRUE(c.joint.covariance_ok) << c.name << ": " << result_->calibration.refinement.covariance_message;
    for (int i = 0; i < 6; ++i) EXPECT_LT(std::abs(e[i]), 3 * std::sqrt(c.joint.covariance(i, i))) << c.name << " component " << i;
  }
  EXPECT_LE(result_->calibration.refinement.rms_px_after, result_->calibration.refinement.rms_px_before);
}

// The pairwise estimates (direct, or chained through the auxiliary camera) within 3 of their
// std on each component: it carries the intrinsics' covariance (issue 18; it left it out before
// and the errors were 3.3-18.9 of it).
TEST_F(DefaultRig, PairwiseExtrinsicsWithinTheirStd) {
  for (const auto& c : result_->cameras) {
    ASSERT_TRUE(c.pairwise.covariance_ok) << c.name;
    const auto e = estimation::PoseError(c.pairwise.T, c.truth);
    for (int i = 0; i < 6; ++i)
      EXPECT_LT(std::abs(e[i]), 3 * std::sqrt(c.pairwise.covariance(i, i))) << c.name << " component " << i;
  }
}

// Camera-IMU within 0.05 deg with the optimal estimator at M = 10 positions; the signs of
// these quaternions agree, so the paper's plain average matches the others here (its failure
// on mixed signs is tests/core/cam_imu_rotation_test.cc's).
TEST_F(DefaultRig, CameraImuRotation) {
  ASSERT_TRUE(result_->calibration.cam_imu);
  const auto& ci = *result_->calibration.cam_imu;
  EXPECT_EQ(ci.positions, 10);
  const Eigen::Matrix3d truth = DefaultScenarioForTests().rig.T_rig_imu.linear();
  const double err = geometry::RotationAngleBetween(ci.optimal.q_cam_imu.toRotationMatrix(), truth) / kDeg;
  EXPECT_TRUE(WithinHeadlineBound("cam_imu.optimal_rot_err_deg", err));
}

// Rangefinder direction within 0.05 deg and origin within 5 mm; the direction within 3 of its
// std, the origin's Mahalanobis distance under its covariance within chi2(3)'s 99.9 % point.
TEST_F(DefaultRig, RangefinderToCamera) {
  ASSERT_TRUE(result_->calibration.rangefinder);
  const auto& rf = *result_->calibration.rangefinder;
  const auto& T = DefaultScenarioForTests().rig.T_rig_rangefinder;
  ASSERT_TRUE(rf.covariance_ok) << rf.covariance_message;
  const double dir_err = std::acos(std::min(1.0, rf.direction_cam.dot(T.linear().col(2)))) / kDeg;
  EXPECT_TRUE(WithinHeadlineBound("lrf_cam.rot_err_deg", dir_err));
  EXPECT_LT(dir_err, 3 * rf.direction_std_deg);
  const Eigen::Vector3d o_err = rf.origin_cam - T.translation();
  EXPECT_TRUE(WithinHeadlineBound("lrf_cam.trans_err_mm", o_err.norm() * 1e3));
  const Eigen::Matrix3d C = rf.covariance.topLeftCorner<3, 3>();
  EXPECT_LT(o_err.dot(C.ldlt().solve(o_err)), 16.27) << "origin error " << o_err.transpose() * 1e3 << " mm";
}

// Lidar-camera within 0.1 deg and 5 mm, each component within 3 of its std (the camera's plane
// uncertainty included through its prior).
TEST_F(DefaultRig, LidarToCamera) {
  ASSERT_TRUE(result_->calibration.lidar);
  const auto& l = *result_->calibration.lidar;
  ASSERT_TRUE(l.T_cam_lidar.covariance_ok) << l.covariance_message;
  EXPECT_GE(l.views, 10);
  const auto& R = DefaultScenarioForTests().rig;
  const auto e = estimation::PoseError(l.T_cam_lidar.T, R.T_rig_camera.at(R.reference).inverse() * R.T_rig_lidar);
  EXPECT_TRUE(WithinHeadlineBound("lidar_cam.rot_err_deg", e.head<3>().norm() / kDeg));
  EXPECT_TRUE(WithinHeadlineBound("lidar_cam.trans_err_mm", e.tail<3>().norm() * 1e3));
  for (int i = 0; i < 6; ++i) EXPECT_LT(std::abs(e[i]), 3 * std::sqrt(l.T_cam_lidar.covariance(i, i))) << "component " << i;
}

// Issue 9's acceptance on this rig's estimated calibration: the ROI (1024 x 768 at 40 x 30
// deg, across the reference / right-camera seam) with the lidar's range data registers with a
// median of at most 1 arcmin and a p95 of at most 3 against the truth, VIS-VIS and VIS-LWIR too;
// without range the near zone is at least 5 times worse.
TEST_F(DefaultRig, PanoramaRegistersWithTheEstimatedCalibration) {
  PanoStageOptions o;
  o.out_dir = TestOutDir("rig");
  o.write_images = false;
  const auto m = RunPanoStage(DefaultScenarioForTests(), result_->calibration.rig, o).metrics;
  const auto& w = m["with_range"];
  EXPECT_TRUE(HeadlinesHold(w, "pano.with_range")) << w.dump();
  EXPECT_GE(m["no_range"]["near_err_arcmin_median"].get<double>(), 5 * w["near_err_arcmin_median"].get<double>());
  ExpectPanoExperiments(m);
}

// The calibrated rig file reads back as written.
TEST_F(DefaultRig, RigFileRoundTrip) {
  const auto back = io::ReadRigYaml(TestOutDir("rig") + "/calib/rig.yaml");
  ASSERT_EQ(back.sensors.size(), result_->calibration.rig.sensors.size());
  for (const auto& s : result_->calibration.rig.sensors) {
    const auto* b = back.Find(s.name);
    ASSERT_NE(b, nullptr) << s.name;
    EXPECT_LT((b->T_rig_sensor.matrix() - s.T_rig_sensor.matrix()).norm(), 1e-9) << s.name;
  }
}

}  // namespace
}  // namespace panoptes::validation
