// ROS 1 messages panoptes reads from and writes to bags (core/io/ros/bag.h), in the project's
// own codec of the ROS serialization (little-endian primitives; string and variable arrays as a
// uint32 count then the elements; time as uint32 sec, uint32 nsec): Debian's ROS 1 message
// headers do not compile as C++20. Each type's definition is kept once, as its fields; the text
// a bag's connection header carries and its MD5 (genmsg's rule: constants, then fields, a
// message-typed field as its type's MD5) are computed from it (tests/core/rosbag_test.cc checks
// them against the published sums).
//
//   sensor_msgs/Image            mono8, 8UC1, mono16, 16UC1 (either byte order), bgr8, rgb8,
//                                bgra8, rgba8, bayer_{rggb,bggr,gbrg,grbg}{8,16} (demosaiced to BGR)
//   sensor_msgs/CompressedImage  png, jpeg (any format OpenCV decodes)
//   sensor_msgs/Imu              angular_velocity (rad/s), linear_acceleration (m/s^2)
//   sensor_msgs/PointCloud2      x y z (float32/64); intensity; ring or laser_id; per-point time
//                                as t / time / time_offset or offset_time relative to the header
//                                stamp (s in floating point, ns in an integer type: Ouster's t,
//                                Livox's offset_time), timestamp (absolute, s or ns alike), or
//                                time_sec + time_nsec (absolute)
//   sensor_msgs/Range            range (float32, m), valid within [min_range, max_range]
//   velodyne_msgs/VelodyneScan   the VLP-16's UDP packets, decoded by core/io/vlp16_packets.h
//   std_msgs/String              the dataset's own files, carried along (dataset_rosbag.h)
// Decoding is defensive: a message shorter than its fields, a count beyond its bytes, an unknown
// encoding or inconsistent steps is an InputError naming the message (`what`).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/rig/measurements.h"

namespace panoptes::io::ros {

struct RosMessageType {
  std::string name;        // "sensor_msgs/Image"
  std::string definition;  // the connection header's message_definition (with its dependencies)
  std::string md5;         // genmsg's MD5 of the definition
};
// Every type above, by name; nullptr for a type panoptes does not read.
const RosMessageType* FindRosType(const std::string& name);
const RosMessageType& RosType(const std::string& name);  // one of the above

struct RosHeader {
  uint32_t seq = 0;
  int64_t stamp_ns = 0;
  std::string frame_id;
};

// Decoders: the bytes of one message of that type.
rig::ImageFrame DecodeImage(const std::vector<uint8_t>& bytes, const std::string& sensor, const std::string& what);
rig::ImageFrame DecodeCompressedImage(const std::vector<uint8_t>& bytes, const std::string& sensor, const std::string& what);
rig::ImuSample DecodeImu(const std::vector<uint8_t>& bytes, const std::string& what);
// Non-finite points (an organised cloud's holes) are left out; `skipped` (if given) counts them.
// The scan's t_ns is the header stamp or the earliest return's time, whichever is earlier.
rig::LidarScan DecodePointCloud2(const std::vector<uint8_t>& bytes, const std::string& sensor, const std::string& what,
                                 size_t* skipped = nullptr);
rig::RangeReading DecodeRange(const std::vector<uint8_t>& bytes, const std::string& sensor, const std::string& what);
struct VelodynePacket {
  int64_t stamp_ns = 0;
  std::vector<uint8_t> data;  // 1206 bytes
};
std::vector<VelodynePacket> DecodeVelodyneScan(const std::vector<uint8_t>& bytes, const std::string& what, RosHeader* header = nullptr);
std::string DecodeString(const std::vector<uint8_t>& bytes, const std::string& what);
RosHeader DecodeHeaderOf(const std::vector<uint8_t>& bytes, const std::string& what);  // any stamped type's leading header

// Encoders (header.seq 0, frame_id the sensor's name). Images: 8UC1 mono8, 16UC1 mono16, 8UC3
// bgr8 (InputError otherwise). A cloud: x y z intensity (float32), ring (uint16), t (float64 s
// since the header stamp = scan.t_ns), 26 bytes a point as in the PCD. A range reading: an
// invalid one as +Inf (REP 117: no return), radiation INFRARED, the limits given.
std::vector<uint8_t> EncodeImage(const rig::ImageFrame& frame);
std::vector<uint8_t> EncodeImu(const rig::ImuSample& sample, const std::string& frame_id);
std::vector<uint8_t> EncodePointCloud2(const rig::LidarScan& scan);
std::vector<uint8_t> EncodeRange(const rig::RangeReading& reading, float min_range_m, float max_range_m);
std::vector<uint8_t> EncodeVelodyneScan(const RosHeader& header, const std::vector<VelodynePacket>& packets);
std::vector<uint8_t> EncodeString(const std::string& text);

}  // namespace panoptes::io::ros
