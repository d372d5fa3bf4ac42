// ROS 1 bags (issue 21): the message definitions' MD5s against the published sums, the codec's
// round trips and its refusals, bags written and read with each compression, the real lz4 bag of
// tests/data/rosbag-embag (its topics, a cloud with absolute per-point times, a type panoptes does
// not read skipped with a warning), corrupt and truncated bags named by byte offset (the offsets
// from an independent scan of the file's records), VelodyneScan packets decoded as the capture
// reader decodes them, out-of-order and repeated stamps, and a dataset through to-rosbag and
// from-rosbag unchanged.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "core/common/error.h"
#include "core/io/dataset.h"
#include "core/io/pcap.h"
#include "core/io/pcd.h"
#include "core/io/ros/bag.h"
#include "core/io/ros/dataset_rosbag.h"
#include "core/io/ros/ros_messages.h"
#include "core/io/vlp16_pcap.h"
#include "tests/common/test_files.h"
#include "tests/common/vlp16_revolution.h"

namespace panoptes::io::ros {
namespace {

namespace fs = std::filesystem;
const std::string kEmbag = std::string(PANOPTES_TEST_DATA_DIR) + "/rosbag-embag/embag_test.bag";
constexpr int64_t kT0 = 1'700'000'000'000'000'000;

fs::path Scratch(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / name;
  fs::remove_all(p);
  return p;
}



// The sums ROS publishes for these types (their .msg files through genmsg; the same in Debian's
// ROS 1 headers and in every bag recorded with them).
TEST(RosMessages, DefinitionsHaveThePublishedMd5) {
  const std::map<std::string, std::string> published = {
      {"sensor_msgs/Image", "060021388200f6f0f447d0fcd9c64743"},      {"sensor_msgs/CompressedImage", "8f7a12909da2c9d3332d540a0977563f"},
      {"sensor_msgs/Imu", "6a62c6daae103f4ff57a132d6f95cec2"},        {"sensor_msgs/PointCloud2", "1158d486dd51d683ce2f1be655c3c181"},
      {"sensor_msgs/Range", "c005c34273dc426c67a020a87bc24148"},      {"velodyne_msgs/VelodyneScan", "50804fc9533a0e579e6322c04ae70566"},
      {"std_msgs/String", "992ce8a1687cec8c8bd883ec73ca41d1"},        {"std_msgs/Header", "2176decaecbce78abc3b96ef049fabed"}};
  for (const auto& [name, md5] : published) {
    ASSERT_NE(FindRosType(name), nullptr) << name;
    EXPECT_EQ(FindRosType(name)->md5, md5) << name;
  }
  EXPECT_NE(RosType("sensor_msgs/PointCloud2").definition.find("MSG: sensor_msgs/PointField\nuint8 INT8=1"), std::string::npos);
  EXPECT_EQ(FindRosType("sensor_msgs/LaserScan"), nullptr);
}

TEST(RosMessages, RoundTripsAndRefusals) {
  cv::Mat mono16(5, 7, CV_16UC1), bgr(4, 6, CV_8UC3);
  cv::randu(mono16, 0, 65535), cv::randu(bgr, 0, 255);
  for (const cv::Mat& m : {mono16, bgr, cv::Mat(3, 9, CV_8UC1, cv::Scalar(17))}) {
    const auto f = DecodeImage(EncodeImage({kT0 + 5, "cam0", m, {}}), "cam0", "test");
    EXPECT_EQ(f.t_ns, kT0 + 5);
    EXPECT_EQ(cv::norm(f.image, m, cv::NORM_INF), 0);
    EXPECT_EQ(f.image.type(), m.type());
  }
  // rgb8 and big-endian mono16, as a driver may send them.
  auto bytes = EncodeImage({kT0, "cam0", bgr, {}});
  const std::string bgr8 = "bgr8";
  auto at = std::search(bytes.begin(), bytes.end(), bgr8.begin(), bgr8.end());
  std::copy_n("rgb8", 4, at);
  cv::Mat rgb;
  cv::cvtColor(DecodeImage(bytes, "cam0", "test").image, rgb, cv::COLOR_BGR2RGB);
  EXPECT_EQ(cv::norm(rgb, bgr, cv::NORM_INF), 0);
  bytes = EncodeImage({kT0, "cam0", mono16, {}});
  const size_t flag = 4 + 8 + 4 + 4 + 4 + 4 + 4 + 6;  // seq, stamp, frame_id "cam0", height, width, encoding "mono16"
  bytes[flag] = 1;
  for (size_t i = flag + 1 + 4 + 4; i + 1 < bytes.size(); i += 2) std::swap(bytes[i], bytes[i + 1]);
  EXPECT_EQ(cv::norm(DecodeImage(bytes, "cam0", "test").image, mono16, cv::NORM_INF), 0);

  rig::ImuSample s{kT0 + 7, {0.1, -0.2, 0.3}, {9.8, 0.01, -0.02}};
  const auto imu = DecodeImu(EncodeImu(s, "imu0"), "test");
  EXPECT_EQ(imu.t_ns, s.t_ns);
  EXPECT_EQ(imu.gyro, s.gyro);
  EXPECT_EQ(imu.accel, s.accel);

  const auto scan = testing::SyntheticVlp16Revolution(kT0 + 100);
  const auto back = DecodePointCloud2(EncodePointCloud2(scan), "lidar0", "test");
  ASSERT_EQ(back.points.size(), scan.points.size());
  EXPECT_EQ(back.t_ns, scan.t_ns);
  for (size_t i = 0; i < scan.points.size(); ++i) {
    ASSERT_EQ(back.points[i].xyz, scan.points[i].xyz);
    ASSERT_EQ(back.points[i].t_ns, scan.points[i].t_ns);
    ASSERT_EQ(back.points[i].ring, scan.points[i].ring);
    ASSERT_EQ(back.points[i].intensity, scan.points[i].intensity);
  }

  const auto valid = DecodeRange(EncodeRange({kT0, "range0", 3.25, true}, 0.05f, 200.f), "range0", "test");
  EXPECT_TRUE(valid.valid);
  EXPECT_EQ(valid.range_m, 3.25);
  EXPECT_FALSE(DecodeRange(EncodeRange({kT0, "range0", 0, false}, 0.05f, 200.f), "range0", "test").valid);
  EXPECT_EQ(DecodeString(EncodeString("a: 1\n"), "test"), "a: 1\n");

  // Short, overlong and inconsistent messages: one line naming the message, never a crash.
  auto imu_bytes = EncodeImu(s, "imu0");
  imu_bytes.pop_back();
  EXPECT_NE(testing::InputErrorOf([&] { DecodeImu(imu_bytes, "msg 3"); }).find("msg 3: ends at byte"), std::string::npos);
  imu_bytes.push_back(0), imu_bytes.push_back(0);
  EXPECT_NE(testing::InputErrorOf([&] { DecodeImu(imu_bytes, "msg 3"); }).find("bytes left"), std::string::npos);
  auto image = EncodeImage({kT0, "cam0", bgr, {}});
  image[4 + 8 + 4 + 4] = 200;  // height 200 rows in 72 bytes
  EXPECT_NE(testing::InputErrorOf([&] { DecodeImage(image, "cam0", "msg 4"); }).find("does not fit"), std::string::npos);
  std::mt19937 g(3);
  const auto good = EncodePointCloud2(scan);
  for (int trial = 0; trial < 300; ++trial) {
    auto b = good;
    for (int k = 0; k < 4; ++k) b[g() % 200] = uint8_t(g());  // the header and the field table
    if (trial % 3 == 0) b.resize(g() % b.size());
    try {
      DecodePointCloud2(b, "lidar0", "fuzz");
    } catch (const InputError&) {
    }
  }
}

TEST(Bag, WrittenAndReadWithEachCompression) {
  for (const char* c : {"none", "bz2", "lz4"}) {
    const fs::path path = Scratch(std::string("panoptes_bag_") + c + ".bag");
    {
      BagWriter w(path.string(), ParseBagCompression(c, "test"));
      for (int i = 0; i < 50; ++i) w.Write("/imu0", kT0 + i * 5'000'000, RosType("sensor_msgs/Imu"), EncodeImu({kT0 + i * 5'000'000, {double(i), 0, 0}, Eigen::Vector3d::Zero()}, "imu0"));
      w.Write("/note", kT0, RosType("std_msgs/String"), EncodeString("hello"));
      w.Close();
    }
    BagReader r(path.string());
    ASSERT_EQ(r.topics().size(), 2u) << c;
    EXPECT_EQ(r.topics()[0].topic, "/imu0");
    EXPECT_EQ(r.topics()[0].type, "sensor_msgs/Imu");
    EXPECT_EQ(r.topics()[0].messages, 50u);
    int i = 0;
    r.ForEach({"/imu0"}, [&](const BagMessage& m) {
      EXPECT_EQ(m.record_ns, kT0 + i * 5'000'000);
      EXPECT_EQ(DecodeImu(m.bytes, "test").gyro.x(), i);
      ++i;
    });
    EXPECT_EQ(i, 50);
    fs::remove(path);
  }
  EXPECT_NE(testing::InputErrorOf([] { ParseBagCompression("zip", "--compression"); }).find("not one of none, bz2, lz4"), std::string::npos);
}

TEST(Bag, RealLz4BagItsTopicsAndItsCloud) {
  const BagReader bag(kEmbag);
  ASSERT_EQ(bag.topics().size(), 3u);
  const std::map<std::string, std::string> types = {{"/base_pose_ground_truth", "nav_msgs/Odometry"},
                                                    {"/base_scan", "sensor_msgs/LaserScan"},
                                                    {"/luminar_pointcloud", "sensor_msgs/PointCloud2"}};
  for (const auto& t : bag.topics()) {
    EXPECT_EQ(types.at(t.topic), t.type);
    EXPECT_EQ(t.messages, 5u);
  }
  const std::string listing = FormatBagTopics(bag);
  EXPECT_NE(listing.find("/luminar_pointcloud  sensor_msgs/PointCloud2  5 messages  -> lidar"), std::string::npos) << listing;
  EXPECT_NE(listing.find("--map"), std::string::npos);

  RosbagMap map;
  map.description.reference = "cam0";
  map.description.sequences = {{"drive", SequenceKind::kFlight, ""}};
  map.topics["/luminar_pointcloud"] = {"drive", "lidar0", {}};
  map.topics["/luminar_pointcloud"].info.range_sigma_m = 0.02;
  map.topics["/base_scan"] = {"drive", "scan0", {}};
  const fs::path out = Scratch("panoptes_embag_ds");
  const auto r = DatasetFromRosbag(bag, &map, out.string());
  ASSERT_EQ(r.topics.size(), 2u);
  EXPECT_NE(r.topics[0].skipped.find("sensor_msgs/LaserScan is not a type panoptes reads"), std::string::npos);
  ASSERT_EQ(r.warnings.size(), 1u);
  EXPECT_EQ(r.topics[1].written, 5u);
  const DatasetReader ds(out.string());
  const auto scans = ds.Frames("drive", "lidar0");
  ASSERT_EQ(scans.size(), 5u);
  const auto first = ReadPcd(scans[0].path);
  EXPECT_EQ(first.points.size(), 35707u);  // every point finite
  // Its points carry absolute times (time_sec, time_nsec) up to about 90 ms before the header
  // stamp: the scan starts at its earliest point.
  int64_t lo = first.points[0].t_ns, hi = lo;
  for (const auto& p : first.points) lo = std::min(lo, p.t_ns), hi = std::max(hi, p.t_ns);
  EXPECT_EQ(first.t_ns, lo);
  EXPECT_GT(hi - lo, 50'000'000);
  EXPECT_LT(hi - lo, 150'000'000);
  EXPECT_NEAR(ReadSensorYaml((fs::path(ds.SensorDir("drive", "lidar0")) / "sensor.yaml").string()).rate_hz, 10, 0.1);
  fs::remove_all(out);
}

// Byte offsets from a scan of the file's records independent of the reader: the bag header at
// 13, six chunk records (op 0x05) at 4117, 760642, 1521959, 2287724, 3057184 and 3823880, each
// followed by its index data records (op 0x04), and the index the bag header points to (its
// connection records, op 0x07) from 3827141.
TEST(Bag, CorruptAndTruncatedBagsNameTheOffset) {
  const std::string good = testing::FileBytes(kEmbag);
  const fs::path path = Scratch("panoptes_bad.bag");
  std::ofstream(path, std::ios::binary) << good.substr(0, 3'000'000);
  const std::string cut = testing::InputErrorOf([&] { BagReader{path.string()}; });
  EXPECT_NE(cut.find("its index should start at byte 3827141 but the file ends at byte 3000000"), std::string::npos) << cut;
  std::string corrupt = good;
  for (size_t i = 4117 + 200'000; i < 4117 + 200'064; ++i) corrupt[i] = char(0x5A);
  std::ofstream(path, std::ios::binary | std::ios::trunc) << corrupt;
  const BagReader bag(path.string());  // the index is whole
  const std::string e = testing::InputErrorOf([&] { bag.ForEach({}, [](const BagMessage&) {}); });
  EXPECT_NE(e.find("the chunk at byte 4117 "), std::string::npos) << e;
  std::ofstream(path, std::ios::binary | std::ios::trunc) << "#ROSBAG V1.2\n";
  EXPECT_NE(testing::InputErrorOf([&] { BagReader{path.string()}; }).find("not a ROS 1 bag of format 2.0"), std::string::npos);
  fs::remove(path);
}

// VelodyneScan messages (the velodyne driver's raw packets) through the capture's assembler: the
// revolutions the PCAP reader gives for the same packets.
TEST(Bag, VelodyneScanDecodedAsTheCaptureIs) {
  std::vector<rig::LidarScan> revolutions;
  for (int k = 0; k < 3; ++k) revolutions.push_back(testing::SyntheticVlp16Revolution(kT0 + 2'000'017 + k * 100'000'000LL));
  const fs::path pcap = Scratch("panoptes_vs.pcap"), bag_path = Scratch("panoptes_vs.bag"), out = Scratch("panoptes_vs_ds");
  WriteVlp16Pcap(pcap.string(), revolutions, 10, rig::LidarReturnMode::kStrongest);
  const auto want = ReadVlp16Pcap(pcap.string());
  {
    // One message per 40 packets, as a driver with npackets 40 publishes them.
    BagWriter w(bag_path.string(), BagCompression::kLz4);
    PcapUdpReader r(pcap.string());
    std::vector<VelodynePacket> packets;
    auto flush = [&] {
      if (packets.empty()) return;
      w.Write("/velodyne_packets", packets.back().stamp_ns, RosType("velodyne_msgs/VelodyneScan"),
              EncodeVelodyneScan({0, packets.front().stamp_ns, "velodyne"}, packets));
      packets.clear();
    };
    while (auto d = r.Next()) {
      packets.push_back({d->t_ns, d->payload});
      if (packets.size() == 40) flush();
    }
    flush();
    w.Close();
  }
  RosbagMap map;
  map.description.reference = "cam0";
  map.description.sequences = {{"lidar", SequenceKind::kLidar, ""}};
  map.topics["/velodyne_packets"] = {"lidar", "lidar0", {}};
  map.topics["/velodyne_packets"].info.range_sigma_m = 0.015;
  DatasetFromRosbag(BagReader(bag_path.string()), &map, out.string());
  const DatasetReader ds(out.string());
  const auto files = ds.Frames("lidar", "lidar0");
  ASSERT_EQ(files.size(), want.size());
  for (size_t k = 0; k < want.size(); ++k) {
    const auto got = ReadPcd(files[k].path);
    ASSERT_EQ(got.points.size(), want[k].points.size());
    EXPECT_EQ(got.t_ns, want[k].t_ns);
    for (size_t i = 0; i < got.points.size(); ++i) ASSERT_EQ(got.points[i].xyz, want[k].points[i].xyz);
  }
  EXPECT_EQ(ReadSensorYaml((fs::path(ds.SensorDir("lidar", "lidar0")) / "sensor.yaml").string()).model, "VLP-16");
  fs::remove_all(out), fs::remove(pcap), fs::remove(bag_path);
}

// A topic whose stamps go back within the window is put in order; a message older than the
// window allows and a repeated stamp are dropped and counted.
TEST(Bag, OutOfOrderAndRepeatedStampsPutRightOrCounted) {
  const fs::path bag_path = Scratch("panoptes_order.bag"), out = Scratch("panoptes_order_ds");
  std::vector<int64_t> stamps;
  for (int i = 0; i < 100; ++i) stamps.push_back(kT0 + i * 5'000'000);
  std::swap(stamps[10], stamps[11]), std::swap(stamps[40], stamps[43]);
  stamps.insert(stamps.begin() + 61, stamps[60]);  // repeated
  stamps.push_back(kT0 + 2'500'000);               // 100 messages late: beyond the window
  {
    BagWriter w(bag_path.string(), BagCompression::kNone);
    for (size_t i = 0; i < stamps.size(); ++i)
      w.Write("/imu", kT0 + int64_t(i) * 5'000'000, RosType("sensor_msgs/Imu"), EncodeImu({stamps[i], {double(stamps[i] - kT0), 0, 0}, Eigen::Vector3d::Zero()}, "imu"));
    w.Close();
  }
  RosbagMap map;
  map.description.reference = "cam0";
  map.description.sequences = {{"accel", SequenceKind::kAccel, ""}};
  map.topics["/imu"] = {"accel", "imu0", {}};
  const auto r = DatasetFromRosbag(BagReader(bag_path.string()), &map, out.string());
  ASSERT_EQ(r.topics.size(), 1u);
  EXPECT_EQ(r.topics[0].written, 100u);
  EXPECT_EQ(r.topics[0].duplicates, 1u);
  EXPECT_EQ(r.topics[0].late, 1u);
  const auto imu = DatasetReader(out.string()).Imu("accel", "imu0");
  ASSERT_EQ(imu.size(), 100u);
  for (size_t i = 0; i < imu.size(); ++i) {
    EXPECT_EQ(imu[i].t_ns, kT0 + int64_t(i) * 5'000'000);
    EXPECT_EQ(imu[i].gyro.x(), double(imu[i].t_ns - kT0));  // each sample with its own values
  }
  fs::remove_all(out), fs::remove(bag_path);
}

// A dataset with every kind of stream through to-rosbag and back: the same files (frames' pixels,
// IMU samples and scans to the bit; ranges through float32), the description without a map.
TEST(Bag, DatasetThroughABagComesBackTheSame) {
  const fs::path src = Scratch("panoptes_rt_src"), bag_path = Scratch("panoptes_rt.bag"), back = Scratch("panoptes_rt_back");
  {
    DatasetDescription d;
    d.reference = "cam0";
    d.sequences = {{"camera_imu", SequenceKind::kCameraImu, ""}, {"lidar", SequenceKind::kLidar, ""}};
    DatasetWriter w(src.string(), d);
    w.AddSequence(d.sequences[0]);
    w.AddSequence(d.sequences[1]);
    SensorYaml cam;
    cam.type = SensorType::kCamera, cam.band = "lwir", cam.width = 32, cam.height = 24, cam.rate_hz = 10;
    SensorYaml imu;
    imu.type = SensorType::kImu, imu.rate_hz = 200, imu.gyroscope_noise_density = 1e-4;
    SensorYaml target;
    target.type = SensorType::kTarget;
    SensorYaml lidar;
    lidar.type = SensorType::kLidar, lidar.rate_hz = 10, lidar.range_sigma_m = 0.015, lidar.model = "VLP-16";
    SensorYaml lrf;
    lrf.type = SensorType::kRangefinder, lrf.range_sigma_m = 0.001;
    w.AddSensor("camera_imu", "cam0", cam);
    w.AddSensor("camera_imu", "imu0", imu);
    w.AddSensor("camera_imu", "target0", target);
    w.AddSensor("lidar", "cam0", cam);
    w.AddSensor("lidar", "lidar0", lidar);
    w.AddSensor("lidar", "range0", lrf);
    std::mt19937 g(5);
    for (int k = 0; k < 4; ++k) {
      cv::Mat m(24, 32, CV_16UC1);
      cv::randu(m, 0, 65535);
      w.Write("camera_imu", rig::ImageFrame{kT0 + k * 100'000'000, "cam0", m, {}});
      w.Write("lidar", rig::ImageFrame{kT0 + k * 100'000'000 + 50'000'000, "cam0", m, {}});
    }
    std::vector<rig::ImuSample> samples;
    for (int k = 0; k < 80; ++k)
      samples.push_back({kT0 + k * 5'000'000, {std::sin(k * 0.1), 1e-3 * k, -0.2}, {9.80665 + 1e-6 * k, std::cos(k * 0.3), 0.1 / 3}});
    w.Write("camera_imu", "imu0", samples);
    w.Write("camera_imu", "target0", TargetHold{kT0, kT0 + 200'000'000, Eigen::Quaterniond(0.9, 0.1, 0.2, 0.3).normalized()});
    for (int k = 0; k < 2; ++k) w.Write("lidar", testing::SyntheticVlp16Revolution(kT0 + k * 100'000'000 + 17));
    w.Write("lidar", rig::RangeReading{kT0 + 1, "range0", 3.123456789, true});
    w.Write("lidar", rig::RangeReading{kT0 + 2, "range0", 0, false});
    w.Finish();
  }
  const auto counts = DatasetToRosbag(src.string(), bag_path.string(), BagCompression::kBz2);
  EXPECT_EQ(counts.at("/camera_imu/imu0/imu"), 80u);
  EXPECT_EQ(counts.at("/lidar/lidar0/points"), 2u);
  const BagReader bag(bag_path.string());
  ASSERT_TRUE(CarriesDataset(bag));
  const auto r = DatasetFromRosbag(bag, nullptr, back.string());
  EXPECT_TRUE(r.embedded);
  EXPECT_TRUE(r.warnings.empty()) << r.warnings[0];

  EXPECT_EQ(testing::FileBytes((back / "dataset.yaml").string()), testing::FileBytes((src / "dataset.yaml").string()));
  for (const char* f : {"camera_imu/mav0/cam0/sensor.yaml", "camera_imu/mav0/imu0/sensor.yaml", "camera_imu/mav0/imu0/data.csv",
                        "camera_imu/mav0/target0/data.csv", "lidar/mav0/lidar0/sensor.yaml", "lidar/mav0/lidar0/data.csv",
                        "lidar/mav0/range0/sensor.yaml"})
    EXPECT_EQ(testing::FileBytes((back / f).string()), testing::FileBytes((src / f).string())) << f;
  const DatasetReader a(src.string()), b(back.string());
  for (const char* seq : {"camera_imu", "lidar"}) {
    const auto fa = a.Frames(seq, "cam0"), fb = b.Frames(seq, "cam0");
    ASSERT_EQ(fa.size(), fb.size());
    for (size_t k = 0; k < fa.size(); ++k) {
      EXPECT_EQ(fa[k].t_ns, fb[k].t_ns);
      EXPECT_EQ(testing::FileBytes(fa[k].path), testing::FileBytes(fb[k].path));  // the same PNG
      EXPECT_EQ(fb[k].meta.host_t_ns, fb[k].t_ns);      // recorded at its stamp
    }
  }
  const auto sa = a.Frames("lidar", "lidar0"), sb = b.Frames("lidar", "lidar0");
  ASSERT_EQ(sa.size(), 2u);
  for (size_t k = 0; k < 2; ++k) EXPECT_EQ(testing::FileBytes(sa[k].path), testing::FileBytes(sb[k].path));
  const auto ra = a.Ranges("lidar", "range0"), rb = b.Ranges("lidar", "range0");
  ASSERT_EQ(rb.size(), 2u);
  EXPECT_EQ(rb[0].range_m, double(float(ra[0].range_m)));  // sensor_msgs/Range is float32
  EXPECT_FALSE(rb[1].valid);
  fs::remove_all(src), fs::remove_all(back), fs::remove(bag_path);
}

}  // namespace
}  // namespace panoptes::io::ros
