#include "core/imu/accel_calibration.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include <Eigen/Dense>
#include <ceres/ceres.h>

#include "core/common/error.h"
#include "core/estimation/covariance.h"
#include "core/imu/record_checks.h"

namespace panoptes::imu {
namespace {

constexpr char kSource[] = "calibration";

// Residual |K^-1 T^-1 (a - b)| - g0 of one static position. params: [b(3), k(3), t01, t02, t12].
struct GravityNormResidual {
  Eigen::Vector3d a;
  double g0;
  bool full;
  template <typename T>
  bool operator()(const T* const p, T* r) const {
    // Sensor model a = T K g + b  =>  g = K^-1 T^-1 (a - b).
    const T d0 = T(a.x()) - p[0], d1 = T(a.y()) - p[1], d2 = T(a.z()) - p[2];
    T e0 = d0, e1 = d1, e2 = d2;
    if (full) {  // back-substitution through unit upper-triangular T = [1 t01 t02; 0 1 t12; 0 0 1]
      e2 = d2;
      e1 = d1 - p[8] * e2;
      e0 = d0 - p[6] * e1 - p[7] * e2;
    }
    const T q0 = e0 / p[3], q1 = e1 / p[4], q2 = e2 / p[5];
    r[0] = ceres::sqrt(q0 * q0 + q1 * q1 + q2 * q2) - T(g0);
    return true;
  }
};


// Coverage of the sphere, judged in any unit and at any offset, about the first bias estimate
// (the centre of the readings' bounding box): each axis's half-extent must be a good part of the
// mean half-extent (the radius: scale factors differ by percent, not by 4 x), the readings must
// lie on a sphere about the centre, and their directions must not lie on one great circle
// (smallest eigenvalue of their second-moment matrix: 1/3 over the sphere or for the 6 faces of
// a jig, 0 on a circle). Otherwise scale and bias are not separable.
void CheckSpansSphere(const std::vector<StaticPosition>& positions, const Eigen::Vector3d& lo,
                      const Eigen::Vector3d& hi) {
  const Eigen::Vector3d mid = 0.5 * (lo + hi), half = 0.5 * (hi - lo);
  const double radius = half.mean();
  PANOPTES_INPUT_CHECK(radius > 0, kSource, "all positions give the same reading: they do not span the sphere");
  for (int i = 0; i < 3; ++i)
    PANOPTES_INPUT_CHECK(half[i] > 0.25 * radius, kSource,
                         "axis " << "xyz"[i] << " changes by only " << 2 * half[i] << " over the positions, against "
                                 << 2 * radius << " on average (bias estimate " << mid[i]
                                 << "): the positions do not span the sphere");
  Eigen::Matrix3d M = Eigen::Matrix3d::Zero();
  double sum = 0, sum_sq = 0;
  for (const auto& p : positions) {
    const Eigen::Vector3d u = (p.mean_reading - mid).cwiseQuotient(half);
    sum += u.norm();
    sum_sq += u.squaredNorm();
    M += u.normalized() * u.normalized().transpose();
  }
  const double n = double(positions.size());
  M /= n;
  // On a sphere every normalised reading has length ~1 (within percent); readings scattered
  // by noise about one position (the box's extent is noise) do not.
  const double mean_len = sum / n, std_len = std::sqrt(std::max(0.0, sum_sq / n - mean_len * mean_len));
  PANOPTES_INPUT_CHECK(std_len < 0.15 * mean_len, kSource,
                       "the readings do not lie on a sphere about the bias estimate (normalised radius "
                           << mean_len << " +- " << std_len << "): the positions do not span the sphere");
  const double smallest = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(M).eigenvalues()[0];
  PANOPTES_INPUT_CHECK(smallest > 0.05, kSource,
                       "the directions of the readings about the bias estimate lie near one plane (smallest "
                       "eigenvalue of their second moment "
                           << smallest << ", 1/3 over the whole sphere): the positions do not span the sphere");
}

}  // namespace

Eigen::Vector3d AccelCalibration::Apply(const Eigen::Vector3d& reading) const {
  const Eigen::Vector3d e = misalignment.triangularView<Eigen::UnitUpper>().solve(reading - bias);
  return e.cwiseQuotient(scale);
}

AccelCalibration AccelCalibration::Moved(const Eigen::Matrix<double, 9, 1>& d) const {
  AccelCalibration c = *this;
  c.bias += d.head<3>();
  c.scale += d.segment<3>(3);
  c.misalignment(0, 1) += d[6];
  c.misalignment(0, 2) += d[7];
  c.misalignment(1, 2) += d[8];
  return c;
}

AccelCalibration CalibrateAccelKnownPositions(const std::vector<StaticPosition>& positions) {
  const int N = int(positions.size());
  PANOPTES_INPUT_CHECK(N >= 2, kSource, "known-positions calibration needs >= 2 positions, got " << N);
  AccelCalibration c;
  c.positions = N;
  double sq = 0;
  for (int axis = 0; axis < 3; ++axis) {
    // Eq. (1) separates per axis: rows [g_axis,t 1] p = a_axis,t.
    Eigen::MatrixXd G(N, 2);
    Eigen::VectorXd a(N);
    for (int t = 0; t < N; ++t) {
      G(t, 0) = positions[t].gravity[axis];
      G(t, 1) = 1.0;
      a[t] = positions[t].mean_reading[axis];
    }
    const Eigen::Matrix2d GtG = G.transpose() * G;
    PANOPTES_INPUT_CHECK(std::abs(GtG.determinant()) > 1e-9 * GtG.squaredNorm(), kSource,
                         "axis " << "xyz"[axis] << " sees one gravity value in every position: scale and bias "
                                 << "cannot be separated (turn that axis up and down)");
    const Eigen::Matrix2d GtG_inv = GtG.inverse();
    const Eigen::Vector2d p = GtG_inv * G.transpose() * a;  // eq. (2)
    const Eigen::VectorXd r = a - G * p;
    const int dof = std::max(1, N - 2);
    const double s2 = r.squaredNorm() / dof;
    c.scale[axis] = p[0];
    c.bias[axis] = p[1];
    c.scale_std[axis] = std::sqrt(s2 * GtG_inv(0, 0));
    c.bias_std[axis] = std::sqrt(s2 * GtG_inv(1, 1));
    c.covariance(axis, axis) = s2 * GtG_inv(1, 1);
    c.covariance(axis + 3, axis + 3) = s2 * GtG_inv(0, 0);
    c.covariance(axis, axis + 3) = c.covariance(axis + 3, axis) = s2 * GtG_inv(0, 1);
    sq += r.squaredNorm();
  }
  c.residual_rms = std::sqrt(sq / (3.0 * N));
  return c;
}

AccelCalibration CalibrateAccelArbitrary(const std::vector<StaticPosition>& positions, double g0, AccelModel model) {
  const bool full = model == AccelModel::kFull;
  const int n_params = full ? 9 : 6;
  const int N = int(positions.size());
  PANOPTES_INPUT_CHECK(N >= n_params + 3, kSource,
                       "the |g| = g0 fit of the " << (full ? "full" : "diagonal") << " model needs >= " << n_params + 3
                                                  << " static positions, got " << N);
  PANOPTES_INPUT_CHECK(g0 > 0, kSource, "gravity " << g0 << " must be > 0");
  // Initial guess: bias = centre of the readings' bounding box, scale = half its extent / g0.
  Eigen::Vector3d lo = positions[0].mean_reading, hi = lo;
  for (const auto& p : positions) {
    lo = lo.cwiseMin(p.mean_reading);
    hi = hi.cwiseMax(p.mean_reading);
  }
  CheckSpansSphere(positions, lo, hi);
  double p[9] = {0.5 * (lo.x() + hi.x()), 0.5 * (lo.y() + hi.y()), 0.5 * (lo.z() + hi.z()),
                 0.5 * (hi.x() - lo.x()) / g0, 0.5 * (hi.y() - lo.y()) / g0, 0.5 * (hi.z() - lo.z()) / g0, 0, 0, 0};
  ceres::Problem problem;
  for (const auto& pos : positions)
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<GravityNormResidual, 1, 9>(
                                 new GravityNormResidual{pos.mean_reading, g0, full}),
                             nullptr, p);
  if (!full) problem.SetManifold(p, new ceres::SubsetManifold(9, {6, 7, 8}));
  ceres::Solver::Options so;
  so.max_num_iterations = 200;
  so.function_tolerance = 1e-15;
  so.gradient_tolerance = 1e-15;
  so.parameter_tolerance = 1e-15;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  if (!summary.IsSolutionUsable()) throw NumericalError(kSource, "the |g| fit failed: " + summary.message);

