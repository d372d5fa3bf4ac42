// The V4L2 capture driver against the in-process fake of a vb2 capture driver's state machine
// (emulators/v4l2_fake.h; no kernel module can be loaded here, so never a kernel driver or a real
// camera): Y16 / GREY frames bit-identical to the generator's for their sequence, YUYV's luma
// exact, MJPG decoded as cv::imdecode decodes what the fake sent; sequences and monotonic stamps
// increasing, host stamps on CLOCK_REALTIME; a slow reader losing frames (counted, none
// corrupted), error-flagged and short buffers counted and never returned; an unplug mid-stream
// as one InputError naming the device, the camera dead afterwards and torn down cleanly; what the
// driver gave back checked (size, format, buffer count, frame rate); bad options named. Plus the
// fake's own state machine (EINVAL, EBUSY, EAGAIN) on raw ioctls.
#include "hw/camera/v4l2_camera.h"

#include <sys/mman.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <ctime>
#include <limits>
#include <thread>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "core/common/error.h"
#include "hw/emulators/v4l2_fake.h"

namespace panoptes::hw {
namespace {

constexpr int kWidth = 160, kHeight = 120;
constexpr const char* kDevice = "/dev/video-fake7";

// Frame k: a gradient moving with k, and k itself in the first 8 bytes.
cv::Mat Generated(int64_t k, int type, int width = kWidth, int height = kHeight) {
  cv::Mat m(height, width, type);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      const uint32_t v = uint32_t(x * 3 + y * 5 + k * 7);
      if (type == CV_8UC1) m.at<uint8_t>(y, x) = uint8_t(v);
      else m.at<uint16_t>(y, x) = uint16_t(v * 263u + uint32_t(k));
    }
  for (int b = 0; b < 8; ++b) m.data[b] = uint8_t(uint64_t(k) >> (8 * b));
  return m;
}

FakeV4l2Options Fake(uint32_t fourcc, bool virtual_time = true, double rate = 200) {
  FakeV4l2Options o;
  o.formats = {{fourcc, kWidth, kHeight}, {fourcc, 80, 60}};
  const int type = fourcc == V4L2_PIX_FMT_Y16 ? CV_16UC1 : CV_8UC1;
  o.frame = [type](int64_t k) { return Generated(k, type); };
  o.frame_rate_hz = rate;
  o.virtual_time = virtual_time;
  return o;
}

V4l2CameraOptions Driver(const std::string& format, double rate = 200) {
  V4l2CameraOptions o;
  o.device = kDevice;
  o.pixel_format = format;
  o.width = kWidth, o.height = kHeight;
  o.frame_rate_hz = rate;
  o.timeout = std::chrono::milliseconds(1000);
  return o;
}

int64_t ClockNs(clockid_t clock) {
  timespec ts{};
  clock_gettime(clock, &ts);
  return int64_t(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

bool Identical(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() && cv::countNonZero(a.reshape(1) != b.reshape(1)) == 0;
}

// What() of the InputError `f` throws ("" if none).
template <class F>
std::string ErrorOf(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

bool Has(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

TEST(V4l2Camera, Y16FramesAreBitIdenticalWithMonotonicStampsInRealTime) {
  FakeV4l2 fake(Fake(V4L2_PIX_FMT_Y16, /*virtual_time=*/false));
  V4l2Camera cam(Driver("Y16"), fake.Borrow());
  EXPECT_EQ(cam.card(), "Fake Boson 320");
  EXPECT_EQ(cam.width(), kWidth);
  EXPECT_NEAR(cam.frame_rate_hz(), 200, 1e-9);
  EXPECT_EQ(cam.buffers(), 4);
  cam.Start();
  int64_t last_seq = -1, last_device = -1;
  for (int i = 0; i < 20; ++i) {
    const auto f = cam.Next();
    ASSERT_TRUE(f) << i;
    EXPECT_EQ(f->sensor, "cam0");
    ASSERT_EQ(f->image.type(), CV_16UC1);
    EXPECT_TRUE(Identical(f->image, Generated(f->meta.frame_counter, CV_16UC1))) << f->meta.frame_counter;
    EXPECT_GT(f->meta.frame_counter, last_seq);
    EXPECT_GT(f->meta.device_t_ns, last_device);
    EXPECT_LE(f->meta.device_t_ns, ClockNs(CLOCK_MONOTONIC));  // a monotonic stamp, kept as it is
    EXPECT_GT(f->meta.device_t_ns, ClockNs(CLOCK_MONOTONIC) - 1'000'000'000);
    EXPECT_LT(std::abs(f->meta.host_t_ns - ClockNs(CLOCK_REALTIME)), 1'000'000'000);
    EXPECT_EQ(f->t_ns, f->meta.host_t_ns);
    last_seq = f->meta.frame_counter, last_device = f->meta.device_t_ns;
  }
  EXPECT_EQ(cam.stats().frames, 20);
  EXPECT_EQ(cam.stats().Errors(), 0);
}

TEST(V4l2Camera, GreyFramesAreBitIdentical) {
  FakeV4l2 fake(Fake(V4L2_PIX_FMT_GREY));
  V4l2Camera cam(Driver("GREY"), fake.Borrow());
  cam.Start();
  for (int i = 0; i < 10; ++i) {
    const auto f = cam.Next();
    ASSERT_TRUE(f) << i;
    EXPECT_EQ(f->meta.frame_counter, i);  // a reader keeping up loses nothing
    EXPECT_TRUE(Identical(f->image, Generated(i, CV_8UC1))) << i;
  }
  EXPECT_EQ(cam.stats().lost, 0);
}

TEST(V4l2Camera, YuyvGivesItsLumaExactly) {
  FakeV4l2 fake(Fake(V4L2_PIX_FMT_YUYV));
  V4l2Camera cam(Driver("YUYV"), fake.Borrow());
  cam.Start();
  for (int i = 0; i < 10; ++i) {
    const auto f = cam.Next();
    ASSERT_TRUE(f) << i;
    ASSERT_EQ(f->image.type(), CV_8UC1);
    EXPECT_TRUE(Identical(f->image, Generated(f->meta.frame_counter, CV_8UC1))) << i;
  }
}

TEST(V4l2Camera, MjpgIsDecodedAsImdecodeDecodesWhatTheFakeSent) {
  auto o = Fake(V4L2_PIX_FMT_MJPEG);
  o.fault = [](int64_t k) { return k == 2 ? FakeV4l2Fault::kShort : FakeV4l2Fault::kNone; };  // a JPEG cut short
  FakeV4l2 fake(o);
  V4l2Camera cam(Driver("MJPG"), fake.Borrow());
  cam.Start();
  for (int i = 0; i < 8; ++i) {
    const auto f = cam.Next();
    ASSERT_TRUE(f) << i;
    EXPECT_NE(f->meta.frame_counter, 2);
    const std::vector<uint8_t> sent = fake.Encoded(f->meta.frame_counter);
    ASSERT_FALSE(sent.empty());
    EXPECT_TRUE(Identical(f->image, cv::imdecode(sent, cv::IMREAD_GRAYSCALE))) << i;
    EXPECT_LT(cv::norm(f->image, Generated(f->meta.frame_counter, CV_8UC1), cv::NORM_INF), 40);  // a JPEG of it
  }
  EXPECT_EQ(cam.stats().errors.at("jpeg_truncated"), 1);
  EXPECT_EQ(cam.stats().lost, 0);
}

// Buffers not returned for 20 frame periods: the 4 queued ones are filled, the next 16 frames
// find none and are dropped by the driver; the reader sees the gap in the sequence, no frame torn.
TEST(V4l2Camera, ASlowReaderLosesFramesCountedNoneCorrupted) {
  FakeV4l2 fake(Fake(V4L2_PIX_FMT_Y16));
  V4l2Camera cam(Driver("Y16"), fake.Borrow());
  cam.Start();
  for (int i = 0; i < 3; ++i) ASSERT_TRUE(cam.Next());
  fake.Advance(std::chrono::milliseconds(100));  // 20 periods at 200 Hz, nobody dequeueing
  std::vector<int64_t> seqs;
  for (int i = 0; i < 10; ++i) {
    const auto f = cam.Next();
    ASSERT_TRUE(f) << i;
    EXPECT_TRUE(Identical(f->image, Generated(f->meta.frame_counter, CV_16UC1))) << f->meta.frame_counter;
    seqs.push_back(f->meta.frame_counter);
  }
  EXPECT_EQ(seqs[3] + 1, seqs[4] - 16) << "4 buffers filled, then 16 frames dropped";
  EXPECT_EQ(cam.stats().lost, 16);
  EXPECT_EQ(fake.dropped(), 16);
  EXPECT_EQ(cam.stats().Errors(), 0);
}

// The same in real time: a reader asleep for 50 ms at 200 Hz.
TEST(V4l2Camera, ASlowReaderInRealTimeLosesWhatTheDriverDropped) {
  FakeV4l2 fake(Fake(V4L2_PIX_FMT_GREY, /*virtual_time=*/false));
  V4l2Camera cam(Driver("GREY"), fake.Borrow());
  cam.Start();
  ASSERT_TRUE(cam.Next());
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  for (int i = 0; i < 6; ++i) {
    const auto f = cam.Next();
    ASSERT_TRUE(f) << i;
    EXPECT_TRUE(Identical(f->image, Generated(f->meta.frame_counter, CV_8UC1)));
  }
  EXPECT_GT(cam.stats().lost, 0);
  EXPECT_LE(cam.stats().lost, fake.dropped());
}

TEST(V4l2Camera, AnErrorFlaggedOrShortBufferIsCountedNeverReturned) {
  auto o = Fake(V4L2_PIX_FMT_Y16);
  o.fault = [](int64_t k) { return k == 3 || k == 4 ? FakeV4l2Fault::kErrorFlag : k == 6 ? FakeV4l2Fault::kShort : FakeV4l2Fault::kNone; };
  FakeV4l2 fake(o);
  V4l2Camera cam(Driver("Y16"), fake.Borrow());
  cam.Start();
  std::vector<int64_t> seqs;
  for (int i = 0; i < 8; ++i) {
    const auto f = cam.Next();
    ASSERT_TRUE(f) << i;
    EXPECT_TRUE(Identical(f->image, Generated(f->meta.frame_counter, CV_16UC1)));
    seqs.push_back(f->meta.frame_counter);
  }
  EXPECT_EQ(seqs, (std::vector<int64_t>{0, 1, 2, 5, 7, 8, 9, 10}));
  EXPECT_EQ(cam.stats().errors.at("error_flag"), 2);
  EXPECT_EQ(cam.stats().errors.at("short"), 1);
  EXPECT_EQ(cam.stats().lost, 0);  // dequeued and counted, not lost
  EXPECT_EQ(cam.stats().frames, 8);
}

TEST(V4l2Camera, UnplugMidStreamIsOneInputErrorNamingTheDeviceThenDead) {
  FakeV4l2 fake(Fake(V4L2_PIX_FMT_Y16));
  {
    V4l2Camera cam(Driver("Y16"), fake.Borrow());
    cam.Start();
    for (int i = 0; i < 3; ++i) ASSERT_TRUE(cam.Next());
    fake.Unplug();
    const std::string first = ErrorOf([&] { cam.Next(); });
    EXPECT_TRUE(Has(first, kDevice)) << first;
    EXPECT_TRUE(Has(first, "Fake Boson 320")) << first;
    EXPECT_TRUE(Has(first, "No such device")) << first;
    for (int i = 0; i < 3; ++i) EXPECT_EQ(ErrorOf([&] { cam.Next(); }), first);
    EXPECT_EQ(ErrorOf([&] { cam.Start(); }), first);
  }
  EXPECT_EQ(fake.mapped(), 0);  // munmapped though the device is gone
  EXPECT_EQ(fake.closes(), 1);
}

// EIO (a vb2 queue in error) from another thread while Next waits in poll: no hang.
TEST(V4l2Camera, UnplugWhileWaitingEndsTheWaitAtOnce) {
  FakeV4l2 fake(Fake(V4L2_PIX_FMT_Y16, /*virtual_time=*/false, /*rate=*/1));
  V4l2Camera cam(Driver("Y16", 1), fake.Borrow());
  cam.Start();
  std::thread unplug([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    fake.Unplug(EIO);
  });
  const auto t0 = std::chrono::steady_clock::now();
  const std::string e = ErrorOf([&] { cam.Next(std::chrono::milliseconds(3000)); });
  unplug.join();
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::milliseconds(900));
  EXPECT_TRUE(Has(e, kDevice) && Has(e, "poll")) << e;
}

TEST(V4l2Camera, DestructorStreamsOffUnmapsFreesAndClosesInThatOrder) {
  FakeV4l2 fake(Fake(V4L2_PIX_FMT_Y16));
  {
    V4l2Camera cam(Driver("Y16"), fake.Borrow());
    cam.Start();
    ASSERT_TRUE(cam.Next());
    EXPECT_EQ(fake.mapped(), 4);
  }
  EXPECT_FALSE(fake.streaming());
  EXPECT_EQ(fake.mapped(), 0);
  EXPECT_EQ(fake.allocated(), 0);
  const auto calls = fake.calls();
  const auto at = [&](const std::string& c) { return std::find(calls.begin(), calls.end(), c) - calls.begin(); };
  EXPECT_LT(at("VIDIOC_STREAMOFF"), at("munmap 0"));
  EXPECT_LT(at("munmap 3"), at("VIDIOC_REQBUFS 0"));
  EXPECT_EQ(calls.back(), "close");
}

TEST(V4l2Camera, StopAndStartAgainRequeuesEveryBuffer) {
  FakeV4l2 fake(Fake(V4L2_PIX_FMT_GREY));
  V4l2Camera cam(Driver("GREY"), fake.Borrow());
  cam.Start();
  ASSERT_TRUE(cam.Next());
  cam.Stop();
  cam.Start();
  for (int i = 0; i < 6; ++i) {  // all 4 buffers back in the queue: no frame lost
    const auto f = cam.Next();
    ASSERT_TRUE(f);
    EXPECT_EQ(f->meta.frame_counter, i);
  }
  EXPECT_EQ(cam.stats().lost, 0);
}

TEST(V4l2Camera, NoFrameInTimeIsATimeout) {
  FakeV4l2 fake(Fake(V4L2_PIX_FMT_GREY, /*virtual_time=*/true, /*rate=*/1));
  V4l2Camera cam(Driver("GREY", 1), fake.Borrow());
  cam.Start();
  EXPECT_FALSE(cam.Next(std::chrono::milliseconds(200)));  // the first frame is 1 s away
  EXPECT_EQ(cam.stats().timeouts, 1);
  EXPECT_TRUE(cam.Next(std::chrono::milliseconds(900)));
}

TEST(V4l2Camera, UnstampedBuffersGetTheHostsReceiveTime) {
  auto o = Fake(V4L2_PIX_FMT_GREY);
  o.monotonic_timestamps = false;
  FakeV4l2 fake(o);
  V4l2Camera cam(Driver("GREY"), fake.Borrow());
  cam.Start();
  const int64_t before = ClockNs(CLOCK_REALTIME);
  const auto f = cam.Next();
  ASSERT_TRUE(f);
  EXPECT_EQ(f->meta.device_t_ns, -1);
  EXPECT_GE(f->meta.host_t_ns, before);
  EXPECT_LE(f->meta.host_t_ns, ClockNs(CLOCK_REALTIME));
}

TEST(V4l2Camera, ASizeTheDriverChangesNamesBothSizes) {
  FakeV4l2 fake(Fake(V4L2_PIX_FMT_Y16));
  auto d = Driver("Y16");
  d.width = 640, d.height = 512;
  const std::string e = ErrorOf([&] { V4l2Camera cam(d, fake.Borrow()); });
  EXPECT_TRUE(Has(e, "640x512") && Has(e, "160x120") && Has(e, "VIDIOC_S_FMT") && Has(e, kDevice)) << e;
  EXPECT_EQ(fake.closes(), 1);
  d.width = d.height = 0;  // the device's current size
  V4l2Camera cam(d, fake.Borrow());
  EXPECT_EQ(cam.width(), kWidth);
  EXPECT_EQ(cam.height(), kHeight);
}

TEST(V4l2Camera, AFormatTheDriverChangesNamesBoth) {
  FakeV4l2 fake(Fake(V4L2_PIX_FMT_YUYV));
  const std::string e = ErrorOf([&] { V4l2Camera cam(Driver("Y16"), fake.Borrow()); });
  EXPECT_TRUE(Has(e, "Y16") && Has(e, "YUYV")) << e;
}

TEST(V4l2Camera, FewerThanFourBuffersGrantedIsAnInputError) {
  auto o = Fake(V4L2_PIX_FMT_Y16);
  o.max_buffers = 2;
  FakeV4l2 fake(o);
  auto d = Driver("Y16");
  d.buffers = 8;
  const std::string e = ErrorOf([&] { V4l2Camera cam(d, fake.Borrow()); });
  EXPECT_TRUE(Has(e, "granted 2") && Has(e, "VIDIOC_REQBUFS")) << e;
  EXPECT_EQ(fake.allocated(), 0);  // VIDIOC_REQBUFS 0 on the way out
  EXPECT_EQ(fake.closes(), 1);
}

TEST(V4l2Camera, TheFrameRateIsSetAndCheckedOnReadBack) {
  {
    FakeV4l2 fake(Fake(V4L2_PIX_FMT_Y16));
    V4l2Camera cam(Driver("Y16", 8.7), fake.Borrow());  // a Lepton's
    EXPECT_NEAR(cam.frame_rate_hz(), 8.7, 1e-9);
  }
  auto o = Fake(V4L2_PIX_FMT_Y16, true, 30);
  o.max_frame_rate_hz = 60;
  FakeV4l2 capped(o);
  std::string e = ErrorOf([&] { V4l2Camera cam(Driver("Y16", 120), capped.Borrow()); });
  EXPECT_TRUE(Has(e, "120") && Has(e, "60")) << e;
  o.timeperframe = false;
  FakeV4l2 fixed(o);
  e = ErrorOf([&] { V4l2Camera cam(Driver("Y16", 30), fixed.Borrow()); });
  EXPECT_TRUE(Has(e, "V4L2_CAP_TIMEPERFRAME")) << e;
  V4l2Camera cam(Driver("Y16", std::numeric_limits<double>::quiet_NaN()), fixed.Borrow());
  EXPECT_TRUE(std::isnan(cam.frame_rate_hz()));
}

TEST(V4l2Camera, ANodeWithoutVideoCaptureIsRefusedNamingTheCard) {
  auto o = Fake(V4L2_PIX_FMT_Y16);
  o.device_caps = V4L2_CAP_META_CAPTURE | V4L2_CAP_STREAMING;  // a UVC camera's metadata node
  FakeV4l2 fake(o);
  std::string e = ErrorOf([&] { V4l2Camera cam(Driver("Y16"), fake.Borrow()); });
  EXPECT_TRUE(Has(e, "Fake Boson 320") && Has(e, "V4L2_CAP_VIDEO_CAPTURE")) << e;
  o.device_caps = V4L2_CAP_VIDEO_CAPTURE | V4L2_CAP_READWRITE;
  FakeV4l2 read_only(o);
  e = ErrorOf([&] { V4l2Camera cam(Driver("Y16"), read_only.Borrow()); });
  EXPECT_TRUE(Has(e, "V4L2_CAP_STREAMING")) << e;
}

TEST(V4l2Camera, BadOptionsAreNamed) {
  const auto why = [](const V4l2CameraOptions& o) {
    std::string w;
    EXPECT_FALSE(o.IsValid(&w));
    return w;
  };
  auto o = Driver("Y16");
  o.pixel_format = "RGB3";
  EXPECT_TRUE(Has(why(o), "RGB3"));
  o = Driver("Y16");
  o.buffers = 3;
  EXPECT_TRUE(Has(why(o), "buffers"));
  o = Driver("Y16");
  o.width = 0;
  EXPECT_TRUE(Has(why(o), "width"));
  o = Driver("Y16", -5);
  EXPECT_TRUE(Has(why(o), "frame_rate_hz"));
  o = Driver("Y16");
  o.device.clear();
  EXPECT_TRUE(Has(why(o), "device"));
  o = Driver("Y16");
  o.buffers = 2;
  FakeV4l2 fake(Fake(V4L2_PIX_FMT_Y16));
  const std::string e = ErrorOf([&] { V4l2Camera cam(o, fake.Borrow()); });
  EXPECT_TRUE(Has(e, kDevice) && Has(e, "buffers")) << e;
}

TEST(V4l2Camera, AMissingDeviceNodeIsNamed) {
  const std::string e = ErrorOf([] { LinuxV4l2Io io("/dev/video-none"); });
  EXPECT_TRUE(Has(e, "/dev/video-none") && Has(e, "No such file")) << e;
  auto o = Driver("Y16");
  o.device = "/dev/video-none";
  EXPECT_TRUE(Has(ErrorOf([&] { V4l2Camera cam(o); }), "/dev/video-none"));
}

// The fake's own state machine, on raw ioctls, as the kernel's vb2 answers them.
TEST(FakeV4l2, AnswersAsTheKernelsStateMachineDoes) {
  auto o = Fake(V4L2_PIX_FMT_GREY);
  o.frame = [](int64_t k) { return Generated(k, CV_8UC1, 80, 60); };
  FakeV4l2 fake(o);
  v4l2_format f{};
  f.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  f.fmt.pix.width = 100, f.fmt.pix.height = 70, f.fmt.pix.pixelformat = V4L2_PIX_FMT_SRGGB8;
  ASSERT_EQ(fake.Ioctl(VIDIOC_S_FMT, &f), 0);  // the nearest: the only fourcc, 80x60
  EXPECT_EQ(f.fmt.pix.pixelformat, V4L2_PIX_FMT_GREY);
  EXPECT_EQ(f.fmt.pix.width, 80u);
  v4l2_requestbuffers req{};
  req.count = 64, req.type = V4L2_BUF_TYPE_VIDEO_CAPTURE, req.memory = V4L2_MEMORY_MMAP;
  ASSERT_EQ(fake.Ioctl(VIDIOC_REQBUFS, &req), 0);
  EXPECT_EQ(req.count, 32u);  // clamped
  EXPECT_EQ(fake.Ioctl(VIDIOC_S_FMT, &f), -1);
  EXPECT_EQ(errno, EBUSY);
  v4l2_buffer b{};
  b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE, b.memory = V4L2_MEMORY_MMAP, b.index = 32;
  EXPECT_EQ(fake.Ioctl(VIDIOC_QBUF, &b), -1);
  EXPECT_EQ(errno, EINVAL);
  b.index = 0;
  ASSERT_EQ(fake.Ioctl(VIDIOC_QUERYBUF, &b), 0);
  void* m = fake.Mmap(b.length, off_t(b.m.offset));
  ASSERT_NE(m, MAP_FAILED);
  EXPECT_EQ(fake.Mmap(b.length, off_t(b.m.offset) + 1), MAP_FAILED);
  ASSERT_EQ(fake.Ioctl(VIDIOC_QBUF, &b), 0);
  EXPECT_EQ(fake.Ioctl(VIDIOC_QBUF, &b), -1);  // already queued
  EXPECT_EQ(errno, EINVAL);
  EXPECT_EQ(fake.Ioctl(VIDIOC_DQBUF, &b), -1);  // not streaming
  EXPECT_EQ(errno, EINVAL);
  int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  ASSERT_EQ(fake.Ioctl(VIDIOC_STREAMON, &type), 0);
  EXPECT_EQ(fake.Ioctl(VIDIOC_DQBUF, &b), -1);  // no frame yet
  EXPECT_EQ(errno, EAGAIN);
  EXPECT_EQ(fake.Ioctl(VIDIOC_REQBUFS, &req), -1);
  EXPECT_EQ(errno, EBUSY);
  EXPECT_EQ(fake.Poll(100), 1);  // virtual time: the first frame 5 ms on
  ASSERT_EQ(fake.Ioctl(VIDIOC_DQBUF, &b), 0);
  EXPECT_EQ(b.sequence, 0u);
  EXPECT_TRUE(b.flags & V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC);
  EXPECT_EQ(b.bytesused, 80u * 60u);
  EXPECT_EQ(0, std::memcmp(m, Generated(0, CV_8UC1, 80, 60).data, 80 * 60)) << "wrong frame";
  ASSERT_EQ(fake.Ioctl(VIDIOC_QBUF, &b), 0);
  ASSERT_EQ(fake.Ioctl(VIDIOC_STREAMOFF, &type), 0);
  ASSERT_EQ(fake.Ioctl(VIDIOC_QBUF, &b), 0);  // STREAMOFF dequeued it
  req.count = 0;
  EXPECT_EQ(fake.Ioctl(VIDIOC_REQBUFS, &req), -1);  // still mapped
  EXPECT_EQ(errno, EBUSY);
  fake.Munmap(m, b.length);
  ASSERT_EQ(fake.Ioctl(VIDIOC_REQBUFS, &req), 0);
  EXPECT_EQ(fake.allocated(), 0);
  fake.Unplug();
  v4l2_capability cap{};
  EXPECT_EQ(fake.Ioctl(VIDIOC_QUERYCAP, &cap), -1);
  EXPECT_EQ(errno, ENODEV);
}

}  // namespace
}  // namespace panoptes::hw
