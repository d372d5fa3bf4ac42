#include "core/pano/roi.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <mutex>
#include <sstream>

#include <Eigen/Dense>
#include <opencv2/flann.hpp>
#include <opencv2/imgproc.hpp>

#include "core/common/error.h"

namespace panoptes::pano {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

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

void DepthContinuous(const RoiSpec& roi, const std::vector<Eigen::Vector3d>& points, double max_edge_rad, cv::Mat* depth) {
  // The points' directions in the ROI's image plane (pixels); those behind the eye or nearly
  // sideways drop out.
  const Eigen::Matrix3d R_roi_H = RoiOrientation(roi).transpose();
  const double fx = roi.fx(), fy = roi.fy(), cx = roi.width / 2.0 - 0.5, cy = roi.height / 2.0 - 0.5;
  std::vector<Eigen::Vector3d> pts;
  std::vector<cv::Point2f> img;
  for (const auto& p : points) {
    const Eigen::Vector3d q = R_roi_H * (p - roi.eye_H);
    if (!(q.z() > 1e-3 * q.norm()) || std::abs(q.x()) > 50 * q.z() || std::abs(q.y()) > 50 * q.z()) continue;
    img.emplace_back(float(fx * q.x() / q.z() + cx), float(fy * q.y() / q.z() + cy));
    pts.push_back(p);
  }
  if (pts.size() < 3) return;
  float x0 = img[0].x, x1 = x0, y0 = img[0].y, y1 = y0;
  for (const auto& q : img) x0 = std::min(x0, q.x), x1 = std::max(x1, q.x), y0 = std::min(y0, q.y), y1 = std::max(y1, q.y);
  cv::Subdiv2D subdiv(cv::Rect(int(std::floor(x0)) - 2, int(std::floor(y0)) - 2, int(std::ceil(x1 - x0)) + 5, int(std::ceil(y1 - y0)) + 5));
  std::map<std::pair<float, float>, size_t> vertex;
  for (size_t i = 0; i < img.size(); ++i)
    if (vertex.emplace(std::make_pair(img[i].x, img[i].y), i).second) subdiv.insert(img[i]);
  std::vector<cv::Vec6f> triangles;
  subdiv.getTriangleList(triangles);
  // Each triangle once: its corners, whether it spans a depth step, its plane.
  struct Facet {
    std::array<cv::Point2d, 3> q;
    std::array<double, 3> dist;
    bool step;
    Eigen::Vector3d n;  // the plane n . (X - eye) = c in the ROI frame
    double c;
    int v0, v1;         // the rows it spans
  };
  std::vector<Facet> facets;
  facets.reserve(triangles.size());
  for (const auto& tri : triangles) {
    Facet f;
    std::array<size_t, 3> id;
    bool known = true;
    for (int k = 0; k < 3; ++k) {
      const auto it = vertex.find({tri[2 * k], tri[2 * k + 1]});
      known &= it != vertex.end();
      if (!known) break;
      id[k] = it->second;
      f.q[k] = {tri[2 * k], tri[2 * k + 1]};
    }
    if (!known) continue;
    // A triangle whose corners' distances differ by more than `kStep` spans a depth step (an
    // edge of a building against what lies behind it): no surface is interpolated across it;
    // each pixel takes its nearest corner's distance (the step falls between the points).
    for (int k = 0; k < 3; ++k) f.dist[size_t(k)] = (pts[id[size_t(k)]] - roi.eye_H).norm();
    constexpr double kStep = 1.25;
    f.step = *std::max_element(f.dist.begin(), f.dist.end()) > kStep * *std::min_element(f.dist.begin(), f.dist.end());
    // A triangle wider than `max_edge_rad` bridges a gap in the points (sky between roofs, the
    // field above the lidar's): nothing is known there, the fallback stays.
    bool wide = false;
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d a = pts[id[size_t(k)]] - roi.eye_H, b = pts[id[size_t((k + 1) % 3)]] - roi.eye_H;
      wide |= a.normalized().dot(b.normalized()) < std::cos(max_edge_rad);
    }
    if (wide) continue;
    // Along the pixel's ray r = ((u - cx) / fx, (v - cy) / fy, 1) the distance is c |r| / (n . r).
    const Eigen::Vector3d n_H = (pts[id[1]] - pts[id[0]]).cross(pts[id[2]] - pts[id[0]]);
    f.n = R_roi_H * n_H;
    f.c = n_H.dot(pts[id[0]] - roi.eye_H);
    const double ylo = std::min({f.q[0].y, f.q[1].y, f.q[2].y}), yhi = std::max({f.q[0].y, f.q[1].y, f.q[2].y});
    f.v0 = std::max(0, int(std::ceil(ylo - 1e-9)));
    f.v1 = std::min(roi.height - 1, int(std::floor(yhi + 1e-9)));
    if (f.v0 <= f.v1) facets.push_back(f);
  }
  // Scanline, in bands of rows in parallel: every pixel centre inside a facet, once.
  constexpr int kBand = 16;
  cv::parallel_for_(cv::Range(0, (roi.height + kBand - 1) / kBand), [&](const cv::Range& bands) {
    const int band_v0 = bands.start * kBand, band_v1 = std::min(roi.height, bands.end * kBand) - 1;
    for (const Facet& f : facets) {
      const auto& q = f.q;
      for (int v = std::max(f.v0, band_v0); v <= std::min(f.v1, band_v1); ++v) {
        double xl = 1e300, xr = -1e300;
        for (int k = 0; k < 3; ++k) {
          const cv::Point2d &p0 = q[k], &p1 = q[(k + 1) % 3];
          if ((v - p0.y) * (v - p1.y) > 0 || p0.y == p1.y) continue;
          const double x = p0.x + (v - p0.y) / (p1.y - p0.y) * (p1.x - p0.x);
          xl = std::min(xl, x), xr = std::max(xr, x);
        }
        double* row = depth->ptr<double>(v);
        const double y = (v - cy) / fy, ny = f.n.y() * y + f.n.z();
        for (int u = std::max(0, int(std::ceil(xl - 1e-9))); u <= std::min(roi.width - 1, int(std::floor(xr + 1e-9))); ++u) {
          if (f.step) {  // across a depth step: the distance of the nearest vertex in the image
            size_t best = 0;
            double best_d2 = 1e300;
            for (int k = 0; k < 3; ++k) {
              const double d2 = (q[k].x - u) * (q[k].x - u) + (q[k].y - v) * (q[k].y - v);
              if (d2 < best_d2) best = size_t(k), best_d2 = d2;
            }
            row[u] = f.dist[best];
            continue;
          }
          const double x = (u - cx) / fx, den = f.n.x() * x + ny;
          const double t = f.c * std::sqrt(1 + x * x + y * y) / den;
          if (t > 0 && std::isfinite(t)) row[u] = t;  // the scanline decided "inside"; the plane gives the depth
        }
      }
    }
  });
}

}  // namespace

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
  depth->setTo(fallback_m);
  if (method == DepthMethod::kPaper) DepthPaper(roi, points_H, depth);
  else DepthContinuous(roi, points_H, max_edge_deg * kDeg, depth);
}