  AccelCalibration c;
  c.positions = N;
  c.bias = Eigen::Vector3d(p[0], p[1], p[2]);
  c.scale = Eigen::Vector3d(p[3], p[4], p[5]);
  c.misalignment << 1, p[6], p[7], 0, 1, p[8], 0, 0, 1;
  c.residual_rms = std::sqrt(2.0 * summary.final_cost / N);
  // The covariance, scaled by the residual variance of the fit (N - free parameters dof).
  const auto cov = estimation::EstimateCovariance(problem, {p}, estimation::CovarianceOptions{});
  if (cov.ok) {
    c.covariance = cov.matrix;
    for (int i = 0; i < 3; ++i) {
      c.bias_std[i] = std::sqrt(cov.matrix(i, i));
      c.scale_std[i] = std::sqrt(cov.matrix(i + 3, i + 3));
    }
  } else {
    c.covariance_ok = false;
    c.covariance_message = cov.message;
    c.bias_std.setConstant(std::numeric_limits<double>::quiet_NaN());
    c.scale_std.setConstant(std::numeric_limits<double>::quiet_NaN());
  }
  return c;
}

std::vector<StaticPosition> DetectStaticIntervals(const std::vector<double>& t, const std::vector<Eigen::Vector3d>& a,
                                                  const StaticDetectorOptions& o) {
  CheckRecord(t, a);
  PANOPTES_INPUT_CHECK(t.back() - t.front() > o.init_s, "recording",
                       "record of " << t.back() - t.front() << " s is shorter than the initial static period " << o.init_s << " s");
  const double dt = (t.back() - t.front()) / double(t.size() - 1);
  const size_t w = std::max<size_t>(3, size_t(o.window_s / dt));
  const RestStatistics rest = StatisticsAtRest(t, a, o.init_s);
  const Eigen::Vector3d& mean = rest.mean;
  const Eigen::Vector3d var = rest.sigma.cwiseAbs2();
  const Eigen::Vector3d limit = var * o.threshold_factor * o.threshold_factor;
  // Sliding-window variance via prefix sums.
  std::vector<Eigen::Vector3d> S(t.size() + 1, Eigen::Vector3d::Zero()), Q(t.size() + 1, Eigen::Vector3d::Zero());
  for (size_t i = 0; i < t.size(); ++i) {
    const Eigen::Vector3d d = a[i] - mean;  // centred for precision
    S[i + 1] = S[i] + d;
    Q[i + 1] = Q[i] + d.cwiseAbs2();
  }
  std::vector<char> is_static(t.size(), 0);
  for (size_t i = 0; i + w <= t.size(); ++i) {
    const Eigen::Vector3d m = (S[i + w] - S[i]) / double(w);
    const Eigen::Vector3d v = ((Q[i + w] - Q[i]) / double(w) - m.cwiseAbs2()) * (double(w) / (w - 1));
    if ((v.array() <= limit.array()).all())
      for (size_t j = i; j < i + w; ++j) is_static[j] = 1;
  }
  std::vector<StaticPosition> out;
  for (size_t i = 0; i < t.size();) {
    if (!is_static[i]) { ++i; continue; }
    size_t j = i;
    while (j < t.size() && is_static[j]) ++j;
    const size_t next = j;
    size_t b = i;
    while (b < j && t[b] < t[i] + o.trim_s) ++b;
    while (j > b && t[j - 1] > t[next - 1] - o.trim_s) --j;
    if (j > b && t[j - 1] - t[b] >= o.min_interval_s) {
      StaticPosition p;
      p.t0_s = t[b];
      p.t1_s = t[j - 1];
      p.samples = int(j - b);
      p.mean_reading = (S[j] - S[b]) / double(j - b) + mean;
      p.gravity.setZero();
      out.push_back(p);
    }
    i = next;
  }
  return out;
}

