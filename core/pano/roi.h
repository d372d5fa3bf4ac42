// The paper's region of interest (docs/method.md 7): a horizon-stabilised virtual pinhole camera at
// the viewer's eye, each ROI pixel's ray given a depth from the range points, projected into
// every rig camera through its full model (eq. 10-11) and the viewer offset (eq. 12), sampled
// bilinearly into one layer per camera.
//
// Frames (docs/conventions.md): H, the horizon frame, has camera-like axes (x right, y down,
// z forward) with z level along the reference camera's heading and y along gravity. The ROI
// frame is H turned to the line of sight (azimuth right, elevation up). The rig frame is the
// reference camera's.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "core/camera/brown_conrady.h"
#include "core/geometry/pose.h"

namespace panoptes::pano {

struct RoiSpec {
  int width = 1024, height = 768;       // pixels
  double fov_w_deg = 40, fov_h_deg = 30;  // full angles (the paper's dphi_w x dphi_h)
  double look_az_deg = 0, look_el_deg = 0;  // the ROI centre's line of sight in H (q_vis)
  // The viewer's eye in H, metres. The paper's t_head of eq. 12 is -eye (t_head = [0, 2, 2],
  // "2 m up and 2 m back", is eye = [0, -2, -2]).
  Eigen::Vector3d eye_H = Eigen::Vector3d::Zero();

  bool IsValid(std::string* why) const;
  // The equivalent pinhole (pixel centres at integers): fx = W / (2 tan(fov_w / 2)), cx = W/2 - 1/2.
  double fx() const;
  double fy() const;
};

// The ray of ROI pixel (u, v) in the ROI frame, unnormalised: (x_uv, -y_uv, 1) with docs/method.md
// 7's x_uv = (2u'/W - 1) tan(fov_w/2), y_uv = -(2v'/H - 1) tan(fov_h/2) at the pixel centre
// u' = u + 1/2, v' = v + 1/2.
Eigen::Vector3d RoiPixelRay(const RoiSpec& roi, double u, double v);
// The ROI frame in H (the line of sight q_vis: azimuth about -y, then elevation).
Eigen::Matrix3d RoiOrientation(const RoiSpec& roi);

// Horizon stabilisation (docs/method.md 7 main loop step 1): the rotation R_ref_H taking H vectors
// into the reference camera's frame, from the IMU's attitude R_world_imu (world z up, from the
// attitude filter) and the camera-IMU rotation R_ref_imu (eq. 5-9).
Eigen::Matrix3d HorizonToReference(const Eigen::Matrix3d& R_world_imu, const Eigen::Matrix3d& R_ref_imu);

// Depth of each ROI pixel: the distance from the eye along its ray.
enum class DepthMethod {
  // The paper's: the plane through the three range points nearest in angle to the ray, where
  // the ray meets it inside their triangle (barycentric test); else the fallback. A k-d tree
  // over the points' directions: O(log N) per pixel.
  kPaper,
  // Continuous: a Delaunay triangulation of the range points' directions (in the ROI's image
  // plane), each pixel's ray cut with its triangle's plane; the depth is continuous across
  // triangles. A triangle across a depth step (corner distances differing by more than 25 %)
  // gives each pixel its nearest corner's distance instead; one with an edge wider than
  // max_edge_deg bridges a gap in the points and gives nothing. Outside the triangles, or
  // behind the eye: the fallback. O(1) per pixel.
  kContinuous,
};
constexpr double kNoRangeDepthM = 10000;  // the paper's |M3D| for pixels without a range

// CV_64F, height x width. `points_H`: the range sensor's points in H (metres).
cv::Mat RoiDepth(const RoiSpec& roi, const std::vector<Eigen::Vector3d>& points_H, DepthMethod method,
                 double fallback_m = kNoRangeDepthM, double max_edge_deg = 180);
// The same into `depth`, whose buffer is reused when its size holds (a live view's frames).
void RoiDepthInto(const RoiSpec& roi, const std::vector<Eigen::Vector3d>& points_H, DepthMethod method, double fallback_m,
                  double max_edge_deg, cv::Mat* depth);

// While one lives on a thread, the ROI's own loops on that thread run serially: for a background
// worker beside a live view. OpenCV's parallel_for_ runs one parallel region at a time in the
// whole process (a call while another runs is run serially), so a worker's parallel loops would
// leave the view's on one core.
class SerialRoiScope {
 public:
  SerialRoiScope();
  ~SerialRoiScope();
  SerialRoiScope(const SerialRoiScope&) = delete;
  SerialRoiScope& operator=(const SerialRoiScope&) = delete;
};

struct RoiSource {
  std::string name;
  camera::CameraModel model;
  geometry::Pose T_cam_ref;  // the reference camera's frame into this camera's
  cv::Mat image;             // as the camera delivered it: 8/16-bit or float, 1 or 3 channels
};

struct RoiLayer {
  std::string name;
  cv::Mat image;         // CV_32FC(channels of the source): `native` as float
  cv::Mat native;        // the source sampled bilinearly in its own type (0 where invalid)
  cv::Mat valid;         // CV_8U: 255 where the ray projects inside the source image
  cv::Mat map_u, map_v;  // CV_32F: the source pixel each ROI pixel samples (-1 where invalid)
  cv::Mat weight;        // CV_32F: feather weight, the distance to the source frame's border
};

// How the layers' maps are computed: exactly at the nodes of a grid of `grid` px, and inside
// each cell by bilinear interpolation of its corners where that is exact to `tolerance_px`:
// the cell's four corners project into the image and the surface it shows is planar enough
// that no camera's image moves by more than the tolerance (1/z's departure from the corners'
// interpolation times the parallax base); every other cell pixel by pixel. grid = 1: every
// pixel exactly. tests/core/roi_test.cc bounds the default against the exact path.
struct LayerOptions {
  int grid = 8;
  double tolerance_px = 0.02;

