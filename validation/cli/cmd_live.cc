// `panoptes live`: the ROI at camera rate from the rig's devices (devices.yaml) through the one
// ROI path (core/pano/roi_pipeline.h) that `pano` runs on a recording: shown in a window
// (OpenCV highgui) and/or written to a video, the line of sight fixed, from the keyboard or
// from a head tracker (OpenTrack's UDP output), the calibration monitor watching every pair.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <set>
#include <thread>

#include <opencv2/highgui.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "core/common/reuse_freed_memory.h"
#include "core/io/files.h"
#include "core/io/rig_yaml.h"
#include "hw/device.h"
#include "hw/devices.h"
#include "hw/live_source.h"
#include "hw/recorder.h"
#include "hw/tracker/opentrack.h"
#include "validation/cli/commands.h"
#include "validation/cli/recording_target.h"
#include "validation/cli/roi_options.h"
#include "core/common/units.h"
#include "core/common/statistics.h"

namespace panoptes::cli {
namespace {

struct LiveCli {
  std::string devices, rig, out_video, out_frames;
  RecordingTarget record;  // out empty: not recorded
  bool window = false;
  double duration_s = 0, idle_end_s = 2, video_fps = 0;
  int monitor_every = 10;
  RoiCli roi;
};

int64_t RealtimeNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch()).count();
}

