// The VLP-16 against analytic geometry and its datasheet: firing times and order, rings,
// azimuth step, ranges on a plane and a sphere to the configured noise, range limits, and dual
// returns at an edge.
#include "sim/lidar.h"

#include <cmath>
#include <set>

#include <gtest/gtest.h>

#include "core/common/error.h"

namespace panoptes::sim {
namespace {

// A wall y = d (in front of the lidar), 400 m wide, 100 m tall.
scenes::Mesh Wall(float d, float x0 = -200, float x1 = 200) {
  scenes::Mesh m;
  m.positions = {{x0, d, -50}, {x1, d, -50}, {x1, d, 50}, {x0, d, 50}};
  m.indices = {0, 1, 2, 0, 2, 3};
  return m;
}

// An icosphere-like UV sphere of radius r about the origin (dense, so facets are flat to ~mm).
scenes::Mesh Sphere(float r, int stacks, int slices) {
  scenes::Mesh m;
  for (int i = 0; i <= stacks; ++i)
    for (int j = 0; j < slices; ++j) {
      const double th = M_PI * i / stacks, ph = 2 * M_PI * j / slices;
      m.positions.push_back(r * Eigen::Vector3f(float(std::sin(th) * std::cos(ph)), float(std::sin(th) * std::sin(ph)), float(std::cos(th))));
    }
  for (int i = 0; i < stacks; ++i)
    for (int j = 0; j < slices; ++j) {
      const uint32_t a = i * slices + j, b = i * slices + (j + 1) % slices, c = a + slices, d = b + slices;
      m.indices.insert(m.indices.end(), {a, b, c, b, d, c});
    }
  return m;
}

TEST(Vlp16, FiringTimesRingsAndAzimuthFollowTheDatasheet) {
  scenes::Scene s;
  s.meshes = {Sphere(20, 400, 800)};
  const EmbreeScene scene(s);
  Vlp16Model m;
  m.divergence_h_rad = m.divergence_v_rad = 0;
  const auto scan = SimulateVlp16Scan(scene, geometry::Pose::Identity(), m, 1, 0, 1000, "lidar0");
  const int cycles = int(1e6 / (10 * kVlp16CyclePeriodUs));  // 1808 at 10 Hz
  ASSERT_EQ(scan.points.size(), size_t(cycles) * 16);
  std::set<int> rings;
  for (size_t i = 0; i < scan.points.size(); ++i) {
    const auto& p = scan.points[i];
    const int c = int(i / 16), k = int(i % 16);
    const double t_us = c * kVlp16CyclePeriodUs + k * kVlp16FiringPeriodUs;
    EXPECT_EQ(p.t_ns, 1000 + std::llround(t_us * 1e3));
    EXPECT_NEAR(std::asin(p.xyz.z() / p.xyz.norm()) * 180 / M_PI, kVlp16ElevationDeg[k], 1e-3);
    EXPECT_EQ(p.ring, (kVlp16ElevationDeg[k] + 15) / 2);
    rings.insert(p.ring);
  }
  EXPECT_EQ(rings.size(), 16u);
  // Azimuth step per cycle: 360 deg x 10 Hz x 55.296 us = 0.199 deg.
  const auto& a = scan.points[0].xyz, &b = scan.points[16].xyz;
  const double step = std::atan2(b.x(), b.y()) - std::atan2(a.x(), a.y());
  EXPECT_NEAR(step * 180 / M_PI, 360 * 10 * kVlp16CyclePeriodUs * 1e-6, 1e-6);
}

// A sphere about the lidar: normal incidence everywhere, so every range is r + N(0, sigma0 (1 +
// r / range_max)); mean within 4 standard errors, sd within 5 %.
TEST(Vlp16, SphereRangesHaveTheConfiguredNoise) {
  scenes::Scene s;
  const float r = 20;
  s.meshes = {Sphere(r, 600, 1200)};
  const EmbreeScene scene(s);
  Vlp16Model m;
  m.divergence_h_rad = m.divergence_v_rad = 0;
  const auto scan = SimulateVlp16Scan(scene, geometry::Pose::Identity(), m, 2, 0, 0, "lidar0");
  const double sigma = m.range_sigma_m * (1 + r / m.range_max_m);
  double sum = 0, sq = 0;
  for (const auto& p : scan.points) {
    const double e = p.xyz.norm() - r;
    sum += e;
    sq += e * e;
  }
  const double n = double(scan.points.size()), mean = sum / n, sd = std::sqrt(sq / n - mean * mean);
  EXPECT_LT(std::abs(mean), 4 * sigma / std::sqrt(n) + 2e-4);  // + the facets' sagitta
  EXPECT_NEAR(sd / sigma, 1.0, 0.05);
}

// A wall at 10 m: every point on the plane within noise growing as 1 / cos(incidence); none
// beyond the grazing limit; a wall beyond range_max gives nothing.
TEST(Vlp16, WallPointsLieOnThePlane) {
  for (float d : {10.0f, 150.0f}) {
    scenes::Scene s;
    s.meshes = {Wall(d)};
    s.materials = {scenes::Material{}};
    s.meshes[0].material = 0;
    const EmbreeScene scene(s);
    Vlp16Model m;
    const auto scan = SimulateVlp16Scan(scene, geometry::Pose::Identity(), m, 3, 0, 0, "lidar0");
    if (d > m.range_max_m) {
      EXPECT_TRUE(scan.points.empty());
      continue;
    }
    ASSERT_GT(scan.points.size(), 1000u);
    double sq = 0;
    for (const auto& p : scan.points) {
      const Eigen::Vector3d u = p.xyz.cast<double>().normalized();
      const double cos_inc = u.y();
      ASSERT_GT(cos_inc, std::cos(m.max_incidence_deg * M_PI / 180) - 1e-3);
      const double range = d / cos_inc;
      const double sigma = m.range_sigma_m * (1 + range / m.range_max_m) / cos_inc;
      sq += std::pow((p.xyz.norm() - range) / sigma, 2);
      EXPECT_LE(p.intensity, 100.0f);
      EXPECT_NEAR(p.intensity, std::round(100 * 0.5 * cos_inc), 1.0);  // default SWIR reflectance 0.5
    }
    // Normalised residuals have unit variance (the footprint's spread on a tilted wall adds a
    // little at grazing incidence).
    EXPECT_NEAR(std::sqrt(sq / scan.points.size()), 1.0, 0.1);
  }
}

// At the edge of a near wall in front of a far one, the footprint splits: dual mode reports
// both returns where strongest reports one.
TEST(Vlp16, DualReturnsAtAnEdge) {
  scenes::Scene s;
  s.meshes = {Wall(5, -200, 0.3f), Wall(30)};
  const EmbreeScene scene(s);
  Vlp16Model m;
  m.mode = ReturnMode::kStrongest;
  const auto strongest = SimulateVlp16Scan(scene, geometry::Pose::Identity(), m, 4, 0, 0, "lidar0");
  m.mode = ReturnMode::kDual;
  const auto dual = SimulateVlp16Scan(scene, geometry::Pose::Identity(), m, 4, 0, 0, "lidar0");
  EXPECT_GT(dual.points.size(), strongest.points.size());
  EXPECT_LT(dual.points.size(), strongest.points.size() + 200);  // only along the edge
}

TEST(Vlp16, BadModelIsRefused) {
  scenes::Scene s;
  s.meshes = {Wall(10)};
  const EmbreeScene scene(s);
  Vlp16Model m;
  m.rotation_hz = 30;
  EXPECT_THROW(SimulateVlp16Scan(scene, geometry::Pose::Identity(), m, 1, 0, 0, "lidar0"), InputError);
}

}  // namespace
}  // namespace panoptes::sim
