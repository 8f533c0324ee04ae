#include "organized_clustering.h"

#include <algorithm>
#include <cstddef>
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

std::vector<std::vector<int>> ClusterOrganized(const PointView& cloud,
                                               const std::vector<int>& indices,
                                               const SegmentParams& params) {
  const int width = static_cast<int>(cloud.width());
  const std::vector<int> row = ImageRows(indices, width);
  int c0 = std::numeric_limits<int>::max(), c1 = -1;
  for (std::size_t k = 0; k < indices.size(); ++k) {
    const int c = indices[k] - row[k] * width;
    c0 = std::min(c0, c), c1 = std::max(c1, c);
  }
  const int r0 = *std::min_element(row.begin(), row.end()), r1 = *std::max_element(row.begin(), row.end());
  const int cw = c1 - c0 + 1, ch = r1 - r0 + 1;
  /* crop pixel -> k, with a border row above and column left of the crop that stay -1, so
     that every candidate has a left and an upper slot. The slot image is kept between calls
     (the service segments one frame after another: no page faults for a fresh image) and
     all -1 outside a call: the guard clears the candidates' slots on every way out. */
  const std::size_t stride = static_cast<std::size_t>(cw) + 1;
  thread_local std::vector<int> slot;
  const std::size_t slots = stride * (static_cast<std::size_t>(ch) + 1);
  if (slot.size() < slots) slot.assign(slots, -1);
  std::vector<std::size_t> at(indices.size());  // k -> slot
  struct ClearSlots {
    std::vector<int>& slot;
    const std::vector<std::size_t>& at;
    ~ClearSlots() {
      for (std::size_t s : at) slot[s] = -1;
    }
  } clear{slot, at};
  for (std::size_t k = 0; k < indices.size(); ++k) {
    const int r = row[k];
    at[k] = static_cast<std::size_t>(r - r0 + 1) * stride + static_cast<std::size_t>(indices[k] - r * width - c0 + 1);
    slot[at[k]] = static_cast<int>(k);
  }
  const DepthScaledNear near{static_cast<float>(params.cluster_tolerance), params.cluster_depth_scaled};
  /* Union-find whose roots are each set's smallest k: a candidate takes its left neighbour's
     root, then merges with the one above. */
  std::vector<int> parent(indices.size());
  for (std::size_t k = 0; k < indices.size(); ++k) {
    int root = static_cast<int>(k);
    parent[k] = root;
    const std::size_t here = at[k];
    const Eigen::Vector3f p = cloud[static_cast<std::size_t>(indices[k])];
    const int left = slot[here - 1], up = slot[here - stride];
    if (left >= 0 && near(p, cloud[static_cast<std::size_t>(indices[k] - 1)])) parent[k] = root = Root(parent, left);
    if (up >= 0 && near(p, cloud[static_cast<std::size_t>(indices[k] - width)])) {
      const int other = Root(parent, up);
      if (other < root) parent[static_cast<std::size_t>(root)] = other, parent[k] = other;
      else if (other > root) parent[static_cast<std::size_t>(other)] = root;
    }
  }
  /* Components in the order of their first candidate, each with its points in input order;
     only those within the size limits get storage (a noisy band has thousands of specks). */
  std::vector<int> component(indices.size());
  std::vector<int> sizes;
  std::vector<double> depth_sums;
  for (std::size_t k = 0; k < indices.size(); ++k) {
    const auto root = static_cast<std::size_t>(Root(parent, static_cast<int>(k)));
    if (root == k) component[k] = static_cast<int>(sizes.size()), sizes.push_back(0), depth_sums.push_back(0.0);
    const auto c = static_cast<std::size_t>(component[root]);
    component[k] = static_cast<int>(c);
    ++sizes[c];
    depth_sums[c] += cloud.z(static_cast<std::size_t>(indices[k]));
  }
  std::vector<int> slot_of(sizes.size(), -1);
  std::vector<std::vector<int>> clusters;
  for (std::size_t c = 0; c < sizes.size(); ++c) {
    if (!WithinSizeLimits(sizes[c], depth_sums[c], params)) continue;
    slot_of[c] = static_cast<int>(clusters.size());
    clusters.emplace_back().reserve(static_cast<std::size_t>(sizes[c]));
  }
  for (std::size_t k = 0; k < indices.size(); ++k) {
    const int s = slot_of[static_cast<std::size_t>(component[k])];
    if (s >= 0) clusters[static_cast<std::size_t>(s)].push_back(indices[k]);
  }
  return clusters;
}

}  // namespace sati::perception::internal
