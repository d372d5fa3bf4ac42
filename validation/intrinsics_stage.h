// Demo / validation stage "intrinsics" (issue: camera path end to end): for every camera of a
// scenario, render the heated target in the camera's band at planned poses, detect the board,
// calibrate, and compare the estimate with the truth the renderer used.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "core/calib/intrinsics.h"
#include "validation/scenario.h"

namespace panoptes::validation {

// Truth comparison of one calibrated camera.
struct IntrinsicsErrors {
  double fx_rel_err = 0, fy_rel_err = 0;  // (estimate - truth) / truth
  double cx_err_px = 0, cy_err_px = 0;    // estimate - truth
  // Distortion vector field error (the paper's Fig. 3 / 4 fields): max and RMS over a grid
  // covering the frame of |D_est(u) - D_true(u)|, D(u) = distorted minus ideal pixel, pixels.
  double dist_field_err_max_px = 0;
  double dist_field_err_rms_px = 0;
  // Whole-model error: max / RMS over the frame of |pi_est(pi_true^-1(u)) - u|, where the
  // estimated model sends the true ray of each pixel (distortion, focal, principal point), px.
  double model_err_max_px = 0;
  double model_err_rms_px = 0;
  // Grid points where the true ray cannot be unprojected or the estimate cannot project it
  // (outside a model's domain): failures, counted, never skipped.
  int model_err_failures = 0;
  // Largest ratio over the grid of the model error to the predicted projection std there
  // (the estimator's own uncertainty, core/estimation/projection_uncertainty.h); NaN without a
  // covariance.
  double model_err_over_projection_std_max = 0;
  // The same after the rotation of the camera frame that best aligns the estimate to the truth
  // (mrcal's projection diff; a rig's calibrated extrinsic rotation absorbs it): what the
  // panorama sees of the intrinsics. Against the rotation-aligned projection std.
  double model_err_aligned_max_px = 0;
  double model_err_aligned_rms_px = 0;
  double model_err_aligned_over_std_max = 0;
  double corner_err_rms_px = 0;       // detected vs projected true corners
  Eigen::Vector2d corner_bias_px{0, 0};
  std::vector<double> corner_err_px;  // every corner's error magnitude (for histograms)
  std::vector<double> view_corner_err_rms_px;  // per detected view
};

// Grid samples of the model error field over the frame: at pixel `at`, the vector
// pi_est(pi_true^-1(at)) - at.
struct FieldSample {
  Eigen::Vector2d at, vec;
};
// `failures` (optional) counts the grid points where either model fails (outside its domain).
std::vector<FieldSample> ModelErrorField(const camera::CameraModel& truth, const camera::CameraModel& est,
                                         int cols, int rows, int* failures = nullptr);
// The lens distortion displacement of a model at a grid of ideal pixels.
std::vector<FieldSample> DistortionField(const camera::CameraModel& model, int cols, int rows);
// D_est - D_true on the same grid.
std::vector<FieldSample> DistortionFieldError(const camera::CameraModel& truth, const camera::CameraModel& est,
                                              int cols, int rows);

// A view's detected corners against the truth: its object points through the true camera at
// the true board pose, or (a view numbered from the board's other end) the same corners turned
// 180 deg about the board's centre, whichever fits. `extent`: the board's last inner corner.
void CompareCorners(const calib::CalibrationView& view, const camera::CameraModel& truth, const geometry::Pose& T_cam_board,
                    const Eigen::Vector3d& extent, std::vector<double>* err_px, Eigen::Vector2d* sum);

// The board poses T_cam_target of a camera's intrinsics views in a plan, and each view's render
// key (the frame of RenderTargetView): one definition for the stage and the dataset simulator.
std::vector<geometry::Pose> IntrinsicsViewPoses(const Scenario& scenario, const SimCamera& camera, sim::PosePlan plan);
uint64_t IntrinsicsViewFrame(int camera_index, sim::PosePlan plan, int view);

struct CameraRun {
  std::string name, band;
  camera::CameraModel truth;
  calib::IntrinsicsSummary summary;
  IntrinsicsErrors errors;
  std::vector<calib::CalibrationView> views;  // the used views (object and detected points)
  std::vector<std::string> detection_failures;
  std::vector<std::string> view_names;  // detected views, relative to the output directory
};

struct IntrinsicsStageOptions {
  // The calibration's options. k3 stays free: where the views do not determine it the
  // calibration says so, and its projection std carries the consequence (refitting with k3 = 0,
  // auto_fix_k3, biases a lens whose true k3 is small but not 0).
  calib::IntrinsicsOptions calibration;
  std::string out_dir;        // images/, calib/ and plots/ are written below it
  bool write_images = true;   // keep the rendered PNGs (the dataset the calibration used)
  bool plots = true;          // VTK plots (need a display: xvfb-run)
  bool coverage_study = true; // also calibrate the VIS camera from the one-sided plan (Fig. 3)
  // Progress: (done, total, what).
  std::function<void(int, int, const std::string&)> progress;

  bool IsValid(std::string* why) const;
};

struct IntrinsicsStageResult {
  std::vector<CameraRun> cameras;
  std::vector<CameraRun> one_sided;  // the Fig. 3 plan, VIS camera only
  nlohmann::json metrics;            // metrics.json "intrinsics" object
  std::vector<std::string> report_lines;
  std::vector<std::string> plot_files;
};

IntrinsicsStageResult RunIntrinsicsStage(const Scenario& scenario, const IntrinsicsStageOptions& options);

}  // namespace panoptes::validation

namespace panoptes::validation {
// Writes the stage's PNG plots into `dir`; returns their paths. Throws InputError("plots") without
// a display.
std::vector<std::string> PlotIntrinsicsStage(const IntrinsicsStageResult& result, const std::string& dir);
}  // namespace panoptes::validation
