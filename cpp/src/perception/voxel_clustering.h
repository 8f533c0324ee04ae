#pragma once
/* internal: the objects of any cloud's band by Euclidean distance over voxels (ClusterObjects'
   kKdTree method). */

#include <vector>

#include "sati/perception/point_view.h"
#include "sati/perception/segment_params.h"

namespace sati::perception::internal {

/* Euclidean clustering (pcl::EuclideanClusterExtraction's rule: join points within the
   tolerance) over voxel centroids instead of every point (Voxelize, JoinVoxels). The voxels
   are tolerance / sqrt(3) wide, so the points of one voxel lie within the tolerance of each
   other and belong together anyway; two voxels join when their centroids are within the
   tolerance. Size limits count the original points. */
std::vector<std::vector<int>> ClusterKdTree(const PointView& cloud, const std::vector<int>& indices,
                                            const SegmentParams& params);

}  // namespace sati::perception::internal
