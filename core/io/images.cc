#include "core/io/images.h"

#include <glob.h>

#include <opencv2/imgcodecs.hpp>

#include "core/common/error.h"

namespace panoptes::io {

std::vector<std::string> ExpandImagePaths(const std::vector<std::string>& args) {
  std::vector<std::string> files;
  for (const auto& a : args) {
    if (a.find_first_of("*?[") == std::string::npos) {
      files.push_back(a);
      continue;
    }
    glob_t g{};
    const int rc = glob(a.c_str(), 0, nullptr, &g);
    if (rc == 0)
      for (size_t i = 0; i < g.gl_pathc; ++i) files.emplace_back(g.gl_pathv[i]);
    globfree(&g);
    PANOPTES_INPUT_CHECK(rc == 0, a, "the pattern matches no file");
  }
  return files;
}

namespace {

// The image as stored (cv::IMREAD_UNCHANGED); an InputError naming the file when it cannot be.
cv::Mat ReadImage(const std::string& path) {
  cv::Mat im;
  try {
    im = cv::imread(path, cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& e) {
    throw InputError(path, "cannot decode image: " + e.err);
  }
  PANOPTES_INPUT_CHECK(!im.empty(), path, "cannot read or decode image (missing, truncated or not an image)");
  return im;
}

}  // namespace

std::vector<calib::NamedImage> LoadImages(const std::vector<std::string>& files) {
  std::vector<calib::NamedImage> images;
  for (const auto& f : files) {
    const cv::Mat im = ReadImage(f);
    PANOPTES_INPUT_CHECK((im.depth() == CV_8U || im.depth() == CV_16U) && (im.channels() == 1 || im.channels() >= 3), f,
                         "image is " << DescribePixels(im) << ": calibration images are 8- or 16-bit, mono, BGR or BGRA");
    PANOPTES_INPUT_CHECK(images.empty() || im.size() == images[0].image.size(), f,
                         "image is " << im.cols << "x" << im.rows << " but " << images[0].name << " is "
                                     << images[0].image.cols << "x" << images[0].image.rows);
    PANOPTES_INPUT_CHECK(images.empty() || im.type() == images[0].image.type(), f,
                         "image is " << DescribePixels(im) << " but " << images[0].name << " is " << DescribePixels(images[0].image)
                                     << ": one camera's images share channels and bit depth");
    images.push_back({f, im});
  }
  return images;
}

std::string DescribePixels(const cv::Mat& image) {
  const int depth = image.depth();
  const char* bits = depth == CV_8U ? "8-bit" : depth == CV_16U ? "16-bit" : depth == CV_8S ? "signed 8-bit"
                   : depth == CV_16S ? "signed 16-bit" : depth == CV_32S ? "32-bit integer" : depth == CV_32F ? "32-bit float" : "64-bit float";
  return std::to_string(image.channels()) + "-channel " + bits;
}

cv::Mat ReadCameraFrame(const std::string& path, const std::string& camera, rig::Band band, int width, int height) {
  const cv::Mat im = ReadImage(path);
  PANOPTES_INPUT_CHECK(im.cols == width && im.rows == height, path,
                       "is " << im.cols << "x" << im.rows << " but camera " << camera << " is " << width << "x" << height);
  PANOPTES_INPUT_CHECK(im.depth() == CV_8U || im.depth() == CV_16U, path, "is " << DescribePixels(im) << ": frames are 8- or 16-bit");
  if (band == rig::Band::kVis)
    PANOPTES_INPUT_CHECK(im.channels() == 1 || im.channels() == 3, path,
                         "is " << DescribePixels(im) << ": a visible camera's frames are mono or 3-channel (BGR)");
  else
    PANOPTES_INPUT_CHECK(im.channels() == 1, path,
                         "is " << DescribePixels(im) << " but camera " << camera << " is " << rig::BandName(band)
                               << ": its frames must be single-channel (raw counts; a false-colour export hides the radiometry)");
  return im;
}

}  // namespace panoptes::io
