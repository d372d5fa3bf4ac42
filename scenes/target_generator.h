// Heated chessboard calibration target visible in all bands at once (docs/method.md 1): a plate of
// high-emissivity matte black paint, heated above ambient, carrying a chessboard of
// low-emissivity polished-metal squares. Visible/SWIR: bright squares on a dark plate; LWIR: the
// hot plate is bright and the squares, which emit little and reflect the cooler surroundings,
// are dark — the pattern is inverted relative to visible.
//
// Target frame: origin at the top-left inner corner, x along the columns, y along the rows, z
// into the plate (the front face looks toward -z), metres. Inner corner (c, r) is at
// (c * square, r * square, 0) before warp — the object points of calib::ChessboardObjectPoints.
#pragma once

#include <string>

#include "core/calib/aprilgrid.h"
#include "scenes/scene.h"

namespace panoptes::scenes {

struct TargetOptions {
  int cols = 9;              // inner corners along x; the board has cols+1 squares per row
  int rows = 6;              // inner corners along y
  double square_m = 0.15;    // square side, metres (the paper's prototype: 15 cm)
  double border_m = 0.15;    // plate margin around the squares, metres (detectors need a quiet zone)
  double plate_temperature_K = 318.15;  // heated plate (45 °C)
  // Squares are bonded to the plate and share its temperature unless set (NaN = plate's).
  double square_temperature_K = std::numeric_limits<double>::quiet_NaN();
  // Plate: matte black high-emissivity paint. Squares: polished aluminium.
  double plate_emissivity = 0.95, square_emissivity = 0.08;
  double plate_vis_albedo = 0.06, square_vis_albedo = 0.80;
  double plate_swir_reflectance = 0.06, square_swir_reflectance = 0.85;
  // Plate warp: the centre bulges by warp_m along -z (toward the viewer), falling off
  // quadratically to zero at the plate corners. 0 = flat. A model-error knob for studies.
  double warp_m = 0.0;
  int subdivisions = 1;  // mesh cells per square side (raise with warp so the bulge is smooth)

  bool IsValid(std::string* why) const;
};

// The target as a Scene in its own frame (two meshes: "plate" and "squares").
Scene MakeChessboardTarget(const TargetOptions& options);

// Kalibr's AprilGrid as the same heated plate (calib/aprilgrid.h): its dark regions in the plate's
// paint, the light print in the squares' polished metal, coplanar (a grid of cells split at every
// edge of the pattern, each one or the other), out to the margin of AprilGridExtent. Its frame is
// Kalibr's target frame (x right, y up, the front facing +z: view it from +z). Visible / SWIR: dark
// tags on a light print; LWIR: the hot paint bright, the tags' pattern inverted. Only the
// material fields of `materials` are used (warp must be 0).
Scene MakeAprilGridTarget(const calib::AprilGridSpec& grid, const TargetOptions& materials);

// Position on the (possibly warped) plate surface of the target-frame point (x, y), metres.
Eigen::Vector3d TargetSurfacePoint(const TargetOptions& options, double x, double y);

}  // namespace panoptes::scenes
