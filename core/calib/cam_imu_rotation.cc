#include "core/calib/cam_imu_rotation.h"

#include <cmath>
#include <sstream>

#include <Eigen/Dense>
#include <Eigen/Eigenvalues>

#include "core/common/error.h"
#include "core/geometry/pose.h"
#include "core/common/units.h"

namespace panoptes::calib {
namespace {

constexpr char kSource[] = "camera-imu";

Eigen::Vector4d Wxyz(const Eigen::Quaterniond& q) { return {q.w(), q.x(), q.y(), q.z()}; }
Eigen::Quaterniond FromWxyz(const Eigen::Vector4d& v) { return Eigen::Quaterniond(v[0], v[1], v[2], v[3]); }

void CheckUnit(const Eigen::Quaterniond& q, const char* name, size_t n) {
  PANOPTES_INPUT_CHECK(q.coeffs().allFinite() && std::abs(q.norm() - 1) < 1e-6, kSource,
                       "position " << n << ": " << name << " is not a unit quaternion (|q| = " << q.norm() << ")");
}

// Scatter of the per-position estimates about q: rotation vectors of q^-1 q_n (degrees).
CamImuRotationEstimate Score(const Eigen::Quaterniond& q, const std::vector<Eigen::Quaterniond>& qs) {
  CamImuRotationEstimate e;
  e.q_cam_imu = q;
  Eigen::Vector3d sq = Eigen::Vector3d::Zero();
  double total = 0;
  for (const auto& qn : qs) {
    const Eigen::AngleAxisd d(q.conjugate() * qn);
    double angle = d.angle();
    if (angle > M_PI) angle -= 2 * M_PI;  // the shorter way round
    const Eigen::Vector3d w = angle * d.axis() / kDeg;
    sq += w.cwiseAbs2();
    total += w.squaredNorm();
  }
  const double M = double(qs.size());
  e.residual_rms_deg = std::sqrt(total / M);
  if (qs.size() > 1) e.std_deg = e.scatter_std_deg = (sq / (M * (M - 1))).cwiseSqrt();
  return e;
}

}  // namespace

void AddLevellingUncertainty(CamImuRotationSummary* s,
                             const std::function<std::vector<CamImuObservation>(const Eigen::VectorXd&)>& observe,
                             const Eigen::MatrixXd& covariance) {
  // Rotation vector of b about a, in a's frame (degrees), the shorter way round.
  auto rotvec = [](const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
    Eigen::Quaterniond d = a.conjugate() * b;
    if (d.w() < 0) d.coeffs() = -d.coeffs();  // q and -q are one rotation
    const Eigen::AngleAxisd r(d);
    return Eigen::Vector3d(r.angle() * r.axis() / kDeg);
  };
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(0.5 * (covariance + covariance.transpose()));
  CamImuRotationEstimate* estimates[3] = {&s->paper, &s->sign_aligned, &s->optimal};
  Eigen::Matrix3d cov[3] = {Eigen::Matrix3d::Zero(), Eigen::Matrix3d::Zero(), Eigen::Matrix3d::Zero()};
  // What the calibration's error moves differently at each position also shows in the
  // positions' scatter: that part is taken out of the scatter, not counted twice.
  Eigen::Vector3d in_scatter = Eigen::Vector3d::Zero();
  const double M = double(s->per_position.size());
  for (int k = 0; k < int(eig.eigenvalues().size()); ++k) {
    const double lambda = eig.eigenvalues()[k];
    if (!(lambda > 0)) continue;
    const Eigen::VectorXd step = std::sqrt(lambda) * eig.eigenvectors().col(k);
    const auto plus = EstimateCamImuRotation(observe(step)), minus = EstimateCamImuRotation(observe(-step));
    const CamImuRotationEstimate* p[3] = {&plus.paper, &plus.sign_aligned, &plus.optimal};
    const CamImuRotationEstimate* m[3] = {&minus.paper, &minus.sign_aligned, &minus.optimal};
    for (int e = 0; e < 3; ++e) {
      const Eigen::Vector3d g = 0.5 * (rotvec(estimates[e]->q_cam_imu, p[e]->q_cam_imu) - rotvec(estimates[e]->q_cam_imu, m[e]->q_cam_imu));
      cov[e] += g * g.transpose();
    }
    if (M < 2) continue;
    std::vector<Eigen::Vector3d> d;
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (size_t n = 0; n < s->per_position.size(); ++n) {
      d.push_back(0.5 * (rotvec(s->per_position[n], plus.per_position[n]) - rotvec(s->per_position[n], minus.per_position[n])));
      mean += d.back() / M;
    }
    for (const auto& dn : d) in_scatter += (dn - mean).cwiseAbs2() / (M * (M - 1));
  }
  for (int e = 0; e < 3; ++e) {
    const Eigen::Vector3d scatter2 = (estimates[e]->scatter_std_deg.cwiseAbs2() - in_scatter).cwiseMax(0.0);
    estimates[e]->levelling_std_deg = cov[e].diagonal().cwiseSqrt();
    estimates[e]->std_deg = (scatter2 + cov[e].diagonal()).cwiseSqrt();
  }
}

Eigen::Matrix4d LeftMultiplicationMatrix(const Eigen::Quaterniond& q) {
  const double w = q.w(), x = q.x(), y = q.y(), z = q.z();
  Eigen::Matrix4d L;
  L << w, -x, -y, -z,  //
      x, w, -z, y,     //
      y, z, w, -x,     //
      z, -y, x, w;
  return L;
}

CamImuRotationSummary EstimateCamImuRotation(const std::vector<CamImuObservation>& obs) {
  PANOPTES_INPUT_CHECK(!obs.empty(), kSource, "no target positions");
  CamImuRotationSummary s;
  s.positions = int(obs.size());
  // Eq. (A.1)-(A.4) in our frames, stacked over the positions and solved by eq. (7).
  Eigen::MatrixXd Q(4 * obs.size(), 4);
  Eigen::VectorXd v(4 * obs.size());
  for (size_t n = 0; n < obs.size(); ++n) {
    CheckUnit(obs[n].q_cam_target, "q_cam_target", n);
    CheckUnit(obs[n].q_world_target, "q_world_target", n);
    CheckUnit(obs[n].q_world_imu, "q_world_imu", n);
    const Eigen::Quaterniond& q_world_imu = obs[n].q_world_imu;
    const Eigen::Quaterniond& q_cam_target = obs[n].q_cam_target;
    const Eigen::Quaterniond& q_world_target = obs[n].q_world_target;
    // q_world_imu = q_world_target q_target_cam q_cam_imu  =>  L(q_world_target q_target_cam) v = q_world_imu
    // (eq. A.2 with its Q of eq. 9), v = q_cam_imu.
    const Eigen::Quaterniond a = q_world_target * q_cam_target.conjugate();
    Q.middleRows(4 * n, 4) = LeftMultiplicationMatrix(a);
    v.segment(4 * n, 4) = Wxyz(q_world_imu);
    s.per_position.push_back(a.conjugate() * q_world_imu);
  }
  // The paper's eq. (7), literally; eq. (8) needs a unit quaternion, so it is normalised there.
  const Eigen::Vector4d paper = (Q.transpose() * Q).ldlt().solve(Q.transpose() * v);
  if (paper.norm() < 0.5) {
    std::ostringstream os;
    os << "the paper's least squares (eq. 7) averages quaternions of opposite signs: |v| = " << paper.norm()
       << " of 1, its rotation is meaningless";
    s.message = os.str();
  }
  s.paper = Score(FromWxyz(paper.norm() > 0 ? Eigen::Vector4d(paper.normalized()) : Eigen::Vector4d(1, 0, 0, 0)),
                  s.per_position);
  // Sign-aligned: every q_n into the hemisphere of the first.
  Eigen::Vector4d sum = Eigen::Vector4d::Zero();
  const Eigen::Vector4d ref = Wxyz(s.per_position[0]);
  for (const auto& q : s.per_position) {
    const Eigen::Vector4d w = Wxyz(q);
    sum += w.dot(ref) < 0 ? Eigen::Vector4d(-w) : w;
  }
  s.sign_aligned = Score(FromWxyz(sum.normalized()), s.per_position);
  // Optimal (Markley, Cheng, Crassidis, Oshman 2007): dominant eigenvector of sum q q^T.
  s.optimal = Score(geometry::AverageRotation(s.per_position), s.per_position);
  return s;
}

}  // namespace panoptes::calib
