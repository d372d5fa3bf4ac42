#include "core/estimation/projection_uncertainty.h"

#include <cmath>
#include <limits>
#include <sstream>

#include <Eigen/Eigenvalues>
#include <ceres/ceres.h>
#include <ceres/jet.h>
#include <ceres/rotation.h>

#include "core/common/error.h"

namespace panoptes::estimation {

bool ProjectionUncertaintyOptions::IsValid(std::string* why) const {
  if (cols >= 2 && rows >= 2 && cols <= 4096 && rows <= 4096) return true;
  if (why) {
    std::ostringstream os;
    os << "grid " << cols << "x" << rows << " must be between 2x2 and 4096x4096";
    *why = os.str();
  }
  return false;
}

double ProjectionStdPx(const camera::CameraModel& model, const IntrinsicsCovariance& cov, const Eigen::Vector3d& ray) {
  constexpr int N = camera::BrownConrady::kNumParams;
  using Jet = ceres::Jet<double, N>;
  Jet params[N];
  for (int i = 0; i < N; ++i) params[i] = Jet(model.params[size_t(i)], i);
  const Jet p[3] = {Jet(ray.x()), Jet(ray.y()), Jet(ray.z())};
  Jet q[2];
  if (!model.InDomain(ray) || !camera::BrownConrady::Project(params, p, q)) return std::numeric_limits<double>::quiet_NaN();
  Eigen::Matrix<double, 2, N> J;
  J.row(0) = q[0].v.transpose();
  J.row(1) = q[1].v.transpose();
  const Eigen::Matrix2d V = J * cov * J.transpose();
  return std::sqrt(std::max(0.0, Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(V, Eigen::EigenvaluesOnly).eigenvalues()[1]));
}

namespace {

constexpr int kN = camera::BrownConrady::kNumParams;

// Projection of R(w) ray through `params`, any scalar (w: angle-axis).
template <typename T>
bool ProjectRotated(const T* params, const T* w, const Eigen::Vector3d& ray, T* q) {
  const T r[3] = {T(ray.x()), T(ray.y()), T(ray.z())};
  T p[3];
  ceres::AngleAxisRotatePoint(w, r, p);
  return camera::BrownConrady::Project(params, p, q);
}

// d q / d params (2 x 9) and d q / d w (2 x 3) at w = 0.
bool ProjectionJacobians(const camera::CameraModel& model, const Eigen::Vector3d& ray, Eigen::Matrix<double, 2, kN>* Jp,
                         Eigen::Matrix<double, 2, 3>* Jw) {
  using Jet = ceres::Jet<double, kN + 3>;
  Jet params[kN], w[3];
  for (int i = 0; i < kN; ++i) params[i] = Jet(model.params[size_t(i)], i);
  for (int i = 0; i < 3; ++i) w[i] = Jet(0.0, kN + i);
  Jet q[2];
  if (!model.InDomain(ray) || !ProjectRotated(params, w, ray, q)) return false;
  for (int r = 0; r < 2; ++r) {
    Jp->row(r) = q[r].v.head<kN>().transpose();
    Jw->row(r) = q[r].v.tail<3>().transpose();
  }
  return true;
}

// Residual of one grid pixel under a rotation of the truth's ray.
struct AlignedResidual {
  const camera::CameraModel* est;
  Eigen::Vector3d ray;
  Eigen::Vector2d u;
  template <typename T>
  bool operator()(const T* w, T* r) const {
    T params[kN];
    for (int i = 0; i < kN; ++i) params[i] = T(est->params[size_t(i)]);
    T q[2];
    if (!ProjectRotated(params, w, ray, q)) return false;
    r[0] = q[0] - T(u.x());
    r[1] = q[1] - T(u.y());
    return true;
  }
};

Eigen::Vector2d GridPixel(const camera::CameraModel& m, int c, int r, int cols, int rows) {
  return {c * (m.width - 1.0) / (cols - 1), r * (m.height - 1.0) / (rows - 1)};
}

}  // namespace

AlignedModelError RotationAlignedModelError(const camera::CameraModel& truth, const camera::CameraModel& est, int cols,
                                            int rows) {
  PANOPTES_CHECK(cols >= 2 && rows >= 2);
  AlignedModelError out;
  std::vector<Eigen::Vector3d> rays;
  std::vector<char> ok;
  ceres::Problem problem;
  double w[3] = {0, 0, 0};
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) {
      const Eigen::Vector2d u = GridPixel(truth, c, r, cols, rows);
      out.at.push_back(u);
      Eigen::Vector3d ray;
      Eigen::Vector2d v;
      const bool good = truth.Unproject(u, &ray) && est.Project(ray, &v);
      rays.push_back(ray);
      ok.push_back(good);
      if (!good) {
        ++out.failures;
        continue;
      }
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<AlignedResidual, 2, 3>(new AlignedResidual{&est, ray, u}),
                               nullptr, w);
    }
  if (problem.NumResidualBlocks() > 0) {
    ceres::Solver::Options so;
    so.linear_solver_type = ceres::DENSE_QR;
    ceres::Solver::Summary summary;
    ceres::Solve(so, &problem, &summary);
  }
  out.rotation = Eigen::Vector3d(w[0], w[1], w[2]);
  double sq = 0;
  int n = 0;
  for (size_t i = 0; i < rays.size(); ++i) {
    Eigen::Vector2d e(std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN());
    double params[kN];
    for (int k = 0; k < kN; ++k) params[k] = est.params[size_t(k)];
    double q[2];
    if (ok[i] && ProjectRotated(params, w, rays[i], q)) {
      e = Eigen::Vector2d(q[0], q[1]) - out.at[i];
      out.max_px = std::max(out.max_px, e.norm());
      sq += e.squaredNorm();
      ++n;
    }
    out.error_px.push_back(e);
  }
  out.rms_px = n ? std::sqrt(sq / n) : std::numeric_limits<double>::quiet_NaN();
  return out;
}

