// A GenICam camera through Aravis 0.8 (ArvCamera): GigE Vision here, tested against Aravis's
// GigE Vision fake camera on loopback (emulators/gv_fake_camera.h); USB3 Vision is the same
// ArvCamera API, untested (no emulator). The constructor takes control of the camera (GVCP
// control channel privilege), sets PixelFormat, ExposureTime, Gain, AcquisitionFrameRate and
// the FrameStart trigger through the SFNC features, and queues `buffers` buffers of PayloadSize
// on the stream. Aravis receives GVSP on its own stream thread; the caller's thread pops
// finished buffers (no GLib main loop: Aravis needs one only for signals, which are off).
// Only a complete image buffer becomes a frame; any other (missing packets, frame timeout,
// size mismatch, aborted...) is counted by status and requeued, never returned.
#pragma once

#include <chrono>
#include <cstdint>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <string>

#include "core/rig/measurements.h"

typedef struct _ArvCamera ArvCamera;
typedef struct _ArvStream ArvStream;
typedef struct _ArvBuffer ArvBuffer;

namespace panoptes::hw {

struct AravisCameraOptions {
  std::string id;  // an Aravis device id, "<vendor>-<serial>", or the camera's IP (127.0.0.2)
  std::string sensor = "cam0";  // the rig file's name
  std::string pixel_format = "Mono8";  // or "Mono16"
  double exposure_us = std::numeric_limits<double>::quiet_NaN();  // NaN: left as it is
  double gain_db = std::numeric_limits<double>::quiet_NaN();      // Gain (GainRaw where no Gain)
  double frame_rate_hz = std::numeric_limits<double>::quiet_NaN();  // NaN: left as it is
  bool trigger_software = false;  // FrameStart on TriggerSoftware; else free-running (TriggerMode Off)
  int buffers = 8;
  std::chrono::milliseconds timeout{2000};  // Next()'s default
  // GigE Vision only: request missing GVSP packets again (GVCP PACKETRESEND); without, a frame
  // with a hole is closed as missing-packets when the next one starts, instead of waiting for
  // the stream's frame retention (a timeout) — Aravis's fake camera never resends.
  bool gv_packet_resend = true;
  bool IsValid(std::string* why) const;
};

struct AravisCameraStats {
  int64_t frames = 0;                         // returned by Next()
  std::map<std::string, int64_t> incomplete;  // buffers dropped, by status ("missing_packets", ...)
  int64_t lost = 0;      // frame ids skipped with no buffer at all (gaps less dropped buffers)
  int64_t timeouts = 0;  // Next() calls that got no buffer in time
  // The stream's own counters (arv_stream_get_statistics), and for a GigE Vision stream its
  // infos; -1 where the stream has none.
  int64_t stream_completed = 0, stream_failures = 0, stream_underruns = 0;
  int64_t gv_missing_packets = -1, gv_resend_requests = -1, gv_resent_packets = -1, gv_missing_frames = -1;
  int64_t Incomplete() const;  // the sum over statuses
};

class AravisCamera {
 public:
  explicit AravisCamera(AravisCameraOptions options);  // InputError: "<id>: <feature>: <why>"
  ~AravisCamera();  // stops acquisition, releases the stream (and its buffers) and the camera
  AravisCamera(const AravisCamera&) = delete;
  AravisCamera& operator=(const AravisCamera&) = delete;
  void Start();  // AcquisitionStart
  void Stop();   // AcquisitionStop
  void SoftwareTrigger();  // TriggerSoftware; only with trigger_software
  // The next complete frame within `timeout` (nullopt: none). Image copied (CV_8UC1/CV_16UC1),
  // t_ns = the host's receive time, meta: device and host stamps, frame id, exposure and gain
  // as read back after setting.
  std::optional<rig::ImageFrame> Next(std::chrono::milliseconds timeout);
  std::optional<rig::ImageFrame> Next() { return Next(o_.timeout); }
  AravisCameraStats stats() const;
  double exposure_us() const { return exposure_us_; }  // read back from the camera
  double gain_db() const { return gain_; }
  double frame_rate_hz() const { return frame_rate_hz_; }
  int width() const { return width_; }
  int height() const { return height_; }

 private:
  struct Unref {
    void operator()(void* object) const;  // g_object_unref
  };
  void Configure();
  void CountGap(uint64_t frame_id);
  std::optional<rig::ImageFrame> ToFrame(ArvBuffer* buffer);
  AravisCameraOptions o_;
  std::unique_ptr<ArvCamera, Unref> camera_;
  std::unique_ptr<ArvStream, Unref> stream_;
  double exposure_us_ = std::numeric_limits<double>::quiet_NaN(), gain_ = std::numeric_limits<double>::quiet_NaN();
  double frame_rate_hz_ = std::numeric_limits<double>::quiet_NaN();
  int width_ = 0, height_ = 0;
  bool acquiring_ = false;
  AravisCameraStats stats_;
  int64_t dropped_since_good_ = 0;
  std::optional<uint64_t> last_id_;
};

}  // namespace panoptes::hw
