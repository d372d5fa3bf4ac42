// The rig file and Kalibr's camchain: round trips to 1e-9, Kalibr's conventions, and bad files
// refused naming the file and the key.
#include "core/io/rig_yaml.h"

#include <cmath>
#include <fstream>
#include <functional>
#include <random>

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include "core/common/error.h"
#include "tests/common/fuzz.h"

namespace panoptes::io {
namespace {

geometry::Pose RandomPose(std::mt19937_64* g) {
  std::normal_distribution<double> N(0, 1);
  geometry::Pose T = geometry::Pose::Identity();
  T.linear() = Eigen::AngleAxisd(0.3 * N(*g), Eigen::Vector3d(N(*g), N(*g), N(*g)).normalized()).toRotationMatrix();
  T.translation() = 0.2 * Eigen::Vector3d(N(*g), N(*g), N(*g));
  return T;
}

rig::Rig ExampleRig(bool k3 = true) {
  std::mt19937_64 g(5);
  rig::Rig r;
  const char* names[] = {"cam0", "cam1", "aux0"};
  const rig::Band bands[] = {rig::Band::kVis, rig::Band::kLwir, rig::Band::kVis};
  for (int i = 0; i < 3; ++i) {
    rig::Sensor s;
    s.name = names[i];
    s.band = bands[i];
    s.role = i == 0 ? "reference" : i == 2 ? "auxiliary" : "";
    s.intrinsics = camera::CameraModel::FromPinhole(1280, 1024, 1400 + i, 1399.5 + i, 640.3, 511.2,
                                                    {-0.28, 0.11, 4e-4, -3e-4, k3 ? -0.02 : 0.0});
    s.T_rig_sensor = i == 0 ? geometry::Pose::Identity() : RandomPose(&g);
    r.sensors.push_back(s);
  }
  rig::Sensor imu;
  imu.name = "imu0";
  imu.kind = rig::SensorKind::kImu;
  imu.T_rig_sensor = RandomPose(&g);
  imu.time_offset_ns = -2'500'000;
  r.sensors.push_back(imu);
  rig::Sensor lidar;
  lidar.name = "lidar0";
  lidar.kind = rig::SensorKind::kLidar;
  lidar.T_rig_sensor = RandomPose(&g);
  r.sensors.push_back(lidar);
  return r;
}

void ExpectSamePose(const geometry::Pose& a, const geometry::Pose& b, const std::string& what) {
  EXPECT_LT((a.matrix() - b.matrix()).cwiseAbs().maxCoeff(), 1e-9) << what;
}

TEST(RigYaml, RoundTripsEveryNumber) {
  const auto r = ExampleRig();
  const std::string path = ::testing::TempDir() + "rig.yaml";
  WriteRigYaml(path, r);
  const auto back = ReadRigYaml(path);
  ASSERT_EQ(back.sensors.size(), r.sensors.size());
  for (size_t i = 0; i < r.sensors.size(); ++i) {
    const auto &a = r.sensors[i], &b = back.sensors[i];
    EXPECT_EQ(a.name, b.name);
    EXPECT_EQ(a.kind, b.kind);
    EXPECT_EQ(a.role, b.role);
    EXPECT_EQ(a.time_offset_ns, b.time_offset_ns);
    ExpectSamePose(a.T_rig_sensor, b.T_rig_sensor, a.name);
    if (a.intrinsics) {
      ASSERT_TRUE(b.intrinsics) << a.name;
      EXPECT_EQ(*a.band, *b.band);
      for (int k = 0; k < 9; ++k) EXPECT_NEAR(a.intrinsics->params[k], b.intrinsics->params[k], 1e-9) << a.name;
    }
  }
}

TEST(RigYaml, RangefinderBeamRoundTrips) {
  const std::string path = ::testing::TempDir() + "rig_lrf.yaml";
  std::ofstream(path) << "format_version: 1\nsensors:\n  - name: range0\n    kind: rangefinder\n"
                         "    beam_origin_m: [0.05, -0.02, 0.1]\n    beam_direction: [0, 0.1, 2]\n";
  const auto r = ReadRigYaml(path);
  const Eigen::Vector3d dir = r.sensors[0].T_rig_sensor.linear().col(2);
  EXPECT_LT((dir - Eigen::Vector3d(0, 0.1, 2).normalized()).norm(), 1e-12);
  WriteRigYaml(path, r);
  const auto back = ReadRigYaml(path);
  EXPECT_LT((back.sensors[0].T_rig_sensor.linear().col(2) - dir).norm(), 1e-12);
  EXPECT_LT((back.sensors[0].T_rig_sensor.translation() - Eigen::Vector3d(0.05, -0.02, 0.1)).norm(), 1e-12);
}

TEST(RigYaml, BadFilesNameTheFileAndTheKey) {
  const std::string path = ::testing::TempDir() + "bad_rig.yaml";
  const std::string cam =
      "  - name: cam0\n    kind: camera\n    band: vis\n    image_width: 640\n    image_height: 480\n"
      "    intrinsics: [500, 500, 320, 240]\n    distortion: [0, 0, 0, 0, 0]\n";
  const std::string I = "[1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]";
  auto expect = [&](const std::string& text, const std::string& needle) {
    std::ofstream(path) << text;
    try {
      ReadRigYaml(path);
      ADD_FAILURE() << "accepted: " << needle;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    }
  };
  expect("format_version: 1\nsensors:\n" + cam + "    T_rig_cam0: " + I + "\n    bogus: 1\n", "unknown key 'bogus'");
  expect("format_version: 1\nsensors:\n" + cam, "missing 'T_rig_cam0'");
  expect("format_version: 1\nsensors:\n" + cam + "    T_rig_cam1: " + I + "\n", "unknown key 'T_rig_cam1'");
  expect("format_version: 1\nsensors:\n" + cam + "    T_rig_cam0: [2, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]\n",
         "T_rig_cam0");
  expect("format_version: 2\nsensors:\n" + cam + "    T_rig_cam0: " + I + "\n", "format_version");
  expect("format_version: 1\nsensors:\n" + cam + "    T_rig_cam0: " + I + "\n" + cam + "    T_rig_cam0: " + I + "\n",
         "used twice");
  expect("format_version: 1\nsensors:\n  - name: x\n    kind: sonar\n", "kind 'sonar'");
  expect("format_version: 1\nsensors: [\n", "not valid YAML");
  expect("format_version: 1\nsensors:\n" + cam + "    T_rig_cam0: [1, 2]\n", "expected 16 numbers");
}

TEST(RigYaml, FuzzedFilesAreReadOrFailCleanly) {
  const std::string path = ::testing::TempDir() + "fuzz_base.yaml";
  WriteRigYaml(path, ExampleRig());
  std::ifstream in(path);
  const std::string base((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const int accepted = testing::FuzzParser(base, "rig.yaml", 1500, 21, [](const std::string& p) {
    const auto r = ReadRigYaml(p);
    EXPECT_FALSE(r.sensors.empty()) << p;
  });
  EXPECT_GT(accepted, 0);
}

// Kalibr: T_cn_cnm1 maps camera n-1 into camera n, T_cam_imu the IMU into the camera, and
// t_imu = t_cam + timeshift_cam_imu. Export then import reproduces every number to 1e-9.
TEST(KalibrCamchain, RoundTripAndConventions) {
  rig::Rig r = ExampleRig(false);
  r.sensors.pop_back();  // Kalibr has no lidar
  const std::string path = ::testing::TempDir() + "camchain-imucam.yaml";
  WriteKalibrCamchain(path, r);
  const auto back = ReadKalibrCamchain(path);
  ASSERT_EQ(back.Cameras().size(), 3u);
  const auto* imu = back.Find("imu0");
  ASSERT_NE(imu, nullptr);
  EXPECT_EQ(imu->time_offset_ns, r.Get("imu0", "t").time_offset_ns);
  // The rig frame of the import is cam0's: compare relative poses.
  const auto& T0 = r.sensors[0].T_rig_sensor;
  for (size_t i = 0; i < 3; ++i) {
    ExpectSamePose(back.sensors[i].T_rig_sensor, T0.inverse() * r.sensors[i].T_rig_sensor, r.sensors[i].name);
    for (int k = 0; k < 9; ++k) EXPECT_NEAR(back.sensors[i].intrinsics->params[k], r.sensors[i].intrinsics->params[k], 1e-9);
  }
  ExpectSamePose(imu->T_rig_sensor, T0.inverse() * r.Get("imu0", "t").T_rig_sensor, "imu0");
  // The file's T_cn_cnm1 of cam1 is T_cam1_cam0.
  const std::string text = [&] {
    std::ifstream f(path);
    return std::string((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  }();
  EXPECT_NE(text.find("T_cn_cnm1"), std::string::npos);
  EXPECT_NE(text.find("radtan"), std::string::npos);
}

// A hand-written camchain: cam1 sits 0.1 m right of cam0 (x), so Kalibr's T_cn_cnm1 = T_cam1_cam0
// carries t = -0.1; the IMU 2 cm below cam0 (y down) with t_imu = t_cam + 0.004 s.
TEST(KalibrCamchain, ReadsKalibrsConventions) {
  const std::string path = ::testing::TempDir() + "camchain_hand.yaml";
  std::ofstream(path) << R"(cam0:
  camera_model: pinhole
  intrinsics: [458.654, 457.296, 367.215, 248.375]
  distortion_model: radtan
  distortion_coeffs: [-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05]
  resolution: [752, 480]
  T_cam_imu:
  - [1, 0, 0, 0]
  - [0, 1, 0, -0.02]
  - [0, 0, 1, 0]
  - [0, 0, 0, 1]
  timeshift_cam_imu: 0.004
  rostopic: /cam0/image_raw
cam1:
  camera_model: pinhole
  intrinsics: [457.587, 456.134, 379.999, 255.238]
  distortion_model: radtan
  distortion_coeffs: [-0.28368365, 0.07451284, -0.00010473, -3.55590700e-05]
  resolution: [752, 480]
  T_cn_cnm1:
  - [1, 0, 0, -0.1]
  - [0, 1, 0, 0]
  - [0, 0, 1, 0]
  - [0, 0, 0, 1]
  rostopic: /cam1/image_raw
)";
  const auto r = ReadKalibrCamchain(path);
  EXPECT_NEAR(r.Get("cam1", "t").T_rig_sensor.translation().x(), 0.1, 1e-12);  // p_rig = T_rig_cam1 p_cam1
  EXPECT_NEAR(r.Get("imu0", "t").T_rig_sensor.translation().y(), -0.02, 1e-12);
  EXPECT_EQ(r.Get("imu0", "t").time_offset_ns, -4'000'000);  // imu clock + offset = cam0 clock
  EXPECT_DOUBLE_EQ(r.Get("cam0", "t").intrinsics->params[6], 0.00019359);  // r1 = p1
}

// Each camera keeps its own time shift, and the round trip from-kalibr / to-kalibr keeps every
// number of the camchain (tests/data/kalibr/camchain-imucam.yaml with cam1's shift changed to
// differ from cam0's) within 1e-9.
TEST(KalibrCamchain, EveryCameraKeepsItsTimeShiftAndEveryNumberRoundTrips) {
  std::ifstream in(std::string(PANOPTES_TEST_DATA_DIR) + "/kalibr/camchain-imucam.yaml");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto second = text.rfind("timeshift_cam_imu: 0.0013");
  ASSERT_NE(second, std::string::npos);
  text.replace(second, std::string("timeshift_cam_imu: 0.0013").size(), "timeshift_cam_imu: 0.0047125");
  const std::string src = ::testing::TempDir() + "camchain_shifts.yaml", dst = ::testing::TempDir() + "camchain_shifts_out.yaml";
  std::ofstream(src) << text;
  const auto r = ReadKalibrCamchain(src);
  EXPECT_EQ(r.Get("imu0", "t").time_offset_ns, -1'300'000);
  EXPECT_EQ(r.Get("cam0", "t").time_offset_ns, 0);
  EXPECT_EQ(r.Get("cam1", "t").time_offset_ns, 4'712'500 - 1'300'000);  // cam1 clock + offset = cam0 clock
  WriteKalibrCamchain(dst, r);
  const YAML::Node a = YAML::LoadFile(src), b = YAML::LoadFile(dst);
  int compared = 0;
  std::function<void(const YAML::Node&, const YAML::Node&, const std::string&)> same = [&](const YAML::Node& x, const YAML::Node& y,
                                                                                          const std::string& where) {
    ASSERT_TRUE(y.IsDefined()) << where << " missing after the round trip";
    if (x.IsMap()) {
      for (const auto& kv : x) same(kv.second, y[kv.first.as<std::string>()], where + "." + kv.first.as<std::string>());
    } else if (x.IsSequence()) {
      ASSERT_EQ(x.size(), y.size()) << where;
      for (size_t i = 0; i < x.size(); ++i) same(x[i], y[i], where + "[" + std::to_string(i) + "]");
    } else {
      double u = 0, v = 0;
      if (!YAML::convert<double>::decode(x, u)) return;  // strings (rostopic, models)
      ASSERT_TRUE(YAML::convert<double>::decode(y, v)) << where;
      EXPECT_NEAR(u, v, 1e-9) << where;
      ++compared;
    }
  };
  same(a, b, "camchain");
  EXPECT_GT(compared, 60);  // 2 cameras: intrinsics, distortion, resolution, 2-3 matrices, shifts
}

// One rig has one IMU: a camera whose T_cam_imu disagrees with the chain is refused, named.
TEST(KalibrCamchain, RefusesInconsistentImuPoses) {
  std::ifstream in(std::string(PANOPTES_TEST_DATA_DIR) + "/kalibr/camchain-imucam.yaml");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto at = text.find("-0.131248694089343");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, std::string("-0.131248694089343").size(), "-0.141248694089343");  // 1 cm off
  const std::string path = ::testing::TempDir() + "camchain_bad_imu.yaml";
  std::ofstream(path) << text;
  try {
    ReadKalibrCamchain(path);
    ADD_FAILURE() << "accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("cam1"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("T_cam_imu"), std::string::npos) << e.what();
  }
}

TEST(KalibrCamchain, RefusesWhatItCannotHold) {
  const std::string path = ::testing::TempDir() + "camchain_k3.yaml";
  try {
    WriteKalibrCamchain(path, ExampleRig(true));
    ADD_FAILURE() << "k3 exported";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("k3"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("cam0"), std::string::npos) << e.what();
  }
  for (const char* model : {"omni", "ds", "eucm"}) {
    std::ofstream(path) << "cam0:\n  camera_model: " << model << "\n  intrinsics: [1, 500, 500, 320, 240]\n"
                        << "  distortion_model: radtan\n  distortion_coeffs: [0, 0, 0, 0]\n  resolution: [640, 480]\n";
    try {
      ReadKalibrCamchain(path);
      ADD_FAILURE() << model << " accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(model), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("cam0"), std::string::npos) << e.what();
    }
  }
  std::ofstream(path) << "cam0:\n  camera_model: pinhole\n  intrinsics: [500, 500, 320, 240]\n"
                      << "  distortion_model: equidistant\n  distortion_coeffs: [0, 0, 0, 0]\n  resolution: [640, 480]\n";
  EXPECT_THROW(ReadKalibrCamchain(path), InputError);
}

}  // namespace
}  // namespace panoptes::io
