#include <glob.h>

#include <cstdio>
#include <fstream>
#include <memory>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "core/calib/chessboard.h"
#include "core/calib/intrinsics.h"
#include "core/common/error.h"
#include "core/io/camera_yaml.h"
#include "validation/cli/commands.h"

namespace panoptes::cli {
namespace {

std::vector<std::string> ExpandImages(const std::vector<std::string>& args) {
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

void ParseBoard(const std::string& s, int* cols, int* rows) {
  const auto x = s.find_first_of("xX");
  PANOPTES_INPUT_CHECK(x != std::string::npos, "--board", "'" << s << "' is not <cols>x<rows> (inner corners), e.g. 9x6");
  try {
    size_t a = 0, b = 0;
    *cols = std::stoi(s.substr(0, x), &a);
    *rows = std::stoi(s.substr(x + 1), &b);
    PANOPTES_INPUT_CHECK(a == x && b == s.size() - x - 1, "--board", "'" << s << "' is not <cols>x<rows>");
  } catch (const std::logic_error&) {
    throw InputError("--board", "'" + s + "' is not <cols>x<rows> (inner corners), e.g. 9x6");
  }
  PANOPTES_INPUT_CHECK(*cols >= 2 && *rows >= 2, "--board", "'" << s << "' needs at least 2x2 inner corners");
}

}  // namespace

void RegisterCalibrate(CLI::App& app) {
  auto* cal = app.add_subcommand("calibrate", "Calibrations of the paper (METHOD.md).");
  cal->require_subcommand(1);
  struct Opts {
    std::vector<std::string> images;
    std::string board, band, out, json;
    double square = 0;
    calib::IntrinsicsOptions io;
    bool no_reject = false;
  };
  auto o = std::make_shared<Opts>();
  auto* cmd = cal->add_subcommand("intrinsics", "Intrinsic calibration (pinhole + Brown-Conrady k1 k2 p1 p2 k3) from "
                                                "chessboard images: photographs of a printed board or rendered views.");
  cmd->add_option("--images", o->images, "image files or quoted globs ('dir/*.png'); 8/16-bit, grey or colour")
      ->required()->expected(1, -1);
  cmd->add_option("--board", o->board, "inner corners <cols>x<rows>, e.g. 9x6")->required();
  cmd->add_option("--square", o->square, "square side, metres (sets the unit of the board poses)")->required()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--band", o->band, "vis | swir | lwir; lwir inverts the image before detection (heated "
                                     "target: the pattern is negative)")->check(CLI::IsMember({"vis", "swir", "lwir"}));
  cmd->add_option("--out", o->out, "camera YAML to write (OpenCV layout + std devs, docs/formats.md)");
  cmd->add_option("--json", o->json, "metrics JSON to write (rms_px, fx, fy, cx, cy, dist, std, views_used, ...)");
  cmd->add_flag("--fix-aspect-ratio", o->io.fix_aspect_ratio, "estimate one focal length (fy/fx = 1)");
  cmd->add_flag("--fix-principal-point", o->io.fix_principal_point, "keep the principal point at the image centre");
  cmd->add_flag("--zero-tangent", o->io.zero_tangential, "p1 = p2 = 0");
  cmd->add_flag("--fix-k3", o->io.fix_k3, "k3 = 0 (narrow lenses; fewer views)");
  cmd->add_option("--outlier-factor", o->io.outlier_view_factor,
                  "reject views whose RMS exceeds this multiple of the median view RMS; <= 0 keeps all")->capture_default_str();
  cmd->callback([o] {
    calib::ChessboardOptions co;
    ParseBoard(o->board, &co.cols, &co.rows);
    co.invert = o->band == "lwir";
    std::vector<calib::NamedImage> images;
    for (const auto& f : ExpandImages(o->images)) {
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
    const auto det = calib::DetectBoardViews(images, co, o->square);
    for (const auto& f : det.failures) std::fprintf(stderr, "panoptes: warning: %s\n", f.c_str());
    PANOPTES_INPUT_CHECK(!det.views.empty(), "calibration", "the " << o->board << " board was not found in any of the "
                                                                    << images.size() << " images");
    const auto s = calib::CalibrateIntrinsics(det.views, images[0].image.cols, images[0].image.rows, o->io);
    if (!s.message.empty()) std::fprintf(stderr, "panoptes: warning: %s\n", s.message.c_str());
    if (!o->out.empty())
      io::WriteCameraYaml(o->out, {"", o->band, s.camera, s.stddev, s.rms_px, s.views_used, s.views_rejected});
    nlohmann::json j;
    j["rms_px"] = s.rms_px;
    j["fx"] = s.camera.fx();
    j["fy"] = s.camera.fy();
    j["cx"] = s.camera.cx();
    j["cy"] = s.camera.cy();
    const auto d = s.camera.distortion();
    j["dist"] = std::vector<double>(d.begin(), d.end());
    j["std"] = {{"fx", s.stddev[0]}, {"fy", s.stddev[1]}, {"cx", s.stddev[2]}, {"cy", s.stddev[3]},
                {"dist", {s.stddev[4], s.stddev[5], s.stddev[6], s.stddev[7], s.stddev[8]}}};
    j["views_used"] = s.views_used;
    j["views_rejected"] = s.views_rejected;
    j["coverage"] = s.coverage;
    j["detection_failures"] = det.failures;
    nlohmann::json per_view = nlohmann::json::array();
    for (size_t i = 0; i < det.views.size(); ++i)
      per_view.push_back({{"image", det.views[i].name}, {"rms_px", s.view_rms_px[i]}, {"rejected", bool(s.view_rejected[i])}});
    j["views"] = per_view;
    if (!s.message.empty()) j["warning"] = s.message;
    if (!o->json.empty()) {
      std::ofstream f(o->json);
      PANOPTES_INPUT_CHECK(f.good(), o->json, "cannot write JSON");
      f << j.dump(2) << "\n";
    }
    std::printf("rms %.4f px, fx %.3f fy %.3f cx %.3f cy %.3f, %d views used, %d rejected\n", s.rms_px, s.camera.fx(),
                s.camera.fy(), s.camera.cx(), s.camera.cy(), s.views_used, s.views_rejected);
  });
}

}  // namespace panoptes::cli
