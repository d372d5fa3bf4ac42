#include "validation/demo.h"

#include <chrono>
#include <cmath>
#include <filesystem>
#include <sstream>

#include "core/common/error.h"
#include "core/io/files.h"
#include "validation/campaign.h"
#include "validation/imu_stage.h"
#include "validation/intrinsics_stage.h"
#include "validation/pano_stage.h"
#include "validation/plots.h"
#include "validation/report.h"
#include "validation/rig_stage.h"

namespace panoptes::validation {
namespace fs = std::filesystem;
namespace {

class Clock {
 public:
  double Lap() {  // seconds since the last lap
    const auto now = std::chrono::steady_clock::now();
    const double s = std::chrono::duration<double>(now - last_).count();
    last_ = now;
    return s;
  }

 private:
  std::chrono::steady_clock::time_point last_ = std::chrono::steady_clock::now();
};

struct Stages {
  Scenario scenario;
  IntrinsicsStageResult intrinsics;
  ImuStageResult imu;
  RigStageResult rig;
  PanoStageResult pano;
  nlohmann::json timing_s;
};

// Stages 1-4, each fed by the ones before.
Stages RunStages(const DemoOptions& o, bool plots) {
  auto progress = [&o](const std::string& stage) {
    return [&o, stage](int d, int t, const std::string& w) { if (o.progress) o.progress(stage, d, t, w); };
  };
  Stages s{DefaultScenario(DefaultScenesDir(), o.quick), {}, {}, {}, {}, {}};
  s.scenario.seed = o.seed;
  IntrinsicsStageOptions so;
  so.out_dir = o.out, so.plots = plots, so.write_images = o.images, so.progress = progress("intrinsics");
  ImuStageOptions io;
  io.seed = o.seed, io.out_dir = o.out, io.plots = plots, io.write_data = o.images;
  if (o.quick) io.allan_hours = 1.0;
  RigStageOptions ro;
  ro.out_dir = o.out, ro.write_images = o.images, ro.plots = plots, ro.progress = progress("rig");
  PanoStageOptions po;
  po.out_dir = o.out, po.write_images = o.images, po.plots = plots;
  if (o.quick) po.roi.width = 512, po.roi.height = 384;
  RequireValid(so, "demo"), RequireValid(io, "demo"), RequireValid(ro, "demo");
  Clock clock;
  s.intrinsics = RunIntrinsicsStage(s.scenario, so);
  s.timing_s["intrinsics"] = clock.Lap();
  progress("imu (simulate, calibrate, Allan, attitude)")(0, 1, "");
  s.imu = RunImuStage(io);
  s.timing_s["imu"] = clock.Lap();
  s.rig = RunRigStage(s.scenario, RigInputsFrom(s.scenario, s.intrinsics, s.imu), ro);
  s.timing_s["rig"] = clock.Lap();
  progress("pano (city, rig frames, ROI with and without range, registration error)")(0, 1, "");
  po.imu = s.imu.model, po.accel_calibration = s.imu.accel;  // the flight's IMU: the IMU stage's device, levelled with its calibration
  RequireValid(po, "demo");
  s.pano = RunPanoStage(s.scenario, s.rig.calibration.rig, po);
  s.timing_s["pano"] = clock.Lap();
  return s;
}

// Stage 5's plots: each source's share of the p95, and the inverse question's curve.
std::vector<std::string> BudgetPlots(const nlohmann::json& budget, const ErrorBudgetOptions& bo, const std::string& out) {
  std::vector<std::string> files;
  std::vector<std::string> labels;
  std::vector<double> shares;
  for (const auto& [name, share] : budget["share"]["err_arcmin_p95"]["shares"].items())
    labels.push_back(name), shares.push_back(share.is_number() ? 100 * share.get<double>() : 0.0);
  files.push_back((fs::path(out) / "plots" / "error_budget_p95.png").string());
  plots::Bars(files.back(), "Share of the ROI's p95 registration error by source (quadrature)", "share (%)", labels, shares);
  std::vector<double> x, y, lo, hi;
  for (const auto& c : budget["inverse"]["curve"]) {
    const double m = c["p95_mean"].is_number() ? c["p95_mean"].get<double>() : NAN;
    const double h = c["p95_std"].is_number() ? 1.96 * c["p95_std"].get<double>() / std::sqrt(double(bo.trials)) : 0;
    x.push_back(c["value"]), y.push_back(m), lo.push_back(m - h), hi.push_back(m + h);
  }
  files.push_back((fs::path(out) / "plots" / "error_budget_inverse.png").string());
  plots::LineWithBand(files.back(), "ROI p95 registration error against " + bo.inverse_parameter + " (others on)", bo.inverse_parameter,
                      "p95 (arcmin)", x, y, lo, hi);
  return files;
}

template <typename F>
void ForEachStage(const Stages& s, F f) {
  f(s.intrinsics.report_lines, s.intrinsics.plot_files);
  f(s.imu.report_lines, s.imu.plot_files);
  f(s.rig.report_lines, s.rig.plot_files);
  f(s.pano.report_lines, s.pano.plot_files);
}

void WriteReports(const DemoOptions& o, const Stages& s, const nlohmann::json& metrics, const std::vector<std::string>& budget_plots,
                  const std::string& plots_skipped) {
  const std::string run = "Scenario " + s.scenario.name + ", seed " + std::to_string(s.scenario.seed) + (o.quick ? " (quick mode)" : "") +
                          ". Every figure is measured against the simulator's ground truth.";
  const std::string skipped = plots_skipped.empty() ? "" : "Plots skipped: " + plots_skipped + ".";
  std::vector<std::string> all_plots;
  ForEachStage(s, [&](const auto&, const auto& files) { all_plots.insert(all_plots.end(), files.begin(), files.end()); });

  std::ostringstream md;
  md << "# panoptes demo report\n\n" << run << "\n\n";
  ForEachStage(s, [&](const auto& lines, const auto&) {
    for (const auto& l : lines) md << l << "\n";
    md << "\n";
  });
  md << "Error budget and inverse question: metrics.json error_budget, report.html.\n\nPlots:" << (skipped.empty() ? "" : " " + skipped) << "\n";
  for (const auto& f : all_plots) md << "- `" << fs::relative(f, o.out).string() << "`\n";
  for (const auto& f : s.pano.image_files) md << "- `" << fs::relative(f, o.out).string() << "`\n";
  md << "\nStage times (s): " << metrics["timing_s"].dump() << "\n";
  io::WriteTextFile((fs::path(o.out) / "report.md").string(), md.str());

  // The self-contained HTML report: bounds, every stage's tables, the budget, the plots.
  report::Html html("panoptes demo report");
  html.Paragraph(run);
  html.Heading("Headline metrics against their bounds");
  report::BoundsTable(&html, metrics);
  ForEachStage(s, [&](const auto& lines, const auto&) { html.Markdown(lines); });
  report::ErrorBudgetSection(&html, metrics["error_budget"], budget_plots);
  html.Heading("Plots");
  if (!skipped.empty()) html.Paragraph(skipped);
  for (const auto& f : all_plots) html.Image(f, fs::relative(f, o.out).string());
  html.Heading("Configuration");
  html.Preformatted("panoptes demo --seed " + std::to_string(o.seed) + (o.quick ? " --quick" : "") + "\nstage times (s): " +
                    metrics["timing_s"].dump());
  html.Write((fs::path(o.out) / "report.html").string());
}

}  // namespace

DemoResult RunDemo(const DemoOptions& o) {
  DemoResult r;
  // Before minutes of rendering: whether plots can be made here.
  r.plots_skipped = o.plots ? plots::NoDisplayReason() : "not asked for (--no-plots)";
  const bool plots = r.plots_skipped.empty();
  io::CreateOutputDirectory(o.out);
  Clock clock;
  Stages s = RunStages(o, plots);
  r.metrics = {{"scenario", s.scenario.name}, {"seed", s.scenario.seed}, {"quick", o.quick}, {"intrinsics", s.intrinsics.metrics},
               {"imu", s.imu.metrics}};
  for (const auto& [key, value] : s.rig.metrics.items()) r.metrics[key] = value;
  r.metrics["pano"] = s.pano.metrics;

  // Stage 5: the error budget of the ROI at the magnitudes this calibration reached, and the
  // inverse question (validation/campaign.h). Its ROI is 512x384 in either mode.
  ErrorBudgetOptions bo;
  bo.sources = ErrorSourcesFromDemo(r.metrics);
  bo.trials = o.budget_trials > 0 ? o.budget_trials : (o.quick ? 2 : 4);
  bo.seed = o.seed;
  bo.quick = true;
  Clock budget_clock;
  r.metrics["error_budget"] = RunErrorBudget(bo, (fs::path(o.out) / ".budget").string(), [&o](int d, int t, const std::string& w) {
    if (o.progress) o.progress("error budget", d, t, w);
  });
  fs::remove_all(fs::path(o.out) / ".budget");
  const auto budget_plots = plots ? BudgetPlots(r.metrics["error_budget"], bo, o.out) : std::vector<std::string>{};
  s.timing_s["error_budget"] = budget_clock.Lap();
  r.metrics["timing_s"] = s.timing_s;
  io::WriteTextFile((fs::path(o.out) / "metrics.json").string(), r.metrics.dump(2) + "\n");
  WriteReports(o, s, r.metrics, budget_plots, r.plots_skipped);
  r.seconds = clock.Lap();
  return r;
}

}  // namespace panoptes::validation
