#include "core/pano/delaunay.h"

#include <cmath>
#include <limits>
#include <random>
#include <set>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

namespace panoptes::pano {
namespace {

double Cross(const cv::Point2d& a, const cv::Point2d& b, const cv::Point2d& c) { return (b - a).cross(c - a); }

// The Delaunay properties, checked by brute force: every triangle turns one way and is not flat;
// no point lies inside a triangle's circumcircle (on it within rounding: cocircular points); the
// triangles tile the points' convex hull (their areas sum to its area, and their number is
// Euler's 2 n - 2 - h for n distinct points, h of them on the hull's boundary).
void ExpectDelaunay(const std::vector<cv::Point2d>& p, const std::vector<std::array<int, 3>>& tris, size_t distinct, size_t on_hull) {
  double area = 0;
  for (const auto& t : tris) {
    const cv::Point2d &a = p[size_t(t[0])], &b = p[size_t(t[1])], &c = p[size_t(t[2])];
    const double cr = Cross(a, b, c);
    ASSERT_LT(cr, 0) << t[0] << " " << t[1] << " " << t[2];  // counter-clockwise as the image shows it (y down)
    area -= cr / 2;
    const double d = 2 * Cross(a, b, c), bl = (b - a).dot(b - a), cl = (c - a).dot(c - a);
    const cv::Point2d o(a.x + ((c.y - a.y) * bl - (b.y - a.y) * cl) / d, a.y + ((b.x - a.x) * cl - (c.x - a.x) * bl) / d);
    const double r2 = (a - o).dot(a - o);
    for (const auto& q : p) ASSERT_GE((q - o).dot(q - o), r2 * (1 - 1e-9)) << "a point inside the circumcircle of " << t[0] << " " << t[1] << " " << t[2];
  }
  std::vector<cv::Point2f> pf(p.begin(), p.end()), hull;
  cv::convexHull(pf, hull);
  EXPECT_NEAR(area, cv::contourArea(hull), 1e-6 * area);
  EXPECT_EQ(tris.size(), 2 * distinct - 2 - on_hull);
}

TEST(Delaunay, RandomPointsAreTriangulatedAsDelaunay) {
  std::mt19937 g(11);
  std::uniform_real_distribution<double> U(-300, 1300);
  std::vector<cv::Point2d> p(700);
  for (auto& q : p) q = {U(g), U(g)};
  std::vector<cv::Point2f> pf(p.begin(), p.end()), hull;
  cv::convexHull(pf, hull);
  ExpectDelaunay(p, DelaunayTriangles(p), p.size(), hull.size());
}

// A grid (every cell's four corners on one circle, many points on the hull's edges) with every
// third point repeated: each position's first point is the vertex.
TEST(Delaunay, AGridWithRepeatsIsTriangulatedOncePerPosition) {
  std::vector<cv::Point2d> p;
  for (int y = 0; y < 12; ++y)
    for (int x = 0; x < 17; ++x) p.emplace_back(x * 7.5, y * 5.0);
  const size_t distinct = p.size();
  for (size_t i = 0; i < distinct; i += 3) p.push_back(p[i]);
  const auto tris = DelaunayTriangles(p);
  for (const auto& t : tris)
    for (int v : t) ASSERT_LT(size_t(v), distinct);
  ExpectDelaunay(p, tris, distinct, 2 * (17 + 12) - 4);
}

// Points with a NaN or infinite coordinate among the others: none is a vertex, the rest are
// triangulated as without them.
TEST(Delaunay, NonFinitePointsAreNoVertices) {
  std::mt19937 g(5);
  std::uniform_real_distribution<double> U(0, 100);
  std::vector<cv::Point2d> finite(60), mixed;
  for (auto& q : finite) q = {U(g), U(g)};
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  mixed.push_back({nan, 1});
  for (size_t i = 0; i < finite.size(); ++i) {
    mixed.push_back(finite[i]);
    if (i % 10 == 0) mixed.push_back({i % 20 ? inf : 3.0, i % 20 ? 2.0 : -inf});
  }
  auto as_points = [](const std::vector<cv::Point2d>& p, const std::vector<std::array<int, 3>>& tris) {
    std::set<std::array<double, 6>> out;
    for (const auto& t : tris) out.insert({p[size_t(t[0])].x, p[size_t(t[0])].y, p[size_t(t[1])].x, p[size_t(t[1])].y, p[size_t(t[2])].x, p[size_t(t[2])].y});
    return out;
  };
  const auto tris = DelaunayTriangles(mixed);
  for (const auto& t : tris)
    for (int v : t) ASSERT_TRUE(std::isfinite(mixed[size_t(v)].x) && std::isfinite(mixed[size_t(v)].y));
  EXPECT_EQ(as_points(mixed, tris), as_points(finite, DelaunayTriangles(finite)));
  EXPECT_TRUE(DelaunayTriangles({{nan, 0}, {0, 0}, {1, 0}, {inf, inf}}).empty());
}

TEST(Delaunay, TooFewOrCollinearPointsGiveNone) {
  EXPECT_TRUE(DelaunayTriangles({}).empty());
  EXPECT_TRUE(DelaunayTriangles({{0, 0}, {1, 1}}).empty());
  EXPECT_TRUE(DelaunayTriangles({{2, 3}, {2, 3}, {2, 3}, {2, 3}}).empty());
  std::vector<cv::Point2d> line;
  for (int i = 0; i < 50; ++i) line.emplace_back(3 + 2 * i, 1 - 0.5 * i);
  EXPECT_TRUE(DelaunayTriangles(line).empty());
  line.emplace_back(40, 40);  // one point off the line: a fan
  ExpectDelaunay(line, DelaunayTriangles(line), line.size(), line.size());
}

}  // namespace
}  // namespace panoptes::pano
