// The default scenario's stages, each run once per test executable and shared by the
// acceptance suites that score them (the intrinsics stage alone renders ~100 views).
#pragma once

#include <filesystem>

#include "validation/imu_stage.h"
#include "validation/intrinsics_stage.h"
#include "validation/scenario.h"

namespace panoptes::validation {

inline const Scenario& DefaultScenarioForTests() {
  static const Scenario s = DefaultScenario(PANOPTES_SCENES_DIR);
  return s;
}

inline std::string TestOutDir(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("panoptes_e2e_" + name)).string();
}

inline const IntrinsicsStageResult& DefaultIntrinsicsRun() {
  static const IntrinsicsStageResult r = [] {
    IntrinsicsStageOptions o;
    o.out_dir = TestOutDir("intrinsics");
    o.write_images = false;
    o.plots = false;
    return RunIntrinsicsStage(DefaultScenarioForTests(), o);
  }();
  return r;
}

inline const ImuStageResult& DefaultImuRun() {
  static const ImuStageResult r = [] {
    ImuStageOptions o;
    o.out_dir = TestOutDir("imu");
    o.plots = false;
    o.write_data = false;
    o.allan_hours = 1.0;  // the rig stage needs the device and its accelerometer calibration only
    return RunImuStage(o);
  }();
  return r;
}

}  // namespace panoptes::validation
