#include "core/io/rig_yaml.h"

#include <cmath>
#include <fstream>
#include <optional>
#include <set>
#include <sstream>

#include <yaml-cpp/yaml.h>

#include "core/common/error.h"
#include "core/geometry/pose.h"
#include "core/io/yaml_strict.h"
#include "core/common/units.h"

namespace panoptes::io {
namespace {

using yaml::CheckKeys;
using yaml::EmitMatrix;
using yaml::EmitNestedMatrix;
using yaml::Load;
using yaml::Numbers;
using yaml::Write;

std::string KindName(rig::SensorKind k) {
  switch (k) {
    case rig::SensorKind::kCamera: return "camera";
    case rig::SensorKind::kImu: return "imu";
    case rig::SensorKind::kLidar: return "lidar";
    case rig::SensorKind::kRangefinder: return "rangefinder";
  }
  return "?";
}

rig::SensorKind KindFromName(const std::string& s, const std::string& where) {
  for (auto k : {rig::SensorKind::kCamera, rig::SensorKind::kImu, rig::SensorKind::kLidar, rig::SensorKind::kRangefinder})
    if (s == KindName(k)) return k;
  throw InputError(where, "kind '" + s + "' is not one of camera, imu, lidar, rangefinder");
}

// Pose of a rangefinder whose beam leaves `origin` along `direction` (its +z), rig frame.
geometry::Pose BeamPose(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction) {
  geometry::Pose T = geometry::Pose::Identity();
  T.linear() = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), direction.normalized()).toRotationMatrix();
  T.translation() = origin;
  return T;
}

}  // namespace

rig::Rig ReadRigYaml(const std::string& path) {
  const YAML::Node root = Load(path);
  try {
    CheckKeys(root, {"format_version", "sensors"}, path);
    PANOPTES_INPUT_CHECK(root["format_version"] && root["format_version"].as<int>() == 1, path + ": format_version",
                         "must be 1");
    PANOPTES_INPUT_CHECK(root["sensors"] && root["sensors"].IsSequence() && root["sensors"].size() > 0, path + ": sensors",
                         "expected a non-empty list of sensors");
    rig::Rig r;
    std::set<std::string> names;
    int index = 0;
    for (const auto& node : root["sensors"]) {
      const std::string at = path + ": sensors[" + std::to_string(index++) + "]";
      PANOPTES_INPUT_CHECK(node.IsMap() && node["name"] && node["kind"], at, "needs 'name' and 'kind'");
      rig::Sensor s;
      s.name = node["name"].as<std::string>();
      const std::string where = path + ": " + s.name;
      PANOPTES_INPUT_CHECK(!s.name.empty() && names.insert(s.name).second, where, "sensor name is empty or used twice");
      s.kind = KindFromName(node["kind"].as<std::string>(), where + ": kind");
      const std::string pose_key = "T_rig_" + s.name;
      std::set<std::string> allowed = {"name", "kind", "time_offset_ns"};
      if (s.kind == rig::SensorKind::kCamera)
        allowed.insert({"band", "role", "image_width", "image_height", "intrinsics", "distortion", pose_key});
      else if (s.kind == rig::SensorKind::kRangefinder)
        allowed.insert({"beam_origin_m", "beam_direction"});
      else
        allowed.insert(pose_key);
      CheckKeys(node, allowed, where);
      if (node["time_offset_ns"]) s.time_offset_ns = node["time_offset_ns"].as<int64_t>();
      if (s.kind == rig::SensorKind::kRangefinder) {
        PANOPTES_INPUT_CHECK(node["beam_origin_m"] && node["beam_direction"], where,
                             "a rangefinder needs beam_origin_m and beam_direction (rig frame)");
        const auto o = Numbers(node["beam_origin_m"], 3, where + ": beam_origin_m");
        const auto d = Numbers(node["beam_direction"], 3, where + ": beam_direction");
        const Eigen::Vector3d dir(d[0], d[1], d[2]);
        PANOPTES_INPUT_CHECK(dir.norm() > 1e-9, where + ": beam_direction", "is zero");
        s.T_rig_sensor = BeamPose(Eigen::Vector3d(o[0], o[1], o[2]), dir);
      } else {
        PANOPTES_INPUT_CHECK(node[pose_key], where, "missing '" << pose_key << "' (the sensor's pose in the rig frame)");
        s.T_rig_sensor = geometry::PoseFromRowMajor(Numbers(node[pose_key], 16, where + ": " + pose_key), where + ": " + pose_key);
      }
      if (s.kind == rig::SensorKind::kCamera) {
        for (const char* k : {"band", "image_width", "image_height", "intrinsics", "distortion"})
          PANOPTES_INPUT_CHECK(node[k], where, "a camera needs '" << k << "'");
        s.band = rig::BandFromName(node["band"].as<std::string>(), where + ": band");
        if (node["role"]) {
          const std::string role = node["role"].as<std::string>();
          PANOPTES_INPUT_CHECK(role == "reference" || role == "auxiliary", where + ": role",
                               "'" << role << "' is not reference or auxiliary");
          s.role = role;
        }
        const int w = node["image_width"].as<int>(), h = node["image_height"].as<int>();
        PANOPTES_INPUT_CHECK(w > 0 && h > 0, where, "image size " << w << "x" << h << " must be positive");
        const auto k = Numbers(node["intrinsics"], 4, where + ": intrinsics");
        const auto d = Numbers(node["distortion"], 5, where + ": distortion");
        PANOPTES_INPUT_CHECK(k[0] > 0 && k[1] > 0, where + ": intrinsics", "focal lengths must be > 0");
        s.intrinsics = camera::CameraModel::FromPinhole(w, h, k[0], k[1], k[2], k[3], {d[0], d[1], d[2], d[3], d[4]});
      }
      r.sensors.push_back(s);
    }
    return r;
  } catch (const YAML::Exception& e) {
    throw InputError(path, std::string("bad value: ") + e.what());
  }
}

