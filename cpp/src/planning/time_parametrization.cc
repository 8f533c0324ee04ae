#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "sati/planning/trajectory.h"

namespace sati::planning {

namespace {

/* A rest-to-rest trapezoidal profile over arc length `length`. */
struct Trapezoid {
  double length = 0, v = 0, a = 0, t_acc = 0, t_cruise = 0;

  Trapezoid(double length_, double v_max, double a_max) : length(length_), a(a_max) {
    if (length * a_max >= v_max * v_max) {
      v = v_max;
      t_acc = v / a;
      t_cruise = (length - v * v / a) / v;
    } else {
      v = std::sqrt(length * a);
      t_acc = v / a;
    }
  }
  double duration() const { return 2 * t_acc + t_cruise; }
  double ArcAt(double t) const {
    const double s_acc = 0.5 * a * t_acc * t_acc;
    if (t <= t_acc) return 0.5 * a * t * t;
    if (t <= t_acc + t_cruise) return s_acc + v * (t - t_acc);
    const double r = std::max(0.0, duration() - t);
    return length - 0.5 * a * r * r;
  }
  double TimeAt(double s) const {
    const double s_acc = 0.5 * a * t_acc * t_acc;
    if (s <= s_acc) return std::sqrt(2 * s / a);
    if (s <= length - s_acc) return t_acc + (s - s_acc) / v;
    return duration() - std::sqrt(2 * std::max(0.0, length - s) / a);
  }
};

/* Appends the timed samples of one run path[first..last] to out, starting at time t0. */
void TimeRun(const std::vector<Eigen::VectorXd>& path, std::size_t first, std::size_t last,
             const Eigen::VectorXd& vmax, const TimeParams& p, double t0, Trajectory& out) {
  std::vector<double> arc = {0.0};
  double v_s = 1e300, a_s = 1e300;
  for (std::size_t k = first; k < last; ++k) {
    const Eigen::VectorXd d = path[k + 1] - path[k];
    const double len = d.norm();
    arc.push_back(arc.back() + len);
    const Eigen::VectorXd u = d / len;
    for (int j = 0; j < u.size(); ++j) {
      if (std::abs(u[j]) < 1e-12) continue;
      v_s = std::min(v_s, p.velocity_scaling * vmax[j] / std::abs(u[j]));
      a_s = std::min(a_s, p.max_acceleration / std::abs(u[j]));
    }
  }
  const Trapezoid profile(arc.back(), v_s, a_s);
  std::size_t seg = 0;
  auto at_arc = [&](double s) {
    while (seg + 1 < arc.size() - 1 && s > arc[seg + 1]) ++seg;
    const double f = std::clamp((s - arc[seg]) / (arc[seg + 1] - arc[seg]), 0.0, 1.0);
    return Eigen::VectorXd(path[first + seg] + f * (path[first + seg + 1] - path[first + seg]));
  };
  // Every vertex (exact, so interpolation never cuts a corner) plus uniform time samples.
  std::vector<std::pair<double, int>> samples;  // (time, vertex index or -1)
  for (std::size_t v = 1; v < arc.size(); ++v) {
    const double tv = v + 1 == arc.size() ? profile.duration() : profile.TimeAt(arc[v]);
    samples.emplace_back(tv, static_cast<int>(v));
  }
  for (double t = p.sample_dt; t < profile.duration() - 1e-6; t += p.sample_dt) {
    samples.emplace_back(t, -1);
  }
  std::sort(samples.begin(), samples.end());
  double last_time = 0.0;
  for (const auto& [t, v] : samples) {
    if (v < 0 && (t - last_time < 1e-6 || profile.duration() - t < 1e-6)) continue;
    out.positions.push_back(v >= 0 ? path[first + v] : at_arc(profile.ArcAt(t)));
    out.times.push_back(t0 + std::max(t, last_time + 1e-9));
    last_time = t;
  }
}

}  // namespace

double PathLength(const std::vector<Eigen::VectorXd>& path) {
  double length = 0.0;
  for (std::size_t k = 1; k < path.size(); ++k) length += (path[k] - path[k - 1]).norm();
  return length;
}

Trajectory TimeParametrize(const std::vector<Eigen::VectorXd>& raw,
                           const Eigen::VectorXd& max_velocity, const TimeParams& params) {
  if (raw.empty()) throw std::invalid_argument("TimeParametrize: the path is empty");
  if (!(params.velocity_scaling > 0 && params.velocity_scaling <= 1) ||
      !(params.max_acceleration > 0) || !(params.sample_dt > 0)) {
    throw std::invalid_argument(
        "TimeParametrize: velocity_scaling must be in (0, 1], max_acceleration and sample_dt > 0");
  }
  for (const auto& q : raw) {
    if (q.size() != max_velocity.size()) {
      throw std::invalid_argument(
          "TimeParametrize: a waypoint's size differs from the joint count");
    }
  }
  if ((max_velocity.array() <= 0).any()) {
    throw std::invalid_argument("TimeParametrize: every velocity limit must be > 0");
  }
  std::vector<Eigen::VectorXd> path = {raw[0]};
  for (std::size_t k = 1; k < raw.size(); ++k) {
    if ((raw[k] - path.back()).norm() > 1e-9) path.push_back(raw[k]);
  }
  Trajectory out;
  out.positions.push_back(path[0]);
  out.times.push_back(0.0);
  std::size_t first = 0;
  for (std::size_t k = 1; k < path.size(); ++k) {
    bool corner = k + 1 == path.size();
    if (!corner) {
      const Eigen::VectorXd a = (path[k] - path[k - 1]).normalized();
      const Eigen::VectorXd b = (path[k + 1] - path[k]).normalized();
      corner = std::acos(std::clamp(a.dot(b), -1.0, 1.0)) > params.corner_angle;
    }
    if (!corner) continue;
    TimeRun(path, first, k, max_velocity, params, out.times.back(), out);
    first = k;
  }
  return out;
}

Eigen::VectorXd Interpolate(const Trajectory& trajectory, double t) {
  const auto& times = trajectory.times;
  if (t <= times.front()) return trajectory.positions.front();
  if (t >= times.back()) return trajectory.positions.back();
  const std::size_t k = std::upper_bound(times.begin(), times.end(), t) - times.begin();
  const double f = (t - times[k - 1]) / (times[k] - times[k - 1]);
  return trajectory.positions[k - 1] + f * (trajectory.positions[k] - trajectory.positions[k - 1]);
}

}  // namespace sati::planning
