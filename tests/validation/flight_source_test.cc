// The simulator as a measurement stream (validation::FlightSource): what it streams is what the
// dataset it writes reads back as through io::DatasetSource — the same sensors in the same
// rig-time order, frames bit for bit, IMU samples and lidar returns to the files' precision —
// and the one ROI path (pano::RoiPipeline) gives the same ROI, bit for bit, on the live
// simulator's stream and on its recording replayed (pano::ReplayDataset, what `pano` runs).
#include "validation/flight_dataset.h"

#include <filesystem>
#include <map>
#include <memory>

#include <gtest/gtest.h>

#include "core/common/counter_rng.h"
#include "core/io/dataset.h"
#include "core/io/dataset_source.h"
#include "core/pano/replay.h"
#include "sim/imu_simulator.h"
#include "validation/rig_dataset.h"

namespace panoptes::validation {
namespace {

namespace fs = std::filesystem;

// One flight: 1 s of rest, one trigger 0.3 s after take-off, written once for the suite.
class FlightSourceTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    scenario_ = new Scenario(DefaultScenario(DefaultScenesDir(), /*quick=*/true));
    imu_ = new sim::ImuModel(sim::ImuPreset("mpu9150", StreamSeed(scenario_->seed, "imu/device")));
    o_.dir = (fs::temp_directory_path() / ("panoptes_flight_source_" + std::to_string(::getpid()))).string();
    fs::remove_all(o_.dir);
    o_.ground_s = 1, o_.flight_s = 0.2, o_.camera_rate_hz = 5, o_.trigger_delay_s = 0.3;
    SimulateFlightDataset(*scenario_, *imu_, o_);
  }
  static void TearDownTestSuite() {
    fs::remove_all(o_.dir);
    delete scenario_;
    delete imu_;
  }
  static Scenario* scenario_;
  static sim::ImuModel* imu_;
  static FlightDatasetOptions o_;
};
Scenario* FlightSourceTest::scenario_ = nullptr;
sim::ImuModel* FlightSourceTest::imu_ = nullptr;
FlightDatasetOptions FlightSourceTest::o_;

TEST_F(FlightSourceTest, StreamsWhatItsDatasetReadsBackAs) {
  const Scenario& scenario = *scenario_;
  const sim::ImuModel& imu = *imu_;
  const FlightDatasetOptions& o = o_;
  io::DatasetReader reader(o.dir);
  io::DatasetSource recorded(reader, "flight", nullptr);
  FlightSource simulated(scenario, imu, o);
  std::map<std::string, int> counts;
  int64_t last = 0;
  for (;;) {
    auto a = simulated.Next(), b = recorded.Next();
    ASSERT_EQ(bool(a), bool(b));
    if (!a) break;
    ASSERT_EQ(a->sensor, b->sensor) << "at " << a->stamp.rig_ns;
    ASSERT_EQ(a->stamp.rig_ns, b->stamp.rig_ns) << a->sensor;
    ASSERT_GE(a->stamp.rig_ns, last);
    last = a->stamp.rig_ns;
    ++counts[a->sensor];
    if (const auto* f = std::get_if<rig::ImageFrame>(&a->data)) {
      const auto& g = std::get<rig::ImageFrame>(b->data);
      ASSERT_EQ(f->image.size(), g.image.size());
      ASSERT_EQ(f->image.type(), g.image.type());
      ASSERT_EQ(cv::norm(f->image, g.image, cv::NORM_INF), 0) << f->sensor;
    } else if (const auto* s = std::get_if<rig::ImuSample>(&a->data)) {
      const auto& r = std::get<rig::ImuSample>(b->data);
      ASSERT_LT((s->gyro - r.gyro).norm(), 1e-12 + 1e-9 * s->gyro.norm());
      ASSERT_LT((s->accel - r.accel).norm(), 1e-12 + 1e-9 * s->accel.norm());
    } else if (const auto* l = std::get_if<rig::LidarScan>(&a->data)) {
      const auto& r = std::get<rig::LidarScan>(b->data);
      ASSERT_EQ(l->points.size(), r.points.size());
      for (size_t i = 0; i < l->points.size(); ++i) {
        ASSERT_EQ(l->points[i].xyz, r.points[i].xyz);
        ASSERT_EQ(l->points[i].t_ns, r.points[i].t_ns);
      }
    }
  }
  EXPECT_EQ(counts["lidar0"], 1);
  EXPECT_EQ(counts["cam0_vis"], 1);
  EXPECT_EQ(counts["range0"], 4);  // 10 Hz from take-off (1.0 s) to 50 ms past the trigger (1.3 s)
  EXPECT_GT(counts["imu0"], 300);  // 2 s at 200 Hz
  EXPECT_EQ(simulated.frames(), simulated.cameras().size());
}

