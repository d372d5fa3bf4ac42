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

std::vector<calib::NamedImage> LoadImages(const std::vector<std::string>& files) {
  std::vector<calib::NamedImage> images;
  for (const auto& f : files) {
    cv::Mat im;
    try {
      im = cv::imread(f, cv::IMREAD_UNCHANGED);
    } catch (const cv::Exception& e) {
      throw InputError(f, "cannot decode image: " + e.err);
    }
    PANOPTES_INPUT_CHECK(!im.empty(), f, "cannot read or decode image");
    PANOPTES_INPUT_CHECK(images.empty() || im.size() == images[0].image.size(), f,
                         "image is " << im.cols << "x" << im.rows << " but " << images[0].name << " is "
                                     << images[0].image.cols << "x" << images[0].image.rows);
    images.push_back({f, im});
  }
  return images;
}

}  // namespace panoptes::io
