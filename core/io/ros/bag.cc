#include "core/io/ros/bag.h"

#include <rosbag/bag.h>
#include <rosbag/view.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>

#include "core/common/error.h"

// A message of any type, as bytes: what rosbag writes for it and what its connection header says.
namespace panoptes::io::ros {
namespace {
struct RawMessage {
  const RosMessageType* type;
  const std::vector<uint8_t>* bytes;
};
}  // namespace
}  // namespace panoptes::io::ros

namespace ros::message_traits {
template <>
struct MD5Sum<panoptes::io::ros::RawMessage> {
  static const char* value(const panoptes::io::ros::RawMessage& m) { return m.type->md5.c_str(); }
  static const char* value() { return "*"; }
};
template <>
struct DataType<panoptes::io::ros::RawMessage> {
  static const char* value(const panoptes::io::ros::RawMessage& m) { return m.type->name.c_str(); }
  static const char* value() { return "*"; }
};
template <>
struct Definition<panoptes::io::ros::RawMessage> {
  static const char* value(const panoptes::io::ros::RawMessage& m) { return m.type->definition.c_str(); }
};
}  // namespace ros::message_traits

namespace ros::serialization {
template <>
struct Serializer<panoptes::io::ros::RawMessage> {
  template <typename Stream>
  static void write(Stream& stream, const panoptes::io::ros::RawMessage& m) {
    std::memcpy(stream.advance(uint32_t(m.bytes->size())), m.bytes->data(), m.bytes->size());
  }
  static uint32_t serializedLength(const panoptes::io::ros::RawMessage& m) { return uint32_t(m.bytes->size()); }
};
}  // namespace ros::serialization

