// A V4L2 capture device (UVC webcams; thermal cores such as the FLIR Boson and Lepton behind a
// UVC bridge) on raw ioctls and memory-mapped buffers ("Streaming I/O (Memory Mapping)" of the
// kernel's V4L2 docs), through the V4l2Io seam (camera/v4l2_io.h). Tested against the
// in-process fake of the kernel's state machine (emulators/v4l2_fake.h) only: never against a
// kernel driver or a real camera.
// The constructor: VIDIOC_QUERYCAP (V4L2_CAP_VIDEO_CAPTURE and V4L2_CAP_STREAMING), VIDIOC_G_FMT
// then VIDIOC_S_FMT (the size and format the driver gave back are checked), VIDIOC_G_PARM /
// VIDIOC_S_PARM (timeperframe), VIDIOC_REQBUFS (V4L2_MEMORY_MMAP; fewer than 4 granted is an
// error), VIDIOC_QUERYBUF + mmap of each, VIDIOC_QBUF of all. Start()/Stop(): VIDIOC_STREAMON /
// VIDIOC_STREAMOFF. Next(): poll, VIDIOC_DQBUF, the frame copied out, VIDIOC_QBUF back at once.
// A buffer flagged V4L2_BUF_FLAG_ERROR, short or undecodable is counted by kind, never returned.
// ENODEV / EIO (the device gone: a USB camera unplugged) is an InputError naming the device; the
// camera is dead afterwards, every later call throwing the same.
#pragma once

#include <chrono>
#include <cstdint>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/rig/measurements.h"
#include "hw/camera/v4l2_io.h"

struct v4l2_buffer;  // linux/videodev2.h

namespace panoptes::hw {

struct V4l2CameraOptions {
  std::string device = "/dev/video0";
  std::string sensor = "cam0";  // the rig file's name
  int width = 0, height = 0;    // 0 (both): the device's current size
  // "Y16" 16-bit little-endian grey (Boson / Lepton raw) -> CV_16UC1; "GREY" -> CV_8UC1;
  // "YUYV" -> its luma, CV_8UC1; "MJPG" -> decoded to grey (cv::imdecode), CV_8UC1.
  std::string pixel_format = "Y16";
  double frame_rate_hz = std::numeric_limits<double>::quiet_NaN();  // NaN: left as it is
  int buffers = 4;  // asked of VIDIOC_REQBUFS, 4..32; the driver must grant at least 4
  std::chrono::milliseconds timeout{2000};  // Next()'s default
  bool IsValid(std::string* why) const;
};

struct V4l2CameraStats {
  int64_t frames = 0;  // returned by Next()
  // Buffers dequeued and not returned, by kind: "error_flag" (V4L2_BUF_FLAG_ERROR), "short"
  // (bytesused below the image), "jpeg_truncated" (no EOI marker), "jpeg_decode".
  std::map<std::string, int64_t> errors;
  int64_t lost = 0;      // sequence numbers skipped (the driver had no queued buffer)
  int64_t timeouts = 0;  // Next() calls that got no frame in time
  int64_t Errors() const;  // the sum over kinds
};

class V4l2Camera {
 public:
  // io: nullptr opens LinuxV4l2Io(options.device). InputError "<device> (<card>): <why>".
  explicit V4l2Camera(V4l2CameraOptions options, std::unique_ptr<V4l2Io> io = nullptr);
  ~V4l2Camera();  // VIDIOC_STREAMOFF, munmap, VIDIOC_REQBUFS 0, close; never throws
  V4l2Camera(const V4l2Camera&) = delete;
  V4l2Camera& operator=(const V4l2Camera&) = delete;
  void Start();  // VIDIOC_QBUF of any buffer not queued (after a Stop), VIDIOC_STREAMON
  void Stop();   // VIDIOC_STREAMOFF: the driver returns every buffer, filled or not
  // The next good frame within `timeout` (nullopt: none). t_ns = meta.host_t_ns: the buffer's
  // CLOCK_MONOTONIC stamp moved onto CLOCK_REALTIME (the two clocks sampled at dequeue) where
  // the driver sets V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC, meta.device_t_ns that monotonic stamp;
  // else the host's CLOCK_REALTIME at dequeue and no device stamp. frame_counter: the sequence.
  std::optional<rig::ImageFrame> Next(std::chrono::milliseconds timeout);
  std::optional<rig::ImageFrame> Next() { return Next(o_.timeout); }
  const V4l2CameraStats& stats() const { return stats_; }
  const std::string& card() const { return card_; }  // VIDIOC_QUERYCAP's card string
  int width() const { return width_; }
  int height() const { return height_; }
  double frame_rate_hz() const { return frame_rate_hz_; }  // read back; NaN if the driver has none
  int buffers() const { return int(buffers_.size()); }     // granted by VIDIOC_REQBUFS

 private:
  struct Mapping {
    void* data = nullptr;
    size_t length = 0;
    bool queued = false;
  };
  std::string Source() const;
  int Call(unsigned long request, void* arg, const char* name);  // 0, or -1 with errno (ENODEV/EIO: Die)
  [[noreturn]] void Die(const char* call);
  void QueryCapabilities();
  void SetFormat();
  void SetFrameRate();
  void AllocateBuffers();
  void Queue(uint32_t index);
  void Release() noexcept;
  std::optional<rig::ImageFrame> Take(const v4l2_buffer& b);
  const char* Convert(const uint8_t* data, uint32_t bytesused, cv::Mat* out) const;
  V4l2CameraOptions o_;
  std::unique_ptr<V4l2Io> io_;
  std::string card_;
  uint32_t fourcc_ = 0, bytesperline_ = 0, sizeimage_ = 0;
  int width_ = 0, height_ = 0;
  double frame_rate_hz_ = std::numeric_limits<double>::quiet_NaN();
  std::vector<Mapping> buffers_;
  bool requested_ = false, streaming_ = false;
  std::optional<std::string> dead_;  // the InputError message once the device is gone
  std::optional<uint32_t> last_sequence_;
  V4l2CameraStats stats_;
};

}  // namespace panoptes::hw
