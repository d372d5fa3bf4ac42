#include "core/pano/roi.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>

#include <Eigen/Dense>
#include <opencv2/flann.hpp>
#include <opencv2/imgproc.hpp>

#include "core/common/error.h"

namespace panoptes::pano {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

// Every ROI pixel's unit ray in H, row-major.
std::vector<Eigen::Vector3d> RaysH(const RoiSpec& roi) {
  const Eigen::Matrix3d R = RoiOrientation(roi);
  std::vector<Eigen::Vector3d> rays(size_t(roi.width) * roi.height);
  for (int v = 0; v < roi.height; ++v)
    for (int u = 0; u < roi.width; ++u) rays[size_t(v) * roi.width + u] = (R * RoiPixelRay(roi, u, v)).normalized();
  return rays;
}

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

void DepthPaper(const RoiSpec& roi, const std::vector<Eigen::Vector3d>& points, const std::vector<Eigen::Vector3d>& rays,
                cv::Mat* depth) {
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
  cv::flann::Index index(features, cv::flann::KDTreeIndexParams(1), cvflann::FLANN_DIST_L2);
  cv::Mat queries(int(rays.size()), 3, CV_32F);
  for (size_t i = 0; i < rays.size(); ++i)
    for (int k = 0; k < 3; ++k) queries.at<float>(int(i), k) = float(rays[i][k]);
  cv::Mat indices, dists;
  index.knnSearch(queries, indices, dists, 3, cv::flann::SearchParams(-1));  // unlimited checks: exact
  for (size_t i = 0; i < rays.size(); ++i) {
    const int* nn = indices.ptr<int>(int(i));
    bool inside = false;
    const double t = RayTriangle(roi.eye_H, rays[i], pts[size_t(nn[0])], pts[size_t(nn[1])], pts[size_t(nn[2])], &inside);
    if (inside && t > 0) depth->at<double>(int(i / size_t(roi.width)), int(i % size_t(roi.width))) = t;
  }
}

void DepthContinuous(const RoiSpec& roi, const std::vector<Eigen::Vector3d>& points, const std::vector<Eigen::Vector3d>& rays,
                     double max_edge_rad, cv::Mat* depth) {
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
  for (const auto& tri : triangles) {
    std::array<cv::Point2d, 3> q;
    std::array<size_t, 3> id;
    bool known = true;
    for (int k = 0; k < 3; ++k) {
      const auto it = vertex.find({tri[2 * k], tri[2 * k + 1]});
      known &= it != vertex.end();
      if (!known) break;
      id[k] = it->second;
      q[k] = {tri[2 * k], tri[2 * k + 1]};
    }
    if (!known) continue;
    // A triangle whose corners' distances differ by more than `kStep` spans a depth step (an
    // edge of a building against what lies behind it): no surface is interpolated across it;
    // each pixel takes its nearest corner's distance (the step falls between the points).
    std::array<double, 3> dist;
    for (int k = 0; k < 3; ++k) dist[size_t(k)] = (pts[id[size_t(k)]] - roi.eye_H).norm();
    constexpr double kStep = 1.25;
    const bool step = *std::max_element(dist.begin(), dist.end()) > kStep * *std::min_element(dist.begin(), dist.end());
    // A triangle wider than `max_edge_rad` bridges a gap in the points (sky between roofs, the
    // field above the lidar's): nothing is known there, the fallback stays.
    bool wide = false;
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d a = pts[id[size_t(k)]] - roi.eye_H, b = pts[id[size_t((k + 1) % 3)]] - roi.eye_H;
      wide |= a.normalized().dot(b.normalized()) < std::cos(max_edge_rad);
    }
    if (wide) continue;
    // Scanline over the rows the triangle spans: every pixel centre inside it, once.
    const double ylo = std::min({q[0].y, q[1].y, q[2].y}), yhi = std::max({q[0].y, q[1].y, q[2].y});
    for (int v = std::max(0, int(std::ceil(ylo - 1e-9))); v <= std::min(roi.height - 1, int(std::floor(yhi + 1e-9))); ++v) {
      double xl = 1e300, xr = -1e300;
      for (int k = 0; k < 3; ++k) {
        const cv::Point2d &a = q[k], &b = q[(k + 1) % 3];
        if ((v - a.y) * (v - b.y) > 0 || a.y == b.y) continue;
        const double x = a.x + (v - a.y) / (b.y - a.y) * (b.x - a.x);
        xl = std::min(xl, x), xr = std::max(xr, x);
      }
      for (int u = std::max(0, int(std::ceil(xl - 1e-9))); u <= std::min(roi.width - 1, int(std::floor(xr + 1e-9))); ++u) {
        if (step) {  // across a depth step: the distance of the nearest vertex in the image
          size_t best = 0;
          double best_d2 = 1e300;
          for (int k = 0; k < 3; ++k) {
            const double d2 = (q[k].x - u) * (q[k].x - u) + (q[k].y - v) * (q[k].y - v);
            if (d2 < best_d2) best = size_t(k), best_d2 = d2;
          }
          depth->at<double>(v, u) = dist[best];
          continue;
        }
        bool inside = false;
        const double t = RayTriangle(roi.eye_H, rays[size_t(v) * roi.width + u], pts[id[0]], pts[id[1]], pts[id[2]], &inside);
        if (t > 0) depth->at<double>(v, u) = t;  // the scanline decided "inside"; the plane gives the depth
      }
    }
  }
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
  std::string why;
  PANOPTES_INPUT_CHECK(roi.IsValid(&why), "roi", why);
  cv::Mat depth(roi.height, roi.width, CV_64F, cv::Scalar(fallback_m));
  const auto rays = RaysH(roi);
  if (method == DepthMethod::kPaper) DepthPaper(roi, points_H, rays, &depth);
  else DepthContinuous(roi, points_H, rays, max_edge_deg * kDeg, &depth);
  return depth;
}

