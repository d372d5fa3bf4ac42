#include "validation/flight_dataset.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>

#include "core/common/counter_rng.h"
#include "core/common/error.h"
#include "core/io/dataset.h"
#include "core/io/rig_yaml.h"
#include "scenes/gltf_loader.h"
#include "sim/embree_scene.h"
#include "sim/imu_trajectory.h"
#include "validation/city_views.h"
#include "validation/rig_dataset.h"

namespace panoptes::validation {
namespace fs = std::filesystem;
namespace {

constexpr int64_t kSecond = 1'000'000'000;
constexpr int64_t kTriggerJitterNs = 500'000;

// The flight's body motion seen by an IMU mounted at R_body_imu (rates and specific force in
// its frame; the lever arm left out, see the header).
class MountedImu : public sim::ImuTrajectory {
 public:
  MountedImu(const sim::FlightTrajectory& body, const Eigen::Matrix3d& R_body_imu) : body_(body), R_(R_body_imu) {}
  sim::ImuTruth At(double t_s) const override {
    sim::ImuTruth b = body_.At(t_s);
    b.R_world_imu = b.R_world_imu * R_;
    b.omega_imu = R_.transpose() * b.omega_imu;
    b.f_imu = R_.transpose() * b.f_imu;
    return b;
  }
  double Duration() const override { return body_.Duration(); }

 private:
  const sim::FlightTrajectory& body_;
  Eigen::Matrix3d R_;
};

}  // namespace

bool FlightDatasetOptions::IsValid(std::string* why) const {
  std::ostringstream os;
  if (dir.empty()) os << "dir is empty";
  else if (!(ground_s >= 1 && ground_s <= 600)) os << "ground_s must be within 1..600 s (the attitude filter starts at rest)";
  else if (!(flight_s > 0 && flight_s <= 600)) os << "flight_s must be within (0, 600] s";
  else if (!(camera_rate_hz > 0 && camera_rate_hz <= 60)) os << "camera_rate_hz must be within (0, 60]";
  else if (!(speed_mps >= 0 && speed_mps <= 100)) os << "speed must be within 0..100 m/s";
  else if (!(altitude_m > 2 && altitude_m < 500)) os << "altitude must be within (2, 500) m";
  else if (!lidar.IsValid(why)) return false;
  else return true;
  *why = os.str();
  return false;
}

int SimulateFlightDataset(const Scenario& s, const sim::ImuModel& imu, const FlightDatasetOptions& o) {
  std::string why;
  PANOPTES_INPUT_CHECK(o.IsValid(&why), "flight dataset", why);
  const auto& R = s.rig;
  const sim::EmbreeScene city(scenes::LoadGltf(o.city_gltf.empty() ? DefaultCityGltf() : o.city_gltf).scene);
  io::DatasetDescription desc;
  desc.cols = s.target.cols, desc.rows = s.target.rows, desc.square_m = s.target.square_m;
  desc.reference = R.reference;
  desc.auxiliary = R.auxiliary;
  desc.gravity_mps2 = imu.gravity;
  io::DatasetWriter w(o.dir, desc);
  const std::string seq = "flight";
  w.AddSequence({seq, io::SequenceKind::kFlight, ""});

  // The body flies the weave; the rig is fixed to it looking ahead; the IMU at its mounting.
  const sim::FlightTrajectory body(o.ground_s + o.flight_s + 0.5, imu.gravity, o.ground_s, o.speed_mps);
  const Eigen::Matrix3d R_body_rig = BodyFromLevelRig();
  auto T_city_rig = [&](double t_s) {
    const sim::ImuTruth b = body.At(t_s);
    geometry::Pose T = geometry::Pose::Identity();
    T.linear() = ZupFromCity().transpose() * b.R_world_imu * R_body_rig;
    T.translation() = ZupFromCity().transpose() * (b.p_world + Eigen::Vector3d(o.start_along_m, 0, o.altitude_m));
    return T;
  };
  const MountedImu mounted(body, R_body_rig * R.T_rig_imu.linear());
  const int64_t t0 = kDatasetEpochNs;
  w.AddSensor(seq, "imu0", ImuSensorYaml(s, imu));
  w.Write(seq, "imu0", Shifted(sim::SimulateImu(mounted, imu, StreamSeed(s.seed, "flight/imu")).samples, t0));

  std::vector<const SimCamera*> cams;
  for (const auto& c : s.cameras)
    if (R.T_rig_camera.count(c.name)) cams.push_back(&c), w.AddSensor(seq, c.name, CameraSensorYaml(c, o.camera_rate_hz));
  w.AddSensor(seq, "lidar0", LidarSensorYaml(o.lidar));
  fs::create_directories(fs::path(o.dir) / "truth");
  std::ofstream truth(fs::path(o.dir) / "truth" / "flight.csv");
  PANOPTES_INPUT_CHECK(truth.good(), (fs::path(o.dir) / "truth" / "flight.csv").string(), "cannot write");
  truth << "#timestamp [ns],p_city_rig_x [m],p_city_rig_y [m],p_city_rig_z [m],q_city_rig_w,q_city_rig_x,q_city_rig_y,q_city_rig_z\n"
        << std::setprecision(12);

  const int triggers = std::max(1, int(std::floor(o.flight_s * o.camera_rate_hz + 1e-9)));
  const int total = triggers * int(cams.size());
  int rendered = 0;
  for (int k = 0; k < triggers; ++k) {
    const int64_t trig_ns = int64_t(std::llround((o.ground_s + k / o.camera_rate_hz) * 1e9));
    for (const SimCamera* c : cams) {
      const CounterRng jitter(s.seed, CounterRng::StreamId("flight/trigger/" + c->name));
      const int64_t t = trig_ns + int64_t(std::lround((2 * jitter.Uniform(uint64_t(k)) - 1) * kTriggerJitterNs));
      const geometry::Pose T_city_cam = T_city_rig(rig::NsToSeconds(t)) * R.T_rig_camera.at(c->name);
      w.Write(seq, rig::ImageFrame{t0 + t, c->name, RenderCityFrame(s, *c, city, T_city_cam, "flight/" + std::to_string(k) + "/" + c->name)});
      if (o.progress) o.progress(++rendered, total, "flight " + c->name);
    }
    // The revolution centred on the trigger, cast from the rig's pose there.
    const int64_t half_rev = int64_t(0.5e9 / o.lidar.rotation_hz);
    const auto simulated = sim::SimulateVlp16Scan(city, T_city_rig(rig::NsToSeconds(trig_ns)) * R.T_rig_lidar, o.lidar,
                                                  StreamSeed(s.seed, "flight/lidar"), uint64_t(k), t0 + trig_ns - half_rev, "lidar0");
    w.Write(seq, ThroughVlp16Packets(simulated, o.lidar));
    const geometry::Pose T = T_city_rig(rig::NsToSeconds(trig_ns));
    const Eigen::Quaterniond q(T.linear());
    truth << t0 + trig_ns << "," << T.translation().x() << "," << T.translation().y() << "," << T.translation().z() << "," << q.w()
          << "," << q.x() << "," << q.y() << "," << q.z() << "\n";
  }
  io::WriteRigYaml((fs::path(o.dir) / "truth" / "rig.yaml").string(), s.TruthRig());
  w.Finish();
  return rendered;
}

}  // namespace panoptes::validation
