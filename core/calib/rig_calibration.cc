#include "core/calib/rig_calibration.h"

#include <algorithm>
#include <cmath>
#include <set>
#include <sstream>

#include "core/calib/planar_target.h"
#include "core/common/error.h"
#include "core/imu/gyro_attitude.h"
#include "core/imu/record_checks.h"
#include "core/io/images.h"
#include "core/io/pcd.h"

namespace panoptes::calib {
namespace {

using io::DatasetReader;
using io::SensorType;
using io::SequenceKind;

// A detected board view at a time.
struct TimedView {
  int64_t t_ns;
  CalibrationView view;
};

class Pipeline {
 public:
  Pipeline(const DatasetReader& d, const RigCalibrationOptions& o) : d_(d), o_(o), desc_(d.description()) {
    for (const auto& seq : desc_.sequences) {
      sensors_[seq.name] = d.Sensors(seq.name);
      for (const auto& [name, info] : sensors_[seq.name]) {
        if (info.type != SensorType::kCamera) continue;
        const auto [it, fresh] = cameras_.emplace(name, info);
        PANOPTES_INPUT_CHECK(fresh || (it->second.width == info.width && it->second.height == info.height &&
                                       it->second.band == info.band),
                             d.SensorDir(seq.name, name) + "/sensor.yaml",
                             "resolution or band differs from the same camera's in another sequence");
        total_ += int(d.Frames(seq.name, name).size());
      }
    }
    PANOPTES_INPUT_CHECK(cameras_.count(desc_.reference), d.dir() + "/dataset.yaml: reference",
                         "camera '" << desc_.reference << "' is in no sequence");
  }

  RigCalibrationSummary Run() {
    CalibrateIntrinsics();
    CalibrateExtrinsics();
    CalibrateAccel();
    CalibrateCamImu();
    CalibrateRangefinderToCamera();
    CalibrateLidarToCamera();
    AssembleRig();
    return std::move(r_);
  }

 private:
  // The board detections of a camera's frames in a sequence (detected once, kept).
  const std::vector<TimedView>& Detect(const std::string& seq, const std::string& camera) {
    auto& slot = detections_[{seq, camera}];
    if (slot) return *slot;
    const auto frames = d_.Frames(seq, camera);
    std::vector<std::string> files;
    for (const auto& f : frames) files.push_back(f.path);
    const auto images = io::LoadImages(files);
    const auto& info = cameras_.at(camera);
    for (const auto& img : images)
      PANOPTES_INPUT_CHECK(img.image.cols == info.width && img.image.rows == info.height, img.name,
                           "is " << img.image.cols << "x" << img.image.rows << ", sensor.yaml says " << info.width << "x" << info.height);
    const auto det = DetectBoardViews(images, desc_.board, info.band == "lwir");  // docs/method.md 1: the LWIR pattern is negative
    for (const auto& f : det.failures) r_.detection_failures.push_back(f);
    for (const auto& w : det.warnings) r_.warnings.push_back(w);
    for (const auto& b : det.board_defects)
      r_.warnings.push_back(seq + "/" + camera + ": board " + ChessboardCornerName(desc_.board, b.index) + " is off the board model in " +
                            std::to_string(b.views_flagged) + " views: left out of every view");
    for (const auto& c : det.dropped_corners)
      r_.warnings.push_back(c.view + ": " + ChessboardCornerName(desc_.board, c.corner.index) + " dropped (off the board model)");
    slot.emplace();
    for (size_t i = 0; i < det.views.size(); ++i) {
      CalibrationView v = det.views[i];
      v.name = seq + "/" + camera + "/" + std::to_string(frames[det.source_index[i]].t_ns);
      slot->push_back({frames[det.source_index[i]].t_ns, v});
    }
    done_ += int(frames.size());
    if (o_.progress) o_.progress(done_, total_, seq + " " + camera);
    return *slot;
  }

