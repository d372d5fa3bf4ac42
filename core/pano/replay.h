// The ROI on recorded data (issue 9): a dataset sequence (core/io/dataset.h, a `flight`
// recorded by a rig or simulated) streamed through io::DatasetSource into the one ROI path
// (core/pano/roi_pipeline.h) with a rig file's calibration: what `panoptes pano` runs.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "core/io/dataset.h"
#include "core/pano/roi_pipeline.h"
#include "core/rig/rig.h"

namespace panoptes::pano {

struct ReplayOptions {
  std::string sequence = "flight";
  // The ROI path's; its gravity, IMU rate and lidar rate are taken from the dataset.
  RoiPipelineOptions pipeline;
};

// The reference camera's frames of the sequence, rig time, in order; InputError naming the
// dataset where the sequence, the reference or the rig's IMU or range sensor has no record.
std::vector<int64_t> ReferenceFrameTimes(const io::DatasetReader& dataset, const rig::Rig& rig, const ReplayOptions& options);

// Streams the sequence through the ROI path; `sink` gets each frame as it completes (in time
// order). Frames and revolutions no wanted frame can use are not read. Returns the calibration
// monitor as it ended.
RegistrationMonitor ReplayDataset(const io::DatasetReader& dataset, const rig::Rig& rig, const ReplayOptions& options,
                   const std::function<void(RoiFrame&&)>& sink);

}  // namespace panoptes::pano
