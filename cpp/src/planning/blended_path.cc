#include "blended_path.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace sati::planning::internal {

namespace {

/* Directions closer than this (cosine of the turn, 1.4 urad) pass straight through; as close
   to opposite, the path reverses. Even a turn of 1 mrad gets a blend: passed straight at
   2 rad/s it is a velocity step that a 10 ms waypoint spacing reads as 0.2 rad/s^2. */
constexpr double kStraightCosine = 1.0 - 1e-12;
/* Shorter segments count as a repeated waypoint, rad. */
constexpr double kMinSegment = 1e-9;

}  // namespace

Eigen::VectorXd Blend::PointAt(double a) const {
  return center + radius * (x * std::cos(a) + y * std::sin(a));
}

Corner CornerAt(const Eigen::VectorXd& before, const Eigen::VectorXd& corner,
                const Eigen::VectorXd& after) {
  const Eigen::VectorXd u = corner - before, w = after - corner;
  if (u.norm() < kMinSegment || w.norm() < kMinSegment) return Corner::kStraight;
  const double c = u.normalized().dot(w.normalized());
  if (c > kStraightCosine) return Corner::kStraight;
  return c < -kStraightCosine ? Corner::kReversal : Corner::kTurn;
}

std::optional<Blend> MakeBlend(const Eigen::VectorXd& before, const Eigen::VectorXd& corner,
                               const Eigen::VectorXd& after, double deviation) {
  if (!(deviation > 0) || CornerAt(before, corner, after) != Corner::kTurn) return std::nullopt;
  const double lu = (corner - before).norm(), lw = (after - corner).norm();
  const Eigen::VectorXd u = (corner - before) / lu, w = (after - corner) / lw;
  Blend b;
  b.angle = std::acos(std::clamp(u.dot(w), -1.0, 1.0));
  const double half = 0.5 * b.angle;
  // The arc's midpoint lies distance * (1 - cos) / sin from the corner.
  const double distance =
      std::min(0.5 * std::min(lu, lw), deviation * std::sin(half) / (1.0 - std::cos(half)));
  b.radius = distance / std::tan(half);
  b.center = corner + (w - u).normalized() * (b.radius / std::cos(half));
  b.x = (corner - distance * u - b.center).normalized();
  b.y = u;
  return b;
}

std::vector<Eigen::VectorXd> BlendPoints(const Blend& blend, double sagitta, double max_step) {
  // A chord spanning angle da lies within r (1 - cos(da / 2)) of the arc and is
  // 2 r sin(da / 2) long.
  double da = blend.angle;
  if (sagitta < 2 * blend.radius) da = std::min(da, 2 * std::acos(1 - sagitta / blend.radius));
  if (max_step < 2 * blend.radius) da = std::min(da, 2 * std::asin(max_step / (2 * blend.radius)));
  const int n = std::max(1, static_cast<int>(std::ceil(blend.angle / da - 1e-9)));
  std::vector<Eigen::VectorXd> points;
  for (int i = 0; i <= n; ++i) points.push_back(blend.PointAt(blend.angle * i / n));
  return points;
}

BlendedPath::BlendedPath(const std::vector<Eigen::VectorXd>& waypoints,
                         const std::vector<std::optional<Blend>>& blends) {
  if (waypoints.size() < 2 || blends.size() + 2 != waypoints.size()) {
    throw std::invalid_argument("BlendedPath: needs 2 waypoints or more and one blend slot per "
                                "interior waypoint");
  }
  dims_ = static_cast<int>(waypoints[0].size());
  blends_.reserve(blends.size());
  auto add = [&](Segment seg) {
    seg.start = length_;
    length_ += seg.length;
    segments_.push_back(std::move(seg));
  };
  auto add_line = [&](const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
    if ((b - a).norm() < kMinSegment) return;
    Segment seg;
    seg.a = a;
    seg.b = b;
    seg.length = (b - a).norm();
    add(std::move(seg));
  };
  Eigen::VectorXd from = waypoints[0];
  for (std::size_t k = 1; k < waypoints.size(); ++k) {
    if (k + 1 == waypoints.size() || !blends[k - 1]) {
      add_line(from, waypoints[k]);
      from = waypoints[k];
      continue;
    }
    const Blend& b = blends_.emplace_back(*blends[k - 1]);
    add_line(from, b.PointAt(0.0));
    Segment arc;
    arc.blend = &b;
    arc.length = b.length();
    add(std::move(arc));
    from = b.PointAt(b.angle);
  }
  for (const Segment& seg : segments_) {
    if (seg.blend != nullptr) {
      std::vector<double> local;
      for (int i = 0; i < dims_; ++i) {
        // The tangent's component i, -x sin a + y cos a, changes sign at tan a = y / x.
        double a = std::atan2(seg.blend->y[i], seg.blend->x[i]);
        if (a < 0) a += M_PI;
        if (a * seg.blend->radius < seg.length) local.push_back(a * seg.blend->radius);
      }
      std::sort(local.begin(), local.end());
      for (double s : local) switching_.emplace_back(seg.start + s, false);
    }
    switching_.emplace_back(seg.start + seg.length, true);
  }
  if (!switching_.empty()) switching_.pop_back();  // the path's end
}

std::size_t BlendedPath::SegmentAt(double s) const {
  auto it = std::upper_bound(segments_.begin(), segments_.end(), s,
                             [](double v, const Segment& seg) { return v < seg.start; });
  return it == segments_.begin() ? 0 : static_cast<std::size_t>(it - segments_.begin()) - 1;
}

void BlendedPath::Evaluate(double s, Eigen::VectorXd* q, Eigen::VectorXd* dq,
                           Eigen::VectorXd* ddq) const {
  const Segment& seg = segments_[SegmentAt(s)];
  const double local = std::clamp(s - seg.start, 0.0, seg.length);
  if (seg.blend == nullptr) {
    const double f = local / seg.length;
    if (q) *q = (1 - f) * seg.a + f * seg.b;
    if (dq) *dq = (seg.b - seg.a) / seg.length;
    if (ddq) ddq->setZero(dims_);
    return;
  }
  const Blend& b = *seg.blend;
  const double a = local / b.radius, c = std::cos(a), sn = std::sin(a);
  if (q) *q = b.center + b.radius * (b.x * c + b.y * sn);
  if (dq) *dq = -b.x * sn + b.y * c;
  if (ddq) *ddq = -(b.x * c + b.y * sn) / b.radius;
}

}  // namespace sati::planning::internal
