// Image files for calibration: glob expansion and loading with one-line errors naming the file
// (unreadable, undecodable, or of another size than the first), for every command alike.
#pragma once

#include <string>
#include <vector>

#include "core/calib/chessboard.h"

namespace panoptes::io {

// Files named by arguments that are paths or quoted globs ('dir/*.png'), in order; a glob that
// matches nothing is an InputError naming it.
std::vector<std::string> ExpandImagePaths(const std::vector<std::string>& args);

// 8/16-bit, 1/3/4-channel images as stored (cv::IMREAD_UNCHANGED); all must share one size.
std::vector<calib::NamedImage> LoadImages(const std::vector<std::string>& files);

}  // namespace panoptes::io
