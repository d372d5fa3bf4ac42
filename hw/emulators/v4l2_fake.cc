#include "hw/emulators/v4l2_fake.h"

#include <sys/mman.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <ctime>
#include <numeric>

#include <opencv2/imgcodecs.hpp>

#include "core/common/error.h"

namespace panoptes::hw {
namespace {

constexpr size_t kPage = 4096;

int64_t MonotonicNs() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return int64_t(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

void CopyString(uint8_t* dst, size_t size, const std::string& s) {
  std::memset(dst, 0, size);
  std::memcpy(dst, s.data(), std::min(s.size(), size - 1));
}

}  // namespace

// The driver's io, forwarding to a fake that outlives it; its destruction is the close().
class FakeV4l2::Borrowed : public V4l2Io {
 public:
  explicit Borrowed(FakeV4l2* fake) : fake_(fake) {}
  ~Borrowed() override {
    std::lock_guard<std::mutex> l(fake_->mu_);
    ++fake_->closes_;
    fake_->calls_.push_back("close");
  }
  int Ioctl(unsigned long request, void* arg) override { return fake_->Ioctl(request, arg); }
  void* Mmap(size_t length, off_t offset) override { return fake_->Mmap(length, offset); }
  void Munmap(void* address, size_t length) override { fake_->Munmap(address, length); }
  int Poll(int timeout_ms) override { return fake_->Poll(timeout_ms); }