  std::vector<std::string> SequencesOf(SequenceKind kind) const {
    std::vector<std::string> out;
    for (const auto& s : desc_.sequences)
      if (s.kind == kind) out.push_back(s.name);
    return out;
  }

  // The one sensor of a type in a sequence; InputError naming the sequence when there is none
  // or more than one.
  std::string OnlySensor(const std::string& seq, SensorType type) const {
    std::string found;
    for (const auto& [name, info] : sensors_.at(seq))
      if (info.type == type) {
        PANOPTES_INPUT_CHECK(found.empty(), d_.dir() + "/" + seq, "holds two " << io::SensorTypeName(type) << " sensors ("
                                                                                << found << ", " << name << "); expected one");
        found = name;
      }
    PANOPTES_INPUT_CHECK(!found.empty(), d_.dir() + "/" + seq + "/mav0", "holds no " << io::SensorTypeName(type) << " sensor");
    return found;
  }

  // The reference camera's detection nearest to [t0, t1] within the sync tolerance, or null.
  const CalibrationView* ReferenceViewNear(const std::string& seq, int64_t t0, int64_t t1) {
    const auto& views = Detect(seq, desc_.reference);
    const CalibrationView* best = nullptr;
    int64_t best_dt = 0;
    for (const auto& v : views) {
      const int64_t dt = v.t_ns < t0 ? t0 - v.t_ns : (v.t_ns > t1 ? v.t_ns - t1 : 0);
      if (dt <= o_.sync_tolerance_ns && (!best || dt < best_dt)) best = &v.view, best_dt = dt;
    }
    return best;
  }

  void CalibrateIntrinsics() {
    std::map<std::string, std::vector<CalibrationView>> views;
    for (const auto& seq : SequencesOf(SequenceKind::kIntrinsics))
      for (const auto& [name, info] : sensors_.at(seq))
        if (info.type == SensorType::kCamera && !o_.known_intrinsics.count(name))
          for (const auto& tv : Detect(seq, name)) views[name].push_back(tv.view);
    for (const auto& [name, info] : cameras_) {
      if (const auto it = o_.known_intrinsics.find(name); it != o_.known_intrinsics.end()) {
        K_[name] = it->second.camera;
        if (it->second.covariance) K_cov_[name] = *it->second.covariance;
        intrinsics_views_[name] = it->second.views;
        continue;
      }
      PANOPTES_INPUT_CHECK(views.count(name), d_.dir(), "camera '" << name << "' has no board views in an intrinsics sequence");
      auto summary = calib::CalibrateIntrinsics(views[name], info.width, info.height, o_.intrinsics);
      K_[name] = summary.camera;
      if (summary.covariance_ok) K_cov_[name] = summary.covariance;
      intrinsics_views_[name] = views[name];
      r_.intrinsics[name] = std::move(summary);
    }
  }

  // The board views of an extrinsics sequence, grouped by time across its cameras; the
  // auxiliary camera at a placement is the camera "<aux>@<placement>".
  std::vector<RigBoardView> GroupViews(const io::DatasetSequence& seq) {
    std::vector<std::pair<int64_t, RigBoardView>> groups;
    for (const auto& [name, info] : sensors_.at(seq.name)) {
      if (info.type != SensorType::kCamera) continue;
      const std::string entity = (name == desc_.auxiliary && !seq.placement.empty()) ? name + "@" + seq.placement : name;
      entity_camera_[entity] = name;
      for (const auto& tv : Detect(seq.name, name)) {
        auto g = std::find_if(groups.begin(), groups.end(),
                              [&](const auto& g) { return std::llabs(g.first - tv.t_ns) <= o_.sync_tolerance_ns; });
        if (g == groups.end()) g = groups.insert(groups.end(), {tv.t_ns, {}});
        g->second.seen.emplace_back(entity, tv.view);
      }
    }
    std::vector<RigBoardView> out;
    for (auto& [t, g] : groups)
      if (g.seen.size() >= 2) out.push_back(std::move(g));
    return out;
  }