bool LayerOptions::IsValid(std::string* why) const {
  std::ostringstream os;
  if (grid < 1 || grid > 64) os << "grid must be within 1..64 px";
  else if (!(tolerance_px > 0 && tolerance_px < 10)) os << "tolerance must be within (0, 10) px";
  else return true;
  *why = os.str();
  return false;
}

std::vector<RoiLayer> RenderRoiLayers(const RoiSpec& roi, const Eigen::Matrix3d& R_ref_H, const cv::Mat& depth,
                                      const std::vector<RoiSource>& sources, const LayerOptions& o) {
  std::vector<RoiLayer> layers;
  RenderRoiLayersInto(roi, R_ref_H, depth, sources, o, &layers);
  return layers;
}

void RenderRoiLayersInto(const RoiSpec& roi, const Eigen::Matrix3d& R_ref_H, const cv::Mat& depth,
                         const std::vector<RoiSource>& sources, const LayerOptions& o, std::vector<RoiLayer>* layers) {
  std::string why;
  PANOPTES_INPUT_CHECK(roi.IsValid(&why), "roi", why);
  PANOPTES_INPUT_CHECK(o.IsValid(&why), "layer options", why);
  PANOPTES_CHECK_EQ(depth.type(), CV_64F);
  PANOPTES_CHECK_EQ(depth.size(), cv::Size(roi.width, roi.height));
  const int W = roi.width, H = roi.height, g = o.grid;
  const double fx = roi.fx(), fy = roi.fy(), cx = W / 2.0 - 0.5, cy = H / 2.0 - 0.5;
  // Eq. 10-12 for one pixel: its point in the reference frame.
  const Eigen::Matrix3d R_ref_roi = R_ref_H * RoiOrientation(roi);
  const Eigen::Vector3d eye_ref = R_ref_H * roi.eye_H;
  auto point = [&](int u, int v) {
    const Eigen::Vector3d r((u - cx) / fx, (v - cy) / fy, 1);
    return Eigen::Vector3d(eye_ref + (depth.at<double>(v, u) / r.norm()) * (R_ref_roi * r));
  };
  // Cells of g x g pixels (the last ones smaller) with nodes at their corners.
  const int nx = (W - 1 + g - 1) / g + 1, ny = (H - 1 + g - 1) / g + 1;
  auto node_u = [&](int i) { return std::min(i * g, W - 1); };
  auto node_v = [&](int j) { return std::min(j * g, H - 1); };
  // A cell is smooth where the surface it shows is planar enough: 1/z (z along the ROI's axis)
  // is affine in the image for a plane, so its departure from the corners' bilinear
  // interpolation, times the farthest camera's distance from the eye (the parallax base) and
  // the largest focal length, bounds how far any camera's image moves.
  double base_px = 0;
  for (const auto& s : sources)
    base_px = std::max(base_px, (s.T_cam_ref.inverse().translation() - eye_ref).norm() * std::max(s.model.fx(), s.model.fy()));
  std::vector<uint8_t> smooth(g > 1 ? size_t(nx - 1) * size_t(ny - 1) : 0, 0);
  if (g > 1) {
    std::vector<double> a2(size_t(W), 0.0), b2(size_t(H), 0.0);
    for (int u = 0; u < W; ++u) a2[size_t(u)] = std::pow((u - cx) / fx, 2);
    for (int v = 0; v < H; ++v) b2[size_t(v)] = std::pow((v - cy) / fy, 2);
    cv::Mat inv_z(H, W, CV_32F);
    cv::parallel_for_(cv::Range(0, H), [&](const cv::Range& rows) {
      for (int v = rows.start; v < rows.end; ++v) {
        const double* d = depth.ptr<double>(v);
        float* w = inv_z.ptr<float>(v);
        for (int u = 0; u < W; ++u) w[u] = float(std::sqrt(1 + a2[size_t(u)] + b2[size_t(v)]) / d[u]);
      }
    });
    const double tol = o.tolerance_px / std::max(base_px, 1e-300);  // in 1/z
    cv::parallel_for_(cv::Range(0, ny - 1), [&](const cv::Range& rows) {
      for (int j = rows.start; j < rows.end; ++j)
        for (int i = 0; i + 1 < nx; ++i) {
          const int u0 = node_u(i), u1 = node_u(i + 1), v0 = node_v(j), v1 = node_v(j + 1);
          const double w00 = inv_z.at<float>(v0, u0), w10 = inv_z.at<float>(v0, u1), w01 = inv_z.at<float>(v1, u0),
                       w11 = inv_z.at<float>(v1, u1);
          bool ok = true;
          for (int v = v0; v <= v1 && ok; ++v) {
            const double b = double(v - v0) / (v1 - v0), left = (1 - b) * w00 + b * w01, right = (1 - b) * w10 + b * w11;
            const double step = (right - left) / (u1 - u0);
            const float* w = inv_z.ptr<float>(v);
            for (int u = u0; u <= u1; ++u) ok &= std::abs(w[u] - (left + (u - u0) * step)) <= tol;
          }
          smooth[size_t(j) * (nx - 1) + i] = ok;
        }
    });
  }

  layers->resize(sources.size());
  for (size_t si = 0; si < sources.size(); ++si) {
    const RoiSource& s = sources[si];
    PANOPTES_INPUT_CHECK(!s.image.empty() && s.image.cols == s.model.width && s.image.rows == s.model.height, s.name,
                         "image is " << s.image.cols << "x" << s.image.rows << ", its camera model " << s.model.width << "x" << s.model.height);
    RoiLayer& L = (*layers)[si];
    L.name = s.name;
    L.map_u.create(H, W, CV_32F);
    L.map_v.create(H, W, CV_32F);
    L.valid.create(H, W, CV_8U);
    L.weight.create(H, W, CV_32F);
    const double feather = 0.1 * std::min(s.model.width, s.model.height);
    // The exact projection of one pixel (eq. 10-11), inside the model's domain and the image.
    // (The model's domain as its monotone radius, found once: CameraModel::InDomain per pixel.)
    const double r2_domain = camera::BrownConrady::MonotoneRadius2(s.model.params.data());
    const Eigen::Matrix3d R_cam_ref = s.T_cam_ref.linear();
    const Eigen::Vector3d t_cam_ref = s.T_cam_ref.translation();
    // Inside the image, a 32nd of a pixel short of the last column and row: remap samples at
    // fixed-point 1/32 px, and a pixel rounded onto the last one has no right neighbour.
    const double last_u = s.model.width - 1 - 1.0 / 32, last_v = s.model.height - 1 - 1.0 / 32;
    auto in_image = [&](const Eigen::Vector2d& uv) { return uv.x() >= 0 && uv.y() >= 0 && uv.x() <= last_u && uv.y() <= last_v; };
    // Into the model's domain (its pixel may lie outside the image).
    auto project_domain = [&](int u, int v, Eigen::Vector2d* uv) {
      const Eigen::Vector3d p = R_cam_ref * point(u, v) + t_cam_ref;
      if (!(p.z() > camera::BrownConrady::kMinDepth) || !(p.head<2>().squaredNorm() < r2_domain * p.z() * p.z())) return false;
      camera::BrownConrady::Project(s.model.params.data(), p.data(), uv->data());
      return true;
    };
    auto project = [&](int u, int v, Eigen::Vector2d* uv) { return project_domain(u, v, uv) && in_image(*uv); };
    const double wmax = s.model.width - 1, hmax = s.model.height - 1;
    auto store = [&](int u, int v, bool ok, const Eigen::Vector2d& uv) {
      L.map_u.ptr<float>(v)[u] = ok ? float(uv.x()) : -1.f;
      L.map_v.ptr<float>(v)[u] = ok ? float(uv.y()) : -1.f;
      L.valid.ptr<uint8_t>(v)[u] = ok ? 255 : 0;
      const double border = std::min(std::min(uv.x(), uv.y()), std::min(wmax - uv.x(), hmax - uv.y()));
      L.weight.ptr<float>(v)[u] = ok ? float(std::min(1.0, (border + 0.5) / feather)) : 0.f;
    };
    if (g == 1) {
      cv::parallel_for_(cv::Range(0, H), [&](const cv::Range& rows) {
        for (int v = rows.start; v < rows.end; ++v)
          for (int u = 0; u < W; ++u) {
            Eigen::Vector2d uv = Eigen::Vector2d::Zero();
            store(u, v, project(u, v, &uv), uv);
          }
      });
    } else {
      // The nodes exactly; a smooth cell whose four corners lie in the model's domain by
      // bilinear interpolation (each pixel then inside the image or not); any other cell pixel
      // by pixel.
      std::vector<Eigen::Vector2d> node(size_t(nx) * ny);
      std::vector<uint8_t> node_ok(size_t(nx) * ny);
      cv::parallel_for_(cv::Range(0, ny), [&](const cv::Range& rows) {
        for (int j = rows.start; j < rows.end; ++j)
          for (int i = 0; i < nx; ++i) node_ok[size_t(j) * nx + i] = project_domain(node_u(i), node_v(j), &node[size_t(j) * nx + i]);
      });
      cv::parallel_for_(cv::Range(0, ny - 1), [&](const cv::Range& rows) {
        for (int j = rows.start; j < rows.end; ++j)
          for (int i = 0; i + 1 < nx; ++i) {
            const int u0 = node_u(i), u1 = node_u(i + 1), v0 = node_v(j), v1 = node_v(j + 1);
            const size_t n00 = size_t(j) * nx + i, n10 = n00 + 1, n01 = n00 + nx, n11 = n01 + 1;
            const bool interpolate = smooth[size_t(j) * (nx - 1) + i] && node_ok[n00] && node_ok[n10] && node_ok[n01] && node_ok[n11];
            // Each cell writes its pixels up to, not including, its right and lower edges; the
            // last column and row of cells include theirs.
            const int ue = i + 2 == nx ? u1 : u1 - 1, ve = j + 2 == ny ? v1 : v1 - 1;
            for (int v = v0; v <= ve; ++v) {
              if (!interpolate) {
                for (int u = u0; u <= ue; ++u) {
                  Eigen::Vector2d uv = Eigen::Vector2d::Zero();
                  store(u, v, project(u, v, &uv), uv);
                }
                continue;
              }
              const double b = double(v - v0) / (v1 - v0);
              const Eigen::Vector2d left = (1 - b) * node[n00] + b * node[n01], right = (1 - b) * node[n10] + b * node[n11];
              const Eigen::Vector2d step = (right - left) / double(u1 - u0);
              for (int u = u0; u <= ue; ++u) {
                const Eigen::Vector2d uv = left + double(u - u0) * step;
                store(u, v, in_image(uv), uv);
              }
            }
          }
      });
    }
    // Sampled in the source's own type (OpenCV's fixed-point bilinear path), then float.
    // (Transparent borders: OpenCV's constant-border path is slow on the many pixels a camera
    // does not see; those stay at the zero they are set to.)
    L.native.create(H, W, s.image.type());
    L.native.setTo(cv::Scalar::all(0));
    cv::remap(s.image, L.native, L.map_u, L.map_v, cv::INTER_LINEAR, cv::BORDER_TRANSPARENT);
    L.native.convertTo(L.image, CV_MAKETYPE(CV_32F, s.image.channels()));
  }
}

