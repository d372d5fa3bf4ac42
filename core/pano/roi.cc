#include "core/pano/roi.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <map>
#include <mutex>
#include <sstream>
#include <type_traits>

#include <Eigen/Dense>
#include <opencv2/flann.hpp>
#include <opencv2/imgproc.hpp>

#include "core/common/error.h"
#include "core/common/units.h"
#include "core/pano/bilinear.h"
#include "core/pano/delaunay.h"

namespace panoptes::pano {
namespace {

// The rows of the ROI's image one parallel task takes (the depth's scanline, the blend, a layer's
// native and valid): enough to spread a band's setup, few enough to keep both cores busy.
constexpr int kBandRows = 16;

// The ROI's loops: over both cores (cv::parallel_for_), or serially on a thread inside a
// SerialRoiScope.
thread_local int serial_scopes = 0;
template <class Body>
void ParallelFor(const cv::Range& range, const Body& body) {
  if (serial_scopes > 0) body(range);
  else cv::parallel_for_(range, body);
}

// ROI pixel (u, v)'s unit ray in H, from the ROI's orientation and pinhole.
struct RayMaker {
  explicit RayMaker(const RoiSpec& roi)
      : R(RoiOrientation(roi)), fx(roi.fx()), fy(roi.fy()), cx(roi.width / 2.0 - 0.5), cy(roi.height / 2.0 - 0.5) {}
  Eigen::Vector3d operator()(int u, int v) const { return (R * Eigen::Vector3d((u - cx) / fx, (v - cy) / fy, 1)).normalized(); }
  Eigen::Matrix3d R;
  double fx, fy, cx, cy;
};

// Distance along the unit ray d from e to the plane of triangle (a, b, c); `inside`: whether
// the ray meets it inside the triangle (barycentric test). Non-positive when it does not meet
// it in front.
double RayTriangle(const Eigen::Vector3d& e, const Eigen::Vector3d& d, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                   const Eigen::Vector3d& c, bool* inside) {
  const Eigen::Vector3d n = (b - a).cross(c - a);
  const double den = n.dot(d);
  *inside = false;
  if (std::abs(den) < 1e-12 * n.norm()) return -1;
  const double t = n.dot(a - e) / den;
  const Eigen::Vector3d x = e + t * d;
  // Barycentric coordinates by the sub-triangle areas, signed along n.
  const double n2 = n.squaredNorm();
  const double wa = n.dot((b - x).cross(c - x)) / n2, wb = n.dot((c - x).cross(a - x)) / n2;
  constexpr double kEdge = -1e-9;  // a ray through an edge belongs to both triangles
  *inside = wa >= kEdge && wb >= kEdge && 1 - wa - wb >= kEdge;
  return t;
}

void DepthPaper(const RoiSpec& roi, const std::vector<Eigen::Vector3d>& points, cv::Mat* depth) {
  // The three points nearest in angle to a ray are its three nearest neighbours among the unit
  // directions (the chord grows with the angle): an exact k-d tree query.
  std::vector<Eigen::Vector3d> pts;
  cv::Mat features(0, 3, CV_32F);
  for (const auto& p : points) {
    const Eigen::Vector3d d = p - roi.eye_H;
    if (d.norm() < 1e-6) continue;
    const Eigen::Vector3f u = d.normalized().cast<float>();
    features.push_back(cv::Mat(1, 3, CV_32F, const_cast<float*>(u.data())).clone());
    pts.push_back(p);
  }
  if (pts.size() < 3) return;
  // FLANN's randomised k-d tree draws its splits from std::rand: seeded here, so the tree, and
  // the neighbour among equidistant ones, does not depend on what the process built before
  // (a campaign gives the same trials in any order). std::rand is process-wide: serialised.
  static std::mutex flann_rand;
  std::unique_lock<std::mutex> lock(flann_rand);
  cvflann::seed_random(1);
  cv::flann::Index index(features, cv::flann::KDTreeIndexParams(1), cvflann::FLANN_DIST_L2);
  lock.unlock();
  const RayMaker ray(roi);
  const int n = roi.width * roi.height;
  cv::Mat queries(n, 3, CV_32F);
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d r = ray(i % roi.width, i / roi.width);
    for (int k = 0; k < 3; ++k) queries.at<float>(i, k) = float(r[k]);
  }
  cv::Mat indices, dists;
  index.knnSearch(queries, indices, dists, 3, cv::flann::SearchParams(-1));  // unlimited checks: exact
  for (int i = 0; i < n; ++i) {
    const int* nn = indices.ptr<int>(i);
    bool inside = false;
    const double t = RayTriangle(roi.eye_H, ray(i % roi.width, i / roi.width), pts[size_t(nn[0])], pts[size_t(nn[1])], pts[size_t(nn[2])], &inside);
    if (inside && t > 0) depth->at<double>(i / roi.width, i % roi.width) = t;
  }
}

// A line x = x0 + (v - y0) dx_dy along the ROI's rows (a facet's edge).
struct RowLine {
  double x0, y0, dx_dy;
  double At(double v) const { return x0 + (v - y0) * dx_dy; }
};

// A triangle of the continuous depth (DepthContinuous): its corners in the ROI's image, their
// distances, whether it spans a depth step, its plane, and the edges that end its rows.
struct Facet {
  std::array<cv::Point2d, 3> q;
  std::array<double, 3> dist;
  bool step;
  Eigen::Vector3d n;  // the plane n . (X - eye) = c in the ROI frame
  double c;
  int v0, v1;         // the rows it spans
  // A row v (top.y <= v <= bottom.y) ends on the edge from the top corner to the bottom one and
  // on `upper` (top to middle corner) above the middle corner's y_mid, `lower` (middle to bottom)
  // from it on (for a horizontal one the other stands in: no row lies on its side of y_mid).
  RowLine full, upper, lower;
  double y_mid;
};

// The blocks of pixels a facet's span is filled in (but for the row's last, partial one).
constexpr int kDepthBlock = 8;

// One row's span [ul, ur] of a facet into the row (`width` pixels), block by block: no pixel one
// at a time but in the row's last block. Across a depth step each pixel takes the distance of its
// nearest corner in the image (the first of equals); otherwise the plane gives it: c |r| / (n . r)
// along the pixel's ray r = (x, y, 1), x = (u - cx) / fx (`y`: the row's, `r2y` = 1 + y^2; a plane
// seen edge-on gives none, the row keeps its value). Branch-free, over whole blocks (no scalar
// remainder).
[[gnu::always_inline]] inline void FillFacetSpan(const Facet& f, int v, double y, double r2y, int ul, int ur, double cx, double inv_fx,
                                                 int width, double* row) {
  const int first = ul / kDepthBlock * kDepthBlock, end = std::min(width, (ur / kDepthBlock + 1) * kDepthBlock);  // whole blocks
  if (f.step) {
    const double ey0 = (f.q[0].y - v) * (f.q[0].y - v), ey1 = (f.q[1].y - v) * (f.q[1].y - v), ey2 = (f.q[2].y - v) * (f.q[2].y - v);
    const double x0 = f.q[0].x, x1 = f.q[1].x, x2 = f.q[2].x, D0 = f.dist[0], D1 = f.dist[1], D2 = f.dist[2];  // not aliased by the row
    for (int u = first; u < end; ++u) {
      const double d0 = (x0 - u) * (x0 - u) + ey0, d1 = (x1 - u) * (x1 - u) + ey1, d2 = (x2 - u) * (x2 - u) + ey2;
      const double D = d1 < d0 ? (d2 < d1 ? D2 : D1) : (d2 < d0 ? D2 : D0);
      row[u] = u >= ul && u <= ur ? D : row[u];
    }
    return;
  }
  const double nx = f.n.x(), ny = f.n.y() * y + f.n.z(), c = f.c;
  for (int u = first; u < end; ++u) {
    const double x = (u - cx) * inv_fx, t = c * std::sqrt(r2y + x * x) / (nx * x + ny);
    row[u] = u >= ul && u <= ur && t > 0 && t < std::numeric_limits<double>::infinity() ? t : row[u];
  }
}

// Rows [v0, v1] of the depth from the facets that cross them (`band`: their indices, in order):
// the fallback, then every pixel centre inside a facet (scanline; an edge's pixels take the later
// facet's). Built for AVX-512 and AVX2 too where the processor has them (the same IEEE results:
// no fused multiply-add); one dispatch a band of rows.
__attribute__((target_clones("avx512f", "avx2", "default")))
void ScanFacets(const std::vector<Facet>& facets, const std::vector<int>& band, int v0, int v1, double fallback, double fx, double fy,
                double cx, double cy, cv::Mat* depth) {
  const int W = depth->cols;
  const double inv_fx = 1 / fx;
  for (int v = v0; v <= v1; ++v) {
    double* row = depth->ptr<double>(v);
    const double y = (v - cy) / fy, r2y = 1 + y * y;
    std::fill(row, row + W, fallback);
    for (int i : band) {
      const Facet& f = facets[size_t(i)];
      if (v < f.v0 || v > f.v1) continue;
      const double xa = f.full.At(v), xb = (v < f.y_mid ? f.upper : f.lower).At(v), xl = std::min(xa, xb), xr = std::max(xa, xb);
      const int ul = std::max(0, int(std::ceil(xl - 1e-9))), ur = std::min(W - 1, int(std::floor(xr + 1e-9)));
      if (ul <= ur) FillFacetSpan(f, v, y, r2y, ul, ur, cx, inv_fx, W, row);
    }
  }
}

void DepthContinuous(const RoiSpec& roi, const std::vector<Eigen::Vector3d>& points, double max_edge_rad, double fallback, cv::Mat* depth) {
  // The points' directions in the ROI's image plane (pixels); those behind the eye or nearly
  // sideways drop out.
  const Eigen::Matrix3d R_roi_H = RoiOrientation(roi).transpose();
  const double fx = roi.fx(), fy = roi.fy(), cx = roi.width / 2.0 - 0.5, cy = roi.height / 2.0 - 0.5;
  // The ROI's field, a cone of four planes through the eye (outward normals): a point farther
  // than max_edge from it (n . q > |q| sin(max_edge) for a plane) is no corner of a triangle
  // narrower than that over the ROI. For points in general position every such triangle of
  // all the points is one of those kept (its circumcircle, empty of all, is empty of the kept),
  // so dropping them changes no depth a narrow triangle gives (tests/core/roi_test.cc
  // PruningThePointsKeepsEveryNarrowTrianglesDepth), and a lidar's revolution around the rig
  // triangulates as the ROI's part of it. (Among cocircular points the triangulation's choice
  // of diagonal, and a pixel left to the fallback by a wide triangle, may differ.)
  const double tx = (roi.width / 2.0) / fx, ty = (roi.height / 2.0) / fy;
  const std::array<Eigen::Vector3d, 4> side = {Eigen::Vector3d(1, 0, -tx).normalized(), Eigen::Vector3d(-1, 0, -tx).normalized(),
                                               Eigen::Vector3d(0, 1, -ty).normalized(), Eigen::Vector3d(0, -1, -ty).normalized()};
  const double reach = max_edge_rad < std::acos(-1.0) / 2 ? std::sin(max_edge_rad) : std::numeric_limits<double>::infinity();
  std::vector<Eigen::Vector3d> pts;
  std::vector<cv::Point2d> img;
  for (const auto& p : points) {
    const Eigen::Vector3d q = R_roi_H * (p - roi.eye_H);
    if (!(q.z() > 1e-3 * q.norm()) || std::abs(q.x()) > 50 * q.z() || std::abs(q.y()) > 50 * q.z()) continue;
    const double far = reach * q.norm();
    if (side[0].dot(q) > far || side[1].dot(q) > far || side[2].dot(q) > far || side[3].dot(q) > far) continue;
    img.emplace_back(fx * q.x() / q.z() + cx, fy * q.y() / q.z() + cy);
    pts.push_back(p);
  }
  if (pts.size() < 3) {
    depth->setTo(fallback);
    return;
  }
  const std::vector<std::array<int, 3>> triangles = DelaunayTriangles(img);
  // Each point's distance and direction from the eye.
  std::vector<double> dist(pts.size());
  std::vector<Eigen::Vector3d> dir(pts.size());
  for (size_t i = 0; i < pts.size(); ++i) dist[i] = (pts[i] - roi.eye_H).norm(), dir[i] = (pts[i] - roi.eye_H) / dist[i];
  const double cos_max_edge = std::cos(max_edge_rad);
  // Each triangle once: its corners, whether it spans a depth step, its plane.
  std::vector<Facet> facets;
  facets.reserve(triangles.size());
  for (const auto& id : triangles) {
    Facet f;
    for (int k = 0; k < 3; ++k) f.q[size_t(k)] = img[size_t(id[size_t(k)])], f.dist[size_t(k)] = dist[size_t(id[size_t(k)])];
    // A triangle whose corners' distances differ by more than `kStep` spans a depth step (an
    // edge of a building against what lies behind it): no surface is interpolated across it;
    // each pixel takes its nearest corner's distance (the step falls between the points).
    constexpr double kStep = 1.25;
    f.step = *std::max_element(f.dist.begin(), f.dist.end()) > kStep * *std::min_element(f.dist.begin(), f.dist.end());
    // A triangle wider than `max_edge_rad` bridges a gap in the points (sky between roofs, the
    // field above the lidar's): nothing is known there, the fallback stays.
    bool wide = false;
    for (int k = 0; k < 3; ++k) wide |= dir[size_t(id[size_t(k)])].dot(dir[size_t(id[size_t((k + 1) % 3)])]) < cos_max_edge;
    if (wide) continue;
    // Along the pixel's ray r = ((u - cx) / fx, (v - cy) / fy, 1) the distance is c |r| / (n . r).
    const Eigen::Vector3d n_H = (pts[id[1]] - pts[id[0]]).cross(pts[id[2]] - pts[id[0]]);
    f.n = R_roi_H * n_H;
    f.c = n_H.dot(pts[id[0]] - roi.eye_H);
    std::array<cv::Point2d, 3> by_y = f.q;
    std::sort(by_y.begin(), by_y.end(), [](const cv::Point2d& a, const cv::Point2d& b) { return a.y < b.y; });
    const cv::Point2d &top = by_y[0], &mid = by_y[1], &bottom = by_y[2];
    if (!(top.y < bottom.y)) continue;  // no area (a degenerate triangle of the projection)
    const auto line = [](const cv::Point2d& a, const cv::Point2d& b) { return RowLine{a.x, a.y, (b.x - a.x) / (b.y - a.y)}; };
    f.full = line(top, bottom);
    f.upper = top.y < mid.y ? line(top, mid) : line(mid, bottom);
    f.lower = mid.y < bottom.y ? line(mid, bottom) : f.upper;
    f.y_mid = mid.y;
    // The rows whose centres it spans (the edges' lines are evaluated between their ends only:
    // a nearly horizontal one, extended, would run far along the row).
    f.v0 = std::max(0, int(std::ceil(top.y)));
    f.v1 = std::min(roi.height - 1, int(std::floor(bottom.y)));
    const double xlo = std::min({top.x, mid.x, bottom.x}), xhi = std::max({top.x, mid.x, bottom.x});
    const bool in_columns = xlo - 1e-6 <= roi.width - 1 && xhi + 1e-6 >= 0;  // no pixel centre of the ROI otherwise
    if (f.v0 <= f.v1 && in_columns) facets.push_back(f);
  }
  // Each band of rows' facets.
  const int bands = (roi.height + kBandRows - 1) / kBandRows;
  std::vector<std::vector<int>> in_band(static_cast<size_t>(bands));
  for (size_t i = 0; i < facets.size(); ++i)
    for (int b = facets[i].v0 / kBandRows; b <= facets[i].v1 / kBandRows; ++b) in_band[size_t(b)].push_back(int(i));
  // Scanline, in bands of rows in parallel: every pixel centre inside a facet, once.
  ParallelFor(cv::Range(0, bands), [&](const cv::Range& r) {
    for (int b = r.start; b < r.end; ++b)
      ScanFacets(facets, in_band[size_t(b)], b * kBandRows, std::min(roi.height, (b + 1) * kBandRows) - 1, fallback, fx, fy, cx, cy, depth);
  });
}

}  // namespace

