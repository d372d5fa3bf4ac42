#include "core/calib/intrinsics.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include <ceres/ceres.h>

#include "core/calib/planar_target.h"
#include "core/common/error.h"
#include "core/estimation/covariance.h"
#include "core/estimation/pose_block.h"
#include "core/estimation/residuals.h"
#include "core/common/statistics.h"

namespace panoptes::calib {
namespace {

constexpr char kSource[] = "calibration";

// Largest displacement of a corner (the same object point) between any view and the first:
// ~0 when all views are one pose. Views may hold different subsets of the board's corners.
double MaxDisplacementFromFirst(const std::vector<const CalibrationView*>& views) {
  double m = 0;
  const auto& first = *views[0];
  for (const auto* v : views)
    for (size_t i = 0; i < v->image_points.size(); ++i) {
      const auto same = std::find(first.object_points.begin(), first.object_points.end(), v->object_points[i]);
      if (same != first.object_points.end())
        m = std::max(m, (v->image_points[i] - first.image_points[size_t(same - first.object_points.begin())]).norm());
    }
  return m;
}

// RMS reprojection error of one view's corners at board pose T; NaN when a corner does not project.
double ViewRms(const camera::CameraModel& cam, const geometry::Pose& T, const CalibrationView& v) {
  double sq = 0;
  for (size_t i = 0; i < v.object_points.size(); ++i) {
    Eigen::Vector2d uv;
    if (!camera::BrownConrady::Project(cam.params.data(), (T * v.object_points[i]).eval().data(), uv.data()))
      return std::numeric_limits<double>::quiet_NaN();
    sq += (uv - v.image_points[i]).squaredNorm();
  }
  return std::sqrt(sq / double(v.object_points.size()));
}

// The estimate of one solve over a set of views.
struct Solution {
  camera::CameraModel camera;
  std::vector<geometry::Pose> T_cam_target;  // per view
  std::vector<double> view_rms_px;            // per view
  double rms = 0, initial_rms = 0;
  int iterations = 0;
  estimation::CovarianceResult covariance;
  // [9 intrinsics, then (rotation vector, translation) of each view's board pose]: the joint
  // covariance mrcal's uncertainty propagates (empty when it failed).
  Eigen::MatrixXd joint_covariance;
};

ceres::LossFunction* NewLoss(const IntrinsicsOptions& o) {
  switch (o.loss) {
    case IntrinsicsOptions::Loss::kNone: return nullptr;
    case IntrinsicsOptions::Loss::kHuber: return new ceres::HuberLoss(o.loss_scale_px);
    case IntrinsicsOptions::Loss::kCauchy: return new ceres::CauchyLoss(o.loss_scale_px);
  }
  return nullptr;
}

// The closed-form start (core/calib/planar_target.h): Zhang's focal lengths from the views'
// homographies with the principal point at the centre and no distortion, each board pose from
// its homography; initial_rms is its reprojection error.
void Initialise(const std::vector<const CalibrationView*>& views, int width, int height, bool equal_focal, Solution* s) {
  std::vector<Eigen::Matrix3d> H;
  for (const auto* v : views) H.push_back(PlaneHomography(v->object_points, v->image_points, kSource + std::string(": view '") + v->name + "'"));
  s->camera = PinholeFromHomographies(H, width, height, equal_focal, kSource);
  Eigen::Matrix3d K_inv;  // pixels to normalised coordinates
  K_inv << 1 / s->camera.fx(), 0, -s->camera.cx() / s->camera.fx(), 0, 1 / s->camera.fy(), -s->camera.cy() / s->camera.fy(), 0, 0, 1;
  s->T_cam_target.clear();
  double sq = 0;
  size_t n = 0;
  for (size_t i = 0; i < views.size(); ++i) {
    s->T_cam_target.push_back(PoseFromNormalisedHomography(K_inv * H[i]));
    const double rms = ViewRms(s->camera, s->T_cam_target[i], *views[i]);
    if (!std::isfinite(rms)) throw NumericalError(kSource, "view '" + views[i]->name + "': the initial board pose puts a corner behind the camera");
    sq += rms * rms * double(views[i]->object_points.size());
    n += views[i]->object_points.size();
  }
  s->initial_rms = std::sqrt(sq / double(n));
}

// Our Ceres problem: every corner's reprojection through BrownConrady::Project, the board
// poses on SE(3), the fixed parameters held by a subset manifold; then the full covariance.
Solution Solve(const std::vector<const CalibrationView*>& views, int width, int height, const IntrinsicsOptions& o,
               bool fix_k3) {
  using camera::BrownConrady;
  Solution s;
  Initialise(views, width, height, o.fix_aspect_ratio, &s);

  std::array<double, BrownConrady::kNumParams> intr = s.camera.params;
  std::vector<int> fixed;
  if (o.fix_aspect_ratio) fixed.push_back(BrownConrady::kFy);  // fy = fx (tied in the residual)
  if (o.fix_principal_point) {
    intr[BrownConrady::kCx] = 0.5 * (width - 1);
    intr[BrownConrady::kCy] = 0.5 * (height - 1);
    fixed.insert(fixed.end(), {BrownConrady::kCx, BrownConrady::kCy});
  }
  if (o.zero_tangential) {
    intr[BrownConrady::kP1] = intr[BrownConrady::kP2] = 0;
    fixed.insert(fixed.end(), {BrownConrady::kP1, BrownConrady::kP2});
  }
  if (fix_k3) {
    intr[BrownConrady::kK3] = 0;
    fixed.push_back(BrownConrady::kK3);
  }
  std::vector<estimation::PoseBlock> poses;
  for (const auto& T : s.T_cam_target) poses.push_back(estimation::PoseBlock::FromPose(T));

  ceres::Problem problem;
  using Residual = estimation::TargetPointReprojection<BrownConrady>;
  for (size_t v = 0; v < views.size(); ++v)
    for (size_t i = 0; i < views[v]->object_points.size(); ++i) {
      auto* f = new Residual{views[v]->object_points[i], views[v]->image_points[i], 1.0, o.fix_aspect_ratio, 1.0};
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<Residual, 2, BrownConrady::kNumParams, 7>(f), NewLoss(o),
                               intr.data(), poses[v].data());
    }
  for (auto& p : poses) problem.SetManifold(p.data(), new estimation::PoseManifold());
  if (!fixed.empty()) problem.SetManifold(intr.data(), new ceres::SubsetManifold(BrownConrady::kNumParams, fixed));

  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_SCHUR;  // intrinsics x board poses: Schur on the poses
  so.max_num_iterations = 100;
  so.function_tolerance = 1e-12;
  so.gradient_tolerance = 1e-12;
  so.parameter_tolerance = 1e-12;
  so.num_threads = 1;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  if (!summary.IsSolutionUsable())
    throw NumericalError(kSource, "the Ceres solve failed: " + summary.message);
  s.iterations = int(summary.iterations.size());
  if (o.fix_aspect_ratio) intr[BrownConrady::kFy] = intr[BrownConrady::kFx];
  s.camera.params = intr;
  double total_sq = 0;
  size_t total_n = 0;
  s.view_rms_px.clear();
  for (size_t v = 0; v < views.size(); ++v) {
    s.T_cam_target[v] = poses[v].ToPose();
    const double rms = ViewRms(s.camera, s.T_cam_target[v], *views[v]);
    if (!std::isfinite(rms)) throw NumericalError(kSource, "view '" + views[v]->name + "': a corner is behind the camera after the solve");
    s.view_rms_px.push_back(rms);
    total_sq += rms * rms * double(views[v]->object_points.size());
    total_n += views[v]->object_points.size();
  }
  s.rms = std::sqrt(total_sq / double(total_n));
  // One covariance computation: jointly with the board poses, in the tangent spaces; mapped to
  // the intrinsics' 9 ambient parameters (the subset manifold's Plus Jacobian) and to rotation
  // vectors (Ceres's quaternion Plus rotates by twice the tangent: w = 2 delta). The
  // intrinsics' covariance is its top-left block.
  std::vector<const double*> blocks = {intr.data()};
  for (const auto& p : poses) blocks.push_back(p.data());
  estimation::CovarianceOptions co;
  co.tangent_space = true;
  s.covariance = estimation::EstimateCovariance(problem, blocks, co);
  if (s.covariance.ok) {
    const int k = problem.ParameterBlockTangentSize(intr.data()), n = int(poses.size());
    Eigen::MatrixXd T = Eigen::MatrixXd::Zero(BrownConrady::kNumParams + 6 * n, k + 6 * n);
    if (const ceres::Manifold* m = problem.GetManifold(intr.data())) {
      Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> J(BrownConrady::kNumParams, k);
      m->PlusJacobian(intr.data(), J.data());
      T.topLeftCorner(BrownConrady::kNumParams, k) = J;
    } else {
      T.topLeftCorner(BrownConrady::kNumParams, k).setIdentity();
    }
    for (int v = 0; v < n; ++v) {
      T.block(BrownConrady::kNumParams + 6 * v, k + 6 * v, 3, 3) = 2 * Eigen::Matrix3d::Identity();
      T.block(BrownConrady::kNumParams + 6 * v + 3, k + 6 * v + 3, 3, 3).setIdentity();
    }
    s.joint_covariance = T * s.covariance.matrix * T.transpose();
    s.covariance.matrix = s.joint_covariance.topLeftCorner(BrownConrady::kNumParams, BrownConrady::kNumParams);
  }
  if (o.fix_aspect_ratio) {  // fy = fx: fy's row and column are fx's
    for (Eigen::MatrixXd* C : {&s.covariance.matrix, &s.joint_covariance}) {
      if (C->size() == 0) continue;
      C->row(BrownConrady::kFy) = C->row(BrownConrady::kFx);
      C->col(BrownConrady::kFy) = C->col(BrownConrady::kFx);
    }
  }
  return s;
}

}  // namespace

