#include "time_optimal_profile.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace sati::planning::internal {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
/* Offset used to look just before or after a point of the path, and the bisection accuracy
   of switching points, arc length (rad). */
constexpr double kEps = 1e-6;
/* Arc length step of the search for velocity switching points, rad. */
constexpr double kVelocitySearchStep = 1e-3;
/* A profile needing more integration steps than this is given up (a speed creeping towards
   zero); the caller then stops at the corners. */
constexpr std::size_t kMaxSteps = 2'000'000;
/* Share of the acceleration limits the integration plans for: a step takes the bounds at one
   end (backward steps at both), and the steps that join a backward curve to the forward one
   or cross a segment boundary overshoot by up to 1 % (1 ms steps, random 7-joint paths with
   blends of a few centimetres' radius). */
constexpr double kAccelerationMargin = 0.99;

/* The phase plane (s, v) of one path: the limit curves and the integration. */
class PhasePlane {
 public:
  PhasePlane(const BlendedPath& path, const Eigen::VectorXd& vmax, const Eigen::VectorXd& amax,
             double dt)
      : path_(path), vmax_(vmax), amax_(amax), dt_(dt), n_(static_cast<int>(vmax.size())) {
    dq_.resize(n_);
    ddq_.resize(n_);
  }

  /* The steps from (0, 0) to (length, 0), untimed; false on failure. */
  bool Run(std::vector<PhaseStep>& steps);

 private:
  /* The path's derivatives at s into dq_, ddq_; the limits ask for the same s several times
     in a row, so the last one is kept. */
  void At(double s) const {
    if (s == at_) return;
    path_.Evaluate(s, nullptr, &dq_, &ddq_);
    at_ = s;
  }
  /* The largest (max) or smallest path acceleration at (s, v) that keeps every joint's
     acceleration dq s'' + ddq v^2 within its limit. */
  double Accel(double s, double v, bool max) const;
  double PhaseSlope(double s, double v, bool max) const { return Accel(s, v, max) / v; }
  /* The limit curve of the accelerations: the largest v at which some s'' is feasible. */
  double AccelLimit(double s) const;
  double AccelLimitSlope(double s) const {
    return (AccelLimit(s + kEps) - AccelLimit(s - kEps)) / (2 * kEps);
  }
  /* The limit curve of the velocities: min over joints of vmax / |dq|. */
  double VelLimit(double s) const;
  double VelLimitSlope(double s) const;

  struct Switch {
    PhaseStep point;
    double before = 0.0, after = 0.0;  // path accelerations to leave it backward / forward
  };
  /* The next switching point after s on the limit curve; false when none is left. */
  bool NextSwitch(double s, Switch& out) const;
  bool NextAccelSwitch(double s, Switch& out) const;
  bool NextVelSwitch(double s, Switch& out) const;
  /* Integrates forward from steps.back() at the largest acceleration; true when the path's
     end is passed (or on failure), false when the limit curve stops it. */
  bool Forward(std::vector<PhaseStep>& steps, double accel);
  /* One backward step from `from` at path acceleration accel, to (s, v); returns the
     smallest acceleration allowed there. */
  double StepBack(const PhaseStep& from, double accel, double& s, double& v) const;
  /* Integrates backward from (s, v) until it meets steps, which it then joins. */
  void Backward(std::vector<PhaseStep>& steps, double s, double v, double accel);
  /* The first curvature discontinuity after s (infinity when none). */
  double NextDiscontinuity(double s) const;
  /* The last one before s (minus infinity when none). */
  double PrevDiscontinuity(double s) const;

  const BlendedPath& path_;
  const Eigen::VectorXd& vmax_;
  const Eigen::VectorXd& amax_;
  const double dt_;
  const int n_;
  mutable Eigen::VectorXd dq_, ddq_;
  mutable double at_ = std::numeric_limits<double>::quiet_NaN();  // where dq_, ddq_ are
  bool failed_ = false;
};

double PhasePlane::Accel(double s, double v, bool max) const {
  At(s);
  const double sign = max ? 1.0 : -1.0;
  double best = kInf;
  for (int i = 0; i < n_; ++i) {
    if (dq_[i] == 0.0) continue;
    best = std::min(best, amax_[i] / std::abs(dq_[i]) - sign * ddq_[i] * v * v / dq_[i]);
  }
  return sign * best;
}