TEST_F(FlightSourceTest, TheRoiPathGivesTheSameFramesLiveAndReplayed) {
  const rig::Rig rig = scenario_->TruthRig();
  pano::ReplayOptions replay;
  pano::RoiPipelineOptions& p = replay.pipeline;
  p.roi.width = 256, p.roi.height = 192, p.roi.look_az_deg = 22;
  for (const auto range : {pano::RangeSource::kLidar, pano::RangeSource::kRangefinder}) {
    p.range = range;
    std::vector<pano::RoiFrame> replayed, live;
    pano::ReplayDataset(io::DatasetReader(o_.dir), rig, replay, [&](pano::RoiFrame&& f) { replayed.push_back(std::move(f)); });
    pano::RoiPipelineOptions lp = p;  // what ReplayDataset takes from the dataset's files
    lp.gravity_mps2 = imu_->gravity;
    lp.imu_rate_hz = ImuSensorYaml(*scenario_, *imu_).rate_hz;
    lp.lidar_rate_hz = o_.lidar.rotation_hz;
    pano::RoiPipeline pipeline(rig, scenario_->rig.reference, lp);
    FlightSource source(*scenario_, *imu_, o_);
    while (auto m = source.Next())
      for (auto& f : pipeline.Feed(*m)) live.push_back(std::move(f));
    for (auto& f : pipeline.Finish()) live.push_back(std::move(f));
    ASSERT_EQ(live.size(), 1u) << pano::RangeSourceName(range);
    ASSERT_EQ(replayed.size(), 1u);
    EXPECT_EQ(live[0].t_ns, replayed[0].t_ns);
    EXPECT_EQ(cv::norm(live[0].fused, replayed[0].fused, cv::NORM_INF), 0) << pano::RangeSourceName(range);
    ASSERT_EQ(live[0].layers.size(), replayed[0].layers.size());
    for (size_t l = 0; l < live[0].layers.size(); ++l)
      EXPECT_EQ(cv::norm(live[0].layers[l].image, replayed[0].layers[l].image, cv::NORM_INF), 0) << live[0].layers[l].name;
    auto a = live[0].info, b = replayed[0].info;
    a.erase("seconds"), b.erase("seconds");
    EXPECT_EQ(a, b);
    if (range == pano::RangeSource::kLidar) {  // the revolution was deskewed, every point of it
      EXPECT_GT(a["range_points"].get<int>(), 1000);
      EXPECT_EQ(a["lidar_points_deskewed"], a["range_points"]);
    }
  }
}

// A live view (the visible layers blended straight from the frames, the LWIR layer for the
// fusion alone, the registration estimate on the worker thread) shows the frame `pano` renders
// with every layer and the estimate on the frame, bit for bit, and its monitor holds the same
// estimates.
TEST_F(FlightSourceTest, TheLiveViewAndItsBackgroundEstimateAreTheFramesOwn) {
  const rig::Rig rig = scenario_->TruthRig();
  pano::RoiPipelineOptions p;
  p.roi.width = 256, p.roi.height = 192, p.roi.look_az_deg = 22;
  p.gravity_mps2 = imu_->gravity, p.imu_rate_hz = ImuSensorYaml(*scenario_, *imu_).rate_hz, p.lidar_rate_hz = o_.lidar.rotation_hz;
  struct Run {
    std::unique_ptr<pano::RoiPipeline> pipeline;
    std::vector<pano::RoiFrame> frames;
  };
  auto run = [&](bool live) {
    pano::RoiPipelineOptions o = p;
    o.keep_layers = !live, o.registration_in_background = live, o.newest_only = live;
    Run r{std::make_unique<pano::RoiPipeline>(rig, scenario_->rig.reference, o), {}};
    FlightSource source(*scenario_, *imu_, o_);
    while (auto m = source.Next())
      for (auto& f : r.pipeline->Feed(*m)) r.frames.push_back(std::move(f));
    for (auto& f : r.pipeline->Finish()) r.frames.push_back(std::move(f));
    return r;
  };
  const Run on_frame = run(false), beside = run(true);
  ASSERT_EQ(on_frame.frames.size(), 1u);
  ASSERT_EQ(beside.frames.size(), 1u);
  EXPECT_EQ(cv::norm(beside.frames[0].fused, on_frame.frames[0].fused, cv::NORM_INF), 0);
  EXPECT_EQ(on_frame.pipeline->registration_estimates(), 1);
  EXPECT_EQ(beside.pipeline->registration_estimates(), 1);
  EXPECT_GT(on_frame.frames[0].info["image_registration"].size(), 0u);
  EXPECT_EQ(beside.pipeline->monitor().ToJson(), on_frame.pipeline->monitor().ToJson());
}

}  // namespace
}  // namespace panoptes::validation
