// The laser rangefinder against analytic geometry: a plane (noise statistics), a sphere
// (noiseless, to the facet sagitta), edges (mixed returns), sky and range limits.
#include "sim/rangefinder.h"

#include <cmath>

#include <gtest/gtest.h>

namespace panoptes::sim {
namespace {

scenes::Mesh Quad(float z, float x0, float x1) {
  scenes::Mesh m;
  m.positions = {{x0, -50, z}, {x1, -50, z}, {x1, 50, z}, {x0, 50, z}};
  m.indices = {0, 1, 2, 0, 2, 3};
  return m;
}

// UV sphere of radius r centred at c with a vertex on its -z pole (toward the sensor).
scenes::Mesh Sphere(const Eigen::Vector3f& c, float r, int stacks, int slices) {
  scenes::Mesh m;
  for (int i = 0; i <= stacks; ++i) {
    const double th = M_PI * i / stacks;
    for (int j = 0; j < slices; ++j) {
      const double ph = 2 * M_PI * j / slices;
      m.positions.push_back(c + r * Eigen::Vector3f(float(std::sin(th) * std::cos(ph)), float(std::sin(th) * std::sin(ph)),
                                                    float(-std::cos(th))));
    }
  }
  for (int i = 0; i < stacks; ++i)
    for (int j = 0; j < slices; ++j) {
      const uint32_t a = i * slices + j, b = i * slices + (j + 1) % slices, c2 = a + slices, d = b + slices;
      m.indices.insert(m.indices.end(), {a, c2, b, b, c2, d});
    }
  return m;
}

geometry::Pose Beam(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir) {
  geometry::Pose T = geometry::Pose::Identity();
  T.linear() = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), dir.normalized()).toRotationMatrix();
  T.translation() = origin;
  return T;
}

// Perpendicular plane at d: 2000 readings average to d within 4 standard errors and scatter
// with the configured sigma (within 3 standard errors of a sd: sigma / sqrt(2 n)).
TEST(Rangefinder, PlaneReadingsHaveTheConfiguredNoise) {
  for (double d : {0.5, 5.0, 30.0}) {
    scenes::Scene s;
    s.meshes = {Quad(float(d), -50, 50)};
    const EmbreeScene scene(s);
    const RangefinderModel m;
    const int n = 2000;
    double sum = 0, sq = 0;
    for (int i = 0; i < n; ++i) {
      const auto r = MeasureRange(scene, geometry::Pose::Identity(), m, 7, uint64_t(i), i, "range0");
      ASSERT_TRUE(r.valid);
      sum += r.range_m;
      sq += r.range_m * r.range_m;
    }
    const double mean = sum / n, sd = std::sqrt(sq / n - mean * mean);
    // The spot's outer rays meet the plane at d / cos(theta): their share lifts the mean by
    // < d (1 / cos(0.3 mrad) - 1) = 4.5e-8 d.
    EXPECT_NEAR(mean, d, 4 * m.noise_sigma_m / std::sqrt(n) + 5e-8 * d) << d;
    EXPECT_NEAR(sd, m.noise_sigma_m, 3 * m.noise_sigma_m / std::sqrt(2.0 * n)) << d;
  }
}

// Noiseless readings of a sphere (radius 1 m, 10 m away) against the ray-sphere distance, along
// the axis and off it: within the facet sagitta r (1 - cos(pi / stacks)) of the triangulation.
TEST(Rangefinder, SphereMatchesTheAnalyticDistance) {
  const Eigen::Vector3f c(0, 0, 10);
  const float radius = 1;
  const int stacks = 256;
  scenes::Scene s;
  s.meshes = {Sphere(c, radius, stacks, 512)};
  const EmbreeScene scene(s);
  RangefinderModel m;
  m.noise_sigma_m = 0;
  m.divergence_rad = 0;  // one ray: the analytic distance is of that ray
  const double sagitta = radius * (1 - std::cos(M_PI / stacks)) * 2;
  for (double off : {0.0, 0.2, 0.5, 0.8}) {
    const Eigen::Vector3d o(0, 0, 0), dir = Eigen::Vector3d(off / 10, 0.3 * off / 10, 1).normalized();
    // |o + t dir - c| = r: t = b - sqrt(b^2 - |c|^2 + r^2), b = dir . c.
    const double b = dir.dot(c.cast<double>()), t = b - std::sqrt(b * b - c.cast<double>().squaredNorm() + radius * radius);
    const auto r = MeasureRange(scene, Beam(o, dir), m, 1, 0, 0, "range0");
    ASSERT_TRUE(r.valid) << off;
    EXPECT_NEAR(r.range_m, t, sagitta) << off;
  }
}

// A spot straddling an edge returns between the near and far surfaces (mixed return); a beam
// well inside the near surface returns it.
TEST(Rangefinder, EdgesGiveMixedReturns) {
  scenes::Scene s;
  s.meshes = {Quad(2, 0, 50), Quad(4, -50, 50)};
  const EmbreeScene scene(s);
  RangefinderModel m;
  m.noise_sigma_m = 0;
  m.divergence_rad = 0.01;  // a wide spot: 2 cm at 2 m
  const auto inside = MeasureRange(scene, Beam({0.5, 0, 0}, {0, 0, 1}), m, 1, 0, 0, "range0");
  EXPECT_NEAR(inside.range_m, 2.0, 1e-4);
  const auto edge = MeasureRange(scene, Beam({0, 0, 0}, {0, 0, 1}), m, 1, 0, 0, "range0");
  ASSERT_TRUE(edge.valid);
  EXPECT_GT(edge.range_m, 2.0 + 1e-3);
  EXPECT_LT(edge.range_m, 4.0 - 1e-3);
}

TEST(Rangefinder, NoReturnOnSkyOrOutsideTheRange) {
  scenes::Scene s;
  s.meshes = {Quad(70, -500, 500), Quad(0.03f, 5, 6)};
  const EmbreeScene scene(s);
  const RangefinderModel m;
  RangefinderTruth truth;
  const auto far = MeasureRange(scene, geometry::Pose::Identity(), m, 1, 0, 0, "range0", &truth);
  EXPECT_FALSE(far.valid);  // 70 m > 60 m
  EXPECT_NEAR(truth.centre_range_m, 70, 1e-3);
  EXPECT_FALSE(MeasureRange(scene, Beam({5.5, 0, 0}, {0, 0, 1}), m, 1, 0, 0, "range0").valid);  // 3 cm < 5 cm
  EXPECT_FALSE(MeasureRange(scene, Beam({0, 0, 0}, {0, 0, -1}), m, 1, 0, 0, "range0").valid);   // sky
  // Counter-based: the same key gives the same reading, another index another one.
  scenes::Scene p;
  p.meshes = {Quad(3, -50, 50)};
  const EmbreeScene plane(p);
  const auto a = MeasureRange(plane, geometry::Pose::Identity(), m, 9, 4, 0, "range0");
  const auto b = MeasureRange(plane, geometry::Pose::Identity(), m, 9, 4, 0, "range0");
  const auto c = MeasureRange(plane, geometry::Pose::Identity(), m, 9, 5, 0, "range0");
  EXPECT_EQ(a.range_m, b.range_m);
  EXPECT_NE(a.range_m, c.range_m);
}

}  // namespace
}  // namespace panoptes::sim
