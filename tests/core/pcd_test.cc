// PCD scans: a round trip keeps every field exactly (times to the ns), the header is PCL's
// binary layout, and malformed files — wrong fields, truncated bodies, non-finite values,
// random corruption — are refused with the file named, never a crash.
#include "core/io/pcd.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include <gtest/gtest.h>

#include "core/common/error.h"

namespace panoptes::io {
namespace {

namespace fs = std::filesystem;

rig::LidarScan Example() {
  rig::LidarScan s;
  s.t_ns = 1'700'000'000'123'456'789;
  s.sensor = "lidar0";
  for (int i = 0; i < 500; ++i) {
    rig::LidarPoint p;
    p.xyz = Eigen::Vector3f(0.01f * i, -3.5f + 0.002f * i, 1.25f);
    p.intensity = float(i % 101);
    p.ring = uint16_t(i % 16);
    p.t_ns = s.t_ns + int64_t(i) * 2304 + 7;
    s.points.push_back(p);
  }
  return s;
}

std::string Slurp(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), {});
}

void Dump(const std::string& path, const std::string& bytes) { std::ofstream(path, std::ios::binary) << bytes; }

TEST(Pcd, RoundTripIsExact) {
  const std::string path = (fs::temp_directory_path() / "panoptes_pcd_roundtrip.pcd").string();
  const auto s = Example();
  WritePcd(path, s);
  const auto back = ReadPcd(path);
  EXPECT_EQ(back.t_ns, s.t_ns);
  EXPECT_EQ(back.sensor, "lidar0");
  ASSERT_EQ(back.points.size(), s.points.size());
  for (size_t i = 0; i < s.points.size(); ++i) {
    EXPECT_EQ(back.points[i].xyz, s.points[i].xyz);
    EXPECT_EQ(back.points[i].intensity, s.points[i].intensity);
    EXPECT_EQ(back.points[i].ring, s.points[i].ring);
    EXPECT_EQ(back.points[i].t_ns, s.points[i].t_ns);
  }
  // PCL's header keys in order, binary data of 26 bytes per point.
  const std::string bytes = Slurp(path);
  EXPECT_NE(bytes.find("FIELDS x y z intensity ring t\nSIZE 4 4 4 4 2 8\nTYPE F F F F U F\n"), std::string::npos);
  EXPECT_EQ(bytes.size() - (bytes.find("DATA binary\n") + 12), 500u * 26);
}

TEST(Pcd, MalformedFilesAreRefusedNamingTheFile) {
  const std::string path = (fs::temp_directory_path() / "panoptes_pcd_bad.pcd").string();
  WritePcd(path, Example());
  const std::string good = Slurp(path);
  auto expect_refused = [&](const std::string& bytes, const std::string& why) {
    Dump(path, bytes);
    try {
      ReadPcd(path);
      ADD_FAILURE() << "accepted: " << why;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(why), std::string::npos) << e.what();
    }
  };
  std::string b = good;
  expect_refused(b.substr(0, b.size() - 10), "truncated");
  b = good;
  b.replace(b.find("TYPE F F F F U F"), 16, "TYPE F F F F I F");
  expect_refused(b, "this reader takes");
  b = good;
  b.replace(b.find("POINTS 500"), 10, "POINTS 501");
  expect_refused(b, "differs from WIDTH");
  b = good;
  b.erase(b.find("# panoptes"), b.find("VERSION") - b.find("# panoptes"));
  expect_refused(b, "not a panoptes scan");
  b = good;
  const float nan = std::nanf("");
  b.replace(b.find("DATA binary\n") + 12, 4, std::string(reinterpret_cast<const char*>(&nan), 4));
  expect_refused(b, "point 0");
  expect_refused("", "header ends early");
}

// Random byte corruption of the header and body: every outcome is a parse or an InputError.
TEST(Pcd, FuzzedFilesNeverCrash) {
  const std::string path = (fs::temp_directory_path() / "panoptes_pcd_fuzz.pcd").string();
  WritePcd(path, Example());
  const std::string good = Slurp(path);
  std::mt19937_64 g(5);
  int refused = 0;
  for (int trial = 0; trial < 300; ++trial) {
    std::string b = good;
    const int flips = 1 + int(g() % 4);
    for (int i = 0; i < flips; ++i) b[g() % std::min<size_t>(b.size(), trial % 2 ? 400 : b.size())] = char(g());
    if (trial % 7 == 0) b.resize(g() % b.size());
    Dump(path, b);
    try {
      ReadPcd(path);
    } catch (const InputError&) {
      ++refused;
    }
  }
  EXPECT_GT(refused, 0);
}

}  // namespace
}  // namespace panoptes::io
