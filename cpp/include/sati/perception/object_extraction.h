#pragma once
/// \file
/// The grouping of the points above the table (ExtractBandPoints) into objects.

#include <vector>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include "sati/perception/height_band.h"
#include "sati/perception/point_view.h"
#include "sati/perception/segment_params.h"
#include "sati/perception/table_detection.h"

namespace sati::perception {

/// The clusters of an organized cloud without a pixel within margin pixels of the edge of the
/// image's valid region (the bounding rows and columns of its finite points), in their input
/// order; every cluster when margin is 0.
std::vector<std::vector<int>> DropCutByImageEdge(const PointView& cloud, std::vector<std::vector<int>> clusters,
                                                 int margin);

/// The clusters with at least one point whose projection on the plane lies inside the table's
/// hull (objects standing on the table, wholly or partly), in their input order.
/// \param[in] table a table with a hull of at least 3 vertices, counter-clockwise about normal.
/// \throws std::invalid_argument if the hull has fewer than 3 vertices.
std::vector<std::vector<int>> KeepObjectsOnTable(const PointView& cloud, std::vector<std::vector<int>> clusters,
                                                 const Table& table);

/// Groups points into objects by Euclidean distance (params.cluster_tolerance), keeping groups
/// of params.min_cluster_size..max_cluster_size points, with params.clustering's method.
/// \param[in] cloud the full-resolution cloud (organized for ClusteringMethod::kOrganized).
/// \param[in] indices the candidate points (ExtractBandPoints).
/// \returns one sorted index list per object, largest first (ties: smallest first index).
std::vector<std::vector<int>> ClusterObjects(const PointView& cloud, const std::vector<int>& indices,
                                             const SegmentParams& params);

}  // namespace sati::perception
