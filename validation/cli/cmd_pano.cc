// `panoptes pano`: the ROI on a recorded (or simulated) dataset sequence with a rig file
// (core/pano/replay.h): one frame's PNG, or every frame as a numbered PNG sequence and an MP4.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "core/io/files.h"
#include "core/io/dataset.h"
#include "core/io/results_json.h"
#include "core/io/rig_yaml.h"
#include "core/pano/replay.h"
#include "validation/cli/commands.h"
#include "validation/cli/progress.h"

namespace panoptes::cli {
namespace fs = std::filesystem;
namespace {

// "A<sep>B" as two numbers; false on anything else.
bool ParsePair(const std::string& s, char sep, double* a, double* b) {
  std::istringstream is(s);
  char c = 0;
  std::string rest;
  return bool(is >> *a >> c >> *b) && c == sep && !(is >> rest);
}

}  // namespace

void RegisterPano(CLI::App& app) {
  struct Opts {
    std::string dataset, rig, out, imu_calibration, sequence = "flight", frame, size = "1024x768", fov = "40x30", look = "0,0", eye = "0,0,0";
    std::string range = "lidar", depth = "continuous", fusion = "thermal-priority", blend = "feather";
    std::string frames;
    double sync_ms = 5, rest_s = 1, fps = 0, monitor_arcmin = 3;
    int monitor_frames = 3;
    bool no_deskew = false;
  };
  auto o = std::make_shared<Opts>();
  auto* cmd = app.add_subcommand("pano", "The paper's region of interest (METHOD.md 7) on a dataset sequence: horizon from the "
                                         "IMU's attitude filter, depth from the range sensor, every camera's layer through its "
                                         "calibration in the rig file, fused; writes PNG(s), an MP4 for --frames all, and "
                                         "pano.json with each frame's image-based registration estimate (docs/formats.md).");
  cmd->add_option("--dataset", o->dataset, "dataset directory (docs/formats.md)")->required();
  cmd->add_option("--rig", o->rig, "rig file with every camera's intrinsics and pose, the IMU's and the range sensor's")->required();
  cmd->add_option("--sequence", o->sequence, "the sequence to replay")->capture_default_str();
  auto* frame = cmd->add_option("--frame", o->frame, "the reference camera's frame at this t_ns (default: the sequence's first)");
  cmd->add_option("--frames", o->frames, "all: every frame of the sequence (numbered PNGs and an MP4)")
      ->check(CLI::IsMember({"all"}))->excludes(frame);
  cmd->add_option("--size", o->size, "ROI size WxH, pixels")->capture_default_str();
  cmd->add_option("--fov", o->fov, "ROI field of view WxH, degrees")->capture_default_str();
  cmd->add_option("--look", o->look, "line of sight AZ,EL in the horizon frame, degrees (azimuth right, elevation up)")->capture_default_str();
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
  cmd->add_option("--fps", o->fps, "the MP4's frame rate (default: the reference camera's rate_hz)")->check(Positive());
  cmd->add_option("--out", o->out, "output directory")->required();
  cmd->callback([o] {
    const bool all = o->frames == "all";
    pano::ReplayOptions replay;
    replay.sequence = o->sequence;
    pano::RoiPipelineOptions& r = replay.pipeline;
    double w = 0, h = 0;
    PANOPTES_INPUT_CHECK(ParsePair(o->size, 'x', &w, &h) && w == int(w) && h == int(h), "--size", "'" << o->size << "' is not WxH in pixels");
    r.roi.width = int(w), r.roi.height = int(h);
    PANOPTES_INPUT_CHECK(ParsePair(o->fov, 'x', &r.roi.fov_w_deg, &r.roi.fov_h_deg), "--fov", "'" << o->fov << "' is not WxH in degrees");
    PANOPTES_INPUT_CHECK(ParsePair(o->look, ',', &r.roi.look_az_deg, &r.roi.look_el_deg), "--look", "'" << o->look << "' is not AZ,EL");
    {
      std::istringstream is(o->eye);
      char c1 = 0, c2 = 0;
      std::string rest;
      PANOPTES_INPUT_CHECK(bool(is >> r.roi.eye_H.x() >> c1 >> r.roi.eye_H.y() >> c2 >> r.roi.eye_H.z()) && c1 == ',' && c2 == ',' && !(is >> rest),
                           "--eye", "'" << o->eye << "' is not X,Y,Z in metres");
    }
    std::string why;
    PANOPTES_INPUT_CHECK(r.roi.IsValid(&why), "--size/--fov/--look/--eye", why);
    pano::ParseRangeSource(o->range, &r.range);
    r.depth = o->depth == "paper" ? pano::DepthMethod::kPaper : pano::DepthMethod::kContinuous;
    pano::ParseFusionMode(o->fusion, &r.fusion);
    r.sync_ms = o->sync_ms;
    r.deskew = !o->no_deskew;
    r.monitor.bound_arcmin = o->monitor_arcmin, r.monitor.frames = o->monitor_frames;
    r.blend_bands = o->blend == "multiband" ? 5 : 0;
    if (!o->imu_calibration.empty()) {
      const auto file = io::ReadAccelCalibrationJson(o->imu_calibration);
      r.accel_calibration = file.calibration;
      r.accel_gravity = file.gravity;
    }
    r.rest_s = o->rest_s;

    const io::DatasetReader dataset(o->dataset);
    const rig::Rig rig = io::ReadRigYaml(o->rig);
    std::vector<int64_t> times = pano::ReferenceFrameTimes(dataset, rig, replay);
    if (!all) {
      int64_t t = times.front();
      if (!o->frame.empty()) {
        try {
          size_t used = 0;
          t = std::stoll(o->frame, &used);
          PANOPTES_INPUT_CHECK(used == o->frame.size(), "--frame", "'" << o->frame << "' is not a t_ns");
        } catch (const std::logic_error&) {
          throw InputError("--frame", "'" + o->frame + "' is not a t_ns");
        }
        PANOPTES_INPUT_CHECK(std::find(times.begin(), times.end(), t) != times.end(), "--frame",
                             t << " is not a frame of the reference camera in " << o->sequence << " (its frames: " << times.front()
                               << " .. " << times.back() << ")");
      }
      times = {t};
      r.wanted = [t](int64_t frame) { return frame == t; };
    }
    io::CreateOutputDirectory(o->out);
    nlohmann::json frames = nlohmann::json::array();
    cv::VideoWriter video;
    ProgressBar bar("pano");
    size_t i = 0;
    const auto monitor = pano::ReplayDataset(dataset, rig, replay, [&](pano::RoiFrame&& f) {
      std::string png;
      if (all) {
        fs::create_directories(fs::path(o->out) / "frames");
        char name[32];
        std::snprintf(name, sizeof name, "%06zu.png", i);
        png = (fs::path(o->out) / "frames" / name).string();
        if (!video.isOpened()) {
          double fps = o->fps;
          if (fps <= 0) fps = dataset.Sensors(o->sequence).at(dataset.description().reference).rate_hz;
          const std::string mp4 = (fs::path(o->out) / "roi.mp4").string();
          video.open(mp4, cv::VideoWriter::fourcc('m', 'p', '4', 'v'), fps > 0 ? fps : 10, f.fused.size());
          PANOPTES_INPUT_CHECK(video.isOpened(), mp4, "OpenCV's VideoWriter cannot write MP4 here (no FFmpeg backend)");
        }
        video.write(f.fused);
      } else {
        png = (fs::path(o->out) / ("roi_" + std::to_string(f.t_ns) + ".png")).string();
      }
      PANOPTES_INPUT_CHECK(cv::imwrite(png, f.fused), png, "cannot write PNG");
      auto info = f.info;
      info["png"] = fs::path(png).lexically_relative(o->out).string();
      frames.push_back(info);
      ++i;
      bar.Update(int(i), int(times.size()), std::to_string(f.t_ns));
    });
    bar.Finish();
    const nlohmann::json j = {{"dataset", o->dataset}, {"rig", o->rig}, {"sequence", o->sequence},
                              {"roi", {{"width", r.roi.width}, {"height", r.roi.height}, {"fov_deg", {r.roi.fov_w_deg, r.roi.fov_h_deg}},
                                       {"look_deg", {r.roi.look_az_deg, r.roi.look_el_deg}}, {"eye_m", {r.roi.eye_H.x(), r.roi.eye_H.y(), r.roi.eye_H.z()}}}},
                              {"range", o->range}, {"depth", o->depth}, {"fusion", o->fusion}, {"blend", o->blend},
                              {"video", all ? nlohmann::json("roi.mp4") : nlohmann::json(nullptr)}, {"frames", frames},
                              {"registration_monitor", monitor.ToJson()}};
    for (const auto& w : monitor.warnings()) std::fprintf(stderr, "panoptes: warning: pano: %s\n", w.message.c_str());
    const std::string jpath = (fs::path(o->out) / "pano.json").string();
    io::WriteTextFile(jpath, j.dump(2) + "\n");
    PANOPTES_INPUT_CHECK(i == times.size(), o->dataset, i << " of " << times.size() << " reference frames rendered (the rest passed over)");
    std::printf("%zu ROI frame(s) written to %s\n", i, o->out.c_str());
  });
}

}  // namespace panoptes::cli
