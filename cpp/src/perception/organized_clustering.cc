#include "organized_clustering.h"

#include <algorithm>
#include <cstddef>
#include <functional>
#include <limits>

#include "cluster_rules.h"

namespace sati::perception::internal {
namespace {

/* Whether image neighbours a (the later pixel) and b belong to one object: closer than the
   tolerance, which grows as depth^2 beyond 1 m only (PCL's own depth-dependent mode also
   shrinks it below 1 m, which splits steep faces seen up close). NaN fails. */
struct DepthScaledNear {
  float tolerance;
  bool scaled;
  bool operator()(const Eigen::Vector3f& p, const Eigen::Vector3f& q) const {
    float tol = tolerance;
    if (scaled && p.z() > 1.0f) tol *= p.z() * p.z();
    const float dx = p.x() - q.x(), dy = p.y() - q.y(), dz = p.z() - q.z();
    return dx * dx + dy * dy + dz * dz < tol * tol;
  }
};

/* A stretch of one image row's candidates, joined left to right: first and last pixel index,
   and the sum of their depths. */
struct Run {
  int first, last;
  double depth_sum;
};

}  // namespace

std::vector<int> ImageRows(const std::vector<int>& indices, int width) {
  std::vector<int> row(indices.size());
  if (std::is_sorted(indices.begin(), indices.end())) {
    int r = indices.empty() ? 0 : indices.front() / width, row_end = (r + 1) * width;
    for (std::size_t k = 0; k < indices.size(); ++k) {
      while (indices[k] >= row_end) ++r, row_end += width;
      row[k] = r;
    }
  } else {
    for (std::size_t k = 0; k < indices.size(); ++k) row[k] = indices[k] / width;
  }
  return row;
}

std::vector<std::vector<int>> ClusterOrganized(const PointView& cloud, const std::vector<int>& indices,
                                               const SegmentParams& params) {
  /* Pixels in image order, each once (the band comes so; other callers' lists are sorted). */
  const bool ordered = std::adjacent_find(indices.begin(), indices.end(), std::greater_equal<int>()) == indices.end();
  std::vector<int> sorted;
  if (!ordered) {
    sorted = indices;
    std::sort(sorted.begin(), sorted.end());
    sorted.erase(std::unique(sorted.begin(), sorted.end()), sorted.end());
  }
  const std::vector<int>& pixels = ordered ? indices : sorted;
  const int width = static_cast<int>(cloud.width());
  const DepthScaledNear near{static_cast<float>(params.cluster_tolerance), params.cluster_depth_scaled};
  auto at = [&cloud](int pixel) { return cloud[static_cast<std::size_t>(pixel)]; };
  /* Runs: maximal stretches of a row in which each pixel's left neighbour is a candidate and
     near it. A run is one union-find node (roots are each set's first run); it joins a run of
     the row above when a pixel of their common columns is near the pixel above it (tried from
     the left until one is). The components are those of the pixel graph whose edges join near
     left and upper neighbours, with one near test per pixel and few per pair of runs. */
  thread_local std::vector<Run> runs;  // kept between calls
  runs.clear();
  std::vector<int> parent;
  std::size_t above = 0, above_end = 0, row_begin = 0;  // runs of the row above; first run of this row
  int row = -2, row_end = 0;                            // this row, and its end's pixel index
  const std::size_t n = pixels.size();
  for (std::size_t k = 0; k < n;) {
    const int first = pixels[k];
    if (first >= row_end) {
      const int r = first / width;
      above = r == row + 1 ? row_begin : runs.size(), above_end = runs.size();
      row_begin = runs.size(), row = r, row_end = (r + 1) * width;
    }
    Eigen::Vector3f left = at(first);
    double depth_sum = left.z();
    std::size_t end = k + 1;
    for (; end < n && pixels[end] == pixels[end - 1] + 1 && pixels[end] < row_end; ++end) {
      const Eigen::Vector3f p = at(pixels[end]);
      if (!near(p, left)) break;
      depth_sum += p.z();
      left = p;
    }
    const int last = pixels[end - 1];
    const int node = static_cast<int>(runs.size());
    runs.push_back(Run{first, last, depth_sum});
    parent.push_back(node);
    int root = node;
    while (above < above_end && runs[above].last + width < first) ++above;
    for (std::size_t a = above; a < above_end && runs[a].first + width <= last; ++a) {
      const int hi = std::min(last, runs[a].last + width);
      for (int pixel = std::max(first, runs[a].first + width); pixel <= hi; ++pixel) {
        if (!near(at(pixel), at(pixel - width))) continue;
        const int other = Root(parent, static_cast<int>(a));
        if (other < root) parent[static_cast<std::size_t>(root)] = other, root = other;
        else if (other > root) parent[static_cast<std::size_t>(other)] = root;
        break;
      }
    }
    k = end;
  }
  /* Components in the order of their first run; only those within the size limits get
     storage (a noisy band has thousands of specks), each with its pixels in image order. */
  std::vector<int> component(runs.size());
  std::vector<int> sizes;
  std::vector<double> depth_sums;
  for (std::size_t k = 0; k < runs.size(); ++k) {
    const auto root = static_cast<std::size_t>(Root(parent, static_cast<int>(k)));
    if (root == k) component[k] = static_cast<int>(sizes.size()), sizes.push_back(0), depth_sums.push_back(0.0);
    const auto c = static_cast<std::size_t>(component[root]);
    component[k] = static_cast<int>(c);
    sizes[c] += runs[k].last - runs[k].first + 1;
    depth_sums[c] += runs[k].depth_sum;
  }
  std::vector<int> slot_of(sizes.size(), -1);
  std::vector<std::vector<int>> clusters;
  for (std::size_t c = 0; c < sizes.size(); ++c) {
    if (!WithinSizeLimits(sizes[c], depth_sums[c], params)) continue;
    slot_of[c] = static_cast<int>(clusters.size());
    clusters.emplace_back().reserve(static_cast<std::size_t>(sizes[c]));
  }
  for (std::size_t k = 0; k < runs.size(); ++k) {
    const int s = slot_of[static_cast<std::size_t>(component[k])];
    if (s < 0) continue;
    auto& cluster = clusters[static_cast<std::size_t>(s)];
    for (int pixel = runs[k].first; pixel <= runs[k].last; ++pixel) cluster.push_back(pixel);
  }
  return clusters;
}

}  // namespace sati::perception::internal
