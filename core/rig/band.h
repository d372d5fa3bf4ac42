// Spectral band of a camera: one enum everywhere (renderer, sensor models, calibration files,
// rig). Names in files and on the command line: "vis", "swir", "lwir".
#pragma once

#include <string>

namespace panoptes::rig {

enum class Band { kVis, kSwir, kLwir };

const char* BandName(Band band);
// Throws InputError(source) for a name that is not a band.
Band BandFromName(const std::string& name, const std::string& source);

}  // namespace panoptes::rig
