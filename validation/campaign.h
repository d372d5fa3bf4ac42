// Monte Carlo campaigns (issue 10): the demo's stages run over many seeded trials, optionally
// swept over one named parameter, and aggregated. A trial is a pure function of (config, trial
// index): every random stream derives from (master seed, replicate, stream name) through
// StreamSeed, so a campaign's results do not depend on how its trials are distributed over
// processes (validation/cli/cmd_campaign.cc hands them out over MPI) or threads; but for the
// last digits of one trial's intrinsics solve, which were seen to vary under MPI (README).
//
// Trial t of a campaign with a sweep of V values and R replicates per value is replicate
// t % R at value t / R; the replicates at different values share their random streams (common
// random numbers), so a metric's change along the sweep is the parameter's, not the noise's.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "validation/pano_stage.h"

namespace panoptes::validation {

// The named parameters a campaign sets or sweeps. Each applies to one stage:
//   intrinsics: views (per camera), pose_plan (cover | one_sided), read_noise_scale (every
//               camera's read noise, times: the corner noise)
//   imu:        imu_preset (mpu9150 | adis16448 | ...), allan_hours
//   pano:       roi_fov_deg (horizontal; vertical 3/4 of it), range_points (rangefinder
//               readings), rangefinder_noise_m, lidar_noise_m (the VLP-16's sigma0), depth (lidar |
//               truth: the headline variant's depth); and, without the rig stage, the estimated
//               rig is the truth with these calibration errors drawn per trial (1 sigma):
//               principal_point_px, focal_rel, extrinsic_rot_arcmin (per axis, every camera but
//               the reference), cam_imu_arcmin (per axis), attitude_arcmin (the IMU attitude's
//               roll and pitch).
// Values are YAML scalars; each parameter checks its own.
const std::vector<std::string>& CampaignParameterNames();

struct CampaignConfig {
  std::vector<std::string> stages = {"intrinsics", "imu"};  // in run order: intrinsics, imu, rig, pano
  int trials = 16;              // replicates per sweep value
  uint64_t seed = 2019;         // master seed
  bool quick = false;           // the demo's quick scenario (fewer views, 1 h Allan record)
  std::vector<std::string> cameras;  // intrinsics stage: the cameras calibrated (empty: all)
  std::map<std::string, std::string> parameters;  // fixed values
  std::string sweep_parameter;                    // empty: no sweep
  std::vector<std::string> sweep_values;

  // Throws InputError naming `source` for an unknown stage, camera, parameter or a bad value.
  void Validate(const std::string& source) const;
  int TotalTrials() const;  // trials x max(1, sweep values)
  // The parameters trial t runs with: the fixed ones, the sweep's value over them.
  std::map<std::string, std::string> TrialParameters(int trial) const;
  int Replicate(int trial) const { return trial % trials; }
  uint64_t TrialSeed(int trial) const;  // StreamSeed(seed, "campaign/replicate", replicate)
  nlohmann::json ToJson() const;        // the resolved config (campaign.json, the report)
};

// Parses the strict YAML of docs/formats.md ("campaign config"); unknown keys are errors.
CampaignConfig ReadCampaignConfig(const std::string& path);

// One trial: {"trial", "replicate", "seed", "parameters", <stage>: metrics as the demo's
// metrics.json names them ("rig" adds "rig", "cam_imu", "lrf_cam", "lidar_cam")}; a stage that
// fails records {"failed": {"stage", "reason"}} and the stages after it that need it do not run.
// `scratch_dir` receives the stages' files (removed by the caller). No timings, no host names.
// `frames` (optional) keeps the pano stage's rendered frames between trials of one seed.
nlohmann::json RunTrial(const CampaignConfig& config, int trial, const std::string& scratch_dir,
                        PanoFrameCache* frames = nullptr);

// Aggregates of trials (in trial order) per sweep value: for every numeric metric outside arrays,
// {mean, std, p05, p50, p95, min, max, n, nulls}; the estimators' consistency (their errors over
// their own reported std: RMS with its 95 % band for a calibrated estimator); failures by reason.
nlohmann::json SummariseTrials(const CampaignConfig& config, const std::vector<nlohmann::json>& trials);

// Error budget (issue 10): the pano stage with the true rig and exact depth, one error source
// switched on at a time at its magnitude, `trials` replicates each; then all together.
struct ErrorSource {
  std::string name;  // intrinsics, extrinsics, camera_imu, imu_attitude, range_density, range_noise
  std::map<std::string, std::string> parameters;  // what switching it on sets
  std::string over = "";  // the source its share is measured over (range noise: over the density); empty: none
};
struct ErrorBudgetOptions {
  std::vector<ErrorSource> sources;
  int trials = 4;
  uint64_t seed = 2019;
  bool quick = false;
  // The inverse question: the largest value of `inverse_parameter` that keeps the headline p95
  // within `inverse_bound_arcmin`, from a sweep over `inverse_values`: the source alone (true
  // depth, no other error), or with every other source on at its magnitude.
  std::string inverse_parameter = "extrinsic_rot_arcmin";
  std::vector<double> inverse_values = {0.5, 1, 2, 4, 8};
  double inverse_bound_arcmin = 3;
  bool inverse_others_on = false;
  std::map<std::string, std::string> pano_parameters;  // common to every run (e.g. roi_fov_deg)
};
// {"none", "sources": [{name, parameters, over, metrics: {<metric>: {mean, std, n}}}...], "all",
//  "share": per metric each source's share, "inverse"}; the metrics: the ROI registration error
//  (median, p95, near-zone median of the headline variant) and the horizon error.
nlohmann::json RunErrorBudget(const ErrorBudgetOptions& options, const std::string& scratch_dir,
                              const std::function<void(int, int, const std::string&)>& progress = {});

// The error sources at the magnitudes a demo's metrics.json shows its calibration reached: the
// intrinsics' principal point and focal errors (RMS over cameras), the rig's rotation errors,
// the camera-IMU rotation error, the attitude filter's roll / pitch RMS, the lidar's noise, and
// its density (lidar points against each pixel's true depth).
std::vector<ErrorSource> ErrorSourcesFromDemo(const nlohmann::json& metrics);

}  // namespace panoptes::validation
