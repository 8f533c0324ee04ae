#pragma once
/// \file
/// Completes the SRDF's disabled collision pairs the way MoveIt's setup assistant does, and
/// caches the result on disk.

#include <string>

#include "sati/planning/allowed_collisions.h"
#include "sati/planning/collision_checker.h"
#include "sati/planning/robot_model.h"

namespace sati::planning {

struct CollisionMatrixParams {
  /// Random states sampled (uniform within the joint limits); MoveIt's default is 10000.
  int samples = 10000;
  /// A pair in collision in at least this fraction of the samples is "Always" disabled.
  double always_fraction = 0.95;
  /// "Never" also requires that the pair's bounding boxes never overlapped in any sample
  /// (they never came within a few centimetres). MoveIt only asks for no collision, which
  /// disables rare pairs such as one arm's wrist against the other arm's finger; set false for
  /// MoveIt's rule.
  bool never_requires_separation = true;
  /// Seed of the sampler, so the matrix is reproducible.
  unsigned seed = 20261213;
  /// Read / write the cache file.
  bool use_cache = true;
  /// Folder used when the URDF's folder is not writable; empty: $XDG_CACHE_HOME/sati or
  /// ~/.cache/sati.
  std::string fallback_cache_dir;
};

struct CollisionMatrixResult {
  AllowedCollisions allowed;
  /// "computed", "cache" (read from cache_path) or "computed (cache not writable)".
  std::string source;
  std::string cache_path;  ///< the file read or written; empty when none
  double seconds = 0.0;    ///< time spent computing or reading
};

/// Disabled pairs: the SRDF's ("User"), adjacent links ("Adjacent": parent and child, skipping
/// links without geometry), pairs in collision at the default state ("Default"), pairs in
/// collision in >= always_fraction of the samples ("Always"), and pairs never in collision
/// (and, with never_requires_separation, never near) over the samples ("Never").
/// The cache file lives next to the URDF, named .<urdf name>.sati-acm-<hash>.json, where hash
/// covers the URDF's and SRDF's bytes, the collision shape and the sampling parameters.
/// \param[in] checker a checker of the same model; only its link geometry is used.
/// \throws RobotLoadError if the URDF cannot be read for hashing.
CollisionMatrixResult ComputeCollisionMatrix(const RobotModel& model,
                                             const CollisionChecker& checker,
                                             const std::string& srdf_path,
                                             const CollisionParams& collision,
                                             const CollisionMatrixParams& params);

}  // namespace sati::planning
