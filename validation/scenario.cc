#include "validation/scenario.h"

#include <cstdlib>

namespace panoptes::validation {

std::string DefaultScenesDir() {
  if (const char* d = std::getenv("PANOPTES_SCENES_DIR")) return d;
  return PANOPTES_SOURCE_SCENES_DIR;
}

rig::Rig Scenario::TruthRig() const {
  rig::Rig r;
  for (const auto& c : cameras) {
    rig::Sensor s;
    s.name = c.name;
    s.kind = rig::SensorKind::kCamera;
    s.band = c.sensor.band;
    s.intrinsics = c.truth;
    r.sensors.push_back(s);
  }
  return r;
}

Scenario DefaultScenario(const std::string& scenes_dir, bool quick) {
  Scenario s;
  s.target_gltf = scenes_dir + "/targets/heated_chessboard_9x6.gltf";
  // Lenses: moderate barrel distortion of wide-angle machine-vision / thermal optics, with a
  // decentred principal point and a little tangential distortion, so nothing is trivially zero.
  SimCamera vis{"cam0_vis", sim::SensorPreset("vis_1280"), {}};
  vis.truth = camera::CameraModel::FromPinhole(1280, 1024, 1400.0, 1399.2, 641.3, 509.8,
                                               {-0.28, 0.11, 4e-4, -3e-4, -0.02});
  SimCamera swir{"cam1_swir", sim::SensorPreset("swir_640"), {}};
  swir.truth = camera::CameraModel::FromPinhole(640, 512, 850.0, 850.6, 322.4, 254.1,
                                                {-0.18, 0.05, -2e-4, 3e-4, 0.0});
  SimCamera lwir{"cam2_lwir", sim::SensorPreset("lwir_640"), {}};
  lwir.truth = camera::CameraModel::FromPinhole(640, 512, 780.0, 779.5, 318.2, 258.7,
                                                {-0.22, 0.09, 3e-4, 1e-4, -0.01});
  s.cameras = {vis, swir, lwir};
  s.poses.views = quick ? 9 : 15;
  s.render.spp = 4;
  return s;
}

}  // namespace panoptes::validation
