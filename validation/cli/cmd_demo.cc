#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>

#include "core/io/files.h"
#include "validation/campaign.h"
#include "validation/cli/commands.h"
#include "validation/cli/progress.h"
#include "validation/imu_stage.h"
#include "validation/intrinsics_stage.h"
#include "validation/pano_stage.h"
#include "validation/rig_stage.h"
#include "validation/plots.h"
#include "validation/report.h"

namespace panoptes::cli {
namespace fs = std::filesystem;

void RegisterDemo(CLI::App& app) {
  struct Opts {
    std::string out = "demo-out";
    bool quick = false, no_plots = false, no_images = false;
    uint64_t seed = 2019;
    int budget_trials = 0;  // 0: the mode's default
  };
  auto o = std::make_shared<Opts>();
  auto* cmd = app.add_subcommand("demo", "Run the main job on the built-in default scenario: every stage of the "
                                         "testbed, scored against ground truth, and the ROI's error budget. Writes DIR/metrics.json, "
                                         "DIR/report.md, DIR/report.html, DIR/plots/*.png, DIR/calib/*.yaml and DIR/images/.");
  cmd->add_option("--out", o->out, "output directory (created)")->capture_default_str();
  cmd->add_flag("--quick", o->quick, "fewer views per camera (9 instead of 15) and per rig session (6 instead of 10), same physics: for smoke tests");
  cmd->add_flag("--no-plots", o->no_plots, "skip the VTK plots (they need an X display; use xvfb-run -a)");
  cmd->add_flag("--no-images", o->no_images, "do not keep the rendered PNG views");
  cmd->add_option("--budget-trials", o->budget_trials, "replicates per error-budget run (default 2 with --quick, else 4)")
      ->check(CLI::Range(1, 64));
  cmd->add_option("--seed", o->seed, "master seed of renders and sensor noise")->capture_default_str();
  cmd->callback([o] {
    if (!o->no_plots) validation::plots::RequireDisplay();  // fail before minutes of rendering
    io::CreateOutputDirectory(o->out);
    auto scenario = validation::DefaultScenario(validation::DefaultScenesDir(), o->quick);
    scenario.seed = o->seed;
    ProgressBar bar("demo: intrinsics");
    validation::IntrinsicsStageOptions so;
    so.out_dir = o->out;
    so.plots = !o->no_plots;
    so.write_images = !o->no_images;
    so.progress = [&bar](int d, int t, const std::string& w) { bar.Update(d, t, w); };
    validation::ImuStageOptions io;
    io.seed = o->seed;
    io.out_dir = o->out;
    io.plots = !o->no_plots;
    io.write_data = !o->no_images;
    if (o->quick) io.allan_hours = 1.0;
    validation::RigStageOptions ro;
    ro.out_dir = o->out;
    ro.write_images = !o->no_images;
    ro.plots = !o->no_plots;
    RequireValid(so, "demo");
    RequireValid(io, "demo");
    RequireValid(ro, "demo");
    const auto t0 = std::chrono::steady_clock::now();
    const auto intr = validation::RunIntrinsicsStage(scenario, so);
    bar.Finish();
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::fprintf(stderr, "demo: imu (simulate, calibrate, Allan, attitude)\n");
    const auto imu = validation::RunImuStage(io);
    const double secs_imu = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() - secs;
    const auto ri = validation::RigInputsFrom(scenario, intr, imu);
    ProgressBar rig_bar("demo: rig");
    ro.progress = [&rig_bar](int d, int t, const std::string& w) { rig_bar.Update(d, t, w); };
    const auto rig = validation::RunRigStage(scenario, ri, ro);
    rig_bar.Finish();
    const double secs_rig = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() - secs - secs_imu;
    std::fprintf(stderr, "demo: pano (city, rig frames, ROI with and without range, registration error)\n");
    validation::PanoStageOptions po;
    po.out_dir = o->out;
    po.write_images = !o->no_images;
    po.plots = !o->no_plots;
    if (o->quick) po.roi.width = 512, po.roi.height = 384;
    po.imu = imu.model, po.accel_calibration = imu.accel;  // the flight's IMU: the IMU stage's device, levelled with its calibration
    RequireValid(po, "demo");
    const auto pano = validation::RunPanoStage(scenario, rig.calibration.rig, po);
    const double secs_pano =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() - secs - secs_imu - secs_rig;

    nlohmann::json metrics = {{"scenario", scenario.name}, {"seed", scenario.seed}, {"quick", o->quick},
                              {"intrinsics", intr.metrics}, {"imu", imu.metrics}};
    for (const auto& [key, value] : rig.metrics.items()) metrics[key] = value;
    metrics["pano"] = pano.metrics;

    // Stage 5: the error budget of the ROI at the magnitudes this calibration reached, and the
    // inverse question (validation/campaign.h). Its ROI is 512x384 in either mode.
    validation::ErrorBudgetOptions bo;
    bo.sources = validation::ErrorSourcesFromDemo(metrics);
    bo.trials = o->budget_trials > 0 ? o->budget_trials : (o->quick ? 2 : 4);
    bo.seed = o->seed;
    bo.quick = true;
    ProgressBar budget_bar("demo: error budget");
    const auto budget = validation::RunErrorBudget(bo, (fs::path(o->out) / ".budget").string(),
                                                   [&budget_bar](int d, int t, const std::string& w) { budget_bar.Update(d, t, w); });
    budget_bar.Finish();
    fs::remove_all(fs::path(o->out) / ".budget");
    metrics["error_budget"] = budget;
    std::vector<std::string> budget_plots;
    if (!o->no_plots) {
      std::vector<std::string> labels;
      std::vector<double> shares;
      for (const auto& [name, share] : budget["share"]["err_arcmin_p95"]["shares"].items())
        labels.push_back(name), shares.push_back(share.is_number() ? 100 * share.get<double>() : 0.0);
      budget_plots.push_back((fs::path(o->out) / "plots" / "error_budget_p95.png").string());
      validation::plots::Bars(budget_plots.back(), "Share of the ROI's p95 registration error by source (quadrature)", "share (%)", labels, shares);
      std::vector<double> x, y, lo, hi;
      for (const auto& c : budget["inverse"]["curve"]) {
        const double m = c["p95_mean"].is_number() ? c["p95_mean"].get<double>() : NAN;
        const double h = c["p95_std"].is_number() ? 1.96 * c["p95_std"].get<double>() / std::sqrt(double(bo.trials)) : 0;
        x.push_back(c["value"]), y.push_back(m), lo.push_back(m - h), hi.push_back(m + h);
      }
      budget_plots.push_back((fs::path(o->out) / "plots" / "error_budget_inverse.png").string());
      validation::plots::LineWithBand(budget_plots.back(), "ROI p95 registration error against " + bo.inverse_parameter + " (others on)",
                                      bo.inverse_parameter, "p95 (arcmin)", x, y, lo, hi);
    }
    const double secs_budget =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() - secs - secs_imu - secs_rig - secs_pano;
    metrics["timing_s"] = {{"intrinsics", secs}, {"imu", secs_imu}, {"rig", secs_rig}, {"pano", secs_pano}, {"error_budget", secs_budget}};
    io::WriteTextFile((fs::path(o->out) / "metrics.json").string(), metrics.dump(2) + "\n");

    std::vector<std::string> all_plots;
    for (const auto* files : {&intr.plot_files, &imu.plot_files, &rig.plot_files, &pano.plot_files})
      all_plots.insert(all_plots.end(), files->begin(), files->end());
    std::ostringstream rep;
    rep << "# panoptes demo report\n\nScenario `" << scenario.name << "`, seed " << scenario.seed
        << (o->quick ? " (quick mode)" : "") << ". Every figure is measured against the simulator's ground truth.\n\n";
    for (const auto* lines : {&intr.report_lines, &imu.report_lines, &rig.report_lines, &pano.report_lines}) {
      for (const auto& l : *lines) rep << l << "\n";
      rep << "\n";
    }
    rep << "Error budget and inverse question: metrics.json error_budget, report.html.\n";
    rep << "\nPlots:\n";
    for (const auto& f : all_plots) rep << "- `" << fs::relative(f, o->out).string() << "`\n";
    for (const auto& f : pano.image_files) rep << "- `" << fs::relative(f, o->out).string() << "`\n";
    rep << "\nStage times: intrinsics " << secs << " s, imu " << secs_imu << " s, rig " << secs_rig << " s, pano " << secs_pano
        << " s, error budget " << secs_budget << " s.\n";
    io::WriteTextFile((fs::path(o->out) / "report.md").string(), rep.str());

    // The self-contained HTML report: bounds, every stage's tables, the budget, the plots.
    validation::report::Html html("panoptes demo report");
    html.Paragraph("Scenario " + scenario.name + ", seed " + std::to_string(scenario.seed) + (o->quick ? " (quick mode)" : "") +
                   ". Every figure is measured against the simulator's ground truth.");
    html.Heading("Headline metrics against their bounds");
    validation::report::BoundsTable(&html, metrics);
    for (const auto* lines : {&intr.report_lines, &imu.report_lines, &rig.report_lines, &pano.report_lines}) html.Markdown(*lines);
    validation::report::ErrorBudgetSection(&html, budget, budget_plots);
    html.Heading("Plots");
    for (const auto& f : all_plots) html.Image(f, fs::relative(f, o->out).string());
    html.Heading("Configuration");
    html.Preformatted("panoptes demo --seed " + std::to_string(o->seed) + (o->quick ? " --quick" : "") + "\nstage times (s): " +
                      metrics["timing_s"].dump());
    html.Write((fs::path(o->out) / "report.html").string());
    std::printf("demo finished in %.1f s: %s/metrics.json, %s/report.md, %s/report.html\n", secs + secs_imu + secs_rig + secs_pano + secs_budget,
                o->out.c_str(), o->out.c_str(), o->out.c_str());
  });
}

}  // namespace panoptes::cli

namespace panoptes::cli {

void RegisterBounds(CLI::App& app) {
  struct Opts {
    bool json = false, quick = false;
  };
  auto o = std::make_shared<Opts>();
  auto* cmd = app.add_subcommand("bounds", "The headline metrics' bounds (validation/report.h): the one table that the demo's report, "
                                           "the tests and the README take. Markdown (both scenarios) by default.");
  cmd->add_flag("--json", o->json, "JSON array [{path, bound, abs, strict, source}] instead of markdown");
  cmd->add_flag("--quick", o->quick, "with --json: the bounds of `demo --quick`");
  cmd->callback([o] {
    if (o->quick && !o->json) throw InputError("bounds", "--quick needs --json (the markdown table has both columns)");
    if (o->json)
      std::printf("%s\n", validation::report::HeadlineBoundsJson(o->quick).dump(1).c_str());
    else
      std::printf("%s", validation::report::HeadlineBoundsMarkdown().c_str());
  });
}

}  // namespace panoptes::cli
