#include "validation/campaign.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <optional>
#include <set>
#include <sstream>

#include "core/common/counter_rng.h"
#include "core/common/error.h"
#include "core/io/yaml_strict.h"
#include "validation/imu_stage.h"
#include "validation/intrinsics_stage.h"
#include "validation/pano_stage.h"
#include "validation/rig_stage.h"
#include "validation/scenario.h"
#include "core/common/units.h"
#include "core/common/statistics.h"

namespace panoptes::validation {
namespace fs = std::filesystem;
namespace {

const std::vector<std::string> kStageOrder = {"intrinsics", "imu", "rig", "pano"};

// What one trial runs: the scenario and every stage's options, with the calibration errors
// the pano stage's estimated rig carries when the rig stage does not run.
struct TrialSetup {
  Scenario scenario;
  IntrinsicsStageOptions intrinsics;
  ImuStageOptions imu;
  RigStageOptions rig;
  PanoStageOptions pano;
  double principal_point_px = 0, focal_rel = 0, extrinsic_rot_arcmin = 0, cam_imu_arcmin = 0, attitude_arcmin = 0;
  bool truth_depth = false;
};

double Number(const std::string& name, const std::string& value, double lo, double hi) {
  double v = 0;
  size_t used = 0;
  try {
    v = std::stod(value, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  PANOPTES_INPUT_CHECK(used == value.size() && std::isfinite(v), "campaign parameter " + name, "'" << value << "' is not a number");
  PANOPTES_INPUT_CHECK(v >= lo && v <= hi, "campaign parameter " + name, value << " is outside " << lo << ".." << hi);
  return v;
}
int Integer(const std::string& name, const std::string& value, int lo, int hi) {
  const double v = Number(name, value, lo, hi);
  PANOPTES_INPUT_CHECK(v == std::floor(v), "campaign parameter " + name, "'" << value << "' is not an integer");
  return int(v);
}

// One place for what every named parameter does (CampaignParameterNames' manual).
void Apply(const std::string& name, const std::string& value, TrialSetup* t) {
  if (name == "views") t->scenario.poses.views = Integer(name, value, 4, 100);
  else if (name == "pose_plan") {
    PANOPTES_INPUT_CHECK(value == "cover" || value == "one_sided", "campaign parameter pose_plan", "'" << value << "' is not cover or one_sided");
    t->scenario.poses.plan = value == "cover" ? sim::PosePlan::kCoverFrame : sim::PosePlan::kOneSided;
  } else if (name == "image_noise_scale") {
    const double k = Number(name, value, 0, 100);
    for (auto& c : t->scenario.cameras) c.sensor.read_noise_e *= k, c.sensor.netd_K *= k;
  } else if (name == "imu_preset") {
    sim::ImuPreset(value, 0);  // throws for an unknown preset
    t->imu.preset = value;
  } else if (name == "allan_hours") t->imu.allan_hours = Number(name, value, 0.05, 24);
  else if (name == "roi_fov_deg") {
    t->pano.roi.fov_w_deg = Number(name, value, 5, 120);
    t->pano.roi.fov_h_deg = 0.75 * t->pano.roi.fov_w_deg;
  } else if (name == "range_points") t->pano.rangefinder_points = Integer(name, value, 3, 10000);
  else if (name == "rangefinder_noise_m") t->pano.rangefinder.noise_sigma_m = Number(name, value, 0, 10);
  else if (name == "lidar_noise_m") t->pano.lidar.range_sigma_m = Number(name, value, 0, 10);
  else if (name == "depth") {
    PANOPTES_INPUT_CHECK(value == "lidar" || value == "truth", "campaign parameter depth", "'" << value << "' is not lidar or truth");
    t->truth_depth = value == "truth";
  } else if (name == "principal_point_px") t->principal_point_px = Number(name, value, 0, 100);
  else if (name == "focal_rel") t->focal_rel = Number(name, value, 0, 0.5);
  else if (name == "extrinsic_rot_arcmin") t->extrinsic_rot_arcmin = Number(name, value, 0, 600);
  else if (name == "cam_imu_arcmin") t->cam_imu_arcmin = Number(name, value, 0, 600);
  else if (name == "attitude_arcmin") t->attitude_arcmin = Number(name, value, 0, 600);
  else {
    std::string known;
    for (const auto& n : CampaignParameterNames()) known += (known.empty() ? "" : ", ") + n;
    throw InputError("campaign parameter " + name, "unknown (known: " + known + ")");
  }
}

TrialSetup MakeSetup(const CampaignConfig& c, int trial, const std::string& scratch) {
  TrialSetup t;
  t.scenario = DefaultScenario(DefaultScenesDir(), c.quick);
  t.scenario.seed = c.TrialSeed(trial);
  if (!c.cameras.empty()) {
    std::vector<SimCamera> kept;
    for (const auto& name : c.cameras) kept.push_back(t.scenario.Camera(name));
    t.scenario.cameras = kept;
  }
  t.intrinsics.out_dir = scratch;
  t.intrinsics.write_images = t.intrinsics.plots = t.intrinsics.coverage_study = false;
  t.imu.seed = t.scenario.seed;
  t.imu.out_dir = scratch;
  t.imu.plots = t.imu.write_data = false;
  if (c.quick) t.imu.allan_hours = 1.0;
  t.rig.out_dir = scratch;
  t.rig.write_images = t.rig.plots = false;
  t.pano.out_dir = scratch;
  t.pano.write_images = t.pano.plots = t.pano.experiments = false;
  t.pano.flight = false;  // the still view with the true attitude (turned by the drawn error): the frames are cached
  if (c.quick) t.pano.roi.width = 512, t.pano.roi.height = 384;
  for (const auto& [name, value] : c.TrialParameters(trial)) Apply(name, value, &t);
  return t;
}

// A rotation drawn per axis with `sigma_rad`, from stream `name` of the trial.
Eigen::Vector3d DrawRotation(uint64_t seed, const std::string& name, double sigma_rad, bool z = true) {
  const CounterRng rng(seed, CounterRng::StreamId(name));
  return sigma_rad * Eigen::Vector3d(rng.Normal(0), rng.Normal(1), z ? rng.Normal(2) : 0.0);
}

// The pano stage's estimated rig without the rig stage: the truth with the setup's errors.
rig::Rig PerturbedRig(const TrialSetup& t) {
  rig::Rig r = t.scenario.TruthRig();
  const uint64_t seed = t.scenario.seed;
  for (auto& s : r.sensors) {
    if (s.kind == rig::SensorKind::kCamera && s.intrinsics) {
      const CounterRng rng(seed, CounterRng::StreamId("campaign/intrinsics/" + s.name));
      auto& p = s.intrinsics->params;
      p[camera::BrownConrady::kFx] *= 1 + t.focal_rel * rng.Normal(0);
      p[camera::BrownConrady::kFy] *= 1 + t.focal_rel * rng.Normal(1);
      p[camera::BrownConrady::kCx] += t.principal_point_px * rng.Normal(2);
      p[camera::BrownConrady::kCy] += t.principal_point_px * rng.Normal(3);
      if (s.name != t.scenario.rig.reference)
        s.T_rig_sensor.linear() =
            geometry::RotationFromVector(DrawRotation(seed, "campaign/extrinsics/" + s.name, t.extrinsic_rot_arcmin * kArcmin)) *
            s.T_rig_sensor.linear();
    }
    if (s.kind == rig::SensorKind::kImu)
      s.T_rig_sensor.linear() =
          geometry::RotationFromVector(DrawRotation(seed, "campaign/cam_imu", t.cam_imu_arcmin * kArcmin)) * s.T_rig_sensor.linear();
  }
  return r;
}

}  // namespace

const std::vector<std::string>& CampaignParameterNames() {
  static const std::vector<std::string> names = {"views", "pose_plan", "image_noise_scale", "imu_preset", "allan_hours",
                                                 "roi_fov_deg", "range_points", "rangefinder_noise_m", "lidar_noise_m", "depth",
                                                 "principal_point_px", "focal_rel", "extrinsic_rot_arcmin", "cam_imu_arcmin",
                                                 "attitude_arcmin"};
  return names;
}

void CampaignConfig::Validate(const std::string& source) const {
  PANOPTES_INPUT_CHECK(!stages.empty(), source, "no stages (intrinsics, imu, rig, pano)");
  for (const auto& s : stages)
    PANOPTES_INPUT_CHECK(std::count(kStageOrder.begin(), kStageOrder.end(), s), source, "unknown stage '" << s << "' (intrinsics, imu, rig, pano)");
  std::set<std::string> unique(stages.begin(), stages.end());
  PANOPTES_INPUT_CHECK(unique.size() == stages.size(), source, "a stage is named twice");
  auto has = [&](const std::string& s) { return unique.count(s) > 0; };
  PANOPTES_INPUT_CHECK(!has("rig") || (has("intrinsics") && has("imu")), source, "the rig stage needs the intrinsics and imu stages");
  PANOPTES_INPUT_CHECK(!has("rig") || cameras.empty(), source, "the rig stage calibrates every camera: leave 'cameras' empty");
  PANOPTES_INPUT_CHECK(trials >= 1 && trials <= 100000, source, "trials must be within 1..100000");
  PANOPTES_INPUT_CHECK(sweep_parameter.empty() == sweep_values.empty(), source, "a sweep needs a parameter and at least one value");
  PANOPTES_INPUT_CHECK(!parameters.count(sweep_parameter), source, "'" << sweep_parameter << "' is both fixed and swept");
  const auto scenario = DefaultScenario(DefaultScenesDir(), quick);
  for (const auto& c : cameras) scenario.Camera(c);
  if (has("rig") && has("pano"))
    for (const char* p : {"principal_point_px", "focal_rel", "extrinsic_rot_arcmin", "cam_imu_arcmin"})
      PANOPTES_INPUT_CHECK(!parameters.count(p) && sweep_parameter != p, source,
                           "'" << p << "' draws calibration errors for the pano stage without the rig stage; here the rig stage estimates them");
  for (int t = 0; t < TotalTrials(); t += trials) MakeSetup(*this, t, "");  // every value applies
}

int CampaignConfig::TotalTrials() const { return trials * int(std::max<size_t>(1, sweep_values.size())); }

std::map<std::string, std::string> CampaignConfig::TrialParameters(int trial) const {
  auto p = parameters;
  if (!sweep_parameter.empty()) p[sweep_parameter] = sweep_values.at(size_t(trial / trials));
  return p;
}

uint64_t CampaignConfig::TrialSeed(int trial) const { return StreamSeed(seed, "campaign/replicate", uint64_t(Replicate(trial))); }

nlohmann::json CampaignConfig::ToJson() const {
  nlohmann::json j = {{"stages", stages}, {"trials", trials}, {"seed", seed}, {"quick", quick}, {"cameras", cameras},
                      {"parameters", parameters}};
  if (!sweep_parameter.empty()) j["sweep"] = {{"parameter", sweep_parameter}, {"values", sweep_values}};
  return j;
}

CampaignConfig ReadCampaignConfig(const std::string& path) {
  const YAML::Node root = io::yaml::Load(path);
  io::yaml::CheckKeys(root, {"stages", "trials", "seed", "quick", "cameras", "parameters", "sweep"}, path);
  CampaignConfig c;
  try {
    if (root["stages"]) c.stages = root["stages"].as<std::vector<std::string>>();
    if (root["trials"]) c.trials = root["trials"].as<int>();
    if (root["seed"]) c.seed = root["seed"].as<uint64_t>();
    if (root["quick"]) c.quick = root["quick"].as<bool>();
    if (root["cameras"]) c.cameras = root["cameras"].as<std::vector<std::string>>();
    if (root["parameters"]) {
      PANOPTES_INPUT_CHECK(root["parameters"].IsMap(), path + ": parameters", "must be a mapping of name: value");
      for (const auto& kv : root["parameters"]) c.parameters[kv.first.as<std::string>()] = kv.second.as<std::string>();
    }
    if (root["sweep"]) {
      io::yaml::CheckKeys(root["sweep"], {"parameter", "values"}, path + ": sweep");
      c.sweep_parameter = io::yaml::Required<std::string>(root["sweep"], "parameter", path + ": sweep");
      c.sweep_values = io::yaml::Required<std::vector<std::string>>(root["sweep"], "values", path + ": sweep");
    }
  } catch (const YAML::Exception& e) {
    throw InputError(path, std::string("wrong type: ") + e.msg);
  }
  c.Validate(path);
  return c;
}

namespace {
// The trial's strings name its files relative to its scratch directory (which differs by rank).
void StripPrefix(nlohmann::json* j, const std::string& prefix) {
  if (j->is_string()) {
    std::string s = j->get<std::string>();
    for (size_t at; !prefix.empty() && (at = s.find(prefix)) != std::string::npos;) s.erase(at, prefix.size());
    *j = s;
  } else if (j->is_structured()) {
    for (auto& v : *j) StripPrefix(&v, prefix);
  }
}
}  // namespace

nlohmann::json RunTrial(const CampaignConfig& c, int trial, const std::string& scratch, PanoFrameCache* frames) {
  TrialSetup t = MakeSetup(c, trial, scratch);
  nlohmann::json j = {{"trial", trial}, {"replicate", c.Replicate(trial)}, {"seed", t.scenario.seed},
                      {"parameters", c.TrialParameters(trial)}};
  std::optional<IntrinsicsStageResult> intr;
  std::optional<ImuStageResult> imu;
  std::optional<RigStageResult> rig;
  for (const auto& stage : kStageOrder) {
    if (!std::count(c.stages.begin(), c.stages.end(), stage)) continue;
    try {
      if (stage == "intrinsics") {
        intr = RunIntrinsicsStage(t.scenario, t.intrinsics);
        j["intrinsics"] = intr->metrics;
      } else if (stage == "imu") {
        imu = RunImuStage(t.imu);
        j["imu"] = imu->metrics;
      } else if (stage == "rig") {
        rig = RunRigStage(t.scenario, RigInputsFrom(t.scenario, *intr, *imu), t.rig);
        for (const auto& [key, value] : rig->metrics.items()) j[key] = value;
      } else {
        PanoStageOptions po = t.pano;
        po.frame_cache = frames;
        const Eigen::Vector3d att = DrawRotation(t.scenario.seed, "campaign/attitude", t.attitude_arcmin * kArcmin, false);
        po.attitude_error_rad = att;
        const auto pano = RunPanoStage(t.scenario, rig ? rig->calibration.rig : PerturbedRig(t), po);
        j["pano"] = pano.metrics;
        j["pano"]["headline"] = t.truth_depth ? "true_depth" : "with_range";
        // No timings in a trial (they differ run to run): the ROI's frame rate and render times.
        j["pano"].erase("fps");
        for (auto& [key, variant] : j["pano"].items())
          if (variant.is_object()) variant.erase("roi_seconds");
      }
    } catch (const InputError& e) {
      j["failed"] = {{"stage", stage}, {"reason", e.what()}};
      break;
    } catch (const NumericalError& e) {
      j["failed"] = {{"stage", stage}, {"reason", std::string("numerical failure: ") + e.what()}};
      break;
    }
  }
  if (!scratch.empty()) StripPrefix(&j, (fs::path(scratch) / "").string());
  return j;
}

namespace {

// Every numeric leaf outside arrays, by its dotted path.
void Leaves(const nlohmann::json& j, const std::string& path, std::map<std::string, std::vector<double>>* values,
            std::map<std::string, int>* nulls) {
  if (j.is_object()) {
    for (const auto& [k, v] : j.items()) Leaves(v, path.empty() ? k : path + "." + k, values, nulls);
  } else if (j.is_number() && !j.is_boolean()) {
    (*values)[path].push_back(j.get<double>());
  } else if (j.is_null()) {
    (*values)[path];
    ++(*nulls)[path];
  }
}

nlohmann::json Describe(std::vector<double> v, int nulls) {
  nlohmann::json j = {{"n", v.size()}, {"nulls", nulls}};
  if (v.empty()) {
    for (const char* k : {"mean", "std", "p05", "p50", "p95", "min", "max"}) j[k] = nullptr;
    return j;
  }
  std::sort(v.begin(), v.end());
  double sum = 0;
  for (double x : v) sum += x;
  const double mean = sum / double(v.size());
  double sq = 0;
  for (double x : v) sq += (x - mean) * (x - mean);
  auto q = [&](double p) { return Quantile(v, p); };
  j["mean"] = mean;
  j["std"] = v.size() > 1 ? nlohmann::json(std::sqrt(sq / double(v.size() - 1))) : nlohmann::json(nullptr);
  j["p05"] = q(0.05), j["p50"] = q(0.5), j["p95"] = q(0.95), j["min"] = v.front(), j["max"] = v.back();
  return j;
}

// The estimators' errors over their own reported std, per trial: the intrinsics' parameters
// (signed) and the Allan terms (|err| / std).
std::map<std::string, std::vector<double>> Consistency(const std::vector<const nlohmann::json*>& trials) {
  std::map<std::string, std::vector<double>> z;
  for (const auto* t : trials) {
    if (t->contains("intrinsics"))
      for (const auto& [cam, m] : (*t)["intrinsics"].items()) {
        if (!m.contains("std") || !m["std"].is_object()) continue;
        for (const char* p : {"fx", "fy", "cx", "cy"})
          if (m["std"].contains(p) && m["std"][p].is_number() && m["std"][p].get<double>() > 0 && m.contains(p) && m.contains("truth"))
            z["intrinsics." + cam + "." + p].push_back((m[p].get<double>() - m["truth"][p].get<double>()) / m["std"][p].get<double>());
        static const char* kDist[] = {"k1", "k2", "p1", "p2", "k3"};
        if (!m["std"].contains("dist") || !m.contains("dist") || !m.contains("truth")) continue;
        for (int i = 0; i < 5; ++i)
          if (m["std"]["dist"][i].is_number() && m["std"]["dist"][i].get<double>() > 0)
            z["intrinsics." + cam + "." + kDist[i]].push_back((m["dist"][i].get<double>() - m["truth"]["dist"][i].get<double>()) /
                                                              m["std"]["dist"][i].get<double>());
      }
    if (t->contains("imu"))
      for (const char* term : {"allan_arw_dps_per_sqrt_hz", "allan_bias_instability_dps", "allan_rrw_dps_per_sqrt_s"}) {
        // const operator[] on a missing key is undefined behaviour (nlohmann's assert): look first.
        if (!(*t)["imu"].contains(term)) continue;
        const auto& a = (*t)["imu"][term];
        if (a.is_object() && a.contains("err_sigma") && a["err_sigma"].is_number()) z[std::string("imu.") + term].push_back(a["err_sigma"].get<double>());
      }
  }
  return z;
}

}  // namespace

nlohmann::json SummariseTrials(const CampaignConfig& c, const std::vector<nlohmann::json>& trials) {
  nlohmann::json s = {{"config", c.ToJson()}, {"trials", trials.size()}, {"groups", nlohmann::json::array()}};
  const int groups = int(std::max<size_t>(1, c.sweep_values.size()));
  nlohmann::json failures = nlohmann::json::object();
  for (int g = 0; g < groups; ++g) {
    std::vector<const nlohmann::json*> members;
    for (const auto& t : trials)
      if (t["trial"].get<int>() / c.trials == g) members.push_back(&t);
    std::map<std::string, std::vector<double>> values;
    std::map<std::string, int> nulls;
    int failed = 0;
    for (const auto* t : members) {
      for (const auto& stage : kStageOrder)
        if (t->contains(stage)) Leaves((*t)[stage], stage, &values, &nulls);
      if (t->contains("failed")) {
        ++failed;
        const std::string key = (*t)["failed"]["stage"].get<std::string>() + ": " + (*t)["failed"]["reason"].get<std::string>();
        failures[key] = failures.value(key, 0) + 1;
      }
    }
    nlohmann::json group = {{"trials", members.size()}, {"failed", failed}, {"metrics", nlohmann::json::object()}};
    if (!c.sweep_parameter.empty()) group["value"] = c.sweep_values[size_t(g)];
    for (auto& [path, v] : values) group["metrics"][path] = Describe(v, nulls[path]);
    // A calibrated estimator's error over its std is standard normal: the RMS over n trials
    // lies within sqrt(chi2(n)_{2.5 %, 97.5 %} / n) 95 % of the time.
    nlohmann::json cons = nlohmann::json::object();
    for (const auto& [name, z] : Consistency(members)) {
      const double n = double(z.size());
      double sq = 0;
      for (double x : z) sq += x * x;
      cons[name] = {{"n", z.size()}, {"rms_err_over_std", std::sqrt(sq / n)},
                    {"band95", n >= 3 ? nlohmann::json({std::sqrt(ChiSquareQuantile(0.025, n) / n),
                                                        std::sqrt(ChiSquareQuantile(0.975, n) / n)})
                                      : nlohmann::json(nullptr)}};
      if (n >= 3) {
        const double r = cons[name]["rms_err_over_std"], lo = cons[name]["band95"][0], hi = cons[name]["band95"][1];
        cons[name]["within_band"] = r >= lo && r <= hi;
      }
    }
    group["consistency"] = cons;
    s["groups"].push_back(group);
  }
  s["failures"] = failures;
  return s;
}

// ---------------------------------------------------------------------------------------------
// Error budget.

namespace {

const std::vector<std::pair<std::string, std::string>> kBudgetMetrics = {
    {"err_arcmin_p95", "ROI registration error p95 (arcmin)"},
    {"err_arcmin_median", "ROI registration error median (arcmin)"},
    {"near_err_arcmin_median", "near-zone median (arcmin)"},
    {"horizon_err_arcmin", "horizon error (arcmin)"}};

// Mean and std over a group of pano trials of each budget metric (of the headline variant).
nlohmann::json BudgetMetrics(const std::vector<nlohmann::json>& trials) {
  nlohmann::json out = nlohmann::json::object();
  for (const auto& [key, label] : kBudgetMetrics) {
    std::vector<double> v;
    int nulls = 0;
    for (const auto& t : trials) {
      if (!t.contains("pano")) continue;
      const auto& p = t["pano"];
      const auto& x = key == "horizon_err_arcmin" ? p[key] : p[p["headline"].get<std::string>()][key];
      if (x.is_number()) v.push_back(x.get<double>());
      else ++nulls;
    }
    const auto d = Describe(v, nulls);
    out[key] = {{"mean", d["mean"]}, {"std", d["std"]}, {"n", d["n"]}};
  }
  return out;
}

std::vector<nlohmann::json> RunGroup(CampaignConfig c, const std::string& scratch, PanoFrameCache* frames, int* done, int total,
                                     const std::function<void(int, int, const std::string&)>& progress, const std::string& what) {
  std::vector<nlohmann::json> out;
  for (int t = 0; t < c.TotalTrials(); ++t) {
    out.push_back(RunTrial(c, t, scratch, frames));
    if (progress) progress(++*done, total, what);
  }
  return out;
}

}  // namespace

nlohmann::json RunErrorBudget(const ErrorBudgetOptions& o, const std::string& scratch,
                              const std::function<void(int, int, const std::string&)>& progress) {
  CampaignConfig base;
  base.stages = {"pano"};
  base.trials = o.trials;
  base.seed = o.seed;
  base.quick = o.quick;
  base.parameters = o.pano_parameters;
  base.parameters["depth"] = "truth";  // every source off: the true rig, exact depth
  base.parameters["lidar_noise_m"] = "0";
  const int total = o.trials * int(o.sources.size() + 2 + o.inverse_values.size());
  int done = 0;
  // Every run renders the same frames (the replicates' seeds are common): render them once.
  PanoFrameCache frames;
  auto run = [&](const CampaignConfig& c, const std::string& what) {
    return BudgetMetrics(RunGroup(c, scratch, &frames, &done, total, progress, what));
  };
  nlohmann::json j = {{"trials_per_run", o.trials}, {"sources", nlohmann::json::array()}};
  j["metric_labels"] = nlohmann::json::object();
  for (const auto& [k, label] : kBudgetMetrics) j["metric_labels"][k] = label;
  j["none"] = run(base, "budget: no error source");
  CampaignConfig all = base;
  for (const auto& src : o.sources) {
    CampaignConfig c = base;
    for (const auto& [k, v] : src.parameters) c.parameters[k] = v, all.parameters[k] = v;
    c.Validate("error budget source " + src.name);
    j["sources"].push_back({{"name", src.name}, {"parameters", src.parameters}, {"over", src.over.empty() ? std::string("none") : src.over},
                            {"metrics", run(c, "budget: " + src.name)}});
  }
  j["all"] = {{"parameters", all.parameters}, {"metrics", run(all, "budget: all sources")}};
  // Each source's share of a metric: its excess over its baseline (no source, or the source it
  // is measured over), in quadrature (independent errors add in variance); with the root sum of
  // squares beside the all-on value as the check.
  nlohmann::json share = nlohmann::json::object();
  auto mean_of = [&](const std::string& source, const std::string& key) -> nlohmann::json {
    if (source == "none") return j["none"][key]["mean"];
    for (const auto& s : j["sources"])
      if (s["name"] == source) return s["metrics"][key]["mean"];
    return nullptr;
  };
  for (const auto& [key, label] : kBudgetMetrics) {
    const auto& none = j["none"][key]["mean"];
    std::vector<double> excess2;
    double sum2 = 0;
    for (const auto& s : j["sources"]) {
      const auto m = s["metrics"][key]["mean"], b = mean_of(s["over"].get<std::string>(), key);
      const double e = m.is_number() && b.is_number() ? std::max(0.0, m.get<double>() * m.get<double>() - b.get<double>() * b.get<double>()) : 0.0;
      excess2.push_back(e);
      sum2 += e;
    }
    nlohmann::json sh = nlohmann::json::object();
    for (size_t i = 0; i < excess2.size(); ++i)
      sh[j["sources"][i]["name"].get<std::string>()] = sum2 > 0 ? nlohmann::json(excess2[i] / sum2) : nlohmann::json(nullptr);
    share[key] = {{"shares", sh},
                  {"root_sum_square", none.is_number() ? nlohmann::json(std::sqrt(sum2 + none.get<double>() * none.get<double>())) : nlohmann::json(nullptr)},
                  {"all_on", j["all"]["metrics"][key]["mean"]}};
  }
  j["share"] = share;
  // The inverse question: the headline p95 against the parameter.
  nlohmann::json curve = nlohmann::json::array();
  for (double v : o.inverse_values) {
    CampaignConfig c = o.inverse_others_on ? all : base;
    std::ostringstream os;
    os << v;
    c.parameters[o.inverse_parameter] = os.str();
    c.Validate("error budget inverse sweep");
    const auto m = run(c, "budget: " + o.inverse_parameter + " " + os.str());
    curve.push_back({{"value", v}, {"p95_mean", m["err_arcmin_p95"]["mean"]}, {"p95_std", m["err_arcmin_p95"]["std"]}});
  }
  // The largest value whose mean p95 stays within the bound: linear interpolation across the
  // first crossing; null with the reason when the sweep does not bracket it.
  nlohmann::json answer = nullptr;
  std::string why;
  for (size_t i = 0; i < curve.size(); ++i) {
    const auto& p = curve[i]["p95_mean"];
    if (!p.is_number()) {
      why = "a run of the sweep has no p95";
      break;
    }
    if (p.get<double>() > o.inverse_bound_arcmin) {
      if (i == 0) why = "the bound is exceeded at the sweep's smallest value";
      else {
        const double x0 = curve[i - 1]["value"], x1 = curve[i]["value"], y0 = curve[i - 1]["p95_mean"], y1 = p;
        answer = x0 + (o.inverse_bound_arcmin - y0) * (x1 - x0) / (y1 - y0);
      }
      break;
    }
    if (i + 1 == curve.size()) why = "the bound holds over the whole sweep (the answer is beyond its largest value)";
  }
  j["inverse"] = {{"parameter", o.inverse_parameter}, {"bound_arcmin", o.inverse_bound_arcmin}, {"metric", "err_arcmin_p95"},
                  {"others", o.inverse_others_on ? "every other source on" : "no other source (true rig otherwise, true depth)"},
                  {"curve", curve}, {"largest_within_bound", answer}};
  if (answer.is_null()) j["inverse"]["why_null"] = why;
  return j;
}

std::vector<ErrorSource> ErrorSourcesFromDemo(const nlohmann::json& m) {
  auto fmt = [](double v) {
    std::ostringstream os;
    os << std::setprecision(4) << v;
    return os.str();
  };
  double pp2 = 0, f2 = 0;
  int n = 0;
  for (const auto& [name, cam] : m["intrinsics"].items()) {
    if (!cam.contains("cx_err_px")) continue;
    pp2 += 0.5 * (std::pow(cam["cx_err_px"].get<double>(), 2) + std::pow(cam["cy_err_px"].get<double>(), 2));
    f2 += 0.5 * (std::pow(cam["fx_rel_err"].get<double>(), 2) + std::pow(cam["fy_rel_err"].get<double>(), 2));
    ++n;
  }
  double rot2 = 0;
  int nr = 0;
  if (m.contains("rig"))
    for (const auto& [name, cam] : m["rig"].items())
      if (cam.is_object() && cam.contains("rot_err_deg")) rot2 += std::pow(cam["rot_err_deg"].get<double>() * 60, 2), ++nr;
  std::vector<ErrorSource> s;
  // Per-axis sigmas from the RMS of the measured errors (a 3-D rotation error's norm has 3
  // axes' variance; the attitude's roll and pitch 2).
  if (n) s.push_back({"intrinsics", {{"principal_point_px", fmt(std::sqrt(pp2 / n))}, {"focal_rel", fmt(std::sqrt(f2 / n))}}});
  if (nr) s.push_back({"extrinsics", {{"extrinsic_rot_arcmin", fmt(std::sqrt(rot2 / nr / 3))}}});
  if (m.contains("cam_imu") && m["cam_imu"]["optimal_rot_err_deg"].is_number())
    s.push_back({"camera_imu", {{"cam_imu_arcmin", fmt(m["cam_imu"]["optimal_rot_err_deg"].get<double>() * 60 / std::sqrt(3.0))}}});
  if (m.contains("imu") && m["imu"]["roll_rms_err_deg"].is_number())
    s.push_back({"imu_attitude",
                 {{"attitude_arcmin", fmt(60 * std::sqrt(0.5 * (std::pow(m["imu"]["roll_rms_err_deg"].get<double>(), 2) +
                                                                std::pow(m["imu"]["pitch_rms_err_deg"].get<double>(), 2))))}}});
  // The lidar's density alone (noise-free points against the true depth), and its noise over
  // the noise-free points.
  s.push_back({"range_density", {{"depth", "lidar"}}});
  s.push_back({"range_noise", {{"depth", "lidar"}, {"lidar_noise_m", fmt(sim::Vlp16Model{}.range_sigma_m)}}, "range_density"});
  return s;
}

}  // namespace panoptes::validation