  // The board views both saw; `where` (optional) their indices in board_views_.
  std::vector<PairView> Shared(const std::string& a, const std::string& b, std::vector<size_t>* where = nullptr) const {
    std::vector<PairView> out;
    for (size_t k = 0; k < board_views_.size(); ++k) {
      const CalibrationView *va = nullptr, *vb = nullptr;
      for (const auto& [name, view] : board_views_[k].seen) {
        if (name == a) va = &view;
        if (name == b) vb = &view;
      }
      if (!va || !vb) continue;
      out.push_back({*va, *vb});
      if (where) where->push_back(k);
    }
    return out;
  }

  // The pair solve of a and b; a view it finds inconsistent (see CalibrateCameraPair) leaves
  // the joint problem for both cameras, with a warning.
  const CameraPairSummary& Pair(const std::string& a, const std::string& b) {
    auto it = pairs_.find({a, b});
    if (it != pairs_.end()) return it->second;
    std::vector<size_t> where;
    const auto shared = Shared(a, b, &where);
    // The intrinsics' uncertainty enters the pair's (their calibration's covariance as priors).
    CameraPairOptions po;
    const std::string& ca = entity_camera_.at(a), &cb = entity_camera_.at(b);
    if (const auto k = K_cov_.find(ca); k != K_cov_.end()) po.intrinsics_covariance_a = k->second;
    if (const auto k = K_cov_.find(cb); k != K_cov_.end()) po.intrinsics_covariance_b = k->second;
    it = pairs_.emplace(std::make_pair(a, b), CalibrateCameraPair(K_.at(ca), K_.at(cb), shared, po)).first;
    for (size_t i = 0; i < it->second.rejected_index.size(); ++i) {
      r_.warnings.push_back("pair " + a + " / " + b + ": view left out: " + it->second.views_rejected[i]);
      dropped_.insert({where[it->second.rejected_index[i]], a});
      dropped_.insert({where[it->second.rejected_index[i]], b});
    }
    return it->second;
  }

  void CalibrateExtrinsics() {
    const std::string& ref = desc_.reference;
    for (const auto& seq : desc_.sequences)
      if (seq.kind == SequenceKind::kExtrinsics) {
        auto v = GroupViews(seq);
        board_views_.insert(board_views_.end(), v.begin(), v.end());
      }
    std::set<std::string> entities;
    for (const auto& v : board_views_)
      for (const auto& [name, view] : v.seen) entities.insert(name);
    std::map<std::string, geometry::Pose> init;
    std::set<std::string> used{ref};
    for (const auto& [name, info] : cameras_) {
      if (name == ref || name == desc_.auxiliary) continue;
      if (!entities.count(name)) {
        r_.warnings.push_back("camera " + name + " is in no extrinsics sequence: its pose is not calibrated");
        continue;
      }
      const int direct = int(Shared(ref, name).size());
      // The placement of the auxiliary camera (or any camera) sharing the most views with both.
      std::string via;
      int via_views = 0;
      for (const auto& m : entities) {
        if (m == ref || m == name) continue;
        const int n = int(std::min(Shared(m, ref).size(), Shared(m, name).size()));
        if (n > via_views) via = m, via_views = n;
      }
      if (direct >= o_.min_shared_views) {
        const auto& p = Pair(ref, name);
        r_.cameras.push_back({name, "direct", {p.T_a_b, p.covariance, p.covariance_ok}, {}});
      } else {
        PANOPTES_INPUT_CHECK(via_views >= o_.min_shared_views, d_.dir(),
                             "camera " << name << " shares " << direct << " board views with the reference " << ref
                                       << " and at most " << via_views << " with it through another camera; "
                                       << o_.min_shared_views << " are needed");
        const auto& aux_ref = Pair(via, ref);
        const auto& aux_cam = Pair(via, name);
        r_.cameras.push_back({name, via, ChainThroughAuxiliary(aux_ref, aux_cam), {}});
        if (!init.count(via)) init[via] = aux_ref.T_a_b.inverse();
        used.insert(via);
      }
      init[name] = r_.cameras.back().pairwise.T;
      used.insert(name);
    }
    // Views of cameras not tied to the reference stay out of the joint problem.
    std::vector<RigBoardView> views;
    for (size_t k = 0; k < board_views_.size(); ++k) {
      RigBoardView kept;
      for (const auto& s : board_views_[k].seen)
        if (used.count(s.first) && !dropped_.count({k, s.first})) kept.seen.push_back(s);
      if (kept.seen.size() >= 2) views.push_back(std::move(kept));
    }
    // The physical cameras of the problem (a placement "aux@left" is camera "aux"), each with its
    // intrinsics views.
    std::map<std::string, camera::CameraModel> K;
    for (const auto& e : used) {
      const auto it = entity_camera_.find(e);
      const std::string& camera = it != entity_camera_.end() ? it->second : e;
      K[camera] = K_.at(camera);
    }
    for (const auto& [camera, vs] : intrinsics_views_)
      if (K.count(camera))
        for (const auto& v : vs) views.push_back({{{camera, v}}});
    RigRefinementOptions rro;
    rro.refine_intrinsics = o_.refine_intrinsics;
    r_.refinement = RefineRigExtrinsics(K, ref, init, views, rro);
    for (auto& c : r_.cameras) c.joint = r_.refinement.T_ref_camera.at(c.name);
    for (const auto& [name, model] : K_)
      if (!r_.refinement.intrinsics.count(name)) r_.refinement.intrinsics[name] = model;
  }

