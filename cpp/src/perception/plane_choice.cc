#include "sati/perception/plane_choice.h"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace sati::perception {
namespace {

constexpr double kDegrees = 180.0 / M_PI;

/* Unit normal on the sensor's side of the plane (the cloud's origin has d > 0): the side the
   sensor sees. A support is seen from above, so this normal must face up; a wall ahead of a
   camera pitched down faces back and down, a ceiling faces down, whatever the plane's sign. */
Eigen::Vector4d SensorSide(const Eigen::Vector4d& c) {
  const Eigen::Vector4d unit = c / c.head<3>().norm();
  return unit[3] < 0 ? Eigen::Vector4d(-unit) : unit;
}

std::string NoneQualifies(const std::vector<PlaneCandidate>& candidates, const UpPrior& prior, int needed,
                          double share) {
  std::ostringstream out;
  out.precision(0);
  out << std::fixed << "no upward-facing plane larger than " << share * 100 << " % of the valid points ("
      << needed << " points) within " << prior.max_angle * kDegrees << " deg of up (" << prior.source << ")";
  if (candidates.empty()) {
    out << "; no planar region was found";
    return out.str();
  }
  const auto largest = std::max_element(candidates.begin(), candidates.end(),
                                        [](const auto& a, const auto& b) { return a.support < b.support; });
  const double angle = std::acos(std::clamp(SensorSide(largest->coefficients).head<3>().dot(prior.up), -1.0, 1.0));
  out << "; the largest of " << candidates.size() << " planes has " << largest->support << " points at "
      << angle * kDegrees << " deg from up";
  return out.str();
}

}  // namespace

PlaneChoice ChooseSupportPlane(const std::vector<PlaneCandidate>& candidates, const UpPrior& prior,
                               int valid_points, int min_support, const SegmentParams& params) {
  PlaneChoice out;
  const int needed = std::max(min_support, static_cast<int>(std::ceil(params.table_min_support * valid_points)));
  const double min_cos = std::cos(prior.max_angle);
  double best = 0.0, second = 0.0;
  for (std::size_t i = 0; i < candidates.size(); ++i) {
    const PlaneCandidate& c = candidates[i];
    const Eigen::Vector4d up_facing = SensorSide(c.coefficients);
    const double cos_angle = up_facing.head<3>().dot(prior.up);
    if (c.support < needed || cos_angle < min_cos) continue;
    const double score = (c.support + c.above) * cos_angle;
    if (score > best) {
      second = best;
      best = score;
      out.index = static_cast<int>(i);
      out.coefficients = up_facing;
      out.angle_to_up = std::acos(std::clamp(cos_angle, -1.0, 1.0));
    } else if (score > second) {
      second = score;
    }
  }
  if (out.index < 0) {
    out.message = NoneQualifies(candidates, prior, needed, params.table_min_support);
    return out;
  }
  out.confidence = 1.0 - second / best;
  return out;
}

int CountPointsAbove(const pcl::PointCloud<pcl::PointXYZ>& cloud, const Eigen::Vector4d& plane,
                     const SegmentParams& params) {
  const Eigen::Vector4d c = SensorSide(plane);
  const Eigen::Vector3f n = c.head<3>().cast<float>();
  const float d = static_cast<float>(c[3]);
  const float lo = static_cast<float>(params.object_min_height), hi = static_cast<float>(params.object_max_height);
  int count = 0;
  for (const auto& p : cloud.points) {
    const float h = n.dot(p.getVector3fMap()) + d;  // NaN fails both tests
    if (h >= lo && h <= hi) ++count;
  }
  return count;
}

}  // namespace sati::perception
