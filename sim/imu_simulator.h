// IMU simulator: a trajectory's true angular rate and specific force through a per-triad error
// model — scale factors, misalignment / non-orthogonality, turn-on bias, white noise (given as a
// density), bias instability (a sum of first-order Gauss–Markov processes with log-spaced
// correlation times, amplitudes set so the Allan floor equals 0.664 B), rate random walk,
// quantisation to the LSB and saturation at full scale. Noise is counter-based: keyed by
// (seed, triad, term, axis, sample), so a seed gives the same stream for any chunking.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/rig/measurements.h"

#include "sim/imu_trajectory.h"

namespace panoptes::sim {

// Per-sample sigma of white noise of `density` (unit/sqrt(Hz)) sampled at rate_hz: the one
// place where densities become sigmas (docs/conventions.md).
double DensityToSampleSigma(double density, double rate_hz);

struct TriadErrors {
  Eigen::Vector3d scale_error = Eigen::Vector3d::Zero();  // relative: measured = (1 + s) true
  Eigen::Matrix3d misalignment = Eigen::Matrix3d::Identity();  // M, measured = diag(1+s) M true
  Eigen::Vector3d turn_on_bias = Eigen::Vector3d::Zero();  // SI (rad/s or m/s^2)
  double white_density = 0;      // SI / sqrt(Hz): ARW (gyro) or VRW (accel)
  double bias_instability = 0;   // B, SI: Allan floor = 0.664 B
  // Band of the flicker floor: flat within +-0.5 % from ~10 lo to ~hi / 10. The default spans the
  // sample interval of a 100 Hz IMU to a day, beyond any record the Allan analysis sees.
  double flicker_tau_lo_s = 0.01, flicker_tau_hi_s = 1e5;
  double rrw = 0;                // K, SI / sqrt(s): rate (or acceleration) random walk
  double bias_temp_coeff = 0;    // bias change per kelvin of temperature change, SI / K
  double lsb = 0;                // quantisation step, SI; 0 = none
  double full_scale = 0;         // saturation, SI; 0 = none
};

struct ImuModel {
  std::string preset;
  TriadErrors gyro, accel;
  double rate_hz = 200;
  double gravity = 9.80665;  // m/s^2, local gravity of the trajectories
  // Sensor temperature T(t) = start + ramp * t, kelvin; drives TriadErrors::bias_temp_coeff.
  double temperature_start_K = 298.15, temperature_ramp_K_per_s = 0;
};

// "mpu9150", "tactical", "ideal" (docs/sensors.md gives the figures and their sources). The
// device-specific errors (scale, misalignment, turn-on bias) are drawn from `seed` within the
// datasheet tolerances.
ImuModel ImuPreset(const std::string& name, uint64_t seed);

// The simulator emits core's measurement type, as a recorded or live IMU does.
using rig::ImuSample;

struct ImuRecord {
  std::vector<ImuSample> samples;
  std::vector<ImuTruth> truth;  // one per sample
  // The bias each sample carried (turn-on + instability + random walk), SI, for scoring.
  std::vector<Eigen::Vector3d> gyro_bias, accel_bias;
};

ImuRecord SimulateImu(const ImuTrajectory& trajectory, const ImuModel& model, uint64_t seed);

// Allan variance of a first-order Gauss–Markov process (steady-state variance sigma2,
// correlation time T) at averaging time tau.
double GaussMarkovAvar(double sigma2, double T, double tau);

// ASL / EuRoC imu0/data.csv ("#timestamp [ns],w_RS_S_x [rad s^-1],...,a_RS_S_z [m s^-2]") and,
// beside it, truth.csv with the true rate and specific force. Throws InputError(path).
void WriteEurocImu(const std::string& dir, const ImuRecord& record);

}  // namespace panoptes::sim
