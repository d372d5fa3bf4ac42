#include "core/calib/planar_target.h"

#include <cmath>
#include <sstream>

#include <Eigen/Geometry>
#include <Eigen/QR>
#include <Eigen/SVD>

#include <ceres/ceres.h>

#include "core/common/error.h"
#include "core/estimation/covariance.h"
#include "core/estimation/pose_block.h"
#include "core/estimation/residuals.h"
#include "core/estimation/solve.h"

namespace panoptes::calib {
namespace {

constexpr char kBoardPose[] = "board pose";

// Hartley's normalisation: centroid to the origin, mean distance sqrt(2).
Eigen::Matrix3d Normalisation(const std::vector<Eigen::Vector2d>& p) {
  Eigen::Vector2d c = Eigen::Vector2d::Zero();
  for (const auto& q : p) c += q;
  c /= double(p.size());
  double d = 0;
  for (const auto& q : p) d += (q - c).norm();
  d /= double(p.size());
  const double s = d > 0 ? std::sqrt(2.0) / d : 1.0;
  Eigen::Matrix3d N;
  N << s, 0, -s * c.x(), 0, s, -s * c.y(), 0, 0, 1;
  return N;
}

}  // namespace

Eigen::Matrix3d PlaneHomography(const std::vector<Eigen::Vector3d>& target, const std::vector<Eigen::Vector2d>& image,
                                const std::string& source) {
  PANOPTES_INPUT_CHECK(target.size() == image.size() && target.size() >= 4, source,
                       "a homography needs >= 4 corresponding points, got " << target.size() << " target and "
                                                                             << image.size() << " image points");
  std::vector<Eigen::Vector2d> xy;
  double extent = 0;
  for (const auto& p : target) {
    xy.push_back(p.head<2>());
    extent = std::max(extent, p.head<2>().cwiseAbs().maxCoeff());
  }
  for (const auto& p : target)
    PANOPTES_INPUT_CHECK(std::abs(p.z()) <= 1e-9 * std::max(1.0, extent), source,
                         "target point (" << p.x() << ", " << p.y() << ", " << p.z()
                                          << ") is off the plane z = 0 (a planar target is expected)");
  const Eigen::Matrix3d Na = Normalisation(xy), Nb = Normalisation(image);
  Eigen::MatrixXd A(2 * target.size(), 9);
  for (size_t i = 0; i < target.size(); ++i) {
    const Eigen::Vector3d a = Na * xy[i].homogeneous();
    const Eigen::Vector3d b = Nb * image[i].homogeneous();
    A.row(2 * i) << a.x(), a.y(), 1, 0, 0, 0, -b.x() * a.x(), -b.x() * a.y(), -b.x();
    A.row(2 * i + 1) << 0, 0, 0, a.x(), a.y(), 1, -b.y() * a.x(), -b.y() * a.y(), -b.y();
  }
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeFullV);
  const auto& sv = svd.singularValues();
  // A unique null vector: collinear points (or repeated ones) leave a second one.
  PANOPTES_INPUT_CHECK(sv(7) > 1e-9 * sv(0), source, "the " << target.size() << " points do not determine a homography (collinear or repeated)");
  Eigen::Matrix3d Hn;
  const Eigen::VectorXd h = svd.matrixV().col(8);
  Hn << h(0), h(1), h(2), h(3), h(4), h(5), h(6), h(7), h(8);
  const Eigen::Matrix3d H = Nb.inverse() * Hn * Na;
  return H / H.norm();
}