void AssignAxisAlignedGravity(std::vector<StaticPosition>* positions, double g0) {
  PANOPTES_INPUT_CHECK(!positions->empty(), kSource, "no static positions");
  // Per-axis midpoint of the readings estimates the bias well enough to read the signs.
  Eigen::Vector3d lo = (*positions)[0].mean_reading, hi = lo;
  for (const auto& p : *positions) {
    lo = lo.cwiseMin(p.mean_reading);
    hi = hi.cwiseMax(p.mean_reading);
  }
  const Eigen::Vector3d mid = 0.5 * (lo + hi), half = (0.5 * (hi - lo)).cwiseMax(1e-300);
  for (auto& p : *positions) {
    const Eigen::Vector3d u = (p.mean_reading - mid).cwiseQuotient(half);
    int k;
    const double big = u.cwiseAbs().maxCoeff(&k);
    double second = 0;
    for (int i = 0; i < 3; ++i) if (i != k) second = std::max(second, std::abs(u[i]));
    PANOPTES_INPUT_CHECK(big > 2 * second, kSource,
                         "static interval at " << p.t0_s << "-" << p.t1_s << " s has no axis aligned with gravity "
                                               << "(known-positions mode needs a jig with axis-aligned faces)");
    p.gravity.setZero();
    p.gravity[k] = u[k] > 0 ? g0 : -g0;
  }
}

