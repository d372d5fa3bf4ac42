#include "core/io/camera_yaml.h"

#include <algorithm>
#include <cmath>
#include <set>

#include <Eigen/Eigenvalues>
#include <opencv2/core.hpp>

#include "core/common/error.h"
#include "core/rig/band.h"

namespace panoptes::io {

std::string CheckBandName(const std::string& band, const std::string& source) {
  return rig::BandName(rig::BandFromName(band, source));
}

namespace {

// Keys of OpenCV's calibration sample output (accepted and ignored) and ours.
const std::set<std::string>& KnownKeys() {
  static const std::set<std::string> keys = {
      // ours
      "format_version", "camera_name", "band", "intrinsics_std", "intrinsics_covariance", "views_used", "views_rejected",
      // OpenCV calibration sample (both its 4.x snake_case and 2.x camelCase spellings)
      "calibration_time", "calibration_Time", "nr_of_frames", "nrOfFrames", "image_width",
      "image_Width", "image_height", "image_Height", "board_width", "board_Width", "board_height",
      "board_Height", "square_size", "square_Size", "fix_aspect_ratio", "FixAspectRatio", "flags",
      "flagValue", "fisheye_model", "camera_matrix", "Camera_Matrix", "distortion_coefficients",
      "Distortion_Coefficients", "avg_reprojection_error", "Avg_Reprojection_Error",
      "per_view_reprojection_errors", "Per_View_Reprojection_Errors", "extrinsic_parameters",
      "Extrinsic_Parameters", "image_points", "Image_points", "grid_points"};
  return keys;
}

cv::FileNode FirstOf(const cv::FileStorage& fs, std::initializer_list<const char*> names) {
  for (const char* n : names) {
    cv::FileNode node = fs[n];
    if (!node.empty()) return node;
  }
  return cv::FileNode();
}


// A matrix of the file, read only after its declared size is checked: OpenCV allocates what
// `rows` x `cols` say before reading `data`, so a corrupt size would ask for gigabytes.
cv::Mat ReadMatrix(const cv::FileNode& node, int max_values, const std::string& path, const std::string& key) {
  cv::Mat m;
  if (node.empty()) return m;
  if (node.isMap()) {
    const cv::FileNode rows = node["rows"], cols = node["cols"], data = node["data"];
    PANOPTES_INPUT_CHECK(rows.isInt() && cols.isInt() && data.isSeq(), path, key << ": an opencv-matrix needs integer rows, cols and a data list");
    const int r = int(rows), c = int(cols);
    PANOPTES_INPUT_CHECK(r >= 0 && c >= 0 && int64_t(r) * c <= max_values, path,
                         key << ": " << r << "x" << c << " is not a matrix of at most " << max_values << " values");
    PANOPTES_INPUT_CHECK(int64_t(data.size()) == int64_t(r) * c, path,
                         key << ": data holds " << data.size() << " values, rows x cols = " << int64_t(r) * c);
  } else {
    PANOPTES_INPUT_CHECK(node.isSeq() && int(node.size()) <= max_values, path, key << ": not a matrix of at most " << max_values << " values");
  }
  node >> m;
  return m;
}

// One line, whatever the library put in its message.
std::string OneLine(std::string s) {
  std::replace(s.begin(), s.end(), '\n', ' ');
  return s;
}

CameraFile ParseCameraYaml(const std::string& path) {
  cv::FileStorage fs;
  PANOPTES_INPUT_CHECK(fs.open(path, cv::FileStorage::READ | cv::FileStorage::FORMAT_AUTO), path,
                       "cannot open camera file");
  PANOPTES_INPUT_CHECK(fs.root().isMap(), path, "top level must be a map of keys");
  for (const std::string& key : fs.root().keys())
    PANOPTES_INPUT_CHECK(KnownKeys().count(key), path, "unknown key '" << key << "'");

  CameraFile out;
  if (!fs["format_version"].empty()) {
    const int v = int(fs["format_version"]);
    PANOPTES_INPUT_CHECK(v == CameraFile::kFormatVersion, path,
                         "format_version " << v << " is not supported (expected "
                                           << CameraFile::kFormatVersion << ")");
  }
  if (!fs["camera_name"].empty()) out.camera_name = std::string(fs["camera_name"]);
  if (!fs["band"].empty()) out.band = CheckBandName(std::string(fs["band"]), path + ": band");
  const cv::FileNode w = FirstOf(fs, {"image_width", "image_Width"});
  const cv::FileNode h = FirstOf(fs, {"image_height", "image_Height"});
  PANOPTES_INPUT_CHECK(!w.empty() && !h.empty(), path, "missing key image_width / image_height");
  out.camera.width = int(w);
  out.camera.height = int(h);
  PANOPTES_INPUT_CHECK(out.camera.width > 0 && out.camera.height > 0 &&
                           out.camera.width <= 65536 && out.camera.height <= 65536,
                       path, "image size " << out.camera.width << "x" << out.camera.height
                                           << " is not in 1..65536");
  cv::Mat K, D;
  K = ReadMatrix(FirstOf(fs, {"camera_matrix", "Camera_Matrix"}), 9, path, "camera_matrix");
  D = ReadMatrix(FirstOf(fs, {"distortion_coefficients", "Distortion_Coefficients"}), 14, path, "distortion_coefficients");
  PANOPTES_INPUT_CHECK(K.rows == 3 && K.cols == 3, path,
                       "camera_matrix must be a 3x3 matrix, got " << K.rows << "x" << K.cols);
  PANOPTES_INPUT_CHECK(D.total() == 4 || D.total() == 5, path,
                       "distortion_coefficients must hold 4 or 5 values (k1 k2 p1 p2 [k3]), got "
                           << D.total());
  K.convertTo(K, CV_64F);
  D.convertTo(D, CV_64F);
  const double* k = K.ptr<double>();
  PANOPTES_INPUT_CHECK(cv::checkRange(K) && cv::checkRange(D), path,
                       "camera_matrix or distortion_coefficients hold non-finite values");
  PANOPTES_INPUT_CHECK(k[0] > 0 && k[4] > 0, path,
                       "camera_matrix focal lengths fx = " << k[0] << ", fy = " << k[4]
                                                           << " must be positive");
  PANOPTES_INPUT_CHECK(k[1] == 0 && k[3] == 0 && k[6] == 0 && k[7] == 0 && k[8] == 1, path,
                       "camera_matrix must be [fx 0 cx; 0 fy cy; 0 0 1] (no skew)");
  std::array<double, 5> dist{};
  for (size_t i = 0; i < D.total(); ++i) dist[i] = D.ptr<double>()[i];
  out.camera = camera::CameraModel::FromPinhole(out.camera.width, out.camera.height, k[0], k[4],
                                                k[2], k[5], dist);
  if (!fs["intrinsics_std"].empty()) {
    cv::Mat S;
    S = ReadMatrix(fs["intrinsics_std"], camera::BrownConrady::kNumParams, path, "intrinsics_std");
    PANOPTES_INPUT_CHECK(S.total() == camera::BrownConrady::kNumParams, path,
                         "intrinsics_std must hold 9 values (fx fy cx cy k1 k2 p1 p2 k3)");
    S.convertTo(S, CV_64F);
    std::array<double, camera::BrownConrady::kNumParams> s{};
    for (size_t i = 0; i < s.size(); ++i) {
      s[i] = S.ptr<double>()[i];
      PANOPTES_INPUT_CHECK(std::isfinite(s[i]) && s[i] >= 0, path,
                           "intrinsics_std value " << i << " = " << s[i] << " must be finite and >= 0");
    }
    out.intrinsics_std = s;
  }
  if (!fs["intrinsics_covariance"].empty()) {
    cv::Mat C;
    C = ReadMatrix(fs["intrinsics_covariance"], 81, path, "intrinsics_covariance");
    constexpr int n = camera::BrownConrady::kNumParams;
    PANOPTES_INPUT_CHECK(C.rows == n && C.cols == n, path,
                         "intrinsics_covariance must be a 9x9 matrix (fx fy cx cy k1 k2 p1 p2 k3), got " << C.rows << "x" << C.cols);
    C.convertTo(C, CV_64F);
    estimation::IntrinsicsCovariance cov;
    for (int r = 0; r < n; ++r)
      for (int c = 0; c < n; ++c) cov(r, c) = C.at<double>(r, c);
    PANOPTES_INPUT_CHECK(cov.allFinite(), path, "intrinsics_covariance holds non-finite values");
    PANOPTES_INPUT_CHECK((cov - cov.transpose()).cwiseAbs().maxCoeff() <= 1e-9 * std::max(1.0, cov.cwiseAbs().maxCoeff()), path,
                         "intrinsics_covariance is not symmetric");
    const Eigen::SelfAdjointEigenSolver<estimation::IntrinsicsCovariance> eig(0.5 * (cov + cov.transpose()));
    PANOPTES_INPUT_CHECK(eig.eigenvalues().minCoeff() >= -1e-9 * std::max(1e-300, eig.eigenvalues().maxCoeff()), path,
                         "intrinsics_covariance is not positive semi-definite (eigenvalue " << eig.eigenvalues().minCoeff() << ")");
    out.intrinsics_covariance = cov;
  }
  const cv::FileNode e = FirstOf(fs, {"avg_reprojection_error", "Avg_Reprojection_Error"});
  if (!e.empty()) {
    out.avg_reprojection_error = double(e);
    PANOPTES_INPUT_CHECK(std::isfinite(*out.avg_reprojection_error) && *out.avg_reprojection_error >= 0, path,
                         "avg_reprojection_error " << *out.avg_reprojection_error << " must be finite and >= 0");
  }
  for (const char* key : {"views_used", "views_rejected"}) {
    if (fs[key].empty()) continue;
    const int v = int(fs[key]);
    PANOPTES_INPUT_CHECK(v >= 0, path, key << " " << v << " must be >= 0");
    (std::string(key) == "views_used" ? out.views_used : out.views_rejected) = v;
  }
  return out;
}

}  // namespace

CameraFile ReadCameraYaml(const std::string& path) {
  // OpenCV's parser reports malformed files with cv::Exception and, on some, std::length_error
  // or std::bad_alloc from its own string handling (found by tests/core/camera_yaml_test.cc).
  try {
    return ParseCameraYaml(path);
  } catch (const InputError&) {
    throw;
  } catch (const cv::Exception& e) {
    throw InputError(path, "not a valid OpenCV YAML/XML/JSON camera file: " + OneLine(e.err));
  } catch (const std::exception& e) {
    throw InputError(path, std::string("not a valid OpenCV YAML/XML/JSON camera file: ") + OneLine(e.what()));
  }
}

void WriteCameraYaml(const std::string& path, const CameraFile& file) {
  cv::FileStorage fs;
  try {
    fs.open(path, cv::FileStorage::WRITE);
  } catch (const cv::Exception& e) {
    throw InputError(path, "cannot write: " + e.err);
  }
  PANOPTES_INPUT_CHECK(fs.isOpened(), path, "cannot open for writing");
  const auto& c = file.camera;
  fs << "format_version" << CameraFile::kFormatVersion;
  if (!file.camera_name.empty()) fs << "camera_name" << file.camera_name;
  if (!file.band.empty()) fs << "band" << file.band;
  fs << "image_width" << c.width << "image_height" << c.height;
  const cv::Mat K = (cv::Mat_<double>(3, 3) << c.fx(), 0, c.cx(), 0, c.fy(), c.cy(), 0, 0, 1);
  const auto d = c.distortion();
  const cv::Mat D = (cv::Mat_<double>(5, 1) << d[0], d[1], d[2], d[3], d[4]);
  fs << "camera_matrix" << K << "distortion_coefficients" << D;
  if (file.avg_reprojection_error) fs << "avg_reprojection_error" << *file.avg_reprojection_error;
  if (file.intrinsics_std) {
    cv::Mat S(1, camera::BrownConrady::kNumParams, CV_64F);
    for (int i = 0; i < S.cols; ++i) S.at<double>(i) = (*file.intrinsics_std)[i];
    fs << "intrinsics_std" << S;
  }
  if (file.intrinsics_covariance) {
    cv::Mat C(camera::BrownConrady::kNumParams, camera::BrownConrady::kNumParams, CV_64F);
    for (int r = 0; r < C.rows; ++r)
      for (int c = 0; c < C.cols; ++c) C.at<double>(r, c) = (*file.intrinsics_covariance)(r, c);
    fs << "intrinsics_covariance" << C;
  }
  if (file.views_used) fs << "views_used" << *file.views_used;
  if (file.views_rejected) fs << "views_rejected" << *file.views_rejected;
}

}  // namespace panoptes::io
