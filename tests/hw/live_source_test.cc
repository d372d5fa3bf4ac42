// hw::LiveSource: the devices' streams merged in rig-time order within the reorder window (a
// device whose measurements arrive late still comes in order), the stream's end when every
// device falls silent or on Stop(), and the queue's bound (the oldest frames dropped, counted);
// and the OpenTrack head tracker's datagrams on loopback (only 48 finite bytes from the sender).
#include "hw/live_source.h"

#include <cmath>
#include <cstring>
#include <map>
#include <thread>

#include <gtest/gtest.h>

#include "hw/net/udp_socket.h"
#include "hw/tracker/opentrack.h"

namespace panoptes::hw {
namespace {

using namespace std::chrono_literals;

// `count` measurements 10 ms apart in rig time, each delivered `lag` after its rig time's
// moment on the device's own schedule, then silence.
class FakeDevice : public Device {
 public:
  FakeDevice(std::string sensor, int count, std::chrono::milliseconds lag, bool frames = false)
      : Device(std::move(sensor), 0), count_(count), lag_(lag), frames_(frames) {}
  void Start() override { start_ = std::chrono::steady_clock::now(); }
  std::optional<rig::Measurement> Next(std::chrono::milliseconds timeout) override {
    if (sent_ >= count_) {
      std::this_thread::sleep_for(timeout);
      return std::nullopt;
    }
    std::this_thread::sleep_until(start_ + sent_ * 10ms + lag_);
    rig::Measurement m;
    m.sensor = sensor();
    m.stamp.rig_ns = int64_t(sent_++) * 10'000'000;
    if (frames_) m.data = rig::ImageFrame{m.stamp.rig_ns, sensor(), cv::Mat(2, 2, CV_8U), {}};
    else m.data = rig::ImuSample{m.stamp.rig_ns, {}, {}, false};
    return m;
  }
  void Stop() override {}
  std::string Health() const override { return std::to_string(sent_) + " sent"; }

 private:
  int count_, sent_ = 0;
  std::chrono::milliseconds lag_;
  bool frames_;
  std::chrono::steady_clock::time_point start_;
};

TEST(LiveSource, MergesLateDevicesInRigTimeOrderAndEndsWhenTheyFallSilent) {
  std::vector<std::unique_ptr<Device>> d;
  d.push_back(std::make_unique<FakeDevice>("imu0", 30, 0ms));
  d.push_back(std::make_unique<FakeDevice>("cam0", 30, 40ms, true));  // 40 ms late, inside the 60 ms window
  LiveSourceOptions o;
  o.idle_end = 300ms;
  LiveSource s(std::move(d), o);
  const auto t0 = std::chrono::steady_clock::now();
  int64_t last = INT64_MIN;
  std::map<std::string, int> n;
  while (auto m = s.Next()) {
    EXPECT_GE(m->stamp.rig_ns, last) << m->sensor;
    last = m->stamp.rig_ns;
    ++n[m->sensor];
  }
  const auto took = std::chrono::steady_clock::now() - t0;
  EXPECT_EQ(n["imu0"], 30);
  EXPECT_EQ(n["cam0"], 30);
  EXPECT_EQ(s.dropped(), 0);
  EXPECT_GT(took, 300ms + 340ms);  // the last at 290 + 40 ms, then the idle end
  EXPECT_LT(took, 3000ms);
}

// A consumer slower than its devices is told it is behind (the next measurement already due),
// and one that keeps up is not: measurements 10 ms apart, taken every 40 ms, then at once.
TEST(LiveSource, TellsASlowConsumerItIsBehind) {
  std::vector<std::unique_ptr<Device>> d;
  d.push_back(std::make_unique<FakeDevice>("imu0", 60, 0ms));
  LiveSourceOptions o;
  o.idle_end = 200ms;
  LiveSource s(std::move(d), o);
  int behind_slow = 0, taken = 0;
  for (; taken < 10 && s.Next(); ++taken) {
    std::this_thread::sleep_for(40ms);
    behind_slow += s.Behind();
  }
  EXPECT_GE(behind_slow, 8) << "a consumer 4 times slower than the device";
  // Caught up: the loop ends once the next measurement is not yet past the window.
  while (s.Behind()) {
    ASSERT_TRUE(s.Next());
    ++taken;
  }
  while (s.Next()) ++taken;
  EXPECT_EQ(taken, 60) << "nothing lost by being behind";
}

TEST(LiveSource, StopEndsTheStreamAndTheQueueIsBounded) {
  std::vector<std::unique_ptr<Device>> d;
  d.push_back(std::make_unique<FakeDevice>("cam0", 1000000, 0ms, true));
  d.push_back(std::make_unique<FakeDevice>("imu0", 1000000, 0ms));  // the oldest entry is often the IMU's
  LiveSourceOptions o;
  o.max_queued = 16, o.idle_end = 0ms;
  LiveSource s(std::move(d), o);
  std::this_thread::sleep_for(400ms);  // ~40 frames and ~40 samples while nobody reads
  s.Stop();
  int n = 0;
  while (s.Next()) ++n;
  EXPECT_LE(n, 16 + 2);  // the bound, and one measurement per device in flight at Stop()
  EXPECT_GE(s.dropped(), 40);
  ASSERT_EQ(s.Health().size(), 2u);
  EXPECT_NE(s.Health()[0].find("dropped by the live queue"), std::string::npos) << s.Health()[0];
}

void PutDoubles(uint8_t* p, std::initializer_list<double> v) {
  for (double x : v) {
    uint64_t bits;
    std::memcpy(&bits, &x, 8);
    for (int k = 0; k < 8; ++k) *p++ = uint8_t(bits >> (8 * k));  // little-endian
  }
}

TEST(OpenTrack, TakesOnlyWellFormedPosesFromItsSender) {
  uint8_t pose[48];
  PutDoubles(pose, {1, 2, 3, 12.5, -4.25, 0.5});
  const auto p = DecodeOpenTrack(pose, 48);
  ASSERT_TRUE(p);
  EXPECT_EQ(p->yaw_deg, 12.5);
  EXPECT_EQ(p->pitch_deg, -4.25);
  EXPECT_FALSE(DecodeOpenTrack(pose, 47));
  uint8_t nan[48];
  PutDoubles(nan, {0, 0, 0, std::nan(""), 0, 0});
  EXPECT_FALSE(DecodeOpenTrack(nan, 48));

  OpenTrackOptions o;
  o.port = 0;  // any free port on 127.0.0.1
  OpenTrackListener head(o);
  UdpSocket from_sender("127.0.0.1", 0), foreign("127.0.0.5", 0);  // another loopback address: not the sender
  const in_addr to = ParseIpv4("127.0.0.1", "test");
  EXPECT_FALSE(head.Poll());
  from_sender.SendTo(nan, 48, to, head.port());
  from_sender.SendTo(pose, 40, to, head.port());
  foreign.SendTo(pose, 48, to, head.port());
  from_sender.SendTo(pose, 48, to, head.port());
  std::optional<HeadPose> got;
  for (int k = 0; k < 100 && !got; ++k, std::this_thread::sleep_for(5ms)) got = head.Poll();
  ASSERT_TRUE(got);
  EXPECT_EQ(got->yaw_deg, 12.5);
  EXPECT_EQ(head.poses(), 1);
  EXPECT_EQ(head.foreign(), 3);
}

}  // namespace
}  // namespace panoptes::hw
