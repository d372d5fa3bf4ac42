// `panoptes rig`: the rig file and Kalibr's camchain (core/io/rig_yaml.h).
#include <cstdio>
#include <memory>

#include "core/io/rig_yaml.h"
#include "validation/cli/commands.h"

namespace panoptes::cli {

void RegisterRig(CLI::App& app) {
  auto* rig = app.add_subcommand("rig", "Rig files (docs/formats.md) and Kalibr camchain import / export.");
  rig->require_subcommand(1);
  struct Opts {
    std::string camchain, rig, out;
  };
  auto o = std::make_shared<Opts>();
  auto* from = rig->add_subcommand("from-kalibr", "Kalibr camchain.yaml / camchain-imucam.yaml -> rig file (rig frame = cam0)");
  from->add_option("--camchain", o->camchain, "Kalibr camchain(-imucam).yaml (pinhole + radtan)")->required();
  from->add_option("--out", o->out, "rig file to write")->required();
  from->callback([o] {
    const auto r = io::ReadKalibrCamchain(o->camchain);
    io::WriteRigYaml(o->out, r);
    std::printf("%zu sensors written to %s\n", r.sensors.size(), o->out.c_str());
  });
  auto* to = rig->add_subcommand("to-kalibr", "rig file -> Kalibr camchain(-imucam).yaml (refuses a non-zero k3)");
  to->add_option("--rig", o->rig, "rig file")->required();
  to->add_option("--out", o->out, "camchain(-imucam).yaml to write")->required();
  to->callback([o] {
    const auto r = io::ReadRigYaml(o->rig);
    io::WriteKalibrCamchain(o->out, r);
    std::printf("%zu cameras written to %s\n", r.Cameras().size(), o->out.c_str());
  });
}

}  // namespace panoptes::cli
