#pragma once
/// \file
/// The outcome of a planning query. Failures that happen in normal use (an unreachable pose,
/// a goal inside an obstacle, running out of time) are a Status, never an exception.

#include <string>

namespace sati::planning {

/// Machine-readable outcome; the names match the protocol's error codes.
enum class StatusCode {
  kOk,
  kUnreachable,       ///< no joint configuration reaches the pose
  kStartInCollision,  ///< the start state collides
  kGoalInCollision,   ///< every goal candidate collides
  kTimeout,           ///< no solution within the time limit
  kInvalidArgument,   ///< a goal outside the joint limits, an empty waypoint list, ...
};

/// The protocol error code of a status ("unreachable", ...); "ok" for kOk.
const char* StatusCodeName(StatusCode code);

/// A code plus a sentence a person understands.
struct Status {
  StatusCode code = StatusCode::kOk;
  std::string message;

  bool ok() const { return code == StatusCode::kOk; }
  static Status Ok() { return {}; }
};

}  // namespace sati::planning
