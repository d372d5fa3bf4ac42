#include "core/calib/rangefinder_calibration.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include <ceres/ceres.h>
#include <ceres/sphere_manifold.h>

#include "core/common/error.h"
#include "core/estimation/covariance.h"
#include "core/estimation/solve.h"
#include "core/common/units.h"

namespace panoptes::calib {
namespace {

constexpr char kSource[] = "rangefinder calibration";

// r = (n . (o + range d) - h) / sigma.
struct BeamOnPlane {
  Eigen::Vector3d n;
  double h, range, sigma;
  template <typename T>
  bool operator()(const T* o, const T* d, T* r) const {
    r[0] = (T(n.x()) * (o[0] + T(range) * d[0]) + T(n.y()) * (o[1] + T(range) * d[1]) +
            T(n.z()) * (o[2] + T(range) * d[2]) - T(h)) / T(sigma);
    return true;
  }
};

}  // namespace

bool RangefinderCalibrationOptions::IsValid(std::string* why) const {
  if (!(min_range_span_fraction >= 0) || !(min_normal_spread_deg >= 0)) {
    *why = "observability thresholds must be >= 0";
    return false;
  }
  return true;
}

RangefinderCalibration CalibrateRangefinder(const std::vector<BeamHit>& hits, const RangefinderCalibrationOptions& o) {
  std::string why;
  PANOPTES_INPUT_CHECK(o.IsValid(&why), kSource, why);
  PANOPTES_INPUT_CHECK(hits.size() >= 6, kSource, "needs >= 6 readings on the board, got " << hits.size());
  double rmin = 1e300, rmax = -1e300, rsum = 0;
  for (const auto& h : hits) {
    PANOPTES_INPUT_CHECK(std::isfinite(h.range_m) && h.range_m > 0, kSource, "view '" << h.name << "': range " << h.range_m << " m is not a positive number");
    PANOPTES_INPUT_CHECK(std::isfinite(h.sigma_m) && h.sigma_m > 0, kSource, "view '" << h.name << "': sigma " << h.sigma_m << " m is not a positive number");
    PANOPTES_INPUT_CHECK(std::abs(h.normal_cam.norm() - 1) < 1e-6 && std::isfinite(h.offset_m), kSource,
                         "view '" << h.name << "': the board plane is not a unit normal and a finite offset");
    rmin = std::min(rmin, h.range_m);
    rmax = std::max(rmax, h.range_m);
    rsum += h.range_m;
  }
  const double rmean = rsum / double(hits.size());
  PANOPTES_INPUT_CHECK(rmax - rmin >= o.min_range_span_fraction * rmean, kSource,
                       "every reading is at about one range (" << rmin << " to " << rmax << " m): the beam's origin is not "
                       "determined along it; place the board at ranges spanning >= " << 100 * o.min_range_span_fraction << " % of their mean");
  double spread = 0;
  for (const auto& a : hits)
    for (const auto& b : hits) spread = std::max(spread, std::acos(std::clamp(a.normal_cam.dot(b.normal_cam), -1.0, 1.0)));
  PANOPTES_INPUT_CHECK(spread >= o.min_normal_spread_deg * kDeg, kSource,
                       "every board plane is nearly parallel (normals within " << spread / kDeg << " deg): the beam is not "
                       "determined; tilt the board by >= " << o.min_normal_spread_deg << " deg between readings");

  // Linear initial value: [n^T, r n^T] [o; d] = h, six free numbers.
  Eigen::MatrixXd A(hits.size(), 6);
  Eigen::VectorXd b(hits.size());
  for (size_t i = 0; i < hits.size(); ++i) {
    A.row(i) << hits[i].normal_cam.transpose(), hits[i].range_m * hits[i].normal_cam.transpose();
    b[i] = hits[i].offset_m;
    A.row(i) /= hits[i].sigma_m;
    b[i] /= hits[i].sigma_m;
  }
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeThinU | Eigen::ComputeThinV);
  const auto& sv = svd.singularValues();
  PANOPTES_INPUT_CHECK(sv[5] > 1e-9 * sv[0], kSource,
                       "the board poses do not constrain the beam (the linear system has rank < 6)");
  const Eigen::VectorXd x = svd.solve(b);
  Eigen::Vector3d origin = x.head<3>(), direction = x.tail<3>();
  PANOPTES_INPUT_CHECK(direction.norm() > 1e-6, kSource, "the readings give no beam direction");
  direction.normalize();

  ceres::Problem problem;
  for (const auto& h : hits)
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<BeamOnPlane, 1, 3, 3>(new BeamOnPlane{h.normal_cam, h.offset_m, h.range_m, h.sigma_m}),
                             nullptr, origin.data(), direction.data());
  problem.SetManifold(direction.data(), new ceres::SphereManifold<3>());
  estimation::SolveOrThrow(problem, ceres::DENSE_QR, kSource, 100, 1e-14);

  RangefinderCalibration out;
  out.hits = int(hits.size());
  out.origin_cam = origin;
  out.direction_cam = direction.normalized();
  double sq = 0;
  for (const auto& h : hits) sq += std::pow(h.normal_cam.dot(origin + h.range_m * direction) - h.offset_m, 2);
  out.residual_rms_m = std::sqrt(sq / double(hits.size()));
  estimation::CovarianceOptions co;
  co.tangent_space = true;
  const auto cov = estimation::EstimateCovariance(problem, {origin.data(), direction.data()}, co);
  if (!cov.ok) {
    out.covariance_message = cov.message;
    out.origin_std_m.setConstant(std::numeric_limits<double>::quiet_NaN());
    out.direction_std_deg = std::numeric_limits<double>::quiet_NaN();
    return out;
  }
  // Ceres's SphereManifold turns d by half the tangent's norm: rad = 0.5 x tangent.
  Eigen::Matrix<double, 5, 5> S = Eigen::Matrix<double, 5, 5>::Identity();
  S(3, 3) = S(4, 4) = 0.5;
  out.covariance = S * cov.matrix.topLeftCorner<5, 5>() * S;
  out.covariance_ok = true;
  out.origin_std_m = out.covariance.diagonal().head<3>().cwiseSqrt();
  out.direction_std_deg = std::sqrt(out.covariance(3, 3) + out.covariance(4, 4)) / kDeg;
  return out;
}

}  // namespace panoptes::calib
