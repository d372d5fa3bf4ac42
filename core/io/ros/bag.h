// ROS 1 bags (format 2.0) through Debian's librosbag-storage (no ROS installation or master):
// uncompressed, bz2 and lz4 chunks read and written. The messages are the raw bytes of the ROS
// serialization (core/io/ros/ros_messages.h decodes them). Errors are one InputError naming the
// file and, where it is known, the byte offset: a bag whose index is missing or beyond its end
// (a recording cut off: `rosbag reindex` repairs it), a chunk that does not decompress.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "core/io/ros/ros_messages.h"

namespace panoptes::io::ros {

struct BagTopic {
  std::string topic, type, md5;
  size_t messages = 0;
  int64_t first_record_ns = 0, last_record_ns = 0;  // the bag's record times
};

struct BagMessage {
  const BagTopic* topic = nullptr;
  int64_t record_ns = 0;  // when the recorder received it
  std::vector<uint8_t> bytes;
};

class BagReader {
 public:
  explicit BagReader(const std::string& path);  // InputError: not a bag, unindexed, truncated
  ~BagReader();
  const std::string& path() const { return path_; }
  const std::vector<BagTopic>& topics() const { return topics_; }  // by name
  // The messages of `topics` (every topic when empty) in record-time order.
  void ForEach(const std::set<std::string>& topics, const std::function<void(const BagMessage&)>& f) const;

 private:
  struct Impl;
  std::string path_;
  std::unique_ptr<Impl> impl_;
  std::vector<BagTopic> topics_;
};

enum class BagCompression { kNone, kBz2, kLz4 };
BagCompression ParseBagCompression(const std::string& name, const std::string& where);  // none | bz2 | lz4

class BagWriter {
 public:
  // Writes `.<name>.part` beside `path`; InputError(path) when it cannot be written.
  BagWriter(const std::string& path, BagCompression compression);
  ~BagWriter();  // without Close(): the partial bag is removed
  void Write(const std::string& topic, int64_t record_ns, const RosMessageType& type, const std::vector<uint8_t>& bytes);
  void Close();  // the index written, the bag renamed to `path`; InputError(path) on a failed write

 private:
  struct Impl;
  std::string path_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace panoptes::io::ros
