#pragma once
/* internal: the objects of an organized cloud's band by image connectivity (ClusterObjects'
   kOrganized method). */

#include <vector>

#include "sati/perception/point_view.h"
#include "sati/perception/segment_params.h"

namespace sati::perception::internal {

/* Organized connected components of the candidate pixels: two candidates that are image
   neighbours (left, above) and DepthScaledNear are one object (the graph
   pcl::OrganizedConnectedComponentSegmentation builds with that comparator on an image where
   every other pixel is NaN). Union-find over runs of each row's candidates: no copy of the
   cloud, no image, no pass over the other pixels. */
std::vector<std::vector<int>> ClusterOrganized(const PointView& cloud, const std::vector<int>& indices,
                                               const SegmentParams& params);

}  // namespace sati::perception::internal
