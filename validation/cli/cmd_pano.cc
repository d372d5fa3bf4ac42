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
#include "validation/cli/roi_options.h"

namespace panoptes::cli {
namespace fs = std::filesystem;

void RegisterPano(CLI::App& app) {
  struct Opts {
    std::string dataset, rig, out, sequence = "flight", frame, frames;
    double fps = 0;
    RoiCli roi;
  };
  auto o = std::make_shared<Opts>();
  auto* cmd = app.add_subcommand("pano", "The paper's region of interest (docs/method.md 7) on a dataset sequence: horizon from the "
                                         "IMU's attitude filter, depth from the range sensor, every camera's layer through its "
                                         "calibration in the rig file, fused; writes PNG(s), an MP4 for --frames all, and "
                                         "pano.json with each frame's image-based registration estimate (docs/formats.md).");
  cmd->add_option("--dataset", o->dataset, "dataset directory (docs/formats.md)")->required();
  cmd->add_option("--rig", o->rig, "rig file with every camera's intrinsics and pose, the IMU's and the range sensor's")->required();
  cmd->add_option("--sequence", o->sequence, "the sequence to replay")->capture_default_str();
  auto* frame = cmd->add_option("--frame", o->frame, "the reference camera's frame at this t_ns (default: the sequence's first)");
  cmd->add_option("--frames", o->frames, "all: every frame of the sequence (numbered PNGs and an MP4)")
      ->check(CLI::IsMember({"all"}))->excludes(frame);
  AddRoiOptions(cmd, &o->roi, "line of sight AZ,EL in the horizon frame, degrees (azimuth right, elevation up)");
  cmd->add_option("--fps", o->fps, "the MP4's frame rate (default: the reference camera's rate_hz)")->check(Positive());
  cmd->add_option("--out", o->out, "output directory")->required();
  cmd->callback([o] {
    const bool all = o->frames == "all";
    pano::ReplayOptions replay;
    replay.sequence = o->sequence;
    replay.pipeline = ParseRoiOptions(o->roi);
    const pano::RoiPipelineOptions& r = replay.pipeline;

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
      replay.pipeline.wanted = [t](int64_t frame) { return frame == t; };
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
                              {"range", o->roi.range}, {"depth", o->roi.depth}, {"fusion", o->roi.fusion}, {"blend", o->roi.blend},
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