bool StaticDetectorOptions::IsValid(std::string* why) const {
  std::ostringstream os;
  if (!(init_s > 0)) os << "initial static period " << init_s << " s must be > 0";
  else if (!(threshold_factor > 1)) os << "threshold factor " << threshold_factor << " must be > 1";
  else if (!(window_s > 0)) os << "window " << window_s << " s must be > 0";
  else if (!(trim_s >= 0)) os << "trim " << trim_s << " s must be >= 0";
  else if (!(min_interval_s > 0)) os << "shortest static interval " << min_interval_s << " s must be > 0";
  else return true;
  if (why) *why = os.str();
  return false;
}

bool AccelRecordOptions::IsValid(std::string* why) const {
  std::string inner;
  std::ostringstream os;
  if (!(gravity > 0)) os << "gravity " << gravity << " must be > 0";
  else if (method == AccelMethod::kKnownPositions && model != AccelModel::kDiagonal)
    os << "the known-positions method (eq. 1-2) has the diagonal model only";
  else if (!detector.IsValid(&inner)) os << "static detector: " << inner;
  else return true;
  if (why) *why = os.str();
  return false;
}

AccelRecordSummary CalibrateAccelFromRecord(const std::vector<double>& t, const std::vector<Eigen::Vector3d>& a,
                                            const AccelRecordOptions& o) {
  std::string why;
  PANOPTES_CHECK_MSG(o.IsValid(&why), why);
  AccelRecordSummary s;
  s.positions = DetectStaticIntervals(t, a, o.detector);
  if (o.method == AccelMethod::kKnownPositions) {
    AssignAxisAlignedGravity(&s.positions, o.gravity);
    s.calibration = CalibrateAccelKnownPositions(s.positions);
  } else {
    s.calibration = CalibrateAccelArbitrary(s.positions, o.gravity, o.model);
  }
  return s;
}

}  // namespace panoptes::imu
