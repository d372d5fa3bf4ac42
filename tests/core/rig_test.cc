// Core rig and measurement types: band names, sensor look-up, the ns clock.
#include "core/rig/rig.h"

#include <gtest/gtest.h>

#include "core/common/error.h"
#include "core/rig/measurements.h"

namespace panoptes::rig {
namespace {

TEST(Rig, BandNamesRoundTripAndBadNamesNameTheSource) {
  for (Band b : {Band::kVis, Band::kSwir, Band::kLwir}) EXPECT_EQ(BandFromName(BandName(b), "test"), b);
  try {
    BandFromName("mwir", "cam.yaml: band");
    ADD_FAILURE() << "mwir accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), "cam.yaml: band: band 'mwir' is not one of vis, swir, lwir");
  }
}

TEST(Rig, FindsSensorsByNameAndKind) {
  Rig r;
  Sensor cam0, imu0, cam1;
  cam0.name = "cam0";
  cam0.band = Band::kVis;
  cam0.intrinsics = camera::CameraModel::FromPinhole(640, 480, 500, 500, 320, 240);
  imu0.name = "imu0";
  imu0.kind = SensorKind::kImu;
  imu0.time_offset_ns = 1500;
  cam1.name = "cam1";
  cam1.band = Band::kLwir;
  r.sensors = {cam0, imu0, cam1};
  ASSERT_NE(r.Find("imu0"), nullptr);
  EXPECT_EQ(r.Find("imu0")->time_offset_ns, 1500);
  EXPECT_EQ(r.Find("lidar0"), nullptr);
  EXPECT_THROW(r.Get("lidar0", "rig.yaml"), InputError);
  const auto cams = r.Cameras();
  ASSERT_EQ(cams.size(), 2u);
  EXPECT_EQ(cams[1]->name, "cam1");
}

// int64 ns holds the EuRoC epoch timestamps (1.4e18 ns) exactly, which double seconds cannot.
TEST(Rig, NanosecondClock) {
  EXPECT_EQ(SecondsToNs(1.5), 1'500'000'000);
  EXPECT_EQ(SecondsToNs(-2e-9), -2);
  EXPECT_DOUBLE_EQ(NsToSeconds(2'500'000'000), 2.5);
  const int64_t euroc = 1403636579758555393LL;
  EXPECT_NE(int64_t(double(euroc)), euroc);  // why the measurement types carry t_ns
}

}  // namespace
}  // namespace panoptes::rig
