// Focal-plane sensor models: radiance image -> digital image, with optical blur, shot, read and
// fixed-pattern noise (photon detectors) or NETD and residual non-uniformity (microbolometers).
// Noise is counter-based: keyed by (seed, sensor name, frame, pixel), so thread-independent.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "sim/radiometry.h"

namespace panoptes::sim {

struct SensorModel {
  std::string preset;  // preset name, for reports
  Band band = Band::kVis;
  int width = 1280, height = 1024;  // pixels
  double pixel_pitch_m = 4.8e-6;
  double f_number = 4.0;
  double psf_sigma_px = 0.5;  // Gaussian optical blur (lens + diffraction), pixels; 0 = none
  int bits = 8;               // ADC bits; > 8 are written as 16-bit PNG

  // Photon detectors (vis, swir).
  double quantum_efficiency = 0.5;
  double centre_wavelength_m = 550e-9;  // converts band power to photons
  double exposure_s = 3e-5;
  double full_well_e = 10000;
  double read_noise_e = 9;
  double prnu = 0.01;    // photo-response non-uniformity, relative sigma (fixed per pixel)
  double dsnu_e = 2;     // dark-signal non-uniformity, electrons sigma (fixed per pixel)
  double gain_dn_per_e = 0.0255;  // digital numbers per electron
  // Auto exposure (a camera's own, per frame): the exposure that brings the frame's
  // `auto_exposure_quantile` of radiance to `auto_exposure_level` of saturation (the smaller
  // of the full well and the ADC's range), at most exposure_max_s; off: exposure_s.
  bool auto_exposure = false;
  double auto_exposure_quantile = 0.99, auto_exposure_level = 0.8, exposure_max_s = 0.02;

  // Microbolometers (lwir): counts = offset + counts_per_K * (T_scene_equiv - reference).
  double netd_K = 0.050;              // temporal noise equivalent temperature difference
  double netd_reference_K = 300.0;    // scene temperature at which NETD is specified
  double counts_per_K = 60.0;         // responsivity at the reference temperature
  double offset_counts = 8192;        // counts of a blackbody at the reference temperature
  double fpn_residual_K = 0.015;      // residual non-uniformity after NUC, kelvin sigma

  // Electrons per second per unit radiance (W m^-2 sr^-1) for a photon detector:
  // E = pi L / (4 N^2) on the focal plane, times pixel area, QE and lambda / (h c).
  double ElectronsPerRadianceSecond() const;

  bool IsValid(std::string* why) const;
};

// Presets (docs/sensors.md gives their sources): "vis_1280" (1280x1024 CMOS, 4.8 µm),
// "swir_640" (640x512 InGaAs, 15 µm), "lwir_640" (640x512 VOx microbolometer, 17 µm, 50 mK).
SensorModel SensorPreset(const std::string& name);  // throws InputError for an unknown name
SensorModel DefaultSensorFor(Band band);
std::vector<std::string> SensorPresetNames();

struct NoiseKey {
  uint64_t seed = 0;
  uint64_t frame = 0;
  std::string sensor = "cam0";  // fixed-pattern noise is keyed by the sensor only
  bool noise = true;            // false: blur and quantisation only (truth-like image)
};

// Radiance (CV_32F, band-integrated W m^-2 sr^-1) -> CV_8U (bits <= 8) or CV_16U image; a
// colour camera's CV_32FC3 (RenderRadianceRgb) -> 3 channels, one exposure for all, each
// channel's noise its own stream.
cv::Mat ApplySensor(const cv::Mat& radiance, const SensorModel& sensor, const NoiseKey& key);
// The exposure (s) auto exposure sets for this radiance (any channel count): see SensorModel.
double AutoExposure(const cv::Mat& radiance, const SensorModel& sensor);

}  // namespace panoptes::sim
