#include "validation/cli/roi_options.h"

#include <sstream>

#include "core/common/error.h"
#include "core/io/results_json.h"
#include "validation/cli/commands.h"

namespace panoptes::cli {

bool ParsePair(const std::string& s, char sep, double* a, double* b) {
  std::istringstream is(s);
  char c = 0;
  std::string rest;
  return bool(is >> *a >> c >> *b) && c == sep && !(is >> rest);
}

void AddRoiOptions(CLI::App* cmd, RoiCli* o, const std::string& look_help) {
  cmd->add_option("--size", o->size, "ROI size WxH, pixels")->capture_default_str();
  cmd->add_option("--fov", o->fov, "ROI field of view WxH, degrees")->capture_default_str();
  cmd->add_option("--look", o->look, look_help)->capture_default_str();
  cmd->add_option("--eye", o->eye, "the viewer's eye X,Y,Z in the horizon frame, metres (x right, y down, z forward; "
                                   "the paper's t_head = [0, 2, 2] is --eye 0,-2,-2)")->capture_default_str();
  cmd->add_option("--range", o->range, "lidar | lrf | none (every pixel at 10 km)")->capture_default_str()
      ->check(CLI::IsMember({"lidar", "lrf", "none"}));
  cmd->add_option("--depth", o->depth, "paper (three nearest range points) | continuous (Delaunay surface)")->capture_default_str()
      ->check(CLI::IsMember({"paper", "continuous"}));
  cmd->add_option("--fusion", o->fusion, "vis | thermal-priority | alpha | colormap")->capture_default_str()
      ->check(CLI::IsMember({"vis", "thermal-priority", "alpha", "colormap"}));
  cmd->add_option("--blend", o->blend, "the visible layers: feather | multiband (5 Laplacian bands; no ghosting of fine detail)")
      ->capture_default_str()->check(CLI::IsMember({"feather", "multiband"}));
  cmd->add_flag("--no-deskew", o->no_deskew, "use each lidar point as measured (default: turned to the frame's time with the "
                                            "attitude at its firing time)");
  cmd->add_option("--sync-ms", o->sync_ms, "a camera's frame joins the reference's within this, ms")->capture_default_str()->check(Positive());
  cmd->add_option("--rest-s", o->rest_s, "the IMU record's rest at its start, seconds (the attitude filter starts there)")
      ->capture_default_str()->check(Positive());
  cmd->add_option("--imu-calibration", o->imu_calibration, "the accelerometer's calibration: `calibrate accel --json` or "
                                                           "`calibrate rig --json` output (default: the readings as recorded)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--monitor-arcmin", o->monitor_arcmin, "the calibration monitor warns when a pair's consistent shift stays beyond "
                                                       "this, its std a third of it or less, over --monitor-frames estimates")
      ->capture_default_str()->check(Positive());
  cmd->add_option("--monitor-frames", o->monitor_frames, "consecutive estimates beyond the bound before the monitor warns")
      ->capture_default_str()->check(CLI::Range(1, 10000));
}

pano::RoiPipelineOptions ParseRoiOptions(const RoiCli& o, bool parse_look) {
  pano::RoiPipelineOptions r;
  double w = 0, h = 0;
  PANOPTES_INPUT_CHECK(ParsePair(o.size, 'x', &w, &h) && w == int(w) && h == int(h), "--size", "'" << o.size << "' is not WxH in pixels");
  r.roi.width = int(w), r.roi.height = int(h);
  PANOPTES_INPUT_CHECK(ParsePair(o.fov, 'x', &r.roi.fov_w_deg, &r.roi.fov_h_deg), "--fov", "'" << o.fov << "' is not WxH in degrees");
  if (parse_look)
    PANOPTES_INPUT_CHECK(ParsePair(o.look, ',', &r.roi.look_az_deg, &r.roi.look_el_deg), "--look", "'" << o.look << "' is not AZ,EL");
  {
    std::istringstream is(o.eye);
    char c1 = 0, c2 = 0;
    std::string rest;
    PANOPTES_INPUT_CHECK(bool(is >> r.roi.eye_H.x() >> c1 >> r.roi.eye_H.y() >> c2 >> r.roi.eye_H.z()) && c1 == ',' && c2 == ',' && !(is >> rest),
                         "--eye", "'" << o.eye << "' is not X,Y,Z in metres");
  }
  std::string why;
  PANOPTES_INPUT_CHECK(r.roi.IsValid(&why), "--size/--fov/--look/--eye", why);
  pano::ParseRangeSource(o.range, &r.range);
  r.depth = o.depth == "paper" ? pano::DepthMethod::kPaper : pano::DepthMethod::kContinuous;
  pano::ParseFusionMode(o.fusion, &r.fusion);
  r.sync_ms = o.sync_ms;
  r.deskew = !o.no_deskew;
  r.monitor.bound_arcmin = o.monitor_arcmin, r.monitor.frames = o.monitor_frames;
  r.blend_bands = o.blend == "multiband" ? 5 : 0;
  if (!o.imu_calibration.empty()) {
    const auto file = io::ReadAccelCalibrationJson(o.imu_calibration);
    r.accel_calibration = file.calibration;
    r.accel_gravity = file.gravity;
  }
  r.rest_s = o.rest_s;
  return r;
}

}  // namespace panoptes::cli
