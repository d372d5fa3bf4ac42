// `panoptes dataset check`: a dataset read strictly (every file through io::DatasetReader, so the
// first malformed file or row is an InputError naming it), summarised per sequence and sensor:
// the sample count, the time range, the gaps, the frames a camera's counter says were lost, and
// files in data/ that no data.csv row lists (what an interrupted recording leaves behind).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/io/dataset.h"

namespace panoptes::io {

struct StreamSummary {
  std::string sequence, sensor;
  SensorType type = SensorType::kCamera;
  int64_t samples = 0;
  int64_t t_first_ns = 0, t_last_ns = 0;
  double median_interval_s = 0;  // 0 with fewer than 2 samples
  // Intervals longer than twice the median (a device that stopped answering): count, the
  // longest, and the first few as (t_before_ns, t_after_ns).
  int64_t gaps = 0;
  double longest_gap_s = 0;
  std::vector<std::pair<int64_t, int64_t>> first_gaps;
  int64_t lost_frames = -1;     // cameras with a frame counter: counter steps beyond 1; -1 unknown
  int64_t counter_resets = 0;   // the counter did not increase (a wrap, a camera reconnected)
  int64_t unlisted_files = 0;   // files in data/ no row lists (temporaries of an interrupted write included)
};

struct DatasetSummary {
  std::vector<StreamSummary> streams;
};

// Throws InputError (file and line) on the first problem a reader of the dataset would refuse.
// decode_images: every frame is decoded as well (slow on large recordings).
DatasetSummary CheckDataset(const std::string& dir, bool decode_images = false);

// One line per stream, for the console.
std::string FormatSummary(const DatasetSummary& summary);

}  // namespace panoptes::io
