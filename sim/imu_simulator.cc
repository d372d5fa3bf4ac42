#include "sim/imu_simulator.h"

#include <cmath>
#include <filesystem>
#include <fstream>

#include "core/common/counter_rng.h"
#include "core/common/error.h"
#include "core/imu/gyro_attitude.h"
#include "core/io/dataset.h"
#include "core/common/units.h"

namespace panoptes::sim {
namespace {

constexpr double kG = 9.80665;
constexpr double kFlickerTermsPerDecade = 1.5;

// Correlation times (1.5 per decade of [lo, hi]) and common sigma of the Gauss–Markov sum whose
// Allan variance, averaged over the middle 60 % (in log tau) of [lo, hi], is (0.664 B)^2; the sum
// is flat to +-0.5 % from ~10 lo to ~hi / 10 and falls off outside.
void FlickerTerms(const TriadErrors& e, std::vector<double>* T, double* sigma) {
  T->clear();
  *sigma = 0;
  if (e.bias_instability <= 0) return;
  const double lo = e.flicker_tau_lo_s, hi = e.flicker_tau_hi_s;
  PANOPTES_INPUT_CHECK(lo > 0 && hi > lo, "imu model", "flicker band [" << lo << ", " << hi << "] s must have 0 < lo < hi");
  const int terms = 1 + int(std::ceil(kFlickerTermsPerDecade * std::log10(hi / lo)));
  for (int j = 0; j < terms; ++j)
    T->push_back(lo * std::pow(hi / lo, double(j) / (terms - 1)) / 1.89);  // ADEV peak at ~1.89 T
  double unit = 0;
  constexpr int kProbe = 21;
  for (int k = 0; k < kProbe; ++k) {
    const double tau = lo * std::pow(hi / lo, 0.2 + 0.6 * k / (kProbe - 1));
    for (double Tj : *T) unit += GaussMarkovAvar(1.0, Tj, tau) / kProbe;
  }
  *sigma = 0.664 * e.bias_instability / std::sqrt(unit);
}

}  // namespace

double DensityToSampleSigma(double density, double rate_hz) { return density * std::sqrt(rate_hz); }

double GaussMarkovAvar(double s2, double T, double tau) {
  const double x = tau / T;
  if (x < 1e-4) return 2 * s2 * tau / (3 * T);  // series: avoids cancellation
  return 2 * s2 * T / tau * (1 - (3 - 4 * std::exp(-x) + std::exp(-2 * x)) / (2 * x));
}

ImuModel ImuPreset(const std::string& name, uint64_t seed) {
  ImuModel m;
  m.preset = name;
  if (name == "ideal") return m;
  const CounterRng rng(seed, CounterRng::StreamId(("imu_preset/" + name).c_str()));
  auto uniform = [&](int k, double half) { return (2 * rng.Uniform(k) - 1) * half; };
  // The IMU frame is the accelerometer frame made orthogonal (x along the accel x axis, y in
  // its x-y plane: imu_tk's convention), so the accel misalignment is upper-triangular and the
  // gyro's is a full matrix relative to it.
  auto draw = [&](TriadErrors* e, int base, double scale_tol, double cross_tol, Eigen::Vector3d bias_tol, bool upper) {
    for (int i = 0; i < 3; ++i) {
      e->scale_error[i] = uniform(base + i, scale_tol);
      e->turn_on_bias[i] = uniform(base + 3 + i, bias_tol[i]);
      for (int j = 0; j < 3; ++j)
        if (i != j && (!upper || j > i)) e->misalignment(i, j) = uniform(base + 10 + 3 * i + j, cross_tol);
    }
  };
  if (name == "mpu9150") {
    // InvenSense MPU-9150 / MPU-6050 die (PS-MPU-9150A, rev. 4.3): gyro +-250 deg/s, noise
    // 0.005 deg/s/sqrt(Hz), ZRO +-20 deg/s, sensitivity tolerance +-3 %, cross-axis +-2 %;
    // accel +-2 g, 400 ug/sqrt(Hz), zero-g offset +-80 mg, +-3 %, +-2 %.
    // Not in the datasheet: the Allan characterisation of the MPU-6000 (same die family) by
    // D. R. Greenheck, "Design and Characterization of a Low Cost MEMS IMU Cluster for Precision
    // Navigation", MS thesis, Marquette University 2009, sec. 2.2: bias stability gyro 4.6 deg/h
    // at tau = 500 s, accel 36 ug at 800 s (ARW 0.30 deg/sqrt(h), the datasheet's 0.005
    // deg/s/sqrt(Hz)). The rate random walk puts the Allan minimum at those taus: the minimum of
    // N^2/tau + (0.664 B)^2 + K^2 tau/3 lies at tau = sqrt(3) N / K, so K = sqrt(3) N / tau_min.
    draw(&m.gyro, 0, 0.03, 0.02, Eigen::Vector3d::Constant(20 * kDeg), false);
    draw(&m.accel, 100, 0.03, 0.02, Eigen::Vector3d::Constant(0.08 * kG), true);
    m.gyro.white_density = 0.005 * kDeg;
    m.gyro.bias_instability = 4.6 / 3600 * kDeg;
    m.gyro.rrw = std::sqrt(3.0) * m.gyro.white_density / 500.0;
    m.gyro.lsb = 250.0 / 32768 * kDeg;
    m.gyro.full_scale = 250 * kDeg;
    m.accel.white_density = 400e-6 * kG;
    m.accel.bias_instability = 36e-6 * kG;
    m.accel.rrw = std::sqrt(3.0) * m.accel.white_density / 800.0;
    m.accel.lsb = kG / 16384;
    m.accel.full_scale = 2 * kG;
    m.rate_hz = 200;
    return m;
  }
  if (name == "tactical") {
    // Tactical-grade MEMS / FOG class: ARW 0.1 deg/sqrt(h), bias instability 1 deg/h, scale
    // 300 ppm, misalignment 0.1 mrad; accel 50 ug/sqrt(Hz), bias instability 5 ug (ADIS16490
    // class: 3.6 ug in-run), 300 ppm.
    draw(&m.gyro, 0, 300e-6, 1e-4, Eigen::Vector3d::Constant(10.0 / 3600 * kDeg), false);
    draw(&m.accel, 100, 300e-6, 1e-4, Eigen::Vector3d::Constant(1e-3 * kG), true);
    m.gyro.white_density = 0.1 / 60 * kDeg;
    m.gyro.bias_instability = 1.0 / 3600 * kDeg;
    m.gyro.rrw = 1e-6 * kDeg;
    m.gyro.full_scale = 490 * kDeg;
    m.accel.white_density = 50e-6 * kG;
    m.accel.bias_instability = 5e-6 * kG;
    m.accel.rrw = 2e-6 * kG;
    m.accel.full_scale = 10 * kG;
    m.rate_hz = 400;
    return m;
  }
  throw InputError("imu preset", "unknown preset '" + name + "' (mpu9150, tactical, ideal)");
}

ImuRecord SimulateImu(const ImuTrajectory& traj, const ImuModel& m, uint64_t seed) {
  PANOPTES_INPUT_CHECK(m.rate_hz > 0, "imu model", "rate " << m.rate_hz << " Hz must be > 0");
  const double dt = 1.0 / m.rate_hz;
  const size_t n = size_t(std::floor(traj.Duration() * m.rate_hz)) + 1;
  ImuRecord rec;
  rec.samples.resize(n);
  rec.truth.resize(n);
  rec.gyro_bias.resize(n);
  rec.accel_bias.resize(n);
  for (size_t k = 0; k < n; ++k) rec.truth[k] = traj.At(double(k) * dt);

  for (int triad = 0; triad < 2; ++triad) {
    const TriadErrors& e = triad == 0 ? m.gyro : m.accel;
    const CounterRng rng(seed, CounterRng::StreamId(triad == 0 ? "imu/gyro" : "imu/accel"));
    std::vector<double> T;
    double s_gm;
    FlickerTerms(e, &T, &s_gm);
    const double s_white = DensityToSampleSigma(e.white_density, m.rate_hz);
    const double s_rw = e.rrw * std::sqrt(dt);
    const Eigen::Matrix3d A = (Eigen::Vector3d::Ones() + e.scale_error).asDiagonal() * e.misalignment;
    for (int axis = 0; axis < 3; ++axis) {
      // Sequential state: Gauss–Markov terms (stationary start) and the random walk.
      std::vector<double> gm(T.size()), phi(T.size()), drive(T.size());
      for (size_t j = 0; j < T.size(); ++j) {
        phi[j] = std::exp(-dt / T[j]);
        drive[j] = s_gm * std::sqrt(1 - phi[j] * phi[j]);
        gm[j] = s_gm * rng.Normal(1000 + j, axis, 0);
      }
      double rw = 0;
      // The sample's normals, drawn in Box–Muller pairs: [0] white, [1] rate random walk,
      // [2 + j] Gauss–Markov term j.
      std::vector<double> z(2 + T.size() + 1);
      for (size_t k = 0; k < n; ++k) {
        for (size_t p = 0; 2 * p < 2 + T.size(); ++p) rng.NormalPair(2000 + p, axis, k, &z[2 * p], &z[2 * p + 1]);
        const double dT = m.temperature_ramp_K_per_s * double(k) * dt;  // T(t) - T(0)
        double b = e.turn_on_bias[axis] + rw + e.bias_temp_coeff * dT;
        for (size_t j = 0; j < T.size(); ++j) {
          b += gm[j];
          gm[j] = phi[j] * gm[j] + drive[j] * z[2 + j];
        }
        rw += s_rw * z[1];
        const Eigen::Vector3d& truth = triad == 0 ? rec.truth[k].omega_imu : rec.truth[k].f_imu;
        double v = A.row(axis).dot(truth) + b + s_white * z[0];
        if (e.full_scale > 0 && std::abs(v) > e.full_scale) {
          v = std::copysign(e.full_scale, v);
          rec.samples[k].saturated = true;
        }
        if (e.lsb > 0) v = std::round(v / e.lsb) * e.lsb;
        (triad == 0 ? rec.samples[k].gyro : rec.samples[k].accel)[axis] = v;
        (triad == 0 ? rec.gyro_bias[k] : rec.accel_bias[k])[axis] = b;
      }
    }
  }
  for (size_t k = 0; k < n; ++k) rec.samples[k].t_ns = int64_t(std::llround(double(k) * 1e9 / m.rate_hz));
  return rec;
}

void WriteEurocImu(const std::string& dir, const ImuRecord& r) {
  std::filesystem::create_directories(dir);
  io::WriteEurocImuCsv(dir + "/data.csv", r.samples);
  const std::string truth = dir + "/truth.csv";
  std::ofstream g(truth);
  PANOPTES_INPUT_CHECK(g.good(), truth, "cannot write file");
  g << "#timestamp [ns],w_true_x [rad s^-1],w_true_y [rad s^-1],w_true_z [rad s^-1],"
       "f_true_x [m s^-2],f_true_y [m s^-2],f_true_z [m s^-2],roll_true [rad],pitch_true [rad]\n";
  g.precision(17);
  for (size_t k = 0; k < r.samples.size(); ++k) {
    const auto& t = r.truth[k];
    const Eigen::Vector3d up = t.R_world_imu.transpose().col(2);  // world z in the IMU frame
    const Eigen::Vector2d level = imu::LevelFromGravity(up);  // eq. (4), core's one implementation
    g << r.samples[k].t_ns << "," << t.omega_imu.x() << "," << t.omega_imu.y() << "," << t.omega_imu.z() << "," << t.f_imu.x()
      << "," << t.f_imu.y() << "," << t.f_imu.z() << "," << level.x() << "," << level.y() << "\n";
  }
}

}  // namespace panoptes::sim