namespace panoptes::io::ros {
namespace {

namespace fs = std::filesystem;

int64_t Ns(const ::ros::Time& t) { return int64_t(t.sec) * 1'000'000'000 + t.nsec; }

// The bag's own layout, read before rosbag opens it, for errors that name a byte: the version
// line, the bag header record (op 0x03: index_pos), and the chunk info records (op 0x06) of the
// index, which give each chunk's offset and time span.
struct ChunkSpan {
  uint64_t pos = 0;
  int64_t start_ns = 0, end_ns = 0;
};

class Layout {
 public:
  explicit Layout(const std::string& path) : path_(path), f_(path, std::ios::binary), size_(fs::file_size(path)) {}

  std::vector<ChunkSpan> Probe() {
    char version[13];
    PANOPTES_INPUT_CHECK(f_.read(version, 13) && std::memcmp(version, "#ROSBAG V2.0\n", 13) == 0, path_,
                         "not a ROS 1 bag of format 2.0 (its first line is not '#ROSBAG V2.0')");
    const auto header = Record(13);
    PANOPTES_INPUT_CHECK(header && Op(*header) == 0x03, path_, "byte 13: no bag header record");
    const uint64_t index = Field<uint64_t>(*header, "index_pos").value_or(0);
    PANOPTES_INPUT_CHECK(index != 0, path_, "unindexed (its recording did not close: `rosbag reindex` repairs it)");
    PANOPTES_INPUT_CHECK(index < size_, path_, "truncated: its index should start at byte " << index << " but the file ends at byte "
                                                 << size_ << " (a recording cut off: `rosbag reindex` repairs it)");
    std::vector<ChunkSpan> chunks;
    for (uint64_t at = index; at < size_;) {
      const auto r = Record(at);
      PANOPTES_INPUT_CHECK(r, path_, "byte " << at << ": a record of the index runs past the end of the file (" << size_ << " bytes)");
      if (Op(*r) == 0x06) {
        ChunkSpan c;
        c.pos = Field<uint64_t>(*r, "chunk_pos").value_or(0);
        c.start_ns = Time(*r, "start_time"), c.end_ns = Time(*r, "end_time");
        chunks.push_back(c);
      }
      at = r->next;
    }
    return chunks;
  }

 private:
  struct Rec {
    std::map<std::string, std::string> fields;
    uint64_t next = 0;
  };
  std::optional<Rec> Record(uint64_t at) {
    auto u32 = [&](uint64_t pos) -> std::optional<uint32_t> {
      uint32_t v;
      f_.clear();
      f_.seekg(std::streamoff(pos));
      if (pos + 4 > size_ || !f_.read(reinterpret_cast<char*>(&v), 4)) return std::nullopt;
      return v;
    };
    const auto header_len = u32(at);
    if (!header_len || at + 4 + *header_len + 4 > size_) return std::nullopt;
    std::string h(*header_len, '\0');
    f_.read(h.data(), std::streamsize(h.size()));
    Rec r;
    for (size_t p = 0; p + 4 <= h.size();) {
      uint32_t len;
      std::memcpy(&len, h.data() + p, 4);
      if (len > h.size() - p - 4) return std::nullopt;
      const std::string field = h.substr(p + 4, len);
      const size_t eq = field.find('=');
      if (eq != std::string::npos) r.fields[field.substr(0, eq)] = field.substr(eq + 1);
      p += 4 + len;
    }
    const auto data_len = u32(at + 4 + *header_len);
    if (!data_len || at + 8 + *header_len + *data_len > size_) return std::nullopt;
    r.next = at + 8 + *header_len + *data_len;
    return r;
  }
  static int Op(const Rec& r) {
    const auto it = r.fields.find("op");
    return it == r.fields.end() || it->second.size() != 1 ? -1 : uint8_t(it->second[0]);
  }
  template <typename T>
  static std::optional<T> Field(const Rec& r, const char* name) {
    const auto it = r.fields.find(name);
    if (it == r.fields.end() || it->second.size() != sizeof(T)) return std::nullopt;
    T v;
    std::memcpy(&v, it->second.data(), sizeof v);
    return v;
  }
  static int64_t Time(const Rec& r, const char* name) {
    const auto v = Field<uint64_t>(r, name).value_or(0);
    return int64_t(v & 0xFFFFFFFFu) * 1'000'000'000 + int64_t(v >> 32);
  }
  std::string path_;
  std::ifstream f_;
  uint64_t size_;
};

}  // namespace

struct BagReader::Impl {
  rosbag::Bag bag;
  std::vector<ChunkSpan> chunks;
  // "chunk at byte N" for a message recorded at t (the chunks whose span holds it).
  std::string Where(int64_t t_ns) const {
    std::string at;
    for (const auto& c : chunks)
      if (c.start_ns <= t_ns && t_ns <= c.end_ns) at += (at.empty() ? "" : " or ") + std::to_string(c.pos);
    return at.empty() ? std::string("a message") : "the chunk at byte " + at;
  }
};

BagReader::BagReader(const std::string& path) : path_(path), impl_(std::make_unique<Impl>()) {
  PANOPTES_INPUT_CHECK(fs::is_regular_file(path), path, "cannot open (no such file)");
  impl_->chunks = Layout(path).Probe();
  try {
    impl_->bag.open(path, rosbag::bagmode::Read);
    rosbag::View view(impl_->bag);
    std::map<std::string, BagTopic> topics;
    for (const rosbag::ConnectionInfo* c : view.getConnections()) {
      auto& t = topics[c->topic];
      PANOPTES_INPUT_CHECK(t.type.empty() || t.type == c->datatype, path,
                           "topic " << c->topic << " has messages of two types (" << t.type << ", " << c->datatype << ")");
      t.topic = c->topic, t.type = c->datatype, t.md5 = c->md5sum;
      rosbag::View one(impl_->bag, rosbag::TopicQuery(c->topic));
      t.messages = one.size();
      if (t.messages) t.first_record_ns = Ns(one.getBeginTime()), t.last_record_ns = Ns(one.getEndTime());
    }
    for (auto& [name, t] : topics) topics_.push_back(std::move(t));
  } catch (const rosbag::BagException& e) {
    throw InputError(path, std::string("rosbag: ") + e.what());
  }
}

BagReader::~BagReader() = default;

void BagReader::ForEach(const std::set<std::string>& topics, const std::function<void(const BagMessage&)>& f) const {
  std::map<std::string, const BagTopic*> by_name;
  for (const auto& t : topics_) by_name[t.topic] = &t;
  std::optional<rosbag::View> view;
  if (topics.empty()) view.emplace(impl_->bag);
  else view.emplace(impl_->bag, rosbag::TopicQuery(std::vector<std::string>(topics.begin(), topics.end())));
  BagMessage m;
  for (const rosbag::MessageInstance& instance : *view) {
    m.topic = by_name.at(instance.getTopic());
    m.record_ns = Ns(instance.getTime());
    try {
      m.bytes.resize(instance.size());
      ::ros::serialization::OStream s(m.bytes.data(), uint32_t(m.bytes.size()));
      instance.write(s);
    } catch (const std::exception& e) {
      throw InputError(path_, impl_->Where(m.record_ns) + " (" + m.topic->topic + ", recorded at " + std::to_string(m.record_ns) +
                                  " ns): rosbag: " + e.what());
    }
    f(m);
  }
}

BagCompression ParseBagCompression(const std::string& name, const std::string& where) {
  if (name == "none") return BagCompression::kNone;
  if (name == "bz2") return BagCompression::kBz2;
  if (name == "lz4") return BagCompression::kLz4;
  throw InputError(where, "compression '" + name + "' is not one of none, bz2, lz4");
}

struct BagWriter::Impl {
  rosbag::Bag bag;
  std::string temp;  // written here, renamed to the path by Close()
};

BagWriter::BagWriter(const std::string& path, BagCompression compression) : path_(path), impl_(std::make_unique<Impl>()) {
  const fs::path p(path);
  impl_->temp = (p.parent_path() / ("." + p.filename().string() + ".part")).string();
  try {
    impl_->bag.open(impl_->temp, rosbag::bagmode::Write);
    impl_->bag.setCompression(compression == BagCompression::kBz2   ? rosbag::compression::BZ2
                              : compression == BagCompression::kLz4 ? rosbag::compression::LZ4
                                                                    : rosbag::compression::Uncompressed);
  } catch (const rosbag::BagException& e) {
    throw InputError(path, std::string("cannot write: rosbag: ") + e.what());
  }
}

BagWriter::~BagWriter() {
  // Not closed: a conversion that failed. Its partial bag is removed, never left looking whole.
  try {
    if (impl_->bag.isOpen()) impl_->bag.close();
  } catch (...) {
  }
  std::error_code ignored;
  fs::remove(impl_->temp, ignored);
}

void BagWriter::Write(const std::string& topic, int64_t record_ns, const RosMessageType& type, const std::vector<uint8_t>& bytes) {
  PANOPTES_INPUT_CHECK(record_ns >= 0 && record_ns / 1'000'000'000 <= int64_t(UINT32_MAX), path_,
                       "a record time of " << record_ns << " ns is outside ROS 1's uint32 seconds");
  ::ros::Time t;
  t.sec = uint32_t(record_ns / 1'000'000'000), t.nsec = uint32_t(record_ns % 1'000'000'000);
  try {
    impl_->bag.write(topic, t, RawMessage{&type, &bytes});
  } catch (const rosbag::BagException& e) {
    throw InputError(path_, std::string("write failed: rosbag: ") + e.what());
  }
}

void BagWriter::Close() {
  try {
    impl_->bag.close();
  } catch (const rosbag::BagException& e) {
    throw InputError(path_, std::string("write failed: rosbag: ") + e.what());
  }
  std::error_code ec;
  fs::rename(impl_->temp, path_, ec);
  PANOPTES_INPUT_CHECK(!ec, path_, "cannot be written: " << ec.message());
}

}  // namespace panoptes::io::ros
