#pragma once
/// \file
/// The points above the table and their grouping into objects.

#include <vector>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include "sati/perception/segment_params.h"
#include "sati/perception/table_detection.h"

namespace sati::perception {

/// Indices of the points inside the polygonal prism over the table's hull, between
/// params.object_min_height and params.object_max_height above the plane
/// (pcl::ExtractPolygonalPrismData, after a linear pre-pass that keeps only the height band).
/// \param[in] cloud the full-resolution organized cloud.
/// \param[in] table a table with a hull of at least 3 vertices.
/// \returns sorted row-major indices.
std::vector<int> ExtractPrismPoints(const pcl::PointCloud<pcl::PointXYZ>& cloud, const Table& table,
                                    const SegmentParams& params);

/// Groups points into objects by Euclidean distance (params.cluster_tolerance), keeping groups
/// of params.min_cluster_size..max_cluster_size points, with params.clustering's method.
/// \param[in] cloud the full-resolution organized cloud.
/// \param[in] indices the candidate points (ExtractPrismPoints).
/// \returns one sorted index list per object, largest first (ties: smallest first index).
std::vector<std::vector<int>> ClusterObjects(const pcl::PointCloud<pcl::PointXYZ>::ConstPtr& cloud,
                                             const std::vector<int>& indices,
                                             const SegmentParams& params);

}  // namespace sati::perception