 private:
  FakeV4l2* fake_;
};

FakeV4l2::FakeV4l2(FakeV4l2Options options) : o_(std::move(options)) {
  PANOPTES_CHECK(!o_.formats.empty() && o_.frame && o_.frame_rate_hz > 0 && o_.max_frame_rate_hz >= o_.frame_rate_hz);
  current_ = o_.formats.front();
  timeperframe_ = {1000, uint32_t(std::lround(o_.frame_rate_hz * 1000))};
  virtual_ns_ = MonotonicNs();  // the virtual clock starts at the real one
}

FakeV4l2::~FakeV4l2() = default;

std::unique_ptr<V4l2Io> FakeV4l2::Borrow() { return std::make_unique<Borrowed>(this); }

int FakeV4l2::Fail(int error) const {
  errno = error;
  return -1;
}

int64_t FakeV4l2::NowNs() const { return o_.virtual_time ? virtual_ns_ : MonotonicNs(); }

int64_t FakeV4l2::PeriodNs() const {
  return std::max<int64_t>(int64_t(1e9 * double(timeperframe_.numerator) / double(timeperframe_.denominator)), 1);
}

int FakeV4l2::Ioctl(unsigned long request, void* arg) {
  std::lock_guard<std::mutex> l(mu_);
  if (unplugged_ != 0) return Fail(unplugged_);
  switch (request) {
    case VIDIOC_QUERYCAP: {
      auto* c = static_cast<v4l2_capability*>(arg);
      *c = {};
      CopyString(c->driver, sizeof c->driver, o_.driver);
      CopyString(c->card, sizeof c->card, o_.card);
      CopyString(c->bus_info, sizeof c->bus_info, o_.bus_info);
      c->version = (6u << 16) | (1u << 8);
      c->device_caps = o_.device_caps;
      c->capabilities = o_.device_caps | V4L2_CAP_DEVICE_CAPS;
      calls_.push_back("VIDIOC_QUERYCAP");
      return 0;
    }
    case VIDIOC_G_FMT: case VIDIOC_S_FMT: case VIDIOC_TRY_FMT: return Format(request, static_cast<v4l2_format*>(arg));
    case VIDIOC_G_PARM: case VIDIOC_S_PARM: return Parm(request, static_cast<v4l2_streamparm*>(arg));
    case VIDIOC_REQBUFS: return RequestBuffers(static_cast<v4l2_requestbuffers*>(arg));
    case VIDIOC_QUERYBUF: return QueryBuffer(static_cast<v4l2_buffer*>(arg));
    case VIDIOC_QBUF: return Queue(static_cast<v4l2_buffer*>(arg));
    case VIDIOC_DQBUF: return Dequeue(static_cast<v4l2_buffer*>(arg));
    case VIDIOC_STREAMON: return Stream(true, static_cast<const int*>(arg));
    case VIDIOC_STREAMOFF: return Stream(false, static_cast<const int*>(arg));
    default: return Fail(ENOTTY);
  }
}

// bytesperline and sizeimage as a driver computes them (MJPG: 0 and a worst-case size).
void FakeV4l2::FillFormat(v4l2_pix_format* p, const FakeV4l2Format& f) const {
  *p = {};
  p->width = uint32_t(f.width), p->height = uint32_t(f.height);
  p->pixelformat = f.fourcc;
  p->field = V4L2_FIELD_NONE;
  p->colorspace = f.fourcc == V4L2_PIX_FMT_MJPEG ? V4L2_COLORSPACE_JPEG : V4L2_COLORSPACE_RAW;
  const uint32_t pixel = f.fourcc == V4L2_PIX_FMT_GREY ? 1 : 2;
  p->bytesperline = f.fourcc == V4L2_PIX_FMT_MJPEG ? 0 : p->width * pixel;
  p->sizeimage = f.fourcc == V4L2_PIX_FMT_MJPEG ? std::max<uint32_t>(p->width * p->height * 2, 16384) : p->bytesperline * p->height;
}

// The asked fourcc if listed, else the first format's; then the nearest listed size of it.
FakeV4l2Format FakeV4l2::Nearest(const v4l2_pix_format& asked) const {
  const bool known = std::any_of(o_.formats.begin(), o_.formats.end(), [&](const auto& f) { return f.fourcc == asked.pixelformat; });
  const uint32_t fourcc = known ? asked.pixelformat : o_.formats.front().fourcc;
  FakeV4l2Format best{};
  int64_t best_d = -1;
  for (const auto& f : o_.formats) {
    if (f.fourcc != fourcc) continue;
    const int64_t d = std::abs(int64_t(f.width) - int64_t(asked.width)) + std::abs(int64_t(f.height) - int64_t(asked.height));
    if (best_d < 0 || d < best_d) best = f, best_d = d;
  }
  return best;
}

// VIDIOC_G_FMT / VIDIOC_TRY_FMT / VIDIOC_S_FMT; S_FMT with buffers allocated is EBUSY (vb2_is_busy).
int FakeV4l2::Format(unsigned long request, v4l2_format* f) {
  if (f->type != V4L2_BUF_TYPE_VIDEO_CAPTURE) return Fail(EINVAL);
  if (request == VIDIOC_G_FMT) {
    FillFormat(&f->fmt.pix, current_);
    return 0;
  }
  const FakeV4l2Format nearest = Nearest(f->fmt.pix);
  if (request == VIDIOC_S_FMT) {
    if (!buffers_.empty()) return Fail(EBUSY);
    current_ = nearest;
    calls_.push_back("VIDIOC_S_FMT");
  }
  FillFormat(&f->fmt.pix, nearest);
  return 0;
}

// VIDIOC_G_PARM / VIDIOC_S_PARM: timeperframe within (0, max rate]; a zero fraction keeps it.
int FakeV4l2::Parm(unsigned long request, v4l2_streamparm* p) {
  if (p->type != V4L2_BUF_TYPE_VIDEO_CAPTURE) return Fail(EINVAL);
  if (request == VIDIOC_S_PARM) {
    if (!o_.timeperframe) return Fail(ENOTTY);
    const v4l2_fract t = p->parm.capture.timeperframe;
    if (t.numerator != 0 && t.denominator != 0) {
      const double rate = std::min(double(t.denominator) / double(t.numerator), o_.max_frame_rate_hz);
      timeperframe_ = {1000, std::max<uint32_t>(uint32_t(std::lround(rate * 1000)), 1)};
      const uint32_t g = std::gcd(timeperframe_.numerator, timeperframe_.denominator);
      timeperframe_ = {timeperframe_.numerator / g, timeperframe_.denominator / g};
    }
    calls_.push_back("VIDIOC_S_PARM");
  }
  p->parm.capture = {};
  p->parm.capture.capability = o_.timeperframe ? V4L2_CAP_TIMEPERFRAME : 0;
  p->parm.capture.timeperframe = timeperframe_;
  p->parm.capture.readbuffers = 0;
  return 0;
}

// VIDIOC_REQBUFS: MMAP only; EBUSY while streaming or mapped; 0 frees; the count clamped.
int FakeV4l2::RequestBuffers(v4l2_requestbuffers* r) {
  if (r->type != V4L2_BUF_TYPE_VIDEO_CAPTURE || r->memory != V4L2_MEMORY_MMAP) return Fail(EINVAL);
  if (streaming_ || std::any_of(buffers_.begin(), buffers_.end(), [](const Buffer& b) { return b.maps > 0; })) return Fail(EBUSY);
  calls_.push_back("VIDIOC_REQBUFS " + std::to_string(r->count));
  buffers_.clear();
  queued_.clear(), done_.clear();
  const uint32_t count = std::min<uint32_t>(r->count, uint32_t(std::max(o_.max_buffers, 0)));
  v4l2_pix_format p{};
  FillFormat(&p, current_);
  buffers_.resize(count);
  for (Buffer& b : buffers_) b.memory.assign((p.sizeimage + kPage - 1) / kPage * kPage, 0);
  r->count = count;
  r->capabilities = V4L2_BUF_CAP_SUPPORTS_MMAP;
  return 0;
}

// What VIDIOC_QUERYBUF / QBUF / DQBUF give back: m.offset is the buffer's mmap cookie.
void FakeV4l2::Describe(uint32_t index, v4l2_buffer* out) const {
  const Buffer& b = buffers_[index];
  *out = {};
  out->index = index;
  out->type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  out->memory = V4L2_MEMORY_MMAP;
  out->m.offset = uint32_t(index * (buffers_.empty() ? 0 : buffers_[0].memory.size()));
  out->length = uint32_t(b.memory.size());
  out->field = V4L2_FIELD_NONE;
  out->flags = (b.maps > 0 ? V4L2_BUF_FLAG_MAPPED : 0) | (b.state == Buffer::kQueued ? V4L2_BUF_FLAG_QUEUED : 0) |
               (b.state == Buffer::kDone ? V4L2_BUF_FLAG_DONE : 0) |
               (o_.monotonic_timestamps ? V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC : V4L2_BUF_FLAG_TIMESTAMP_UNKNOWN);
  out->flags |= b.flags;
  out->bytesused = b.bytesused;
  out->sequence = b.sequence;
  const int64_t t = o_.monotonic_timestamps ? b.t_ns : 0;
  out->timestamp.tv_sec = time_t(t / 1'000'000'000);
  out->timestamp.tv_usec = suseconds_t((t % 1'000'000'000) / 1000);
}

int FakeV4l2::QueryBuffer(v4l2_buffer* b) const {
  if (b->type != V4L2_BUF_TYPE_VIDEO_CAPTURE || b->memory != V4L2_MEMORY_MMAP || b->index >= buffers_.size()) return Fail(EINVAL);
  Describe(b->index, b);
  return 0;
}

// VIDIOC_QBUF: only a dequeued buffer (EINVAL for a bad index or one queued or filled).
int FakeV4l2::Queue(v4l2_buffer* b) {
  if (b->type != V4L2_BUF_TYPE_VIDEO_CAPTURE || b->memory != V4L2_MEMORY_MMAP || b->index >= buffers_.size()) return Fail(EINVAL);
  Buffer& buf = buffers_[b->index];
  if (buf.state != Buffer::kDequeued) return Fail(EINVAL);
  buf.state = Buffer::kQueued;
  buf.flags = 0, buf.bytesused = 0;
  queued_.push_back(b->index);
  Describe(b->index, b);
  return 0;
}

// VIDIOC_DQBUF, non-blocking (the fake is O_NONBLOCK): the oldest filled buffer, or EAGAIN.
int FakeV4l2::Dequeue(v4l2_buffer* b) {
  if (b->type != V4L2_BUF_TYPE_VIDEO_CAPTURE || b->memory != V4L2_MEMORY_MMAP || !streaming_) return Fail(EINVAL);
  Produce();
  if (done_.empty()) return Fail(EAGAIN);
  const uint32_t index = done_.front();
  done_.pop_front();
  buffers_[index].state = Buffer::kDequeued;
  Describe(index, b);
  return 0;
}

// VIDIOC_STREAMON (EINVAL without buffers; the sequence restarts at 0) / VIDIOC_STREAMOFF
// (every buffer back to dequeued, filled or not).
int FakeV4l2::Stream(bool on, const int* type) {
  if (*type != V4L2_BUF_TYPE_VIDEO_CAPTURE) return Fail(EINVAL);
  calls_.push_back(on ? "VIDIOC_STREAMON" : "VIDIOC_STREAMOFF");
  if (on) {
    if (buffers_.empty()) return Fail(EINVAL);
    if (streaming_) return 0;
    streaming_ = true;
    sequence_ = 0;
    next_frame_ns_ = NowNs() + PeriodNs();
    return 0;
  }
  streaming_ = false;
  for (Buffer& b : buffers_) b.state = Buffer::kDequeued;
  queued_.clear(), done_.clear();
  cv_.notify_all();
  return 0;
}

// Every frame due by now, each into the oldest queued buffer, or dropped (the sequence goes on).
void FakeV4l2::Produce() {
  if (!streaming_) return;
  const int64_t now = NowNs(), period = PeriodNs();
  if (now >= next_frame_ns_ + 1000 * period) {  // far behind: skip the frames no buffer could take
    const int64_t skip = (now - next_frame_ns_) / period - int64_t(queued_.size());
    sequence_ += skip, dropped_ += skip, next_frame_ns_ += skip * period;
  }
  for (; next_frame_ns_ <= now; next_frame_ns_ += period, ++sequence_) {
    if (queued_.empty()) {
      ++dropped_;
      continue;
    }
    const uint32_t index = queued_.front();
    queued_.pop_front();
    Buffer& b = buffers_[index];
    b.t_ns = next_frame_ns_;
    b.sequence = uint32_t(sequence_);
    Fill(&b, sequence_);
    b.state = Buffer::kDone;
    done_.push_back(index);
    ++produced_;
  }
}

// The frame in the current format (Y16 little-endian, GREY, YUYV with a chroma pattern, MJPG
// encoded at jpeg_quality), then the fault asked for this sequence.
void FakeV4l2::Fill(Buffer* b, int64_t sequence) {
  const cv::Mat m = o_.frame(sequence);
  const int w = current_.width, h = current_.height;
  const int type = current_.fourcc == V4L2_PIX_FMT_Y16 ? CV_16UC1 : CV_8UC1;
  PANOPTES_CHECK_MSG(m.cols == w && m.rows == h && m.type() == type, "FakeV4l2: frame " << sequence << " is not " << w << "x" << h);
  uint8_t* d = b->memory.data();
  b->flags = 0;
  if (current_.fourcc == V4L2_PIX_FMT_MJPEG) {
    std::vector<uint8_t> jpeg;
    cv::imencode(".jpg", m, jpeg, {cv::IMWRITE_JPEG_QUALITY, o_.jpeg_quality});
    if (jpeg.size() > b->memory.size()) b->flags |= V4L2_BUF_FLAG_ERROR, jpeg.resize(b->memory.size());
    std::copy(jpeg.begin(), jpeg.end(), d);
    b->bytesused = uint32_t(jpeg.size());
    encoded_[sequence] = std::move(jpeg);
    while (encoded_.size() > 64) encoded_.erase(encoded_.begin());
  } else {
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        if (current_.fourcc == V4L2_PIX_FMT_Y16) {
          const uint16_t v = m.at<uint16_t>(y, x);
          d[(y * w + x) * 2] = uint8_t(v & 0xff), d[(y * w + x) * 2 + 1] = uint8_t(v >> 8);
        } else if (current_.fourcc == V4L2_PIX_FMT_GREY) {
          d[y * w + x] = m.at<uint8_t>(y, x);
        } else {  // YUYV: Y0 U0 Y1 V0, chroma that is no luma
          d[(y * w + x) * 2] = m.at<uint8_t>(y, x);
          d[(y * w + x) * 2 + 1] = uint8_t((x & 1) ? 255 - (y + sequence) : (x + 3 * sequence));
        }
      }
    v4l2_pix_format p{};
    FillFormat(&p, current_);
    b->bytesused = p.sizeimage;
  }
  const FakeV4l2Fault fault = o_.fault ? o_.fault(sequence) : FakeV4l2Fault::kNone;
  if (fault == FakeV4l2Fault::kErrorFlag) {
    for (size_t i = 0; i < b->bytesused; ++i) d[i] = uint8_t(i * 131 + uint64_t(sequence) * 7);  // garbage
    b->flags |= V4L2_BUF_FLAG_ERROR;
  } else if (fault == FakeV4l2Fault::kShort) {
    b->bytesused /= 2;
  }
}

void* FakeV4l2::Mmap(size_t length, off_t offset) {
  std::lock_guard<std::mutex> l(mu_);
  if (unplugged_ != 0) return Fail(unplugged_), MAP_FAILED;
  for (uint32_t i = 0; i < buffers_.size(); ++i) {
    v4l2_buffer b{};
    Describe(i, &b);
    if (off_t(b.m.offset) != offset || length == 0 || length > b.length) continue;
    ++buffers_[i].maps;
    calls_.push_back("mmap " + std::to_string(i));
    return buffers_[i].memory.data();
  }
  return Fail(EINVAL), MAP_FAILED;
}

// A mapping outlives an unplug (the kernel keeps the memory until the last munmap).
void FakeV4l2::Munmap(void* address, size_t length) {
  std::lock_guard<std::mutex> l(mu_);
  for (uint32_t i = 0; i < buffers_.size(); ++i) {
    if (buffers_[i].memory.data() != address || buffers_[i].maps == 0) continue;
    PANOPTES_CHECK_MSG(length == buffers_[i].memory.size(), "FakeV4l2: munmap of " << length << " bytes of a " << buffers_[i].memory.size() << "-byte buffer");
    --buffers_[i].maps;
    calls_.push_back("munmap " + std::to_string(i));
    return;
  }
  PANOPTES_CHECK_MSG(false, "FakeV4l2: munmap of an address never mapped");
}

// POLLIN once a filled buffer waits (POLLERR, > 0 too, when not streaming). Real time: waits
// on the clock (woken by Unplug); virtual time: jumps to the next frame within the timeout.
int FakeV4l2::Poll(int timeout_ms) {
  std::unique_lock<std::mutex> l(mu_);
  const int64_t deadline = timeout_ms < 0 ? INT64_MAX : NowNs() + int64_t(timeout_ms) * 1'000'000;
  for (;;) {
    if (unplugged_ != 0) return Fail(unplugged_);
    Produce();
    if (!done_.empty() || !streaming_) return 1;
    const int64_t now = NowNs();
    if (now >= deadline) return 0;
    const int64_t wake = std::min(next_frame_ns_, deadline);
    if (o_.virtual_time) virtual_ns_ = wake;
    else cv_.wait_for(l, std::chrono::nanoseconds(wake - now));
  }
}

void FakeV4l2::Unplug(int error) {
  std::lock_guard<std::mutex> l(mu_);
  unplugged_ = error;
  calls_.push_back("unplug");
  cv_.notify_all();
}

void FakeV4l2::Advance(std::chrono::nanoseconds dt) {
  std::lock_guard<std::mutex> l(mu_);
  PANOPTES_CHECK(o_.virtual_time);
  virtual_ns_ += dt.count();
}

int64_t FakeV4l2::produced() const { std::lock_guard<std::mutex> l(mu_); return produced_; }
int64_t FakeV4l2::dropped() const { std::lock_guard<std::mutex> l(mu_); return dropped_; }
int FakeV4l2::mapped() const {
  std::lock_guard<std::mutex> l(mu_);
  int n = 0;
  for (const Buffer& b : buffers_) n += b.maps;
  return n;
}
int FakeV4l2::allocated() const { std::lock_guard<std::mutex> l(mu_); return int(buffers_.size()); }
bool FakeV4l2::streaming() const { std::lock_guard<std::mutex> l(mu_); return streaming_; }
int FakeV4l2::closes() const { std::lock_guard<std::mutex> l(mu_); return closes_; }
std::vector<std::string> FakeV4l2::calls() const { std::lock_guard<std::mutex> l(mu_); return calls_; }
std::vector<uint8_t> FakeV4l2::Encoded(int64_t sequence) const {
  std::lock_guard<std::mutex> l(mu_);
  const auto it = encoded_.find(sequence);
  return it == encoded_.end() ? std::vector<uint8_t>{} : it->second;
}

}  // namespace panoptes::hw