camera::CameraModel PinholeFromHomographies(const std::vector<Eigen::Matrix3d>& H, int width, int height, bool equal_focal,
                                            const std::string& source) {
  const double cx = 0.5 * (width - 1), cy = 0.5 * (height - 1), f0 = std::max(width, height);
  // Pixels to the centred, scaled frame: H' = S H = lambda diag(f/f0, f/f0, 1) [r1 r2 t]. With
  // a = (f0/fx)^2, b = (f0/fy)^2 the columns h1, h2 of H' satisfy (Zhang's r1.r2 = 0, |r1| = |r2|)
  //   a h1x h2x + b h1y h2y + h1z h2z = 0,   a (h1x^2 - h2x^2) + b (h1y^2 - h2y^2) + h1z^2 - h2z^2 = 0.
  Eigen::Matrix3d S;
  S << 1 / f0, 0, -cx / f0, 0, 1 / f0, -cy / f0, 0, 0, 1;
  Eigen::MatrixXd A(2 * H.size(), 2);
  Eigen::VectorXd rhs(2 * H.size());
  for (size_t i = 0; i < H.size(); ++i) {
    Eigen::Matrix3d Hs = S * H[i];
    Hs /= Hs.norm();
    const Eigen::Vector3d h1 = Hs.col(0), h2 = Hs.col(1);
    A.row(2 * i) << h1.x() * h2.x(), h1.y() * h2.y();
    rhs(2 * i) = -h1.z() * h2.z();
    A.row(2 * i + 1) << h1.x() * h1.x() - h2.x() * h2.x(), h1.y() * h1.y() - h2.y() * h2.y();
    rhs(2 * i + 1) = -(h1.z() * h1.z() - h2.z() * h2.z());
  }
  double a, b;
  if (equal_focal) {
    const Eigen::VectorXd c = A.rowwise().sum();
    a = b = c.squaredNorm() > 0 ? c.dot(rhs) / c.squaredNorm() : 0.0;
  } else {
    const auto qr = A.colPivHouseholderQr();
    const Eigen::Vector2d ab = qr.rank() == 2 ? Eigen::Vector2d(qr.solve(rhs)) : Eigen::Vector2d::Zero();
    a = ab.x();
    b = ab.y();
  }
  // Boards parallel to the image plane leave h1z = h2z = 0 and a, b unresolved (near 0).
  if (!(a > 1e-6 && b > 1e-6) || !std::isfinite(a) || !std::isfinite(b))
    throw NumericalError(source, "the views do not determine the focal length (boards parallel to the image plane?); tilt the target between views");
  return camera::CameraModel::FromPinhole(width, height, f0 / std::sqrt(a), f0 / std::sqrt(b), cx, cy, {0, 0, 0, 0, 0});
}

geometry::Pose PoseFromNormalisedHomography(const Eigen::Matrix3d& H) {
  const double scale = 2.0 / (H.col(0).norm() + H.col(1).norm());
  Eigen::Matrix3d M = scale * H;
  if (M(2, 2) < 0) M = -M;  // the board's origin in front of the camera
  Eigen::Matrix3d R;
  R.col(0) = M.col(0);
  R.col(1) = M.col(1);
  R.col(2) = M.col(0).cross(M.col(1));
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(R, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  D(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1 : 1;
  geometry::Pose T = geometry::Pose::Identity();
  T.linear() = svd.matrixU() * D * svd.matrixV().transpose();
  T.translation() = M.col(2);
  return T;
}

geometry::Pose InitialBoardPose(const camera::CameraModel& camera, const CalibrationView& v) {
  const std::string source = std::string(kBoardPose) + ": view '" + v.name + "'";
  std::vector<Eigen::Vector2d> xn;
  xn.reserve(v.image_points.size());
  for (const auto& uv : v.image_points) {
    Eigen::Vector3d ray;
    PANOPTES_INPUT_CHECK(camera.Unproject(uv, &ray), source,
                         "corner (" << uv.x() << ", " << uv.y() << ") is outside the camera model's domain");
    xn.push_back(ray.head<2>() / ray.z());
  }
  return PoseFromNormalisedHomography(PlaneHomography(v.object_points, xn, source));
}

estimation::PoseEstimate RefineBoardPose(const camera::CameraModel& cam, const CalibrationView& v) {
  using camera::BrownConrady;
  estimation::PoseBlock T = estimation::PoseBlock::FromPose(InitialBoardPose(cam, v));
  std::array<double, BrownConrady::kNumParams> intr = cam.params;
  ceres::Problem problem;
  using Res = estimation::TargetPointReprojection<BrownConrady>;
  for (size_t i = 0; i < v.object_points.size(); ++i)
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<Res, 2, BrownConrady::kNumParams, 7>(new Res{v.object_points[i], v.image_points[i]}),
                             nullptr, intr.data(), T.data());
  problem.SetParameterBlockConstant(intr.data());
  problem.SetManifold(T.data(), new estimation::PoseManifold());
  estimation::SolveOrThrow(problem, ceres::DENSE_QR, std::string(kBoardPose) + ": view '" + v.name + "'");
  estimation::PoseEstimate out;
  out.T = T.ToPose();
  estimation::CovarianceOptions co;
  co.tangent_space = true;
  const auto cov = estimation::EstimateCovariance(problem, {T.data()}, co);
  if (cov.ok) {
    out.covariance = estimation::PoseCovarianceFromCeresTangent(cov.matrix);
    out.covariance_ok = true;
  }
  return out;
}

}  // namespace panoptes::calib
