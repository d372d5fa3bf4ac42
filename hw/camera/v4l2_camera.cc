#include "hw/camera/v4l2_camera.h"

#include <fcntl.h>
#include <linux/videodev2.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/mman.h>
#include <unistd.h>

#include <bit>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <ctime>
#include <numeric>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "core/common/error.h"

namespace panoptes::hw {

static_assert(std::endian::native == std::endian::little, "Y16 frames are copied as little-endian uint16");

// ---- LinuxV4l2Io ----

LinuxV4l2Io::LinuxV4l2Io(std::string path) : path_(std::move(path)) {
  fd_ = ::open(path_.c_str(), O_RDWR | O_NONBLOCK | O_CLOEXEC);
  PANOPTES_INPUT_CHECK(fd_ >= 0, path_, "cannot open: " << std::strerror(errno));
}

LinuxV4l2Io::~LinuxV4l2Io() {
  if (fd_ >= 0) ::close(fd_);
}

int LinuxV4l2Io::Ioctl(unsigned long request, void* arg) {
  int r;
  do r = ::ioctl(fd_, request, arg);
  while (r < 0 && errno == EINTR);
  return r;
}

void* LinuxV4l2Io::Mmap(size_t length, off_t offset) {
  return ::mmap(nullptr, length, PROT_READ | PROT_WRITE, MAP_SHARED, fd_, offset);
}

void LinuxV4l2Io::Munmap(void* address, size_t length) { ::munmap(address, length); }

// POLLERR / POLLHUP count as readable: the VIDIOC_DQBUF that follows reports why (EINVAL when not
// streaming, ENODEV / EIO once the device is gone). EINTR retried on the time left.
int LinuxV4l2Io::Poll(int timeout_ms) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  for (;;) {
    pollfd p{fd_, POLLIN, 0};
    const int r = ::poll(&p, 1, timeout_ms);
    if (r >= 0 || errno != EINTR) return r;
    if (timeout_ms > 0) {
      const auto left = std::chrono::ceil<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
      timeout_ms = int(std::max<int64_t>(left.count(), 0));
    }
  }
}

// ---- V4l2Camera ----

