#include "core/io/ros/ros_messages.h"

#include <boost/uuid/detail/md5.hpp>
#include <boost/version.hpp>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <set>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/common/error.h"

namespace panoptes::io::ros {
namespace {

// ---- Definitions: each type once, as its constants and fields ----

struct FieldSpec {
  std::string type, name;  // type: a builtin ("uint8[]", "float64[9]") or a message type ("std_msgs/Header")
};
struct TypeSpec {
  std::string name;
  std::vector<std::string> constants;  // "uint8 INFRARED=1"
  std::vector<FieldSpec> fields;
};

const std::vector<TypeSpec>& Specs() {
  static const std::vector<TypeSpec> specs = {
      {"std_msgs/Header", {}, {{"uint32", "seq"}, {"time", "stamp"}, {"string", "frame_id"}}},
      {"std_msgs/String", {}, {{"string", "data"}}},
      {"geometry_msgs/Quaternion", {}, {{"float64", "x"}, {"float64", "y"}, {"float64", "z"}, {"float64", "w"}}},
      {"geometry_msgs/Vector3", {}, {{"float64", "x"}, {"float64", "y"}, {"float64", "z"}}},
      {"sensor_msgs/PointField",
       {"uint8 INT8=1", "uint8 UINT8=2", "uint8 INT16=3", "uint8 UINT16=4", "uint8 INT32=5", "uint8 UINT32=6", "uint8 FLOAT32=7",
        "uint8 FLOAT64=8"},
       {{"string", "name"}, {"uint32", "offset"}, {"uint8", "datatype"}, {"uint32", "count"}}},
      {"sensor_msgs/Image",
       {},
       {{"std_msgs/Header", "header"}, {"uint32", "height"}, {"uint32", "width"}, {"string", "encoding"}, {"uint8", "is_bigendian"},
        {"uint32", "step"}, {"uint8[]", "data"}}},
      {"sensor_msgs/CompressedImage", {}, {{"std_msgs/Header", "header"}, {"string", "format"}, {"uint8[]", "data"}}},
      {"sensor_msgs/Imu",
       {},
       {{"std_msgs/Header", "header"}, {"geometry_msgs/Quaternion", "orientation"}, {"float64[9]", "orientation_covariance"},
        {"geometry_msgs/Vector3", "angular_velocity"}, {"float64[9]", "angular_velocity_covariance"},
        {"geometry_msgs/Vector3", "linear_acceleration"}, {"float64[9]", "linear_acceleration_covariance"}}},
      {"sensor_msgs/PointCloud2",
       {},
       {{"std_msgs/Header", "header"}, {"uint32", "height"}, {"uint32", "width"}, {"sensor_msgs/PointField[]", "fields"},
        {"bool", "is_bigendian"}, {"uint32", "point_step"}, {"uint32", "row_step"}, {"uint8[]", "data"}, {"bool", "is_dense"}}},
      {"sensor_msgs/Range",
       {"uint8 ULTRASOUND=0", "uint8 INFRARED=1"},
       {{"std_msgs/Header", "header"}, {"uint8", "radiation_type"}, {"float32", "field_of_view"}, {"float32", "min_range"},
        {"float32", "max_range"}, {"float32", "range"}}},
      {"velodyne_msgs/VelodynePacket", {}, {{"time", "stamp"}, {"uint8[1206]", "data"}}},
      {"velodyne_msgs/VelodyneScan", {}, {{"std_msgs/Header", "header"}, {"velodyne_msgs/VelodynePacket[]", "packets"}}},
  };
  return specs;
}

std::string BaseType(const std::string& type) { return type.substr(0, type.find('[')); }
bool IsMessageType(const std::string& type) { return BaseType(type).find('/') != std::string::npos; }

const TypeSpec& Spec(const std::string& name) {
  for (const auto& s : Specs())
    if (s.name == name) return s;
  PANOPTES_CHECK(false);
  std::abort();
}

std::string Md5Hex(const std::string& text) {
  boost::uuids::detail::md5 h;
  h.process_bytes(text.data(), text.size());
  boost::uuids::detail::md5::digest_type d;
  // The byte order below is Boost 1.74's (Debian 12): four words; later Boosts hand out bytes.
  static_assert(std::is_same_v<boost::uuids::detail::md5::digest_type, unsigned int[4]>, "check Md5Hex's byte order for this Boost");
  h.get_digest(d);
  const auto* bytes = reinterpret_cast<const uint8_t*>(&d);
  std::string hex;
  char b[3];
  for (size_t i = 0; i < sizeof d; ++i) {
    // Boost 1.74 keeps the digest as four host-order words of the big-endian bytes.
    std::snprintf(b, sizeof b, "%02x", bytes[(i & ~size_t(3)) + 3 - (i & 3)]);
    hex += b;
  }
  return hex;
}

// genmsg's MD5 text: the constants, then each field as "type name", a message-typed field as
// "<its type's MD5> name" (without the array brackets).
std::string Md5Of(const TypeSpec& s) {
  std::string text;
  for (const auto& c : s.constants) text += c + "\n";
  for (const auto& f : s.fields) text += (IsMessageType(f.type) ? Md5Of(Spec(BaseType(f.type))) : f.type) + " " + f.name + "\n";
  if (!text.empty()) text.pop_back();
  return Md5Hex(text);
}

std::string Lines(const TypeSpec& s) {
  std::string text;
  for (const auto& c : s.constants) text += c + "\n";
  for (const auto& f : s.fields) text += (f.type == "std_msgs/Header" ? "Header" : f.type) + " " + f.name + "\n";
  return text;
}

void Dependencies(const TypeSpec& s, std::vector<std::string>* order) {
  for (const auto& f : s.fields)
    if (IsMessageType(f.type) && std::find(order->begin(), order->end(), BaseType(f.type)) == order->end()) {
      order->push_back(BaseType(f.type));
      Dependencies(Spec(BaseType(f.type)), order);
    }
}

std::map<std::string, RosMessageType> MakeTypes() {
  std::map<std::string, RosMessageType> types;
  for (const auto& s : Specs()) {
    std::string def = Lines(s);
    std::vector<std::string> deps;
    Dependencies(s, &deps);
    for (const auto& d : deps) def += std::string(80, '=') + "\nMSG: " + d + "\n" + Lines(Spec(d));
    types[s.name] = {s.name, def, Md5Of(s)};
  }
  return types;
}

const std::map<std::string, RosMessageType>& Types() {
  static const auto types = MakeTypes();
  return types;
}

// ---- The serialization ----

class Reader {
 public:
  Reader(const std::vector<uint8_t>& b, const std::string& what) : p_(b.data()), n_(b.size()), what_(what) {}
  const uint8_t* Take(size_t k) {
    PANOPTES_INPUT_CHECK(k <= n_ - at_, what_, "ends at byte " << n_ << " inside a field that needs " << k << " more from byte " << at_);
    const uint8_t* q = p_ + at_;
    at_ += k;
    return q;
  }
  template <typename T>
  T Get() {
    T v;
    std::memcpy(&v, Take(sizeof v), sizeof v);  // little-endian, as the host (x86-64, arm64)
    return v;
  }
  // A variable array's count, checked against the bytes left (each element at least `bytes`).
  uint32_t Count(size_t element_bytes) {
    const uint32_t k = Get<uint32_t>();
    PANOPTES_INPUT_CHECK(element_bytes == 0 || k <= (n_ - at_) / element_bytes, what_,
                         "an array of " << k << " elements at byte " << at_ - 4 << " exceeds the message's " << n_ << " bytes");
    return k;
  }
  std::string String() {
    const uint32_t k = Count(1);
    const uint8_t* q = Take(k);
    return {reinterpret_cast<const char*>(q), k};
  }
  int64_t Time() {
    const uint32_t sec = Get<uint32_t>(), nsec = Get<uint32_t>();
    PANOPTES_INPUT_CHECK(nsec < 1'000'000'000u, what_, "a time with " << nsec << " ns (at most 999999999)");
    return int64_t(sec) * 1'000'000'000 + nsec;
  }
  RosHeader Header() {
    RosHeader h;
    h.seq = Get<uint32_t>();
    h.stamp_ns = Time();
    h.frame_id = String();
    return h;
  }
  Eigen::Vector3d Vector3() {
    Eigen::Vector3d v;
    for (int i = 0; i < 3; ++i) v[i] = Get<double>();
    return v;
  }
  void End() { PANOPTES_INPUT_CHECK(at_ == n_, what_, (n_ - at_) << " bytes left after its last field"); }
  size_t at() const { return at_; }
  const std::string& what() const { return what_; }

 private:
  const uint8_t* p_;
  size_t n_, at_ = 0;
  const std::string& what_;
};

class Writer {
 public:
  template <typename T>
  void Put(T v) {
    const size_t at = b_.size();
    b_.resize(at + sizeof v);
    std::memcpy(b_.data() + at, &v, sizeof v);
  }
  void Bytes(const void* p, size_t k) { b_.insert(b_.end(), static_cast<const uint8_t*>(p), static_cast<const uint8_t*>(p) + k); }
  void String(const std::string& s) { Put(uint32_t(s.size())), Bytes(s.data(), s.size()); }
  void Time(int64_t t_ns) {
    PANOPTES_INPUT_CHECK(t_ns >= 0 && t_ns / 1'000'000'000 <= int64_t(UINT32_MAX), "ROS time",
                         t_ns << " ns is outside ROS 1's uint32 seconds since 1970");
    Put(uint32_t(t_ns / 1'000'000'000)), Put(uint32_t(t_ns % 1'000'000'000));
  }
  void Header(const RosHeader& h) { Put(h.seq), Time(h.stamp_ns), String(h.frame_id); }
  void Vector3(const Eigen::Vector3d& v) { for (int i = 0; i < 3; ++i) Put(v[i]); }
  std::vector<uint8_t> Done() { return std::move(b_); }

