#include "validation/imu_stage.h"

#include <cmath>
#include <filesystem>
#include <iomanip>
#include <sstream>

#include "core/common/counter_rng.h"
#include "core/common/error.h"
#include "core/imu/accel_calibration.h"
#include "core/imu/allan.h"
#include "core/imu/gyro_attitude.h"
#include "core/imu/record_checks.h"
#include "core/imu/turntable_pipeline.h"
#include "sim/imu_simulator.h"
#include "validation/plots.h"
#include "core/common/units.h"

namespace panoptes::validation {
namespace {


std::string Fmt(double v, int prec = 3) {
  std::ostringstream os;
  os << std::setprecision(prec) << v;
  return os.str();
}

// Timestamps (s) and one triad's readings of a simulated record, as a real recording gives them.
void Readings(const sim::ImuRecord& rec, bool accel, std::vector<double>* t, std::vector<Eigen::Vector3d>* v) {
  t->clear();
  v->clear();
  for (const auto& s : rec.samples) {
    t->push_back(s.t_ns * 1e-9);
    v->push_back(accel ? s.accel : s.gyro);
  }
}

// The true gravity direction (units of g0) at the middle of each static interval, for scoring.
std::vector<Eigen::Vector3d> TrueGravityAt(const sim::ImuRecord& rec, const std::vector<imu::StaticPosition>& positions,
                                           double g0) {
  std::vector<Eigen::Vector3d> out;
  const double dt = (rec.samples[1].t_ns - rec.samples[0].t_ns) * 1e-9;
  for (const auto& p : positions) {
    const size_t mid = size_t(std::lround(0.5 * (p.t0_s + p.t1_s) / dt));
    out.push_back(rec.truth[std::min(mid, rec.truth.size() - 1)].f_imu / g0);
  }
  return out;
}

// The accelerometer pipeline of `calibrate accel` on a simulated record: the calibration sees
// only the readings.
imu::AccelRecordSummary CalibrateAccelRecord(const sim::ImuRecord& rec, imu::AccelMethod method, imu::AccelModel model,
                                             double g0) {
  std::vector<double> t;
  std::vector<Eigen::Vector3d> a;
  Readings(rec, true, &t, &a);
  imu::AccelRecordOptions o;
  o.method = method;
  o.model = model;
  o.gravity = g0;
  return imu::CalibrateAccelFromRecord(t, a, o);
}

// The warning ExtractNoiseTerms gave about a term, or "".
std::string Warning(const imu::NoiseTerms& t, const std::string& name) {
  for (const auto& w : t.warnings)
    if (w.rfind(name, 0) == 0) return w;
  return "";
}

// The bias a record actually carried over the samples an estimate used, [first, first + n):
// every bias estimate is scored against this, one way for every method.
Eigen::Vector3d CarriedBias(const std::vector<Eigen::Vector3d>& bias, size_t first, size_t n) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (size_t i = first; i < first + n && i < bias.size(); ++i) sum += bias[i];
  return sum / double(std::max<size_t>(1, std::min(n, bias.size() - std::min(first, bias.size()))));
}

// The samples of `rec` inside the static intervals (the data a static calibration used).
Eigen::Vector3d CarriedBiasAtPositions(const std::vector<Eigen::Vector3d>& bias, const sim::ImuRecord& rec,
                                       const std::vector<imu::StaticPosition>& positions) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  size_t n = 0;
  for (const auto& p : positions)
    for (size_t i = 0; i < rec.samples.size(); ++i) {
      const double t = rec.samples[i].t_ns * 1e-9;
      if (t >= p.t0_s && t <= p.t1_s) sum += bias[i], ++n;
    }
  return sum / double(std::max<size_t>(1, n));
}

}  // namespace

bool ImuStageOptions::IsValid(std::string* why) const {
  std::ostringstream os;
  if (!(allan_hours > 0 && allan_hours <= 100)) os << "allan_hours = " << allan_hours << " must be in (0, 100]";
  else if (!(allan_rate_hz >= 1 && allan_rate_hz <= 10000)) os << "allan_rate_hz = " << allan_rate_hz << " must be in [1, 10000]";
  else if ((plots || write_data) && out_dir.empty()) os << "out_dir is empty but plots or data are to be written";
  else return true;
  if (why) *why = os.str();
  return false;
}

