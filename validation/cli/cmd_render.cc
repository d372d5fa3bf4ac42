#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>

#include <opencv2/imgcodecs.hpp>

#include "core/common/error.h"
#include "core/geometry/pose.h"
#include "core/io/camera_yaml.h"
#include "scenes/gltf_loader.h"
#include "sim/embree_scene.h"
#include "sim/renderer.h"
#include "sim/sensor_model.h"
#include "validation/cli/commands.h"

namespace panoptes::cli {
namespace {

// --T_world_cam: a file holding 16 numbers, or the 16 numbers themselves (row-major 4x4).
geometry::Pose ParsePoseArgument(const std::vector<std::string>& args) {
  std::vector<double> v;
  std::string source = "--T_world_cam";
  auto parse_tokens = [&](std::istream& in, const std::string& src) {
    std::string tok;
    while (in >> tok) {
      for (auto& c : tok) if (c == ',' || c == '[' || c == ']') c = ' ';
      std::istringstream ts(tok);
      std::string t;
      while (ts >> t) {
        try {
          size_t used = 0;
          v.push_back(std::stod(t, &used));
          PANOPTES_INPUT_CHECK(used == t.size(), src, "'" << t << "' is not a number");
        } catch (const std::logic_error&) {
          throw InputError(src, "'" + t + "' is not a number");
        }
      }
    }
  };
  // One argument is a file, unless it is the 16 numbers quoted together ("1 0 0 0 ...").
  const bool one_quoted_list = args.size() == 1 && args[0].find_first_of(" \t,") != std::string::npos &&
                               !std::filesystem::exists(args[0]);
  if (args.size() == 1 && !one_quoted_list) {
    std::ifstream f(args[0]);
    PANOPTES_INPUT_CHECK(f.good(), args[0], "cannot open pose file (expected a file or 16 numbers for --T_world_cam)");
    source = args[0];
    parse_tokens(f, source);
  } else {
    for (const auto& a : args) {
      std::istringstream one(a);
      parse_tokens(one, source);
    }
  }
  return geometry::PoseFromRowMajor(v, source);
}

}  // namespace

void RegisterRender(CLI::App& app) {
  struct Opts {
    std::string scene, camera, band, out, sensor, color = "rgb", exposure = "auto";
    std::vector<std::string> pose;
    int spp = sim::RenderOptions{}.spp;
    int refine_spp = sim::RenderOptions{}.adaptive_spp;
    uint64_t seed = 0, frame = 0;
    bool no_noise = false;
    int threads = 0;
  };
  auto o = std::make_shared<Opts>();
  auto* cmd = app.add_subcommand("render", "Ray-trace one view of a glTF scene in one band through a calibrated "
                                           "camera model and a sensor model; writes an 8-bit or 16-bit PNG.");
  cmd->add_option("--scene", o->scene, "glTF 2.0 scene (.gltf or .glb); world frame = the file's frame, metres")
      ->required()->check(CLI::ExistingFile);
  cmd->add_option("--camera", o->camera, "camera intrinsics YAML (OpenCV layout, docs/formats.md); pixels")
      ->required()->check(CLI::ExistingFile);
  cmd->add_option("--band", o->band, "spectral band: vis | swir | lwir")->required()->check(CLI::IsMember({"vis", "swir", "lwir"}));
  cmd->add_option("--T_world_cam", o->pose, "camera pose in the world: a file or 16 numbers, row-major 4x4, metres "
                                             "(camera x right, y down, z forward)")->required()->expected(1, 16);
  cmd->add_option("--out", o->out, "output PNG (8-bit for <= 8 sensor bits, else 16-bit)")->required();
  cmd->add_option("--spp", o->spp, "base samples per pixel (1: the centre; more: stratified; 1..4096)")->capture_default_str()->check(CLI::Range(1, 4096));
  cmd->add_option("--refine-spp", o->refine_spp, "samples of a pixel whose neighbourhood shows an edge (0: no refinement; 0..4096)")
      ->capture_default_str()->check(CLI::Range(0, 4096));
  cmd->add_option("--seed", o->seed, "seed of sample jitter and sensor noise")->capture_default_str();
  cmd->add_option("--frame", o->frame, "frame counter (noise and jitter stream)")->capture_default_str();
  cmd->add_option("--sensor", o->sensor, "sensor preset (vis_1280 | swir_640 | lwir_640); default: the band's preset, "
                                         "resized to the camera file's image size");
  cmd->add_flag("--no-noise", o->no_noise, "blur and quantisation only, no shot/read/fixed-pattern noise");
  cmd->add_option("--color", o->color, "vis: rgb (the materials' colours and textures, 8-bit BGR PNG) | mono (their luminance)")
      ->capture_default_str()->check(CLI::IsMember({"rgb", "mono"}));
  cmd->add_option("--exposure", o->exposure, "vis and swir: auto (the frame's 99th percentile of radiance at 80 % of saturation, "
                                             "at most 20 ms) or seconds")->capture_default_str();
  cmd->add_option("--threads", o->threads, "worker threads, 0 = all (the image does not depend on it)")->capture_default_str();
  cmd->callback([o] {
    const auto band = sim::BandFromName(o->band, "--band");
    const auto cam = io::ReadCameraYaml(o->camera);
    const auto T_world_cam = ParsePoseArgument(o->pose);
    sim::SensorModel sensor = o->sensor.empty() ? sim::DefaultSensorFor(band) : sim::SensorPreset(o->sensor);
    PANOPTES_INPUT_CHECK(sensor.band == band, "--sensor", "preset '" << sensor.preset << "' is not a " << o->band << " sensor");
    sensor.width = cam.camera.width;
    sensor.height = cam.camera.height;
    if (o->exposure == "auto") {
      sensor.auto_exposure = true;
    } else {
      char* end = nullptr;
      sensor.exposure_s = std::strtod(o->exposure.c_str(), &end);
      PANOPTES_INPUT_CHECK(end && *end == 0 && sensor.exposure_s > 0 && sensor.exposure_s < 10, "--exposure",
                           "'" << o->exposure << "' is neither auto nor seconds in (0, 10)");
    }
    sim::RenderOptions ro;
    ro.spp = o->spp;
    ro.adaptive_spp = o->refine_spp;
    ro.seed = o->seed;
    ro.frame = o->frame;
    ro.threads = o->threads;
    RequireValid(ro, "--spp/--threads");
    const sim::EmbreeScene scene(scenes::LoadGltf(o->scene).scene);
    sim::RenderStats stats;
    const cv::Mat radiance = band == sim::Band::kVis && o->color == "rgb" ? sim::RenderRadianceRgb(scene, cam.camera, T_world_cam, ro, &stats)
                                                                           : sim::RenderRadiance(scene, cam.camera, T_world_cam, band, ro, &stats);
    const cv::Mat image = sim::ApplySensor(radiance, sensor, {o->seed, o->frame, cam.camera_name.empty() ? "cam0" : cam.camera_name, !o->no_noise});
    bool ok = false;
    try {
      ok = cv::imwrite(o->out, image);
    } catch (const cv::Exception& e) {
      throw InputError(o->out, "cannot write image: " + e.err);
    }
    PANOPTES_INPUT_CHECK(ok, o->out, "cannot write image");
    if (stats.failed_unprojections)
      std::fprintf(stderr, "panoptes: warning: %llu samples fell outside the lens model's domain (black)\n",
                   static_cast<unsigned long long>(stats.failed_unprojections));
  });
}

}  // namespace panoptes::cli