cv::Mat BlendLayers(const std::vector<const RoiLayer*>& layers, cv::Mat* coverage, std::vector<double>* gains_out) {
  cv::Mat out;
  BlendLayersInto(layers, &out, coverage, gains_out);
  return out;
}

void BlendLayersInto(const std::vector<const RoiLayer*>& layers, cv::Mat* out, cv::Mat* coverage, std::vector<double>* gains_out) {
  PANOPTES_CHECK(!layers.empty());
  const int n = int(layers.size());
  const cv::Size size = layers[0]->image.size();
  const int channels = layers[0]->image.channels();
  for (const auto* L : layers) {
    PANOPTES_CHECK_MSG(L->image.size() == size && L->image.type() == CV_MAKETYPE(CV_32F, channels), "layer " << L->name << " is "
        << L->image.size() << " with " << L->image.channels() << " channels, " << layers[0]->name << " is " << size << " with " << channels);
    PANOPTES_CHECK_EQ(L->valid.size(), size);
    PANOPTES_CHECK_EQ(L->weight.size(), size);
  }
  // One pass over every 4th pixel of every 4th row (the means are statistics of the overlaps):
  // for each ordered pair (i, j) of layers both valid at a pixel, the count and the sum of
  // layer i's (channel-mean) value there.
  constexpr int kStride = 4;
  std::vector<double> sum(size_t(n) * n, 0.0), count(size_t(n) * n, 0.0);
  std::mutex merge;
  cv::parallel_for_(cv::Range(0, (size.height + kStride - 1) / kStride), [&](const cv::Range& rows) {
    std::vector<double> s(size_t(n) * n, 0.0), c(size_t(n) * n, 0.0);
    std::vector<double> value(static_cast<size_t>(n));
    std::vector<int> here(static_cast<size_t>(n));
    for (int v = rows.start * kStride; v < std::min(size.height, rows.end * kStride); v += kStride)
      for (int u = 0; u < size.width; u += kStride) {
        int k = 0;
        for (int i = 0; i < n; ++i) {
          if (!layers[i]->valid.at<uint8_t>(v, u)) continue;
          const float* p = layers[i]->image.ptr<float>(v) + size_t(u) * channels;
          double m = 0;
          for (int ch = 0; ch < channels; ++ch) m += p[ch];
          value[size_t(k)] = m / channels, here[size_t(k)] = i, ++k;
        }
        for (int a = 0; a < k; ++a)
          for (int b = 0; b < k; ++b)
            if (a != b) s[size_t(here[a]) * n + here[b]] += value[size_t(a)], c[size_t(here[a]) * n + here[b]] += 1;
      }
    std::lock_guard<std::mutex> lock(merge);
    for (size_t q = 0; q < s.size(); ++q) sum[q] += s[q], count[q] += c[q];
  });
  // Gain compensation (Brown & Lowe 2007): minimise 1/2 sum over ordered overlaps N_ij [(g_i m_ij -
  // g_j m_ji)^2 / s_n^2 + (1 - g_i)^2 / s_g^2], the means normalised by their overall level.
  std::vector<double> mean(size_t(n) * n, 0.0);
  double level = 0, level_n = 0;
  for (size_t q = 0; q < sum.size(); ++q)
    if (count[q] > 0) mean[q] = sum[q] / count[q], level += sum[q], level_n += count[q];
  std::vector<double> gains(size_t(n), 1.0);
  if (level_n > 0 && level > 0) {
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
  }
  // The feather blend: sum_i g_i w_i x_i / sum_i w_i where any layer is valid.
  out->create(size, CV_MAKETYPE(CV_32F, channels));
  if (coverage) coverage->create(size, CV_8U);
  PANOPTES_CHECK_LE(channels, 4);
  cv::parallel_for_(cv::Range(0, size.height), [&](const cv::Range& rows) {
    std::vector<const float*> img(static_cast<size_t>(n)), wt(static_cast<size_t>(n));
    std::vector<const uint8_t*> ok(static_cast<size_t>(n));
    for (int v = rows.start; v < rows.end; ++v) {
      for (int i = 0; i < n; ++i)
        img[size_t(i)] = layers[i]->image.ptr<float>(v), wt[size_t(i)] = layers[i]->weight.ptr<float>(v), ok[size_t(i)] = layers[i]->valid.ptr<uint8_t>(v);
      float* o = out->ptr<float>(v);
      uint8_t* cov = coverage ? coverage->ptr<uint8_t>(v) : nullptr;
      for (int u = 0; u < size.width; ++u) {
        float acc[4] = {0, 0, 0, 0}, wsum = 0;
        for (int i = 0; i < n; ++i) {
          if (!ok[size_t(i)][u]) continue;
          const float w = wt[size_t(i)][u], gw = float(gains[size_t(i)]) * w;
          const float* p = img[size_t(i)] + size_t(u) * channels;
          for (int ch = 0; ch < channels; ++ch) acc[ch] += gw * p[ch];
          wsum += w;
        }
        const float inv = wsum > 0 ? 1.f / wsum : 0.f;
        for (int ch = 0; ch < channels; ++ch) o[size_t(u) * channels + ch] = acc[ch] * inv;
        if (cov) cov[u] = wsum > 0 ? 255 : 0;
      }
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
