#pragma once
/* internal: what both clusterings (organized_clustering.cc, voxel_clustering.cc) share: the
   union-find root and the size limits of a cluster. */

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

/* Whether a cluster of n points whose depths sum to depth_sum is kept: at least 3 and at most
   max_cluster_size points, and at least min_cluster_size, or with cluster_depth_scaled
   min_cluster_size / z^2 at its mean depth z > 1 m (an object's pixel count falls as 1 / z^2,
   as its points' spacing grows as z: the same rule as the tolerance's). */
inline bool WithinSizeLimits(int n, double depth_sum, const SegmentParams& params) {
  if (n < 3 || n > params.max_cluster_size) return false;
  if (n >= params.min_cluster_size) return true;
  const double z = depth_sum / n;
  const double scale = params.cluster_depth_scaled && z > 1.0 ? z * z : 1.0;
  return n >= params.min_cluster_size / scale;
}

/* Whether WithinSizeLimits decides on n alone, without the depth sum (below 3, above
   max_cluster_size, or at least min_cluster_size): a caller may skip summing the depths. */
inline bool SizeDecidesLimits(int n, const SegmentParams& params) {
  return n < 3 || n > params.max_cluster_size || n >= params.min_cluster_size;
}

}  // namespace sati::perception::internal
