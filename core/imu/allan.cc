#include "core/imu/allan.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/common/error.h"

namespace panoptes::imu {
namespace {

// Standard normal quantile by bisection on erfc (|error| < 1e-12; called a few times per tau).
double NormalQuantile(double p) {
  double lo = -40, hi = 40;
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    (0.5 * std::erfc(-mid / std::sqrt(2.0)) < p ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

// Chi-square quantile, Wilson–Hilferty approximation (relative error < 1 % for edf >= 3).
double ChiSquareQuantile(double p, double edf) {
  const double z = NormalQuantile(p), a = 2.0 / (9.0 * edf);
  const double c = 1.0 - a + z * std::sqrt(a);
  return edf * std::max(c * c * c, 1e-12);
}

// Largest averaging factor m for which the statistic has at least one term.
long MaxFactor(AllanStatistic s, long n_phase) {
  switch (s) {
    case AllanStatistic::kAdev:
    case AllanStatistic::kOadev: return (n_phase - 1) / 2;
    case AllanStatistic::kMdev:
    case AllanStatistic::kTdev:
    case AllanStatistic::kHdev:
    case AllanStatistic::kOhdev: return (n_phase - 1) / 3;
  }
  return 0;
}

std::vector<long> Factors(TauSet set, long max_m) {
  std::vector<long> m;
  if (set == TauSet::kAll) {
    for (long k = 1; k <= max_m; ++k) m.push_back(k);
  } else if (set == TauSet::kOctave) {
    for (long k = 1; k <= max_m; k *= 2) m.push_back(k);
  } else {
    for (long d = 1; d <= max_m; d *= 10)
      for (long k : {1L, 2L, 4L})
        if (k * d <= max_m) m.push_back(k * d);
  }
  return m;
}

}  // namespace

const char* AllanStatisticName(AllanStatistic s) {
  switch (s) {
    case AllanStatistic::kAdev: return "adev";
    case AllanStatistic::kOadev: return "oadev";
    case AllanStatistic::kMdev: return "mdev";
    case AllanStatistic::kTdev: return "tdev";
    case AllanStatistic::kHdev: return "hdev";
    case AllanStatistic::kOhdev: return "ohdev";
  }
  return "?";
}

AllanStatistic AllanStatisticFromName(const std::string& s) {
  for (auto k : {AllanStatistic::kAdev, AllanStatistic::kOadev, AllanStatistic::kMdev, AllanStatistic::kTdev,
                 AllanStatistic::kHdev, AllanStatistic::kOhdev})
    if (s == AllanStatisticName(k)) return k;
  throw InputError("--stat", "'" + s + "' is not one of adev, oadev, mdev, tdev, hdev, ohdev");
}

AllanResult ComputeAllan(const std::vector<double>& samples, const AllanOptions& o) {
  PANOPTES_INPUT_CHECK(o.tau0_s > 0 && std::isfinite(o.tau0_s), "allan", "sample interval " << o.tau0_s << " s must be > 0");
  for (size_t i = 0; i < samples.size(); ++i)
    PANOPTES_INPUT_CHECK(std::isfinite(samples[i]), "allan", "sample " << i << " is not finite");
  // Phase x (units of rate x seconds): the input itself, or the running integral of the rate.
  std::vector<double> x;
  if (o.data == AllanData::kPhase) {
    x = samples;
  } else {
    x.resize(samples.size() + 1);
    x[0] = 0;
    for (size_t i = 0; i < samples.size(); ++i) x[i + 1] = x[i] + samples[i] * o.tau0_s;
  }
  const long N = long(x.size());
  PANOPTES_INPUT_CHECK(N >= 3, "allan", "need at least 3 phase points (2 rate samples), got " << N);
  // Cumulative sums of the phase for MDEV / TDEV window sums (extended precision: the sums grow
  // as N^2 while the differences of interest stay small).
  std::vector<long double> S;
  const bool modified = o.statistic == AllanStatistic::kMdev || o.statistic == AllanStatistic::kTdev;
  if (modified) {
    S.resize(size_t(N) + 1);
    S[0] = 0;
    for (long i = 0; i < N; ++i) S[size_t(i) + 1] = S[size_t(i)] + x[size_t(i)];
  }

  AllanResult r;
  const long max_m = MaxFactor(o.statistic, N);
  const double p_lo = 0.5 * (1 - o.confidence), p_hi = 0.5 * (1 + o.confidence);
  for (long m : Factors(o.taus, max_m)) {
    const double tau = double(m) * o.tau0_s;
    long double sum = 0;
    long n = 0;
    double var = 0;
    switch (o.statistic) {
      case AllanStatistic::kAdev:
      case AllanStatistic::kOadev: {
        const long step = o.statistic == AllanStatistic::kAdev ? m : 1;
        if (step == 1) {
          // One streaming pass; the reduction is vectorised (positive terms: double is exact to
          // ~N eps, no extended precision needed).
          n = N - 2 * m;
          const double* a = x.data();
          const double *b = a + m, *c = a + 2 * m;
          double acc = 0;
#pragma omp simd reduction(+ : acc)
          for (long i = 0; i < n; ++i) {
            const double v = c[i] - 2 * b[i] + a[i];
            acc += v * v;
          }
          sum = acc;
        } else {
          for (long i = 0; i + 2 * m < N; i += step, ++n) {
            const double v = x[i + 2 * m] - 2 * x[i + m] + x[i];
            sum += v * v;
          }
        }
        var = double(sum) / (2.0 * tau * tau * n);
        break;
      }
      case AllanStatistic::kMdev:
      case AllanStatistic::kTdev: {
        for (long i = 0; i + 3 * m <= N; ++i, ++n) {
          // sum_{j=i}^{i+m-1} (x[j+2m] - 2 x[j+m] + x[j])
          const long double w = (S[i + 3 * m] - S[i + 2 * m]) - 2 * (S[i + 2 * m] - S[i + m]) + (S[i + m] - S[i]);
          sum += w * w;
        }
        var = double(sum) / (2.0 * double(m) * double(m) * tau * tau * n);
        if (o.statistic == AllanStatistic::kTdev) var *= tau * tau / 3.0;
        break;
      }
      case AllanStatistic::kHdev:
      case AllanStatistic::kOhdev: {
        const long step = o.statistic == AllanStatistic::kHdev ? m : 1;
        for (long i = 0; i + 3 * m < N; i += step, ++n) {
          const double v = x[i + 3 * m] - 3 * x[i + 2 * m] + 3 * x[i + m] - x[i];
          sum += v * v;
        }
        var = double(sum) / (6.0 * tau * tau * n);
        break;
      }
    }
    if (n < 1) break;
    // Equivalent degrees of freedom, white-noise model: the number of independent terms for the
    // non-overlapping statistics; for the overlapping ones the white-FM formula of Howe, Allan &
    // Barnes (1981), N_f = number of frequency points.
    double edf;
    const bool overlapping = o.statistic != AllanStatistic::kAdev && o.statistic != AllanStatistic::kHdev;
    if (overlapping) {
      const double Nf = double(N - 1), mm = double(m);
      edf = (3.0 * (Nf - 1) / (2.0 * mm) - 2.0 * (Nf - 2) / Nf) * 4.0 * mm * mm / (4.0 * mm * mm + 5.0);
      edf = std::clamp(edf, 1.0, double(n));
    } else {
      edf = double(n);
    }
    const double dev = std::sqrt(var);
    r.tau_s.push_back(tau);
    r.dev.push_back(dev);
    r.n.push_back(n);
    r.edf.push_back(edf);
    r.dev_lo.push_back(dev * std::sqrt(edf / ChiSquareQuantile(p_hi, edf)));
    r.dev_hi.push_back(dev * std::sqrt(edf / ChiSquareQuantile(p_lo, edf)));
  }
  if (r.tau_s.empty()) r.warnings.push_back("record too short for any averaging time");
  return r;
}

NoiseTerms ExtractNoiseTerms(const AllanResult& a) {
  NoiseTerms t;
  const size_t n = a.tau_s.size();
  if (n < 3) {
    t.warnings.push_back("fewer than 3 averaging times: no noise terms");
    t.quantization = t.arw = t.bias_instability = t.rrw = std::numeric_limits<double>::quiet_NaN();
    return t;
  }
  // Local log-log slopes between neighbouring taus.
  std::vector<double> slope(n - 1);
  for (size_t i = 0; i + 1 < n; ++i)
    slope[i] = std::log(a.dev[i + 1] / a.dev[i]) / std::log(a.tau_s[i + 1] / a.tau_s[i]);
  // Fit sigma = C tau^s through the points whose local slope is within 0.25 of s (least squares
  // in log space with the slope fixed, each point weighted by its EDF: var(ln sigma) ~ 1/(2 edf)),
  // evaluate at tau_eval.
  auto fit = [&](double s, double tau_eval, const char* name, double* out) {
    double sum = 0, weight = 0;
    int count = 0;
    double lo = INFINITY, hi = 0;
    for (size_t i = 0; i + 1 < n; ++i) {
      if (std::abs(slope[i] - s) > 0.25) continue;
      for (size_t j : {i, i + 1}) {
        const double w = a.edf.empty() ? 1.0 : a.edf[j];
        sum += w * (std::log(a.dev[j]) - s * std::log(a.tau_s[j]));
        weight += w;
        ++count;
        lo = std::min(lo, a.tau_s[j]);
        hi = std::max(hi, a.tau_s[j]);
      }
    }
    if (count == 0) {
      *out = std::numeric_limits<double>::quiet_NaN();
      t.warnings.push_back(std::string("no slope ") + (s > 0 ? "+" : "") + std::to_string(s).substr(0, 5) +
                           " region: " + name + " not identifiable from this record");
      return;
    }
    const double C = std::exp(sum / weight);
    t.lines.push_back({s, C, lo, hi});
    *out = C * std::pow(tau_eval, s);
  };
  fit(-1.0, std::sqrt(3.0), "quantisation", &t.quantization);
  fit(-0.5, 1.0, "angle random walk", &t.arw);
  fit(+0.5, 3.0, "rate random walk", &t.rrw);
  // Bias instability: the floor. Only trusted where the curve actually turns (slopes either side).
  const size_t i_min = size_t(std::min_element(a.dev.begin(), a.dev.end()) - a.dev.begin());
  t.bias_instability = a.dev[i_min] / 0.664;  // sqrt(2 ln 2 / pi) for flicker noise
  t.bias_instability_tau_s = a.tau_s[i_min];
  if (i_min == 0 || i_min == n - 1)
    t.warnings.push_back("the deviation has no minimum inside the tau range: bias instability is only a bound");
  return t;
}

}  // namespace panoptes::imu
