// `panoptes dataset`: datasets (docs/formats.md) checked as a reader sees them.
#include <cstdio>
#include <memory>

#include "core/io/dataset_check.h"
#include "validation/cli/commands.h"

namespace panoptes::cli {

void RegisterDataset(CLI::App& app) {
  auto* ds = app.add_subcommand("dataset", "Datasets (docs/formats.md): check one as calibrate rig and pano read it.");
  ds->require_subcommand(1);
  struct Opts {
    std::string dir;
    bool decode = false;
  };
  auto o = std::make_shared<Opts>();
  auto* check = ds->add_subcommand("check", "Read a dataset strictly and print, per sequence and sensor, the sample count, the time "
                                            "range and rate, gaps (intervals over twice the median), frames lost by the camera's "
                                            "counter and files in data/ no row lists. Exit 2 naming the file and line of the first error.");
  check->add_option("DIR", o->dir, "dataset directory")->required();
  check->add_flag("--decode", o->decode, "decode every frame and scan as well (slow on a long recording)");
  check->callback([o] {
    const auto summary = io::CheckDataset(o->dir, o->decode);
    std::printf("%s", io::FormatSummary(summary).c_str());
    std::printf("%s: %zu streams read\n", o->dir.c_str(), summary.streams.size());
  });
}

}  // namespace panoptes::cli
