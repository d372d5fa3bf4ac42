// Numeric-column records (IMU recordings, Allan input): mutation fuzzing.
#include <cmath>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "core/common/error.h"
#include "core/io/columns.h"
#include "tests/common/fuzz.h"

namespace panoptes::io {
namespace {

// An accepted record is a rectangular table of numbers.
TEST(NumericColumns, FuzzedRecordsAreRectangularOrFailCleanly) {
  std::ostringstream base;
  base << "# t wx wy wz\n";
  for (int i = 0; i < 40; ++i) base << 0.005 * i << "," << 0.01 * i << "," << -0.02 * i << "," << 1e-3 * i * i << "\n";
  const int accepted = testing::FuzzParser(base.str(), "rec.csv", 3000, 12, [](const std::string& path) {
    const auto rows = ReadNumericColumns(path);
    ASSERT_FALSE(rows.empty()) << path;
    for (const auto& r : rows) EXPECT_EQ(r.size(), rows[0].size()) << path;
  });
  EXPECT_GT(accepted, 0);
}

}  // namespace
}  // namespace panoptes::io

namespace panoptes::io {
namespace {

std::string WriteTemp(const std::string& name, const std::string& text) {
  const std::string path = ::testing::TempDir() + name;
  std::ofstream(path) << text;
  return path;
}

// EuRoC imu0/data.csv at 200 Hz, integer nanosecond timestamps near 1.4e18 (beyond double's
// integer precision, so the intervals must come from integer arithmetic).
std::string EurocRecord(bool header, int rows = 50, long gap_at = -1) {
  std::ostringstream os;
  if (header)
    os << "#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],a_RS_S_x [m s^-2],"
          "a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]\n";
  long long t = 1403636579758555392LL;
  for (int i = 0; i < rows; ++i, t += 5000000LL) {
    if (i == gap_at) t += 5000000LL;
    os << t << "," << 0.001 * i << "," << -0.002 * i << "," << 0.5 << "," << 9.8 << ",0.1,0.2\n";
  }
  return os.str();
}

TEST(UniformSeries, EurocHeaderGivesNanoseconds) {
  UniformSeriesOptions o;
  o.value_column = 1;
  const auto s = ReadUniformSeries(WriteTemp("euroc.csv", EurocRecord(true)), o);
  EXPECT_TRUE(s.time_unit_from_header);
  EXPECT_EQ(s.time_unit, TimeUnit::kNanoseconds);
  EXPECT_DOUBLE_EQ(s.tau0_s, 5e-3);
  ASSERT_EQ(s.values.size(), 50u);
  for (size_t i = 0; i < s.values.size(); ++i) EXPECT_DOUBLE_EQ(s.values[i], 0.001 * double(i));
  EXPECT_EQ(s.columns, 7);
}

TEST(UniformSeries, NanosecondsWithoutHeaderAreRefusedUnlessTheUnitIsGiven) {
  const auto path = WriteTemp("noheader.csv", EurocRecord(false));
  UniformSeriesOptions o;
  o.value_column = 2;
  try {
    ReadUniformSeries(path, o);
    ADD_FAILURE() << "nanoseconds read as seconds were accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("--time-unit"), std::string::npos) << e.what();
  }
  o.has_time_unit = true;
  o.time_unit = TimeUnit::kNanoseconds;
  const auto s = ReadUniformSeries(path, o);
  EXPECT_DOUBLE_EQ(s.tau0_s, 5e-3);
  EXPECT_DOUBLE_EQ(s.values[3], -0.006);
}

TEST(UniformSeries, AgreesWithTheFullTableReader) {
  std::ostringstream os;
  os << "# t y\n";
  for (int i = 0; i < 100; ++i) os << 0.01 * i << " " << std::sin(0.3 * i) << " " << i << "\n";
  const auto path = WriteTemp("plain.txt", os.str());
  const auto rows = ReadNumericColumns(path);
  UniformSeriesOptions o;
  o.value_column = 1;
  const auto s = ReadUniformSeries(path, o);
  ASSERT_EQ(s.values.size(), rows.size());
  for (size_t i = 0; i < rows.size(); ++i) EXPECT_EQ(s.values[i], rows[i][1]);
  EXPECT_NEAR(s.tau0_s, 0.01, 1e-15);
  EXPECT_FALSE(s.time_unit_from_header);
  o.value_column = -1;
  EXPECT_EQ(ReadUniformSeries(path, o).values[7], 7.0);  // the last column
  o.rate_hz = 50;  // timestamps not read
  EXPECT_DOUBLE_EQ(ReadUniformSeries(path, o).tau0_s, 0.02);
}

TEST(UniformSeries, BadRecordsNameTheLine) {
  UniformSeriesOptions o;
  o.value_column = 1;
  auto expect_error = [&](const std::string& text, const std::string& needle) {
    try {
      ReadUniformSeries(WriteTemp("bad.csv", text), o);
      ADD_FAILURE() << "accepted: " << needle;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  expect_error(EurocRecord(true, 50, 20), "bad.csv:22: sample interval");  // a dropped sample
  expect_error("0 1\n0.1 2\n0.1 3\n0.3 4\n", "bad.csv:3: timestamps not strictly increasing");
  expect_error("0 1\n0.1 2 5\n0.2 3\n", "bad.csv:2: has 3 columns");
  expect_error("0 1\n0.1 x\n0.2 3\n", "bad.csv:2: 'x' is not a number");
  expect_error("0 1\n0.1 inf\n0.2 3\n", "bad.csv:2: column 1 is not a finite number");
  expect_error("0 1\n1e7 2\n2e7 3\n", "plausible");
  expect_error("# nothing\n", "holds no numeric rows");
  o.value_column = 5;
  expect_error("0 1\n0.1 2\n0.2 3\n", "column 5 does not exist");
}

TEST(UniformSeries, FuzzedRecordsAreUniformOrFailCleanly) {
  const int accepted = testing::FuzzParser(EurocRecord(true, 40), "imu.csv", 3000, 13, [](const std::string& path) {
    UniformSeriesOptions o;
    o.value_column = 1;
    const auto s = ReadUniformSeries(path, o);
    ASSERT_GE(s.values.size(), 3u) << path;
    EXPECT_GT(s.tau0_s, 0) << path;
    for (double v : s.values) EXPECT_TRUE(std::isfinite(v)) << path;
  });
  EXPECT_GT(accepted, 0);
}

}  // namespace
}  // namespace panoptes::io

namespace panoptes::io {
namespace {

std::string EurocRecordForImu() {
  std::ostringstream os;
  os << "#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],a_RS_S_x [m s^-2],"
        "a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]\n";
  long long t = 1403636579758555393LL;
  for (int i = 0; i < 50; ++i, t += 5000000LL) os << t << "," << 0.001 * i << ",0,0," << 9.8 << ",0.1,0.2\n";
  return os.str();
}

TEST(ImuRecord, ReadsEurocWithExactNanosecondsAndAnEpochOrigin) {
  const auto path = ::testing::TempDir() + "imu_euroc.csv";
  std::ofstream(path) << EurocRecordForImu();
  const auto r = ReadImuRecord(path, ImuRecordOptions{});
  ASSERT_TRUE(r.euroc);
  ASSERT_EQ(r.samples.size(), 50u);
  EXPECT_EQ(r.samples[0].t_ns, 1403636579758555393LL);  // beyond double's integers: kept exact
  EXPECT_EQ(r.samples[1].t_ns - r.samples[0].t_ns, 5000000);
  EXPECT_EQ(r.time_origin_ns, r.samples[0].t_ns);
  const auto t = r.SecondsSinceOrigin();
  EXPECT_DOUBLE_EQ(t[10], 0.05);
  EXPECT_DOUBLE_EQ(r.samples[3].gyro.x(), 0.003);
  EXPECT_DOUBLE_EQ(r.samples[3].accel.x(), 9.8);
}

TEST(ImuRecord, ReadsFourColumnSecondsIntoTheNamedTriad) {
  const auto path = ::testing::TempDir() + "imu_4col.txt";
  std::ofstream(path) << "# t ax ay az\n0 1 2 3\n0.01 1 2 3\n0.02 1 2 4\n";
  ImuRecordOptions o;
  o.triad = ImuTriad::kAccel;
  const auto r = ReadImuRecord(path, o);
  EXPECT_FALSE(r.euroc);
  EXPECT_EQ(r.time_origin_ns, 0);
  EXPECT_EQ(r.samples[2].t_ns, 20000000);
  EXPECT_DOUBLE_EQ(r.samples[2].accel.z(), 4.0);
  EXPECT_EQ(r.samples[2].gyro, Eigen::Vector3d::Zero());
  std::ofstream(path) << "0 1 2\n1 1 2\n2 1 2\n";
  EXPECT_THROW(ReadImuRecord(path, o), InputError);  // 3 columns
  std::ofstream(path) << "0 1 2 3\n100 1 2 3\n200 1 2 3\n";
  EXPECT_THROW(ReadImuRecord(path, o), InputError);  // one sample per 100 s: not an IMU
  o.has_time_unit = true;
  o.time_unit = TimeUnit::kMilliseconds;
  EXPECT_EQ(ReadImuRecord(path, o).samples[2].t_ns, 200000000);
}

TEST(ImuRecord, FuzzedRecordsAreReadOrFailCleanly) {
  const int accepted = testing::FuzzParser(EurocRecordForImu(), "imu.csv", 2000, 17, [](const std::string& path) {
    const auto r = ReadImuRecord(path, ImuRecordOptions{});
    ASSERT_GE(r.samples.size(), 3u) << path;
    for (size_t i = 1; i < r.samples.size(); ++i) EXPECT_GT(r.samples[i].t_ns, r.samples[i - 1].t_ns) << path;
  });
  EXPECT_GT(accepted, 0);
}

}  // namespace
}  // namespace panoptes::io

namespace panoptes::io {
namespace {

TEST(RotationSegments, ReadsRowsAndNamesTheBadOne) {
  const auto path = ::testing::TempDir() + "segments.txt";
  std::ofstream(path) << "# t0 t1 axis sign\n1 4 0 1\n5 8 0 -1\n";
  const auto s = ReadRotationSegments(path, 0, 10);
  ASSERT_EQ(s.size(), 2u);
  EXPECT_EQ(s[1].sign, -1);
  EXPECT_DOUBLE_EQ(s[1].t1_s, 8.0);
  std::ofstream(path) << "1 4 0 1\n5 8 3 -1\n";
  try {
    ReadRotationSegments(path, 0, 10);
    ADD_FAILURE() << "axis 3 accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("segment 2: axis 3"), std::string::npos) << e.what();
  }
  std::ofstream(path) << "1 40 0 1\n";
  EXPECT_THROW(ReadRotationSegments(path, 0, 10), InputError);  // outside the recording
}

TEST(RotationSegments, FuzzedFilesAreReadOrFailCleanly) {
  const int accepted = testing::FuzzParser("# t0 t1 axis sign\n1 4 0 1\n5 8 0 -1\n10 12 1 1\n13 15 1 -1\n", "seg.txt", 1500, 23,
                                           [](const std::string& p) {
                                             const auto s = ReadRotationSegments(p, 0, 100);
                                             for (const auto& x : s) EXPECT_LT(x.t0_s, x.t1_s) << p;
                                           });
  EXPECT_GT(accepted, 0);
}

}  // namespace
}  // namespace panoptes::io

