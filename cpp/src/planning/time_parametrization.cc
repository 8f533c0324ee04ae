#include <algorithm>
#include <cmath>
#include <functional>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>

#include "blended_path.h"
#include "corner_blends.h"
#include "rest_to_rest_profile.h"
#include "sati/planning/trajectory.h"
#include "time_optimal_profile.h"

namespace sati::planning {

namespace {

using internal::BlendedPath;
using internal::Corner;

/* Waypoints closer than this in time are merged, s. */
constexpr double kMinSampleGap = 1e-6;

struct Limits {
  Eigen::VectorXd velocity, acceleration;
};

/* The speed profile of one run, seen through arc length and time. */
struct RunProfile {
  double duration = 0.0;
  std::function<double(double)> arc_at, time_at;
};

struct Sample {
  double t;
  bool uniform;  // a time sample (may be dropped), not a vertex or a blend's chord point
  Eigen::VectorXd q;
};

void Require(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument("TimeParametrize: " + what);
}

Limits CheckedLimits(const std::vector<Eigen::VectorXd>& path, const Eigen::VectorXd& vmax,
                     const TimeParams& p) {
  Require(!path.empty(), "the path is empty");
  for (const auto& q : path) {
    Require(q.size() == vmax.size(), "a waypoint's size differs from the joint count");
    Require(q.allFinite(), "a waypoint is not finite");
  }
  Require(p.velocity_scaling > 0 && p.velocity_scaling <= 1, "velocity_scaling must be in (0, 1]");
  Require(p.max_acceleration > 0 && std::isfinite(p.max_acceleration),
          "max_acceleration must be > 0");
  Require(p.max_deviation >= 0 && std::isfinite(p.max_deviation), "max_deviation must be >= 0");
  Require(p.sample_dt > 0, "sample_dt must be > 0");
  Require(p.integration_step > 0 && p.integration_step <= 0.1,
          "integration_step must be in (0, 0.1] s");
  Require(vmax.allFinite() && (vmax.array() > 0).all(), "every velocity limit must be > 0");
  Limits limits{vmax * p.velocity_scaling,
                Eigen::VectorXd::Constant(vmax.size(), p.max_acceleration)};
  if (p.joint_accelerations.size() > 0) {
    Require(p.joint_accelerations.size() == vmax.size(),
            "joint_accelerations must have one limit per joint");
    Require(p.joint_accelerations.allFinite() && (p.joint_accelerations.array() > 0).all(),
            "every joint acceleration limit must be > 0");
    limits.acceleration = p.joint_accelerations;
  }
  return limits;
}

/* The rest-to-rest profile of a straight segment of direction u: its speed and acceleration
   bounds are the largest that keep every joint within its limits. */
RunProfile StraightProfile(const Eigen::VectorXd& a, const Eigen::VectorXd& b, const Limits& l) {
  const Eigen::VectorXd u = (b - a).normalized();
  double speed = 1e300, accel = 1e300;
  for (int j = 0; j < u.size(); ++j) {
    if (std::abs(u[j]) < 1e-12) continue;
    speed = std::min(speed, l.velocity[j] / std::abs(u[j]));
    accel = std::min(accel, l.acceleration[j] / std::abs(u[j]));
  }
  const auto profile = std::make_shared<internal::RestToRestProfile>((b - a).norm(), speed, accel);
  return {profile->duration(), [profile](double t) { return profile->ArcAt(t); },
          [profile](double s) { return profile->TimeAt(s); }};
}

/* The waypoints of one run: every segment end, every chord point of its blends and time
   samples sample_dt apart on its straight pieces (not inside a blend, whose chords are the
   motion that was checked). */
std::vector<Sample> RunSamples(const BlendedPath& path,
                               const std::vector<std::vector<Eigen::VectorXd>>& chords,
                               const RunProfile& profile, double sample_dt) {
  std::vector<Sample> samples;
  std::size_t arc = 0;
  for (const auto& seg : path.segments()) {
    if (seg.blend == nullptr) {
      samples.push_back({profile.time_at(seg.start + seg.length), false, seg.b});
      continue;
    }
    const auto& points = chords[arc++];
    const double n = static_cast<double>(points.size() - 1);
    for (std::size_t i = 1; i < points.size(); ++i) {
      samples.push_back({profile.time_at(seg.start + seg.length * i / n), false, points[i]});
    }
  }
  samples.back().t = profile.duration;
  Eigen::VectorXd q;
  for (double t = sample_dt; t < profile.duration - kMinSampleGap; t += sample_dt) {
    const double s = profile.arc_at(t);
    const auto& seg = path.segments()[path.SegmentAt(s)];
    if (seg.blend != nullptr && s > seg.start && s < seg.start + seg.length) continue;
    path.Evaluate(s, &q, nullptr, nullptr);
    samples.push_back({t, true, q});
  }
  std::stable_sort(samples.begin(), samples.end(), [](const Sample& x, const Sample& y) {
    return x.t < y.t || (x.t == y.t && !x.uniform && y.uniform);
  });
  return samples;
}

/* Appends samples (times from the run's start) after the trajectory's last waypoint, which is
   the run's first. A time sample too close to a vertex is dropped; vertices are all kept. */
void Append(const std::vector<Sample>& samples, Trajectory& out) {
  const double t0 = out.times.back();
  double last = 0.0;
  bool last_uniform = false;
  for (const auto& s : samples) {
    if (s.t - last < kMinSampleGap) {
      if (s.uniform) continue;
      if (last_uniform) {  // a vertex replaces the time sample just before it
        out.positions.back() = s.q;
        out.times.back() = t0 + s.t;
        last = s.t;
        last_uniform = false;
        continue;
      }
    }
    const double t = std::max(s.t, last + 1e-9);
    out.positions.push_back(s.q);
    out.times.push_back(t0 + t);
    last = t;
    last_uniform = s.uniform;
  }
}

/* Times the straight segment a -> b from rest to rest. */
void AppendStraight(const Eigen::VectorXd& a, const Eigen::VectorXd& b, const Limits& limits,
                    const TimeParams& p, Trajectory& out) {
  const BlendedPath line({a, b}, {});
  Append(RunSamples(line, {}, StraightProfile(a, b, limits), p.sample_dt), out);
}

/* One run of the path, path[first..last], timed from rest to rest through its interior
   vertices (blended or straight through). */
struct BlendedRun {
  std::vector<Sample> samples;
  double duration = 0.0;
};

/* The run timed time-optimally along its blended path; nullopt when the integration failed. */
std::optional<BlendedRun> TimeBlended(const std::vector<Eigen::VectorXd>& path, std::size_t first,
                                      std::size_t last, const std::vector<double>& deviation,
                                      const Limits& limits, const TimeParams& p) {
  const std::vector<Eigen::VectorXd> waypoints(path.begin() + first, path.begin() + last + 1);
  std::vector<std::optional<internal::Blend>> blends;
  std::vector<std::vector<Eigen::VectorXd>> chords;
  for (std::size_t k = first + 1; k < last; ++k) {
    blends.push_back(internal::CornerBlend(path, k, deviation[k]));
    if (blends.back()) chords.push_back(internal::CornerChords(*blends.back(), deviation[k]));
  }
  const BlendedPath blended(waypoints, blends);
  const auto profile = internal::TimeOptimalProfile::Compute(blended, limits.velocity,
                                                             limits.acceleration,
                                                             p.integration_step);
  if (!profile) return std::nullopt;
  const auto shared = std::make_shared<internal::TimeOptimalProfile>(*profile);
  const RunProfile run{shared->duration(), [shared](double t) { return shared->ArcAt(t); },
                       [shared](double s) { return shared->TimeAt(s); }};
  return BlendedRun{RunSamples(blended, chords, run, p.sample_dt), run.duration};
}

/* Times path[first..last], whose interior vertices are blended turns or straight-through.
   A sharp turn on a tight blend can take longer than stopping there (the joints' limits all
   bind on the arc), so the run is compared with stopping at every vertex; if that is
   faster, the run is split at its sharpest turn, which becomes a stop, and each part is
   timed the same way. Should the integration fail, the run stops at every vertex. */
void AppendRun(const std::vector<Eigen::VectorXd>& path, std::size_t first, std::size_t last,
               const std::vector<double>& deviation, const Limits& limits, const TimeParams& p,
               Trajectory& out) {
  if (last == first + 1) {
    AppendStraight(path[first], path[last], limits, p, out);
    return;
  }
  auto turn = [&](std::size_t k) {
    return internal::CornerAt(path[k - 1], path[k], path[k + 1]) == Corner::kTurn;
  };
  double stopping = 0.0;
  for (std::size_t k = first; k < last; ++k) {
    stopping += StraightProfile(path[k], path[k + 1], limits).duration;
  }
  const auto run = TimeBlended(path, first, last, deviation, limits, p);
  if (run && run->duration <= stopping) {
    Append(run->samples, out);
    for (std::size_t k = first + 1; k < last; ++k) {
      if (turn(k)) out.max_deviation = std::max(out.max_deviation, deviation[k]);
    }
    return;
  }
  std::size_t sharpest = 0;
  double sharpest_cos = 2.0;
  for (std::size_t k = first + 1; k < last && run; ++k) {
    const double c = (path[k] - path[k - 1]).normalized().dot((path[k + 1] - path[k]).normalized());
    if (turn(k) && c < sharpest_cos) sharpest_cos = c, sharpest = k;
  }
  if (sharpest == 0) {  // no turn to split at, or the integration failed
    for (std::size_t k = first; k < last; ++k) AppendStraight(path[k], path[k + 1], limits, p, out);
    out.stops += static_cast<int>(last - first - 1);
    return;
  }
  ++out.stops;
  AppendRun(path, first, sharpest, deviation, limits, p, out);
  AppendRun(path, sharpest, last, deviation, limits, p, out);
}

}  // namespace

double PathLength(const std::vector<Eigen::VectorXd>& path) {
  double length = 0.0;
  for (std::size_t k = 1; k < path.size(); ++k) length += (path[k] - path[k - 1]).norm();
  return length;
}

Trajectory TimeParametrize(const std::vector<Eigen::VectorXd>& raw,
                           const Eigen::VectorXd& max_velocity, const TimeParams& params,
                           const MotionCheck& motion_free) {
  const Limits limits = CheckedLimits(raw, max_velocity, params);
  std::vector<Eigen::VectorXd> path = {raw[0]};
  for (std::size_t k = 1; k < raw.size(); ++k) {
    if ((raw[k] - path.back()).norm() > 1e-9) path.push_back(raw[k]);
  }
  Trajectory out;
  out.positions.push_back(path[0]);
  out.times.push_back(0.0);
  const std::vector<double> deviation =
      internal::CornerDeviations(path, params.max_deviation, motion_free);
  auto corner = [&](std::size_t k) { return internal::CornerAt(path[k - 1], path[k], path[k + 1]); };
  std::size_t first = 0;
  for (std::size_t k = 1; k < path.size(); ++k) {
    const bool end = k + 1 == path.size();
    if (!end && corner(k) == Corner::kStraight) continue;
    if (!end && corner(k) == Corner::kTurn && deviation[k] > 0) continue;
    if (!end) ++out.stops;
    AppendRun(path, first, k, deviation, limits, params, out);
    first = k;
  }
  return out;
}

Eigen::VectorXd VelocityLimits(const RobotModel& model, const Group& group) {
  Eigen::VectorXd vmax(group.variables.size());
  for (std::size_t i = 0; i < group.variables.size(); ++i) {
    vmax[i] = model.variables()[group.variables[i]].max_velocity;
  }
  return vmax;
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
