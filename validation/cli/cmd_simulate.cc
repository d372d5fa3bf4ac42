#include <cmath>
#include <memory>

#include "core/common/error.h"
#include "sim/imu_simulator.h"
#include "validation/cli/commands.h"

namespace panoptes::cli {

void RegisterSimulate(CLI::App& app) {
  auto* simc = app.add_subcommand("simulate", "Synthetic sensor records with ground truth.");
  simc->require_subcommand(1);
  struct Opts {
    std::string preset = "mpu9150", profile = "static", out;
    double duration = 60, rate = 0;
    uint64_t seed = 1;
  };
  auto o = std::make_shared<Opts>();
  auto* cmd = simc->add_subcommand("imu", "IMU record in the ASL/EuRoC layout: DIR/mav0/imu0/data.csv (rad/s, m/s^2, "
                                          "t in ns) and truth.csv beside it.");
  cmd->add_option("--preset", o->preset, "mpu9150 | tactical | ideal")->capture_default_str();
  cmd->add_option("--profile", o->profile, "static | jig6 | turntable | flight")->capture_default_str()
      ->check(CLI::IsMember({"static", "jig6", "turntable", "flight"}));
  cmd->add_option("--duration", o->duration, "seconds (static and flight; jig6 and turntable have fixed lengths)")
      ->capture_default_str()->check(CLI::PositiveNumber);
  cmd->add_option("--rate", o->rate, "sample rate, Hz (default: the preset's)");
  cmd->add_option("--seed", o->seed, "seed of the device errors and the noise")->capture_default_str();
  cmd->add_option("--out", o->out, "output directory")->required();
  cmd->callback([o] {
    sim::ImuModel m = sim::ImuPreset(o->preset, o->seed);
    if (o->rate > 0) m.rate_hz = o->rate;
    PANOPTES_INPUT_CHECK(o->duration * m.rate_hz < 2e8, "--duration", o->duration << " s at " << m.rate_hz
                                                                                   << " Hz is more than 2e8 samples");
    const double kDeg = 3.14159265358979323846 / 180.0;
    std::unique_ptr<sim::ImuTrajectory> traj;
    if (o->profile == "static") traj = sim::MakeStatic(Eigen::Matrix3d::Identity(), o->duration, m.gravity);
    else if (o->profile == "jig6") traj = sim::MakeJig6(10.0, 3.0, 0.2 * kDeg, o->seed, m.gravity);
    else if (o->profile == "turntable") traj = sim::MakeTurntable(30 * kDeg, 90 * kDeg, 5.0, m.gravity);
    else traj = std::make_unique<sim::FlightTrajectory>(o->duration, m.gravity);
    sim::WriteEurocImu(o->out + "/mav0/imu0", sim::SimulateImu(*traj, m, o->seed));
  });
}

}  // namespace panoptes::cli