// What the viewer sees over the ROI: the horizon (H's level through the line of sight) and one
// line of fps, latency and the monitor.
void Overlay(cv::Mat& img, const pano::RoiSpec& roi, const std::string& line) {
  const double row = img.rows / 2.0 - 0.5 + roi.fy() * std::tan(roi.look_el_deg * kDeg);  // elevation 0
  if (row >= 0 && row < img.rows) cv::line(img, {0, int(row)}, {img.cols - 1, int(row)}, cv::Scalar(0, 255, 255), 1, cv::LINE_AA);
  cv::rectangle(img, {0, 0}, {img.cols - 1, 18}, cv::Scalar(0, 0, 0), cv::FILLED);
  cv::putText(img, line, {4, 13}, cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
}

void Run(const LiveCli& c) {
  ReuseFreedMemory();  // the frames' temporaries: no fresh pages every frame
  PANOPTES_INPUT_CHECK(!c.window || std::getenv("DISPLAY"), "--window",
                       "needs an X display (DISPLAY is unset): run under `xvfb-run -a`, or write --out-video / --out-frames");
  const rig::Rig rig = io::ReadRigYaml(c.rig);
  std::string reference;
  for (const auto* cam : rig.Cameras())
    if (cam->role == "reference") reference = cam->name;
  PANOPTES_INPUT_CHECK(!reference.empty(), c.rig, "no camera has role: reference (the rig frame's camera)");
  const bool tracker = c.roi.look.rfind("opentrack:", 0) == 0;
  pano::RoiPipelineOptions po = ParseRoiOptions(c.roi, !tracker);
  po.newest_only = true, po.registration_every = c.monitor_every, po.keep_layers = false, po.registration_in_background = true;
  std::unique_ptr<hw::OpenTrackListener> head;
  if (tracker) {
    hw::OpenTrackOptions to;
    int port = 0;
    PANOPTES_INPUT_CHECK(std::sscanf(c.roi.look.c_str(), "opentrack:%d", &port) == 1 && port > 0 && port < 65536, "--look",
                         "'" << c.roi.look << "' is not opentrack:PORT");
    to.port = uint16_t(port);
    head = std::make_unique<hw::OpenTrackListener>(to);
  }
  pano::RoiPipeline pipeline(rig, reference, po);
  const hw::Devices devices = hw::ReadDevicesYaml(c.devices);
  auto opened = hw::OpenDevices(devices, rig, c.devices);
  for (const auto& [name, options] : devices.by_sensor) std::fprintf(stderr, "%s: %s opened\n", name.c_str(), hw::DriverName(options).c_str());
  // --record: every measurement the live stream delivers, into one sequence (record's writer:
  // frames encoded off this thread behind a bounded queue, a drop counted rather than the view
  // stalled).
  std::unique_ptr<io::DatasetWriter> record_writer;
  std::unique_ptr<hw::Recording> recording;
  if (!c.record.out.empty()) {
    hw::RecorderOptions ro;
    ro.log = [](const std::string& line) { std::fprintf(stderr, "%s\n", line.c_str()); };
    record_writer = OpenRecording(c.record, rig, c.rig, devices, &ro);
    std::vector<std::string> sensors;
    for (const auto& d : opened) sensors.push_back(d->sensor());
    recording = std::make_unique<hw::Recording>(*record_writer, ro, sensors);
  }
  hw::LiveSourceOptions lo;
  lo.idle_end = std::chrono::milliseconds(int64_t(c.idle_end_s * 1000));
  hw::LiveSource source(std::move(opened), lo);
  std::atomic<bool>& stop = StopOnFirstSignal();
  const auto start = std::chrono::steady_clock::now();
  std::thread watcher([&] {  // SIGINT, SIGTERM or --duration: the stream ends
    while (!stop && (c.duration_s <= 0 || std::chrono::steady_clock::now() - start < std::chrono::duration<double>(c.duration_s)))
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    source.Stop();
  });
  struct Joined {  // an error below ends the stream and joins the watcher before it leaves
    std::atomic<bool>& stop;
    std::thread& t;
    ~Joined() {
      stop = true;
      if (t.joinable()) t.join();
    }
  } joined{stop, watcher};
  if (c.window) cv::namedWindow("panoptes live", cv::WINDOW_AUTOSIZE);
  cv::VideoWriter video;
  int64_t last_t_ns = -1, repeated = 0;
  std::set<std::string> warned;
  std::vector<double> latency_ms;
  size_t shown = 0;
  double az = po.roi.look_az_deg, el = po.roi.look_el_deg;
  auto show = [&](pano::RoiFrame&& f) {
    const double lat = double(RealtimeNs() - f.t_ns) * 1e-6;  // the reference frame's exposure (rig = host clock) to now
    latency_ms.push_back(lat);
    ++shown;
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    char line[160];
    std::snprintf(line, sizeof line, "%.1f fps  latency %.0f ms  look %.1f,%.1f  %s  monitor: %zu warnings", double(shown) / std::max(secs, 1e-3),
                  lat, az, el, f.info["fusion"].get<std::string>().c_str(), pipeline.monitor().warnings().size());
    for (const auto& w : f.info["warnings"])  // each message once (a frame's repeat is counted in the summary)
      if (warned.insert(w.get<std::string>()).second) std::fprintf(stderr, "panoptes: warning: live: %s (first at %lld ns)\n", w.get<std::string>().c_str(), static_cast<long long>(f.t_ns));
      else ++repeated;
    Overlay(f.fused, pipeline.options().roi, line);
    if (!c.out_video.empty()) {
      if (!video.isOpened()) {
        video.open(c.out_video, cv::VideoWriter::fourcc('m', 'p', '4', 'v'), c.video_fps > 0 ? c.video_fps : 10, f.fused.size());
        PANOPTES_INPUT_CHECK(video.isOpened(), c.out_video, "OpenCV's VideoWriter cannot write it here (no FFmpeg backend)");
      }
      video.write(f.fused);
    }
    last_t_ns = f.t_ns;
    if (!c.out_frames.empty()) {
      const std::string png = c.out_frames + "/" + std::to_string(f.t_ns) + ".png";
      PANOPTES_INPUT_CHECK(cv::imwrite(png, f.fused), png, "cannot write PNG");
      io::WriteTextFile(c.out_frames + "/" + std::to_string(f.t_ns) + ".json", f.info.dump() + "\n");  // pano.json's frame entry
    }
    if (!c.window) return;
    cv::imshow("panoptes live", f.fused);
    const int key = cv::waitKey(1);
    if (key == 'q' || key == 27) stop = true;
    if (key == 'f') pipeline.SetFusion(pano::FusionMode((int(pipeline.options().fusion) + 1) % 4));
    if (key == 'a' || key == 'd' || key == 'w' || key == 's') {
      az += key == 'd' ? 2 : key == 'a' ? -2 : 0, el = std::clamp(el + (key == 'w' ? 2 : key == 's' ? -2 : 0), -89.0, 89.0);
      pipeline.SetLook(az, el);
    }
  };
  while (auto m = source.Next()) {
    if (recording) recording->Take(*m);
    if (head)
      if (const auto p = head->Poll()) {
        az = p->yaw_deg, el = std::clamp(p->pitch_deg, -89.0, 89.0);  // a tracker's pitch past the zenith held there
        pipeline.SetLook(az, el);
      }
    // Behind the devices (a render slower than the cameras): taken in, not rendered, so the next
    // frame shown is the newest and no backlog builds up between the devices and the display.
    for (auto& f : pipeline.Feed(*m, !source.Behind())) show(std::move(f));
  }
  stop = true;
  watcher.join();
  for (auto& f : pipeline.Finish()) show(std::move(f));
  if (pipeline.frames_without_attitude() > 0)
    std::fprintf(stderr, "panoptes: warning: live: %lld frames passed over: the IMU's samples did not cover them\n",
                 static_cast<long long>(pipeline.frames_without_attitude()));
  video.release();
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  for (const auto& line : source.Health()) std::printf("%s\n", line.c_str());
  std::printf("live: %zu ROI frames shown in %.1f s (%.2f fps), %lld passed over (a newer set was ready), %lld measurements dropped by "
              "the live queue; latency (exposure to display) p50 %.0f ms, p95 %.0f ms, max %.0f ms; %zu monitor warnings\n",
              shown, secs, double(shown) / std::max(secs, 1e-3), static_cast<long long>(pipeline.frames_passed_over()),
              static_cast<long long>(source.dropped()), Quantile(latency_ms, 0.5), Quantile(latency_ms, 0.95),
              Quantile(latency_ms, 1.0), pipeline.monitor().warnings().size());
  std::printf("live: %lld registration estimates in the background, %lld due while one ran or the worker rested (passed over)\n",
              static_cast<long long>(pipeline.registration_estimates()), static_cast<long long>(pipeline.registration_passed_over()));
  if (repeated > 0) std::printf("live: %lld repeated warnings not printed\n", static_cast<long long>(repeated));
  if (last_t_ns >= 0) std::printf("live: last frame t_ns %lld\n", static_cast<long long>(last_t_ns));
  if (head) std::printf("live: head tracker %lld poses, %lld foreign datagrams\n", static_cast<long long>(head->poses()), static_cast<long long>(head->foreign()));
  if (recording) ReportRecording(recording->Finish(), c.record);
}

}  // namespace