bool IntrinsicsOptions::IsValid(std::string* why) const {
  std::ostringstream os;
  std::string inner;
  if (min_views < 3) os << "min_views = " << min_views << " must be >= 3";
  else if (coverage_cols < 1 || coverage_rows < 1)
    os << "coverage grid " << coverage_cols << "x" << coverage_rows << " must be >= 1x1";
  else if (!(k3_significance_sd > 0)) os << "k3_significance_sd = " << k3_significance_sd << " must be > 0";
  else if (!(loss_scale_px > 0)) os << "loss_scale_px = " << loss_scale_px << " must be > 0";
  else if (!projection.IsValid(&inner)) os << "projection: " << inner;
  else if (!(projection_range_m > 0)) os << "projection_range_m = " << projection_range_m << " must be > 0 (inf: a direction)";
  else return true;
  if (why) *why = os.str();
  return false;
}

double CornerCoverage(const std::vector<std::vector<Eigen::Vector2d>>& points, int width,
                      int height, int cols, int rows) {
  std::vector<char> hit(size_t(cols) * rows, 0);
  for (const auto& view : points)
    for (const auto& p : view) {
      const int c = int(std::floor((p.x() + 0.5) / width * cols));
      const int r = int(std::floor((p.y() + 0.5) / height * rows));
      if (c >= 0 && c < cols && r >= 0 && r < rows) hit[size_t(r) * cols + c] = 1;
    }
  return double(std::count(hit.begin(), hit.end(), 1)) / double(hit.size());
}

