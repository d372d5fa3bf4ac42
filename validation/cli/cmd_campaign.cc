// `panoptes campaign`: Monte Carlo trials of the demo's stages (validation/campaign.h), alone or
// under `mpirun` / `srun`, run by the engine of validation/campaign_run.h; `campaign report DIR`
// rebuilds the plots and report.html of a finished campaign where a display exists.
#include <cstdio>
#include <memory>
#include <optional>
#include <sstream>

#include "validation/campaign_run.h"
#include "validation/cli/commands.h"

namespace panoptes::cli {
namespace {

void PrintOutputs(const std::string& dir, const validation::CampaignOutputs& out) {
  if (!out.plots_skipped.empty())
    std::fprintf(stderr, "campaign: plots skipped: %s; `panoptes campaign report %s` where there is a display adds them\n",
                 out.plots_skipped.c_str(), dir.c_str());
  std::printf("%s/report.html (%zu plots)\n", dir.c_str(), out.plots.size());
}

}  // namespace

void RegisterCampaign(CLI::App& app) {
  struct Opts {
    std::string config, out, stages, report_dir;
    int trials = 0, threads = 0;
    std::optional<uint64_t> seed;  // 0 is a seed like any other
    bool quick = false, resume = false, no_plots = false;
  };
  auto o = std::make_shared<Opts>();
  auto* cmd = app.add_subcommand(
      "campaign",
      "Monte Carlo campaign: the demo's stages over many seeded trials, optionally swept over one parameter "
      "(docs/formats.md: campaign config). Runs alone or as `mpirun -n K panoptes campaign ...` / `srun -n K ...`; the "
      "results do not depend on the rank count. Writes DIR/trials.jsonl, DIR/summary.json, DIR/report.html and, where an X "
      "display exists, DIR/plots/*.png (else `campaign report DIR` adds them later).");
  cmd->add_option("--config", o->config, "campaign config (YAML); the flags below override it")->check(CLI::ExistingFile);
  cmd->add_option("--stages", o->stages, "comma-separated stages: intrinsics, imu, rig, pano (default intrinsics,imu)");
  cmd->add_option("--trials", o->trials, "trials per sweep value (default 16)")->check(CLI::Range(1, 100000));
  cmd->add_option("--seed", o->seed, "master seed (default 2019)");
  cmd->add_flag("--quick", o->quick, "the demo's quick scenario (fewer views, 1 h Allan record, 512x384 ROI)");
  cmd->add_option("--out", o->out, "output directory (required)");
  cmd->add_flag("--resume", o->resume, "continue the campaign in DIR: its finished trials are kept, the rest run");
  cmd->add_option("--threads", o->threads, "threads per rank (default: the node's cores over its ranks)")->check(CLI::Range(1, 1024));
  cmd->add_flag("--no-plots", o->no_plots, "make no plots even where a display exists (without one they are skipped anyway)");

  auto* report = cmd->add_subcommand("report", "Rebuild DIR/plots/*.png and DIR/report.html of a finished campaign from its "
                                               "campaign.json, trials.jsonl and summary.json (no trial is rerun): on any machine "
                                               "with an X display, or under `xvfb-run -a`.");
  report->add_option("DIR", o->report_dir, "the campaign's output directory")->required()->check(CLI::ExistingDirectory);
  report->add_flag("--no-plots", o->no_plots, "report.html with the tables only");
  report->callback([o] {
    const auto out = validation::RebuildCampaignReport(validation::CampaignDirectory(o->report_dir), !o->no_plots);
    PrintOutputs(o->report_dir, out);
  });

  cmd->callback([o, cmd, report] {
    if (report->parsed()) return;  // `campaign report DIR`
    if (o->out.empty()) throw InputError("campaign", "--out is required");
    validation::CampaignConfig c;
    if (!o->config.empty()) c = validation::ReadCampaignConfig(o->config);
    if (!o->stages.empty()) {
      c.stages.clear();
      std::stringstream ss(o->stages);
      for (std::string s; std::getline(ss, s, ',');) c.stages.push_back(s);
    }
    if (o->trials) c.trials = o->trials;
    if (o->seed) c.seed = *o->seed;
    if (o->quick) c.quick = true;
    validation::CampaignRunOptions ro;
    ro.resume = o->resume;
    ro.plots = !o->no_plots;
    ro.threads = o->threads;
    const auto out = validation::RunCampaign(c, o->out, ro);
    if (!out) return;  // a rank other than 0
    std::printf("campaign finished: %d trials, %s/trials.jsonl, %s/summary.json\n", c.TotalTrials(), o->out.c_str(), o->out.c_str());
    PrintOutputs(o->out, *out);
  });
}

}  // namespace panoptes::cli
