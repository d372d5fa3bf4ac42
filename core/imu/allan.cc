#include "core/imu/allan.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include <Eigen/Dense>

#include "core/common/error.h"
#include "core/common/large_buffer.h"
#include "core/common/statistics.h"

namespace panoptes::imu {
namespace {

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

bool AllanOptions::IsValid(std::string* why) const {
  std::ostringstream os;
  if (!(tau0_s > 0) || !std::isfinite(tau0_s)) os << "tau0_s = " << tau0_s << " must be > 0";
  else if (!(confidence > 0 && confidence < 1)) os << "confidence = " << confidence << " must be in (0, 1)";
  else if (!(max_tau_s >= 0) || !std::isfinite(max_tau_s)) os << "max_tau_s = " << max_tau_s << " must be >= 0 (0: no limit)";
  else return true;
  if (why) *why = os.str();
  return false;
}

AllanResult ComputeAllan(const std::vector<double>& samples, const AllanOptions& o) {
  PANOPTES_INPUT_CHECK(o.tau0_s > 0 && std::isfinite(o.tau0_s), "allan", "sample interval " << o.tau0_s << " s must be > 0");
  const bool rate = o.data == AllanData::kFrequency;
  const long N = long(samples.size()) + (rate ? 1 : 0);  // phase points
  PANOPTES_INPUT_CHECK(N >= 3, "allan", "need at least 3 phase points (2 rate samples), got " << N);
  // Phase x (units of rate x seconds): the input itself, or the running integral of the rate.
  // The integral's last point is finite exactly when every sample is (and nothing overflowed),
  // so it doubles as the finiteness check.
  LargeBuffer<double> integral;
  const double* x = samples.data();
  bool finite = true;
  if (rate) {
    integral = LargeBuffer<double>(size_t(N));
    double* p = integral.data();
    for (size_t i = 0; i < samples.size(); ++i) p[i + 1] = p[i] + samples[i] * o.tau0_s;
    x = p;
    finite = std::isfinite(p[N - 1]);
  } else {
    for (double v : samples) finite &= std::isfinite(v);
  }
  if (!finite) {
    for (size_t i = 0; i < samples.size(); ++i)
      PANOPTES_INPUT_CHECK(std::isfinite(samples[i]), "allan", "sample " << i << " is not finite");
    throw InputError("allan", "the integral of the rate samples overflows");
  }
  // Cumulative sums of the phase for MDEV / TDEV window sums (extended precision: the sums grow
  // as N^2 while the differences of interest stay small).
  LargeBuffer<long double> S;
  const bool modified = o.statistic == AllanStatistic::kMdev || o.statistic == AllanStatistic::kTdev;
  if (modified) {
    S = LargeBuffer<long double>(size_t(N) + 1);
    for (long i = 0; i < N; ++i) S[size_t(i) + 1] = S[size_t(i)] + x[size_t(i)];
  }

  AllanResult r;
  r.frequency_points = N - 1;
  r.tau0_s = o.tau0_s;
  const long max_m = MaxFactor(o.statistic, N);
  const double p_lo = 0.5 * (1 - o.confidence), p_hi = 0.5 * (1 + o.confidence);
  for (long m : Factors(o.taus, max_m)) {
    const double tau = double(m) * o.tau0_s;
    if (o.max_tau_s > 0 && tau > o.max_tau_s * (1 + 1e-9)) break;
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
          const double* a = x;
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
  const double longest = double(max_m) * o.tau0_s;
  if (o.max_tau_s > 0 && longest < o.max_tau_s * (1 - 1e-9)) {
    std::ostringstream w;
    w << "record too short for tau = " << o.max_tau_s << " s: " << r.frequency_points << " samples of " << o.tau0_s
      << " s reach " << longest << " s with " << AllanStatisticName(o.statistic);
    r.warnings.push_back(w.str());
  }
  return r;
}

namespace {

// Covariance of two overlapping AVAR estimates (factors m_i, m_k with n_i, n_k terms) under a
// Gaussian noise model with AVAR(tau) = sum_j c_j tau^p_j. With d_i[a] = x[a+2m_i] - 2 x[a+m_i]
// + x[a] and R(l) = Cov(d_i[a], d_k[a+l]):
//   Cov(AVAR_i, AVAR_k) = 2 sum_l count(l) R(l)^2 / (n_i n_k 4 tau_i^2 tau_k^2).
// R comes from the generalised covariance G(h) of the phase (second differences annihilate
// polynomials of degree 1, so G is defined up to them: an intrinsic random function of order 1):
//   quantisation, white PM, AVAR 3 Q^2 / tau^2:  Q^2 at h = 0 only;
//   angle random walk, white FM, N^2 / tau:      -N^2 |h| / 2;
//   bias instability, flicker FM, floor F:       F h^2 ln|h| / (4 ln 2);
//   rate random walk, random-walk FM, K^2 tau/3: K^2 |h|^3 / 12.
// Each reproduces its AVAR exactly (E d^2 = 2 tau^2 AVAR). The estimates at neighbouring taus
// share most of their data; ignoring that made the fitted sd of B and K 1.6-1.9 x optimistic.
class AvarCovariance {
 public:
  AvarCovariance(const Eigen::Vector4d& c, double tau0) : c_(c), tau0_(tau0) {}

  double operator()(long mi, long ni, long mk, long nk) const {
    const long off_i[3] = {0, mi, 2 * mi}, off_k[3] = {0, mk, 2 * mk};
    const double w[3] = {1, -2, 1};
    auto R = [&](double l, bool with_white_pm) {
      double r = 0;
      for (int p = 0; p < 3; ++p)
        for (int q = 0; q < 3; ++q) {
          const double h = l + double(off_k[q] - off_i[p]);
          r += w[p] * w[q] * (Continuous(h * tau0_) + (with_white_pm && h == 0 ? c_[0] / 3 : 0));
        }
      return r;
    };
    auto count = [&](double l) { return std::max(0.0, std::min(double(ni), double(nk) - l) - std::max(0.0, -l)); };
    // Lags where the windows overlap, widened for the slowly decaying flicker correlation
    // (R ~ l^-2 there, so the tail of R^2 beyond 4 window spans is below 1e-3 of the sum).
    const long span = 2 * (mi + mk);
    const long lo = std::max(-(ni - 1), -2 * mk - (c_[2] > 0 ? 4 * span : 0));
    const long hi = std::min(nk - 1, 2 * mi + (c_[2] > 0 ? 4 * span : 0));
    double sum = 0;
    if (hi - lo <= kExactLags) {
      for (long l = lo; l <= hi; ++l) sum += count(double(l)) * std::pow(R(double(l), true), 2);
    } else {
      // Long lag ranges: Simpson's rule between the kinks of R and count (where the lag meets a
      // window offset); quantisation is negligible at such factors (its AVAR falls as tau^-2).
      std::vector<double> knots = {double(lo), double(hi), 0.0, double(nk - ni)};
      for (long p : off_i)
        for (long q : off_k) knots.push_back(double(p - q));
      std::sort(knots.begin(), knots.end());
      for (size_t k = 0; k + 1 < knots.size(); ++k) {
        const double a = std::max(knots[k], double(lo)), b = std::min(knots[k + 1], double(hi));
        if (b <= a) continue;
        const int steps = 64;
        const double h = (b - a) / steps;
        for (int s = 0; s <= steps; ++s) {
          const double l = a + s * h;
          sum += (s == 0 || s == steps ? 1 : s % 2 ? 4 : 2) * h / 3 * count(l) * std::pow(R(l, false), 2);
        }
      }
    }
    const double ti = double(mi) * tau0_, tk = double(mk) * tau0_;
    return 2 * sum / (double(ni) * double(nk) * 4 * ti * ti * tk * tk);
  }

 private:
  static constexpr long kExactLags = 4096;
  double Continuous(double h) const {
    const double a = std::abs(h);
    double g = -c_[1] * a / 2 + c_[3] * 3 * a * a * a / 12;  // K^2 = 3 c_3
    if (a > 0) g += c_[2] * h * h * std::log(a) / (4 * std::log(2.0));
    return g;
  }
  Eigen::Vector4d c_;
  double tau0_;
};

}  // namespace

NoiseTerms ExtractNoiseTerms(const AllanResult& all) {
  NoiseTerms t;
  // The fit uses taus about an octave apart (denser sets add little but correlated information
  // and cost O(taus^2) in the covariance).
  AllanResult a;
  a.tau0_s = all.tau0_s > 0 ? all.tau0_s : all.tau_s.empty() ? 1.0 : all.tau_s[0];
  a.frequency_points = all.frequency_points;
  for (size_t i = 0; i < all.tau_s.size(); ++i) {
    if (!a.tau_s.empty() && all.tau_s[i] < 1.9 * a.tau_s.back()) continue;
    a.tau_s.push_back(all.tau_s[i]);
    a.dev.push_back(all.dev[i]);
    a.n.push_back(all.n[i]);
    a.edf.push_back(all.edf.empty() ? 1.0 : all.edf[i]);
  }
  const size_t n = a.tau_s.size();
  if (n < 4) {
    t.warnings.push_back("fewer than 4 averaging times: no noise terms");
    return t;
  }
  // AVAR(tau) = sum_j c_j tau^p_j, c = [3Q^2, N^2, (0.664 B)^2, K^2/3], p = -2, -1, 0, 1.
  const int powers[4] = {-2, -1, 0, 1};
  std::vector<long> m(n);
  for (size_t i = 0; i < n; ++i) m[i] = std::lround(a.tau_s[i] / a.tau0_s);
  Eigen::MatrixXd basis(n, 4);
  Eigen::VectorXd avar(n);
  for (size_t i = 0; i < n; ++i) {
    avar[i] = a.dev[i] * a.dev[i];
    for (int j = 0; j < 4; ++j) basis(i, j) = std::pow(a.tau_s[i], powers[j]);
  }
  // Weighted non-negative least squares by enumeration of the 15 active sets; rows scaled by
  // 1 / sd(AVAR_i). Returns the coefficients and the covariance on the active set.
  Eigen::Matrix4d cov = Eigen::Matrix4d::Zero();
  auto fit = [&](const Eigen::VectorXd& sd) {
    Eigen::MatrixXd A = sd.cwiseInverse().asDiagonal() * basis;
    const Eigen::VectorXd b = avar.cwiseQuotient(sd);
    Eigen::Vector4d best = Eigen::Vector4d::Zero();
    double best_cost = b.squaredNorm();
    for (int mask = 1; mask < 16; ++mask) {
      std::vector<int> cols;
      for (int j = 0; j < 4; ++j) if (mask & (1 << j)) cols.push_back(j);
      Eigen::MatrixXd As(n, cols.size());
      for (size_t k = 0; k < cols.size(); ++k) As.col(k) = A.col(cols[k]);
      const Eigen::MatrixXd AtA = As.transpose() * As;
      Eigen::LDLT<Eigen::MatrixXd> ldlt(AtA);
      if (ldlt.info() != Eigen::Success || !(ldlt.vectorD().minCoeff() > 1e-14 * ldlt.vectorD().maxCoeff())) continue;
      const Eigen::VectorXd c = ldlt.solve(As.transpose() * b);
      if ((c.array() < 0).any()) continue;
      const double cost = (As * c - b).squaredNorm();
      if (cost < best_cost) {
        best_cost = cost;
        best.setZero();
        cov.setZero();
        const Eigen::MatrixXd C = ldlt.solve(Eigen::MatrixXd::Identity(long(cols.size()), long(cols.size())));
        for (size_t k = 0; k < cols.size(); ++k) {
          best[cols[k]] = c[k];
          for (size_t l = 0; l < cols.size(); ++l) cov(cols[k], cols[l]) = C(long(k), long(l));
        }
      }
    }
    return best;
  };
  // Weights: 1 / sd(AVAR_i). Weighting by the measured AVAR favours the points that scatter low
  // and biased every term low (K by ~15 % at edf ~ 30), so after a first pass with the white-
  // noise EDF the weights come from the fitted model, iterated (IRLS).
  Eigen::VectorXd sd(n);
  for (size_t i = 0; i < n; ++i) sd[long(i)] = avar[long(i)] * std::sqrt(2.0 / a.edf[i]);
  Eigen::Vector4d best = fit(sd);
  auto model_cov = [&](size_t i, size_t k) {
    return AvarCovariance(best, a.tau0_s)(m[i], a.n[i], m[k], a.n[k]);
  };
  for (int iteration = 0; iteration < 8; ++iteration) {
    if (!((basis * best).minCoeff() > 0)) break;
    for (size_t i = 0; i < n; ++i) sd[long(i)] = std::sqrt(model_cov(i, i));
    best = fit(sd);
  }
  // Covariance of the weighted fit with the taus' correlation (sandwich):
  // (A' W A)^-1 A' W Sigma W A (A' W A)^-1, W = diag(sd)^-2, Sigma from the fitted model. It is
  // taken for the unconstrained fit of all four terms where that is well conditioned: a term held
  // at its bound 0 (quantisation, most often) would otherwise shrink the others' sd while
  // biasing them (ARW by ~2 of that sd), and the constrained estimate, a projection of the
  // unconstrained one, is no farther from a feasible truth in the fit's metric.
  if ((basis * best).minCoeff() > 0) {
    std::vector<int> active = {0, 1, 2, 3};
    {
      Eigen::MatrixXd Aw = sd.cwiseInverse().asDiagonal() * basis;
      Aw = Aw * Aw.colwise().norm().cwiseInverse().asDiagonal();  // unit columns: conditioning, not units
      Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(Aw.transpose() * Aw);
      const auto ev = eig.eigenvalues();
      if (!(ev.minCoeff() > 1e-10 * ev.maxCoeff())) {
        active.clear();
        for (int j = 0; j < 4; ++j) if (best[j] > 0) active.push_back(j);
      }
    }
    Eigen::MatrixXd A(n, active.size()), Sigma(n, n);
    for (size_t k = 0; k < active.size(); ++k) A.col(long(k)) = basis.col(active[k]).cwiseQuotient(sd.cwiseAbs2());
    for (size_t i = 0; i < n; ++i)
      for (size_t k = i; k < n; ++k) Sigma(long(i), long(k)) = Sigma(long(k), long(i)) = model_cov(i, k);
    Eigen::MatrixXd Aw(n, active.size());  // W^(1/2) basis
    for (size_t k = 0; k < active.size(); ++k) Aw.col(long(k)) = basis.col(active[k]).cwiseQuotient(sd);
    const Eigen::MatrixXd bread = (Aw.transpose() * Aw).inverse();
    const Eigen::MatrixXd C = bread * (A.transpose() * Sigma * A) * bread;
    cov.setZero();
    for (size_t k = 0; k < active.size(); ++k)
      for (size_t l = 0; l < active.size(); ++l) cov(active[k], active[l]) = C(long(k), long(l));
  }
  // Each term from its coefficient, its sd by the delta method: sd(sqrt(c / f)) = sd(c) / (2 sqrt(c f)).
  auto term = [&](int j, double factor, double* value, double* term_sd, const char* name) {
    if (best[j] <= 0) {
      *value = 0;
      *term_sd = 0;
      t.warnings.push_back(std::string(name) + " not identifiable from this record (its slope does not appear)");
      return;
    }
    *value = std::sqrt(best[j] / factor);
    *term_sd = std::sqrt(cov(j, j)) / (2.0 * std::sqrt(best[j] * factor));
  };
  term(0, 3.0, &t.quantization, &t.quantization_std, "quantisation");
  term(1, 1.0, &t.arw, &t.arw_std, "angle random walk");
  term(2, 0.664 * 0.664, &t.bias_instability, &t.bias_instability_std, "bias instability");
  term(3, 1.0 / 3.0, &t.rrw, &t.rrw_std, "rate random walk");
  const double lo = a.tau_s.front(), hi = a.tau_s.back();
  if (t.quantization > 0) t.lines.push_back({-1.0, std::sqrt(3.0) * t.quantization, lo, hi});
  if (t.arw > 0) t.lines.push_back({-0.5, t.arw, lo, hi});
  if (t.bias_instability > 0) t.lines.push_back({0.0, 0.664 * t.bias_instability, lo, hi});
  if (t.rrw > 0) t.lines.push_back({0.5, t.rrw / std::sqrt(3.0), lo, hi});
  t.bias_instability_tau_s = all.tau_s[size_t(std::min_element(all.dev.begin(), all.dev.end()) - all.dev.begin())];
  return t;
}

}  // namespace panoptes::imu
