#include "sim/renderer.h"

#include <atomic>
#include <cmath>
#include <sstream>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "core/common/counter_rng.h"
#include "core/common/error.h"
#include "sim/pixel_rays.h"

namespace panoptes::sim {
namespace {

constexpr double kInvPi = 0.31830988618379067154;

float Luminance(const Eigen::Vector3f& rgb) { return 0.2126f * rgb.x() + 0.7152f * rgb.y() + 0.0722f * rgb.z(); }

// Band radiance leaving the surface point toward the camera.
class Integrator {
 public:
  Integrator(const EmbreeScene& scene, Band band, const RenderOptions& o)
      : scene_(scene), band_(band), options_(o), sun_(o.lighting.sun_direction_world.normalized().cast<float>()) {
    const auto& L = o.lighting;
    const auto& sc = scene.scene();
    const size_t n = sc.materials.size() + 1;  // last entry: the default material
    lwir_.resize(n);
    const double L_amb = LwirBlackbodyRadiance(L.ambient_temperature_K);
    for (size_t i = 0; i < n; ++i) {
      static const scenes::Material kDefault;
      const auto& m = i < sc.materials.size() ? sc.materials[i] : kDefault;
      const double T = std::isnan(m.temperature_K) ? L.ambient_temperature_K : m.temperature_K;
      // Kirchhoff: opaque grey body, reflectance 1 - emissivity of a diffuse ambient at T_amb.
      lwir_[i] = float(m.lwir_emissivity * LwirBlackbodyRadiance(T) + (1 - m.lwir_emissivity) * L_amb);
    }
    switch (band) {
      case Band::kVis: {
        // A colour channel: the sky's light in its colour (unit luminance), the sun white.
        const Eigen::Vector3f sky = L.sky_rgb.cast<float>() / Luminance(L.sky_rgb.cast<float>());
        const float tint = o.vis_channel < 0 ? 1.0f : sky[o.vis_channel];
        sun_E_ = L.sun_irradiance_vis, sky_E_ = L.sky_irradiance_vis * tint, miss_ = float(L.sky_radiance_vis * tint);
        break;
      }
      case Band::kSwir: sun_E_ = L.sun_irradiance_swir; sky_E_ = L.sky_irradiance_swir; miss_ = L.sky_radiance_swir; break;
      case Band::kLwir: miss_ = float(LwirBlackbodyRadiance(L.sky_temperature_K)); break;
    }
  }

  float Miss() const { return miss_; }

  float Shade(const Eigen::Vector3f& p, const SurfaceHit& hit) const {
    const auto& sc = scene_.scene();
    const auto& mesh = sc.meshes[hit.mesh];
    const size_t mi = mesh.material >= 0 ? size_t(mesh.material) : sc.materials.size();
    if (band_ == Band::kLwir) return lwir_[mi];
    const scenes::Material& m = sc.MaterialOf(mesh);
    float rho;
    if (band_ == Band::kVis) {
      Eigen::Vector3f albedo = m.vis_albedo;
      if (m.vis_texture >= 0 && !mesh.texcoords.empty()) {
        const uint32_t* tri = &mesh.indices[3 * size_t(hit.triangle)];
        const Eigen::Vector2f uv = (1 - hit.u - hit.v) * mesh.texcoords[tri[0]] + hit.u * mesh.texcoords[tri[1]] +
                                   hit.v * mesh.texcoords[tri[2]];
        albedo = albedo.cwiseProduct(sc.textures[m.vis_texture].SampleBilinear(uv.x(), uv.y()));
      }
      rho = options_.vis_channel < 0 ? Luminance(albedo) : albedo[options_.vis_channel];
    } else {
      rho = m.swir_reflectance;
    }
    float cos_sun = std::max(0.0f, hit.normal.dot(sun_));
    if (cos_sun > 0 && options_.cast_shadows &&
        scene_.Occluded(p + 1e-4f * hit.normal, sun_, 0.0f, std::numeric_limits<float>::infinity()))
      cos_sun = 0;
    return float(rho * kInvPi * (sun_E_ * cos_sun + sky_E_));
  }

 private:
  const EmbreeScene& scene_;
  Band band_;
  const RenderOptions& options_;
  Eigen::Vector3f sun_;
  double sun_E_ = 0, sky_E_ = 0;
  float miss_ = 0;
  std::vector<float> lwir_;
};

// The samples queued for one 16-ray packet along a row (a packet never spans rows, so the image
// does not depend on how the rows are shared between threads). Flush traces them and hands each
// sample's radiance to add(pixel, value).
struct PacketQueue {
  Eigen::Vector3f dirs[EmbreeScene::kPacket];
  int owner[EmbreeScene::kPacket];
  SurfaceHit hits[EmbreeScene::kPacket];
  int queued = 0;

