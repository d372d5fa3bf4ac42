// A simulated flight over the procedural city (`panoptes simulate flight`, issue 9): the rig on
// a low, weaving flight (sim::FlightTrajectory) along the street, every rig camera triggered at
// camera_rate_hz (each trigger jittered by up to 0.5 ms), the IMU recording throughout from a
// rest on the ground, a VLP-16 revolution per trigger; written as one sequence of kind
// `flight` in the dataset layout (core/io/dataset.h) that `panoptes pano` reads, with the truth
// in DIR/truth/: rig.yaml and flight.csv (the rig's pose in the city at each trigger).
//
// Simplifications, named: the rig's position comes from the trajectory, the IMU sits at the rig
// origin (its 0.1 m lever arm's accelerations, below 3 mm/s^2 here, are left out), and each
// lidar revolution is cast from the rig's pose at its trigger (a still rig for 0.1 s: its
// points carry their firing times, but the motion within a revolution is not simulated).
#pragma once

#include <functional>
#include <string>

#include "sim/imu_simulator.h"
#include "sim/lidar.h"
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
  sim::Vlp16Model lidar;
  std::function<void(int, int, const std::string&)> progress;

  bool IsValid(std::string* why) const;
};

// Writes the dataset (sequence "flight"); `imu` is the simulated device. Returns the frames rendered.
int SimulateFlightDataset(const Scenario& scenario, const sim::ImuModel& imu, const FlightDatasetOptions& options);

}  // namespace panoptes::validation
