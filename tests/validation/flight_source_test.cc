// The simulator as a measurement stream (validation::FlightSource): what it streams is what the
// dataset it writes reads back as through io::DatasetSource — the same sensors in the same
// rig-time order, frames bit for bit, IMU samples and lidar returns to the files' precision.
#include "validation/flight_dataset.h"

#include <filesystem>
#include <map>

#include <gtest/gtest.h>

#include "core/common/counter_rng.h"
#include "core/io/dataset.h"
#include "core/io/dataset_source.h"
#include "sim/imu_simulator.h"

namespace panoptes::validation {
namespace {

namespace fs = std::filesystem;

TEST(FlightSource, StreamsWhatItsDatasetReadsBackAs) {
  auto scenario = DefaultScenario(DefaultScenesDir(), /*quick=*/true);
  const sim::ImuModel imu = sim::ImuPreset("mpu9150", StreamSeed(scenario.seed, "imu/device"));
  FlightDatasetOptions o;
  o.dir = (fs::temp_directory_path() / ("panoptes_flight_source_" + std::to_string(::getpid()))).string();
  fs::remove_all(o.dir);
  o.ground_s = 1, o.flight_s = 0.2, o.camera_rate_hz = 5;
  SimulateFlightDataset(scenario, imu, o);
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
  EXPECT_GT(counts["imu0"], 200);  // 1.7 s at 200 Hz
  EXPECT_EQ(simulated.frames(), simulated.cameras().size());
  fs::remove_all(o.dir);
}

}  // namespace
}  // namespace panoptes::validation