IntrinsicsSummary CalibrateIntrinsics(const std::vector<CalibrationView>& views, int width,
                                      int height, const IntrinsicsOptions& options) {
  std::string why;
  PANOPTES_CHECK_MSG(options.IsValid(&why), why);
  PANOPTES_INPUT_CHECK(width > 0 && height > 0, kSource,
                       "image size " << width << "x" << height << " must be positive");
  std::vector<const CalibrationView*> usable;
  for (const auto& v : views) {
    PANOPTES_INPUT_CHECK(v.object_points.size() == v.image_points.size(), kSource,
                         "view '" << v.name << "' has " << v.object_points.size()
                                  << " object points but " << v.image_points.size()
                                  << " image points");
    if (v.image_points.size() >= 4) usable.push_back(&v);
  }
  PANOPTES_INPUT_CHECK(int(usable.size()) >= options.min_views, kSource,
                       "only " << usable.size() << " usable view(s) of " << views.size()
                               << "; at least " << options.min_views
                               << " views of the target at different poses are needed");
  bool same_layout = true;
  for (const auto* v : usable) same_layout &= v->image_points.size() == usable[0]->image_points.size();
  if (same_layout) {
    PANOPTES_INPUT_CHECK(MaxDisplacementFromFirst(usable) > 1.0, kSource,
                         "all " << usable.size()
                                << " views show the target at one pose (corners move < 1 px); "
                                   "move or tilt the target between views");
  }

  std::vector<bool> rejected(views.size(), false);
  bool fix_k3 = options.fix_k3;
  Solution s = Solve(usable, width, height, options, fix_k3);
  if (options.outlier_view_factor > 0 && usable.size() > size_t(options.min_views)) {
    const std::vector<double>& errs = s.view_rms_px;
    const double limit = options.outlier_view_factor * Median(errs);
    std::vector<const CalibrationView*> kept;
    for (size_t i = 0; i < usable.size(); ++i) {
      if (errs[i] > limit) rejected[usable[i] - views.data()] = true;
      else kept.push_back(usable[i]);
    }
    if (kept.size() < usable.size() && int(kept.size()) >= options.min_views) {
      usable = kept;
      s = Solve(usable, width, height, options, fix_k3);
    } else {
      std::fill(rejected.begin(), rejected.end(), false);
    }
  }

  IntrinsicsSummary out;
  // k3 determined by the views? A Wald test on the covariance (|k3| / sd(k3)).
  using camera::BrownConrady;
  if (!fix_k3 && s.covariance.ok) {
    const double k3 = s.camera.params[BrownConrady::kK3];
    const double sd = std::sqrt(s.covariance.matrix(BrownConrady::kK3, BrownConrady::kK3));
    if (std::abs(k3) < options.k3_significance_sd * sd) {
      std::ostringstream os;
      os << "k3 = " << k3 << " +- " << sd << " is not determined by the views (within " << options.k3_significance_sd
         << " sd of 0; its uncertainty inflates the projection error at the frame corners): ";
      if (options.auto_fix_k3) {
        os << "refitted with k3 = 0";
        fix_k3 = true;
        out.k3_fixed_by_selection = true;
        s = Solve(usable, width, height, options, fix_k3);
      } else {
        os << "fix it (--fix-k3) or add views with the board in the frame corners";
      }
      out.warnings.push_back(os.str());
    }
  }

  out.camera = s.camera;
  out.rms_px = s.rms;
  out.initial_rms_px = s.initial_rms;
  out.solver_iterations = s.iterations;
  out.covariance_ok = s.covariance.ok;
  if (s.covariance.ok) {
    out.covariance = s.covariance.matrix;
    for (int i = 0; i < BrownConrady::kNumParams; ++i) out.stddev[size_t(i)] = std::sqrt(out.covariance(i, i));
    auto po = options.projection;
    po.frame = estimation::ProjectionUncertaintyOptions::Frame::kCamera;
    out.projection = estimation::ComputeProjectionUncertainty(out.camera, out.covariance, po);
    po.frame = estimation::ProjectionUncertaintyOptions::Frame::kRotationAligned;
    out.projection_aligned = estimation::ComputeProjectionUncertainty(out.camera, out.covariance, po);
    if (s.joint_covariance.size() > 0) {
      out.joint_covariance = s.joint_covariance;
      out.projection_board_frame = estimation::ComputeProjectionUncertaintyWithPoses(
          out.camera, s.joint_covariance, s.T_cam_target, options.projection_range_m, options.projection);
    }
  } else {
    out.covariance_message = s.covariance.message;
    out.stddev.fill(std::numeric_limits<double>::quiet_NaN());
    out.warnings.push_back("no uncertainty: " + s.covariance.message);
  }
  out.view_rejected = rejected;
  out.view_rms_px.assign(views.size(), 0.0);
  out.T_cam_target.assign(views.size(), geometry::Pose::Identity());
  std::vector<std::vector<Eigen::Vector2d>> used_points;
  for (size_t k = 0; k < usable.size(); ++k) {
    const size_t i = usable[k] - views.data();
    out.view_rms_px[i] = s.view_rms_px[k];
    out.T_cam_target[i] = s.T_cam_target[k];
    used_points.push_back(usable[k]->image_points);
  }
  // Rejected views: their pose and reprojection error under the final model, for the report.
  for (size_t i = 0; i < views.size(); ++i) {
    if (!rejected[i]) continue;
    try {
      out.T_cam_target[i] = RefineBoardPose(out.camera, views[i]).T;
      out.view_rms_px[i] = ViewRms(out.camera, out.T_cam_target[i], views[i]);
    } catch (const std::exception&) {  // a view too far off for its own pose: reported as NaN
      out.view_rms_px[i] = std::numeric_limits<double>::quiet_NaN();
    }
  }
  out.views_used = int(usable.size());
  out.views_rejected = int(std::count(rejected.begin(), rejected.end(), true));
  out.coverage = CornerCoverage(used_points, width, height, options.coverage_cols, options.coverage_rows);
  if (out.coverage < 0.5) {
    out.warnings.push_back("corners cover only " + std::to_string(int(out.coverage * 100)) +
                           " % of the frame: focal length, principal point and distortion are poorly "
                           "constrained (docs/method.md 1, Fig. 3)");
  }
  return out;
}

}  // namespace panoptes::calib
