#pragma once
/* internal: a joint-space polyline whose corners are replaced by circular blends (Kunz and
   Stilman, "Time-Optimal Trajectory Generation for Path Following with Bounded Acceleration
   and Velocity", RSS 2012), parametrized by arc length, for the time-optimal profile. */

#include <Eigen/Core>
#include <optional>
#include <utility>
#include <vector>

namespace sati::planning::internal {

/* A circular arc in joint space: the point at angle a in [0, angle] is
   center + radius * (x cos a + y sin a); x, y are orthonormal; y is the direction of the
   segment the arc leaves, and the arc starts tangent to it. */
struct Blend {
  Eigen::VectorXd center, x, y;
  double radius = 0.0;
  double angle = 0.0;  // rad, the direction change at the corner

  double length() const { return radius * angle; }
  Eigen::VectorXd PointAt(double a) const;
};

/* The blend of the corner at `corner` between the segments before -> corner -> after: tangent
   to both, its midpoint at most `deviation` from the corner (joint-space distance), and using
   at most half of either segment (so neighbouring blends never overlap). nullopt when the
   direction change is too small to matter or the path reverses (angle ~ pi), or deviation
   is 0. */
std::optional<Blend> MakeBlend(const Eigen::VectorXd& before, const Eigen::VectorXd& corner,
                               const Eigen::VectorXd& after, double deviation);

/* Points along the blend from its start to its end, both included, so close that every chord
   lies within `sagitta` of the arc and is at most `max_step` long (joint-space distances). The
   trajectory passes the blend along these chords, and they are what is collision-checked. */
std::vector<Eigen::VectorXd> BlendPoints(const Blend& blend, double sagitta, double max_step);

/* How the path turns at a waypoint: so little that no blend is needed (kStraight), back on
   itself so that no blend is possible (kReversal), or a corner to blend (kTurn). */
enum class Corner { kStraight, kTurn, kReversal };
Corner CornerAt(const Eigen::VectorXd& before, const Eigen::VectorXd& corner,
                const Eigen::VectorXd& after);

/* The waypoints joined by straight segments, with blends at the interior waypoints that have
   one; an interior waypoint without one must be kStraight. */
class BlendedPath {
 public:
  /* \param waypoints at least 2, consecutive ones distinct.
     \param blends one per interior waypoint (waypoints.size() - 2 entries). */
  BlendedPath(const std::vector<Eigen::VectorXd>& waypoints,
              const std::vector<std::optional<Blend>>& blends);

  double length() const { return length_; }
  int dims() const { return dims_; }
  /* Position, first and second derivative with respect to arc length at s in [0, length]
     (clamped); outputs may be null. At a segment boundary the later segment is used. */
  void Evaluate(double s, Eigen::VectorXd* q, Eigen::VectorXd* dq, Eigen::VectorXd* ddq) const;
  /* Candidate switching points in increasing s: (s, true) at every segment boundary (a
     discontinuity of the path's curvature), (s, false) inside an arc where a joint's tangent
     component changes sign. The path's end is not included. */
  const std::vector<std::pair<double, bool>>& switching_points() const { return switching_; }

  struct Segment {
    double start = 0.0;   // arc length at its start
    double length = 0.0;
    Eigen::VectorXd a, b;  // a straight segment: from a to b
    const Blend* blend = nullptr;  // an arc instead
  };
  const std::vector<Segment>& segments() const { return segments_; }
  /* The index of the segment holding s (the later one at a boundary). */
  std::size_t SegmentAt(double s) const;

 private:

  std::vector<Blend> blends_;  // reserved up front: segments point into it
  std::vector<Segment> segments_;
  std::vector<std::pair<double, bool>> switching_;
  double length_ = 0.0;
  int dims_ = 0;
};

}  // namespace sati::planning::internal