void RegisterLive(CLI::App& app) {
  auto c = std::make_shared<LiveCli>();
  auto* cmd = app.add_subcommand("live", "The ROI live from the rig's devices (devices.yaml) through the same path `pano` runs on a "
                                         "recording: the horizon from the IMU's attitude filter, depth from the lidar, every camera "
                                         "through the rig file's calibration, fused; in a window (--window: q quits, a/d/w/s turn the "
                                         "line of sight, f cycles the fusion) and/or a video (--out-video). Ends on SIGINT / SIGTERM, "
                                         "q, --duration, or when every device has fallen silent; prints fps, frames passed over, "
                                         "latency percentiles and the calibration monitor's warnings.");
  cmd->add_option("--devices", c->devices, "devices.yaml (docs/formats.md)")->required()->check(CLI::ExistingFile);
  cmd->add_option("--rig", c->rig, "rig file (calibrate rig's output)")->required()->check(CLI::ExistingFile);
  AddRoiOptions(cmd, &c->roi, "line of sight AZ,EL in the horizon frame, degrees, or opentrack:PORT (a head tracker's UDP output on "
                              "127.0.0.1:PORT; yaw and pitch)");
  cmd->add_flag("--window", c->window, "show the ROI in a window (needs a display)");
  cmd->add_option("--out-video", c->out_video, "write the shown frames to this MP4");
  cmd->add_option("--out-frames", c->out_frames, "write every shown frame to this directory as <t_ns>.png (rig time)");
  cmd->add_option("--record", c->record.out, "also record every measurement into this dataset (created, or one to add the sequence "
                                             "to), as `record` does");
  cmd->add_option("--record-sequence", c->record.sequence, "the recorded sequence's name")->default_val("live");
  cmd->add_option("--video-fps", c->video_fps, "the video's frame rate (default 10)")->check(Positive());
  cmd->add_option("--duration", c->duration_s, "seconds, then end (default: until stopped)")->check(Positive());
  cmd->add_option("--idle-end-s", c->idle_end_s, "end when every device has been silent this long")->capture_default_str()->check(Positive());
  cmd->add_option("--monitor-every", c->monitor_every, "the registration estimate due every Nth rendered frame (on a worker thread "
                                                       "beside the view; passed over while it runs or rests)")->capture_default_str()
      ->check(CLI::Range(1, 100000));
  cmd->callback([c] {
    PANOPTES_INPUT_CHECK(c->window || !c->out_video.empty() || !c->out_frames.empty(), "live",
                         "nothing to show into: give --window, --out-video or --out-frames");
    if (!c->out_frames.empty()) io::CreateOutputDirectory(c->out_frames);
    Run(*c);
  });
}

}  // namespace panoptes::cli