SerialRoiScope::SerialRoiScope() { ++serial_scopes; }
SerialRoiScope::~SerialRoiScope() { --serial_scopes; }

bool RoiSpec::IsValid(std::string* why) const {
  std::ostringstream os;
  if (width < 16 || height < 16 || width > 16384 || height > 16384) os << "size " << width << "x" << height << " must be within 16..16384";
  else if (!(fov_w_deg > 0.1 && fov_w_deg < 170 && fov_h_deg > 0.1 && fov_h_deg < 170)) os << "field of view must be within (0.1, 170) deg";
  else if (!(std::abs(look_el_deg) <= 90 && std::isfinite(look_az_deg))) os << "elevation must be within -90..90 deg";
  else if (!eye_H.allFinite()) os << "eye position is not finite";
  else return true;
  if (why) *why = os.str();
  return false;
}

double RoiSpec::fx() const { return width / (2 * std::tan(fov_w_deg * kDeg / 2)); }
double RoiSpec::fy() const { return height / (2 * std::tan(fov_h_deg * kDeg / 2)); }

Eigen::Vector3d RoiPixelRay(const RoiSpec& roi, double u, double v) {
  const double x_uv = (2 * (u + 0.5) / roi.width - 1) * std::tan(roi.fov_w_deg * kDeg / 2);
  const double y_uv = -(2 * (v + 0.5) / roi.height - 1) * std::tan(roi.fov_h_deg * kDeg / 2);
  return {x_uv, -y_uv, 1};
}