  void CalibrateAccel() {
    const auto seqs = SequencesOf(SequenceKind::kAccel);
    if (seqs.empty()) return;
    PANOPTES_INPUT_CHECK(seqs.size() == 1, d_.dir() + "/dataset.yaml", "holds " << seqs.size() << " accel sequences; expected one");
    const auto samples = d_.Imu(seqs[0], OnlySensor(seqs[0], SensorType::kImu));
    std::vector<double> t;
    std::vector<Eigen::Vector3d> a;
    for (const auto& s : samples) {
      t.push_back(rig::NsToSeconds(s.t_ns - samples.front().t_ns));
      a.push_back(s.accel);
    }
    imu::AccelRecordOptions ao;
    ao.method = imu::AccelMethod::kArbitrary;
    ao.model = imu::AccelModel::kFull;
    ao.gravity = desc_.gravity_mps2;
    r_.accel = imu::CalibrateAccelFromRecord(t, a, ao).calibration;
    r_.accel_gravity = ao.gravity;
  }

  // docs/method.md 5: the rig still, the board held at M known attitudes; at each, the reference
  // camera's board pose, the IMU's level attitude from its calibrated accelerometer (eq. 4,
  // heading 0: W is the level frame with the IMU's heading) and the known q_W_target.
  void CalibrateCamImu() {
    const auto seqs = SequencesOf(SequenceKind::kCameraImu);
    if (seqs.empty()) {
      r_.warnings.push_back("no camera_imu sequence: the camera-IMU rotation is not calibrated");
      return;
    }
    if (!r_.accel) r_.warnings.push_back("no accel sequence: the IMU levels from its raw accelerometer readings");
    // Per target hold: the IMU's mean reading, the camera's and the target's attitude.
    struct Hold {
      Eigen::Vector3d mean_accel;
      Eigen::Quaterniond q_cam_target, q_W_target;
    };
    std::vector<Hold> holds;
    for (const auto& seq : seqs) {
      const auto samples = d_.Imu(seq, OnlySensor(seq, SensorType::kImu));
      for (const auto& hold : d_.TargetHolds(seq, OnlySensor(seq, SensorType::kTarget))) {
        const CalibrationView* seen = ReferenceViewNear(seq, hold.t0_ns, hold.t1_ns);
        std::vector<Eigen::Vector3d> still;
        for (const auto& s : samples)
          if (s.t_ns >= hold.t0_ns && s.t_ns <= hold.t1_ns) still.push_back(s.accel);
        const std::string at = seq + ": target hold at " + std::to_string(hold.t0_ns) + " ns";
        if (!seen || still.size() < 10) {
          r_.warnings.push_back(at + " has " + (seen ? std::to_string(still.size()) + " IMU samples" : std::string("no board view")) + "; skipped");
          continue;
        }
        // A bump of the rig or a corrupted IMU record is not the level (eq. 4 wants the rig still):
        // such samples are left out, and a hold with half of them or more (the median's breakdown
        // point) is skipped.
        size_t moved = 0;
        const Eigen::Vector3d mean = imu::RobustRestMean(still, 5, &moved);
        if (moved > 0) {
          const bool skip = 2 * moved >= still.size();
          r_.warnings.push_back(at + ": " + std::to_string(moved) + " of " + std::to_string(still.size()) +
                                " IMU samples are more than 5 robust sd from the hold's median (not still, or corrupted): " +
                                (skip ? "the hold is skipped" : "left out"));
          if (skip) continue;
        }
        const geometry::Pose T_cam_target = RefineBoardPose(r_.refinement.intrinsics.at(desc_.reference), *seen).T;
        holds.push_back({mean, Eigen::Quaterniond(T_cam_target.linear()), hold.q_W_target});
      }
    }
    // Eq. (4): each hold levelled from its calibrated mean reading, the accelerometer
    // calibration moved by d (its covariance's order; empty: as estimated).
    auto observe = [&](const Eigen::VectorXd& d) {
      std::vector<CamImuObservation> obs;
      for (const auto& h : holds) {
        imu::MahonyFilter level;
        if (r_.accel) level.Initialise((d.size() ? r_.accel->Moved(d) : *r_.accel).Apply(h.mean_accel));
        else level.Initialise(h.mean_accel);
        obs.push_back({h.q_cam_target, h.q_W_target, level.q_world_imu()});
      }
      return obs;
    };
    PANOPTES_INPUT_CHECK(!holds.empty(), d_.dir(), "no camera_imu target hold is usable; the last: " << r_.warnings.back());
    r_.cam_imu = EstimateCamImuRotation(observe(Eigen::VectorXd()));
    // The levelling's common-mode uncertainty, from the accelerometer calibration's covariance.
    if (r_.accel && r_.accel->covariance_ok) AddLevellingUncertainty(&*r_.cam_imu, observe, r_.accel->covariance);
  }

