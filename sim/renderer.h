// Multispectral ray-traced rendering: the camera model generates rays through the inverse of its
// lens distortion (sim/pixel_rays.h), the Embree scene intersects them in 16-ray packets along
// each row, the integrator returns band radiance. Pixel centres first, then stratified samples
// where the neighbourhood shows an edge, so edges are area-averaged; sample positions come from a
// counter-based stream keyed by (seed, frame, pixel, sample): a seed gives the same image on any
// thread count.
#pragma once

#include <cstdint>
#include <string>

#include <opencv2/core.hpp>

#include "core/camera/brown_conrady.h"
#include "core/geometry/pose.h"
#include "sim/embree_scene.h"
#include "sim/radiometry.h"

namespace panoptes::sim {

struct RenderOptions {
  // Base samples per pixel: 1 is the pixel centre (exact where the radiance is flat or linear
  // across the pixel); a perfect square a jittered n x n grid, other counts a Latin hypercube.
  int spp = 1;
  // Refinement: a pixel is re-sampled with adaptive_spp stratified samples when any of its 8
  // neighbours' base values differs from its own by more than adaptive_threshold (relative to the
  // larger). A straight edge that crosses a pixel always separates its centre from one of its
  // neighbours' centres, so every edge pixel is area-averaged (to ~1 % of the contrast at 64
  // samples, tests/sim/renderer_test.cc); features thinner than a pixel that fall between pixel
  // centres are missed. Edges are a small share of the pixels, so this costs about 2 rays per
  // pixel. The decisions read the finished base image: identical for any thread count. 0: off.
  int adaptive_spp = 64;
  double adaptive_threshold = 0.02;
  uint64_t seed = 0;   // sample jitter stream
  uint64_t frame = 0;  // frame counter (decorrelates jitter between views)
  bool cast_shadows = false;  // sun shadow rays (off: open-field targets do not self-shadow)
  int threads = 0;            // 0 = all cores; results are identical for any value
  // VIS only: -1 the albedo's luminance (a mono camera); 0, 1, 2 its red, green or blue (one
  // channel of a white-balanced colour camera; RenderRadianceRgb renders all three).
  int vis_channel = -1;
  Lighting lighting;

  bool IsValid(std::string* why) const;
};

struct RenderStats {
  uint64_t primary_rays = 0;
  uint64_t refined_pixels = 0;        // pixels re-sampled by the refinement pass
  uint64_t failed_unprojections = 0;  // samples outside the lens model's domain (rendered black)
};

// Band radiance (W m^-2 sr^-1), CV_32F, camera.height x camera.width. T_world_cam places the
// camera (x right, y down, z forward) in the scene's world frame.
cv::Mat RenderRadiance(const EmbreeScene& scene, const camera::CameraModel& camera,
                       const geometry::Pose& T_world_cam, Band band, const RenderOptions& options,
                       RenderStats* stats = nullptr);
// VIS radiance per colour channel (CV_32FC3, OpenCV's B, G, R order) from the materials' linear
// RGB albedo and textures, the same samples in every channel (no colour fringes from jitter).
// A Bayer mosaic and its demosaicing are not modelled.
cv::Mat RenderRadianceRgb(const EmbreeScene& scene, const camera::CameraModel& camera, const geometry::Pose& T_world_cam,
                          const RenderOptions& options, RenderStats* stats = nullptr);

}  // namespace panoptes::sim