void WriteRigYaml(const std::string& path, const rig::Rig& r) {
  YAML::Emitter out;
  out.SetDoublePrecision(17);
  out << YAML::BeginMap << YAML::Key << "format_version" << YAML::Value << 1 << YAML::Key << "sensors" << YAML::Value
      << YAML::BeginSeq;
  for (const auto& s : r.sensors) {
    out << YAML::BeginMap << YAML::Key << "name" << YAML::Value << s.name << YAML::Key << "kind" << YAML::Value
        << KindName(s.kind);
    if (s.kind == rig::SensorKind::kCamera) {
      PANOPTES_INPUT_CHECK(s.band && s.intrinsics, path, "camera " << s.name << " has no band or intrinsics to write");
      const auto& c = *s.intrinsics;
      out << YAML::Key << "band" << YAML::Value << rig::BandName(*s.band);
      if (!s.role.empty()) out << YAML::Key << "role" << YAML::Value << s.role;
      out << YAML::Key << "image_width" << YAML::Value << c.width << YAML::Key << "image_height" << YAML::Value << c.height;
      out << YAML::Key << "intrinsics" << YAML::Value << YAML::Flow << YAML::BeginSeq << c.fx() << c.fy() << c.cx() << c.cy()
          << YAML::EndSeq;
      const auto d = c.distortion();
      out << YAML::Key << "distortion" << YAML::Value << YAML::Flow << YAML::BeginSeq << d[0] << d[1] << d[2] << d[3] << d[4]
          << YAML::EndSeq;
    }
    if (s.kind == rig::SensorKind::kRangefinder) {
      const Eigen::Vector3d o = s.T_rig_sensor.translation(), dir = s.T_rig_sensor.linear().col(2);
      out << YAML::Key << "beam_origin_m" << YAML::Value << YAML::Flow << YAML::BeginSeq << o.x() << o.y() << o.z() << YAML::EndSeq;
      out << YAML::Key << "beam_direction" << YAML::Value << YAML::Flow << YAML::BeginSeq << dir.x() << dir.y() << dir.z()
          << YAML::EndSeq;
    } else {
      out << YAML::Key << ("T_rig_" + s.name) << YAML::Value;
      EmitMatrix(out, s.T_rig_sensor);
    }
    if (s.time_offset_ns != 0) out << YAML::Key << "time_offset_ns" << YAML::Value << s.time_offset_ns;
    out << YAML::EndMap;
  }
  out << YAML::EndSeq << YAML::EndMap;
  Write(path, out);
}

