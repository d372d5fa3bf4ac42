// The default rig's calibration dataset, simulated (`panoptes simulate rig`, the demo's rig
// stage): every sequence core/calib/rig_calibration.h needs, written through core/io/dataset.h
// as a recording rig would write it, with the truth in DIR/truth/.
//
// Sequences (docs/formats.md): intrinsics (each camera alone, the intrinsics stage's views),
// front (the reference with the cameras that share its field), <side>_ref and <side>_cam per
// placement of the auxiliary camera, accel (the IMU's tumble), cam_imu (M known target
// attitudes, the rig still and tilted), lrf (board at 2.5-8 m, tilted up to 50 deg), lidar
// (board at 3-6 m; the VLP-16's revolutions as PCD, and the UDP packets they came from as PCAP).
// Timestamps on an epoch clock; each camera's trigger jitters by up to 0.5 ms.
#pragma once

#include <functional>
#include <string>

#include "core/io/dataset.h"
#include "sim/imu_simulator.h"
#include "sim/lidar.h"
#include "sim/rangefinder.h"
#include "validation/scenario.h"

namespace panoptes::validation {

struct RigDatasetOptions {
  std::string dir;  // created; must not hold a dataset yet
  bool intrinsics_sequence = true;  // false: the intrinsics come from elsewhere (the demo's stage)
  int cam_imu_positions = 10;       // M of docs/method.md 5
  double imu_hold_s = 5;            // the IMU's still record at each position
  int rangefinder_views = 30;
  sim::RangefinderModel rangefinder;
  int lidar_views = 12;
  sim::Vlp16Model lidar;
  std::function<void(int, int, const std::string&)> progress;

  bool IsValid(std::string* why) const;
};

// Writes the dataset; `imu` is the simulated device. Returns the number of frames rendered.
int SimulateRigDataset(const Scenario& scenario, const sim::ImuModel& imu, const RigDatasetOptions& options);

// What the simulated datasets share (the flight's too, validation/flight_dataset.h).
constexpr int64_t kDatasetEpochNs = 1'700'000'000'000'000'000;  // the recording's clock: Unix time, 2023-11-14
io::SensorYaml CameraSensorYaml(const SimCamera& camera, double rate_hz);
io::SensorYaml ImuSensorYaml(const Scenario& scenario, const sim::ImuModel& imu);
io::SensorYaml LidarSensorYaml(const sim::Vlp16Model& lidar);
io::SensorYaml RangefinderSensorYaml(const sim::RangefinderModel& rangefinder, double rate_hz);  // 0: on request
std::vector<rig::ImuSample> Shifted(std::vector<rig::ImuSample> samples, int64_t t0_ns);
// A simulated revolution as a capture gives it: through the VLP-16's UDP packets, the decoder
// (2 mm ranges, 0.01 deg azimuths) and the assembler (t_ns: the first return's firing time).
rig::LidarScan ThroughVlp16Packets(const rig::LidarScan& simulated, const sim::Vlp16Model& lidar);

}  // namespace panoptes::validation