  // The board plane n . p = h of a reference view (camera frame) with its covariance.
  struct Plane {
    Eigen::Vector3d n;
    double h;
    PoseEstimate board;
  };
  Plane BoardPlane(const CalibrationView& view) const {
    const auto board = RefineBoardPose(r_.refinement.intrinsics.at(desc_.reference), view);
    const Eigen::Vector3d n = board.T.linear().col(2);
    return {n, n.dot(board.T.translation()), board};
  }

  // docs/method.md 6: readings on the board; each hit weighted by its plane's uncertainty there
  // (calib::PlaneCovariance over [b1 . dn, b2 . dn, dh]: d(n . p - h) = g . [..], g = [b1 . p,
  // b2 . p, -1], at p where the optical axis meets the plane — the beam runs within centimetres
  // of it) and the rangefinder's specified noise.
  void CalibrateRangefinderToCamera() {
    const auto seqs = SequencesOf(SequenceKind::kRangefinder);
    if (seqs.empty()) {
      r_.warnings.push_back("no rangefinder sequence: the rangefinder is not calibrated");
      return;
    }
    std::vector<BeamHit> hits;
    for (const auto& seq : seqs) {
      const std::string lrf = OnlySensor(seq, SensorType::kRangefinder);
      lrf_name_ = lrf;
      const double sigma = sensors_.at(seq).at(lrf).range_sigma_m;
      for (const auto& reading : d_.Ranges(seq, lrf)) {
        if (!reading.valid) {
          ++r_.rangefinder_no_return;
          continue;
        }
        const CalibrationView* seen = ReferenceViewNear(seq, reading.t_ns, reading.t_ns);
        if (!seen) continue;
        const Plane pl = BoardPlane(*seen);
        const Eigen::Vector3d p = (pl.h / pl.n.z()) * Eigen::Vector3d::UnitZ();
        const auto [b1, b2] = PlaneTangentBasis(pl.n);
        const Eigen::Vector3d g(b1.dot(p), b2.dot(p), -1);
        const double plane_var = pl.board.covariance_ok ? g.dot(PlaneCovariance(pl.board) * g) : 0.0;
        hits.push_back({seen->name, pl.n, pl.h, reading.range_m, std::sqrt(plane_var + sigma * sigma)});
      }
    }
    r_.rangefinder = CalibrateRangefinder(hits);
  }