  bool IsValid(std::string* why) const;
};

// What every camera's mapping of one frame shares (eq. 10-12): each ROI pixel's point eye + D d
// in the reference frame, and the grid's smooth cells (LayerOptions), whose tolerance holds for
// the farthest of `sources` from the eye (the parallax base). Made once per frame for all of its
// cameras, whichever band each is rendered in. Holds `depth` (a shared cv::Mat header).
class RoiFrameGeometry {
 public:
  RoiFrameGeometry(const RoiSpec& roi, const Eigen::Matrix3d& R_ref_H, const cv::Mat& depth, const std::vector<RoiSource>& sources,
                   const LayerOptions& options = {});
  ~RoiFrameGeometry();
  RoiFrameGeometry(const RoiFrameGeometry&) = delete;
  RoiFrameGeometry& operator=(const RoiFrameGeometry&) = delete;
  class Impl;
  const Impl& impl() const { return *impl_; }

 private:
  std::unique_ptr<const Impl> impl_;
};

// Eq. 10-12: for each ROI pixel, the point eye + D d of its ray in H, R_ref_H into the
// reference frame, into each camera, projected through its model (nothing outside the model's
// domain or the image), sampled bilinearly.
std::vector<RoiLayer> RenderRoiLayers(const RoiSpec& roi, const Eigen::Matrix3d& R_ref_H, const cv::Mat& depth,
                                      const std::vector<RoiSource>& sources, const LayerOptions& options = {});
// The same into `layers` (one per source), reusing their buffers when the sizes hold.
void RenderRoiLayersInto(const RoiSpec& roi, const Eigen::Matrix3d& R_ref_H, const cv::Mat& depth,
                         const std::vector<RoiSource>& sources, const LayerOptions& options, std::vector<RoiLayer>* layers);
// What RenderRoiLayersInto fills of each layer: every field, or only `name`, `native` and `valid`
// (a live view's fusion; the other fields left empty).
enum class LayerParts { kAll, kNativeAndValid };
// The same over a frame's geometry made for these sources or more.
void RenderRoiLayersInto(const RoiFrameGeometry& geometry, const std::vector<RoiSource>& sources, std::vector<RoiLayer>* layers,
                         LayerParts parts = LayerParts::kAll);

// Feather blend of same-band layers (docs/method.md 7 step 4) with gain compensation: each layer's
// gain equalises its mean against its neighbours' in the overlaps (least squares, held near 1).
// CV_32FC(channels); pixels no layer covers are 0 in the image and in `coverage` (CV_8U).
cv::Mat BlendLayers(const std::vector<const RoiLayer*>& layers, cv::Mat* coverage = nullptr,
                    std::vector<double>* gains = nullptr);
// The same into `out` (and `coverage` when not null), reusing their buffers.
void BlendLayersInto(const std::vector<const RoiLayer*>& layers, cv::Mat* out, cv::Mat* coverage = nullptr,
                     std::vector<double>* gains = nullptr);
// The feather blend of same-band sources straight from their frames, in one pass over the ROI
// (what a live view shows: no per-layer maps or images): the same image, coverage and gains as
// BlendLayers(RenderRoiLayers(roi, R_ref_H, depth, sources, options)). The sources share one
// image type.
void BlendSourcesInto(const RoiSpec& roi, const Eigen::Matrix3d& R_ref_H, const cv::Mat& depth, const std::vector<RoiSource>& sources,
                      const LayerOptions& options, cv::Mat* out, cv::Mat* coverage = nullptr, std::vector<double>* gains = nullptr);
void BlendSourcesInto(const RoiFrameGeometry& geometry, const std::vector<RoiSource>& sources, cv::Mat* out, cv::Mat* coverage = nullptr,
                      std::vector<double>* gains = nullptr);

// Multi-band blending (Burt & Adelson 1983; Brown & Lowe 2007 sec. 6), the option beside the
// feather: the gain-compensated layers split into `bands` Laplacian bands; each band blended
// with its level of the Gaussian pyramid of the layers' winner masks (1 where a layer has the
// largest feather weight), so fine detail comes from one layer (no ghosting of a misregistered
// edge) and coarse brightness blends over a wide seam. Where a layer sees nothing its image is
// the feather blend (no dark fringes from the pyramid). Same outputs as BlendLayers.
cv::Mat BlendLayersMultiBand(const std::vector<const RoiLayer*>& layers, int bands = 5, cv::Mat* coverage = nullptr,
                             std::vector<double>* gains = nullptr);

}  // namespace panoptes::pano
