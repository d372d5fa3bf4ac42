// A recorded sequence as one time-ordered stream (io::DatasetSource, the rig::MeasurementSource
// of a dataset): every measurement once, in rig-time order, the rig file's time offsets applied
// where they enter, frames bit for bit, and the recorded pace when asked.
#include "core/io/dataset_source.h"

#include <chrono>
#include <filesystem>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "core/common/error.h"

namespace panoptes::io {
namespace {

namespace fs = std::filesystem;
constexpr int64_t kT0 = 1'700'000'000'000'000'000;

class DatasetSourceTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = (fs::temp_directory_path() / ("panoptes_source_" + std::to_string(::getpid()))).string();
    fs::remove_all(dir_);
    DatasetDescription d;
    d.reference = "cam0";
    DatasetWriter w(dir_, d);
    w.AddSequence({"flight", SequenceKind::kFlight, ""});
    SensorYaml cam;
    cam.width = cam.height = 16;
    cam.band = "vis";
    w.AddSensor("flight", "cam0", cam);
    cam.band = "lwir";
    w.AddSensor("flight", "cam1", cam);
    SensorYaml imu;
    imu.type = SensorType::kImu;
    w.AddSensor("flight", "imu0", imu);
    SensorYaml lrf;
    lrf.type = SensorType::kRangefinder;
    lrf.range_sigma_m = 1e-3;
    w.AddSensor("flight", "range0", lrf);
    SensorYaml lidar;
    lidar.type = SensorType::kLidar;
    lidar.range_sigma_m = 0.02;
    w.AddSensor("flight", "lidar0", lidar);
    for (int k = 0; k < 10; ++k) {
      cv::Mat a(16, 16, CV_8U), b(16, 16, CV_16U);
      cv::randu(a, 0, 255);
      cv::randu(b, 0, 65535);
      frames0_.push_back(a);
      frames1_.push_back(b);
      w.Write("flight", rig::ImageFrame{kT0 + k * 100'000'000, "cam0", a, {}});
      w.Write("flight", rig::ImageFrame{kT0 + k * 100'000'000 + 3'000'000, "cam1", b, {}});
      rig::LidarScan scan{kT0 + k * 100'000'000 + 50'000, "lidar0", {}};
      for (int i = 0; i < 3; ++i) scan.points.push_back({Eigen::Vector3f(1, 2, float(i)), 7, uint16_t(i), scan.t_ns + i * 1000});
      w.Write("flight", scan);
    }
    std::vector<rig::ImuSample> samples;
    for (int k = 0; k < 200; ++k) samples.push_back({kT0 + k * 5'000'000 + 1, Eigen::Vector3d(0, 0, 1e-3 * k), Eigen::Vector3d(0, 0, 9.8)});
    w.Write("flight", "imu0", samples);
    for (int k = 0; k < 5; ++k) w.Write("flight", rig::RangeReading{kT0 + k * 200'000'000 + 7, "range0", 10.0 + k, k != 2});
    w.Finish();
    rig_.sensors.push_back({"cam1", rig::SensorKind::kCamera});
    rig_.sensors.back().time_offset_ns = 1'000'000;  // cam1's clock runs 1 ms behind the rig's
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string dir_;
  std::vector<cv::Mat> frames0_, frames1_;
  rig::Rig rig_;
};

TEST_F(DatasetSourceTest, EveryMeasurementOnceInRigTimeOrderWithItsOffset) {
  const DatasetReader d(dir_);
  DatasetSource source(d, "flight", &rig_);
  int64_t last = std::numeric_limits<int64_t>::min();
  std::map<std::string, int> count;
  while (auto m = source.Next()) {
    EXPECT_GE(m->stamp.rig_ns, last) << m->sensor;
    last = m->stamp.rig_ns;
    const int k = count[m->sensor]++;
    if (m->sensor == "cam0") {
      const auto& f = std::get<rig::ImageFrame>(m->data);
      EXPECT_EQ(f.t_ns, kT0 + k * 100'000'000);
      EXPECT_EQ(cv::norm(f.image, frames0_[size_t(k)], cv::NORM_INF), 0);
    } else if (m->sensor == "cam1") {
      const auto& f = std::get<rig::ImageFrame>(m->data);
      EXPECT_EQ(f.t_ns, kT0 + k * 100'000'000 + 3'000'000 + 1'000'000);  // the offset, once
      EXPECT_EQ(m->stamp.rig_ns, f.t_ns);
      ASSERT_EQ(f.image.type(), CV_16U);
      EXPECT_EQ(cv::norm(f.image, frames1_[size_t(k)], cv::NORM_INF), 0);
    } else if (m->sensor == "imu0") {
      EXPECT_EQ(std::get<rig::ImuSample>(m->data).t_ns, kT0 + k * 5'000'000 + 1);
    } else if (m->sensor == "range0") {
      EXPECT_EQ(std::get<rig::RangeReading>(m->data).valid, k != 2);
    } else {
      const auto& s = std::get<rig::LidarScan>(m->data);
      ASSERT_EQ(s.points.size(), 3u);
      EXPECT_EQ(s.points[2].t_ns, s.t_ns + 2000);
    }
  }
  EXPECT_EQ(count, (std::map<std::string, int>{{"cam0", 10}, {"cam1", 10}, {"imu0", 200}, {"lidar0", 10}, {"range0", 5}}));
}

TEST_F(DatasetSourceTest, ChosenSensorsAndRecordedPace) {
  const DatasetReader d(dir_);
  DatasetSourceOptions o;
  o.sensors = {"imu0"};
  o.recorded_pace = true;
  o.speed = 20;  // 0.995 s of samples in about 50 ms
  DatasetSource source(d, "flight", nullptr, o);
  const auto t0 = std::chrono::steady_clock::now();
  int n = 0;
  while (auto m = source.Next()) {
    EXPECT_EQ(m->sensor, "imu0");
    ++n;
  }
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(n, 200);
  EXPECT_GE(elapsed, 0.995 / 20);  // never ahead of the recording's pace
  EXPECT_LT(elapsed, 0.995 / 20 + 2.0);
  o.sensors = {"imu9"};
  EXPECT_THROW(DatasetSource(d, "flight", nullptr, o), InputError);
  o.sensors = {};
  o.speed = 0;
  EXPECT_THROW(DatasetSource(d, "flight", nullptr, o), InputError);
  EXPECT_THROW(DatasetSource(d, "nope", nullptr), InputError);
}

}  // namespace
}  // namespace panoptes::io