std::vector<RoiLayer> RenderRoiLayers(const RoiSpec& roi, const Eigen::Matrix3d& R_ref_H, const cv::Mat& depth,
                                      const std::vector<RoiSource>& sources) {
  std::string why;
  PANOPTES_INPUT_CHECK(roi.IsValid(&why), "roi", why);
  PANOPTES_CHECK(depth.type() == CV_64F && depth.rows == roi.height && depth.cols == roi.width);
  const auto rays = RaysH(roi);
  std::vector<Eigen::Vector3d> X_ref(rays.size());
  for (size_t i = 0; i < rays.size(); ++i)
    X_ref[i] = R_ref_H * (roi.eye_H + depth.at<double>(int(i / size_t(roi.width)), int(i % size_t(roi.width))) * rays[i]);
  std::vector<RoiLayer> layers;
  for (const auto& s : sources) {
    PANOPTES_INPUT_CHECK(!s.image.empty() && s.image.cols == s.model.width && s.image.rows == s.model.height, s.name,
                         "image is " << s.image.cols << "x" << s.image.rows << ", its camera model " << s.model.width << "x" << s.model.height);
    RoiLayer L;
    L.name = s.name;
    L.map_u.create(roi.height, roi.width, CV_32F);
    L.map_v.create(roi.height, roi.width, CV_32F);
    L.valid = cv::Mat::zeros(roi.height, roi.width, CV_8U);
    L.weight = cv::Mat::zeros(roi.height, roi.width, CV_32F);
    const double feather = 0.1 * std::min(s.model.width, s.model.height);
    cv::parallel_for_(cv::Range(0, roi.height), [&](const cv::Range& rows) {
      for (int v = rows.start; v < rows.end; ++v)
        for (int u = 0; u < roi.width; ++u) {
          Eigen::Vector2d uv;
          const bool ok = s.model.Project(s.T_cam_ref * X_ref[size_t(v) * roi.width + u], &uv) && uv.x() >= 0 && uv.y() >= 0 &&
                          uv.x() <= s.model.width - 1 && uv.y() <= s.model.height - 1;
          L.map_u.at<float>(v, u) = ok ? float(uv.x()) : -1.f;
          L.map_v.at<float>(v, u) = ok ? float(uv.y()) : -1.f;
          if (!ok) continue;
          L.valid.at<uint8_t>(v, u) = 255;
          const double border = std::min({uv.x(), uv.y(), s.model.width - 1 - uv.x(), s.model.height - 1 - uv.y()});
          L.weight.at<float>(v, u) = float(std::min(1.0, (border + 0.5) / feather));
        }
    });
    cv::Mat src;
    s.image.convertTo(src, CV_MAKETYPE(CV_32F, s.image.channels()));
    cv::remap(src, L.image, L.map_u, L.map_v, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar::all(0));
    layers.push_back(std::move(L));
  }
  return layers;
}

cv::Mat BlendLayers(const std::vector<const RoiLayer*>& layers, cv::Mat* coverage, std::vector<double>* gains_out) {
  PANOPTES_CHECK(!layers.empty());
  const int n = int(layers.size());
  const cv::Size size = layers[0]->image.size();
  const int channels = layers[0]->image.channels();
  // Gain compensation (Brown & Lowe 2007): minimise 1/2 sum over ordered overlaps N_ij [(g_i m_ij -
  // g_j m_ji)^2 / s_n^2 + (1 - g_i)^2 / s_g^2], the means normalised by their overall level.
  std::vector<double> mean(size_t(n) * n, 0.0);
  std::vector<double> count(size_t(n) * n, 0.0);
  double level = 0, level_n = 0;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      if (i == j) continue;
      cv::Mat both = layers[i]->valid & layers[j]->valid;
      const double c = cv::countNonZero(both);
      if (c == 0) continue;
      const cv::Scalar m = cv::mean(layers[i]->image, both);
      double s = 0;
      for (int k = 0; k < channels; ++k) s += m[k];
      mean[size_t(i) * n + j] = s / channels;
      count[size_t(i) * n + j] = c;
      level += c * s / channels, level_n += c;
    }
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
  cv::Mat sum = cv::Mat::zeros(size, CV_MAKETYPE(CV_32F, channels)), wsum = cv::Mat::zeros(size, CV_32F);
  for (int i = 0; i < n; ++i) {
    cv::Mat w;
    layers[i]->weight.copyTo(w);
    w.setTo(0, ~layers[i]->valid);
    cv::Mat wc;
    cv::merge(std::vector<cv::Mat>(size_t(channels), w), wc);
    sum += layers[i]->image.mul(wc, gains[size_t(i)]);
    wsum += w;
  }
  cv::Mat out;
  cv::Mat inv;
  cv::max(wsum, 1e-12f, inv);
  cv::Mat invc;
  cv::merge(std::vector<cv::Mat>(size_t(channels), 1 / inv), invc);
  out = sum.mul(invc);
  if (coverage) *coverage = wsum > 0;
  if (gains_out) *gains_out = gains;
  return out;
}

}  // namespace panoptes::pano
