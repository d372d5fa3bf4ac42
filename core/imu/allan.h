// Allan-family frequency-stability statistics (IEEE Std 1139, NIST SP 1065 "Handbook of
// Frequency Stability Analysis", W. Riley 2008) and the IMU noise terms read off them
// (IEEE Std 952 / 1554: quantisation, angle random walk, bias instability, rate random walk).
// Every statistic is O(N) per tau: phase differences and cumulative sums, no nested loops.
#pragma once

#include <string>
#include <vector>

namespace panoptes::imu {

enum class AllanStatistic { kAdev, kOadev, kMdev, kTdev, kHdev, kOhdev };
enum class AllanData { kFrequency, kPhase };  // rate samples (e.g. deg/s) or their integral (deg)
enum class TauSet { kOctave, kDecade, kAll };

const char* AllanStatisticName(AllanStatistic s);             // "adev", ...
AllanStatistic AllanStatisticFromName(const std::string& s);  // throws InputError("--stat")

struct AllanOptions {
  AllanStatistic statistic = AllanStatistic::kOadev;
  AllanData data = AllanData::kFrequency;
  TauSet taus = TauSet::kOctave;
  double tau0_s = 1.0;         // sample interval, seconds
  double confidence = 0.683;   // two-sided confidence of the intervals (1 sigma)
  // Longest averaging time wanted (0: as long as the record allows). Taus beyond it are left
  // out; a record too short to reach it gives a warning in the result.
  double max_tau_s = 0;

  bool IsValid(std::string* why) const;
};

struct AllanResult {
  std::vector<double> tau_s;       // averaging times
  std::vector<double> dev;         // deviation at each tau (units of the input rate)
  std::vector<long> n;             // number of terms averaged at each tau
  std::vector<double> edf;         // equivalent degrees of freedom (white-noise model)
  std::vector<double> dev_lo, dev_hi;  // confidence interval of dev
  std::vector<std::string> warnings;
  long frequency_points = 0;       // N: rate samples (phase points - 1)
  double tau0_s = 0;               // sample interval: tau = m tau0
};

// x: phase (integral) or y: frequency (rate) samples at tau0. Throws InputError("allan") for
// fewer than 3 phase points or non-finite samples.
AllanResult ComputeAllan(const std::vector<double>& samples, const AllanOptions& options);

// Noise terms from an overlapping ADEV of rate data (units: rate unit u, e.g. deg/s, and s),
// fitted jointly (IEEE Std 952 Annex C): AVAR(tau) = 3 Q^2 / tau^2 + N^2 / tau + (0.664 B)^2
// + K^2 tau / 3, non-negative coefficients, on taus about an octave apart. Q: quantisation
// (u s; sigma(sqrt 3) = Q), N: angle random walk (u / sqrt(Hz), read at tau = 1 s), B: bias
// instability (u, floor / 0.664), K: rate random walk (u / sqrt(s), read at tau = 3 s).
// Weights come from the fitted model (iterated), not from the measured AVAR, which would bias
// every term low. Each term's standard deviation accounts for the correlation between the
// overlapping estimates at neighbouring taus: the covariance of the AVAR estimates under the
// fitted noise model, carried through the weighted fit (sandwich). A Monte Carlo over 36
// three-hour records finds the spread over seeds / reported sd at 0.66 (N), 0.99 (B), 0.97 (K)
// (tests/e2e/allan_monte_carlo_test.cc). A term the data do not support is 0 with a warning.
struct NoiseTerms {
  double quantization = 0, arw = 0, bias_instability = 0, rrw = 0;
  double quantization_std = 0, arw_std = 0, bias_instability_std = 0, rrw_std = 0;
  double bias_instability_tau_s = 0;  // where the measured curve has its minimum
  // The fitted lines: sigma(tau) = coefficient * tau^slope (for plots).
  struct Line { double slope, coefficient, tau_lo, tau_hi; };
  std::vector<Line> lines;
  std::vector<std::string> warnings;
};
NoiseTerms ExtractNoiseTerms(const AllanResult& oadev);

}  // namespace panoptes::imu
