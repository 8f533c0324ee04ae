#include "sati/perception/object_extraction.h"

#include <algorithm>
#include <stdexcept>

#include "organized_clustering.h"
#include "sati/perception/convex_outline.h"
#include "voxel_clustering.h"

namespace sati::perception {
namespace {

void SortClusters(std::vector<std::vector<int>>& clusters) {
  for (auto& c : clusters)
    if (!std::is_sorted(c.begin(), c.end())) std::sort(c.begin(), c.end());  // kd-tree clusters come sorted
  std::sort(clusters.begin(), clusters.end(), [](const auto& a, const auto& b) {
    if (a.size() != b.size()) return a.size() > b.size();
    return a.front() < b.front();
  });
}

}  // namespace

std::vector<std::vector<int>> DropCutByImageEdge(const PointView& cloud, std::vector<std::vector<int>> clusters,
                                                 int margin) {
  if (margin <= 0 || clusters.empty() || !cloud.isOrganized()) return clusters;
  const int width = static_cast<int>(cloud.width()), height = static_cast<int>(cloud.height());
  auto finite = [&](int r, int c) { return cloud.Finite(static_cast<std::size_t>(r) * width + c); };
  /* The valid region's bounding rows and columns, scanned inwards from each side (a full
     image stops at once). */
  auto row_has = [&](int r) {
    for (int c = 0; c < width; ++c)
      if (finite(r, c)) return true;
    return false;
  };
  auto col_has = [&](int c, int lo, int hi) {
    for (int r = lo; r <= hi; ++r)
      if (finite(r, c)) return true;
    return false;
  };
  int r0 = 0, r1 = height - 1, c0 = 0, c1 = width - 1;
  while (r0 < r1 && !row_has(r0)) ++r0;
  while (r1 > r0 && !row_has(r1)) --r1;
  while (c0 < c1 && !col_has(c0, r0, r1)) ++c0;
  while (c1 > c0 && !col_has(c1, r0, r1)) --c1;
  /* A side of the valid region is the field of view's edge when its outermost margin lines
     are finite along at least a third of it (a sensor's border cuts through the scene; a
     ragged border leaves holes in its very last line); lines holding only an object's
     outline, with nothing behind it within range, are the object's own edge. */
  auto covered = [&](bool rows, int first, int step) {
    const int lo = rows ? c0 : r0, hi = rows ? c1 : r1;
    int hits = 0;
    for (int k = lo; k <= hi; ++k) {
      bool any = false;
      for (int m = 0; m < margin && !any; ++m) {
        const int line = first + step * m;
        if (line < (rows ? r0 : c0) || line > (rows ? r1 : c1)) break;
        any = rows ? finite(line, k) : finite(k, line);
      }
      hits += any;
    }
    return 3 * hits >= hi - lo + 1;
  };
  const bool top = covered(true, r0, 1), bottom = covered(true, r1, -1);
  const bool left = covered(false, c0, 1), right = covered(false, c1, -1);
  std::vector<std::vector<int>> out;
  auto near_edge = [&](int r, int c) {
    return (top && r - r0 < margin) || (bottom && r1 - r < margin) || (left && c - c0 < margin) ||
           (right && c1 - c < margin);
  };
  /* Each side's test is monotone in the row or the column, so a cluster has a pixel near an
     edge exactly when its bounding rows and columns do. */
  for (auto& cluster : clusters) {
    const std::vector<int> rows = internal::ImageRows(cluster, width);
    int rmin = height, rmax = -1, cmin = width, cmax = -1;
    for (std::size_t k = 0; k < cluster.size(); ++k) {
      const int r = rows[k], c = cluster[k] - rows[k] * width;
      rmin = std::min(rmin, r), rmax = std::max(rmax, r), cmin = std::min(cmin, c), cmax = std::max(cmax, c);
    }
    const bool cut = near_edge(rmin, cmin) || near_edge(rmax, cmax);
    if (!cut) out.push_back(std::move(cluster));
  }
  return out;
}

std::vector<std::vector<int>> KeepObjectsOnTable(const PointView& cloud, std::vector<std::vector<int>> clusters,
                                                 const Table& table) {
  if (table.hull.size() < 3) throw std::invalid_argument("KeepObjectsOnTable needs a hull of >= 3 vertices");
  const ConvexOutline outline(table.hull, table.normal);
  std::vector<std::vector<int>> out;
  for (auto& c : clusters) {
    const bool on_table = std::any_of(c.begin(), c.end(), [&](int i) {
      return outline.Contains(cloud[static_cast<std::size_t>(i)].cast<double>());
    });
    if (on_table) out.push_back(std::move(c));
  }
  return out;
}

std::vector<std::vector<int>> ClusterObjects(const PointView& cloud, const std::vector<int>& indices,
                                             const SegmentParams& params) {
  if (indices.empty()) return {};
  std::vector<std::vector<int>> clusters = params.clustering == ClusteringMethod::kOrganized
                                               ? internal::ClusterOrganized(cloud, indices, params)
                                               : internal::ClusterKdTree(cloud, indices, params);
  SortClusters(clusters);
  return clusters;
}

}  // namespace sati::perception