rig::Rig ReadKalibrCamchain(const std::string& path) {
  const YAML::Node root = Load(path);
  try {
    PANOPTES_INPUT_CHECK(root.IsMap() && root["cam0"], path, "no cam0: not a Kalibr camchain");
    for (const auto& kv : root) {
      const std::string key = kv.first.as<std::string>();
      PANOPTES_INPUT_CHECK(key.rfind("cam", 0) == 0, path, "unknown key '" << key << "' (expected cam0, cam1, ...)");
    }
    rig::Rig r;
    geometry::Pose T_cam0_prev = geometry::Pose::Identity();  // T_cam0_cam(n-1)
    bool has_imu = false;
    geometry::Pose T_cam0_imu = geometry::Pose::Identity();
    double timeshift0_s = 0;  // cam0's: the rig clock is cam0's
    std::vector<std::optional<double>> timeshift_s;   // per camera, when given
    std::vector<std::optional<geometry::Pose>> T_cam_imu_given;
    for (size_t n = 0; root["cam" + std::to_string(n)]; ++n) {
      const std::string name = "cam" + std::to_string(n);
      const YAML::Node c = root[name];
      const std::string where = path + ": " + name;
      CheckKeys(c, {"camera_model", "intrinsics", "distortion_model", "distortion_coeffs", "resolution", "T_cn_cnm1",
                    "T_cam_imu", "timeshift_cam_imu", "rostopic", "cam_overlaps"},
                where);
      for (const char* k : {"camera_model", "intrinsics", "distortion_model", "distortion_coeffs", "resolution"})
        PANOPTES_INPUT_CHECK(c[k], where, "missing '" << k << "'");
      const std::string model = c["camera_model"].as<std::string>(), dist = c["distortion_model"].as<std::string>();
      PANOPTES_INPUT_CHECK(model == "pinhole", where, "camera model '" << model << "' is not implemented (pinhole only)");
      PANOPTES_INPUT_CHECK(dist == "radtan" || dist == "none", where,
                           "distortion model '" << dist << "' is not implemented (radtan only)");
      const auto k = Numbers(c["intrinsics"], 4, where + ": intrinsics");
      const auto res = Numbers(c["resolution"], 2, where + ": resolution");
      std::array<double, 5> d{};
      if (dist == "radtan") {
        const auto dc = Numbers(c["distortion_coeffs"], 4, where + ": distortion_coeffs");
        d = {dc[0], dc[1], dc[2], dc[3], 0.0};
      }
      rig::Sensor s;
      s.name = name;
      s.kind = rig::SensorKind::kCamera;
      s.band = rig::Band::kVis;  // Kalibr has no band
      s.intrinsics = camera::CameraModel::FromPinhole(int(res[0]), int(res[1]), k[0], k[1], k[2], k[3], d);
      if (n == 0) {
        s.role = "reference";
        PANOPTES_INPUT_CHECK(!c["T_cn_cnm1"], where, "cam0 cannot have T_cn_cnm1");
      } else {
        PANOPTES_INPUT_CHECK(c["T_cn_cnm1"], where, "missing 'T_cn_cnm1' (its pose to cam" << n - 1 << ")");
        const geometry::Pose T_cn_cnm1 =
            geometry::PoseFromRowMajor(Numbers(c["T_cn_cnm1"], 16, where + ": T_cn_cnm1"), where + ": T_cn_cnm1");
        T_cam0_prev = T_cam0_prev * T_cn_cnm1.inverse();  // T_cam0_cn = T_cam0_cnm1 T_cnm1_cn
      }
      s.T_rig_sensor = T_cam0_prev;
      T_cam_imu_given.emplace_back();
      timeshift_s.emplace_back();
      if (c["T_cam_imu"]) {
        const geometry::Pose T_cam_imu =
            geometry::PoseFromRowMajor(Numbers(c["T_cam_imu"], 16, where + ": T_cam_imu"), where + ": T_cam_imu");
        T_cam_imu_given.back() = T_cam_imu;
        if (!has_imu) {
          has_imu = true;
          T_cam0_imu = s.T_rig_sensor * T_cam_imu;
        }
      }
      if (c["timeshift_cam_imu"]) timeshift_s.back() = c["timeshift_cam_imu"].as<double>();
      r.sensors.push_back(s);
    }
    if (has_imu) {
      // Every camera's T_cam_imu must agree with the chain (Kalibr writes them from one estimate).
      for (size_t n = 0; n < r.sensors.size(); ++n) {
        if (!T_cam_imu_given[n]) continue;
        const geometry::Pose chain = r.sensors[n].T_rig_sensor.inverse() * T_cam0_imu;
        const double rot = Eigen::AngleAxisd(chain.linear().transpose() * T_cam_imu_given[n]->linear()).angle();
        const double dt = (chain.translation() - T_cam_imu_given[n]->translation()).norm();
        PANOPTES_INPUT_CHECK(rot < 1e-6 && dt < 1e-6, path + ": " + r.sensors[n].name,
                             "T_cam_imu disagrees with the first camera's T_cam_imu through T_cn_cnm1 by " << rot / kDeg
                                 << " deg and " << dt << " m (one rig has one IMU pose)");
      }
      if (timeshift_s[0]) timeshift0_s = *timeshift_s[0];
      // Kalibr: t_imu = t_cam + shift, per camera. The rig clock is cam0's: sensor time + offset =
      // rig time, so the IMU's offset is -shift0 and camera n's is shift_n - shift0.
      for (size_t n = 0; n < r.sensors.size(); ++n)
        if (timeshift_s[n]) r.sensors[n].time_offset_ns = std::llround((*timeshift_s[n] - timeshift0_s) * 1e9);
      rig::Sensor imu;
      imu.name = "imu0";
      imu.kind = rig::SensorKind::kImu;
      imu.T_rig_sensor = T_cam0_imu;
      imu.time_offset_ns = -std::llround(timeshift0_s * 1e9);
      r.sensors.push_back(imu);
    }
    return r;
  } catch (const YAML::Exception& e) {
    throw InputError(path, std::string("bad value: ") + e.what());
  }
}

