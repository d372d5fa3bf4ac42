// The calibration monitor (issue 20): the image-based registration estimate per overlapping
// pair of layers (core/pano/registration.h), watched frame by frame. When a pair's consistent
// shift stays beyond a bound, with its std well below the bound, over several consecutive
// estimates, the rig's calibration of that pair has likely moved (a knock, a mount creeping
// with temperature): the monitor warns once per episode, naming the pair and the direction.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/pano/registration.h"

namespace panoptes::pano {

struct RegistrationMonitorOptions {
  double bound_arcmin = 3;  // a consistent shift beyond this ...
  double std_ratio = 3;     // ... with its std (larger axis) at most bound / this ...
  int frames = 3;           // ... in this many consecutive estimates of the pair warns
  int min_tiles = 5;        // estimates from fewer kept tiles are not judged
  bool IsValid(std::string* why) const;
};

struct RegistrationWarning {
  std::string a, b;
  int64_t t_ns = 0;                 // the estimate that completed the episode
  double arcmin = 0;                // the mean consistent shift over the episode
  double right_arcmin = 0, down_arcmin = 0;  // b's content relative to a's
  std::string message;              // one line: the pair, the shift and its direction
};

class RegistrationMonitor {
 public:
  explicit RegistrationMonitor(RegistrationMonitorOptions options = {});
  // One frame's estimate of a pair, `arcmin_per_px` at the ROI centre (1 / fx, in arcmin).
  // Returns the warning when this estimate completes an episode.
  std::optional<RegistrationWarning> Add(int64_t t_ns, const PairRegistration& reg, double arcmin_per_px);
  const std::vector<RegistrationWarning>& warnings() const { return warnings_; }
  // pano.json's `registration_monitor`: the options, per pair the series [{t_ns, tiles,
  // shift_arcmin [right, down] or null, std_arcmin or null, beyond}], and the warnings.
  nlohmann::json ToJson() const;

 private:
  struct Estimate {
    int64_t t_ns;
    int tiles;
    std::optional<std::pair<double, double>> shift_arcmin, std_arcmin;
    bool beyond;  // judged, beyond the bound, std well below it
  };
  struct Pair {
    std::vector<Estimate> series;
    int run = 0;          // consecutive estimates beyond
    bool warned = false;  // in the current episode
  };
  RegistrationMonitorOptions o_;
  std::map<std::pair<std::string, std::string>, Pair> pairs_;
  std::vector<RegistrationWarning> warnings_;
};

}  // namespace panoptes::pano
