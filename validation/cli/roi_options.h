// The ROI path's command-line options, shared by `panoptes pano` (a dataset) and `panoptes live`
// (the devices): one place for their names, help and parsing (core/pano/roi_pipeline.h).
#pragma once

#include <string>

#include <CLI/CLI.hpp>

#include "core/pano/roi_pipeline.h"

namespace panoptes::cli {

struct RoiCli {
  std::string size = "1024x768", fov = "40x30", look = "0,0", eye = "0,0,0";
  std::string range = "lidar", depth = "continuous", fusion = "thermal-priority", blend = "feather", imu_calibration;
  double sync_ms = 5, rest_s = 1, monitor_arcmin = 3;
  int monitor_frames = 3;
  bool no_deskew = false;
};

// `look_help`: what --look accepts (live also takes a head tracker).
void AddRoiOptions(CLI::App* cmd, RoiCli* o, const std::string& look_help);
// The pipeline's options from them (InputError naming the option); `look` is parsed as AZ,EL
// unless `parse_look` is false.
pano::RoiPipelineOptions ParseRoiOptions(const RoiCli& o, bool parse_look = true);
// "A<sep>B" as two numbers; false on anything else.
bool ParsePair(const std::string& s, char sep, double* a, double* b);

}  // namespace panoptes::cli
