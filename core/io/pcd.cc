#include "core/io/pcd.h"

#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <vector>

#include "core/common/error.h"

namespace panoptes::io {
namespace {

#pragma pack(push, 1)
struct PcdPoint {
  float x, y, z, intensity;
  uint16_t ring;
  double t;
};
#pragma pack(pop)
static_assert(sizeof(PcdPoint) == 26);

constexpr char kFields[] = "FIELDS x y z intensity ring t";
constexpr char kSize[] = "SIZE 4 4 4 4 2 8";
constexpr char kType[] = "TYPE F F F F U F";
constexpr char kCount[] = "COUNT 1 1 1 1 1 1";

}  // namespace

void WritePcd(const std::string& path, const rig::LidarScan& scan) {
  std::ofstream f(path, std::ios::binary);
  PANOPTES_INPUT_CHECK(f.good(), path, "cannot open for writing");
  const size_t n = scan.points.size();
  f << "# .PCD v0.7 - Point Cloud Data file format\n"
    << "# panoptes scan t0_ns=" << scan.t_ns << " sensor=" << (scan.sensor.empty() ? "lidar" : scan.sensor) << "\n"
    << "VERSION 0.7\n" << kFields << "\n" << kSize << "\n" << kType << "\n" << kCount << "\n"
    << "WIDTH " << n << "\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " << n << "\nDATA binary\n";
  std::vector<PcdPoint> body(n);
  for (size_t i = 0; i < n; ++i) {
    const auto& p = scan.points[i];
    body[i] = {p.xyz.x(), p.xyz.y(), p.xyz.z(), p.intensity, p.ring, double(p.t_ns - scan.t_ns) * 1e-9};
  }
  f.write(reinterpret_cast<const char*>(body.data()), std::streamsize(n * sizeof(PcdPoint)));
  PANOPTES_INPUT_CHECK(f.good(), path, "write failed");
}

void WriteScanCsv(const std::string& path, const rig::LidarScan& scan) {
  std::ofstream f(path);
  PANOPTES_INPUT_CHECK(f.good(), path, "cannot open for writing");
  f << "# panoptes scan t0_ns=" << scan.t_ns << " sensor=" << (scan.sensor.empty() ? "lidar" : scan.sensor) << "\n"
    << "x_m,y_m,z_m,intensity,ring,t_s\n";
  char row[160];
  for (const auto& p : scan.points) {
    std::snprintf(row, sizeof row, "%.9g,%.9g,%.9g,%.9g,%u,%.9f\n", double(p.xyz.x()), double(p.xyz.y()), double(p.xyz.z()),
                  double(p.intensity), unsigned(p.ring), double(p.t_ns - scan.t_ns) * 1e-9);
    f << row;
  }
  PANOPTES_INPUT_CHECK(f.good(), path, "write failed");
}

rig::LidarScan ReadPcd(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  PANOPTES_INPUT_CHECK(f.good(), path, "cannot open");
  rig::LidarScan scan;
  bool have_t0 = false;
  std::string line;
  size_t points = 0;
  int lineno = 0;
  // Header: comments, then exactly these keys in this order.
  const std::vector<std::string> keys = {"VERSION", "FIELDS", "SIZE", "TYPE", "COUNT", "WIDTH", "HEIGHT", "VIEWPOINT", "POINTS", "DATA"};
  size_t k = 0;
  while (k < keys.size()) {
    PANOPTES_INPUT_CHECK(std::getline(f, line) && line.size() < 4096, path, "line " << lineno + 1 << ": the header ends early (after " << (k ? keys[k - 1] : "nothing") << ")");
    ++lineno;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (!line.empty() && line[0] == '#') {
      // "# panoptes scan t0_ns=... sensor=..."
      std::istringstream js(line.substr(1));
      std::string w0, w1, a, b;
      js >> w0 >> w1 >> a >> b;
      if (w0 == "panoptes" && w1 == "scan") {
        PANOPTES_INPUT_CHECK(a.rfind("t0_ns=", 0) == 0 && b.rfind("sensor=", 0) == 0, path, "line " << lineno << ": malformed panoptes comment");
        try {
          size_t used = 0;
          scan.t_ns = std::stoll(a.substr(6), &used);
          PANOPTES_INPUT_CHECK(used == a.size() - 6, path, "line " << lineno << ": t0_ns is not an integer");
        } catch (const std::logic_error&) {
          throw InputError(path, "line " + std::to_string(lineno) + ": t0_ns is not an integer");
        }
        scan.sensor = b.substr(7);
        have_t0 = true;
      }
      continue;
    }
    std::istringstream is(line);
    std::string key;
    is >> key;
    PANOPTES_INPUT_CHECK(key == keys[k], path, "line " << lineno << ": expected " << keys[k] << ", got '" << key << "'");
    auto expect = [&](const char* want) {
      PANOPTES_INPUT_CHECK(line == want, path, "line " << lineno << ": '" << line << "' (this reader takes '" << want << "')");
    };
    if (key == "VERSION") PANOPTES_INPUT_CHECK(line == "VERSION 0.7" || line == "VERSION .7", path, "line " << lineno << ": version must be 0.7");
    else if (key == "FIELDS") expect(kFields);
    else if (key == "SIZE") expect(kSize);
    else if (key == "TYPE") expect(kType);
    else if (key == "COUNT") expect(kCount);
    else if (key == "HEIGHT") expect("HEIGHT 1");
    else if (key == "DATA") expect("DATA binary");
    else if (key == "WIDTH" || key == "POINTS") {
      long long v = -1;
      std::string rest;
      PANOPTES_INPUT_CHECK((is >> v) && !(is >> rest) && v >= 0 && v < (1LL << 31), path, "line " << lineno << ": bad " << key);
      if (key == "WIDTH") points = size_t(v);
      else PANOPTES_INPUT_CHECK(size_t(v) == points, path, "line " << lineno << ": POINTS " << v << " differs from WIDTH " << points);
    }
    ++k;
  }
  PANOPTES_INPUT_CHECK(have_t0, path, "no '# panoptes scan t0_ns=... sensor=...' comment before the header (not a panoptes scan)");
  std::vector<PcdPoint> body(points);
  f.read(reinterpret_cast<char*>(body.data()), std::streamsize(points * sizeof(PcdPoint)));
  PANOPTES_INPUT_CHECK(size_t(f.gcount()) == points * sizeof(PcdPoint), path,
                       "the body holds " << f.gcount() / sizeof(PcdPoint) << " of " << points << " points (truncated)");
  scan.points.resize(points);
  for (size_t i = 0; i < points; ++i) {
    // The packed fields by value: a reference to one would be misaligned (UBSan).
    const float x = body[i].x, y = body[i].y, z = body[i].z, intensity = body[i].intensity;
    const uint16_t ring = body[i].ring;
    const double t = body[i].t;
    PANOPTES_INPUT_CHECK(std::isfinite(x) && std::isfinite(y) && std::isfinite(z) && std::isfinite(intensity) &&
                             std::isfinite(t) && std::abs(t) < 1e3,
                         path, "point " << i << ": a coordinate, the intensity or the time is not finite (or |t| >= 1000 s)");
    auto& p = scan.points[i];
    p.xyz = Eigen::Vector3f(x, y, z);
    p.intensity = intensity;
    p.ring = ring;
    p.t_ns = scan.t_ns + int64_t(std::llround(t * 1e9));
  }
  return scan;
}

}  // namespace panoptes::io
