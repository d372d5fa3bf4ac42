// The Aravis camera driver against Aravis's own GigE Vision fake camera on loopback (GVCP control,
// GVSP stream over UDP on lo): every frame bit-identical to the generated frame of its GVSP block
// id, Mono8 and Mono16, exposure and gain read back, device and host stamps; GVSP packets dropped
// at the camera and frames dropped by a starved stream counted and never returned; bad options
// named. Aravis's fake camera starts its 16-bit GVSP block ids at 65401: the reads below cross
// the wrap 65535 -> 1, and GvFakeCamera::FrameIndex maps an id back to the generator's index.
#include "hw/camera/aravis_camera.h"

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "core/common/error.h"
#include "hw/emulators/gv_fake_camera.h"

namespace panoptes::hw {
namespace {

constexpr int kWidth = 160, kHeight = 120;  // 14 (Mono8) or 28 (Mono16) GVSP payload packets of 1400 bytes

// Frame k: a gradient moving with k, and k itself in the first 8 bytes.
cv::Mat Generated(int64_t k, int type) {
  cv::Mat m(kHeight, kWidth, type);
  for (int y = 0; y < kHeight; ++y)
    for (int x = 0; x < kWidth; ++x) {
      const uint32_t v = uint32_t(x * 3 + y * 5 + k * 7);
      if (type == CV_8UC1) m.at<uint8_t>(y, x) = uint8_t(v);
      else m.at<uint16_t>(y, x) = uint16_t(v * 263u + uint32_t(k));
    }
  for (int b = 0; b < 8; ++b) m.data[b] = uint8_t(uint64_t(k) >> (8 * b));
  return m;
}

GvFakeCameraOptions Fake(int type, double loss = 0) {
  GvFakeCameraOptions o;
  o.frame = [type](int64_t k, int64_t) { return Generated(k, type); };
  o.gvsp_lost_packet_ratio = loss;
  o.loss_seed = 7;
  return o;
}

AravisCameraOptions Driver(const GvFakeCamera& fake, const std::string& format = "Mono8") {
  AravisCameraOptions o;
  o.id = fake.address();  // by IP: no broadcast discovery on the host's other interfaces
  o.pixel_format = format;
  o.frame_rate_hz = 100;
  o.timeout = std::chrono::milliseconds(1000);
  return o;
}

int64_t RealtimeNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch()).count();
}

bool Identical(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() && cv::countNonZero(a.reshape(1) != b.reshape(1)) == 0;
}

// The frame the fake camera generated for this frame's block id, bit for bit.
void ExpectGenerated(const GvFakeCamera& fake, const rig::ImageFrame& f, int type) {
  const int64_t k = fake.FrameIndex(uint64_t(f.meta.frame_counter));
  ASSERT_GE(k, 0) << "frame id " << f.meta.frame_counter;
  EXPECT_TRUE(Identical(f.image, Generated(k, type))) << "frame id " << f.meta.frame_counter << ", index " << k;
}

