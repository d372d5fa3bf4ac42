// The procedural city (scenes/city/) as the panorama's scene: its file, its frame, its light,
// and a rig camera's frame of it. Shared by the pano stage and the simulated flight.
#pragma once

#include <string>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "core/geometry/pose.h"
#include "sim/embree_scene.h"
#include "validation/scenario.h"

namespace panoptes::validation {

// scenes/city/default_city.glb of the scenes directory.
std::string DefaultCityGltf();

// The city's glTF frame (x along the flight line, y up, z to its right) into the level z-up
// world of the IMU (x along the line, y left, z up): v_zup = kZupFromCity * v_city.
const Eigen::Matrix3d& ZupFromCity();
// A level rig looking along the line: the reference camera's axes (x right, y down, z forward)
// in the body frame of sim::FlightTrajectory (x forward, y left, z up).
const Eigen::Matrix3d& BodyFromLevelRig();

// The scenario's render options with the city's sun (high, to the left of the line) and shadows.
sim::RenderOptions CityRenderOptions(const Scenario& scenario);
// `camera`'s frame of the city from T_city_cam, through its sensor with auto exposure (VIS in
// colour, 8UC3); `key` names the frame's noise and sampling streams.
cv::Mat RenderCityFrame(const Scenario& scenario, const SimCamera& camera, const sim::EmbreeScene& city,
                        const geometry::Pose& T_city_cam, const std::string& key);

}  // namespace panoptes::validation
