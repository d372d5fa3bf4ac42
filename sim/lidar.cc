#include "sim/lidar.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <vector>

#include "core/common/counter_rng.h"
#include "core/common/error.h"
#include "core/common/units.h"

namespace panoptes::sim {
namespace {


// Lidar-frame direction at azimuth az (clockwise from +y) and elevation el.
Eigen::Vector3d Direction(double az, double el) {
  return Eigen::Vector3d(std::cos(el) * std::sin(az), std::cos(el) * std::cos(az), std::sin(el));
}

}  // namespace

bool Vlp16Model::IsValid(std::string* why) const {
  std::ostringstream os;
  if (!(rotation_hz >= 5 && rotation_hz <= 20)) os << "rotation_hz = " << rotation_hz << " must be in [5, 20] (VLP-16)";
  else if (!(range_min_m > 0 && range_max_m > range_min_m)) os << "range [" << range_min_m << ", " << range_max_m << "] m must be 0 < min < max";
  else if (!(range_sigma_m >= 0)) os << "range_sigma_m must be >= 0";
  else if (!(max_incidence_deg > 0 && max_incidence_deg < 90)) os << "max_incidence_deg must be in (0, 90)";
  else if (!(divergence_h_rad >= 0 && divergence_v_rad >= 0 && divergence_h_rad < 0.05 && divergence_v_rad < 0.05))
    os << "divergences must be in [0, 0.05) rad";
  else if (!(return_separation_m > 0)) os << "return_separation_m must be > 0";
  else return true;
  if (why) *why = os.str();
  return false;
}

rig::LidarScan SimulateVlp16Scan(const EmbreeScene& scene, const geometry::Pose& T_world_lidar, const Vlp16Model& m,
                                 uint64_t seed, uint64_t scan_index, int64_t t0_ns, const std::string& sensor) {
  return SimulateVlp16Scan(scene, [&T_world_lidar](int64_t) { return T_world_lidar; }, m, seed, scan_index, t0_ns, sensor);
}

rig::LidarScan SimulateVlp16Scan(const EmbreeScene& scene, const std::function<geometry::Pose(int64_t t_ns)>& T_world_lidar_at,
                                 const Vlp16Model& m, uint64_t seed, uint64_t scan_index, int64_t t0_ns, const std::string& sensor) {
  std::string why;
  PANOPTES_INPUT_CHECK(m.IsValid(&why), "lidar model", why);
  rig::LidarScan scan;
  scan.t_ns = t0_ns;
  scan.sensor = sensor;
  const CounterRng rng(seed, CounterRng::StreamId(sensor + "/vlp16_noise"));
  const int cycles = int(std::floor(1e6 / (m.rotation_hz * kVlp16CyclePeriodUs)));
  const double omega = 2 * M_PI * m.rotation_hz;  // rad/s
  // Footprint: centre and the four edge midpoints of the divergence ellipse, equal energy.
  const std::array<std::pair<double, double>, 5> spot = {{{0, 0}, {0.5, 0}, {-0.5, 0}, {0, 0.5}, {0, -0.5}}};
  struct Hit {
    double t, energy, cos_inc;
    int mesh;
  };
  std::vector<Hit> hits;
  for (int c = 0; c < cycles; ++c) {
    const geometry::Pose T_world_lidar = T_world_lidar_at(t0_ns + std::llround(c * kVlp16CyclePeriodUs * 1e3));
    const Eigen::Vector3f org = T_world_lidar.translation().cast<float>();
    const Eigen::Matrix3d R = T_world_lidar.linear();
    for (int k = 0; k < 16; ++k) {
      const double t_us = c * kVlp16CyclePeriodUs + k * kVlp16FiringPeriodUs;
      const double az = omega * t_us * 1e-6, el = kVlp16ElevationDeg[k] * kDeg;
      hits.clear();
      const int rays = (m.divergence_h_rad > 0 || m.divergence_v_rad > 0) ? 5 : 1;
      for (int j = 0; j < rays; ++j) {
        const Eigen::Vector3f dir =
            (R * Direction(az + spot[j].first * m.divergence_h_rad, el + spot[j].second * m.divergence_v_rad)).normalized().cast<float>();
        SurfaceHit h;
        if (!scene.Intersect(org, dir, 0.0f, float(m.range_max_m * 1.2), &h)) continue;
        const double cos_inc = std::abs(double(h.normal.dot(dir)));
        if (h.t < m.range_min_m || h.t > m.range_max_m || cos_inc < std::cos(m.max_incidence_deg * kDeg)) continue;
        hits.push_back({double(h.t), cos_inc / (double(h.t) * h.t), cos_inc, h.mesh});
      }
      if (hits.empty()) continue;
      // Returns: hits grouped by distance; each return's range is its energy-weighted mean.
      std::sort(hits.begin(), hits.end(), [](const Hit& a, const Hit& b) { return a.t < b.t; });
      struct Return {
        double range = 0, energy = 0, cos_inc = 0;
        int mesh = -1;
      };
      std::vector<Return> returns;
      for (size_t i = 0; i < hits.size(); ++i) {
        if (i == 0 || hits[i].t - hits[i - 1].t > m.return_separation_m) returns.push_back({});
        auto& r = returns.back();
        r.range += hits[i].t * hits[i].energy;  // sum(t e), normalised below
        r.energy += hits[i].energy;
        r.cos_inc = std::max(r.cos_inc, hits[i].cos_inc);
        if (r.mesh < 0) r.mesh = hits[i].mesh;
      }
      for (auto& r : returns) r.range /= r.energy;
      std::vector<const Return*> keep;
      const auto strongest = std::max_element(returns.begin(), returns.end(), [](const Return& a, const Return& b) { return a.energy < b.energy; });
      if (m.mode == ReturnMode::kStrongest) keep = {&*strongest};
      else if (m.mode == ReturnMode::kLast) keep = {&returns.back()};
      else {
        // Dual (the VLP-16 manual): the last return and the strongest, or the second strongest
        // where the last is the strongest.
        keep = {&returns.back()};
        const Return* other = &*strongest;
        if (other == &returns.back() && returns.size() > 1)
          other = &*std::max_element(returns.begin(), returns.end() - 1, [](const Return& a, const Return& b) { return a.energy < b.energy; });
        if (other != &returns.back()) keep.push_back(other);
      }
      for (size_t i = 0; i < keep.size(); ++i) {
        const Return& r = *keep[i];
        const double sigma = m.range_sigma_m * (1 + r.range / m.range_max_m) / std::max(r.cos_inc, 0.05);
        const double range = r.range + sigma * rng.Normal(scan_index, uint64_t(c) * 16 + k, i);
        if (range < m.range_min_m || range > m.range_max_m) continue;
        const auto& mat = scene.scene().MaterialOf(scene.scene().meshes[r.mesh]);
        rig::LidarPoint p;
        p.xyz = (range * Direction(az, el)).cast<float>();
        p.intensity = float(std::clamp(std::round(100.0 * mat.swir_reflectance * r.cos_inc), 0.0, 100.0));
        p.ring = uint16_t(Vlp16Ring(k));
        p.t_ns = t0_ns + int64_t(std::llround(t_us * 1e3));
        scan.points.push_back(p);
      }
    }
  }
  return scan;
}

}  // namespace panoptes::sim
