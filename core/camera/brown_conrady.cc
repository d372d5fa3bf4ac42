#include "core/camera/brown_conrady.h"

#include "core/common/error.h"

namespace panoptes::camera {

void BrownConrady::DistortJacobian(const double* params, const double xn[2], double J[4]) {
  const double k1 = params[kK1], k2 = params[kK2], p1 = params[kP1], p2 = params[kP2],
               k3 = params[kK3];
  const double x = xn[0], y = xn[1];
  const double r2 = x * x + y * y;
  const double radial = 1 + r2 * (k1 + r2 * (k2 + r2 * k3));
  // d(radial)/d(r2)
  const double dradial = k1 + r2 * (2 * k2 + 3 * k3 * r2);
  // xd = x*radial + 2 p1 x y + p2 (r2 + 2 x^2); yd = y*radial + p1 (r2 + 2 y^2) + 2 p2 x y
  J[0] = radial + 2 * x * x * dradial + 2 * p1 * y + 6 * p2 * x;
  J[1] = 2 * x * y * dradial + 2 * p1 * x + 2 * p2 * y;
  J[2] = 2 * x * y * dradial + 2 * p1 * x + 2 * p2 * y;
  J[3] = radial + 2 * y * y * dradial + 6 * p1 * y + 2 * p2 * x;
}

bool BrownConrady::Undistort(const double* params, const double xd[2], double xn[2]) {
  return Undistort(params, xd, xd, xn);
}

bool BrownConrady::Undistort(const double* params, const double xd[2], const double guess[2], double xn[2]) {
  double x[2] = {guess[0], guess[1]};
  for (int iter = 0; iter < 50; ++iter) {
    double f[2];
    Distort(params, x, f);
    const double ex = f[0] - xd[0], ey = f[1] - xd[1];
    double J[4];
    DistortJacobian(params, x, J);
    const double det = J[0] * J[3] - J[1] * J[2];
    if (!(std::abs(det) > 1e-12) || !(det > 0)) return false;  // folded or singular lens map
    const double dx = (J[3] * ex - J[1] * ey) / det;
    const double dy = (-J[2] * ex + J[0] * ey) / det;
    x[0] -= dx;
    x[1] -= dy;
    if (!std::isfinite(x[0]) || !std::isfinite(x[1])) return false;
    // Quadratic convergence: a step below 1e-13 leaves an error near the rounding floor.
    if (dx * dx + dy * dy < 1e-26) break;
  }
  double f[2];
  Distort(params, x, f);
  const double residual = std::hypot(f[0] - xd[0], f[1] - xd[1]);
  if (!(residual < 1e-13)) return false;
  // A second root on the folded branch of the polynomial is not the physical ray.
  double J[4];
  DistortJacobian(params, x, J);
  if (!(J[0] * J[3] - J[1] * J[2] > 0)) return false;
  xn[0] = x[0];
  xn[1] = x[1];
  return true;
}

bool BrownConrady::Unproject(const double* params, const double uv[2], double ray[3]) {
  const double xd[2] = {(uv[0] - params[kCx]) / params[kFx], (uv[1] - params[kCy]) / params[kFy]};
  double xn[2];
  if (!Undistort(params, xd, xn)) return false;
  const double norm = std::sqrt(xn[0] * xn[0] + xn[1] * xn[1] + 1.0);
  ray[0] = xn[0] / norm;
  ray[1] = xn[1] / norm;
  ray[2] = 1.0 / norm;
  return true;
}

bool BrownConrady::RadialMonotoneUpTo(const double* params, double r2) {
  if (!(r2 >= 0) || !std::isfinite(r2)) return false;
  const double k1 = params[kK1], k2 = params[kK2], k3 = params[kK3];
  // d/dr [r (1 + k1 s + k2 s^2 + k3 s^3)] = g(s) = 1 + 3 k1 s + 5 k2 s^2 + 7 k3 s^3, s = r^2;
  // g(0) = 1, so g > 0 on [0, r2] iff g > 0 at r2 and at every extremum of g inside (0, r2).
  auto g = [&](double s) { return 1 + s * (3 * k1 + s * (5 * k2 + s * 7 * k3)); };
  if (!(g(r2) > 0)) return false;
  // g'(s) = 3 k1 + 10 k2 s + 21 k3 s^2.
  const double a = 21 * k3, b = 10 * k2, c = 3 * k1;
  auto inside = [&](double s) { return s > 0 && s < r2 && !(g(s) > 0); };
  if (std::abs(a) < 1e-300) return std::abs(b) < 1e-300 || !inside(-c / b);
  const double disc = b * b - 4 * a * c;
  if (disc < 0) return true;
  const double sq = std::sqrt(disc);
  return !inside((-b - sq) / (2 * a)) && !inside((-b + sq) / (2 * a));
}

double BrownConrady::MonotoneRadius2(const double* params) {
  double hi = 1;
  while (RadialMonotoneUpTo(params, hi))
    if ((hi *= 4) > 1e12) return std::numeric_limits<double>::infinity();
  double lo = 0;  // monotone at 0 (g(0) = 1)
  while (hi - lo > 1e-12 * hi) {
    const double mid = 0.5 * (lo + hi);
    (RadialMonotoneUpTo(params, mid) ? lo : hi) = mid;
  }
  return lo;
}

size_t CameraModel::ProjectMany(std::span<const Eigen::Vector3d> p_cam, std::span<Eigen::Vector2d> uv,
                                std::span<std::uint8_t> valid) const {
  PANOPTES_CHECK_GE(uv.size(), p_cam.size());
  PANOPTES_CHECK_GE(valid.size(), p_cam.size());
  size_t n = 0;
  for (size_t i = 0; i < p_cam.size(); ++i) n += (valid[i] = Project(p_cam[i], &uv[i]) ? 1 : 0);
  return n;
}

size_t CameraModel::UnprojectMany(std::span<const Eigen::Vector2d> uv, std::span<Eigen::Vector3d> ray,
                                  std::span<std::uint8_t> valid) const {
  PANOPTES_CHECK_GE(ray.size(), uv.size());
  PANOPTES_CHECK_GE(valid.size(), uv.size());
  size_t n = 0;
  for (size_t i = 0; i < uv.size(); ++i) n += (valid[i] = Unproject(uv[i], &ray[i]) ? 1 : 0);
  return n;
}

bool CameraModel::DistortionAt(const Eigen::Vector2d& uv_ideal,
                               Eigen::Vector2d* displacement_px) const {
  const Eigen::Vector3d p((uv_ideal.x() - cx()) / fx(), (uv_ideal.y() - cy()) / fy(), 1.0);
  Eigen::Vector2d uv;
  if (!Project(p, &uv)) return false;
  *displacement_px = uv - uv_ideal;
  return true;
}

CameraModel CameraModel::FromPinhole(int width, int height, double fx, double fy, double cx,
                                     double cy, const std::array<double, 5>& dist) {
  CameraModel m;
  m.width = width;
  m.height = height;
  m.params = {fx, fy, cx, cy, dist[0], dist[1], dist[2], dist[3], dist[4]};
  return m;
}

}  // namespace panoptes::camera