namespace {

struct Format {
  const char* name;
  uint32_t fourcc;
};
constexpr Format kFormats[] = {{"Y16", V4L2_PIX_FMT_Y16}, {"GREY", V4L2_PIX_FMT_GREY}, {"YUYV", V4L2_PIX_FMT_YUYV}, {"MJPG", V4L2_PIX_FMT_MJPEG}};

uint32_t FourccOf(const std::string& name) {
  for (const auto& f : kFormats)
    if (name == f.name) return f.fourcc;
  return 0;
}

// "Y16 " -> "Y16": the fourcc's characters, trailing blanks dropped.
std::string FourccName(uint32_t fourcc) {
  std::string s;
  for (int i = 0; i < 4; ++i) s += char((fourcc >> (8 * i)) & 0xff);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\0')) s.pop_back();
  return s;
}

std::string Size(uint32_t w, uint32_t h) { return std::to_string(w) + "x" + std::to_string(h); }

int64_t ClockNs(clockid_t clock) {
  timespec ts{};
  clock_gettime(clock, &ts);
  return int64_t(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

// CLOCK_REALTIME - CLOCK_MONOTONIC, the realtime read between two monotonic reads.
int64_t RealtimeMinusMonotonicNs() {
  const int64_t m0 = ClockNs(CLOCK_MONOTONIC), r = ClockNs(CLOCK_REALTIME), m1 = ClockNs(CLOCK_MONOTONIC);
  return r - (m0 + (m1 - m0) / 2);
}

// A UVC MJPG payload: SOI first, EOI last (trailing zero padding allowed), decoded to grey.
// UVC cameras often leave out the Huffman tables (DHT); libjpeg(-turbo) supplies the standard ones.
const char* DecodeJpeg(const uint8_t* d, size_t n, int width, int height, cv::Mat* out) {
  while (n > 0 && d[n - 1] == 0) --n;
  if (n < 4 || d[0] != 0xFF || d[1] != 0xD8 || d[n - 2] != 0xFF || d[n - 1] != 0xD9) return "jpeg_truncated";
  *out = cv::imdecode(cv::Mat(1, int(n), CV_8UC1, const_cast<uint8_t*>(d)), cv::IMREAD_GRAYSCALE);
  if (out->empty() || out->cols != width || out->rows != height) return "jpeg_decode";
  return nullptr;
}

}  // namespace

bool V4l2CameraOptions::IsValid(std::string* why) const {
  if (device.empty()) return *why = "no device path (/dev/videoN)", false;
  if (sensor.empty()) return *why = "no sensor name", false;
  if ((width == 0) != (height == 0) || width < 0 || height < 0 || width > 16384 || height > 16384)
    return *why = "width and height must both be 0 (the device's current size) or both in 1..16384", false;
  if (FourccOf(pixel_format) == 0) return *why = "pixel format '" + pixel_format + "' not supported (Y16, GREY, YUYV or MJPG)", false;
  if (!std::isnan(frame_rate_hz) && !(frame_rate_hz > 0 && frame_rate_hz <= 1000))
    return *why = "frame_rate_hz must be in (0, 1000] or NaN", false;
  if (buffers < 4 || buffers > 32) return *why = "buffers must be 4..32", false;
  if (timeout.count() <= 0 || timeout.count() > 60'000) return *why = "timeout must be in (0, 60 s]", false;
  return true;
}

int64_t V4l2CameraStats::Errors() const {
  int64_t n = 0;
  for (const auto& [kind, count] : errors) n += count;
  return n;
}

V4l2Camera::V4l2Camera(V4l2CameraOptions options, std::unique_ptr<V4l2Io> io) : o_(std::move(options)), io_(std::move(io)) {
  std::string why;
  PANOPTES_INPUT_CHECK(o_.IsValid(&why), o_.device.empty() ? std::string("v4l2 camera") : o_.device, why);
  if (io_ == nullptr) io_ = std::make_unique<LinuxV4l2Io>(o_.device);
  try {
    QueryCapabilities();
    SetFormat();
    SetFrameRate();
    AllocateBuffers();
  } catch (...) {
    Release();  // the destructor does not run for a throwing constructor
    throw;
  }
}

V4l2Camera::~V4l2Camera() { Release(); }

std::string V4l2Camera::Source() const { return card_.empty() ? o_.device : o_.device + " (" + card_ + ")"; }

int V4l2Camera::Call(unsigned long request, void* arg, const char* name) {
  const int r = io_->Ioctl(request, arg);
  if (r < 0 && (errno == ENODEV || errno == EIO)) Die(name);
  return r;
}

// ENODEV (the device node unregistered: a USB camera unplugged) or EIO (the queue in error after
// a disconnect or a hardware failure): the camera is dead, every later call throws the same.
void V4l2Camera::Die(const char* call) {
  const int e = errno;
  dead_ = std::string(call) + ": " + std::strerror(e) + " (the device is gone: unplugged?); the camera is dead until reopened";
  streaming_ = false;
  throw InputError(Source(), *dead_);
}

void V4l2Camera::QueryCapabilities() {
  v4l2_capability cap{};
  PANOPTES_INPUT_CHECK(Call(VIDIOC_QUERYCAP, &cap, "VIDIOC_QUERYCAP") == 0, Source(),
                       "VIDIOC_QUERYCAP: " << std::strerror(errno) << " (not a V4L2 device?)");
  card_.assign(reinterpret_cast<const char*>(cap.card), strnlen(reinterpret_cast<const char*>(cap.card), sizeof cap.card));
  // V4L2_CAP_DEVICE_CAPS: capabilities is the whole physical device's, device_caps this node's.
  const uint32_t caps = (cap.capabilities & V4L2_CAP_DEVICE_CAPS) ? cap.device_caps : cap.capabilities;
  PANOPTES_INPUT_CHECK(caps & V4L2_CAP_VIDEO_CAPTURE, Source(),
                       "not a video capture node (no V4L2_CAP_VIDEO_CAPTURE; a UVC camera's metadata node?)");
  PANOPTES_INPUT_CHECK(caps & V4L2_CAP_STREAMING, Source(), "no streaming I/O (no V4L2_CAP_STREAMING)");
}

// VIDIOC_G_FMT for the current size, VIDIOC_S_FMT; the driver adjusts what it cannot do to the
// nearest it can and says so only in the struct it gives back.
void V4l2Camera::SetFormat() {
  v4l2_format f{};
  f.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  PANOPTES_INPUT_CHECK(Call(VIDIOC_G_FMT, &f, "VIDIOC_G_FMT") == 0, Source(), "VIDIOC_G_FMT: " << std::strerror(errno));
  const uint32_t want_w = o_.width > 0 ? uint32_t(o_.width) : f.fmt.pix.width;
  const uint32_t want_h = o_.height > 0 ? uint32_t(o_.height) : f.fmt.pix.height;
  const uint32_t want_fourcc = FourccOf(o_.pixel_format);
  f = {};
  f.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  f.fmt.pix.width = want_w, f.fmt.pix.height = want_h;
  f.fmt.pix.pixelformat = want_fourcc;
  f.fmt.pix.field = V4L2_FIELD_NONE;
  PANOPTES_INPUT_CHECK(Call(VIDIOC_S_FMT, &f, "VIDIOC_S_FMT") == 0, Source(), "VIDIOC_S_FMT: " << std::strerror(errno));
  const v4l2_pix_format& p = f.fmt.pix;
  PANOPTES_INPUT_CHECK(p.width == want_w && p.height == want_h && p.pixelformat == want_fourcc, Source(),
                       "VIDIOC_S_FMT: asked " << Size(want_w, want_h) << " " << FourccName(want_fourcc) << ", the driver gave "
                                              << Size(p.width, p.height) << " " << FourccName(p.pixelformat));
  PANOPTES_INPUT_CHECK(p.width > 0 && p.height > 0, Source(), "VIDIOC_S_FMT: an empty image " << Size(p.width, p.height));
  width_ = int(p.width), height_ = int(p.height), fourcc_ = p.pixelformat, sizeimage_ = p.sizeimage;
  const uint32_t row = p.width * (fourcc_ == V4L2_PIX_FMT_GREY ? 1 : 2);
  bytesperline_ = p.bytesperline != 0 ? p.bytesperline : row;  // 0 for compressed formats
  if (fourcc_ != V4L2_PIX_FMT_MJPEG) {
    PANOPTES_INPUT_CHECK(bytesperline_ >= row, Source(), "VIDIOC_S_FMT: bytesperline " << bytesperline_ << " < a row's " << row);
    if (sizeimage_ == 0) sizeimage_ = bytesperline_ * p.height;
  }
  PANOPTES_INPUT_CHECK(sizeimage_ > 0, Source(), "VIDIOC_S_FMT: sizeimage 0");
}

// VIDIOC_G_PARM (V4L2_CAP_TIMEPERFRAME: the rate can be set), VIDIOC_S_PARM of timeperframe,
// read back from what the driver gave (the nearest interval it has).
void V4l2Camera::SetFrameRate() {
  v4l2_streamparm p{};
  p.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  const bool has = Call(VIDIOC_G_PARM, &p, "VIDIOC_G_PARM") == 0 && (p.parm.capture.capability & V4L2_CAP_TIMEPERFRAME);
  if (!std::isnan(o_.frame_rate_hz)) {
    PANOPTES_INPUT_CHECK(has, Source(), "the frame rate cannot be set (VIDIOC_G_PARM: no V4L2_CAP_TIMEPERFRAME)");
    const uint32_t den = uint32_t(std::lround(o_.frame_rate_hz * 1000)), g = std::gcd(1000u, den);
    p = {};
    p.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    p.parm.capture.timeperframe = {1000 / g, den / g};
    PANOPTES_INPUT_CHECK(Call(VIDIOC_S_PARM, &p, "VIDIOC_S_PARM") == 0, Source(), "VIDIOC_S_PARM: " << std::strerror(errno));
  }
  const v4l2_fract t = p.parm.capture.timeperframe;
  if (has && t.numerator > 0 && t.denominator > 0) frame_rate_hz_ = double(t.denominator) / double(t.numerator);
  PANOPTES_INPUT_CHECK(std::isnan(o_.frame_rate_hz) || std::abs(frame_rate_hz_ - o_.frame_rate_hz) <= 0.01 * o_.frame_rate_hz,
                       Source(), "VIDIOC_S_PARM: asked " << o_.frame_rate_hz << " Hz, the driver gave " << frame_rate_hz_ << " Hz");
}

// VIDIOC_REQBUFS (V4L2_MEMORY_MMAP; the driver may grant fewer, or more), VIDIOC_QUERYBUF and
// mmap of each at its m.offset, VIDIOC_QBUF of all.
void V4l2Camera::AllocateBuffers() {
  v4l2_requestbuffers req{};
  req.count = uint32_t(o_.buffers);
  req.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  req.memory = V4L2_MEMORY_MMAP;
  PANOPTES_INPUT_CHECK(Call(VIDIOC_REQBUFS, &req, "VIDIOC_REQBUFS") == 0, Source(),
                       "VIDIOC_REQBUFS: " << std::strerror(errno) << " (no memory-mapped streaming?)");
  requested_ = true;
  PANOPTES_INPUT_CHECK(req.count >= 4 && req.count <= 64, Source(),
                       "VIDIOC_REQBUFS: the driver granted " << req.count << " buffers of the " << o_.buffers << " asked (4 needed)");
  buffers_.resize(req.count);
  for (uint32_t i = 0; i < req.count; ++i) {
    v4l2_buffer b{};
    b.index = i;
    b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    b.memory = V4L2_MEMORY_MMAP;
    PANOPTES_INPUT_CHECK(Call(VIDIOC_QUERYBUF, &b, "VIDIOC_QUERYBUF") == 0, Source(), "VIDIOC_QUERYBUF " << i << ": " << std::strerror(errno));
    PANOPTES_INPUT_CHECK(b.length >= sizeimage_, Source(), "VIDIOC_QUERYBUF " << i << ": length " << b.length << " < sizeimage " << sizeimage_);
    void* data = io_->Mmap(b.length, off_t(b.m.offset));
    if (data == MAP_FAILED && (errno == ENODEV || errno == EIO)) Die("mmap");
    PANOPTES_INPUT_CHECK(data != MAP_FAILED, Source(), "mmap of buffer " << i << ": " << std::strerror(errno));
    buffers_[i] = {data, b.length, false};
  }
  for (uint32_t i = 0; i < req.count; ++i) Queue(i);
}

void V4l2Camera::Queue(uint32_t index) {
  v4l2_buffer b{};
  b.index = index;
  b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  b.memory = V4L2_MEMORY_MMAP;
  PANOPTES_INPUT_CHECK(Call(VIDIOC_QBUF, &b, "VIDIOC_QBUF") == 0, Source(), "VIDIOC_QBUF " << index << ": " << std::strerror(errno));
  buffers_[index].queued = true;
}

// VIDIOC_STREAMOFF, munmap, VIDIOC_REQBUFS 0 (frees the driver's buffers: only once unmapped,
// or older kernels answer EBUSY), close. Errors ignored: a device gone has nothing to release.
void V4l2Camera::Release() noexcept {
  if (io_ == nullptr) return;
  int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  if (streaming_) io_->Ioctl(VIDIOC_STREAMOFF, &type);
  streaming_ = false;
  for (Mapping& m : buffers_)
    if (m.data != nullptr && m.data != MAP_FAILED) io_->Munmap(m.data, m.length);
  buffers_.clear();
  if (requested_) {
    v4l2_requestbuffers req{};
    req.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    req.memory = V4L2_MEMORY_MMAP;
    io_->Ioctl(VIDIOC_REQBUFS, &req);
    requested_ = false;
  }
  io_.reset();
}

void V4l2Camera::Start() {
  if (dead_) throw InputError(Source(), *dead_);
  if (streaming_) return;
  for (uint32_t i = 0; i < buffers_.size(); ++i)
    if (!buffers_[i].queued) Queue(i);
  int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  PANOPTES_INPUT_CHECK(Call(VIDIOC_STREAMON, &type, "VIDIOC_STREAMON") == 0, Source(), "VIDIOC_STREAMON: " << std::strerror(errno));
  streaming_ = true;
  last_sequence_.reset();  // vb2 drivers restart the sequence at 0 with each VIDIOC_STREAMON
}

void V4l2Camera::Stop() {
  if (dead_) throw InputError(Source(), *dead_);
  if (!streaming_) return;
  streaming_ = false;
  for (Mapping& m : buffers_) m.queued = false;  // VIDIOC_STREAMOFF dequeues every buffer
  int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  PANOPTES_INPUT_CHECK(Call(VIDIOC_STREAMOFF, &type, "VIDIOC_STREAMOFF") == 0, Source(), "VIDIOC_STREAMOFF: " << std::strerror(errno));
}

// Non-blocking VIDIOC_DQBUF first; EAGAIN (nothing filled yet): poll on the time left. A flood
// of bad buffers still ends at the deadline.
std::optional<rig::ImageFrame> V4l2Camera::Next(std::chrono::milliseconds timeout) {
  if (dead_) throw InputError(Source(), *dead_);
  PANOPTES_INPUT_CHECK(streaming_, Source(), "Next() before Start()");
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    v4l2_buffer b{};
    b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    b.memory = V4L2_MEMORY_MMAP;
    if (Call(VIDIOC_DQBUF, &b, "VIDIOC_DQBUF") == 0) {
      if (auto frame = Take(b)) return frame;
      if (std::chrono::steady_clock::now() >= deadline) break;
      continue;
    }
    PANOPTES_INPUT_CHECK(errno == EAGAIN || errno == EINTR, Source(), "VIDIOC_DQBUF: " << std::strerror(errno));
    const auto left = std::chrono::ceil<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) break;
    const int r = io_->Poll(int(left.count()));
    if (r < 0 && (errno == ENODEV || errno == EIO)) Die("poll");
    PANOPTES_INPUT_CHECK(r >= 0 || errno == EINTR, Source(), "poll: " << std::strerror(errno));
    if (r == 0) break;
  }
  ++stats_.timeouts;
  return std::nullopt;
}

// A dequeued buffer: sequence gaps counted as lost, the image copied out (or the buffer counted
// by what is wrong with it), the buffer queued back (VIDIOC_QBUF) before anything is returned.
std::optional<rig::ImageFrame> V4l2Camera::Take(const v4l2_buffer& b) {
  const int64_t realtime_minus_monotonic = RealtimeMinusMonotonicNs();
  const int64_t now_realtime = ClockNs(CLOCK_REALTIME);
  PANOPTES_INPUT_CHECK(b.index < buffers_.size(), Source(), "VIDIOC_DQBUF: buffer index " << b.index << " of " << buffers_.size());
  buffers_[b.index].queued = false;
  if (last_sequence_) {
    const uint32_t gap = b.sequence - *last_sequence_ - 1;  // u32: wraps as the driver's counter does
    if (gap < 0x80000000u) stats_.lost += gap;              // else the driver's counter went back
  }
  last_sequence_ = b.sequence;
  cv::Mat image;
  const char* bad = (b.flags & V4L2_BUF_FLAG_ERROR) ? "error_flag"
                                                    : Convert(static_cast<const uint8_t*>(buffers_[b.index].data),
                                                              std::min<uint32_t>(b.bytesused, uint32_t(buffers_[b.index].length)), &image);
  Queue(b.index);
  if (bad != nullptr) {
    ++stats_.errors[bad];
    return std::nullopt;
  }
  ++stats_.frames;
  rig::ImageFrame f;
  f.sensor = o_.sensor;
  f.image = std::move(image);
  // V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC: the stamp is CLOCK_MONOTONIC (UVC: the start of the frame's
  // first packet on the host, or the camera's clock mapped onto it); else it means nothing here.
  if ((b.flags & V4L2_BUF_FLAG_TIMESTAMP_MASK) == V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC) {
    f.meta.device_t_ns = int64_t(b.timestamp.tv_sec) * 1'000'000'000 + int64_t(b.timestamp.tv_usec) * 1000;
    f.meta.host_t_ns = f.meta.device_t_ns + realtime_minus_monotonic;
  } else {
    f.meta.host_t_ns = now_realtime;
  }
  f.meta.frame_counter = int64_t(b.sequence);
  f.t_ns = f.meta.host_t_ns;
  return f;
}

// The image as a cv::Mat of its own (the buffer goes back to the driver): nullptr, or the kind of
// what is wrong with the buffer.
const char* V4l2Camera::Convert(const uint8_t* d, uint32_t bytesused, cv::Mat* out) const {
  if (fourcc_ == V4L2_PIX_FMT_MJPEG) return DecodeJpeg(d, bytesused, width_, height_, out);
  const size_t pixel = fourcc_ == V4L2_PIX_FMT_GREY ? 1 : 2;
  if (bytesused < size_t(bytesperline_) * size_t(height_ - 1) + size_t(width_) * pixel) return "short";
  void* data = const_cast<uint8_t*>(d);
  if (fourcc_ == V4L2_PIX_FMT_Y16) *out = cv::Mat(height_, width_, CV_16UC1, data, bytesperline_).clone();
  else if (fourcc_ == V4L2_PIX_FMT_GREY) *out = cv::Mat(height_, width_, CV_8UC1, data, bytesperline_).clone();
  else cv::extractChannel(cv::Mat(height_, width_, CV_8UC2, data, bytesperline_), *out, 0);  // YUYV: Y0 U Y1 V
  return nullptr;
}

}  // namespace panoptes::hw
