#include "sati/planning/status.h"

namespace sati::planning {

const char* StatusCodeName(StatusCode code) {
  switch (code) {
    case StatusCode::kOk:
      return "ok";
    case StatusCode::kUnreachable:
      return "unreachable";
    case StatusCode::kStartInCollision:
      return "start_in_collision";
    case StatusCode::kGoalInCollision:
      return "goal_in_collision";
    case StatusCode::kTimeout:
      return "timeout";
    case StatusCode::kInvalidArgument:
      return "invalid_argument";
  }
  return "internal";
}

}  // namespace sati::planning