double PhasePlane::AccelLimit(double s) const {
  At(s);
  double best = kInf;
  // Joint i allows s'' in an interval centred on -ddq_i v^2 / dq_i, amax_i / |dq_i| wide
  // on each side; two intervals overlap while v^2 |ddq_i/dq_i - ddq_j/dq_j| <= the sum of
  // their half-widths. A joint with dq_i = 0 allows v^2 |ddq_i| <= amax_i.
  for (int i = 0; i < n_; ++i) {
    if (dq_[i] == 0.0) {
      if (ddq_[i] != 0.0) best = std::min(best, std::sqrt(amax_[i] / std::abs(ddq_[i])));
      continue;
    }
    for (int j = i + 1; j < n_; ++j) {
      if (dq_[j] == 0.0) continue;
      const double spread = std::abs(ddq_[i] / dq_[i] - ddq_[j] / dq_[j]);
      if (spread == 0.0) continue;
      const double width = amax_[i] / std::abs(dq_[i]) + amax_[j] / std::abs(dq_[j]);
      best = std::min(best, std::sqrt(width / spread));
    }
  }
  return best;
}

double PhasePlane::VelLimit(double s) const {
  At(s);
  double best = kInf;
  for (int i = 0; i < n_; ++i) best = std::min(best, vmax_[i] / std::abs(dq_[i]));
  return best;
}

double PhasePlane::VelLimitSlope(double s) const {
  At(s);
  int active = 0;
  double best = kInf;
  for (int i = 0; i < n_; ++i) {
    const double v = vmax_[i] / std::abs(dq_[i]);
    if (v < best) {
      best = v;
      active = i;
    }
  }
  return -(vmax_[active] * ddq_[active]) / (dq_[active] * std::abs(dq_[active]));
}

double PhasePlane::StepBack(const PhaseStep& from, double accel, double& s, double& v) const {
  v = from.v - dt_ * accel;
  s = from.s - dt_ * 0.5 * (v + from.v);
  // Land on a curvature discontinuity, as forward steps do, so that no step straddles two
  // segments' bounds; the next step leaves it into the earlier segment.
  const double disc = PrevDiscontinuity(from.s);
  const bool land = s < disc - kEps;
  if (land) {
    v = from.v + (disc - from.s) * (v - from.v) / (s - from.s);
    s = disc;
  }
  return Accel(land ? s - kEps : s, v, false);
}

double PhasePlane::NextDiscontinuity(double s) const {
  for (const auto& [at, boundary] : path_.switching_points()) {
    if (boundary && at > s) return at;
  }
  return kInf;
}

double PhasePlane::PrevDiscontinuity(double s) const {
  const auto& points = path_.switching_points();
  for (auto it = points.rbegin(); it != points.rend(); ++it) {
    if (it->second && it->first < s) return it->first;
  }
  return -kInf;
}

bool PhasePlane::NextAccelSwitch(double s, Switch& out) const {
  for (const auto& [at, boundary] : path_.switching_points()) {
    if (at <= s) continue;
    if (at > path_.length() - kEps) return false;
    if (boundary) {
      // A curvature discontinuity: the limit curve jumps; it is a switching point unless the
      // trajectory can pass it along the lower side.
      const double before_v = AccelLimit(at - kEps), after_v = AccelLimit(at + kEps);
      const double v = std::min(before_v, after_v);
      if ((before_v > after_v || PhaseSlope(at - kEps, v, false) > AccelLimitSlope(at - 2 * kEps)) &&
          (before_v < after_v || PhaseSlope(at + kEps, v, true) < AccelLimitSlope(at + 2 * kEps))) {
        out.point = {at, v, 0.0};
        out.before = Accel(at - kEps, v, false);
        out.after = Accel(at + kEps, v, true);
        return true;
      }
    } else if (AccelLimitSlope(at - kEps) < 0.0 && AccelLimitSlope(at + kEps) > 0.0) {
      // A joint's tangent component crosses zero at a minimum of the limit curve.
      out.point = {at, AccelLimit(at), 0.0};
      out.before = out.after = 0.0;
      return true;
    }
  }
  return false;
}

bool PhasePlane::NextVelSwitch(double s, Switch& out) const {
  const double length = path_.length();
  // Where the smallest phase slope on the velocity limit curve starts to fall below the
  // curve's own slope: the trajectory can no longer follow the curve.
  auto leaves = [&](double at) { return PhaseSlope(at, VelLimit(at), false) > VelLimitSlope(at); };
  bool started = false;
  double at = s - kVelocitySearchStep;
  do {
    at += kVelocitySearchStep;
    if (PhaseSlope(at, VelLimit(at), false) >= VelLimitSlope(at)) started = true;
  } while ((!started || leaves(at)) && at < length);
  if (at >= length) return false;
  double lo = at - kVelocitySearchStep, hi = at;
  while (hi - lo > kEps) {
    const double mid = 0.5 * (lo + hi);
    (leaves(mid) ? lo : hi) = mid;
  }
  out.point = {hi, VelLimit(hi), 0.0};
  out.before = Accel(lo, VelLimit(lo), false);
  out.after = Accel(hi, VelLimit(hi), true);
  return true;
}