Eigen::Matrix3d RoiOrientation(const RoiSpec& roi) {
  // Azimuth turns z toward +x (about +y, which points down); elevation lifts it toward -y.
  return (Eigen::AngleAxisd(roi.look_az_deg * kDeg, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(roi.look_el_deg * kDeg, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

Eigen::Matrix3d HorizonToReference(const Eigen::Matrix3d& R_world_imu, const Eigen::Matrix3d& R_ref_imu) {
  const Eigen::Matrix3d R_world_ref = R_world_imu * R_ref_imu.transpose();
  const Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
  Eigen::Vector3d z = R_world_ref.col(2) - R_world_ref.col(2).dot(up) * up;  // the heading, level
  if (z.norm() < 1e-9) z = -R_world_ref.col(1) + R_world_ref.col(1).dot(up) * up;  // looking straight up or down
  z.normalize();
  const Eigen::Vector3d y = -up, x = y.cross(z);
  Eigen::Matrix3d R_world_H;
  R_world_H << x, y, z;
  return R_world_ref.transpose() * R_world_H;
}

cv::Mat RoiDepth(const RoiSpec& roi, const std::vector<Eigen::Vector3d>& points_H, DepthMethod method, double fallback_m,
                 double max_edge_deg) {
  cv::Mat depth;
  RoiDepthInto(roi, points_H, method, fallback_m, max_edge_deg, &depth);
  return depth;
}

void RoiDepthInto(const RoiSpec& roi, const std::vector<Eigen::Vector3d>& points_H, DepthMethod method, double fallback_m,
                  double max_edge_deg, cv::Mat* depth) {
  std::string why;
  PANOPTES_INPUT_CHECK(roi.IsValid(&why), "roi", why);
  depth->create(roi.height, roi.width, CV_64F);
  if (method == DepthMethod::kPaper) {
    depth->setTo(fallback_m);
    DepthPaper(roi, points_H, depth);
  } else {
    DepthContinuous(roi, points_H, max_edge_deg * kDeg, fallback_m, depth);
  }
}

bool LayerOptions::IsValid(std::string* why) const {
  std::ostringstream os;
  if (grid < 1 || grid > 64) os << "grid must be within 1..64 px";
  else if (!(tolerance_px > 0 && tolerance_px < 10)) os << "tolerance must be within (0, 10) px";
  else return true;
  *why = os.str();
  return false;
}

namespace {

// A camera's view of the ROI's rays (eq. 10-12): pixel (u, v)'s point eye + D d in the camera's
// frame is a + D / |r| M r with r = (x, y, 1) = ((u - cx) / fx, (v - cy) / fy, 1), M = R R_ref_roi and
// a = R eye + t (R, t: the reference frame into the camera's).
struct CameraRays {
  Eigen::Matrix3d M;
  Eigen::Vector3d a;
  void PointAt(double x, double y, double D, double p[3]) const {
    const double s = D / std::sqrt(1 + x * x + y * y);
    for (int r = 0; r < 3; ++r) p[r] = a[r] + s * (M(r, 0) * x + M(r, 1) * y + M(r, 2));
  }
};

// A camera's projection (eq. 11): into its model's domain (its monotone radius; nothing there
// is folded back into the image), and the image, a 32nd of a pixel short of the last column and
// row so that every bilinear sample has its right and lower neighbours.
struct Projector {
  explicit Projector(const camera::CameraModel& m)
      : params(m.params.data()), r2_domain(camera::BrownConrady::MonotoneRadius2(params)), last_u(m.width - 1 - 1.0 / 32),
        last_v(m.height - 1 - 1.0 / 32) {}
  bool InDomain(const double p[3]) const {
    return (p[2] > camera::BrownConrady::kMinDepth) & (p[0] * p[0] + p[1] * p[1] < r2_domain * p[2] * p[2]);
  }
  // The pixel of a point in the domain.
  void Image(const double p[3], double uv[2]) const { camera::BrownConrady::ProjectInFront(params, p, uv); }
  bool InImage(const double uv[2]) const { return (uv[0] >= 0) & (uv[1] >= 0) & (uv[0] <= last_u) & (uv[1] <= last_v); }
  const double* params;
  double r2_domain, last_u, last_v;
};

// n exact map entries of one row at its columns 0, step, 2 step, ... (`x`, `depth`: the row's
// tables from its first column; `y`: the row's): the source pixel each sees, -1 where it sees
// nothing. Branch-free, built for AVX-512 and AVX2 too (the same IEEE results: no fused multiply-add).
__attribute__((target_clones("avx512f", "avx2", "default")))
void ProjectSpan(const CameraRays& c, const Projector& pr, const double* x, double y, const double* depth, int step, int n, float* pu,
                 float* pv) {
  for (int k = 0; k < n; ++k) {
    double p[3], uv[2];
    c.PointAt(x[size_t(k) * step], y, depth[size_t(k) * step], p);
    pr.Image(p, uv);
    const bool in = pr.InDomain(p) & pr.InImage(uv);
    pu[k] = in ? float(uv[0]) : -1.f, pv[k] = in ? float(uv[1]) : -1.f;
  }
}

// n grid nodes of one row at its columns 0, step, 2 step, ... (as ProjectSpan): whether each lies
// in the model's domain, and its pixel uv[2k], uv[2k + 1] (any value where it does not).
// Branch-free, built for AVX-512 and AVX2 too.
__attribute__((target_clones("avx512f", "avx2", "default")))
void ProjectNodes(const CameraRays& c, const Projector& pr, const double* x, double y, const double* depth, int step, int n, double* uv,
                  uint8_t* in_domain) {
  for (int k = 0; k < n; ++k) {
    double p[3];
    c.PointAt(x[size_t(k) * step], y, depth[size_t(k) * step], p);
    pr.Image(p, uv + 2 * size_t(k));
    in_domain[k] = pr.InDomain(p);
  }
}

// Whether 1/z over a cell of nu x nv pixels (w: its top-left corner, rows `stride` apart) departs
// from its corners' bilinear interpolation by more than tol anywhere, or is not finite (NaN
// compares false). Built for AVX-512 and AVX2 too; the default grid's whole cell unrolled.
template <class Size>
[[gnu::always_inline]] inline bool CellRoughOf(const float* w, size_t stride, Size nu, Size nv, float tol) {
  const float w00 = w[0], w10 = w[int(nu)], w01 = w[size_t(nv) * stride], w11 = w[size_t(nv) * stride + size_t(nu)];
  int rough = 0;
  for (int r = 0; r <= int(nv); ++r) {
    const float b = float(r) / float(nv), left = (1 - b) * w00 + b * w01, right = (1 - b) * w10 + b * w11;
    const float step = (right - left) / float(nu);
    const float* row = w + size_t(r) * stride;
    for (int k = 0; k <= int(nu); ++k) rough |= !(std::abs(row[k] - (left + float(k) * step)) <= tol);
  }
  return rough != 0;
}
__attribute__((target_clones("avx512f", "avx2", "default")))
bool CellRough(const float* w, size_t stride, int nu, int nv, float tol) {
  using Eight = std::integral_constant<int, 8>;
  if (nu == 8 && nv == 8) return CellRoughOf(w, stride, Eight(), Eight(), tol);
  return CellRoughOf(w, stride, nu, nv, tol);
}

// One row's 1/z = |r| / D from its distances D along the rays r = (x, y, 1) (b = 1 + y^2,
// a2: each column's x^2). Built for AVX-512 and AVX2 too.
__attribute__((target_clones("avx512f", "avx2", "default")))
void InvDepthRow(float b, const float* a2, const double* depth, int n, float* inv_z) {
  for (int u = 0; u < n; ++u) inv_z[u] = std::sqrt(b + a2[u]) / float(depth[u]);
}

}  // namespace

// The ROI's pinhole, each pixel's point in the reference frame, and the grid of `grid` px whose
// cells are smooth where the surface they show is planar enough. 1/z (z along the ROI's axis)
// is affine in the image for a plane, so its departure from the corners' bilinear
// interpolation, times the farthest camera's distance from the eye (the parallax base) and the
// largest focal length, bounds how far any camera's image moves.
class RoiFrameGeometry::Impl {
 public:
  Impl(const RoiSpec& roi, const Eigen::Matrix3d& R_ref_H, const cv::Mat& depth, const std::vector<RoiSource>& sources,
       const LayerOptions& o)
      : W(roi.width), H(roi.height), g(o.grid), nx(g > 1 ? (W - 1 + g - 1) / g + 1 : W), ny(g > 1 ? (H - 1 + g - 1) / g + 1 : H),
        fx_(roi.fx()), fy_(roi.fy()), cx_(W / 2.0 - 0.5), cy_(H / 2.0 - 0.5), R_ref_roi_(R_ref_H * RoiOrientation(roi)),
        eye_ref_(R_ref_H * roi.eye_H), depth_(depth) {
    std::string why;
    PANOPTES_INPUT_CHECK(roi.IsValid(&why), "roi", why);
    PANOPTES_INPUT_CHECK(o.IsValid(&why), "layer options", why);
    PANOPTES_CHECK_EQ(depth.type(), CV_64F);
    PANOPTES_CHECK_EQ(depth.size(), cv::Size(roi.width, roi.height));
    x_.resize(size_t(W)), y_.resize(size_t(H));
    for (int u = 0; u < W; ++u) x_[size_t(u)] = (u - cx_) / fx_;
    for (int v = 0; v < H; ++v) y_[size_t(v)] = (v - cy_) / fy_;
    for (const auto& s : sources) base_px_ = std::max(base_px_, BasePx(s));
    if (g > 1) {
      for (int i = 0; i + 1 < nx; ++i) inv_width_.push_back(1.0 / (NodeU(i + 1) - NodeU(i)));
      FindSmoothCells(o.tolerance_px);
    }
  }
  // A source this frame's cells hold for: its frame matches its model, and it is no farther
  // from the eye than the geometry's parallax base.
  void Check(const RoiSource& s) const {
    PANOPTES_INPUT_CHECK(!s.image.empty() && s.image.cols == s.model.width && s.image.rows == s.model.height, s.name,
                         "image is " << s.image.cols << "x" << s.image.rows << ", its camera model " << s.model.width << "x" << s.model.height);
    PANOPTES_CHECK_MSG(BasePx(s) <= base_px_, s.name << " is farther from the eye than the cameras the frame's geometry was made for");
  }
  // The rays in a camera whose frame takes reference vectors by R and whose origin is at t.
  CameraRays RaysInto(const Eigen::Matrix3d& R, const Eigen::Vector3d& t) const { return {R * R_ref_roi_, R * eye_ref_ + t}; }
  // Row v's tables from column 0: each column's x = (u - cx) / fx, each pixel's D.
  const double* X() const { return x_.data(); }
  double Y(int v) const { return y_[size_t(v)]; }
  const double* DepthRow(int v) const { return depth_.ptr<double>(v); }
  // Grid nodes at every g-th pixel and at the last; cell (i, j) between nodes i, i + 1 and
  // j, j + 1 holds its pixels up to, not including, its right and lower edges (the last column
  // and row of cells include theirs).
  int NodeU(int i) const { return std::min(i * g, W - 1); }
  int NodeV(int j) const { return std::min(j * g, H - 1); }
  int CellRow(int v) const { return std::min(v / g, ny - 2); }
  int CellCol(int u) const { return std::min(u / g, nx - 2); }
  const double* InvCellWidths() const { return inv_width_.data(); }  // each column of cells' 1 / (NodeU(i + 1) - NodeU(i))
  int CellLastU(int i) const { return i + 2 == nx ? NodeU(i + 1) : NodeU(i + 1) - 1; }
  bool Smooth(int i, int j) const { return smooth_[size_t(j) * size_t(nx - 1) + size_t(i)] != 0; }

  const int W, H, g, nx, ny;  // g = 1: no grid (every pixel exact)

 private:
  // A camera's parallax base in pixels: its distance from the eye times its largest focal length.
  double BasePx(const RoiSource& s) const {
    return (s.T_cam_ref.inverse().translation() - eye_ref_).norm() * std::max(s.model.fx(), s.model.fy());
  }
  void FindSmoothCells(double tolerance_px) {
    std::vector<float> a2(size_t(W), 0.f), b2(size_t(H), 0.f);
    for (int u = 0; u < W; ++u) a2[size_t(u)] = float(x_[size_t(u)] * x_[size_t(u)]);
    for (int v = 0; v < H; ++v) b2[size_t(v)] = float(y_[size_t(v)] * y_[size_t(v)]);
    cv::Mat inv_z(H, W, CV_32F);
    ParallelFor(cv::Range(0, H), [&](const cv::Range& rows) {
      for (int v = rows.start; v < rows.end; ++v) {
        const double* d = depth_.ptr<double>(v);
        float* w = inv_z.ptr<float>(v);
        InvDepthRow(1 + b2[size_t(v)], a2.data(), d, W, w);
      }
    });
    const float tol = float(tolerance_px / std::max(base_px_, 1e-300));  // in 1/z
    smooth_.assign(size_t(nx - 1) * size_t(ny - 1), 0);
    ParallelFor(cv::Range(0, ny - 1), [&](const cv::Range& rows) {
      for (int j = rows.start; j < rows.end; ++j)
        for (int i = 0; i + 1 < nx; ++i) {
          const int u0 = NodeU(i), u1 = NodeU(i + 1), v0 = NodeV(j), v1 = NodeV(j + 1);
          smooth_[size_t(j) * size_t(nx - 1) + size_t(i)] = !CellRough(inv_z.ptr<float>(v0) + u0, inv_z.step1(), u1 - u0, v1 - v0, tol);
        }
    });
  }

  const double fx_, fy_, cx_, cy_;
  const Eigen::Matrix3d R_ref_roi_;
  const Eigen::Vector3d eye_ref_;
  const cv::Mat depth_;
  double base_px_ = 0;
  std::vector<double> x_, y_;    // each column's (u - cx) / fx, each row's (v - cy) / fy
  std::vector<uint8_t> smooth_;  // (nx - 1) x (ny - 1)
  std::vector<double> inv_width_;  // each column of cells'
};

RoiFrameGeometry::RoiFrameGeometry(const RoiSpec& roi, const Eigen::Matrix3d& R_ref_H, const cv::Mat& depth,
                                   const std::vector<RoiSource>& sources, const LayerOptions& options)
    : impl_(std::make_unique<const Impl>(roi, R_ref_H, depth, sources, options)) {}
RoiFrameGeometry::~RoiFrameGeometry() = default;

namespace {

using FrameGeometry = RoiFrameGeometry::Impl;

// One row's map through a run of interpolated cells [i0, i1] (SourceMap::FillRow): each cell's
// corners' bilinear interpolation at the row's weight b between the nodes above (n0) and below
// (n1), as (u, v) pairs from node i0 on, in double, then linear along the cell in the map's float
// precision; -1 where it leaves the image [0, lu] x [0, lv]. Columns ua, ua + step, ... up to ub
// (cell i holds g i .. g (i + 1) - 1, the last cell up to the last column: FrameGeometry's
// NodeU, CellLastU), written from index 0. Branch-free within a cell, built for AVX-512 and AVX2
// too (the same IEEE results: no fused multiply-add).
__attribute__((target_clones("avx512f", "avx2", "default")))
void InterpolateRun(const double* n0, const double* n1, const double* inv_width, double b, int i0, int i1, int g, int last_cell,
                    int last_column, int ua, int ub, int step, float lu, float lv, float* pu, float* pv) {
  for (int i = i0; i <= i1; ++i) {
    const int u0 = i * g, u_end = std::min(i == last_cell ? last_column : u0 + g - 1, ub);
    const int first = u0 <= ua ? ua : ua + (u0 - ua + step - 1) / step * step;  // the cell's first column sampled
    if (first > u_end) continue;
    const size_t at = 2 * size_t(i - i0);
    const double lx = (1 - b) * n0[at] + b * n1[at], ly = (1 - b) * n0[at + 1] + b * n1[at + 1];
    const double rx = (1 - b) * n0[at + 2] + b * n1[at + 2], ry = (1 - b) * n0[at + 3] + b * n1[at + 3];
    const float x0 = float(lx), y0 = float(ly), sx = float((rx - lx) * inv_width[i]), sy = float((ry - ly) * inv_width[i]);
    const int k = (first - ua) / step, k0 = first - u0, n = (u_end - first) / step + 1;
    auto span = [&](int count) {
      for (int m = 0; m < count; ++m) {
        const float x = x0 + float(k0 + m * step) * sx, y = y0 + float(k0 + m * step) * sy;
        const bool in = (x >= 0) & (y >= 0) & (x <= lu) & (y <= lv);
        pu[k + m] = in ? x : -1.f, pv[k + m] = in ? y : -1.f;
      }
    };
    if (n == 8) span(8);  // the default grid's whole cell: one vector
    else span(n);
  }
}

// The feather weight of a source pixel: its distance to the frame's border over a tenth of the
// frame, at most 1 (> 0 inside the image).
struct Feather {
  Feather(int width, int height)
      : wmax(float(width - 1)), hmax(float(height - 1)), inv(float(1 / (0.1 * std::min(width, height)))) {}
  float operator()(float u, float v) const {
    const float border = std::min(std::min(u, v), std::min(wmax - u, hmax - v));
    return std::min(1.f, (border + 0.5f) * inv);
  }
  // The weight of a map entry (u, v): 0 where the map is -1 (sees nothing).
  float OfEntry(float u, float v) const { return u >= 0 ? (*this)(u, v) : 0.f; }
  float wmax, hmax, inv;
};

// The feather weights of n map entries. Branch-free, built for AVX-512 and AVX2 too (the same
// IEEE results).
__attribute__((target_clones("avx512f", "avx2", "default")))
void FeatherSpan(const Feather f, const float* map_u, const float* map_v, int n, float* w) {  // f by value: not aliased by w
  for (int k = 0; k < n; ++k) w[k] = f.OfEntry(map_u[k], map_v[k]);
}

// One source's map over the ROI for one frame (eq. 10-11): exact at the grid's nodes; inside a
// smooth cell whose four corners lie in the model's domain by bilinear interpolation (each pixel
// then inside the image or not); every other cell pixel by pixel. A smooth cell whose corners
// all lie outside the image on one side, or all outside the model's domain, is not visited:
// the image lies well inside the domain, and a smooth cell's pixels lie between its corners.
class SourceMap {
 public:
  SourceMap(const FrameGeometry& geo, const RoiSource& s)
      : geo_(geo), rays_(geo.RaysInto(s.T_cam_ref.linear(), s.T_cam_ref.translation())), proj_(s.model),
        feather_(s.model.width, s.model.height) {
    if (geo.g == 1) return;
    const int nx = geo.nx, ny = geo.ny;
    node_.resize(size_t(nx) * size_t(ny));
    std::vector<uint8_t> node_ok(node_.size());
    ParallelFor(cv::Range(0, ny), [&](const cv::Range& rows) {
      for (int j = rows.start; j < rows.end; ++j) {
        // Every g-th column, then the last (NodeU).
        const int v = geo.NodeV(j), regular = (geo.W - 1) / geo.g + 1;
        const size_t at = size_t(j) * nx;
        ProjectNodes(rays_, proj_, geo.X(), geo.Y(v), geo.DepthRow(v), geo.g, regular, node_[at].data(), &node_ok[at]);
        for (int i = regular; i < nx; ++i) node_ok[at + i] = ProjectDomain(geo.NodeU(i), v, &node_[at + i]);
      }
    });
    cell_.resize(size_t(nx - 1) * size_t(ny - 1));
    for (int j = 0; j + 1 < ny; ++j)
      for (int i = 0; i + 1 < nx; ++i) {
        const size_t n[4] = {size_t(j) * nx + i, size_t(j) * nx + i + 1, size_t(j + 1) * nx + i, size_t(j + 1) * nx + i + 1};
        int in_domain = 0, left = 0, right = 0, above = 0, below = 0;
        for (size_t k : n) {
          if (!node_ok[k]) continue;
          ++in_domain;
          left += node_[k].x() < 0, right += node_[k].x() > proj_.last_u, above += node_[k].y() < 0, below += node_[k].y() > proj_.last_v;
        }
        Cell& c = cell_[size_t(j) * (nx - 1) + i];
        if (!geo.Smooth(i, j) || (in_domain > 0 && in_domain < 4)) c = Cell::kExact;
        else if (in_domain == 0 || left == 4 || right == 4 || above == 4 || below == 4) c = Cell::kUnseen;
        else c = Cell::kInterpolated;
      }
    runs_.resize(size_t(ny - 1));
    for (int j = 0; j + 1 < ny; ++j)
      for (int i = 0; i + 1 < nx; ++i) {
        const Cell c = cell_[size_t(j) * (nx - 1) + i];
        if (runs_[size_t(j)].empty() || runs_[size_t(j)].back().cell != c) runs_[size_t(j)].push_back({c, i, i});
        else runs_[size_t(j)].back().i1 = i;
      }
  }

  // Row v's map at columns u_begin, u_begin + step, ... up to u_end into map_u[0..], map_v[0..]:
  // the source pixel each column sees, -1 where it sees nothing (outside the image or the
  // model's domain). Every column's value is the same whatever the step.
  void FillRow(int v, int u_begin, int u_end, int step, float* map_u, float* map_v) const {
    const double* depth = geo_.DepthRow(v);
    if (geo_.g == 1) {
      if (u_begin <= u_end) ProjectSpan(rays_, proj_, geo_.X() + u_begin, geo_.Y(v), depth + u_begin, step, (u_end - u_begin) / step + 1, map_u, map_v);
      return;
    }
    const int nx = geo_.nx, j = geo_.CellRow(v), v0 = geo_.NodeV(j), v1 = geo_.NodeV(j + 1);
    const double b = double(v - v0) / (v1 - v0);
    const int c_first = geo_.CellCol(u_begin), c_last = geo_.CellCol(u_end);
    // Each run of cells of one kind: seen nowhere (-1), projected exactly, or interpolated.
    for (const Run& r : runs_[size_t(j)]) {
      const int i0 = std::max(r.i0, c_first), i1 = std::min(r.i1, c_last);
      if (i0 > i1) continue;
      const int lo = std::max(geo_.NodeU(i0), u_begin), ub = std::min(geo_.CellLastU(i1), u_end);
      const int ua = u_begin + (lo - u_begin + step - 1) / step * step;  // the run's first column sampled
      if (ua > ub) continue;
      const int k = (ua - u_begin) / step, n = (ub - ua) / step + 1;
      if (r.cell == Cell::kUnseen) {
        std::fill(map_u + k, map_u + k + n, -1.f), std::fill(map_v + k, map_v + k + n, -1.f);
      } else if (r.cell == Cell::kExact) {
        ProjectSpan(rays_, proj_, geo_.X() + ua, geo_.Y(v), depth + ua, step, n, map_u + k, map_v + k);
      } else {
        const size_t n00 = size_t(j) * nx + i0;
        InterpolateRun(node_[n00].data(), node_[n00 + nx].data(), geo_.InvCellWidths(), b, i0, i1, geo_.g, nx - 2, geo_.W - 1, ua, ub, step,
                       float(proj_.last_u), float(proj_.last_v), map_u + k, map_v + k);
      }
    }
  }
  void FillRow(int v, int u_begin, int u_end, float* map_u, float* map_v) const { FillRow(v, u_begin, u_end, 1, map_u, map_v); }

  const Feather& feather() const { return feather_; }

  // The pixels of rows [v0, v1) it may see lie inside this box (empty if none).
  cv::Rect Box(int v0, int v1) const {
    if (geo_.g == 1) return {0, v0, geo_.W, v1 - v0};
    int u_first = geo_.W, u_last = -1, v_first = v1, v_last = v0 - 1;
    const int nx = geo_.nx;
    for (int j = geo_.CellRow(v0); j <= geo_.CellRow(v1 - 1); ++j)
      for (int i = 0; i + 1 < nx; ++i)
        if (cell_[size_t(j) * (nx - 1) + i] != Cell::kUnseen) {
          u_first = std::min(u_first, geo_.NodeU(i)), u_last = std::max(u_last, geo_.CellLastU(i));
          v_first = std::min(v_first, std::max(v0, geo_.NodeV(j)));
          v_last = std::max(v_last, std::min(v1 - 1, j + 2 == geo_.ny ? geo_.NodeV(j + 1) : geo_.NodeV(j + 1) - 1));
        }
    if (u_first > u_last || v_first > v_last) return {};
    return {u_first, v_first, u_last - u_first + 1, v_last - v_first + 1};
  }

 private:
  enum class Cell : uint8_t { kUnseen, kInterpolated, kExact };
  struct Run {  // cells i0..i1 of a row of cells, of one kind
    Cell cell;
    int i0, i1;
  };
  // Into the model's domain (the pixel may lie outside the image).
  bool ProjectDomain(int u, int v, Eigen::Vector2d* uv) const {
    double p[3];
    rays_.PointAt(geo_.X()[u], geo_.Y(v), geo_.DepthRow(v)[u], p);
    if (!proj_.InDomain(p)) return false;
    proj_.Image(p, uv->data());
    return true;
  }

  const FrameGeometry& geo_;
  const CameraRays rays_;
  const Projector proj_;
  const Feather feather_;
  std::vector<Eigen::Vector2d> node_;
  std::vector<Cell> cell_;
  std::vector<std::vector<Run>> runs_;  // each row of cells'
};

// The source frame sampled at the maps: OpenCV's fixed-point bilinear remap in the frame's own
// type (RemapBilinear, the same to the bit, for 8-bit and 16-bit frames); a pixel whose map is -1
// keeps 0. In bands of rows in parallel (serially inside a parallel loop).
void SampleNative(const RoiSource& s, const cv::Mat& map_u, const cv::Mat& map_v, cv::Mat* native) {
  const int depth = s.image.depth(), channels = s.image.channels();
  PANOPTES_INPUT_CHECK((depth == CV_8U || depth == CV_16U || depth == CV_32F) && (channels == 1 || channels == 3), s.name,
                       "image type " << cv::typeToString(s.image.type()) << " is not 8/16-bit or float with 1 or 3 channels");
  native->create(map_u.size(), s.image.type());
  if (RemapBilinearTakes(s.image.type())) {
    ParallelFor(cv::Range(0, (map_u.rows + kBandRows - 1) / kBandRows), [&](const cv::Range& bands) {
      const cv::Range rows(bands.start * kBandRows, std::min(map_u.rows, bands.end * kBandRows));
      cv::Mat part = native->rowRange(rows);
      RemapBilinear(s.image, map_u.rowRange(rows), map_v.rowRange(rows), &part, Unseen::kZero);
    });
    return;
  }
  // (Transparent borders into zeros: OpenCV's constant-border path is slow on the many pixels a
  // camera does not see.)
  native->setTo(cv::Scalar::all(0));
  cv::remap(s.image, *native, map_u, map_v, cv::INTER_LINEAR, cv::BORDER_TRANSPARENT);
}

// The same, then as float.
void Sample(const RoiSource& s, const cv::Mat& map_u, const cv::Mat& map_v, cv::Mat* native, cv::Mat* image) {
  SampleNative(s, map_u, map_v, native);
  native->convertTo(*image, CV_MAKETYPE(CV_32F, s.image.channels()));
}

// Gain compensation's statistics (Brown & Lowe 2007): over every `kGainStride`-th pixel of every
// `kGainStride`-th row (the means are statistics of the overlaps), for each ordered pair (i, j)
// of layers both seen at a pixel, the count and the sum of layer i's channel-mean value there.
constexpr int kGainStride = 8;
struct OverlapSums {
  explicit OverlapSums(int n) : n(n), sum(size_t(n) * n, 0.0), count(size_t(n) * n, 0.0) {}
  // The layers `here[0..k)` seen at one pixel with their values.
  void Add(const int* here, const double* value, int k) {
    for (int a = 0; a < k; ++a)
      for (int b = 0; b < k; ++b)
        if (a != b) sum[size_t(here[a]) * n + here[b]] += value[a], count[size_t(here[a]) * n + here[b]] += 1;
  }
  void Merge(const OverlapSums& o) {
    for (size_t q = 0; q < sum.size(); ++q) sum[q] += o.sum[q], count[q] += o.count[q];
  }
  // Minimise 1/2 sum over ordered overlaps N_ij [(g_i m_ij - g_j m_ji)^2 / s_n^2 + (1 - g_i)^2 /
  // s_g^2], the means normalised by their overall level.
  std::vector<double> Gains() const {
    std::vector<double> mean(size_t(n) * n, 0.0);
    double level = 0, level_n = 0;
    for (size_t q = 0; q < sum.size(); ++q)
      if (count[q] > 0) mean[q] = sum[q] / count[q], level += sum[q], level_n += count[q];
    std::vector<double> gains(size_t(n), 1.0);
    if (!(level_n > 0 && level > 0)) return gains;
    level /= level_n;
    // s_n: the mismatch of overlap means after compensation (2 % of the level); s_g: gains
    // stay within 10 % of 1. The mismatch left is about (s_n / s_g)^2 / 2 of the original.
    constexpr double kSigmaN = 0.02, kSigmaG = 0.1;
    Eigen::MatrixXd A = Eigen::MatrixXd::Zero(n, n);
    Eigen::VectorXd b = Eigen::VectorXd::Zero(n);
    for (int i = 0; i < n; ++i) {
      double Ni = 0;
      for (int j = 0; j < n; ++j) {
        const double N = count[size_t(i) * n + j];
        if (N == 0) continue;
        Ni += N;
        const double mij = mean[size_t(i) * n + j] / level, mji = mean[size_t(j) * n + i] / level;
        A(i, i) += 2 * N * mij * mij / (kSigmaN * kSigmaN);  // the pair appears as (i, j) and (j, i)
        A(i, j) -= 2 * N * mij * mji / (kSigmaN * kSigmaN);
      }
      A(i, i) += Ni / (kSigmaG * kSigmaG);
      b(i) += Ni / (kSigmaG * kSigmaG);
      if (Ni == 0) A(i, i) = 1, b(i) = 1;
    }
    const Eigen::VectorXd g = A.ldlt().solve(b);
    for (int i = 0; i < n; ++i) gains[size_t(i)] = std::isfinite(g(i)) && g(i) > 0 ? g(i) : 1.0;
    return gains;
  }
  int n;
  std::vector<double> sum, count;
};

// OverlapSums over every kGainStride-th row, in parallel: add_row(v, sums) adds row v's pixels.
// Merged in row order: the gains do not depend on how the rows were shared among threads.
template <class AddRow>
std::vector<double> GainsOver(int n, int height, AddRow&& add_row) {
  std::vector<OverlapSums> rows(size_t((height + kGainStride - 1) / kGainStride), OverlapSums(n));
  ParallelFor(cv::Range(0, int(rows.size())), [&](const cv::Range& r) {
    for (int k = r.start; k < r.end; ++k) add_row(k * kGainStride, &rows[size_t(k)]);
  });
  OverlapSums total(n);
  for (const auto& row : rows) total.Merge(row);
  return total.Gains();
}

// f(T()) for the pixel type T of a frame's depth (8/16-bit or float: what SampleNative takes).
template <class F>
void ForPixelType(int depth, F&& f) {
  if (depth == CV_8U) f(uint8_t());
  else if (depth == CV_16U) f(uint16_t());
  else f(float());
}

// A pixel's channels' mean (each channel exactly as float).
template <class T>
double ChannelMean(const T* p, int channels) {
  double m = 0;
  for (int ch = 0; ch < channels; ++ch) m += p[ch];
  return m / channels;
}

}  // namespace

std::vector<RoiLayer> RenderRoiLayers(const RoiSpec& roi, const Eigen::Matrix3d& R_ref_H, const cv::Mat& depth,
                                      const std::vector<RoiSource>& sources, const LayerOptions& o) {
  std::vector<RoiLayer> layers;
  RenderRoiLayersInto(roi, R_ref_H, depth, sources, o, &layers);
  return layers;
}

void RenderRoiLayersInto(const RoiSpec& roi, const Eigen::Matrix3d& R_ref_H, const cv::Mat& depth,
                         const std::vector<RoiSource>& sources, const LayerOptions& o, std::vector<RoiLayer>* layers) {
  RenderRoiLayersInto(RoiFrameGeometry(roi, R_ref_H, depth, sources, o), sources, layers);
}

namespace {

// A layer's `native` and `valid` alone, in bands of rows in parallel: the maps of the box each
// band may see, the frame remapped there.
void RenderNativeAndValid(const FrameGeometry& geo, const RoiSource& s, RoiLayer* L) {
  const int W = geo.W, H = geo.H;
  L->map_u.release(), L->map_v.release(), L->weight.release(), L->image.release();
  L->native.create(H, W, s.image.type()), L->valid.create(H, W, CV_8U);
  const SourceMap map(geo, s);
  ParallelFor(cv::Range(0, (H + kBandRows - 1) / kBandRows), [&](const cv::Range& bands) {
    cv::Mat mu, mv;
    for (int band = bands.start; band < bands.end; ++band) {
      const int v0 = band * kBandRows, v1 = std::min(H, v0 + kBandRows);
      L->native.rowRange(v0, v1).setTo(cv::Scalar::all(0)), L->valid.rowRange(v0, v1).setTo(0);
      const cv::Rect box = map.Box(v0, v1);
      if (box.empty()) continue;
      mu.create(box.height, box.width, CV_32F), mv.create(box.height, box.width, CV_32F);
      for (int r = 0; r < box.height; ++r) {
        const float* pu = mu.ptr<float>(r);
        map.FillRow(box.y + r, box.x, box.x + box.width - 1, mu.ptr<float>(r), mv.ptr<float>(r));
        uint8_t* ok = L->valid.ptr<uint8_t>(box.y + r) + box.x;
        for (int k = 0; k < box.width; ++k) ok[k] = pu[k] >= 0 ? 255 : 0;
      }
      cv::Mat native = L->native(box);
      SampleNative(s, mu, mv, &native);
    }
  });
}

}  // namespace

void RenderRoiLayersInto(const RoiFrameGeometry& geometry, const std::vector<RoiSource>& sources, std::vector<RoiLayer>* layers,
                         LayerParts parts) {
  const FrameGeometry& geo = geometry.impl();
  const int W = geo.W, H = geo.H;
  layers->resize(sources.size());
  for (size_t si = 0; si < sources.size(); ++si) {
    const RoiSource& s = sources[si];
    geo.Check(s);
    RoiLayer& L = (*layers)[si];
    L.name = s.name;
    if (parts == LayerParts::kNativeAndValid) {
      RenderNativeAndValid(geo, s, &L);
      continue;
    }
    L.map_u.create(H, W, CV_32F);
    L.map_v.create(H, W, CV_32F);
    L.valid.create(H, W, CV_8U);
    L.weight.create(H, W, CV_32F);
    const SourceMap map(geo, s);
    ParallelFor(cv::Range(0, H), [&](const cv::Range& rows) {
      for (int v = rows.start; v < rows.end; ++v) {
        float *mu = L.map_u.ptr<float>(v), *mv = L.map_v.ptr<float>(v), *w = L.weight.ptr<float>(v);
        uint8_t* ok = L.valid.ptr<uint8_t>(v);
        map.FillRow(v, 0, W - 1, mu, mv);
        FeatherSpan(map.feather(), mu, mv, W, w);
        for (int u = 0; u < W; ++u) ok[u] = mu[u] >= 0 ? 255 : 0;
      }
    });
    // Sampled inside the box it may see; 0 outside.
    L.native.create(H, W, s.image.type()), L.image.create(H, W, CV_MAKETYPE(CV_32F, s.image.channels()));
    L.native.setTo(cv::Scalar::all(0)), L.image.setTo(cv::Scalar::all(0));
    const cv::Rect box = map.Box(0, H);
    if (box.empty()) continue;
    cv::Mat native = L.native(box), image = L.image(box);
    Sample(s, L.map_u(box), L.map_v(box), &native, &image);
  }
}

cv::Mat BlendLayers(const std::vector<const RoiLayer*>& layers, cv::Mat* coverage, std::vector<double>* gains_out) {
  cv::Mat out;
  BlendLayersInto(layers, &out, coverage, gains_out);
  return out;
}

namespace {

// The feather blend sum_i g_i w_i x_i / sum_i w_i of n pixels from their accumulated sums; 0
// where no layer sees the pixel. Built for AVX-512 and AVX2 too.
template <int C>
__attribute__((target_clones("avx512f", "avx2", "default")))
void NormaliseSpan(const float* acc, const float* wsum, int n, float* out) {
  for (int u = 0; u < n; ++u) {
    const float inv = wsum[u] > 0 ? 1.f / wsum[u] : 0.f;
    for (int ch = 0; ch < C; ++ch) out[size_t(u) * C + ch] = acc[size_t(u) * C + ch] * inv;
  }
}
// The same for one row of `channels`, and its coverage (255 where a layer sees the pixel) when not null.
void NormaliseRow(const float* acc, const float* wsum, int width, int channels, float* out, uint8_t* coverage) {
  if (channels == 3) NormaliseSpan<3>(acc, wsum, width, out);
  else if (channels == 1) NormaliseSpan<1>(acc, wsum, width, out);
  else if (channels == 2) NormaliseSpan<2>(acc, wsum, width, out);
  else NormaliseSpan<4>(acc, wsum, width, out);
  if (coverage)
    for (int u = 0; u < width; ++u) coverage[u] = wsum[u] > 0 ? 255 : 0;
}

// n pixels' values p (C channels, any type: as float exactly) into the sums with their gain and
// weights w, as BlendLayersInto adds them. Built for AVX-512 and AVX2 too (the same IEEE results).
template <int C, class T>
__attribute__((target_clones("avx512f", "avx2", "default")))
void AccumulateSpan(float gain, const float* w, const T* p, int n, float* acc, float* wsum) {
  if constexpr (C == 1) {
    for (int k = 0; k < n; ++k) acc[k] += gain * w[k] * float(p[k]), wsum[k] += w[k];
  } else {
    // Each pixel's gain times weight for each of its channels, then the channels as one run.
    thread_local std::vector<float> gw;
    gw.resize(size_t(n) * C);
    for (int k = 0; k < n; ++k) {
      for (int ch = 0; ch < C; ++ch) gw[size_t(k) * C + ch] = gain * w[k];
      wsum[k] += w[k];
    }
    for (size_t j = 0; j < size_t(n) * C; ++j) acc[j] += gw[j] * float(p[j]);
  }
}

}  // namespace

void BlendLayersInto(const std::vector<const RoiLayer*>& layers, cv::Mat* out, cv::Mat* coverage, std::vector<double>* gains_out) {
  PANOPTES_CHECK(!layers.empty());
  const int n = int(layers.size());
  const cv::Size size = layers[0]->image.size();
  const int channels = layers[0]->image.channels();
  PANOPTES_CHECK_LE(channels, 4);
  for (const auto* L : layers) {
    PANOPTES_CHECK_MSG(L->image.size() == size && L->image.type() == CV_MAKETYPE(CV_32F, channels), "layer " << L->name << " is "
        << L->image.size() << " with " << L->image.channels() << " channels, " << layers[0]->name << " is " << size << " with " << channels);
    PANOPTES_CHECK_EQ(L->valid.size(), size);
    PANOPTES_CHECK_EQ(L->weight.size(), size);
  }
  const std::vector<double> gains = GainsOver(n, size.height, [&](int v, OverlapSums* sums) {
    std::vector<double> value(size_t(n), 0.0);
    std::vector<int> here(size_t(n), 0);
    for (int u = 0; u < size.width; u += kGainStride) {
      int k = 0;
      for (int i = 0; i < n; ++i)
        if (layers[i]->valid.at<uint8_t>(v, u)) value[size_t(k)] = ChannelMean(layers[i]->image.ptr<float>(v) + size_t(u) * channels, channels), here[size_t(k++)] = i;
      sums->Add(here.data(), value.data(), k);
    }
  });
  out->create(size, CV_MAKETYPE(CV_32F, channels));
  if (coverage) coverage->create(size, CV_8U);
  ParallelFor(cv::Range(0, size.height), [&](const cv::Range& rows) {
    std::vector<float> acc(size_t(size.width) * channels), wsum(size_t(size.width));
    for (int v = rows.start; v < rows.end; ++v) {
      std::fill(acc.begin(), acc.end(), 0.f), std::fill(wsum.begin(), wsum.end(), 0.f);
      for (int i = 0; i < n; ++i) {
        const float *img = layers[i]->image.ptr<float>(v), *wt = layers[i]->weight.ptr<float>(v);
        const uint8_t* ok = layers[i]->valid.ptr<uint8_t>(v);
        for (int u = 0; u < size.width; ++u)
          if (ok[u]) {
            const float gw = float(gains[size_t(i)]) * wt[u];
            for (int ch = 0; ch < channels; ++ch) acc[size_t(u) * channels + ch] += gw * img[size_t(u) * channels + ch];
            wsum[size_t(u)] += wt[u];
          }
      }
      NormaliseRow(acc.data(), wsum.data(), size.width, channels, out->ptr<float>(v), coverage ? coverage->ptr<uint8_t>(v) : nullptr);
    }
  });
  if (gains_out) *gains_out = gains;
}

namespace {

// The gains of sources blended straight from their frames: BlendLayersInto's statistics, each
// sample's value taken where BlendLayersInto takes it (a remapped pixel does not depend on the
// others remapped with it), so the gains are the same to the bit.
std::vector<double> SourceGains(const FrameGeometry& geo, const std::vector<RoiSource>& sources, const std::vector<SourceMap>& maps) {
  const int n = int(sources.size()), rows = (geo.H + kGainStride - 1) / kGainStride, cols = (geo.W + kGainStride - 1) / kGainStride;
  // [(row * cols + col) * n + i]: whether source i sees the sample, and its channel mean there.
  std::vector<uint8_t> seen_by(size_t(rows) * cols * n, 0);
  std::vector<double> value(size_t(rows) * cols * n, 0.0);
  cv::Mat mu(rows, cols, CV_32F), mv(rows, cols, CV_32F), native;
  for (int i = 0; i < n; ++i) {
    const SourceMap& map = maps[size_t(i)];
    ParallelFor(cv::Range(0, rows), [&](const cv::Range& r) {
      for (int k = r.start; k < r.end; ++k) {
        const int v = k * kGainStride;
        float *pu = mu.ptr<float>(k), *pv = mv.ptr<float>(k);
        std::fill(pu, pu + cols, -1.f), std::fill(pv, pv + cols, -1.f);
        const cv::Rect box = map.Box(v, v + 1);
        const int c0 = (box.x + kGainStride - 1) / kGainStride, u_last = box.x + box.width - 1;
        if (!box.empty() && c0 * kGainStride <= u_last) map.FillRow(v, c0 * kGainStride, u_last, kGainStride, pu + c0, pv + c0);
      }
    });
    SampleNative(sources[size_t(i)], mu, mv, &native);
    const int C = native.channels();
    for (int k = 0; k < rows; ++k)
      for (int c = 0; c < cols; ++c) {
        if (mu.at<float>(k, c) < 0) continue;
        seen_by[(size_t(k) * cols + c) * n + i] = 1;
        double& x = value[(size_t(k) * cols + c) * n + i];
        ForPixelType(native.depth(), [&](auto pixel) { x = ChannelMean(native.ptr<decltype(pixel)>(k) + size_t(c) * C, C); });
      }
  }
  return GainsOver(n, geo.H, [&](int v, OverlapSums* sums) {
    std::vector<double> seen(size_t(n), 0.0);
    std::vector<int> here(size_t(n), 0);
    const size_t k = size_t(v / kGainStride);
    for (int c = 0; c < cols; ++c) {
      int m = 0;
      for (int i = 0; i < n; ++i)
        if (const size_t at = (k * cols + c) * n + i; seen_by[at]) seen[size_t(m)] = value[at], here[size_t(m++)] = i;
      sums->Add(here.data(), seen.data(), m);
    }
  });
}

// The first and last of n map entries that see something (first > last: none), from either end
// (a row's box is its band's: the unseen margins are short).
std::pair<int, int> SeenColumns(const float* map_u, int n) {
  int first = 0, last = n - 1;
  while (first < n && !(map_u[first] >= 0)) ++first;
  while (last > first && !(map_u[last] >= 0)) --last;
  return {first, first < n ? last : -1};
}

// One source's part of the feather blend's sums over rows [v0, v1) (`acc`, `wsum`: row-major
// over the ROI's W columns from row v0, C channels): its maps over the box it may see, its frame
// remapped over the extent those maps see, each pixel there added with the gain and its weight.
struct BandScratch {
  cv::Mat mu, mv, native;
  std::vector<float> weight;
  std::vector<std::pair<int, int>> seen;  // each row's first and last column seen (box columns)
};
void AccumulateBand(const SourceMap& map, const RoiSource& s, float gain, int v0, int v1, int W, BandScratch* b, float* acc, float* wsum) {
  const cv::Rect box = map.Box(v0, v1);
  if (box.empty()) return;
  b->mu.create(box.height, box.width, CV_32F), b->mv.create(box.height, box.width, CV_32F);
  b->seen.assign(size_t(box.height), {0, -1});
  int u_lo = box.width, u_hi = -1, r_lo = box.height, r_hi = -1;
  for (int r = 0; r < box.height; ++r) {
    const float* pu = b->mu.ptr<float>(r);
    map.FillRow(box.y + r, box.x, box.x + box.width - 1, b->mu.ptr<float>(r), b->mv.ptr<float>(r));
    const auto [first, last] = SeenColumns(pu, box.width);
    if (first > last) continue;
    b->seen[size_t(r)] = {first, last};
    u_lo = std::min(u_lo, first), u_hi = std::max(u_hi, last), r_lo = std::min(r_lo, r), r_hi = r;
  }
  if (u_hi < 0) return;
  const cv::Rect seen(u_lo, r_lo, u_hi - u_lo + 1, r_hi - r_lo + 1);
  SampleNative(s, b->mu(seen), b->mv(seen), &b->native);  // accumulated from its own type (as BlendLayers' float, exactly)
  b->weight.resize(size_t(box.width));
  const int C = s.image.channels(), depth = s.image.depth();
  for (int r = r_lo; r <= r_hi; ++r) {
    const auto [first, last] = b->seen[size_t(r)];
    if (first > last) continue;
    const int n = last - first + 1;
    const size_t at = size_t(box.y + r - v0) * W + box.x + first;
    const size_t from = size_t(first - u_lo) * C;
    float *a = acc + at * C, *ws = wsum + at;
    FeatherSpan(map.feather(), b->mu.ptr<float>(r) + first, b->mv.ptr<float>(r) + first, n, b->weight.data());
    const float* w = b->weight.data();
    ForPixelType(depth, [&](auto pixel) {
      const auto* p = b->native.ptr<decltype(pixel)>(r - r_lo) + from;
      if (C == 3) AccumulateSpan<3>(gain, w, p, n, a, ws);
      else AccumulateSpan<1>(gain, w, p, n, a, ws);
    });
  }
}

}  // namespace

void BlendSourcesInto(const RoiSpec& roi, const Eigen::Matrix3d& R_ref_H, const cv::Mat& depth, const std::vector<RoiSource>& sources,
                      const LayerOptions& o, cv::Mat* out, cv::Mat* coverage, std::vector<double>* gains_out) {
  BlendSourcesInto(RoiFrameGeometry(roi, R_ref_H, depth, sources, o), sources, out, coverage, gains_out);
}

void BlendSourcesInto(const RoiFrameGeometry& geometry, const std::vector<RoiSource>& sources, cv::Mat* out, cv::Mat* coverage,
                      std::vector<double>* gains_out) {
  PANOPTES_CHECK(!sources.empty());
  const FrameGeometry& geo = geometry.impl();
  for (const auto& s : sources) {
    geo.Check(s);
    PANOPTES_INPUT_CHECK(s.image.type() == sources[0].image.type(), s.name, "image type " << cv::typeToString(s.image.type())
        << " differs from " << sources[0].name << "'s " << cv::typeToString(sources[0].image.type()) << " (one blend, one type)");
  }
  const int W = geo.W, H = geo.H, C = sources[0].image.channels();
  std::vector<SourceMap> maps;
  maps.reserve(sources.size());
  for (const auto& s : sources) maps.emplace_back(geo, s);
  const std::vector<double> gains = SourceGains(geo, sources, maps);
  // The blend in bands of rows, in parallel.
  out->create(H, W, CV_MAKETYPE(CV_32F, C));
  if (coverage) coverage->create(H, W, CV_8U);
  ParallelFor(cv::Range(0, (H + kBandRows - 1) / kBandRows), [&](const cv::Range& bands) {
    std::vector<float> acc, wsum;
    BandScratch scratch;
    for (int band = bands.start; band < bands.end; ++band) {
      const int v0 = band * kBandRows, v1 = std::min(H, v0 + kBandRows);
      acc.assign(size_t(v1 - v0) * W * C, 0.f), wsum.assign(size_t(v1 - v0) * W, 0.f);
      for (size_t i = 0; i < sources.size(); ++i)
        AccumulateBand(maps[i], sources[i], float(gains[i]), v0, v1, W, &scratch, acc.data(), wsum.data());
      for (int v = v0; v < v1; ++v)
        NormaliseRow(&acc[size_t(v - v0) * W * C], &wsum[size_t(v - v0) * W], W, C, out->ptr<float>(v), coverage ? coverage->ptr<uint8_t>(v) : nullptr);
    }
  });
  if (gains_out) *gains_out = gains;
}

cv::Mat BlendLayersMultiBand(const std::vector<const RoiLayer*>& layers, int bands, cv::Mat* coverage, std::vector<double>* gains_out) {
  PANOPTES_INPUT_CHECK(bands >= 1 && bands <= 12, "multi-band blend", "bands = " << bands << " must be within 1..12");
  std::vector<double> gains;
  cv::Mat feather, cov;
  BlendLayersInto(layers, &feather, &cov, &gains);
  const int n = int(layers.size());
  const cv::Size size = feather.size();
  const int type = feather.type();
  // Winner masks: the layer with the largest feather weight at each covered pixel.
  std::vector<cv::Mat> mask(static_cast<size_t>(n));
  for (auto& m : mask) m = cv::Mat::zeros(size, CV_32F);
  for (int v = 0; v < size.height; ++v)
    for (int u = 0; u < size.width; ++u) {
      int best = -1;
      float bw = 0;
      for (int i = 0; i < n; ++i)
        if (layers[i]->valid.at<uint8_t>(v, u) && (best < 0 || layers[i]->weight.at<float>(v, u) > bw)) best = i, bw = layers[i]->weight.at<float>(v, u);
      if (best >= 0) mask[size_t(best)].at<float>(v, u) = 1;
    }
  auto gaussian = [&](const cv::Mat& m) {
    std::vector<cv::Mat> g{m};
    for (int k = 1; k < bands; ++k) {
      cv::Mat d;
      cv::pyrDown(g.back(), d);
      g.push_back(d);
    }
    return g;
  };
  auto laplacian = [&](const cv::Mat& img) {
    auto g = gaussian(img);
    for (int k = 0; k + 1 < bands; ++k) {
      cv::Mat up;
      cv::pyrUp(g[size_t(k) + 1], up, g[size_t(k)].size());
      g[size_t(k)] -= up;
    }
    return g;  // the last level stays the coarsest Gaussian
  };
  std::vector<cv::Mat> sum, wsum;
  for (int i = 0; i < n; ++i) {
    // The layer, gain-compensated, with the feather blend where it sees nothing.
    cv::Mat img;
    layers[i]->image.convertTo(img, type, gains[size_t(i)]);
    feather.copyTo(img, layers[i]->valid == 0);
    const auto L = laplacian(img);
    const auto G = gaussian(mask[size_t(i)]);
    if (sum.empty())
      for (int k = 0; k < bands; ++k) sum.push_back(cv::Mat::zeros(L[size_t(k)].size(), type)), wsum.push_back(cv::Mat::zeros(G[size_t(k)].size(), CV_32F));
    for (int k = 0; k < bands; ++k) {
      cv::Mat gc;
      cv::merge(std::vector<cv::Mat>(size_t(feather.channels()), G[size_t(k)]), gc);
      sum[size_t(k)] += L[size_t(k)].mul(gc);
      wsum[size_t(k)] += G[size_t(k)];
    }
  }
  // Normalise each band by its mask weight, then collapse the pyramid.
  for (int k = 0; k < bands; ++k) {
    cv::Mat w;
    cv::max(wsum[size_t(k)], 1e-6f, w);
    cv::Mat wc;
    cv::merge(std::vector<cv::Mat>(size_t(feather.channels()), w), wc);
    cv::divide(sum[size_t(k)], wc, sum[size_t(k)]);
  }
  cv::Mat out = sum.back();
  for (int k = bands - 2; k >= 0; --k) {
    cv::Mat up;
    cv::pyrUp(out, up, sum[size_t(k)].size());
    out = up + sum[size_t(k)];
  }
  out.setTo(cv::Scalar::all(0), cov == 0);
  if (coverage) *coverage = cov;
  if (gains_out) *gains_out = gains;
  return out;
}

}  // namespace panoptes::pano
