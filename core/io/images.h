// Image files for calibration: glob expansion and loading with one-line errors naming the file
// (unreadable, undecodable, or of another size than the first), for every command alike.
#pragma once

#include <string>
#include <vector>

#include "core/calib/chessboard.h"
#include "core/rig/band.h"

namespace panoptes::io {

// Files named by arguments that are paths or quoted globs ('dir/*.png'), in order; a glob that
// matches nothing is an InputError naming it.
std::vector<std::string> ExpandImagePaths(const std::vector<std::string>& args);

// 8/16-bit, 1/3/4-channel images as stored (cv::IMREAD_UNCHANGED); all must share one size,
// channel count and bit depth (an InputError naming the first that does not).
std::vector<calib::NamedImage> LoadImages(const std::vector<std::string>& files);

// One frame of a camera as recorded (cv::IMREAD_UNCHANGED), checked against the camera:
// width x height pixels, 8- or 16-bit, 1 channel for SWIR and LWIR (a 3-channel thermal frame is
// a false-colour export whose palette hides the radiometry), 1 or 3 (BGR) for VIS. Anything else,
// an unreadable or truncated file included, is an InputError naming the file.
cv::Mat ReadCameraFrame(const std::string& path, const std::string& camera, rig::Band band, int width, int height);

// "3-channel 8-bit" for messages.
std::string DescribePixels(const cv::Mat& image);

}  // namespace panoptes::io