bool PhasePlane::NextSwitch(double s, Switch& out) const {
  Switch accel{{s, 0.0, 0.0}};
  bool accel_found;
  do {
    accel_found = NextAccelSwitch(accel.point.s, accel);
  } while (accel_found && accel.point.v > VelLimit(accel.point.s));
  Switch vel{{s, 0.0, 0.0}};
  bool vel_found;
  do {
    vel_found = NextVelSwitch(vel.point.s, vel);
  } while (vel_found && vel.point.s <= accel.point.s &&
           (vel.point.v > AccelLimit(vel.point.s - kEps) ||
            vel.point.v > AccelLimit(vel.point.s + kEps)));
  if (!accel_found && !vel_found) return false;
  out = accel_found && (!vel_found || accel.point.s <= vel.point.s) ? accel : vel;
  return true;
}

bool PhasePlane::Forward(std::vector<PhaseStep>& steps, double accel) {
  double s = steps.back().s, v = steps.back().v;
  const double length = path_.length();
  while (true) {
    if (steps.size() > kMaxSteps) {
      failed_ = true;
      return true;
    }
    const double disc = NextDiscontinuity(s);
    const double s0 = s, v0 = v;
    v += dt_ * accel;
    s += dt_ * 0.5 * (v0 + v);
    if (s > disc) {
      // Land on the discontinuity (its limit curve jumps); skip a step that would land within
      // kEps of it, whose twin the next step would repeat.
      if (s - disc < kEps) continue;
      v = v0 + (disc - s0) * (v - v0) / (s - s0);
      s = disc;
    }
    if (s > length) {
      steps.push_back({s, v, 0.0});
      return true;
    }
    if (v < 0.0) {
      failed_ = true;
      return true;
    }
    // Follow the velocity limit curve where the trajectory can.
    if (v > VelLimit(s) && PhaseSlope(s0, VelLimit(s0), false) <= VelLimitSlope(s0)) {
      v = VelLimit(s);
    }
    steps.push_back({s, v, 0.0});
    accel = Accel(s, v, true);
    if (v <= AccelLimit(s) && v <= VelLimit(s)) continue;
    // Past the limit curve: bisect for where it was crossed.
    const PhaseStep over = steps.back();
    steps.pop_back();
    double lo = steps.back().s, lo_v = steps.back().v, hi = over.s, hi_v = over.v;
    while (hi - lo > kEps) {
      const double mid = 0.5 * (lo + hi);
      double mid_v = 0.5 * (lo_v + hi_v);
      if (mid_v > VelLimit(mid) && PhaseSlope(lo, VelLimit(lo), false) <= VelLimitSlope(lo)) {
        mid_v = VelLimit(mid);
      }
      if (mid_v > AccelLimit(mid) || mid_v > VelLimit(mid)) {
        hi = mid;
        hi_v = mid_v;
      } else {
        lo = mid;
        lo_v = mid_v;
      }
    }
    steps.push_back({lo, lo_v, 0.0});
    if (AccelLimit(hi) < VelLimit(hi)) {
      if (hi > disc) return false;
      if (PhaseSlope(lo, lo_v, true) > AccelLimitSlope(lo)) return false;
    } else if (PhaseSlope(lo, lo_v, false) > VelLimitSlope(lo)) {
      return false;
    }
  }
}

