// Rotations and poses as the project writes them (DESIGN §4, docs/conventions.md): roll-pitch-yaw
// of frame B in frame A, the yaw of a rotation, ENU yaw ↔ true heading, and a pose X_AB from a
// position and roll-pitch-yaw. Angles [rad], positions [m]. Pure functions: no allocation, no
// exception, real-time safe.
//
// Roll-pitch-yaw (r, p, y) is the Z-Y-X convention, i.e. rotations about the fixed axes x, then
// y, then z of A:
//   R_AB = Rz(y) · Ry(p) · Rx(r)
// so for a vehicle frame V in the ENU worksite frame I, y is the heading of x_V counter-clockwise
// from east, p > 0 pitches the nose down (x_V gets a −z component), r > 0 rolls y_V up.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace dozer::geometry {

// R_AB from roll, pitch, yaw [rad] (Z-Y-X, above).
Eigen::Matrix3d R_from_rpy(double roll, double pitch, double yaw);
// Same with rpy = (roll, pitch, yaw) [rad], as config files write it (`rpy_VS: [r, p, y]`).
Eigen::Matrix3d R_from_rpy(const Eigen::Vector3d& rpy);
// The unit quaternion of R_from_rpy.
Eigen::Quaterniond q_from_rpy(double roll, double pitch, double yaw);

// (roll, pitch, yaw) [rad] of R_AB, with pitch in [−π/2, π/2] and roll, yaw in (−π, π]; the
// inverse of R_from_rpy away from |pitch| = π/2 (there roll is reported 0 and yaw carries the
// combined angle). R must be a rotation matrix.
Eigen::Vector3d rpy_of(const Eigen::Matrix3d& R_AB);

// Yaw of R_AB: the angle [rad] in (−π, π] of x_B projected on the x–y plane of A,
// atan2(R(1, 0), R(0, 0)); equals the yaw of rpy_of. For V in I: the heading counter-clockwise
// from east. 0 when x_B is vertical.
double yaw_of(const Eigen::Matrix3d& R_AB);
double yaw_of(const Eigen::Quaterniond& q_AB);

// ENU yaw (counter-clockwise from east) ↔ true heading (clockwise from north, NMEA HDT) [rad]:
// heading = π/2 − yaw. yaw_from_true_heading wraps to (−π, π], true_heading_from_yaw to [0, 2π).
double yaw_from_true_heading(double heading);
double true_heading_from_yaw(double yaw);

// Pose X_AB of B in A from p_AB_A [m] and R_AB.
Eigen::Isometry3d make_pose(const Eigen::Vector3d& p_AB_A, const Eigen::Matrix3d& R_AB);
Eigen::Isometry3d make_pose(const Eigen::Vector3d& p_AB_A, const Eigen::Quaterniond& q_AB);
// X_AB from p_AB_A [m] and rpy_AB = (roll, pitch, yaw) [rad] (a sensor mount, e.g. X_VS).
Eigen::Isometry3d pose_from_xyz_rpy(const Eigen::Vector3d& p_AB_A, const Eigen::Vector3d& rpy_AB);

}  // namespace dozer::geometry
