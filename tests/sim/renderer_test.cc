#include "sim/renderer.h"

#include <algorithm>
#include <cmath>
#include <random>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "core/calib/chessboard.h"
#include "core/calib/intrinsics.h"
#include "scenes/gltf_loader.h"
#include "scenes/target_generator.h"
#include "sim/pixel_rays.h"
#include "sim/sensor_model.h"
#include "sim/target_poses.h"

namespace panoptes::sim {
namespace {

// Planck band radiance against the independent series form of the blackbody integral:
// integral_x^inf t^3/(e^t - 1) dt = sum_n e^{-n x} (x^3/n + 3x^2/n^2 + 6x/n^3 + 6/n^4).
double SeriesBandRadiance(double T, double lo, double hi) {
  constexpr double h = 6.62607015e-34, c = 299792458.0, k = 1.380649e-23, pi = 3.14159265358979323846;
  auto tail = [&](double lambda) {
    const double x = h * c / (lambda * k * T);
    double s = 0;
    for (int n = 1; n < 200; ++n)
      s += std::exp(-n * x) * (x * x * x / n + 3 * x * x / (n * n) + 6 * x / (n * n * n) + 6.0 / (n * n * n * n));
    return s;
  };
  const double scale = 2 * std::pow(k * T, 4) / (std::pow(h, 3) * c * c);
  return scale * (tail(hi) - tail(lo));  // long wavelength = small x = larger tail
}

TEST(Radiometry, PlanckBandIntegralMatchesSeries) {
  for (double T : {200.0, 253.15, 300.0, 318.15, 400.0, 1000.0})
    EXPECT_NEAR(LwirBlackbodyRadiance(T), SeriesBandRadiance(T, kLwirLoM, kLwirHiM), 1e-8 * LwirBlackbodyRadiance(T)) << T;
  // Whole spectrum: sigma T^4 / pi.
  const double T = 300;
  const double total = 5.670374419e-8 * std::pow(T, 4) / 3.14159265358979323846;
  EXPECT_NEAR(SeriesBandRadiance(T, 1e-9, 1e9), total, 1e-7 * total);  // series truncation at n = 200
}

// A half-plane emitter at a known sub-pixel position: each pixel must hold the area-weighted
// mix of the two radiances (box pixel), to the sampling accuracy of the refinement pass.
TEST(Renderer, EdgePixelsAreAreaAveraged) {
  scenes::Scene s;
  scenes::Material hot;
  hot.lwir_emissivity = 1.0f;
  hot.temperature_K = 330.0f;
  s.materials = {hot};
  scenes::Mesh m;
  // Plane z = 1 m covering x >= 0.0123 m (camera at the origin looking down +z).
  m.positions = {{0.0123f, -10, 1}, {10, -10, 1}, {10, 10, 1}, {0.0123f, 10, 1}};
  m.indices = {0, 1, 2, 0, 2, 3};
  m.material = 0;
  s.meshes = {m};
  const EmbreeScene scene(s);
  const auto cam = camera::CameraModel::FromPinhole(64, 48, 100.0, 100.0, 31.5, 23.5);
  RenderOptions ro;
  ro.spp = 16;
  ro.adaptive_spp = 1024;
  ro.lighting.sky_temperature_K = 250.0;
  const cv::Mat img = RenderRadiance(scene, cam, geometry::Pose::Identity(), Band::kLwir, ro);
  const double L_hot = LwirBlackbodyRadiance(330.0), L_sky = LwirBlackbodyRadiance(250.0);
  const double edge_u = 31.5 + 100.0 * 0.0123;  // = 32.73: pixel 33 covers [32.5, 33.5]
  for (int x = 28; x < 38; ++x) {
    const double covered = std::clamp(x + 0.5 - edge_u, 0.0, 1.0);
    const double expected = covered * L_hot + (1 - covered) * L_sky;
    EXPECT_NEAR(img.at<float>(20, x), expected, 0.01 * (L_hot - L_sky)) << "pixel " << x;
  }
}

class DefaultTarget : public ::testing::Test {
 protected:
  scenes::TargetOptions target;
  EmbreeScene scene{scenes::MakeChessboardTarget(target)};
  camera::CameraModel cam = camera::CameraModel::FromPinhole(320, 256, 350.0, 350.2, 160.3, 127.4,
                                                             {-0.2, 0.05, 1e-4, -2e-4, 0.0});
};

TEST_F(DefaultTarget, SameSeedGivesBitIdenticalImagesOnOneAndTwoThreads) {
  PosePlanOptions po;
  po.views = 2;
  const auto poses = PlanTargetPoses(cam, target, po);
  for (Band band : {Band::kVis, Band::kLwir}) {
    RenderOptions ro;
    ro.seed = 42;
    ro.threads = 1;
    const cv::Mat a = RenderRadiance(scene, cam, poses[1].inverse(), band, ro);
    ro.threads = 2;
    const cv::Mat b = RenderRadiance(scene, cam, poses[1].inverse(), band, ro);
    ASSERT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0) << BandName(band);
    SensorModel sensor = DefaultSensorFor(band);
    sensor.width = cam.width;
    sensor.height = cam.height;
    const cv::Mat ia = ApplySensor(a, sensor, {42, 3, "cam0", true});
    cv::setNumThreads(1);
    const cv::Mat ib = ApplySensor(b, sensor, {42, 3, "cam0", true});
    cv::setNumThreads(-1);
    EXPECT_EQ(cv::norm(ia, ib, cv::NORM_INF), 0.0);
    ro.seed = 43;
    const cv::Mat c = RenderRadiance(scene, cam, poses[1].inverse(), band, ro);
    EXPECT_GT(cv::norm(a, c, cv::NORM_INF), 0.0) << "seed must change the sample jitter";
  }
}

// The default (pixel centres, 64 stratified samples where the 3 x 3 neighbourhood disagrees)
// against a 256-spp reference of a distorted view of the target: no edge pixel is left point
// sampled, edges are area-averaged to the accuracy of 64 jittered samples, and the image does not
// depend on the thread count. The bound: a straight edge crossing an 8 x 8 jittered grid leaves
// an area error of sd 1 / (sqrt(12) 8^1.5) = 1.28 % of the contrast (each of the ~8 strata it
// crosses errs uniformly by up to 1/64), the reference's own 0.45 %; RMS < 1.5 x their
// quadrature sum, 2.0 %.
TEST_F(DefaultTarget, RefinementAreaAveragesEveryEdge) {
  PosePlanOptions po;
  po.views = 2;
  const auto T = PlanTargetPoses(cam, target, po)[1].inverse();
  const double sd = std::hypot(1 / (std::sqrt(12.0) * std::pow(8.0, 1.5)), 1 / (std::sqrt(12.0) * std::pow(16.0, 1.5)));
  for (Band band : {Band::kVis, Band::kLwir}) {
    RenderOptions ref;
    ref.seed = 7;
    ref.spp = 256;
    ref.adaptive_spp = 0;
    const cv::Mat r = RenderRadiance(scene, cam, T, band, ref);
    RenderOptions def;
    def.seed = 7;
    RenderStats st;
    const cv::Mat b = RenderRadiance(scene, cam, T, band, def, &st);
    double lo, hi;
    cv::minMaxLoc(r, &lo, &hi);
    const double contrast = hi - lo;
    double sq = 0, max_err = 0;
    int edges = 0;
    for (int y = 1; y + 1 < cam.height; ++y)
      for (int x = 1; x + 1 < cam.width; ++x) {
        cv::Mat nbh = r(cv::Rect(x - 1, y - 1, 3, 3));
        double l, h;
        cv::minMaxLoc(nbh, &l, &h);
        const double e = std::abs(b.at<float>(y, x) - r.at<float>(y, x)) / contrast;
        max_err = std::max(max_err, e);
        if (h - l < 0.02 * contrast) continue;  // flat: not an edge
        ++edges;
        sq += e * e;
      }
    ASSERT_GT(edges, 1000) << BandName(band);
    const double rms = std::sqrt(sq / edges);
    std::printf("%s: edge pixels %d, refined %llu, edge RMS error %.4f of the contrast (bound %.4f), max %.4f\n", BandName(band), edges,
                static_cast<unsigned long long>(st.refined_pixels), rms, 1.5 * sd, max_err);
    EXPECT_LT(rms, 1.5 * sd) << BandName(band);
    // 64 stratified samples over a straight edge err by at most ~1/8 of the contrast; a
    // point-sampled edge pixel by up to 1/2.
    EXPECT_LT(max_err, 0.125) << BandName(band);
    def.threads = 1;
    const cv::Mat b1 = RenderRadiance(scene, cam, T, band, def);
    def.threads = 2;
    EXPECT_EQ(cv::norm(b1, RenderRadiance(scene, cam, T, band, def), cv::NORM_INF), 0.0) << BandName(band);
  }
}

// The renderer's lens inverse: a point interpolated in the corner table reprojects onto the
// pixel position it was asked for, through the scenario's most distorted lenses (cam4_vis, the wide-angle aux0_vis), to 1e-3 px.
TEST(PixelRays, InterpolatedRaysReprojectWhereAsked) {
  for (const auto& cam : {camera::CameraModel::FromPinhole(1280, 1024, 1403.5, 1403.9, 644.0, 507.1, {-0.29, 0.12, 2e-4, 4e-4, -0.025}),
                          camera::CameraModel::FromPinhole(1280, 1024, 820.0, 820.3, 639.2, 512.6, {-0.17, 0.03, 1e-4, -2e-4, 0.0})}) {
    const auto rays = PixelRays::For(cam);
    std::mt19937 g(1);
    std::uniform_real_distribution<float> U(0, 1);
    double worst = 0;
    for (int y = 0; y < cam.height; y += 7)
      for (int x = 0; x < cam.width; x += 5) {
        const float sx = U(g), sy = U(g);
        float xn[2];
        ASSERT_TRUE(rays->At(x, y, sx, sy, xn)) << x << ", " << y;
        Eigen::Vector2d uv;
        ASSERT_TRUE(cam.Project(Eigen::Vector3d(xn[0], xn[1], 1), &uv));
        worst = std::max(worst, (uv - Eigen::Vector2d(x - 0.5 + sx, y - 0.5 + sy)).norm());
      }
    std::printf("fx %.0f: largest reprojection error of an interpolated ray %.2e px\n", cam.fx(), worst);
    EXPECT_LT(worst, 1e-3);
  }
}

// The renderer's packets find the same hits as single rays: same triangle, same distance and
// barycentrics to float rounding, same facing normal; partial packets leave no stale lanes.
TEST_F(DefaultTarget, PacketHitsEqualSingleRayHits) {
  PosePlanOptions po;
  po.views = 1;
  const geometry::Pose T_world_cam = PlanTargetPoses(cam, target, po)[0].inverse();
  const Eigen::Vector3f org = T_world_cam.translation().cast<float>();
  const Eigen::Matrix3f R = T_world_cam.linear().cast<float>();
  int hits_seen = 0, misses_seen = 0;
  for (int count : {16, 7}) {
    for (int v = 0; v < cam.height; v += 9) {
      for (int u0 = 0; u0 + count <= cam.width; u0 += 37) {
        Eigen::Vector3f dirs[EmbreeScene::kPacket];
        for (int k = 0; k < count; ++k) {
          Eigen::Vector3d ray;
          ASSERT_TRUE(cam.Unproject(Eigen::Vector2d(u0 + 2 * k, v), &ray));
          dirs[k] = R * ray.cast<float>().normalized();
        }
        SurfaceHit packet[EmbreeScene::kPacket];
        scene.IntersectPacket(org, dirs, count, packet);
        for (int k = 0; k < count; ++k) {
          SurfaceHit single;
          const bool hit = scene.Intersect(org, dirs[k], 0.0f, INFINITY, &single);
          ASSERT_EQ(packet[k].mesh >= 0, hit) << u0 + 2 * k << "," << v;
          if (!hit) {
            ++misses_seen;
            continue;
          }
          ++hits_seen;
          EXPECT_EQ(packet[k].mesh, single.mesh);
          EXPECT_EQ(packet[k].triangle, single.triangle);
          EXPECT_NEAR(packet[k].t, single.t, 1e-5f * single.t);
          EXPECT_NEAR(packet[k].u, single.u, 1e-4f);
          EXPECT_NEAR(packet[k].v, single.v, 1e-4f);
          EXPECT_GT(packet[k].normal.dot(single.normal), 0.9999f);
        }
      }
    }
  }
  EXPECT_GT(hits_seen, 1000);
  EXPECT_GT(misses_seen, 100);  // the sky around the board
}

// LWIR: the heated plate is bright and the low-emissivity squares dark, the reverse of VIS.
TEST_F(DefaultTarget, LwirPatternIsInvertedRelativeToVisible) {
  geometry::Pose T_cam_target = geometry::Pose::Identity();
  T_cam_target.translation() = Eigen::Vector3d(-0.6, -0.375, 3.0);  // board centre on the axis
  const auto T_world_cam = T_cam_target.inverse();
  RenderOptions ro;
  const cv::Mat vis = RenderRadiance(scene, cam, T_world_cam, Band::kVis, ro);
  const cv::Mat lwir = RenderRadiance(scene, cam, T_world_cam, Band::kLwir, ro);
  // Centre of square (a, b) = (5, 4) (metal, a + b odd? no: 9 is odd -> plate) and (4, 4) (metal).
  auto pixel_of = [&](double x, double y) {
    Eigen::Vector2d uv;
    EXPECT_TRUE(cam.Project(T_cam_target * Eigen::Vector3d(x, y, 0), &uv));
    return cv::Point(int(std::lround(uv.x())), int(std::lround(uv.y())));
  };
  const cv::Point metal = pixel_of(3.5 * 0.15, 3.5 * 0.15), plate = pixel_of(4.5 * 0.15, 3.5 * 0.15);
  EXPECT_GT(vis.at<float>(metal), 5 * vis.at<float>(plate));
  EXPECT_LT(lwir.at<float>(metal), lwir.at<float>(plate));
  // Exact radiances: grey bodies at 318.15 K reflecting a 293.15 K ambient.
  const double Lp = LwirBlackbodyRadiance(318.15), La = LwirBlackbodyRadiance(293.15);
  EXPECT_NEAR(lwir.at<float>(plate), 0.95 * Lp + 0.05 * La, 1e-4 * Lp);
  EXPECT_NEAR(lwir.at<float>(metal), 0.08 * Lp + 0.92 * La, 1e-4 * Lp);
}

// Detected corners on a noise-free render agree with the projected truth (edge-line refiner),
// at the SWIR/LWIR resolution of the default rig.
TEST_F(DefaultTarget, DetectedCornersMatchProjectedTruth) {
  cam = camera::CameraModel::FromPinhole(640, 512, 780.0, 779.5, 318.2, 258.7, {-0.22, 0.09, 3e-4, 1e-4, -0.01});
  PosePlanOptions po;
  po.views = 4;
  const auto poses = PlanTargetPoses(cam, target, po);
  const auto object = calib::ChessboardObjectPoints(target.cols, target.rows, target.square_m);
  SensorModel sensor = DefaultSensorFor(Band::kVis);
  sensor.width = cam.width;
  sensor.height = cam.height;
  double sq = 0;
  int n = 0;
  for (size_t k = 0; k < poses.size(); ++k) {
    RenderOptions ro;
    ro.frame = k;
    const cv::Mat img = ApplySensor(RenderRadiance(scene, cam, poses[k].inverse(), Band::kVis, ro), sensor, {1, k, "cam0", false});
    calib::ChessboardOptions co;
    const auto det = calib::DetectChessboard(img, co);
    ASSERT_TRUE(det.found) << det.message;
    std::vector<Eigen::Vector2d> truth;
    for (const auto& p : object) {
      Eigen::Vector2d uv;
      ASSERT_TRUE(cam.Project(poses[k] * p, &uv));
      truth.push_back(uv);
    }
    double fwd = 0, rev = 0;
    const size_t N = truth.size();
    for (size_t i = 0; i < N; ++i) {
      fwd += (det.corners[i] - truth[i]).squaredNorm();
      rev += (det.corners[N - 1 - i] - truth[i]).squaredNorm();
    }
    sq += std::min(fwd, rev);
    n += int(N);
  }
  EXPECT_LT(std::sqrt(sq / n), 0.05);
}

// A photograph of the Khronos Duck (its base-colour texture is yellow): in colour, auto-exposed
// to its definition (the frame's 99th percentile of radiance at 80 % of saturation: 204 of 255,
// less the blur's and noise's spread), neither black nor clipped; the duck yellow (red and green
// well above blue).
TEST(Renderer, AutoExposedColourPhotographOfAKhronosModel) {
  const auto loaded = scenes::LoadGltf(std::string(PANOPTES_TEST_DATA_DIR) + "/gltf-samples/Duck/glTF/Duck.gltf");
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(1e30f), hi = -lo;
  for (const auto& m : loaded.scene.meshes)
    for (const auto& p : m.positions) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
  const Eigen::Vector3d centre = (0.5f * (lo + hi)).cast<double>();
  const double size = (hi - lo).norm();
  const EmbreeScene scene(loaded.scene);
  const auto cam = camera::CameraModel::FromPinhole(640, 480, 600, 600, 319.5, 239.5);
  // From the front-left and above, looking at the centre (camera: x right, y down, z forward).
  const Eigen::Vector3d eye = centre + size * Eigen::Vector3d(0.6, 0.5, 1.0).normalized() * 1.4;
  const Eigen::Vector3d z = (centre - eye).normalized(), x = z.cross(Eigen::Vector3d::UnitY()).normalized(), y = z.cross(x);
  geometry::Pose T = geometry::Pose::Identity();
  T.linear() << x, y, z;
  T.translation() = eye;
  RenderOptions ro;
  ro.lighting.sun_direction_world = Eigen::Vector3d(0.3, 1, 0.4);
  SensorModel sensor = DefaultSensorFor(Band::kVis);
  sensor.width = cam.width, sensor.height = cam.height;
  sensor.auto_exposure = true;
  const cv::Mat rgb = RenderRadianceRgb(scene, cam, T, ro);
  const cv::Mat photo = ApplySensor(rgb, sensor, {1, 0, "cam0", true});
  ASSERT_EQ(photo.type(), CV_8UC3);
  cv::Mat gray;
  cv::cvtColor(photo, gray, cv::COLOR_BGR2GRAY);
  auto quantile = [](const cv::Mat& g, double q) {
    std::vector<uint8_t> v(g.begin<uint8_t>(), g.end<uint8_t>());
    std::nth_element(v.begin(), v.begin() + std::ptrdiff_t(q * double(v.size() - 1)), v.end());
    return double(v[size_t(q * double(v.size() - 1))]);
  };
  std::vector<cv::Mat> ch;
  cv::split(photo, ch);
  double p99 = 0;
  for (const auto& c : ch) p99 = std::max(p99, quantile(c, 0.99));
  EXPECT_GT(p99, 0.8 * 255 - 25);
  EXPECT_LT(p99, 0.8 * 255 + 15);
  EXPECT_LT(double(cv::countNonZero(gray >= 255)) / double(gray.total()), 0.01);  // not clipped
  // The duck: pixels whose radiance differs from the sky's (the frame's corner sees sky).
  cv::Mat duck = cv::Mat::zeros(photo.size(), CV_8U);
  const cv::Vec3f sky = rgb.at<cv::Vec3f>(0, 0);
  for (int r = 0; r < rgb.rows; ++r)
    for (int c = 0; c < rgb.cols; ++c) {
      const auto L = rgb.at<cv::Vec3f>(r, c);
      if (std::abs(L[0] - sky[0]) + std::abs(L[1] - sky[1]) + std::abs(L[2] - sky[2]) > 0.05 * (sky[0] + sky[1] + sky[2])) duck.at<uint8_t>(r, c) = 255;
    }
  ASSERT_GT(cv::countNonZero(duck), 5000);
  const cv::Scalar m = cv::mean(photo, duck);  // B, G, R
  EXPECT_GT(m[2], 1.5 * m[0]) << m;
  EXPECT_GT(m[1], 1.3 * m[0]) << m;
  // The sky blue.
  const cv::Vec3b px = photo.at<cv::Vec3b>(0, 0);
  EXPECT_GT(px[0], px[2]) << px;
}

TEST(SensorModel, LwirTemporalAndFixedPatternNoiseMatchNetd) {
  const SensorModel s = SensorPreset("lwir_640");
  cv::Mat radiance(256, 256, CV_32F, cv::Scalar(LwirBlackbodyRadiance(300.0)));
  const cv::Mat a = ApplySensor(radiance, s, {7, 0, "cam2", true});
  const cv::Mat b = ApplySensor(radiance, s, {7, 1, "cam2", true});
  cv::Mat fa, fb, diff;
  a.convertTo(fa, CV_64F);
  b.convertTo(fb, CV_64F);
  // Frame difference: the fixed pattern cancels, temporal noise adds twice.
  diff = fa - fb;
  cv::Scalar mean, sd;
  cv::meanStdDev(diff, mean, sd);
  const double temporal_K = sd[0] / std::sqrt(2.0) / s.counts_per_K;
  EXPECT_NEAR(temporal_K, s.netd_K, 0.05 * s.netd_K);  // 65k samples: ~0.3 % sampling error
  cv::meanStdDev(fa, mean, sd);
  EXPECT_NEAR(mean[0], s.offset_counts, 0.5);
  const double total_K = sd[0] / s.counts_per_K;
  EXPECT_NEAR(total_K, std::hypot(s.netd_K, s.fpn_residual_K), 0.05 * s.netd_K);
}

TEST(SensorModel, PhotonTransferShotNoiseVarianceEqualsSignal) {
  SensorModel s = SensorPreset("vis_1280");
  s.prnu = 0;
  s.dsnu_e = 0;
  s.read_noise_e = 0;
  s.psf_sigma_px = 0;
  s.bits = 16;  // keep quantisation below the noise
  s.gain_dn_per_e = 1.0;
  const double electrons = 4000;
  cv::Mat radiance(256, 256, CV_32F, cv::Scalar(electrons / (s.ElectronsPerRadianceSecond() * s.exposure_s)));
  cv::Mat img;
  ApplySensor(radiance, s, {3, 0, "cam0", true}).convertTo(img, CV_64F);
  cv::Scalar mean, sd;
  cv::meanStdDev(img, mean, sd);
  EXPECT_NEAR(mean[0], electrons, 1.0);
  EXPECT_NEAR(sd[0] * sd[0], electrons, 0.03 * electrons);
}

TEST(PosePlanner, EveryViewShowsTheWholeBoardAndPlansDifferInCoverage) {
  const auto cam = camera::CameraModel::FromPinhole(640, 512, 780.0, 779.5, 318.2, 258.7, {-0.22, 0.09, 3e-4, 1e-4, -0.01});
  scenes::TargetOptions t;
  PosePlanOptions po;
  const auto object = calib::ChessboardObjectPoints(t.cols, t.rows, t.square_m);
  std::vector<std::vector<Eigen::Vector2d>> cover, side;
  for (auto plan : {PosePlan::kCoverFrame, PosePlan::kOneSided}) {
    po.plan = plan;
    const auto poses = PlanTargetPoses(cam, t, po);
    ASSERT_EQ(poses.size(), 15u);
    for (const auto& T : poses) {
      auto& pts = (plan == PosePlan::kCoverFrame ? cover : side).emplace_back();
      for (const auto& p : object) {
        Eigen::Vector2d uv;
        ASSERT_TRUE(cam.Project(T * p, &uv));
        EXPECT_GE(uv.x(), 0);
        EXPECT_LT(uv.x(), cam.width);
        EXPECT_GE(uv.y(), 0);
        EXPECT_LT(uv.y(), cam.height);
        pts.push_back(uv);
      }
      // Board at least ~half the frame width (docs/method.md 1, step 1) at the nominal distance: the
      // inner corners span (cols - 1) / (cols + 1) of the board, the distance varies by up to
      // +10 %, and a tilt of up to 45 deg foreshortens one direction only, so the corner
      // diagonal is at least board_fraction x 0.8 / 1.1 x cos 45 deg of the width.
      double diagonal = 0;
      for (const auto& a : pts)
        for (const auto& b : pts) diagonal = std::max(diagonal, (a - b).norm());
      if (plan == PosePlan::kCoverFrame)
        EXPECT_GT(diagonal, po.board_fraction * (t.cols - 1.0) / (t.cols + 1.0) / 1.1 * std::cos(M_PI / 4) * cam.width);
    }
  }
  const double c_cover = calib::CornerCoverage(cover, 640, 512, 8, 6), c_side = calib::CornerCoverage(side, 640, 512, 8, 6);
  EXPECT_GT(c_cover, 0.85);
  EXPECT_LT(c_side, 0.7);
}

}  // namespace
}  // namespace panoptes::sim