void PhasePlane::Backward(std::vector<PhaseStep>& steps, double s, double v, double accel) {
  if (steps.size() < 2) {
    failed_ = true;
    return;
  }
  std::size_t i2 = steps.size() - 1, i1 = i2 - 1;
  std::vector<PhaseStep> back;  // from (s, v) backwards
  double slope = 0.0;
  while (i1 > 0 || s >= 0.0) {
    if (back.size() > kMaxSteps) break;
    if (steps[i1].s <= s) {
      back.push_back({s, v, 0.0});
      // The step's deceleration must be feasible at both of its ends: where the bounds change
      // fast (near a discontinuity) the one at its upper end alone overshoots by a few %.
      double next = StepBack(back.back(), accel, s, v);
      if (next > accel) next = StepBack(back.back(), next, s, v);
      accel = next;
      slope = (back.back().v - v) / (back.back().s - s);
      if (v < 0.0) {
        failed_ = true;
        return;
      }
    } else {
      --i1;
      --i2;
    }
    if (back.empty()) continue;
    // Does the backward segment (s, v) -> back.back() cross the forward one i1 -> i2?
    const double ds = steps[i2].s - steps[i1].s;
    if (ds <= 0.0) continue;
    const double forward_slope = (steps[i2].v - steps[i1].v) / ds;
    double x = (steps[i1].v - v + slope * s - forward_slope * steps[i1].s) /
                     (slope - forward_slope);
    const double lo = std::max(steps[i1].s, s), hi = std::min(steps[i2].s, back.back().s);
    if (lo - kEps <= x && x <= hi + kEps) {
      x = lo <= hi ? std::clamp(x, lo, hi) : x;
      const double xv = steps[i1].v + forward_slope * (x - steps[i1].s);
      steps.resize(i2);
      steps.push_back({x, xv, 0.0});
      steps.insert(steps.end(), back.rbegin(), back.rend());
      return;
    }
  }
  failed_ = true;
}

bool PhasePlane::Run(std::vector<PhaseStep>& steps) {
  steps = {{0.0, 0.0, 0.0}};
  double after = Accel(0.0, 0.0, true);
  while (!failed_ && !Forward(steps, after)) {
    Switch next;
    if (failed_ || !NextSwitch(steps.back().s, next)) break;
    after = next.after;
    Backward(steps, next.point.s, next.point.v, next.before);
  }
  if (!failed_) Backward(steps, path_.length(), 0.0, Accel(path_.length(), 0.0, false));
  return !failed_;
}

}  // namespace

std::optional<TimeOptimalProfile> TimeOptimalProfile::Compute(const BlendedPath& path,
                                                              const Eigen::VectorXd& max_velocity,
                                                              const Eigen::VectorXd& max_acceleration,
                                                              double step) {
  std::vector<PhaseStep> steps;
  const Eigen::VectorXd amax = kAccelerationMargin * max_acceleration;
  PhasePlane plane(path, max_velocity, amax, step);
  if (!plane.Run(steps) || steps.size() < 2) return std::nullopt;
  steps.back() = {path.length(), 0.0, 0.0};
  for (std::size_t k = 1; k < steps.size(); ++k) {
    const double ds = steps[k].s - steps[k - 1].s, vsum = steps[k].v + steps[k - 1].v;
    if (ds < 0.0 || !(std::isfinite(steps[k].v)) || (ds > 0.0 && !(vsum > 0.0))) {
      return std::nullopt;
    }
    steps[k].t = steps[k - 1].t + (ds > 0.0 ? 2.0 * ds / vsum : 0.0);
  }
  if (!std::isfinite(steps.back().t)) return std::nullopt;
  return TimeOptimalProfile(std::move(steps));
}

double TimeOptimalProfile::ArcAt(double t) const {
  if (t <= 0.0) return 0.0;
  if (t >= duration()) return steps_.back().s;
  const auto it = std::upper_bound(steps_.begin(), steps_.end(), t,
                                   [](double v, const PhaseStep& p) { return v < p.t; });
  const PhaseStep& a = *(it - 1);
  const PhaseStep& b = *it;
  const double span = b.t - a.t;
  const double accel = 2.0 * (b.s - a.s - span * a.v) / (span * span);
  const double dt = t - a.t;
  return std::clamp(a.s + a.v * dt + 0.5 * accel * dt * dt, a.s, b.s);
}

double TimeOptimalProfile::TimeAt(double s) const {
  if (s <= 0.0) return 0.0;
  if (s >= steps_.back().s) return duration();
  const auto it = std::lower_bound(steps_.begin(), steps_.end(), s,
                                   [](const PhaseStep& p, double v) { return p.s < v; });
  if (it == steps_.begin()) return 0.0;
  const PhaseStep& a = *(it - 1);
  const PhaseStep& b = *it;
  const double span = b.t - a.t;
  if (span <= 0.0) return a.t;
  const double accel = 2.0 * (b.s - a.s - span * a.v) / (span * span);
  const double ds = s - a.s;
  const double v = std::sqrt(std::max(0.0, a.v * a.v + 2.0 * accel * ds));
  const double dt = a.v + v > 0.0 ? 2.0 * ds / (a.v + v) : 0.0;
  return std::clamp(a.t + dt, a.t, b.t);
}

}  // namespace sati::planning::internal
