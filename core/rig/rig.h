// A rig: its sensors, each with its calibration and its pose in the rig frame T_rig_sensor
// (p_rig = T_rig_sensor * p_sensor, docs/conventions.md). The reference camera's frame is the
// rig frame unless a rig file says otherwise. The rig file format (strict YAML, Kalibr import
// and export) arrives with the rig calibration; this is the in-memory seam every stage shares.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "core/camera/brown_conrady.h"
#include "core/geometry/pose.h"
#include "core/rig/band.h"

namespace panoptes::rig {

enum class SensorKind { kCamera, kImu, kLidar, kRangefinder };

struct Sensor {
  std::string name;  // "cam0", "imu0", "lidar0", "range0"
  // A rangefinder's beam leaves T_rig_sensor's origin along its +z axis.
  SensorKind kind = SensorKind::kCamera;
  std::optional<Band> band;                       // cameras only
  std::optional<camera::CameraModel> intrinsics;  // cameras only
  std::string role;  // cameras, optional: "reference" | "auxiliary" (the paper's camera 3)
  geometry::Pose T_rig_sensor = geometry::Pose::Identity();
  int64_t time_offset_ns = 0;  // sensor clock + offset = rig clock
};

struct Rig {
  std::vector<Sensor> sensors;

  // Null when the rig has no sensor of that name.
  const Sensor* Find(const std::string& name) const;
  // Throws InputError(source) naming the sensor when it is missing.
  const Sensor& Get(const std::string& name, const std::string& source) const;
  std::vector<const Sensor*> Cameras() const;
};

}  // namespace panoptes::rig
