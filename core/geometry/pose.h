// Rigid transforms. T_a_b maps points from frame b into frame a: p_a = T_a_b * p_b,
// T_a_c = T_a_b * T_b_c (docs/conventions.md).
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace panoptes::geometry {

using Pose = Eigen::Isometry3d;

// Builds a pose from 16 numbers of a row-major 4x4 matrix. Throws InputError naming `source`
// unless the last row is [0 0 0 1] and the rotation block is orthonormal with det +1 (1e-6).
Pose PoseFromRowMajor(const std::vector<double>& m, const std::string& source);

// Row-major 16 numbers of the 4x4 matrix of T.
std::vector<double> PoseToRowMajor(const Pose& T);

// Paper's elementary rotations (docs/method.md 5): Rz(phi) about z, Rx(theta) about x, radians.
Eigen::Matrix3d Rz(double phi);
Eigen::Matrix3d Rx(double theta);

// The rotation of a rotation vector (axis times angle, radians): exp of so(3); identity at 0.
Eigen::Matrix3d RotationFromVector(const Eigen::Vector3d& r);

// Angle of the rotation R_a^T R_b, radians.
double RotationAngleBetween(const Eigen::Matrix3d& R_a, const Eigen::Matrix3d& R_b);

// Markley's average of rotations (Markley, Cheng, Crassidis, Oshman 2007): the dominant
// eigenvector of sum q q^T — sign-invariant (q and -q count alike), the maximum-likelihood mean
// for isotropic noise. `q` must not be empty.
Eigen::Quaterniond AverageRotation(const std::vector<Eigen::Quaterniond>& q);

// A pose that looks from `eye` toward `target` with camera y (down) as close as possible to
// `down` (all in frame w). Returns T_w_cam (camera x right, y down, z forward).
Pose LookAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target, const Eigen::Vector3d& down);

}  // namespace panoptes::geometry
