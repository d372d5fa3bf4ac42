// JSON of the core pipelines' results: one writer per result, used by the CLI and the demo alike
// (docs/formats.md lists the keys). Numbers that could not be estimated are null, never 0.
#pragma once

#include <nlohmann/json.hpp>

#include "core/calib/intrinsics.h"

namespace panoptes::io {

// rms_px, fx fy cx cy dist, std {fx fy cx cy dist}, covariance (9x9, parameter order
// [fx fy cx cy k1 k2 p1 p2 k3]), projection_std_px_max / _rms (worst-direction projection std
// over the frame, null without a covariance; *_aligned_*: after the camera rotation a rig
// calibration absorbs), views_used / _rejected, coverage, k3_fixed,
// warnings.
nlohmann::json ToJson(const calib::IntrinsicsSummary& s);

// A finite number, or null.
nlohmann::json NumberOrNull(double v);

}  // namespace panoptes::io
