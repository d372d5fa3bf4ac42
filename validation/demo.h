// The demo (the main job, `panoptes demo`): every stage of the testbed on the built-in default
// scenario, scored against ground truth, in order: intrinsics, IMU, rig (its calibration
// through the auxiliary camera, fed by the first two), pano (the ROI through the estimated rig),
// and the ROI's error budget at the magnitudes this run's calibration reached. Writes
// DIR/metrics.json, DIR/report.md, DIR/report.html and, where an X display exists, DIR/plots.
#pragma once

#include <functional>
#include <string>

#include <nlohmann/json.hpp>

namespace panoptes::validation {

struct DemoOptions {
  std::string out = "demo-out";
  bool quick = false;   // fewer views per camera and rig session, 512x384 ROI, 1 h Allan record
  bool plots = true;    // where an X display exists (without one they are skipped, and said so)
  bool images = true;   // keep the rendered views and the IMU stage's records
  uint64_t seed = 2019;
  int budget_trials = 0;  // replicates per error-budget run; 0: 2 quick, else 4
  // Progress of a stage's long work: (stage, done, total, what); done == total ends the stage.
  std::function<void(const std::string&, int, int, const std::string&)> progress;
};

struct DemoResult {
  nlohmann::json metrics;      // what metrics.json holds
  std::string plots_skipped;   // why no plot was made; empty when they were
  double seconds = 0;          // every stage together
};

// InputError("demo", ...) for options a stage refuses: the first three stages' before any work,
// the pano stage's once its IMU (from the IMU stage) is known.
DemoResult RunDemo(const DemoOptions& options);

}  // namespace panoptes::validation
