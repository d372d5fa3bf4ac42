// Scenarios: the simulated rig and target a validation stage runs on. The built-in default is
// what `panoptes demo` uses: three cameras (VIS, SWIR, LWIR) and the heated chessboard target
// scenes/targets/heated_chessboard_9x6.gltf.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/camera/brown_conrady.h"
#include "core/rig/rig.h"
#include "scenes/target_generator.h"
#include "sim/renderer.h"
#include "sim/sensor_model.h"
#include "sim/target_poses.h"

namespace panoptes::validation {

struct SimCamera {
  std::string name;             // "cam0", ...
  sim::SensorModel sensor;      // band, size, noise
  camera::CameraModel truth;    // exact intrinsics and distortion the renderer uses
};

struct Scenario {
  std::string name = "default";
  std::vector<SimCamera> cameras;
  std::string target_gltf;              // path of the target scene
  scenes::TargetOptions target;         // its geometry (board size, square) for the planner
  sim::PosePlanOptions poses;           // views per camera and their plan
  sim::RenderOptions render;            // spp, lighting, seed
  uint64_t seed = 2019;                 // master seed: renders and noise derive from it

  // The scenario's true rig, in core's types (the cameras' true intrinsics and bands; the rig
  // frame is each camera's own until the rig stage places them).
  rig::Rig TruthRig() const;
};

// The built-in default scenario; `scenes_dir` holds targets/heated_chessboard_9x6.gltf.
// quick = true keeps every accuracy-relevant setting and renders fewer views (smoke tests).
Scenario DefaultScenario(const std::string& scenes_dir, bool quick = false);

// Where the built-in scenes live: $PANOPTES_SCENES_DIR, else the source tree's scenes/.
std::string DefaultScenesDir();

}  // namespace panoptes::validation