 private:
  std::vector<uint8_t> b_;
};

constexpr uint8_t kInt8 = 1, kUint8 = 2, kInt16 = 3, kUint16 = 4, kInt32 = 5, kUint32 = 6, kFloat32 = 7, kFloat64 = 8;

size_t PointFieldBytes(uint8_t type) {
  switch (type) {
    case kInt8: case kUint8: return 1;
    case kInt16: case kUint16: return 2;
    case kInt32: case kUint32: case kFloat32: return 4;
    case kFloat64: return 8;
  }
  return 0;
}

double PointFieldValue(const uint8_t* p, uint8_t type) {
  switch (type) {
    case kInt8: return double(*reinterpret_cast<const int8_t*>(p));
    case kUint8: return double(*p);
    case kInt16: { int16_t v; std::memcpy(&v, p, 2); return v; }
    case kUint16: { uint16_t v; std::memcpy(&v, p, 2); return v; }
    case kInt32: { int32_t v; std::memcpy(&v, p, 4); return v; }
    case kUint32: { uint32_t v; std::memcpy(&v, p, 4); return v; }
    case kFloat32: { float v; std::memcpy(&v, p, 4); return v; }
    case kFloat64: { double v; std::memcpy(&v, p, 8); return v; }
  }
  return NAN;
}

struct PointFieldAt {
  uint32_t offset = 0;
  uint8_t type = 0;
  bool Present() const { return type != 0; }
};

}  // namespace

const RosMessageType* FindRosType(const std::string& name) {
  const auto it = Types().find(name);
  return it == Types().end() ? nullptr : &it->second;
}

const RosMessageType& RosType(const std::string& name) {
  const auto* t = FindRosType(name);
  PANOPTES_CHECK(t != nullptr);
  return *t;
}

RosHeader DecodeHeaderOf(const std::vector<uint8_t>& bytes, const std::string& what) { return Reader(bytes, what).Header(); }

rig::ImageFrame DecodeImage(const std::vector<uint8_t>& bytes, const std::string& sensor, const std::string& what) {
  Reader r(bytes, what);
  const RosHeader h = r.Header();
  const uint32_t height = r.Get<uint32_t>(), width = r.Get<uint32_t>();
  const std::string encoding = r.String();
  const bool big_endian = r.Get<uint8_t>() != 0;
  const uint32_t step = r.Get<uint32_t>();
  const uint32_t size = r.Count(1);
  const uint8_t* data = r.Take(size);
  r.End();
  // Encodings as sensor_msgs/image_encodings.h names them; Bayer patterns as cv_bridge maps them.
  struct Layout {
    int type;
    int convert;  // cv::cvtColor code to BGR, or -1
  };
  static const std::map<std::string, Layout> layouts = {
      {"mono8", {CV_8UC1, -1}}, {"8UC1", {CV_8UC1, -1}}, {"mono16", {CV_16UC1, -1}}, {"16UC1", {CV_16UC1, -1}},
      {"bgr8", {CV_8UC3, -1}}, {"8UC3", {CV_8UC3, -1}}, {"rgb8", {CV_8UC3, cv::COLOR_RGB2BGR}},
      {"bgra8", {CV_8UC4, cv::COLOR_BGRA2BGR}}, {"rgba8", {CV_8UC4, cv::COLOR_RGBA2BGR}},
      {"bayer_rggb8", {CV_8UC1, cv::COLOR_BayerBG2BGR}}, {"bayer_bggr8", {CV_8UC1, cv::COLOR_BayerRG2BGR}},
      {"bayer_gbrg8", {CV_8UC1, cv::COLOR_BayerGR2BGR}}, {"bayer_grbg8", {CV_8UC1, cv::COLOR_BayerGB2BGR}},
      {"bayer_rggb16", {CV_16UC1, cv::COLOR_BayerBG2BGR}}, {"bayer_bggr16", {CV_16UC1, cv::COLOR_BayerRG2BGR}},
      {"bayer_gbrg16", {CV_16UC1, cv::COLOR_BayerGR2BGR}}, {"bayer_grbg16", {CV_16UC1, cv::COLOR_BayerGB2BGR}}};
  const auto it = layouts.find(encoding);
  PANOPTES_INPUT_CHECK(it != layouts.end(), what, "image encoding '" << encoding << "' is not one panoptes reads (mono8, mono16, bgr8, rgb8, bgra8, rgba8, bayer_*8, bayer_*16)");
  PANOPTES_INPUT_CHECK(width > 0 && height > 0 && width <= 65536 && height <= 65536, what, "image of " << width << "x" << height << " pixels");
  const size_t row_bytes = size_t(width) * CV_ELEM_SIZE(it->second.type);
  PANOPTES_INPUT_CHECK(step >= row_bytes && uint64_t(step) * height <= size, what,
                       "step " << step << " x " << height << " rows does not fit " << width << " pixels of " << encoding << " in " << size << " bytes");
  cv::Mat image(int(height), int(width), it->second.type);
  for (uint32_t y = 0; y < height; ++y) std::memcpy(image.ptr(int(y)), data + size_t(y) * step, row_bytes);
  if (big_endian && image.elemSize1() == 2)
    for (int y = 0; y < image.rows; ++y) {
      auto* q = image.ptr<uint16_t>(y);
      for (int x = 0; x < image.cols * image.channels(); ++x) q[x] = uint16_t((q[x] >> 8) | (q[x] << 8));
    }
  if (it->second.convert >= 0) cv::cvtColor(image, image, it->second.convert);
  return {h.stamp_ns, sensor, image, {}};
}

rig::ImageFrame DecodeCompressedImage(const std::vector<uint8_t>& bytes, const std::string& sensor, const std::string& what) {
  Reader r(bytes, what);
  const RosHeader h = r.Header();
  const std::string format = r.String();
  const uint32_t size = r.Count(1);
  const uint8_t* data = r.Take(size);
  r.End();
  PANOPTES_INPUT_CHECK(format.find("compressedDepth") == std::string::npos, what, "compressedDepth images are not camera frames");
  cv::Mat image;
  try {
    image = cv::imdecode(cv::Mat(1, int(size), CV_8UC1, const_cast<uint8_t*>(data)), cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception&) {
    image.release();
  }
  PANOPTES_INPUT_CHECK(!image.empty(), what, "its " << size << " bytes of '" << format << "' do not decode as an image");
  if (image.channels() == 4) cv::cvtColor(image, image, cv::COLOR_BGRA2BGR);
  return {h.stamp_ns, sensor, image, {}};
}

rig::ImuSample DecodeImu(const std::vector<uint8_t>& bytes, const std::string& what) {
  Reader r(bytes, what);
  rig::ImuSample s;
  s.t_ns = r.Header().stamp_ns;
  r.Take(4 * 8 + 9 * 8);  // orientation and its covariance: the attitude is panoptes' own to estimate
  s.gyro = r.Vector3();
  r.Take(9 * 8);
  s.accel = r.Vector3();
  r.Take(9 * 8);
  r.End();
  PANOPTES_INPUT_CHECK(s.gyro.allFinite() && s.accel.allFinite(), what, "a non-finite angular velocity or acceleration");
  return s;
}

rig::LidarScan DecodePointCloud2(const std::vector<uint8_t>& bytes, const std::string& sensor, const std::string& what, size_t* skipped) {
  Reader r(bytes, what);
  const RosHeader h = r.Header();
  const uint32_t height = r.Get<uint32_t>(), width = r.Get<uint32_t>();
  std::map<std::string, PointFieldAt> fields;
  for (uint32_t k = r.Count(13), i = 0; i < k; ++i) {
    const std::string name = r.String();
    PointFieldAt f;
    f.offset = r.Get<uint32_t>();
    f.type = r.Get<uint8_t>();
    r.Get<uint32_t>();  // count
    PANOPTES_INPUT_CHECK(PointFieldBytes(f.type) > 0, what, "field '" << name << "' has datatype " << int(f.type) << " (1-8 exist)");
    fields[name] = f;
  }
  const bool big_endian = r.Get<uint8_t>() != 0;
  const uint32_t point_step = r.Get<uint32_t>(), row_step = r.Get<uint32_t>();
  const uint32_t size = r.Count(1);
  const uint8_t* data = r.Take(size);
  r.Get<uint8_t>();  // is_dense
  r.End();
  PANOPTES_INPUT_CHECK(!big_endian, what, "a big-endian cloud");
  auto field = [&](std::initializer_list<const char*> names) {
    for (const char* n : names)
      if (auto it = fields.find(n); it != fields.end()) {
        PANOPTES_INPUT_CHECK(it->second.offset + PointFieldBytes(it->second.type) <= point_step, what,
                             "field '" << n << "' at byte " << it->second.offset << " lies beyond the point's " << point_step << " bytes");
        return it->second;
      }
    return PointFieldAt{};
  };
  const PointFieldAt x = field({"x"}), y = field({"y"}), z = field({"z"}), intensity = field({"intensity", "reflectivity"}),
                     ring = field({"ring", "laser_id"}), t_rel = field({"t", "time", "time_offset"}), t_rel_ns = field({"offset_time"}),
                     t_abs = field({"timestamp"}), t_sec = field({"time_sec"}), t_nsec = field({"time_nsec"});
  PANOPTES_INPUT_CHECK(x.Present() && y.Present() && z.Present(), what, "a cloud without x, y and z fields");
  PANOPTES_INPUT_CHECK(uint64_t(point_step) * width <= row_step && uint64_t(row_step) * height <= size, what,
                       width << "x" << height << " points of " << point_step << " bytes (rows of " << row_step << ") do not fit " << size << " bytes");
  rig::LidarScan scan{h.stamp_ns, sensor, {}};
  scan.points.reserve(size_t(width) * height);
  size_t holes = 0;
  for (uint32_t row = 0; row < height; ++row)
    for (uint32_t col = 0; col < width; ++col) {
      const uint8_t* p = data + size_t(row) * row_step + size_t(col) * point_step;
      rig::LidarPoint q;
      q.xyz = Eigen::Vector3f(float(PointFieldValue(p + x.offset, x.type)), float(PointFieldValue(p + y.offset, y.type)),
                              float(PointFieldValue(p + z.offset, z.type)));
      if (!q.xyz.allFinite()) {
        ++holes;
        continue;
      }
      if (intensity.Present()) q.intensity = float(PointFieldValue(p + intensity.offset, intensity.type));
      if (ring.Present()) q.ring = uint16_t(std::clamp(PointFieldValue(p + ring.offset, ring.type), 0.0, 65535.0));
      q.t_ns = h.stamp_ns;
      // A time field in floating point is seconds; in an integer type nanoseconds (Ouster's t).
      auto ns = [&](const PointFieldAt& f, bool absolute) {
        const double v = PointFieldValue(p + f.offset, f.type);
        const double t = f.type == kFloat32 || f.type == kFloat64 ? v * 1e9 : v;
        PANOPTES_INPUT_CHECK(std::isfinite(t) && std::abs(t) < 9e18, what, "a point's time field holds " << v);
        return absolute ? int64_t(std::llround(t)) : q.t_ns + int64_t(std::llround(t));
      };
      if (t_sec.Present() && t_nsec.Present())
        q.t_ns = int64_t(PointFieldValue(p + t_sec.offset, t_sec.type)) * 1'000'000'000 + int64_t(PointFieldValue(p + t_nsec.offset, t_nsec.type));
      else if (t_abs.Present())
        q.t_ns = ns(t_abs, true);
      else if (t_rel_ns.Present())
        q.t_ns = ns(t_rel_ns, false);
      else if (t_rel.Present())
        q.t_ns = ns(t_rel, false);
      scan.points.push_back(q);
    }
  // A scan starts at its header stamp or at its earliest return, whichever is earlier (drivers
  // stamp a cloud at its first or its last packet).
  for (const auto& p : scan.points) scan.t_ns = std::min(scan.t_ns, p.t_ns);
  if (skipped) *skipped = holes;
  return scan;
}

rig::RangeReading DecodeRange(const std::vector<uint8_t>& bytes, const std::string& sensor, const std::string& what) {
  Reader r(bytes, what);
  rig::RangeReading g;
  g.sensor = sensor;
  g.t_ns = r.Header().stamp_ns;
  r.Get<uint8_t>();  // radiation type
  r.Get<float>();    // field of view
  const float lo = r.Get<float>(), hi = r.Get<float>(), range = r.Get<float>();
  r.End();
  g.valid = std::isfinite(range) && range >= lo && range <= hi;
  g.range_m = g.valid ? double(range) : 0.0;
  return g;
}

std::vector<VelodynePacket> DecodeVelodyneScan(const std::vector<uint8_t>& bytes, const std::string& what, RosHeader* header) {
  Reader r(bytes, what);
  const RosHeader h = r.Header();
  if (header) *header = h;
  std::vector<VelodynePacket> packets(r.Count(8 + 1206));
  for (auto& p : packets) {
    p.stamp_ns = r.Time();
    const uint8_t* d = r.Take(1206);
    p.data.assign(d, d + 1206);
  }
  r.End();
  return packets;
}

std::string DecodeString(const std::vector<uint8_t>& bytes, const std::string& what) {
  Reader r(bytes, what);
  std::string s = r.String();
  r.End();
  return s;
}

std::vector<uint8_t> EncodeImage(const rig::ImageFrame& f) {
  const int type = f.image.type();
  const char* encoding = type == CV_8UC1 ? "mono8" : type == CV_16UC1 ? "mono16" : type == CV_8UC3 ? "bgr8" : nullptr;
  PANOPTES_INPUT_CHECK(encoding, f.sensor, "a frame of " << f.image.channels() << " channels of " << f.image.elemSize1() * 8
                                                         << "-bit has no sensor_msgs/Image encoding panoptes writes");
  Writer w;
  w.Header({0, f.t_ns, f.sensor});
  w.Put(uint32_t(f.image.rows)), w.Put(uint32_t(f.image.cols));
  w.String(encoding);
  w.Put(uint8_t(0));
  const size_t row = size_t(f.image.cols) * f.image.elemSize();
  w.Put(uint32_t(row));
  w.Put(uint32_t(row * f.image.rows));
  for (int y = 0; y < f.image.rows; ++y) w.Bytes(f.image.ptr(y), row);
  return w.Done();
}

std::vector<uint8_t> EncodeImu(const rig::ImuSample& s, const std::string& frame_id) {
  Writer w;
  w.Header({0, s.t_ns, frame_id});
  for (double q : {0.0, 0.0, 0.0, 1.0}) w.Put(q);
  w.Put(-1.0);  // orientation_covariance[0] = -1: no orientation estimate (sensor_msgs/Imu)
  for (int i = 1; i < 9; ++i) w.Put(0.0);
  w.Vector3(s.gyro);
  for (int i = 0; i < 9; ++i) w.Put(0.0);  // covariance unknown
  w.Vector3(s.accel);
  for (int i = 0; i < 9; ++i) w.Put(0.0);
  return w.Done();
}

std::vector<uint8_t> EncodePointCloud2(const rig::LidarScan& scan) {
  Writer w;
  w.Header({0, scan.t_ns, scan.sensor});
  const uint32_t n = uint32_t(scan.points.size());
  w.Put(uint32_t(1)), w.Put(n);
  struct F {
    const char* name;
    uint32_t offset;
    uint8_t type;
  };
  const F fields[] = {{"x", 0, kFloat32}, {"y", 4, kFloat32}, {"z", 8, kFloat32}, {"intensity", 12, kFloat32}, {"ring", 16, kUint16}, {"t", 18, kFloat64}};
  w.Put(uint32_t(std::size(fields)));
  for (const auto& f : fields) w.String(f.name), w.Put(f.offset), w.Put(f.type), w.Put(uint32_t(1));
  w.Put(uint8_t(0));
  w.Put(uint32_t(26)), w.Put(uint32_t(26 * n));
  w.Put(uint32_t(26 * n));
  for (const auto& p : scan.points) {
    w.Put(p.xyz.x()), w.Put(p.xyz.y()), w.Put(p.xyz.z()), w.Put(p.intensity), w.Put(p.ring);
    w.Put(double(p.t_ns - scan.t_ns) * 1e-9);  // as the PCD keeps it
  }
  w.Put(uint8_t(1));  // dense: every point finite
  return w.Done();
}

std::vector<uint8_t> EncodeRange(const rig::RangeReading& g, float min_range_m, float max_range_m) {
  Writer w;
  w.Header({0, g.t_ns, g.sensor});
  w.Put(uint8_t(1));  // INFRARED
  w.Put(0.0f);        // field of view: a laser's beam
  w.Put(min_range_m), w.Put(max_range_m);
  w.Put(g.valid ? float(g.range_m) : std::numeric_limits<float>::infinity());
  return w.Done();
}

std::vector<uint8_t> EncodeVelodyneScan(const RosHeader& header, const std::vector<VelodynePacket>& packets) {
  Writer w;
  w.Header(header);
  w.Put(uint32_t(packets.size()));
  for (const auto& p : packets) {
    PANOPTES_INPUT_CHECK(p.data.size() == 1206, "velodyne_msgs/VelodynePacket", "a packet of " << p.data.size() << " bytes (1206)");
    w.Time(p.stamp_ns);
    w.Bytes(p.data.data(), p.data.size());
  }
  return w.Done();
}

std::vector<uint8_t> EncodeString(const std::string& text) {
  Writer w;
  w.String(text);
  return w.Done();
}

}  // namespace panoptes::io::ros
