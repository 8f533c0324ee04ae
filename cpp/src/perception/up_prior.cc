#include "sati/perception/up_prior.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace sati::perception {

UpPrior ResolveUp(const std::optional<Eigen::Isometry3d>& sensor_to_world,
                  const std::optional<Eigen::Vector3d>& up_in_sensor, const SegmentParams& params) {
  UpPrior prior;
  if (sensor_to_world) {
    prior.up = (sensor_to_world->linear().transpose() * Eigen::Vector3d::UnitZ()).normalized();
    prior.max_angle = params.up_max_angle;
    prior.source = "sensor_to_world";
    return prior;
  }
  if (up_in_sensor) {
    if (!up_in_sensor->allFinite() || up_in_sensor->norm() < 1e-9)
      throw std::invalid_argument("up must be a finite, non-zero direction");
    prior.up = up_in_sensor->normalized();
    prior.max_angle = params.up_max_angle;
    prior.source = "up";
    return prior;
  }
  prior.max_angle = params.optical_up_max_angle;
  return prior;
}

double AngleToUp(const Eigen::Vector3d& normal, const UpPrior& prior) {
  return std::acos(std::clamp(normal.normalized().dot(prior.up), -1.0, 1.0));
}

}  // namespace sati::perception
