#pragma once
/* internal: what both clusterings (organized_clustering.cc, voxel_clustering.cc) share: the
   union-find root and the smallest object at a depth. */

#include <cstddef>
#include <vector>

#include "sati/perception/segment_params.h"

namespace sati::perception::internal {

/* The root of i's set, halving the path on the way. */
inline int Root(std::vector<int>& parent, int i) {
  while (parent[static_cast<std::size_t>(i)] != i) {
    parent[static_cast<std::size_t>(i)] = parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(i)])];
    i = parent[static_cast<std::size_t>(i)];
  }
  return i;
}

/* The smallest object at mean depth z: min_cluster_size at up to 1 m, and min_cluster_size /
   z^2 beyond with cluster_depth_scaled (an object's pixel count falls as 1 / z^2, as its
   points' spacing grows as z: the same rule as the tolerance's). */
inline double MinPointsAt(double z, const SegmentParams& params) {
  const double scale = params.cluster_depth_scaled && z > 1.0 ? z * z : 1.0;
  return params.min_cluster_size / scale;
}

}  // namespace sati::perception::internal