// `n` frames, each checked against its generated frame; stamps increasing and near the host clock.
// `generated`, when given, gets each frame's index among those the fake camera generated.
void ReadAndCheck(const GvFakeCamera& fake, AravisCamera& cam, int type, int n, std::vector<int64_t>* generated = nullptr) {
  int64_t last_device = -1;
  for (int i = 0; i < n; ++i) {
    const auto f = cam.Next();
    ASSERT_TRUE(f) << i;
    ExpectGenerated(fake, *f, type);
    if (generated) generated->push_back(fake.FrameIndex(uint64_t(f->meta.frame_counter)));
    EXPECT_GT(f->meta.device_t_ns, last_device);
    last_device = f->meta.device_t_ns;
    EXPECT_LT(std::abs(f->meta.host_t_ns - RealtimeNs()), 1'000'000'000);
    EXPECT_EQ(f->t_ns, f->meta.host_t_ns);
    EXPECT_EQ(f->sensor, "cam0");
  }
}

class AravisFormats : public ::testing::TestWithParam<const char*> {};

TEST_P(AravisFormats, FramesAreBitIdenticalWithSettingsReadBack) {
  const std::string format = GetParam();
  const int type = format == "Mono8" ? CV_8UC1 : CV_16UC1;
  GvFakeCamera fake(Fake(type));
  AravisCameraOptions o = Driver(fake, format);
  o.exposure_us = 4321;
  o.gain_db = 3;
  o.frame_rate_hz = 250;
  AravisCamera cam(o);
  EXPECT_EQ(cam.width(), kWidth);
  EXPECT_EQ(cam.height(), kHeight);
  EXPECT_NEAR(cam.exposure_us(), 4321, 1.0);  // ExposureTimeAbs: a register of whole µs
  EXPECT_EQ(cam.gain_db(), 3);                // GainRaw (the fake has no Gain in dB): increment 1
  EXPECT_NEAR(cam.frame_rate_hz(), 250, 1e-9);
  cam.Start();
  std::vector<int64_t> generated;
  ReadAndCheck(fake, cam, type, 1, &generated);
  const int64_t dropped_before_first = cam.stats().Incomplete();  // no frame id to count them against
  ReadAndCheck(fake, cam, type, 149, &generated);  // ids 65401.. 65535, 1.. 15
  const auto f = cam.Next();
  ASSERT_TRUE(f);
  generated.push_back(fake.FrameIndex(uint64_t(f->meta.frame_counter)));
  // The frames generated between the first and the last delivered that were not delivered: none
  // on an idle host; at 250 fps on a loaded one (a sanitizer build beside other tests) the stream
  // can miss packets or have no buffer free. Each is counted once: dropped incomplete (its buffer
  // came back with a bad status) or lost (no buffer at all, a gap in the block ids).
  int64_t not_delivered = 0;
  for (size_t i = 1; i < generated.size(); ++i) not_delivered += generated[i] - generated[i - 1] - 1;
  EXPECT_EQ(f->meta.exposure_us, cam.exposure_us());
  EXPECT_EQ(f->meta.gain_db, 3);
  cam.Stop();
  const auto s = cam.stats();
  EXPECT_LT(f->meta.frame_counter, 65401);  // wrapped
  EXPECT_EQ(s.frames, 151);
  EXPECT_EQ(s.lost + s.Incomplete() - dropped_before_first, not_delivered);  // across the wrap too
  for (const auto& [status, count] : s.incomplete)  // a stream that fell behind: never a good frame refused
    EXPECT_TRUE(status == "missing_packets" || status == "timeout") << count << " buffers " << status;
  EXPECT_GE(s.stream_completed, 151);
  EXPECT_EQ(fake.fill_errors(), 0);
  std::printf("%s: %lld frames not delivered (%lld lost, %lld incomplete), %lld packets missed\n", format.c_str(),
              (long long)not_delivered, (long long)s.lost, (long long)s.Incomplete(), (long long)s.gv_missing_packets);
}

INSTANTIATE_TEST_SUITE_P(Aravis, AravisFormats, ::testing::Values("Mono8", "Mono16"));

TEST(AravisCamera, SoftwareTriggerGivesOneFramePerTrigger) {
  GvFakeCamera fake(Fake(CV_8UC1));
  AravisCameraOptions o = Driver(fake);
  o.trigger_software = true;
  AravisCamera cam(o);
  cam.Start();
  EXPECT_FALSE(cam.Next(std::chrono::milliseconds(150)));  // no trigger, no frame
  for (int i = 0; i < 5; ++i) {
    cam.SoftwareTrigger();
    const auto f = cam.Next();
    ASSERT_TRUE(f) << i;
    EXPECT_EQ(fake.FrameIndex(uint64_t(f->meta.frame_counter)), i);
    ExpectGenerated(fake, *f, CV_8UC1);
  }
  EXPECT_FALSE(cam.Next(std::chrono::milliseconds(100)));
  EXPECT_EQ(cam.stats().timeouts, 2);
  EXPECT_EQ(fake.frames_sent(), 5);
}

// GVSP packets dropped at the camera (5 %: about half the 16-packet Mono8 frames lose one). The
// fake camera ignores GVCP PACKETRESEND: without resend a holed frame closes as missing_packets
// when the next starts; with it, after the stream's 100 ms frame retention, as timeout.
class AravisPacketLoss : public ::testing::TestWithParam<bool> {};

TEST_P(AravisPacketLoss, HoledFramesAreCountedNeverReturned) {
  GvFakeCamera fake(Fake(CV_8UC1, 0.05));
  AravisCameraOptions o = Driver(fake);
  o.gv_packet_resend = GetParam();
  AravisCamera cam(o);
  cam.Start();
  int good = 0;
  for (int i = 0; i < 40 && good < 15; ++i) {
    const auto f = cam.Next(std::chrono::milliseconds(500));
    if (!f) continue;
    ++good;
    ExpectGenerated(fake, *f, CV_8UC1);
  }
  cam.Stop();
  const auto s = cam.stats();
  EXPECT_GE(good, 5);
  EXPECT_EQ(s.frames, good);
  EXPECT_GT(s.Incomplete(), 0);
  EXPECT_GT(s.incomplete.count(GetParam() ? "timeout" : "missing_packets"), 0u);
  EXPECT_GT(s.gv_missing_packets, 0);
  if (GetParam()) EXPECT_GT(s.gv_resend_requests, 0);
  EXPECT_EQ(s.stream_failures, s.Incomplete() - int64_t(s.incomplete.count("aborted") ? s.incomplete.at("aborted") : 0));
}

INSTANTIATE_TEST_SUITE_P(Aravis, AravisPacketLoss, ::testing::Values(false, true));

// A stream starved of buffers (2, none handed back for 300 ms at 200 Hz) drops whole frames:
// they show as gaps in the block ids, counted as lost. A frame whose leader came while no buffer
// was free but whose later packets found one closes incomplete: counted there, not as lost.
TEST(AravisCamera, UnderrunsShowAsLostFrames) {
  GvFakeCamera fake(Fake(CV_8UC1));
  AravisCameraOptions o = Driver(fake);
  o.buffers = 2;
  o.frame_rate_hz = 200;
  AravisCamera cam(o);
  cam.Start();
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  for (int i = 0; i < 6; ++i) {
    const auto f = cam.Next();
    ASSERT_TRUE(f) << i;
    ExpectGenerated(fake, *f, CV_8UC1);
  }
  const auto s = cam.stats();
  EXPECT_GT(s.stream_underruns, 10);
  EXPECT_GT(s.lost, 10);
  EXPECT_LE(s.lost, s.stream_underruns);
  EXPECT_EQ(s.frames, 6);
}

TEST(AravisCamera, BadOptionsAreNamedOnOneLine) {
  GvFakeCamera fake(Fake(CV_8UC1));
  const auto expect_error = [](const AravisCameraOptions& o, const std::string& needle) {
    try {
      AravisCamera cam(o);
      ADD_FAILURE() << needle;
    } catch (const InputError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find(needle), std::string::npos) << what;
      EXPECT_EQ(what.find('\n'), std::string::npos) << what;
    }
  };
  AravisCameraOptions o = Driver(fake, "RGB8");
  expect_error(o, "127.0.0.1: pixel format 'RGB8' not supported");
  o = Driver(fake);
  o.id = "127.0.0.3";  // no camera there (the lookup stays on lo)
  expect_error(o, "127.0.0.3: cannot open");
  o = Driver(fake);
  o.id.clear();
  expect_error(o, "no camera id");
}

