// Checks and rest statistics of a raw 3-axis record (timestamps in seconds, readings in any
// sensor unit) before calibration.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

namespace panoptes::imu {

// Samples that sit at an axis's extreme value in runs of >= 3 equal readings: the signature of a
// sensor clipped at its full scale (a real signal does not repeat its extreme exactly).
// Returns the count; `message` gets a one-line warning when it is non-zero.
size_t CountSaturatedSamples(const std::vector<Eigen::Vector3d>& readings, std::string* message);

// Throws InputError("recording") unless t and readings have the same length >= 3, every value is
// finite and the timestamps increase strictly.
void CheckRecord(const std::vector<double>& t_s, const std::vector<Eigen::Vector3d>& readings);

// Mean and per-axis sample standard deviation over the first init_s seconds, where the sensor is
// at rest (the gyro bias; the noise level of the static and rotation detectors). Throws
// InputError("recording") with fewer than 10 samples there.
struct RestStatistics {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero(), sigma = Eigen::Vector3d::Zero();
  size_t samples = 0;
};
RestStatistics StatisticsAtRest(const std::vector<double>& t_s, const std::vector<Eigen::Vector3d>& readings,
                                double init_s);

// The mean of readings taken at rest, without those that are not: a sample further than k robust
// standard deviations from the per-axis median on any axis (1.4826 x the median absolute
// deviation; at least one quantisation step, where most readings are equal) is a bump or a
// corrupted record, not noise (at k = 5 a Gaussian sample is that far once in ~600 000 per axis).
// `left_out` gets their count. Throws InputError("recording") for no readings. (A noiseless
// record, more than half of it one value, takes its smallest deviation as the quantisation step:
// were that deviation a bump, it would be kept. Real sensors are not noiseless.)
Eigen::Vector3d RobustRestMean(const std::vector<Eigen::Vector3d>& readings, double k, size_t* left_out);

}  // namespace panoptes::imu
