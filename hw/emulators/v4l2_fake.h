// An in-process fake of a V4L2 capture driver's state machine (vb2, memory-mapped streaming)
// behind the V4l2Io seam, for the V4L2 camera driver's tests: no kernel module (vivid) needed.
// What it does as the kernel does:
//  - VIDIOC_QUERYCAP; VIDIOC_G_FMT / VIDIOC_S_FMT / VIDIOC_TRY_FMT over a list of formats (an
//    unsupported one gives back the nearest: the first format's fourcc if the fourcc is unknown,
//    then the nearest size; EBUSY once buffers are allocated); VIDIOC_G_PARM / VIDIOC_S_PARM
//    (timeperframe, V4L2_CAP_TIMEPERFRAME).
//  - VIDIOC_REQBUFS (V4L2_MEMORY_MMAP only; the count clamped to max_buffers; 0 frees; EBUSY while
//    streaming or while any buffer is mapped), VIDIOC_QUERYBUF, mmap by m.offset, VIDIOC_QBUF
//    (EINVAL for a bad index or a buffer already queued), VIDIOC_DQBUF (always non-blocking:
//    EAGAIN when no buffer is filled; EINVAL when not streaming), VIDIOC_STREAMON /
//    VIDIOC_STREAMOFF (every buffer back to dequeued, filled or not; sequence restarts at 0).
//  - Frames at the frame rate, from frame(sequence), into queued buffers only, oldest queued
//    first: with none queued the frame is dropped and the sequence still advances (how a real
//    driver loses frames). Timestamps on CLOCK_MONOTONIC (V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC) at
//    the frame's time. Time is real (CLOCK_MONOTONIC; Poll sleeps) or virtual (Poll advances it to
//    the next frame within its timeout, without sleeping; Advance()).
//  - Faults: Unplug() (every later call fails with ENODEV, or EIO, as a USB camera pulled out:
//    existing mappings stay valid until unmapped), per-frame faults (V4L2_BUF_FLAG_ERROR with
//    garbage, a short bytesused), a driver granting fewer buffers than asked (max_buffers).
// Thread-safe: Unplug() may come from another thread while Poll waits. Unknown ioctls: ENOTTY.
#pragma once

#include <linux/videodev2.h>

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "hw/camera/v4l2_io.h"

namespace panoptes::hw {

struct FakeV4l2Format {
  uint32_t fourcc = V4L2_PIX_FMT_Y16;  // V4L2_PIX_FMT_Y16, _GREY, _YUYV or _MJPEG
  int width = 160, height = 120;
};

enum class FakeV4l2Fault { kNone, kErrorFlag, kShort };

struct FakeV4l2Options {
  std::string driver = "fake_v4l2", card = "Fake Boson 320", bus_info = "usb-0000:00:14.0-1";
  uint32_t device_caps = V4L2_CAP_VIDEO_CAPTURE | V4L2_CAP_STREAMING;
  std::vector<FakeV4l2Format> formats = {FakeV4l2Format{}};  // the first is the current one at open
  // The frame of this sequence number, of the current size: CV_16UC1 for Y16, else CV_8UC1 (the
  // luma for YUYV, whose chroma is filled with a pattern of its own; JPEG-encoded for MJPEG).
  std::function<cv::Mat(int64_t sequence)> frame;
  std::function<FakeV4l2Fault(int64_t sequence)> fault;  // none if empty
  double frame_rate_hz = 30;      // at open; VIDIOC_S_PARM sets it within (0, max_frame_rate_hz]
  double max_frame_rate_hz = 1000;
  bool timeperframe = true;       // V4L2_CAP_TIMEPERFRAME; false: VIDIOC_S_PARM fails with ENOTTY
  int max_buffers = 32;           // VIDIOC_REQBUFS grants at most this many
  bool monotonic_timestamps = true;  // false: V4L2_BUF_FLAG_TIMESTAMP_UNKNOWN, a zero stamp
  bool virtual_time = false;
  int jpeg_quality = 90;
};

class FakeV4l2 : public V4l2Io {
 public:
  explicit FakeV4l2(FakeV4l2Options options);
  ~FakeV4l2() override;
  FakeV4l2(const FakeV4l2&) = delete;
  FakeV4l2& operator=(const FakeV4l2&) = delete;
  int Ioctl(unsigned long request, void* arg) override;
  void* Mmap(size_t length, off_t offset) override;
  void Munmap(void* address, size_t length) override;
  int Poll(int timeout_ms) override;

  // A V4l2Io that forwards to this fake (which must outlive it), so that a test can hand the
  // driver an io and still look at the fake after the driver is gone; its destruction counts as
  // a close().
  std::unique_ptr<V4l2Io> Borrow();
  void Unplug(int error = ENODEV);
  void Advance(std::chrono::nanoseconds dt);  // virtual time only

  // What happened, for the tests.
  int64_t produced() const;  // frames written into buffers
  int64_t dropped() const;   // frames with no queued buffer to go into
  int mapped() const;        // live mappings
  int allocated() const;     // buffers allocated (VIDIOC_REQBUFS)
  bool streaming() const;
  int closes() const;
  std::vector<std::string> calls() const;  // "VIDIOC_REQBUFS 4", "mmap 0", "munmap 0", "close", ...
  std::vector<uint8_t> Encoded(int64_t sequence) const;  // the JPEG sent for a sequence (last 64)

 private:
  struct Buffer {
    std::vector<uint8_t> memory;
    enum State { kDequeued, kQueued, kDone } state = kDequeued;
    int maps = 0;
    uint32_t bytesused = 0, flags = 0, sequence = 0;
    int64_t t_ns = 0;
  };
  class Borrowed;
  int Fail(int error) const;
  int64_t NowNs() const;  // CLOCK_MONOTONIC, or the virtual clock
  int64_t PeriodNs() const;
  void FillFormat(v4l2_pix_format* p, const FakeV4l2Format& f) const;
  FakeV4l2Format Nearest(const v4l2_pix_format& asked) const;
  int Format(unsigned long request, v4l2_format* f);
  int Parm(unsigned long request, v4l2_streamparm* p);
  int RequestBuffers(v4l2_requestbuffers* r);
  int QueryBuffer(v4l2_buffer* b) const;
  int Queue(v4l2_buffer* b);
  int Dequeue(v4l2_buffer* b);
  int Stream(bool on, const int* type);
  void Describe(uint32_t index, v4l2_buffer* b) const;
  void Produce();  // every frame due by now
  void Fill(Buffer* b, int64_t sequence);
  FakeV4l2Options o_;
  mutable std::mutex mu_;
  std::condition_variable cv_;
  FakeV4l2Format current_;
  v4l2_fract timeperframe_{1, 30};
  std::vector<Buffer> buffers_;
  std::deque<uint32_t> queued_, done_;
  bool streaming_ = false;
  int unplugged_ = 0;  // the errno every call fails with, once unplugged
  int64_t virtual_ns_ = 0, next_frame_ns_ = 0, sequence_ = 0, produced_ = 0, dropped_ = 0;
  int closes_ = 0;
  std::vector<std::string> calls_;
  std::map<int64_t, std::vector<uint8_t>> encoded_;
};

}  // namespace panoptes::hw
