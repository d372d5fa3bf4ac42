#include <cstdio>
#include <fstream>
#include <memory>

#include <nlohmann/json.hpp>

#include "core/io/files.h"
#include "core/common/error.h"
#include "core/imu/allan.h"
#include "core/io/columns.h"
#include "validation/cli/commands.h"

namespace panoptes::cli {

void RegisterAllan(CLI::App& app) {
  struct Opts {
    std::string input, json, data = "freq", stat = "oadev", taus = "octave", time_unit;
    int column = -1;
    double rate_hz = 0, tau_max_s = 0;
  };
  auto o = std::make_shared<Opts>();
  auto* cmd = app.add_subcommand("allan", "Allan-family deviation of a rate (frequency) or angle (phase) record, "
                                          "with EDF confidence intervals and, for rate data, the IMU noise terms.");
  cmd->add_option("--input", o->input, "whitespace or CSV file; '#' lines skipped")->required();
  cmd->add_option("--column", o->column, "0-based column holding the data (default: the last)");
  cmd->add_option("--rate", o->rate_hz, "sample rate, Hz; without it column 0 holds timestamps")
      ->check(Positive());
  cmd->add_option("--time-unit", o->time_unit, "unit of the timestamps in column 0: s | ms | us | ns (default: the "
                                               "header's, e.g. EuRoC's '#timestamp [ns]', else s)")
      ->check(CLI::IsMember({"s", "ms", "us", "ns"}));
  cmd->add_option("--data", o->data, "freq (rate, e.g. deg/s) | phase (angle, e.g. deg)")->capture_default_str()
      ->check(CLI::IsMember({"freq", "phase"}));
  cmd->add_option("--stat", o->stat, "adev | oadev | mdev | tdev | hdev | ohdev")->capture_default_str();
  cmd->add_option("--taus", o->taus, "octave | decade | all")->capture_default_str()
      ->check(CLI::IsMember({"octave", "decade", "all"}));
  cmd->add_option("--tau-max", o->tau_max_s, "longest averaging time wanted, seconds (default: as long as the record "
                                            "allows); a record too short for it gives a warning")
      ->check(Positive());
  cmd->add_option("--json", o->json, "output JSON: tau, dev, n, edf, dev_lo, dev_hi; for rate data arw_u_per_sqrt_hz, "
                                     "bias_instability_u, rrw_u_per_sqrt_s, quantization_u_s (u = the input's unit) and "
                                     "their standard deviations (*_std_*)")
      ->required();
  cmd->callback([o] {
    imu::AllanOptions ao;
    ao.statistic = imu::AllanStatisticFromName(o->stat);
    ao.data = o->data == "phase" ? imu::AllanData::kPhase : imu::AllanData::kFrequency;
    ao.max_tau_s = o->tau_max_s;
    ao.taus = o->taus == "all" ? imu::TauSet::kAll : o->taus == "decade" ? imu::TauSet::kDecade : imu::TauSet::kOctave;
    io::UniformSeriesOptions so;
    so.value_column = o->column;
    so.rate_hz = o->rate_hz;
    if (!o->time_unit.empty()) {
      so.has_time_unit = true;
      so.time_unit = io::TimeUnitFromName(o->time_unit, "--time-unit");
    }
    RequireValid(so, "--column/--rate");
    const io::UniformSeries series = io::ReadUniformSeries(o->input, so);
    const std::vector<double>& y = series.values;
    ao.tau0_s = series.tau0_s;
    RequireValid(ao, o->input);
    const auto r = imu::ComputeAllan(y, ao);
    nlohmann::json j = {{"statistic", o->stat}, {"data", o->data}, {"tau0_s", ao.tau0_s}, {"samples", y.size()},
                        {"column", series.value_column}, {"tau", r.tau_s},
                        {"dev", r.dev}, {"n", r.n}, {"edf", r.edf}, {"dev_lo", r.dev_lo}, {"dev_hi", r.dev_hi},
                        {"warnings", r.warnings}};
    if (ao.data == imu::AllanData::kFrequency) {
      imu::AllanResult oadev = r;
      if (ao.statistic != imu::AllanStatistic::kOadev) {
        imu::AllanOptions oo = ao;
        oo.statistic = imu::AllanStatistic::kOadev;
        oadev = imu::ComputeAllan(y, oo);
      }
      const auto t = imu::ExtractNoiseTerms(oadev);
      // A term the record does not resolve is null (its warning says why).
      auto num = [](double v, double term) {
        return std::isfinite(v) && term > 0 ? nlohmann::json(v) : nlohmann::json(nullptr);
      };
      j["arw_u_per_sqrt_hz"] = num(t.arw, t.arw);
      j["arw_std_u_per_sqrt_hz"] = num(t.arw_std, t.arw);
      j["bias_instability_u"] = num(t.bias_instability, t.bias_instability);
      j["bias_instability_std_u"] = num(t.bias_instability_std, t.bias_instability);
      j["bias_instability_tau_s"] = t.bias_instability_tau_s;
      j["rrw_u_per_sqrt_s"] = num(t.rrw, t.rrw);
      j["rrw_std_u_per_sqrt_s"] = num(t.rrw_std, t.rrw);
      j["quantization_u_s"] = num(t.quantization, t.quantization);
      j["quantization_std_u_s"] = num(t.quantization_std, t.quantization);
      for (const auto& w : t.warnings) j["warnings"].push_back(w);
    }
    for (const auto& w : j["warnings"]) std::fprintf(stderr, "panoptes: warning: %s: %s\n", o->input.c_str(), w.get<std::string>().c_str());
    io::WriteTextFile(o->json, j.dump(2) + "\n");
  });
}

}  // namespace panoptes::cli
