// Demo / validation stage "imu" (docs/method.md 2-4): simulate the rig's IMU at a preset, calibrate
// the accelerometer (6-position jig, eq. 1-2, and arbitrary positions, |g| = g0), the gyro
// (bias at rest, turntable scale, eq. 3), characterise its noise by Allan analysis, level
// (eq. 4) and track roll and pitch with the Mahony filter on a flight profile; score everything
// against the simulator's truth.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/imu/accel_calibration.h"
#include "sim/imu_simulator.h"

namespace panoptes::validation {

struct ImuStageOptions {
  std::string preset = "mpu9150";
  uint64_t seed = 2019;
  double allan_hours = 3.0;     // static record for the Allan analysis
  double allan_rate_hz = 100;   // its sample rate
  std::string out_dir;          // imu/ data and plots/ below it
  bool plots = true;
  bool write_data = true;       // EuRoC-layout CSVs of the simulated records

  bool IsValid(std::string* why) const;
};

struct ImuStageResult {
  // The simulated device and the accelerometer calibration the stage estimated for it (the
  // |g| = g0 fit of the tumble, the one its attitude filter uses): later stages level with them.
  sim::ImuModel model;
  imu::AccelCalibration accel;
  nlohmann::json metrics;  // metrics.json "imu"
  std::vector<std::string> report_lines, plot_files;
};

ImuStageResult RunImuStage(const ImuStageOptions& options);

// Scores an Allan noise term against its truth: {value, std, rel_err, err_sigma}; a term the
// record does not resolve (estimate 0, no std) is all null with `unresolved` saying why, never
// 0 (a "within 3 sd" check must not pass by default).
nlohmann::json ScoreNoiseTerm(double estimate, double std, double truth, const std::string& unresolved_reason);

}  // namespace panoptes::validation
