// Pinhole camera with Brown–Conrady lens distortion (k1 k2 p1 p2 k3), OpenCV's model and order.
// Camera frame: x right, y down, z forward; pixel (0,0) is the centre of the top-left pixel.
//
// The static functions are templated on the scalar so that Ceres can differentiate them with
// ceres::Jet (basalt / COLMAP sensor/models.h style). The parameter vector is
//   params = [fx, fy, cx, cy, k1, k2, p1, p2, k3]  (pixels; distortion coefficients unitless).
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <span>

#include <Eigen/Core>

namespace panoptes::camera {

struct BrownConrady {
  static constexpr int kNumParams = 9;
  enum Index { kFx = 0, kFy, kCx, kCy, kK1, kK2, kP1, kP2, kK3 };

  // Normalised undistorted (x, y) -> normalised distorted coordinates.
  template <typename T>
  static void Distort(const T* params, const T xn[2], T xd[2]) {
    const T& k1 = params[kK1];
    const T& k2 = params[kK2];
    const T& p1 = params[kP1];
    const T& p2 = params[kP2];
    const T& k3 = params[kK3];
    const T x = xn[0], y = xn[1];
    const T x2 = x * x, y2 = y * y, xy = x * y;
    const T r2 = x2 + y2;
    const T radial = T(1) + r2 * (k1 + r2 * (k2 + r2 * k3));
    xd[0] = x * radial + T(2) * p1 * xy + p2 * (r2 + T(2) * x2);
    xd[1] = y * radial + p1 * (r2 + T(2) * y2) + T(2) * p2 * xy;
  }

  // Point in the camera frame (metres) -> pixel. False behind or on the image plane.
  template <typename T>
  static bool Project(const T* params, const T p_cam[3], T uv[2]) {
    if (!(p_cam[2] > T(kMinDepth))) return false;
    ProjectInFront(params, p_cam, uv);
    return true;
  }
  // The same without the test (branch-free, for loops that mask the points behind afterwards).
  template <typename T>
  static void ProjectInFront(const T* params, const T p_cam[3], T uv[2]) {
    const T xn[2] = {p_cam[0] / p_cam[2], p_cam[1] / p_cam[2]};
    T xd[2];
    Distort(params, xn, xd);
    uv[0] = params[kFx] * xd[0] + params[kCx];
    uv[1] = params[kFy] * xd[1] + params[kCy];
  }

  // Jacobian d(xd)/d(xn) of Distort, row-major 2x2.
  static void DistortJacobian(const double* params, const double xn[2], double J[4]);

  // Exact inverse of Distort by Newton's method (converges to ~1e-15 in normalised units).
  // False where the distortion is not invertible (Jacobian singular) or Newton fails.
  static bool Undistort(const double* params, const double xd[2], double xn[2]);
  // The same, starting Newton from `guess` (e.g. the solution at a nearby pixel).
  static bool Undistort(const double* params, const double xd[2], const double guess[2], double xn[2]);

  // Pixel -> unit ray in the camera frame (z > 0). False where Undistort fails.
  static bool Unproject(const double* params, const double uv[2], double ray[3]);

  // Validity domain: the radial mapping r -> r (1 + k1 r^2 + k2 r^4 + k3 r^6) of normalised
  // radii must increase from the axis out to r (beyond its first turning point the lens folds
  // back and sends points from far outside the field of view into the image). Exact: the
  // derivative is a cubic in r^2, checked at r^2 and at its interior extrema.
  static bool RadialMonotoneUpTo(const double* params, double r2);
  // The largest r2 for which RadialMonotoneUpTo holds (to 1e-12 relative; +inf when it holds
  // for every r2), for callers that test many points against the domain.
  static double MonotoneRadius2(const double* params);

  static constexpr double kMinDepth = 1e-12;
};

// A calibrated camera: image size plus Brown–Conrady parameters, with convenience accessors.
struct CameraModel {
  int width = 0;   // pixels
  int height = 0;  // pixels
  std::array<double, BrownConrady::kNumParams> params{};

  double fx() const { return params[BrownConrady::kFx]; }
  double fy() const { return params[BrownConrady::kFy]; }
  double cx() const { return params[BrownConrady::kCx]; }
  double cy() const { return params[BrownConrady::kCy]; }
  // [k1, k2, p1, p2, k3] in OpenCV order.
  std::array<double, 5> distortion() const {
    return {params[4], params[5], params[6], params[7], params[8]};
  }

  // A camera-frame point is in the model's domain when it is in front of the camera and its
  // ray lies inside the lens's monotonic (non-folding) zone (BrownConrady::RadialMonotoneUpTo).
  bool InDomain(const Eigen::Vector3d& p_cam) const {
    if (!(p_cam.z() > BrownConrady::kMinDepth)) return false;
    return BrownConrady::RadialMonotoneUpTo(params.data(), p_cam.head<2>().squaredNorm() / (p_cam.z() * p_cam.z()));
  }
  // False outside the domain: a folded-back point is never projected into the image.
  bool Project(const Eigen::Vector3d& p_cam, Eigen::Vector2d* uv) const {
    return InDomain(p_cam) && BrownConrady::Project(params.data(), p_cam.data(), uv->data());
  }
  // False where the inverse does not exist or lands beyond the fold.
  bool Unproject(const Eigen::Vector2d& uv, Eigen::Vector3d* ray) const {
    return BrownConrady::Unproject(params.data(), uv.data(), ray->data()) && InDomain(*ray);
  }
  // Batched forms for renderers and the panorama: valid[i] = 1 where point i projects
  // (unprojects); the others' outputs are left unspecified. Returns the number valid.
  size_t ProjectMany(std::span<const Eigen::Vector3d> p_cam, std::span<Eigen::Vector2d> uv,
                     std::span<std::uint8_t> valid) const;
  size_t UnprojectMany(std::span<const Eigen::Vector2d> uv, std::span<Eigen::Vector3d> ray,
                       std::span<std::uint8_t> valid) const;
  // Pixel displacement of the lens distortion at pixel uv of the *undistorted* image:
  // distorted pixel minus ideal pixel. False outside the model's domain.
  bool DistortionAt(const Eigen::Vector2d& uv_ideal, Eigen::Vector2d* displacement_px) const;

  static CameraModel FromPinhole(int width, int height, double fx, double fy, double cx, double cy,
                                 const std::array<double, 5>& dist = {});
};

}  // namespace panoptes::camera
