#pragma once
/* internal: the objects of an organized cloud's band by image connectivity (ClusterObjects'
   kOrganized method), and the image rows of pixel indices. */

#include <vector>

#include "sati/perception/point_view.h"
#include "sati/perception/segment_params.h"

namespace sati::perception::internal {

/* Each pixel index's image row (width pixels a row): walked along for sorted indices (the
   band's, and ClusterObjects' clusters), which saves a division per index; divided otherwise. */
std::vector<int> ImageRows(const std::vector<int>& indices, int width);

/* Organized connected components of the candidate pixels: two candidates that are image
   neighbours (left, above) and DepthScaledNear are one object (the graph
   pcl::OrganizedConnectedComponentSegmentation builds with that comparator on an image where
   every other pixel is NaN). Union-find over runs of each row's candidates: no copy of the
   cloud, no image, no pass over the other pixels. */
std::vector<std::vector<int>> ClusterOrganized(const PointView& cloud, const std::vector<int>& indices,
                                               const SegmentParams& params);

}  // namespace sati::perception::internal
