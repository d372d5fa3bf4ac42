// A simulated flight over the procedural city (`panoptes simulate flight`, issue 9): the rig on
// a low, weaving flight (sim::FlightTrajectory) along the street, every rig camera triggered at
// camera_rate_hz (each trigger jittered by up to 0.5 ms), the IMU recording throughout from a
// rest on the ground, a VLP-16 revolution per trigger; written as one sequence of kind
// `flight` in the dataset layout (core/io/dataset.h) that `panoptes pano` reads, with the truth
// in DIR/truth/: rig.yaml and flight.csv (the rig's pose in the city at each trigger).
//
// Each lidar revolution is cast firing by firing from the rig's pose at the firing's time (the
// motion within a revolution, as a real VLP-16 on a moving rig records it); the IMU at its
// mounting, its lever arm's accelerations in its specific force. Simplification, named: the
// rig's position comes from the trajectory.
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/rig/source.h"
#include "sim/imu_simulator.h"
#include "sim/lidar.h"
#include "sim/rangefinder.h"
#include "validation/scenario.h"

namespace panoptes::validation {

struct FlightDatasetOptions {
  std::string dir;        // created; must not hold a dataset yet
  std::string city_gltf;  // empty: the default city
  double ground_s = 2;    // the IMU at rest before take-off (the attitude filter's start)
  double flight_s = 2;    // frames over this much of the flight
  double camera_rate_hz = 5;
  double speed_mps = 15;
  // Where the flight starts on the line and its mean height above the street.
  double start_along_m = 80, altitude_m = 12;
  double trigger_delay_s = 0;  // the first trigger this long after take-off
  bool vis_mono = false;       // the VIS cameras as monochrome machine-vision cameras (8-bit grey; what `emulate` serves)
  sim::Vlp16Model lidar;
  // The rig's rangefinder (fixed along its beam, T_rig_rangefinder) in tracking mode from
  // take-off; 0: none.
  double rangefinder_rate_hz = 10;
  sim::RangefinderModel rangefinder;
  std::function<void(int, int, const std::string&)> progress;

  bool IsValid(std::string* why) const;
};

// The flight as a measurement stream: the simulator beside the dataset reader (io::DatasetSource)
// and the drivers (hw::Device) behind rig::MeasurementSource. The IMU's samples, every camera's
// frame at its (jittered) trigger, rendered only when the stream reaches it, the revolution
// centred on each trigger and the rangefinder's readings, in rig-time order (ties: IMU, lidar,
// rangefinder, cameras in rig order). Each
// measurement's rig time is the simulated truth; it has no device or host time (-1).
class FlightSource : public rig::MeasurementSource {
 public:
  // `scenario` and `imu` must outlive the source. InputError for invalid options (dir unused).
  FlightSource(const Scenario& scenario, const sim::ImuModel& imu, const FlightDatasetOptions& options);
  ~FlightSource() override;
  std::optional<rig::Measurement> Next() override;
  // The rig's pose in the city at rig time t_ns (the truth), and the trigger times (rig clock).
  geometry::Pose T_city_rig(int64_t t_ns) const;
  const std::vector<int64_t>& triggers() const { return triggers_; }
  size_t frames() const { return frames_.size(); }  // camera frames in the stream
  const std::vector<const SimCamera*>& cameras() const { return cameras_; }
  // The revolutions streamed so far as the sensor fired them (before its packets' quantisation):
  // what the dataset's capture.pcap encodes.
  const std::vector<rig::LidarScan>& revolutions_sent() const { return revolutions_sent_; }

 private:
  struct Impl;
  const Scenario& s_;
  FlightDatasetOptions o_;
  std::unique_ptr<Impl> impl_;
  std::vector<int64_t> triggers_;
  std::vector<const SimCamera*> cameras_;
  struct Frame {
    int64_t t_ns;
    int trigger;
    const SimCamera* camera;
  };
  std::vector<Frame> frames_;  // in time order
  std::vector<rig::ImuSample> imu_;
  std::vector<int64_t> readings_;  // the rangefinder's times
  std::vector<rig::LidarScan> revolutions_sent_;
  size_t next_imu_ = 0, next_frame_ = 0, next_scan_ = 0, next_reading_ = 0;
};

// Writes the dataset (sequence "flight") from FlightSource, with the truth; `imu` is the simulated
// device. Returns the frames rendered.
int SimulateFlightDataset(const Scenario& scenario, const sim::ImuModel& imu, const FlightDatasetOptions& options);

}  // namespace panoptes::validation
