#pragma once
/// \file
/// Which way is up: the gravity prior that tells a table or floor from a wall.

#include <optional>
#include <string>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "sati/perception/segment_params.h"

namespace sati::perception {

/// The direction the support plane's normal must face, in the cloud's (sensor) frame.
struct UpPrior {
  Eigen::Vector3d up = -Eigen::Vector3d::UnitY();  ///< unit vector
  double max_angle = 0.0;                          ///< radians; the cone around up
  /// "sensor_to_world" (world +z seen from the sensor), "up" (given by the caller) or
  /// "optical_convention" (-y of a camera's optical frame).
  std::string source = "optical_convention";
};

/// The prior, strongest first: the sensor pose's world +z (cone params.up_max_angle), else the
/// given up (same cone), else the optical-frame -y (cone params.optical_up_max_angle).
/// \param[in] sensor_to_world the sensor's pose, when known (finite).
/// \param[in] up_in_sensor an up direction in the sensor frame, any non-zero length.
/// \throws std::invalid_argument if up_in_sensor is zero or not finite.
UpPrior ResolveUp(const std::optional<Eigen::Isometry3d>& sensor_to_world,
                  const std::optional<Eigen::Vector3d>& up_in_sensor, const SegmentParams& params);

/// Angle between a unit normal and the prior's up, radians in [0, pi].
double AngleToUp(const Eigen::Vector3d& normal, const UpPrior& prior);

}  // namespace sati::perception
