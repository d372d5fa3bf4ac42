#include <chrono>
#include <filesystem>
#include <fstream>
#include <memory>

#include "validation/cli/commands.h"
#include "validation/cli/progress.h"
#include "validation/imu_stage.h"
#include "validation/intrinsics_stage.h"
#include "validation/pano_stage.h"
#include "validation/rig_stage.h"
#include "validation/plots.h"

namespace panoptes::cli {
namespace fs = std::filesystem;

void RegisterDemo(CLI::App& app) {
  struct Opts {
    std::string out = "demo-out";
    bool quick = false, no_plots = false, no_images = false;
    uint64_t seed = 2019;
  };
  auto o = std::make_shared<Opts>();
  auto* cmd = app.add_subcommand("demo", "Run the main job on the built-in default scenario: every stage of the "
                                         "testbed, scored against ground truth. Writes DIR/metrics.json, "
                                         "DIR/report.md, DIR/plots/*.png, DIR/calib/*.yaml and DIR/images/.");
  cmd->add_option("--out", o->out, "output directory (created)")->capture_default_str();
  cmd->add_flag("--quick", o->quick, "fewer views per camera (9 instead of 15) and per rig session (6 instead of 10), same physics: for smoke tests");
  cmd->add_flag("--no-plots", o->no_plots, "skip the VTK plots (they need an X display; use xvfb-run -a)");
  cmd->add_flag("--no-images", o->no_images, "do not keep the rendered PNG views");
  cmd->add_option("--seed", o->seed, "master seed of renders and sensor noise")->capture_default_str();
  cmd->callback([o] {
    if (!o->no_plots) validation::plots::RequireDisplay();  // fail before minutes of rendering
    fs::create_directories(o->out);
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
    RequireValid(po, "demo");
    const auto pano = validation::RunPanoStage(scenario, rig.calibration.rig, po);
    const double secs_pano =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() - secs - secs_imu - secs_rig;

    nlohmann::json metrics = {{"scenario", scenario.name}, {"seed", scenario.seed}, {"quick", o->quick},
                              {"intrinsics", intr.metrics}, {"imu", imu.metrics},
                              {"timing_s", {{"intrinsics", secs}, {"imu", secs_imu}, {"rig", secs_rig}, {"pano", secs_pano}}}};
    for (const auto& [key, value] : rig.metrics.items()) metrics[key] = value;
    metrics["pano"] = pano.metrics;
    std::ofstream(fs::path(o->out) / "metrics.json") << metrics.dump(2) << "\n";
    std::ofstream rep(fs::path(o->out) / "report.md");
    rep << "# panoptes demo report\n\nScenario `" << scenario.name << "`, seed " << scenario.seed
        << (o->quick ? " (quick mode)" : "") << ". Every figure is measured against the simulator's ground truth.\n\n";
    for (const auto& l : intr.report_lines) rep << l << "\n";
    rep << "\n";
    for (const auto& l : imu.report_lines) rep << l << "\n";
    rep << "\n";
    for (const auto& l : rig.report_lines) rep << l << "\n";
    rep << "\n";
    for (const auto& l : pano.report_lines) rep << l << "\n";
    rep << "\nPlots:\n";
    for (const auto& f : intr.plot_files) rep << "- `" << fs::relative(f, o->out).string() << "`\n";
    for (const auto& f : imu.plot_files) rep << "- `" << fs::relative(f, o->out).string() << "`\n";
    for (const auto& f : rig.plot_files) rep << "- `" << fs::relative(f, o->out).string() << "`\n";
    for (const auto& f : pano.plot_files) rep << "- `" << fs::relative(f, o->out).string() << "`\n";
    for (const auto& f : pano.image_files) rep << "- `" << fs::relative(f, o->out).string() << "`\n";
    rep << "\nStage times: intrinsics " << secs << " s, imu " << secs_imu << " s, rig " << secs_rig << " s, pano " << secs_pano
        << " s.\n";
    std::printf("demo finished in %.1f s: %s/metrics.json, %s/report.md\n", secs + secs_imu + secs_rig + secs_pano, o->out.c_str(),
                o->out.c_str());
  });
}

}  // namespace panoptes::cli
