// Camera intrinsics file: OpenCV FileStorage YAML as written by OpenCV's calibration sample
// (image_width, image_height, camera_matrix, distortion_coefficients, avg_reprojection_error)
// plus panoptes keys (format_version, camera_name, band, intrinsics_std, intrinsics_covariance, ...). docs/formats.md.
#pragma once

#include <array>
#include <optional>
#include <string>

#include "core/camera/brown_conrady.h"
#include "core/estimation/projection_uncertainty.h"

namespace panoptes::io {

struct CameraFile {
  static constexpr int kFormatVersion = 1;
  std::string camera_name;  // e.g. "cam0"; may be empty
  std::string band;         // "vis" | "swir" | "lwir"; may be empty in plain OpenCV files
  camera::CameraModel camera;
  // Standard deviations of [fx fy cx cy k1 k2 p1 p2 k3], when the file comes from a calibration.
  std::optional<std::array<double, camera::BrownConrady::kNumParams>> intrinsics_std;
  std::optional<double> avg_reprojection_error;  // pixels RMS
  std::optional<int> views_used;
  std::optional<int> views_rejected;
  // Their full covariance (9x9, same order; zero rows / columns for parameters held fixed),
  // when the file comes from a calibration: what `calibrate pair` and the rig propagate.
  std::optional<estimation::IntrinsicsCovariance> intrinsics_covariance;
};

// Throws InputError naming the path and the key on a file that cannot be parsed, an unknown key,
// a missing key, a wrongly shaped matrix or a non-physical value.
CameraFile ReadCameraYaml(const std::string& path);
void WriteCameraYaml(const std::string& path, const CameraFile& file);

// "vis" | "swir" | "lwir"; throws InputError(source) for anything else.
std::string CheckBandName(const std::string& band, const std::string& source);

}  // namespace panoptes::io
