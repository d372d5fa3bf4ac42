// A GigE Vision camera on loopback (tests and `panoptes emulate`): Aravis's own fake camera
// (ArvGvFakeCamera) answers GVCP on UDP 3956 of a loopback address and streams GVSP to whoever
// took control, as a real GigE Vision camera does; the driver opens it by that address. Frames
// come from `frame(k)` for the k-th frame sent; its GVSP block id is 16 bits (GigE Vision 1.x,
// 0 reserved) and Aravis's fake starts at 65401 to hit the wrap 65535 -> 1 soon: FrameIndex()
// maps an id back to k. GVSP packets (leader, payload, trailer) can be dropped at random before
// they are sent: the fake camera's "gvsp-lost-ratio".
// Only 127.0.0.0/8 is accepted, and only an address some interface holds (Aravis binds the
// interface's address): on a stock Linux `lo` holds 127.0.0.1 alone, so one fake camera per
// process unless 127.0.0.2... are added to `lo` (e.g. inside a network namespace).
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include <opencv2/core.hpp>

typedef struct _ArvGvFakeCamera ArvGvFakeCamera;
typedef struct _ArvBuffer ArvBuffer;

namespace panoptes::hw {

struct GvFakeCameraOptions {
  std::string address = "127.0.0.1";  // an IPv4 address in 127.0.0.0/8 held by an interface
  std::string serial = "GV01";        // the device id is then "Aravis-<serial>"
  // The k-th frame, with the device timestamp it goes out with (after retime; 0 for the size
  // probe): CV_8UC1 for Mono8, CV_16UC1 for Mono16 (whichever the driver selects), of the
  // camera's size. A frame of the wrong size or depth goes out as zeros (fill_errors()).
  std::function<cv::Mat(int64_t frame_index, int64_t stamp_ns)> frame;
  // Optional: the frame's device timestamp from the one the fake camera took when its timer woke
  // (a trigger's time instead of the thread's wake-up, a few ms late on a busy host).
  std::function<int64_t(int64_t stamp_ns)> retime;
  int width = 0, height = 0;  // 0: the size of frame(0)
  double gvsp_lost_packet_ratio = 0;  // [0, 1]: each GVSP packet dropped with this probability
  uint32_t loss_seed = 0;             // seeds GLib's global g_random (the drop draws); 0: not
  double trigger_check_hz = 500;  // how often a TriggerMode=On camera looks for TriggerSoftware
  bool IsValid(std::string* why) const;
};

class GvFakeCamera {
 public:
  explicit GvFakeCamera(GvFakeCameraOptions options);  // listening on return; InputError if not
  ~GvFakeCamera();
  GvFakeCamera(const GvFakeCamera&) = delete;
  GvFakeCamera& operator=(const GvFakeCamera&) = delete;
  const std::string& address() const { return o_.address; }
  std::string device_id() const { return "Aravis-" + o_.serial; }  // "<vendor>-<serial>"
  void SetPacketLossRatio(double ratio);  // takes effect with the next packet sent
  int64_t frames_sent() const { return frames_; }
  int64_t fill_errors() const { return fill_errors_; }
  // The k of the frame sent with this block id (-1 before the first; fewer than 65535 frames).
  int64_t FrameIndex(uint64_t block_id) const;

 private:
  // ArvFakeCameraFillPattern: called on the fake camera's thread for every frame it sends.
  static void Fill(ArvBuffer* buffer, void* self, uint32_t exposure_us, uint32_t gain, uint32_t pixel_format);
  GvFakeCameraOptions o_;
  ArvGvFakeCamera* cam_ = nullptr;
  std::atomic<int64_t> frames_{0}, fill_errors_{0}, first_id_{-1};
};

}  // namespace panoptes::hw
