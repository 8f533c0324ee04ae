#pragma once
/* internal: a PCL cloud reused from one call to the next (the service segments one frame after
   another), by the decimation and the normals. */

#include <pcl/point_cloud.h>

namespace sati::perception::internal {

/* kept (the caller's thread_local) when nobody else holds it any more, else a fresh empty
   cloud put in its place: no allocation, page faults or initialisation pass per frame of a
   stream, and never a cloud that a caller still reads. */
template <class Point>
typename pcl::PointCloud<Point>::Ptr ReusedCloud(typename pcl::PointCloud<Point>::Ptr& kept) {
  if (!kept || kept.use_count() > 1) kept.reset(new pcl::PointCloud<Point>);
  return kept;
}

}  // namespace sati::perception::internal