  template <class Add>
  void Flush(const EmbreeScene& scene, const Integrator& integrator, const Eigen::Vector3f& org, Add add) {
    scene.IntersectPacket(org, dirs, queued, hits);
    for (int k = 0; k < queued; ++k) add(owner[k], hits[k].mesh >= 0 ? integrator.Shade(org + hits[k].t * dirs[k], hits[k]) : integrator.Miss());
    queued = 0;
  }
};

}  // namespace

bool RenderOptions::IsValid(std::string* why) const {
  std::ostringstream os;
  if (spp < 1 || spp > 4096) os << "spp = " << spp << " must be in 1..4096";
  else if (adaptive_spp < 0 || adaptive_spp > 4096) os << "adaptive_spp = " << adaptive_spp << " must be in 0..4096";
  else if (!(adaptive_threshold >= 0)) os << "adaptive_threshold = " << adaptive_threshold << " must be >= 0";
  else if (threads < 0) os << "threads = " << threads << " must be >= 0";
  else if (vis_channel < -1 || vis_channel > 2) os << "vis_channel = " << vis_channel << " must be -1 (luminance) or 0..2";
  else if (!(lighting.sky_rgb.minCoeff() > 0)) os << "sky_rgb must be positive";
  else if (!(lighting.ambient_temperature_K > 0 && lighting.sky_temperature_K > 0)) os << "temperatures must be > 0 K";
  else if (!(lighting.sun_direction_world.norm() > 0)) os << "sun_direction_world must be non-zero";
  else return true;
  if (why) *why = os.str();
  return false;
}

cv::Mat RenderRadiance(const EmbreeScene& scene, const camera::CameraModel& camera,
                       const geometry::Pose& T_world_cam, Band band, const RenderOptions& options,
                       RenderStats* stats) {
  std::string why;
  PANOPTES_CHECK_MSG(options.IsValid(&why), why);
  PANOPTES_CHECK(camera.width > 0 && camera.height > 0);
  const int W = camera.width, H = camera.height;
  const CounterRng rng(options.seed, CounterRng::StreamId("pixel_samples"));
  const Integrator integrator(scene, band, options);
  const Eigen::Matrix3f R = T_world_cam.linear().cast<float>();
  const Eigen::Vector3f org = T_world_cam.translation().cast<float>();
  const auto rays = PixelRays::For(camera);
  const double* P = camera.params.data();
  const double fx = P[camera::BrownConrady::kFx], fy = P[camera::BrownConrady::kFy];
  const double cx = P[camera::BrownConrady::kCx], cy = P[camera::BrownConrady::kCy];

  // World direction of sample s of n over pixel (x, y): n = 1 the pixel centre, n = g * g a
  // jittered g x g grid, other n a Latin hypercube. `salt` separates the streams of the base and
  // the refinement pass; `prefix` is rng.Prefix(frame, pixel). False outside the lens model.
  auto sample_ray = [&](int x, int y, int s, int n, int g, uint64_t prefix, uint64_t salt, Eigen::Vector3f* dir) {
    float sx = 0.5f, sy = 0.5f;
    if (n > 1) {
      // Both jitters from one 64-bit draw (32 bits each are ample for a sub-pixel offset).
      const uint64_t bits = CounterRng::FromPrefix(prefix, salt + uint64_t(s));
      const double jx = double(bits >> 32) * 0x1.0p-32, jy = double(bits & 0xFFFFFFFFu) * 0x1.0p-32;
      if (g > 0) {
        sx = float((s % g + jx) / g);
        sy = float((s / g + jy) / g);
      } else {  // the y stratum of sample s is its rank under a per-pixel key
        const uint64_t ks = CounterRng::FromPrefix(prefix, salt + 1000003u + s);
        int rank = 0;
        for (int t = 0; t < n; ++t) rank += CounterRng::FromPrefix(prefix, salt + 1000003u + t) < ks;
        sx = float((s + jx) / n);
        sy = float((rank + jy) / n);
      }
    }
    float xn[2];
    if (!rays->At(x, y, sx, sy, xn)) {  // a pixel at the edge of the lens model: solve exactly
      const double xd[2] = {(x - 0.5 + sx - cx) / fx, (y - 0.5 + sy - cy) / fy};
      double e[2];
      if (!camera::BrownConrady::Undistort(P, xd, e)) return false;
      xn[0] = float(e[0]), xn[1] = float(e[1]);
    }
    *dir = R * Eigen::Vector3f(xn[0], xn[1], 1.0f).normalized();
    return true;
  };

  // Traces n samples of each listed pixel of row y (in 16-ray packets along the row, so the
  // image does not depend on how rows are shared between threads) and writes their means.
  struct Row {
    std::vector<double> sum;
    PacketQueue q;
    uint64_t failed = 0;
  };
  auto trace_pixels = [&](Row& r, int y, const std::vector<int>& xs, int n, uint64_t salt, float* out_row) {
    const int side = int(std::lround(std::sqrt(double(n))));
    const int g = side * side == n ? side : 0;
    auto flush = [&] { r.q.Flush(scene, integrator, org, [&](int x, float v) { r.sum[size_t(x)] += v; }); };
    for (int x : xs) {
      r.sum[size_t(x)] = 0;
      const uint64_t prefix = n > 1 ? rng.Prefix(options.frame, uint64_t(y) * W + x) : 0;
      for (int s = 0; s < n; ++s) {
        if (!sample_ray(x, y, s, n, g, prefix, salt, &r.q.dirs[r.q.queued])) {
          ++r.failed;  // outside the lens model: black
          continue;
        }
        r.q.owner[r.q.queued] = x;
        if (++r.q.queued == EmbreeScene::kPacket) flush();
      }
    }
    if (r.q.queued) flush();
    for (int x : xs) out_row[x] = float(r.sum[size_t(x)] / n);
  };

  cv::Mat out(H, W, CV_32F);
  std::atomic<uint64_t> failed{0}, refined{0};
  const int threads = options.threads > 0 ? options.threads : tbb::task_arena::automatic;
  tbb::task_arena arena(threads);
  // Pass 1: the base samples of every pixel.
  arena.execute([&] {
    tbb::parallel_for(tbb::blocked_range<int>(0, H, 4), [&](const tbb::blocked_range<int>& rows) {
      Row r;
      r.sum.resize(size_t(W));
      std::vector<int> all(static_cast<size_t>(W));
      for (int x = 0; x < W; ++x) all[size_t(x)] = x;
      for (int y = rows.begin(); y < rows.end(); ++y) trace_pixels(r, y, all, options.spp, 0, out.ptr<float>(y));
      failed += r.failed;
    });
  });
  if (options.adaptive_spp > 0) {
    // Pass 2: which pixels differ from a neighbour (read from the base image only), then pass 3
    // re-samples those, writing into the image nobody reads any more.
    cv::Mat refine(H, W, CV_8U);
    const float thr = float(options.adaptive_threshold);
    arena.execute([&] {
      tbb::parallel_for(tbb::blocked_range<int>(0, H, 16), [&](const tbb::blocked_range<int>& rows) {
        for (int y = rows.begin(); y < rows.end(); ++y) {
          const float* b = out.ptr<float>(y);
          uint8_t* m = refine.ptr<uint8_t>(y);
          for (int x = 0; x < W; ++x) {
            bool differs = false;
            for (int dy = -1; dy <= 1 && !differs; ++dy) {
              if (y + dy < 0 || y + dy >= H) continue;
              const float* r = out.ptr<float>(y + dy);
              for (int dx = -1; dx <= 1 && !differs; ++dx)
                if (x + dx >= 0 && x + dx < W)
                  differs = std::abs(r[x + dx] - b[x]) > thr * std::max({std::abs(r[x + dx]), std::abs(b[x]), 1e-30f});
            }
            m[x] = differs;
          }
        }
      });
    });
    arena.execute([&] {
      tbb::parallel_for(tbb::blocked_range<int>(0, H, 4), [&](const tbb::blocked_range<int>& rows) {
        Row r;
        r.sum.resize(size_t(W));
        std::vector<int> xs;
        for (int y = rows.begin(); y < rows.end(); ++y) {
          xs.clear();
          const uint8_t* m = refine.ptr<uint8_t>(y);
          for (int x = 0; x < W; ++x)
            if (m[x]) xs.push_back(x);
          trace_pixels(r, y, xs, options.adaptive_spp, uint64_t(1) << 32, out.ptr<float>(y));
          refined += xs.size();
        }
        failed += r.failed;
      });
    });
  }
  if (stats) {
    stats->primary_rays += uint64_t(W) * H * options.spp + refined * uint64_t(options.adaptive_spp);
    stats->refined_pixels += refined;
    stats->failed_unprojections += failed;
  }
  return out;
}

cv::Mat RenderRadianceRgb(const EmbreeScene& scene, const camera::CameraModel& camera, const geometry::Pose& T_world_cam,
                          const RenderOptions& options, RenderStats* stats) {
  std::vector<cv::Mat> bgr(3);
  RenderOptions o = options;
  for (int c = 0; c < 3; ++c) {
    o.vis_channel = c;  // red, green, blue
    RenderStats st;
    bgr[size_t(2 - c)] = RenderRadiance(scene, camera, T_world_cam, Band::kVis, o, &st);
    if (stats) stats->primary_rays += st.primary_rays, stats->refined_pixels += st.refined_pixels, stats->failed_unprojections += st.failed_unprojections;
  }
  cv::Mat out;
  cv::merge(bgr, out);
  return out;
}

}  // namespace panoptes::sim