nlohmann::json ScoreNoiseTerm(double estimate, double std, double truth, const std::string& unresolved_reason) {
  if (!(estimate > 0) || !(std > 0) || !std::isfinite(estimate) || !std::isfinite(std) || !(truth > 0))
    return {{"value", nullptr}, {"std", nullptr}, {"rel_err", nullptr}, {"err_sigma", nullptr},
            {"unresolved", unresolved_reason.empty() ? "not identifiable from this record" : unresolved_reason}};
  return {{"value", estimate}, {"std", std}, {"rel_err", estimate / truth - 1}, {"err_sigma", std::abs(estimate - truth) / std}};
}

ImuStageResult RunImuStage(const ImuStageOptions& o) {
  std::string why;
  PANOPTES_CHECK_MSG(o.IsValid(&why), why);
  namespace fs = std::filesystem;
  ImuStageResult result;
  const sim::ImuModel model = sim::ImuPreset(o.preset, StreamSeed(o.seed, "imu/device"));
  const double g0 = model.gravity;
  auto& m = result.metrics;
  auto& rep = result.report_lines;
  rep.push_back("## IMU (docs/method.md 2-4), preset `" + o.preset + "`");
  rep.push_back("");

  // 1. Accelerometer: 20 random static positions joined by rotations (arbitrary-positions fit,
  //    full model), and a 6-position jig with 0.2 deg face errors (eq. 1-2).
  const auto tumble_traj = sim::MakeTumble(30, 8.0, 2.0, o.seed, g0);
  const auto tumble_rec = sim::SimulateImu(*tumble_traj, model, StreamSeed(o.seed, "imu/tumble"));
  const auto tumble_cal = CalibrateAccelRecord(tumble_rec, imu::AccelMethod::kArbitrary, imu::AccelModel::kFull, g0);
  const auto& positions = tumble_cal.positions;
  const auto& accel = tumble_cal.calibration;
  result.model = model;
  result.accel = accel;
  const std::vector<Eigen::Vector3d> tumble_gravity = TrueGravityAt(tumble_rec, positions, g0);
  const Eigen::Vector3d true_scale = Eigen::Vector3d::Ones() + model.accel.scale_error;
  const Eigen::Vector3d scale_rel = (accel.scale.array() / true_scale.array() - 1).matrix();
  // Truth: the bias the sensor carried at the positions used (turn-on + instability + walk).
  const Eigen::Vector3d bias_err = accel.bias - CarriedBiasAtPositions(tumble_rec.accel_bias, tumble_rec, positions);
  // The fit's T (unit upper-triangular) against the simulator's sensor matrix diag(1+s) M:
  // T K = diag(1+s) M with K diagonal gives T = diag(1+s) M diag(1+s)^-1 (like with like).
  const Eigen::Matrix3d S = (Eigen::Vector3d::Ones() + model.accel.scale_error).asDiagonal();
  const Eigen::Matrix3d T_true = S * model.accel.misalignment * S.inverse();

  const auto jig = sim::MakeJig6(10.0, 3.0, 0.2 * kDeg, StreamSeed(o.seed, "imu/jig6_faces"), g0);
  const auto jig_rec = sim::SimulateImu(*jig, model, StreamSeed(o.seed, "imu/jig6"));
  // The operator knows only which face is up: the pipeline assigns each interval its axis.
  const auto jig_cal = CalibrateAccelRecord(jig_rec, imu::AccelMethod::kKnownPositions, imu::AccelModel::kDiagonal, g0);
  const auto& jig_pos = jig_cal.positions;
  const auto& accel6 = jig_cal.calibration;
  const Eigen::Vector3d bias6_err = accel6.bias - CarriedBiasAtPositions(jig_rec.accel_bias, jig_rec, jig_pos);
  const Eigen::Vector3d scale6_rel = (accel6.scale.array() / true_scale.array() - 1).matrix();

  // Levelling (eq. 4) at the tumble positions with the calibrated accelerometer; roll is
  // undefined near pitch +-90 deg, so positions steeper than 60 deg are left out.
  double level_err = 0;
  int level_n = 0;
  for (size_t i = 0; i < positions.size(); ++i) {
    const auto& p = positions[i];
    const Eigen::Vector2d tru = imu::LevelFromGravity(tumble_gravity[i]);
    if (std::abs(tru.y()) > 60 * kDeg) continue;
    const Eigen::Vector2d est = imu::LevelFromGravity(accel.Apply(p.mean_reading));
    level_err = std::max(level_err, (est - tru).cwiseAbs().maxCoeff() / kDeg);
    ++level_n;
  }

  // 2. Gyro: bias from the first hold, scale from a turntable (+-90 deg at 30 deg/s per axis)
  //    with the turns detected in the rates, as `calibrate gyro` does.
  const auto table = sim::MakeTurntable(30 * kDeg, 90 * kDeg, 5.0, g0);
  const auto table_rec = sim::SimulateImu(*table, model, StreamSeed(o.seed, "imu/turntable"));
  std::vector<double> t;
  std::vector<Eigen::Vector3d> w;
  Readings(table_rec, false, &t, &w);
  imu::TurntableOptions to;
  to.turn_angle_rad = 90 * kDeg;
  to.init_s = 4.5;
  const imu::TurntableSummary turntable = imu::CalibrateGyroTurntable(t, w, to);  // as `calibrate gyro` does
  const imu::RestStatistics& rest = turntable.rest;
  const Eigen::Vector3d& gyro_bias = rest.mean;
  const Eigen::Vector3d gyro_bias_err = gyro_bias - CarriedBias(table_rec.gyro_bias, 0, rest.samples);
  const auto& segs = turntable.segments;
  const Eigen::Vector3d& gyro_scale = turntable.scale;
  const Eigen::Vector3d& gyro_scale_std = turntable.scale_std;
  // The diagonal of the true gyro matrix diag(1+s) M (M has a unit diagonal).
  const Eigen::Vector3d gyro_true_scale = Eigen::Vector3d::Ones() + model.gyro.scale_error;
  const Eigen::Vector3d gyro_scale_rel = (gyro_scale.array() / gyro_true_scale.array() - 1).matrix();

  // 3. Allan analysis of a long static gyro record (x axis).
  sim::ImuModel allan_model = model;
  allan_model.rate_hz = o.allan_rate_hz;
  allan_model.gyro.lsb = 0;  // quantisation at this LSB would dominate the shortest taus
  const auto stat = sim::SimulateImu(*sim::MakeStatic(Eigen::Matrix3d::Identity(), o.allan_hours * 3600, g0),
                                     allan_model, StreamSeed(o.seed, "imu/allan_static"));
  std::vector<double> y;
  y.reserve(stat.samples.size());
  for (const auto& s : stat.samples) y.push_back(s.gyro.x() / kDeg);  // deg/s
  imu::AllanOptions ao;
  ao.tau0_s = 1.0 / o.allan_rate_hz;
  const auto adev = imu::ComputeAllan(y, ao);
  const auto terms = imu::ExtractNoiseTerms(adev);
  const double N_true = model.gyro.white_density / kDeg, B_true = model.gyro.bias_instability / kDeg,
               K_true = model.gyro.rrw / kDeg;

  // 4. Mahony filter on the flight profile with the calibrated accelerometer and gyro scale; the
  //    gyro bias of this power-on is measured in the 20 s pre-flight rest (a MEMS gyro's bias
  //    differs between power-ons by ~2 B: the slow part of its flicker).
  const sim::FlightTrajectory flight(200.0, g0, 20.0);
  const auto fl = sim::SimulateImu(flight, model, StreamSeed(o.seed, "imu/flight"));
  std::vector<rig::ImuSample> corrected = fl.samples;
  for (auto& smp : corrected) smp.gyro = smp.gyro.cwiseQuotient(gyro_scale), smp.accel = accel.Apply(smp.accel);
  const auto track = imu::TrackAttitude(corrected, flight.ground_s() - 1.0, g0, "imu stage flight");
  double sq_roll = 0, sq_pitch = 0;
  int nf = 0;
  for (size_t k = 0; k < fl.samples.size(); ++k) {
    if (fl.truth[k].t_s < flight.ground_s()) continue;  // scored in flight
    const Eigen::Vector3d up = fl.truth[k].R_world_imu.transpose().col(2);
    const Eigen::Vector2d truth = imu::LevelFromGravity(up);
    const Eigen::Vector2d est = imu::LevelFromGravity(track[k].q_world_imu.conjugate() * Eigen::Vector3d::UnitZ());
    sq_roll += std::pow((est.x() - truth.x()) / kDeg, 2);
    sq_pitch += std::pow((est.y() - truth.y()) / kDeg, 2);
    ++nf;
  }

  m = {{"preset", o.preset},
       {"accel_scale_rel_err", scale_rel.cwiseAbs().maxCoeff()},
       {"accel_bias_err", bias_err.cwiseAbs().maxCoeff()},
       {"accel_static_intervals", positions.size()},  // the tumble holds 31 positions
       {"accel_scale_rel_err_6pos", scale6_rel.cwiseAbs().maxCoeff()},
       {"accel_bias_err_6pos", bias6_err.cwiseAbs().maxCoeff()},
       {"accel_scale_err_sigma_6pos", ((accel6.scale - true_scale).cwiseAbs().array() / accel6.scale_std.array()).maxCoeff()},
       {"accel_bias_err_sigma_6pos", (bias6_err.cwiseAbs().array() / accel6.bias_std.array()).maxCoeff()},
       {"accel_bias_err_sigma", (bias_err.cwiseAbs().array() / accel.bias_std.array()).maxCoeff()},
       {"accel_scale_err_sigma",
        ((accel.scale - true_scale).cwiseAbs().array() / accel.scale_std.array()).maxCoeff()},
       {"accel_scale_std_rel", (accel.scale_std.array() / accel.scale.array()).maxCoeff()},
       {"accel_bias_std", accel.bias_std.maxCoeff()},
       {"accel_misalignment_err", (accel.misalignment - T_true).cwiseAbs().maxCoeff()},
       {"gyro_scale_rel_err", gyro_scale_rel.cwiseAbs().maxCoeff()},
       {"gyro_scale_err_sigma",
        ((gyro_scale - gyro_true_scale).cwiseAbs().array() / gyro_scale_std.array()).maxCoeff()},
       {"gyro_turns_detected", segs.size()},
       {"gyro_bias_err_dps", gyro_bias_err.cwiseAbs().maxCoeff() / kDeg},
       {"gyro_bias_std_dps", rest.sigma.maxCoeff() / std::sqrt(double(rest.samples)) / kDeg},
       // Allan noise terms (deg/s units), each {value, std, rel_err, err_sigma} or nulls with
       // the reason it is unresolved.
       {"allan_arw_dps_per_sqrt_hz", ScoreNoiseTerm(terms.arw, terms.arw_std, N_true, Warning(terms, "angle random walk"))},
       {"allan_bias_instability_dps",
        ScoreNoiseTerm(terms.bias_instability, terms.bias_instability_std, B_true, Warning(terms, "bias instability"))},
       {"allan_rrw_dps_per_sqrt_s", ScoreNoiseTerm(terms.rrw, terms.rrw_std, K_true, Warning(terms, "rate random walk"))},
       {"allan_sensor", o.preset + " gyro x at " + Fmt(o.allan_rate_hz) + " Hz with quantisation off (the preset's LSB "
                        "would dominate the shortest taus)"},
       {"level_err_max_deg", level_err},
       {"roll_rms_err_deg", std::sqrt(sq_roll / nf)},
       {"pitch_rms_err_deg", std::sqrt(sq_pitch / nf)},
       {"allan_warnings", terms.warnings}};
  rep.push_back("| quantity | estimate error |");
  rep.push_back("|---|---|");
  rep.push_back("| accel scale (\\|g\\| fit, full model) | " + Fmt(100 * scale_rel.cwiseAbs().maxCoeff()) + " % |");
  rep.push_back("| accel bias (\\|g\\| fit) | " + Fmt(bias_err.cwiseAbs().maxCoeff() * 1e3 / g0) + " mg |");
  rep.push_back("| accel scale (6-position jig, eq. 1-2, 0.2 deg face errors) | " +
                Fmt(100 * scale6_rel.cwiseAbs().maxCoeff()) + " % |");
  rep.push_back("| gyro scale (turntable, eq. 3) | " + Fmt(100 * gyro_scale_rel.cwiseAbs().maxCoeff()) + " % |");
  // Each Allan term as it was scored: error and reported sd, or unresolved (never -100 %).
  auto term_cell = [](const nlohmann::json& t) {
    if (t["rel_err"].is_null()) return std::string("unresolved");
    return Fmt(100 * t["rel_err"].get<double>()) + " % (sd " +
           Fmt(100 * t["std"].get<double>() / (t["value"].get<double>() / (1 + t["rel_err"].get<double>())), 2) + " %)";
  };
  rep.push_back("| ARW / bias instability / RRW (Allan, " + Fmt(o.allan_hours) + " h, " + Fmt(o.allan_rate_hz) +
                " Hz, quantisation off) | " + term_cell(m["allan_arw_dps_per_sqrt_hz"]) + " / " +
                term_cell(m["allan_bias_instability_dps"]) + " / " + term_cell(m["allan_rrw_dps_per_sqrt_s"]) + " |");
  rep.push_back("| levelling, eq. (4), max over " + std::to_string(level_n) + " positions (|pitch| <= 60 deg) | " + Fmt(level_err) + " deg |");
  rep.push_back("| Mahony roll / pitch RMS on the flight profile | " + Fmt(std::sqrt(sq_roll / nf)) + " / " +
                Fmt(std::sqrt(sq_pitch / nf)) + " deg |");

  if (o.write_data && !o.out_dir.empty()) {
    sim::WriteEurocImu((fs::path(o.out_dir) / "imu" / "tumble" / "mav0" / "imu0").string(), tumble_rec);
    sim::WriteEurocImu((fs::path(o.out_dir) / "imu" / "flight" / "mav0" / "imu0").string(), fl);
  }
  if (o.plots && !o.out_dir.empty()) {
    const std::string png = (fs::path(o.out_dir) / "plots" / "imu_allan_deviation.png").string();
    plots::Series meas{"measured OADEV (gyro x)", adev.tau_s, adev.dev, {31, 119, 180}};
    plots::Series lo{"68 % interval", adev.tau_s, adev.dev_lo, {174, 199, 232}};
    plots::Series hi{"", adev.tau_s, adev.dev_hi, {174, 199, 232}};
    plots::Series fit{"fitted model", adev.tau_s, {}, {214, 39, 40}}, truth{"configured truth", adev.tau_s, {}, {44, 160, 44}};
    for (double tau : adev.tau_s) {
      double v = 0;
      for (const auto& l : terms.lines) v += std::pow(l.coefficient * std::pow(tau, l.slope), 2);
      fit.y.push_back(std::sqrt(v));
      truth.y.push_back(std::sqrt(N_true * N_true / tau + std::pow(0.664 * B_true, 2) + K_true * K_true * tau / 3));
    }
    // Each fitted line over the taus where it carries at least a tenth of the model.
    std::vector<plots::Series> all = {meas, lo, hi, fit, truth};
    const plots::Rgb line_colors[] = {{148, 103, 189}, {255, 127, 14}, {140, 86, 75}, {227, 119, 194}};
    for (size_t k = 0; k < terms.lines.size(); ++k) {
      const auto& l = terms.lines[k];
      const char* name = l.slope < -0.75 ? "quantisation" : l.slope < -0.25 ? "ARW" : l.slope < 0.25 ? "bias instability" : "RRW";
      plots::Series line{std::string("fitted ") + name + " (slope " + Fmt(l.slope, 2) + ")", {}, {}, line_colors[k % 4]};
      for (size_t i = 0; i < adev.tau_s.size(); ++i) {
        const double v = l.coefficient * std::pow(adev.tau_s[i], l.slope);
        if (v * v >= 0.1 * fit.y[i] * fit.y[i]) line.x.push_back(adev.tau_s[i]), line.y.push_back(v);
      }
      if (line.x.size() >= 2) all.push_back(line);
    }
    plots::LogLog(png, "Gyro Allan deviation, " + o.preset + " (" + Fmt(o.allan_hours) + " h static)", "tau (s)",
                  "Allan deviation (deg/s)", all);
    result.plot_files.push_back(png);
  }
  return result;
}

}  // namespace panoptes::validation
