#include "core/calib/lidar_camera.h"

#include <cmath>
#include <sstream>

#include <ceres/ceres.h>
#include <ceres/rotation.h>
#include <ceres/sphere_manifold.h>

#include "core/common/counter_rng.h"
#include "core/common/error.h"
#include "core/estimation/covariance.h"
#include "core/estimation/pose_block.h"
#include "core/estimation/solve.h"
#include "core/geometry/pose.h"
#include "core/common/units.h"

namespace panoptes::calib {
namespace {

constexpr char kSource[] = "lidar calibration";

// (n . (T_cam_lidar p) - h) / sigma; blocks: T_cam_lidar (PoseBlock), n (3, unit), h (1).
struct PointOnPlane {
  Eigen::Vector3d p;
  double sigma;
  template <typename T>
  bool operator()(const T* T_cam_lidar, const T* n, const T* h, T* r) const {
    const T pl[3] = {T(p.x()), T(p.y()), T(p.z())};
    T pc[3];
    estimation::TransformPoint(T_cam_lidar, pl, pc);
    r[0] = (n[0] * pc[0] + n[1] * pc[1] + n[2] * pc[2] - h[0]) / T(sigma);
    return true;
  }
};

// The camera's plane as a prior: L [b1 . (n - n0), b2 . (n - n0), h - h0], L^T L = C^-1.
struct PlanePrior {
  Eigen::Vector3d n0, b1, b2;
  double h0;
  Eigen::Matrix3d L;
  template <typename T>
  bool operator()(const T* n, const T* h, T* r) const {
    const T d[3] = {n[0] - T(n0.x()), n[1] - T(n0.y()), n[2] - T(n0.z())};
    const T e[3] = {T(b1.x()) * d[0] + T(b1.y()) * d[1] + T(b1.z()) * d[2],
                    T(b2.x()) * d[0] + T(b2.y()) * d[1] + T(b2.z()) * d[2], h[0] - T(h0)};
    for (int i = 0; i < 3; ++i) r[i] = T(L(i, 0)) * e[0] + T(L(i, 1)) * e[1] + T(L(i, 2)) * e[2];
    return true;
  }
};

// Least-squares plane of points: unit normal and offset (n . p = h).
std::pair<Eigen::Vector3d, double> FitPlane(const std::vector<Eigen::Vector3d>& pts) {
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (const auto& p : pts) c += p;
  c /= double(pts.size());
  Eigen::Matrix3d S = Eigen::Matrix3d::Zero();
  for (const auto& p : pts) S += (p - c) * (p - c).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(S);
  const Eigen::Vector3d n = es.eigenvectors().col(0);
  return {n, n.dot(c)};
}

}  // namespace

std::pair<Eigen::Vector3d, Eigen::Vector3d> PlaneTangentBasis(const Eigen::Vector3d& n) {
  const Eigen::Vector3d a = std::abs(n.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  const Eigen::Vector3d b1 = n.cross(a).normalized();
  return {b1, n.cross(b1)};
}

Eigen::Matrix3d PlaneCovariance(const estimation::PoseEstimate& T) {
  // n = R e_z, h = n . t; dn = w x n, so b . dn = w . (n x b); dh = w . (n x t) + n . tau.
  const Eigen::Vector3d n = T.T.linear().col(2), t = T.T.translation();
  const auto [b1, b2] = PlaneTangentBasis(n);
  Eigen::Matrix<double, 3, 6> J = Eigen::Matrix<double, 3, 6>::Zero();
  J.block<1, 3>(0, 0) = n.cross(b1).transpose();
  J.block<1, 3>(1, 0) = n.cross(b2).transpose();
  J.block<1, 3>(2, 0) = n.cross(t).transpose();
  J.block<1, 3>(2, 3) = n.transpose();
  return J * T.covariance * J.transpose();
}

bool LidarCameraOptions::IsValid(std::string* why) const {
  if (!(min_normal_spread_deg >= 0 && min_normal_spread_deg < 90)) {
    *why = "min_normal_spread_deg must be in [0, 90)";
    return false;
  }
  return true;
}

std::vector<Eigen::Vector3d> DominantPlanePoints(const std::vector<Eigen::Vector3d>& pts, double threshold, size_t min_inliers,
                                                 uint64_t seed) {
  if (pts.size() < std::max<size_t>(3, min_inliers)) return {};
  const CounterRng rng(seed, CounterRng::StreamId("ransac_plane"));
  size_t best = 0;
  Eigen::Vector3d best_n = Eigen::Vector3d::UnitZ();
  double best_h = 0;
  for (uint64_t it = 0; it < 200; ++it) {
    const auto pick = [&](int k) { return pts[std::min(pts.size() - 1, size_t(rng.Uniform(it, uint64_t(k)) * pts.size()))]; };
    const Eigen::Vector3d a = pick(0), b = pick(1), c = pick(2);
    Eigen::Vector3d n = (b - a).cross(c - a);
    if (n.norm() < 1e-9) continue;
    n.normalize();
    const double h = n.dot(a);
    size_t count = 0;
    for (const auto& p : pts) count += std::abs(n.dot(p) - h) < threshold;
    if (count > best) {
      best = count;
      best_n = n;
      best_h = h;
    }
  }
  if (best < min_inliers) return {};
  std::vector<Eigen::Vector3d> in;
  for (const auto& p : pts)
    if (std::abs(best_n.dot(p) - best_h) < threshold) in.push_back(p);
  const auto [n, h] = FitPlane(in);
  std::vector<Eigen::Vector3d> out;
  for (const auto& p : pts)
    if (std::abs(n.dot(p) - h) < threshold) out.push_back(p);
  return out.size() >= min_inliers ? out : std::vector<Eigen::Vector3d>{};
}

LidarCameraCalibration CalibrateLidarCamera(const std::vector<LidarPlaneView>& views, const LidarCameraOptions& o) {
  std::string why;
  PANOPTES_INPUT_CHECK(o.IsValid(&why), kSource, why);
  PANOPTES_INPUT_CHECK(views.size() >= 3, kSource, "needs >= 3 board views, got " << views.size());
  Eigen::MatrixXd N(views.size(), 3);
  for (size_t v = 0; v < views.size(); ++v) {
    PANOPTES_INPUT_CHECK(views[v].points_lidar.size() >= 10, kSource,
                         "view '" << views[v].name << "': " << views[v].points_lidar.size() << " lidar points on the board (>= 10 needed)");
    PANOPTES_INPUT_CHECK(views[v].point_sigma_m.empty() || views[v].point_sigma_m.size() == views[v].points_lidar.size(), kSource,
                         "view '" << views[v].name << "': one sigma per point");
    N.row(v) = views[v].normal_cam.transpose();
  }
  // Observability: the normals must span three directions.
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd_n(N);
  const double spread = std::asin(std::min(1.0, svd_n.singularValues()[2] / std::sqrt(double(views.size()))));
  PANOPTES_INPUT_CHECK(spread >= o.min_normal_spread_deg * kDeg, kSource,
                       "the board planes' normals do not span three directions (spread " << spread / kDeg << " deg, all parallel or "
                       "turned about one axis): the lidar's pose is not determined; tilt the board about both its axes");

  // Closed form: lidar planes, R from the normals (signs made to agree), t from the offsets.
  std::vector<std::pair<Eigen::Vector3d, double>> lidar_planes;
  Eigen::Matrix3d B = Eigen::Matrix3d::Zero();
  for (const auto& v : views) {
    auto [nl, hl] = FitPlane(v.points_lidar);
    // Orient both normals away from their sensor (h > 0).
    if (hl < 0) nl = -nl, hl = -hl;
    lidar_planes.push_back({nl, hl});
  }
  std::vector<Eigen::Vector3d> nc(views.size());
  std::vector<double> hc(views.size());
  for (size_t v = 0; v < views.size(); ++v) {
    nc[v] = views[v].normal_cam;
    hc[v] = views[v].offset_m;
    if (hc[v] < 0) nc[v] = -nc[v], hc[v] = -hc[v];
    B += nc[v] * lidar_planes[v].first.transpose();
  }
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(B, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  D(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1 : 1;
  const Eigen::Matrix3d R0 = svd.matrixU() * D * svd.matrixV().transpose();
  // n_c . t = h_c - h_l.
  Eigen::MatrixXd A(views.size(), 3);
  Eigen::VectorXd b(views.size());
  for (size_t v = 0; v < views.size(); ++v) {
    A.row(v) = nc[v].transpose();
    b[v] = hc[v] - lidar_planes[v].second;
  }
  geometry::Pose T0 = geometry::Pose::Identity();
  T0.linear() = R0;
  T0.translation() = A.colPivHouseholderQr().solve(b);

  estimation::PoseBlock T = estimation::PoseBlock::FromPose(T0);
  std::vector<Eigen::Vector3d> n(views.size());
  std::vector<double> h(views.size());
  ceres::Problem problem;
  LidarCameraCalibration out;
  out.views = int(views.size());
  for (size_t v = 0; v < views.size(); ++v) {
    n[v] = nc[v];
    h[v] = hc[v];
    const auto [b1, b2] = PlaneTangentBasis(views[v].normal_cam);
    // Flipping the plane's sign flips every component of [b . dn, dh]: the covariance holds.
    const Eigen::Matrix3d info = views[v].plane_covariance.inverse();
    const Eigen::Matrix3d L = info.llt().matrixU();
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<PlanePrior, 3, 3, 1>(new PlanePrior{nc[v], b1, b2, hc[v], L}),
                             nullptr, n[v].data(), &h[v]);
    for (size_t i = 0; i < views[v].points_lidar.size(); ++i) {
      const double sigma = views[v].point_sigma_m.empty() ? 0.01 : views[v].point_sigma_m[i];
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<PointOnPlane, 1, 7, 3, 1>(new PointOnPlane{views[v].points_lidar[i], sigma}),
                               nullptr, T.data(), n[v].data(), &h[v]);
      ++out.points;
    }
    problem.SetManifold(n[v].data(), new ceres::SphereManifold<3>());
  }
  problem.SetManifold(T.data(), new estimation::PoseManifold());
  estimation::SolveOrThrow(problem, ceres::DENSE_SCHUR, kSource);
  out.T_cam_lidar.T = T.ToPose();
  double sq = 0;
  for (size_t v = 0; v < views.size(); ++v)
    for (const auto& p : views[v].points_lidar) sq += std::pow(n[v].dot(out.T_cam_lidar.T * p) - h[v], 2);
  out.residual_rms_m = std::sqrt(sq / double(std::max(1, out.points)));
  estimation::CovarianceOptions co;
  co.tangent_space = true;
  // The point sigmas and the camera's plane covariance are the noise model: not rescaled.
  co.scale_by_residual_variance = false;
  const auto cov = estimation::EstimateCovariance(problem, {T.data()}, co);
  if (cov.ok) {
    out.T_cam_lidar.covariance = estimation::PoseCovarianceFromCeresTangent(cov.matrix);
    out.T_cam_lidar.covariance_ok = true;
  } else {
    out.covariance_message = cov.message;
  }
  return out;
}

}  // namespace panoptes::calib
