#include "sati/perception/plane_choice.h"

#include "sati/perception/convex_outline.h"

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

namespace {

/* The qualifying candidates (up-facing within the cone, large enough) and the support needed. */
std::vector<bool> Qualifying(const std::vector<PlaneCandidate>& candidates, const UpPrior& prior, int needed) {
  const double min_cos = std::cos(prior.max_angle);
  std::vector<bool> qualifies(candidates.size());
  for (std::size_t i = 0; i < candidates.size(); ++i)
    qualifies[i] = candidates[i].support >= needed &&
                   SensorSide(candidates[i].coefficients).head<3>().dot(prior.up) >= min_cos;
  return qualifies;
}

int Needed(int valid_points, int min_support, const SegmentParams& params) {
  return std::max(min_support, static_cast<int>(std::ceil(params.table_min_support * valid_points)));
}

/* Height of upper's centroid above lower's plane when the two are parallel (NaN if not). */
double RiseOver(const PlaneCandidate& upper, const PlaneCandidate& lower) {
  const Eigen::Vector4d l = SensorSide(lower.coefficients);
  if (SensorSide(upper.coefficients).head<3>().dot(l.head<3>()) < std::cos(kParallelMaxAngle)) return std::nan("");
  return l.head<3>().dot(upper.centroid) + l[3];
}

/* Whether the raised candidate carries at least the smallest object (see ChooseSupportPlane). */
bool CarriesObjects(const PlaneCandidate& c, double point_share, const SegmentParams& params) {
  const double z2 = c.centroid.squaredNorm();
  const double scale = params.cluster_depth_scaled && z2 > 1.0 ? z2 : 1.0;
  return c.carried > 0 && c.carried >= params.min_cluster_size / scale * point_share;
}

/* How many qualifying planes each qualifying plane stands over as a work surface (its
   "level": 0 for a floor, 1 for a table above it, ...). */
std::vector<int> Levels(const std::vector<PlaneCandidate>& candidates, const std::vector<bool>& qualifies,
                        double point_share, const SegmentParams& params) {
  std::vector<int> level(candidates.size(), 0);
  for (std::size_t i = 0; i < candidates.size(); ++i) {
    if (!qualifies[i]) continue;
    const bool carries = CarriesObjects(candidates[i], point_share, params);
    for (std::size_t j = 0; j < candidates.size(); ++j) {
      if (j == i || !qualifies[j]) continue;
      const double rise = RiseOver(candidates[i], candidates[j]);
      if (rise > params.object_max_height || (rise > kSupportMinRise && carries)) ++level[i];
    }
  }
  return level;
}

}  // namespace

std::vector<int> RaisedCandidates(const std::vector<PlaneCandidate>& candidates, const UpPrior& prior,
                                  int valid_points, int min_support, const SegmentParams& params) {
  const std::vector<bool> qualifies = Qualifying(candidates, prior, Needed(valid_points, min_support, params));
  std::vector<int> raised;
  for (std::size_t i = 0; i < candidates.size(); ++i) {
    if (!qualifies[i]) continue;
    for (std::size_t j = 0; j < candidates.size(); ++j)
      if (j != i && qualifies[j] && RiseOver(candidates[i], candidates[j]) > kSupportMinRise) {
        raised.push_back(static_cast<int>(i));
        break;
      }
  }
  return raised;
}

PlaneChoice ChooseSupportPlane(const std::vector<PlaneCandidate>& candidates, const UpPrior& prior,
                               int valid_points, int min_support, double point_share,
                               const SegmentParams& params) {
  PlaneChoice out;
  const int needed = Needed(valid_points, min_support, params);
  const std::vector<bool> qualifies = Qualifying(candidates, prior, needed);
  const std::vector<int> level = Levels(candidates, qualifies, point_share, params);
  int top = -1;
  for (std::size_t i = 0; i < candidates.size(); ++i)
    if (qualifies[i]) top = std::max(top, level[i]);
  double best = 0.0, second = 0.0;
  for (std::size_t i = 0; i < candidates.size(); ++i) {
    if (!qualifies[i] || level[i] != top) continue;
    const PlaneCandidate& c = candidates[i];
    const Eigen::Vector4d up_facing = SensorSide(c.coefficients);
    const double cos_angle = up_facing.head<3>().dot(prior.up);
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

namespace {

/* Points of cloud in the object band above plane (on its sensor side) for which keep(p) holds. */
template <typename Keep>
int CountInBand(const pcl::PointCloud<pcl::PointXYZ>& cloud, const Eigen::Vector4d& plane, const SegmentParams& params,
                Keep keep) {
  const Eigen::Vector4d c = SensorSide(plane);
  const Eigen::Vector3f n = c.head<3>().cast<float>();
  const float d = static_cast<float>(c[3]);
  const float lo = static_cast<float>(params.object_min_height), hi = static_cast<float>(params.object_max_height);
  int count = 0;
  for (const auto& p : cloud.points) {
    const float h = n.dot(p.getVector3fMap()) + d;  // NaN fails both tests
    if (h >= lo && h <= hi && keep(p)) ++count;
  }
  return count;
}

}  // namespace

int CountPointsAbove(const pcl::PointCloud<pcl::PointXYZ>& cloud, const Eigen::Vector4d& plane,
                     const SegmentParams& params) {
  return CountInBand(cloud, plane, params, [](const pcl::PointXYZ&) { return true; });
}

int CountPointsOver(const pcl::PointCloud<pcl::PointXYZ>& cloud, const Eigen::Vector4d& plane,
                    const std::vector<Eigen::Vector3d>& hull, const SegmentParams& params) {
  if (hull.size() < 3) return 0;
  const ConvexOutline outline(hull, SensorSide(plane).head<3>());
  return CountInBand(cloud, plane, params,
                     [&outline](const pcl::PointXYZ& p) { return outline.Contains(p.getVector3fMap().cast<double>()); });
}

}  // namespace sati::perception
