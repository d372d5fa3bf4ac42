// `panoptes demo`: the main job (validation/demo.h); this parses its flags and shows progress.
#include <cstdio>
#include <memory>
#include <optional>

#include "validation/cli/commands.h"
#include "validation/cli/progress.h"
#include "validation/demo.h"
#include "validation/report.h"

namespace panoptes::cli {

void RegisterDemo(CLI::App& app) {
  struct Opts {
    bool no_plots = false, no_images = false;
    validation::DemoOptions demo;
  };
  auto o = std::make_shared<Opts>();
  auto* cmd = app.add_subcommand("demo", "Run the main job on the built-in default scenario: every stage of the "
                                         "testbed, scored against ground truth, and the ROI's error budget. Writes DIR/metrics.json, "
                                         "DIR/report.md, DIR/report.html, DIR/calib/*.yaml, DIR/images/ and, where an X display "
                                         "exists, DIR/plots/*.png.");
  cmd->add_option("--out", o->demo.out, "output directory (created)")->capture_default_str();
  cmd->add_flag("--quick", o->demo.quick, "fewer views per camera (9 instead of 15) and per rig session (6 instead of 10), same physics: for smoke tests");
  cmd->add_flag("--no-plots", o->no_plots, "make no VTK plots even where a display exists (without one they are skipped anyway)");
  cmd->add_flag("--no-images", o->no_images, "do not keep the rendered PNG views");
  cmd->add_option("--budget-trials", o->demo.budget_trials, "replicates per error-budget run (default 2 with --quick, else 4)")
      ->check(CLI::Range(1, 64));
  cmd->add_option("--seed", o->demo.seed, "master seed of renders and sensor noise")->capture_default_str();
  cmd->callback([o] {
    validation::DemoOptions d = o->demo;
    d.plots = !o->no_plots;
    d.images = !o->no_images;
    // One bar per stage, on stderr.
    std::string stage;
    std::optional<ProgressBar> bar;
    d.progress = [&](const std::string& s, int done, int total, const std::string& what) {
      if (s != stage) {
        if (bar) bar->Finish();
        stage = s;
        bar.emplace("demo: " + s);
      }
      bar->Update(done, total, what);
    };
    const auto r = validation::RunDemo(d);
    if (bar) bar->Finish();
    if (!r.plots_skipped.empty()) std::fprintf(stderr, "demo: plots skipped: %s\n", r.plots_skipped.c_str());
    std::printf("demo finished in %.1f s: %s/metrics.json, %s/report.md, %s/report.html\n", r.seconds, d.out.c_str(), d.out.c_str(),
                d.out.c_str());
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