  // docs/method.md 6: per scan, the board's points (the dominant plane, RANSAC) against the
  // reference camera's board plane and its covariance; each point's noise from sensor.yaml.
  void CalibrateLidarToCamera() {
    const auto seqs = SequencesOf(SequenceKind::kLidar);
    if (seqs.empty()) {
      r_.warnings.push_back("no lidar sequence: the lidar is not calibrated");
      return;
    }
    std::vector<LidarPlaneView> planes;
    for (const auto& seq : seqs) {
      const std::string lidar = OnlySensor(seq, SensorType::kLidar);
      lidar_name_ = lidar;
      const auto& info = sensors_.at(seq).at(lidar);
      const auto& ref_frames = d_.Frames(seq, desc_.reference);
      for (const auto& file : d_.Frames(seq, lidar)) {
        const rig::LidarScan scan = io::ReadPcd(file.path);
        const int64_t t_end = scan.points.empty() ? scan.t_ns : std::max_element(scan.points.begin(), scan.points.end(), [](auto& a, auto& b) {
                                                                  return a.t_ns < b.t_ns;
                                                                })->t_ns;
        const CalibrationView* seen = ReferenceViewNear(seq, scan.t_ns, t_end);
        if (!seen) continue;
        std::vector<Eigen::Vector3d> pts;
        for (const auto& p : scan.points) pts.push_back(p.xyz.cast<double>());
        auto on_board = DominantPlanePoints(pts, o_.plane_inlier_m, 30, o_.seed + planes.size());
        if (on_board.empty()) {
          r_.warnings.push_back(file.path + ": no plane of 30 points in the scan; skipped");
          continue;
        }
        const Plane pl = BoardPlane(*seen);
        if (!pl.board.covariance_ok) continue;
        LidarPlaneView v;
        v.name = seen->name;
        v.normal_cam = pl.n;
        v.offset_m = pl.h;
        v.plane_covariance = PlaneCovariance(pl.board);
        for (const auto& p : on_board)
          v.point_sigma_m.push_back(info.range_sigma_m * (1 + (info.range_noise_doubling_m > 0 ? p.norm() / info.range_noise_doubling_m : 0)));
        v.points_lidar = std::move(on_board);
        planes.push_back(std::move(v));
        if (r_.lidar_example_image.empty()) {
          r_.lidar_example_scan = scan;
          for (const auto& f : ref_frames)
            if (seq + "/" + desc_.reference + "/" + std::to_string(f.t_ns) == seen->name) r_.lidar_example_image = f.path;
        }
      }
    }
    r_.lidar = CalibrateLidarCamera(planes);
  }