ProjectionUncertainty ComputeProjectionUncertainty(const camera::CameraModel& model, const IntrinsicsCovariance& cov,
                                                   const ProjectionUncertaintyOptions& o) {
  std::string why;
  PANOPTES_CHECK_MSG(o.IsValid(&why), why);
  ProjectionUncertainty out;
  out.cols = o.cols;
  out.rows = o.rows;
  // Stack every grid point's Jacobians; for the aligned frame, remove what a rotation absorbs:
  // the error field J dp less its least-squares rotation K w, i.e. P J with
  // P = I - K (K^T K)^-1 K^T over the valid grid points.
  const int n = o.cols * o.rows;
  Eigen::MatrixXd A(2 * n, kN), B(2 * n, 3);
  std::vector<char> valid(size_t(n), 0);
  for (int r = 0; r < o.rows; ++r)
    for (int c = 0; c < o.cols; ++c) {
      const int i = r * o.cols + c;
      const Eigen::Vector2d u = GridPixel(model, c, r, o.cols, o.rows);
      out.at.push_back(u);
      Eigen::Vector3d ray;
      Eigen::Matrix<double, 2, kN> Jp;
      Eigen::Matrix<double, 2, 3> Jw;
      if (model.Unproject(u, &ray) && ProjectionJacobians(model, ray, &Jp, &Jw)) {
        valid[size_t(i)] = 1;
        A.middleRows(2 * i, 2) = Jp;
        B.middleRows(2 * i, 2) = Jw;
      } else {
        A.middleRows(2 * i, 2).setZero();
        B.middleRows(2 * i, 2).setZero();
      }
    }
  if (o.frame == ProjectionUncertaintyOptions::Frame::kRotationAligned)
    A -= B * (B.transpose() * B).ldlt().solve(B.transpose() * A);
  double sq = 0;
  int count = 0;
  for (int i = 0; i < n; ++i) {
    double s = std::numeric_limits<double>::quiet_NaN();
    if (valid[size_t(i)]) {
      const Eigen::Matrix<double, 2, kN> J = A.middleRows(2 * i, 2);
      const Eigen::Matrix2d V = J * cov * J.transpose();
      s = std::sqrt(std::max(0.0, Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(V, Eigen::EigenvaluesOnly).eigenvalues()[1]));
      out.max_px = std::max(out.max_px, s);
      sq += s * s;
      ++count;
    } else {
      ++out.invalid;
    }
    out.std_px.push_back(s);
  }
  out.rms_px = count ? std::sqrt(sq / count) : std::numeric_limits<double>::quiet_NaN();
  return out;
}

