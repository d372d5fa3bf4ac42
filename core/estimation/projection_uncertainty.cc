#include "core/estimation/projection_uncertainty.h"

#include <cmath>
#include <limits>
#include <sstream>

#include <Eigen/Eigenvalues>
#include <ceres/jet.h>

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

ProjectionUncertainty ComputeProjectionUncertainty(const camera::CameraModel& model, const IntrinsicsCovariance& cov,
                                                   const ProjectionUncertaintyOptions& o) {
  std::string why;
  PANOPTES_CHECK(o.IsValid(&why));
  ProjectionUncertainty out;
  out.cols = o.cols;
  out.rows = o.rows;
  double sq = 0;
  int valid = 0;
  for (int r = 0; r < o.rows; ++r)
    for (int c = 0; c < o.cols; ++c) {
      const Eigen::Vector2d u(c * (model.width - 1.0) / (o.cols - 1), r * (model.height - 1.0) / (o.rows - 1));
      out.at.push_back(u);
      Eigen::Vector3d ray;
      const double s = model.Unproject(u, &ray) ? ProjectionStdPx(model, cov, ray) : std::numeric_limits<double>::quiet_NaN();
      out.std_px.push_back(s);
      if (!std::isfinite(s)) {
        ++out.invalid;
        continue;
      }
      out.max_px = std::max(out.max_px, s);
      sq += s * s;
      ++valid;
    }
  out.rms_px = valid ? std::sqrt(sq / valid) : std::numeric_limits<double>::quiet_NaN();
  return out;
}

}  // namespace panoptes::estimation