  // The calibrated rig: poses in the reference camera's frame. The IMU's and the sensors'
  // translations that no calibration determines (the IMU's lever arm) keep the dataset's
  // nominal T_BS, relative to the reference's.
  void AssembleRig() {
    const auto& est = r_.refinement;
    geometry::Pose T_BS_ref = geometry::Pose::Identity();
    for (const auto& [seq, sensors] : sensors_)
      if (sensors.count(desc_.reference)) T_BS_ref = sensors.at(desc_.reference).T_BS;
    auto nominal = [&](SensorType type) -> geometry::Pose {
      for (const auto& [seq, sensors] : sensors_)
        for (const auto& [name, info] : sensors)
          if (info.type == type) return T_BS_ref.inverse() * info.T_BS;
      return geometry::Pose::Identity();
    };
    for (const auto& [name, info] : cameras_) {
      if (name == desc_.auxiliary) continue;
      rig::Sensor s;
      s.name = name;
      s.band = rig::BandFromName(info.band, name);
      s.intrinsics = est.intrinsics.at(name);
      if (name == desc_.reference) s.role = "reference";
      else if (const auto it = est.T_ref_camera.find(name); it != est.T_ref_camera.end()) s.T_rig_sensor = it->second.T;
      else continue;  // not calibrated (warned)
      r_.rig.sensors.push_back(s);
    }
    if (r_.cam_imu) {
      rig::Sensor imu;
      imu.name = "imu0";
      imu.kind = rig::SensorKind::kImu;
      imu.T_rig_sensor.linear() = r_.cam_imu->optimal.q_cam_imu.toRotationMatrix();
      imu.T_rig_sensor.translation() = nominal(SensorType::kImu).translation();  // the lever arm: not calibrated
      r_.rig.sensors.push_back(imu);
    }
    if (r_.lidar) {
      rig::Sensor lidar;
      lidar.name = lidar_name_;
      lidar.kind = rig::SensorKind::kLidar;
      lidar.T_rig_sensor = r_.lidar->T_cam_lidar.T;
      r_.rig.sensors.push_back(lidar);
    }
    if (r_.rangefinder) {
      rig::Sensor lrf;
      lrf.name = lrf_name_;
      lrf.kind = rig::SensorKind::kRangefinder;
      lrf.T_rig_sensor.linear() =
          Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), r_.rangefinder->direction_cam).toRotationMatrix();
      lrf.T_rig_sensor.translation() = r_.rangefinder->origin_cam;
      r_.rig.sensors.push_back(lrf);
    }
  }

  const DatasetReader& d_;
  const RigCalibrationOptions& o_;
  const io::DatasetDescription& desc_;
  std::map<std::string, std::map<std::string, io::SensorYaml>> sensors_;  // per sequence
  std::map<std::string, io::SensorYaml> cameras_;                           // every camera
  std::map<std::pair<std::string, std::string>, std::optional<std::vector<TimedView>>> detections_;
  std::map<std::string, camera::CameraModel> K_;  // initial intrinsics per physical camera
  std::map<std::string, estimation::IntrinsicsCovariance> K_cov_;  // their covariance, where known
  std::map<std::string, std::vector<CalibrationView>> intrinsics_views_;
  std::map<std::string, std::string> entity_camera_;  // "aux0@left" -> "aux0", "cam1" -> "cam1"
  std::vector<RigBoardView> board_views_;
  std::map<std::pair<std::string, std::string>, CameraPairSummary> pairs_;
  std::set<std::pair<size_t, std::string>> dropped_;  // (board view, camera) observations left out
  std::string lrf_name_, lidar_name_;
  RigCalibrationSummary r_;
  int total_ = 0, done_ = 0;
};

}  // namespace

bool RigCalibrationOptions::IsValid(std::string* why) const {
  std::ostringstream os;
  if (sync_tolerance_ns < 0 || sync_tolerance_ns > 1'000'000'000) os << "sync_tolerance_ns must be in [0, 1 s]";
  else if (min_shared_views < 2) os << "min_shared_views must be >= 2";
  else if (!(plane_inlier_m > 0)) os << "plane_inlier_m must be > 0";
  else if (!intrinsics.IsValid(why)) return false;
  else return true;
  *why = os.str();
  return false;
}

RigCalibrationSummary CalibrateRigDataset(const io::DatasetReader& dataset, const RigCalibrationOptions& options) {
  std::string why;
  PANOPTES_INPUT_CHECK(options.IsValid(&why), "rig calibration options", why);
  return Pipeline(dataset, options).Run();
}

}  // namespace panoptes::calib