void WriteKalibrCamchain(const std::string& path, const rig::Rig& r) {
  const auto cams = r.Cameras();
  PANOPTES_INPUT_CHECK(!cams.empty(), path, "the rig has no camera to export");
  const rig::Sensor* imu = nullptr;
  for (const auto& s : r.sensors)
    if (s.kind == rig::SensorKind::kImu) {
      imu = &s;
      break;
    }
  YAML::Emitter out;
  out.SetDoublePrecision(17);
  out << YAML::BeginMap;
  for (size_t n = 0; n < cams.size(); ++n) {
    const auto& s = *cams[n];
    PANOPTES_INPUT_CHECK(s.intrinsics, path, "camera " << s.name << " has no intrinsics to export");
    const auto& c = *s.intrinsics;
    const auto d = c.distortion();
    PANOPTES_INPUT_CHECK(d[4] == 0.0, path,
                         "camera " << s.name << ": k3 = " << d[4] << " cannot be exported: Kalibr's radtan has no k3 "
                                   << "(calibrate with --fix-k3)");
    out << YAML::Key << ("cam" + std::to_string(n)) << YAML::Value << YAML::BeginMap;
    if (n > 0) {
      out << YAML::Key << "T_cn_cnm1" << YAML::Value;
      EmitNestedMatrix(out, s.T_rig_sensor.inverse() * cams[n - 1]->T_rig_sensor);  // T_cn_rig T_rig_cnm1
    }
    if (imu) {
      out << YAML::Key << "T_cam_imu" << YAML::Value;
      EmitNestedMatrix(out, s.T_rig_sensor.inverse() * imu->T_rig_sensor);
      out << YAML::Key << "timeshift_cam_imu" << YAML::Value
          << double(s.time_offset_ns - imu->time_offset_ns) * 1e-9;  // t_imu = t_cam + shift
    }
    out << YAML::Key << "camera_model" << YAML::Value << "pinhole";
    out << YAML::Key << "intrinsics" << YAML::Value << YAML::Flow << YAML::BeginSeq << c.fx() << c.fy() << c.cx() << c.cy()
        << YAML::EndSeq;
    out << YAML::Key << "distortion_model" << YAML::Value << "radtan";
    out << YAML::Key << "distortion_coeffs" << YAML::Value << YAML::Flow << YAML::BeginSeq << d[0] << d[1] << d[2] << d[3]
        << YAML::EndSeq;
    out << YAML::Key << "resolution" << YAML::Value << YAML::Flow << YAML::BeginSeq << c.width << c.height << YAML::EndSeq;
    out << YAML::Key << "rostopic" << YAML::Value << ("/" + s.name + "/image_raw");
    out << YAML::EndMap;
  }
  out << YAML::EndMap;
  Write(path, out);
}

}  // namespace panoptes::io
