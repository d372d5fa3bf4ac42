// `panoptes rig`: the rig file and Kalibr's camchain (core/io/rig_yaml.h).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>

#include <nlohmann/json.hpp>

#include "core/io/files.h"
#include "core/io/rig_yaml.h"
#include "validation/cli/commands.h"
#include "core/common/units.h"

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
  struct CompareOpts {
    std::string rig, reference, json;
  };
  auto c = std::make_shared<CompareOpts>();
  auto* cmp = rig->add_subcommand("compare", "How far one rig file's sensors are from another's (a calibration against "
                                             "the truth, or a recalibration against the last): per sensor the rotation "
                                             "angle (deg; a rangefinder: of its beam) and translation (mm) of T_rig_sensor.");
  cmp->add_option("--rig", c->rig, "rig file")->required();
  cmp->add_option("--reference", c->reference, "rig file to compare with (e.g. a simulated dataset's truth/rig.yaml)")->required();
  cmp->add_option("--json", c->json, "JSON to write: {sensor: {rot_deg, trans_mm}}, sensors in both files");
  cmp->callback([c] {
    const auto a = io::ReadRigYaml(c->rig), b = io::ReadRigYaml(c->reference);
    nlohmann::json j = nlohmann::json::object();
    for (const auto& s : a.sensors) {
      const auto* r = b.Find(s.name);
      if (!r) {
        std::fprintf(stderr, "panoptes: warning: %s is not in %s\n", s.name.c_str(), c->reference.c_str());
        continue;
      }
      // A rangefinder's pose is its beam: only the direction (+z) and the origin are defined.
      const double rot_deg =
          (s.kind == rig::SensorKind::kRangefinder
               ? std::acos(std::clamp(s.T_rig_sensor.linear().col(2).dot(r->T_rig_sensor.linear().col(2)), -1.0, 1.0))
               : geometry::RotationAngleBetween(s.T_rig_sensor.linear(), r->T_rig_sensor.linear())) / kDeg;
      const double trans_mm = (s.T_rig_sensor.translation() - r->T_rig_sensor.translation()).norm() * 1e3;
      j[s.name] = {{"rot_deg", rot_deg}, {"trans_mm", trans_mm}};
      std::printf("%-12s %9.4f deg %9.3f mm\n", s.name.c_str(), rot_deg, trans_mm);
    }
    if (!c->json.empty()) {
      io::WriteTextFile(c->json, j.dump(2) + "\n");
    }
  });
}

}  // namespace panoptes::cli