TEST(AravisCamera, TheFakeCameraStaysOnLoopback) {
  for (const char* address : {"192.0.2.2", "10.0.0.1", "lo", "", "127.0.0.256"}) {
    GvFakeCameraOptions o = Fake(CV_8UC1);
    o.address = address;
    EXPECT_THROW(GvFakeCamera{o}, InputError) << address;
  }
  GvFakeCameraOptions o = Fake(CV_8UC1);
  o.gvsp_lost_packet_ratio = 1.5;
  EXPECT_THROW(GvFakeCamera{o}, InputError);
}

// GigE Vision cameras listen on UDP 3956, one per address; Aravis's fake binds the address of
// the interface that holds it, and a stock `lo` holds 127.0.0.1 only. A second camera on
// 127.0.0.2 therefore runs only where 127.0.0.2 was added to lo (a network namespace); both
// then stream side by side to one process.
TEST(AravisCamera, ASecondCameraNeedsItsOwnLoopbackAddress) {
  GvFakeCamera first(Fake(CV_8UC1));
  EXPECT_THROW(GvFakeCamera{Fake(CV_8UC1)}, InputError);  // 127.0.0.1:3956 taken
  GvFakeCameraOptions o2 = Fake(CV_16UC1);
  o2.address = "127.0.0.2";
  o2.serial = "GV02";
  std::unique_ptr<GvFakeCamera> second;
  try {
    second = std::make_unique<GvFakeCamera>(o2);
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no network interface holds"), std::string::npos) << e.what();
    // The ctest hw_two_cameras_netns runs this test in a network namespace where lo holds
    // 127.0.0.2 too, and requires the two cameras there.
    if (std::getenv("PANOPTES_REQUIRE_SECOND_LOOPBACK")) FAIL() << "127.0.0.2 is not on lo: " << e.what();
    GTEST_SKIP() << "127.0.0.2 is not on lo here (hw_two_cameras_netns runs it where it is): " << e.what();
  }
  AravisCamera a(Driver(first)), b(Driver(*second, "Mono16"));
  a.Start();
  b.Start();
  ReadAndCheck(first, a, CV_8UC1, 5);
  ReadAndCheck(*second, b, CV_16UC1, 5);
}

}  // namespace
}  // namespace panoptes::hw
