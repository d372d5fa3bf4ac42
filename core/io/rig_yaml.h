// The rig file (strict YAML, docs/formats.md) and Kalibr's camchain(-imucam).yaml.
//
// Rig file:
//   format_version: 1
//   sensors:
//     - name: cam0                 # unique; cameras cam*, aux*; imu*; lidar*; range*
//       kind: camera               # camera | imu | lidar | rangefinder
//       band: vis                  # cameras: vis | swir | lwir
//       role: reference            # cameras, optional: reference | auxiliary
//       image_width: 1280          # cameras
//       image_height: 1024
//       intrinsics: [fx, fy, cx, cy]                 # pixels
//       distortion: [k1, k2, p1, p2, k3]             # OpenCV's Brown-Conrady
//       T_rig_cam0: [16 numbers, row-major]          # every sensor but a rangefinder
//       time_offset_ns: 0          # optional: sensor clock + offset = rig clock
//     - name: range0
//       kind: rangefinder
//       beam_origin_m: [x, y, z]   # in the rig frame
//       beam_direction: [x, y, z]  # in the rig frame, normalised on reading
// Unknown keys, a missing or misnamed T_rig_<name>, a non-orthonormal rotation, duplicate
// names are InputErrors naming the file and the key.
#pragma once

#include <string>

#include "core/rig/rig.h"

namespace panoptes::io {

rig::Rig ReadRigYaml(const std::string& path);
void WriteRigYaml(const std::string& path, const rig::Rig& rig);

// Kalibr camchain.yaml / camchain-imucam.yaml (Kalibr's conventions exactly): cameras in order
// cam0, cam1, ...; T_cn_cnm1 maps camera n-1 points into camera n; T_cam_imu maps IMU points
// into the camera; timeshift_cam_imu: t_imu = t_cam + shift (seconds, per camera: each
// camera keeps its own as its time_offset_ns against cam0, whose clock is the rig's); pinhole + radtan
// (k1 k2 r1 r2 = our k1 k2 p1 p2, no k3). Import: the rig frame is cam0's; an IMU appears when
// T_cam_imu is given (named imu0). Another camera or distortion model (omni, ds, eucm,
// equidistant, fov) is refused naming the camera and the model.
rig::Rig ReadKalibrCamchain(const std::string& path);
// Export: the rig's cameras in order, T_cn_cnm1 from their T_rig_cam, T_cam_imu when the rig has
// an IMU. Refuses (InputError naming the camera) a non-zero k3, which radtan cannot hold.
void WriteKalibrCamchain(const std::string& path, const rig::Rig& rig);

}  // namespace panoptes::io