ProjectionUncertainty ComputeProjectionUncertaintyWithPoses(const camera::CameraModel& model,
                                                            const Eigen::MatrixXd& joint_cov,
                                                            const std::vector<geometry::Pose>& T_cam_board,
                                                            double range_m, const ProjectionUncertaintyOptions& o) {
  std::string why;
  PANOPTES_CHECK_MSG(o.IsValid(&why), why);
  const int n_boards = int(T_cam_board.size());
  PANOPTES_CHECK(n_boards > 0 && joint_cov.rows() == kN + 6 * n_boards && joint_cov.cols() == joint_cov.rows());
  PANOPTES_CHECK(range_m > 0);
  const bool infinite = !std::isfinite(range_m);
  ProjectionUncertainty out;
  out.cols = o.cols;
  out.rows = o.rows;
  double sq = 0;
  int count = 0;
  using Jet = ceres::Jet<double, kN + 3>;
  Eigen::MatrixXd A(2, kN + 6 * n_boards);
  for (int r = 0; r < o.rows; ++r)
    for (int c = 0; c < o.cols; ++c) {
      const Eigen::Vector2d u = GridPixel(model, c, r, o.cols, o.rows);
      out.at.push_back(u);
      Eigen::Vector3d ray;
      double s = std::numeric_limits<double>::quiet_NaN();
      if (model.Unproject(u, &ray)) {
        // The point: a direction at infinity (the projection depends on it alone), else range x ray.
        const Eigen::Vector3d p = infinite ? ray : Eigen::Vector3d(range_m * ray);
        Jet params[kN], pj[3];
        for (int i = 0; i < kN; ++i) params[i] = Jet(model.params[size_t(i)], i);
        for (int i = 0; i < 3; ++i) pj[i] = Jet(p[i], kN + i);
        Jet q[2];
        if (camera::BrownConrady::Project(params, pj, q)) {
          Eigen::Matrix<double, 2, 3> Jp;
          for (int k = 0; k < 2; ++k) {
            A.block(k, 0, 1, kN) = q[k].v.head<kN>().transpose();
            Jp.row(k) = q[k].v.tail<3>().transpose();
          }
          for (int b = 0; b < n_boards; ++b) {
            // d p = w x (p - t_b) + tau (scaled 1/N): at infinity p is the direction and the
            // translation terms vanish against the infinite range.
            const Eigen::Vector3d lever = infinite ? p : Eigen::Vector3d(p - T_cam_board[size_t(b)].translation());
            Eigen::Matrix3d skew;
            skew << 0, -lever.z(), lever.y(), lever.z(), 0, -lever.x(), -lever.y(), lever.x(), 0;
            A.block(0, kN + 6 * b, 2, 3) = -Jp * skew / n_boards;
            A.block(0, kN + 6 * b + 3, 2, 3) = infinite ? Eigen::Matrix<double, 2, 3>::Zero().eval() : Eigen::Matrix<double, 2, 3>(Jp / n_boards);
          }
          const Eigen::Matrix2d V = A * joint_cov * A.transpose();
          s = std::sqrt(std::max(0.0, Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(V, Eigen::EigenvaluesOnly).eigenvalues()[1]));
        }
      }
      out.std_px.push_back(s);
      if (!std::isfinite(s)) {
        ++out.invalid;
        continue;
      }
      out.max_px = std::max(out.max_px, s);
      sq += s * s;
      ++count;
    }
  out.rms_px = count ? std::sqrt(sq / count) : std::numeric_limits<double>::quiet_NaN();
  return out;
}

}  // namespace panoptes::estimation
