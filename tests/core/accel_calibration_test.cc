#include "core/imu/accel_calibration.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "core/common/error.h"

namespace panoptes::imu {
namespace {

// A sensor with known errors, read at static positions: a = T K g + b + noise (counts).
struct TruthSensor {
  Eigen::Vector3d scale{16384 * 1.02, 16384 * 0.985, 16384 * 1.01};  // counts per g (MPU, +-2 g)
  Eigen::Vector3d bias{-310, 205, 540};                               // counts
  Eigen::Matrix3d T = Eigen::Matrix3d::Identity();
  double noise_counts = 8.0;  // per averaged position reading
  StaticPosition Read(const Eigen::Vector3d& g, std::mt19937_64* rng) const {
    std::normal_distribution<double> n(0, noise_counts);
    StaticPosition p;
    p.gravity = g;
    p.mean_reading = T * scale.cwiseProduct(g) + bias + Eigen::Vector3d(n(*rng), n(*rng), n(*rng));
    return p;
  }
};

std::vector<Eigen::Vector3d> SixPositions() {
  return {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
}

std::vector<Eigen::Vector3d> RandomDirections(int n, std::mt19937_64* rng) {
  std::normal_distribution<double> N(0, 1);
  std::vector<Eigen::Vector3d> d;
  for (int i = 0; i < n; ++i) d.push_back(Eigen::Vector3d(N(*rng), N(*rng), N(*rng)).normalized());
  return d;
}

// Monte Carlo: the spread of the estimation error over seeds matches the reported standard
// deviations within +-20 %, and the mean error is within 3 standard errors of zero.
void ExpectHonest(const std::vector<Eigen::Vector3d>& err, const std::vector<Eigen::Vector3d>& sd, const char* what) {
  const double n = double(err.size());
  for (int i = 0; i < 3; ++i) {
    double sq = 0, mean = 0, rep = 0;
    for (size_t k = 0; k < err.size(); ++k) {
      sq += err[k][i] * err[k][i];
      mean += err[k][i];
      rep += sd[k][i];
    }
    const double spread = std::sqrt(sq / n), reported = rep / n;
    EXPECT_GT(spread / reported, 0.8) << what << " axis " << i;
    EXPECT_LT(spread / reported, 1.2) << what << " axis " << i;
    EXPECT_LT(std::abs(mean / n), 3 * reported / std::sqrt(n)) << what << " bias, axis " << i;
  }
}

TEST(AccelCalibration, SixPositionEstimatesMatchTheirReportedUncertainty) {
  const TruthSensor s;
  std::vector<Eigen::Vector3d> e_scale, e_bias, sd_scale, sd_bias;
  for (int trial = 0; trial < 400; ++trial) {
    std::mt19937_64 rng(trial);
    std::vector<StaticPosition> pos;
    for (int rep = 0; rep < 2; ++rep)  // each face twice: 12 positions, 10 dof per axis... 4 per axis
      for (const auto& g : SixPositions()) pos.push_back(s.Read(g, &rng));
    const auto c = CalibrateAccelKnownPositions(pos);
    e_scale.push_back(c.scale - s.scale);
    e_bias.push_back(c.bias - s.bias);
    sd_scale.push_back(c.scale_std);
    sd_bias.push_back(c.bias_std);
  }
  ExpectHonest(e_scale, sd_scale, "scale");
  ExpectHonest(e_bias, sd_bias, "bias");
}

TEST(AccelCalibration, ArbitraryPositionsRecoverDiagonalAndFullModels) {
  for (AccelModel model : {AccelModel::kDiagonal, AccelModel::kFull}) {
    TruthSensor s;
    if (model == AccelModel::kFull) s.T << 1, 0.012, -0.008, 0, 1, 0.015, 0, 0, 1;
    std::vector<Eigen::Vector3d> e_scale, e_bias, sd_scale, sd_bias;
    for (int trial = 0; trial < 200; ++trial) {
      std::mt19937_64 rng(5000 + trial);
      std::vector<StaticPosition> pos;
      for (const auto& g : RandomDirections(30, &rng)) pos.push_back(s.Read(g, &rng));
      const auto c = CalibrateAccelArbitrary(pos, 1.0, model);
      e_scale.push_back(c.scale - s.scale);
      e_bias.push_back(c.bias - s.bias);
      sd_scale.push_back(c.scale_std);
      sd_bias.push_back(c.bias_std);
      if (model == AccelModel::kFull) EXPECT_LT((c.misalignment - s.T).norm(), 2e-3);
      // Calibrated readings have |g| = 1 to the noise level.
      for (const auto& p : pos) EXPECT_NEAR(c.Apply(p.mean_reading).norm(), 1.0, 6 * s.noise_counts / 16384);
    }
    ExpectHonest(e_scale, sd_scale, model == AccelModel::kFull ? "full scale" : "diag scale");
    ExpectHonest(e_bias, sd_bias, model == AccelModel::kFull ? "full bias" : "diag bias");
  }
}

TEST(AccelCalibration, StaticIntervalsFromOneRecording) {
  // 200 Hz record: 3 s still, then six 4 s positions joined by 1.5 s rotations.
  const TruthSensor s;
  std::mt19937_64 rng(9);
  std::normal_distribution<double> n(0, 40.0);  // per-sample noise, counts
  std::vector<double> t;
  std::vector<Eigen::Vector3d> a;
  const auto faces = SixPositions();
  Eigen::Vector3d g = faces[5];
  double time = 0;
  auto emit = [&](const Eigen::Vector3d& gv) {
    t.push_back(time);
    a.push_back(s.scale.cwiseProduct(gv) + s.bias + Eigen::Vector3d(n(rng), n(rng), n(rng)));
    time += 0.005;
  };
  for (int i = 0; i < 600; ++i) emit(g);
  for (size_t f = 0; f < faces.size(); ++f) {
    const Eigen::Vector3d from = g, to = faces[f];
    for (int i = 0; i < 300; ++i) {  // tumble: a swinging vector, clearly not static
      const double u = i / 300.0;
      emit(((1 - u) * from + u * to + 0.8 * std::sin(3.14159 * u) * Eigen::Vector3d(0.3, -0.5, 0.6)).normalized());
    }
    g = to;
    for (int i = 0; i < 800; ++i) emit(g);
  }
  auto pos = DetectStaticIntervals(t, a, StaticDetectorOptions{});
  ASSERT_EQ(pos.size(), 7u);  // the initial still period (-z up) and the six faces
  AssignAxisAlignedGravity(&pos, 1.0);
  EXPECT_EQ(pos[0].gravity, faces[5]);
  for (size_t f = 0; f < faces.size(); ++f) EXPECT_EQ(pos[f + 1].gravity, faces[f]) << f;
  const auto c = CalibrateAccelKnownPositions(pos);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(c.scale[i], s.scale[i], 5 * std::max(c.scale_std[i], 1.0));
    EXPECT_NEAR(c.bias[i], s.bias[i], 5 * std::max(c.bias_std[i], 1.0));
  }
}

// Raw ADC counts with large zero-g offsets (the MPU's ~33000 counts at 4000 counts/g) and any
// unit: coverage is judged about the bias estimate, so 36 positions over the sphere calibrate at
// every offset and scale, and positions on one great circle or in one small cap are refused.
TEST(AccelCalibration, CoverageIsJudgedInAnyUnitAtAnyOffset) {
  for (double offset : {0.0, 1e2, 33000.0, 1e5}) {
    for (double scale : {1e-4, 1.0, 4000.0, 1e4}) {
      TruthSensor s;
      s.scale = scale * Eigen::Vector3d(1.02, 0.985, 1.01);
      s.bias = Eigen::Vector3d(offset, -0.9 * offset, 1.1 * offset) + scale * Eigen::Vector3d(0.03, -0.02, 0.05);
      s.noise_counts = 2e-4 * scale;  // 0.2 mg per averaged position
      std::mt19937_64 rng(uint64_t(offset) * 7 + uint64_t(scale * 1e4));
      std::vector<StaticPosition> sphere, circle, cap;
      for (const auto& g : RandomDirections(36, &rng)) {
        sphere.push_back(s.Read(g, &rng));
        circle.push_back(s.Read(Eigen::Vector3d(g.x(), g.y(), 0).normalized(), &rng));
        cap.push_back(s.Read(Eigen::Vector3d(0.2 * g.x(), 0.2 * g.y(), 1).normalized(), &rng));
      }
      SCOPED_TRACE(testing::Message() << "offset " << offset << ", scale " << scale);
      AccelCalibration c;
      ASSERT_NO_THROW(c = CalibrateAccelArbitrary(sphere, 1.0, AccelModel::kDiagonal));
      for (int i = 0; i < 3; ++i) {
        EXPECT_LT(std::abs(c.scale[i] - s.scale[i]), 5 * c.scale_std[i] + 1e-12 * scale) << "axis " << i;
        EXPECT_LT(std::abs(c.bias[i] - s.bias[i]), 5 * c.bias_std[i] + 1e-12 * (scale + offset)) << "axis " << i;
      }
      for (const auto* bad : {&circle, &cap}) {
        try {
          CalibrateAccelArbitrary(*bad, 1.0, AccelModel::kDiagonal);
          ADD_FAILURE() << (bad == &circle ? "great circle" : "cap") << " accepted";
        } catch (const InputError& e) {
          EXPECT_NE(std::string(e.what()).find("do not span the sphere"), std::string::npos) << e.what();
        }
      }
    }
  }
}

TEST(AccelCalibration, DegenerateInputIsAnError) {
  const TruthSensor s;
  std::mt19937_64 rng(1);
  std::vector<StaticPosition> flat;
  for (int i = 0; i < 12; ++i) flat.push_back(s.Read({0, 0, 1}, &rng));  // never turned over
  EXPECT_THROW(CalibrateAccelKnownPositions(flat), InputError);
  EXPECT_THROW(CalibrateAccelArbitrary(flat, 1.0, AccelModel::kDiagonal), InputError);
  std::vector<StaticPosition> few(flat.begin(), flat.begin() + 5);
  EXPECT_THROW(CalibrateAccelArbitrary(few, 1.0, AccelModel::kDiagonal), InputError);
  std::vector<double> t = {0, 1, 1, 2};
  std::vector<Eigen::Vector3d> a(4, Eigen::Vector3d::Zero());
  EXPECT_THROW(DetectStaticIntervals(t, a, StaticDetectorOptions{}), InputError);
}

}  // namespace
}  // namespace panoptes::imu
