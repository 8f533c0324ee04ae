#include "sati/perception/plane_regions.h"

#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif
#include <pcl/common/centroid.h>
#include <pcl/common/eigen.h>

namespace sati::perception {
namespace {

constexpr unsigned kInvalid = std::numeric_limits<unsigned>::max();
/* PCL's refinement comparator keeps its own defaults (OrganizedMultiPlaneSegmentation sets
   only the first comparator): 0.02 m to the region's plane, not scaled with depth. */
constexpr float kRefineDistance = 0.02f;

/* pcl::PlaneCoefficientComparator: neighbours whose plane offsets differ by less than the
   threshold (scaled by the first point's z^2) and whose normals are within the angle. */
struct CoefficientTest {
  const pcl::PointCloud<pcl::PointXYZ>& cloud;
  const pcl::PointCloud<pcl::Normal>& normals;
  const std::vector<float>& plane_d;
  float distance, cos_angle;
  bool operator()(std::size_t a, std::size_t b) const {
    const float z = cloud.points[a].z;
    const float threshold = distance * (z * z);
    return std::fabs(plane_d[a] - plane_d[b]) < threshold &&
           normals.points[a].getNormalVector3fMap().dot(normals.points[b].getNormalVector3fMap()) > cos_angle;
  }
};

unsigned FindRoot(const std::vector<unsigned>& runs, unsigned id) {
  while (runs[id] != id) id = runs[id];
  return id;
}

/* pcl::OrganizedConnectedComponentSegmentation::segment: labels (kInvalid for a missing
   point), numbered by their smallest run, and the number of labels. */
unsigned ConnectedComponents(const pcl::PointCloud<pcl::PointXYZ>& cloud, const CoefficientTest& same,
                             std::vector<unsigned>& labels) {
  const std::size_t w = cloud.width, h = cloud.height;
  labels.assign(cloud.size(), kInvalid);
  thread_local std::vector<unsigned> runs;
  runs.clear();
  auto fresh = [&](std::size_t i) {
    labels[i] = static_cast<unsigned>(runs.size());
    runs.push_back(labels[i]);
  };
  if (std::isfinite(cloud.points[0].x)) fresh(0);
  for (std::size_t c = 1; c < w; ++c) {
    if (!std::isfinite(cloud.points[c].x)) continue;
    if (same(c, c - 1)) labels[c] = labels[c - 1];
    else fresh(c);
  }
  for (std::size_t r = 1; r < h; ++r) {
    const std::size_t row = r * w, prev = row - w;
    if (std::isfinite(cloud.points[row].x)) {
      if (same(row, prev)) labels[row] = labels[prev];
      else fresh(row);
    }
    for (std::size_t c = 1; c < w; ++c) {
      const std::size_t i = row + c, up = prev + c;
      if (!std::isfinite(cloud.points[i].x)) continue;
      if (same(i, i - 1)) labels[i] = labels[i - 1];
      if (same(i, up)) {
        if (labels[i] == kInvalid) {
          labels[i] = labels[up];
        } else if (labels[up] != kInvalid) {
          const unsigned a = FindRoot(runs, labels[i]), b = FindRoot(runs, labels[up]);
          if (a < b) runs[b] = a;
          else runs[a] = b;
        }
      }
      if (labels[i] == kInvalid) fresh(i);
    }
  }
  thread_local std::vector<unsigned> map;
  map.assign(runs.size(), 0);
  unsigned count = 0;
  for (std::size_t k = 0; k < runs.size(); ++k) map[k] = runs[k] == k ? count++ : map[FindRoot(runs, static_cast<unsigned>(k))];
  for (unsigned& l : labels)
    if (l != kInvalid) l = map[l];
  return count;
}

/* pcl::PlaneRefinementComparator: from a region's pixel to a neighbour outside every region,
   the neighbour within kRefineDistance of the region's plane. */
bool Grows(const pcl::PointCloud<pcl::PointXYZ>& cloud, const std::vector<unsigned>& labels,
           const std::vector<int>& label_to_region, const std::vector<PlaneRegion>& regions, std::size_t from,
           std::size_t to) {
  const int region = label_to_region[labels[from]];
  if (region < 0 || label_to_region[labels[to]] >= 0) return false;
  const Eigen::Vector4f& m = regions[static_cast<std::size_t>(region)].coefficients;
  const pcl::PointXYZ& p = cloud.points[to];
  const double distance = std::fabs(m[0] * p.x + m[1] * p.y + m[2] * p.z + m[3]);
  return distance < kRefineDistance;
}

/* pcl::OrganizedMultiPlaneSegmentation::refine: a sweep right and down, then one left and up
   (its left neighbour of a row's first pixel is the previous row's last, as in PCL), each
   grown pixel taking the region's label at once. */
void Refine(const pcl::PointCloud<pcl::PointXYZ>& cloud, std::vector<unsigned>& labels,
            std::vector<int>& label_to_region, std::vector<PlaneRegion>& regions) {
  const std::size_t w = cloud.width, h = cloud.height, n = labels.size();
  auto visit = [&](std::size_t from, std::size_t to) {
    if (!Grows(cloud, labels, label_to_region, regions, from, to)) return;
    labels[to] = labels[from];
    regions[static_cast<std::size_t>(label_to_region[labels[from]])].inliers.push_back(static_cast<int>(to));
  };
  /* A pixel that is missing or in a region before the sweeps stays so (growing only adds
     pixels to regions): a pixel whose two targets are both settled grows nothing and is
     passed over, sixteen at a time where whole stretches are (most of a table's pixels). */
  thread_local std::vector<std::uint8_t> settled;
  settled.resize(n);
  for (std::size_t i = 0; i < n; ++i)
    settled[i] = labels[i] == kInvalid || label_to_region[labels[i]] >= 0 ? 0xFF : 0;
  const std::uint8_t* const done = settled.data();
  /* Whether pixels [i, i + 16) all have both targets (i + a, i + b) settled. */
  auto all_settled = [done](std::size_t i, std::ptrdiff_t a, std::ptrdiff_t b) {
#if defined(__SSE2__)
    const __m128i x = _mm_loadu_si128(reinterpret_cast<const __m128i*>(done + i + a));
    const __m128i y = _mm_loadu_si128(reinterpret_cast<const __m128i*>(done + i + b));
    return _mm_movemask_epi8(_mm_and_si128(x, y)) == 0xFFFF;
#else
    for (int k = 0; k < 16; ++k)
      if (!(done[i + a + k] & done[i + b + k])) return false;
    return true;
#endif
  };
  for (std::size_t r = 0; r + 1 < h; ++r)
    for (std::size_t c = 0; c + 1 < w; ++c) {
      const std::size_t i = r * w + c;
      if (c + 16 < w && all_settled(i, 1, static_cast<std::ptrdiff_t>(w))) {
        c += 15;
        continue;
      }
      if (labels[i] == kInvalid || labels[i + 1] == kInvalid) continue;
      visit(i, i + 1);
      if (labels[i + w] == kInvalid) continue;
      visit(i, i + w);
    }
  for (std::size_t r = h - 1; r >= 1; --r)
    for (std::size_t c = w; c-- > 0;) {
      const std::size_t i = r * w + c;
      if (c >= 15 && all_settled(i - 15, -1, -static_cast<std::ptrdiff_t>(w))) {  // pixels i - 15 .. i
        c -= 15;
        continue;
      }
      if (labels[i] == kInvalid || labels[i - 1] == kInvalid) continue;
      visit(i, i - 1);
      if (labels[i - w] == kInvalid) continue;
      visit(i, i - w);
    }
}

}  // namespace

std::vector<PlaneRegion> SegmentPlaneRegions(const pcl::PointCloud<pcl::PointXYZ>& cloud,
                                             const pcl::PointCloud<pcl::Normal>& normals,
                                             const PlaneRegionParams& params) {
  if (!cloud.isOrganized() || cloud.width < 2 || cloud.height < 2)
    throw std::invalid_argument("SegmentPlaneRegions needs an organized cloud of at least 2x2 points");
  if (normals.size() != cloud.size()) throw std::invalid_argument("SegmentPlaneRegions needs one normal per point");
  thread_local std::vector<float> plane_d;
  plane_d.resize(cloud.size());
  for (std::size_t i = 0; i < cloud.size(); ++i)
    plane_d[i] = cloud.points[i].getVector3fMap().dot(normals.points[i].getNormalVector3fMap());
  const CoefficientTest same{cloud, normals, plane_d, static_cast<float>(params.distance_threshold),
                             std::cos(static_cast<float>(params.angular_threshold))};
  thread_local std::vector<unsigned> labels;
  const unsigned count = ConnectedComponents(cloud, same, labels);

  /* Each label's pixels, ascending, for the labels large enough to be a region, counted and
     then filled by runs of one label (a region's pixels come in long runs): one memory update
     per run instead of a chain of increments of one counter, and a cursor per label instead
     of a push_back per pixel (which kept the vector's end in memory). */
  auto for_each_run = [](auto&& visit) {  // visit(label, first, end) for every valid run (labels is thread_local)
    for (std::size_t i = 0, n = labels.size(); i < n;) {
      const unsigned l = labels[i];
      std::size_t j = i + 1;
      while (j < n && labels[j] == l) ++j;
      if (l != kInvalid) visit(l, i, j);
      i = j;
    }
  };
  std::vector<unsigned> sizes(count, 0);
  for_each_run([&sizes](unsigned l, std::size_t i, std::size_t j) { sizes[l] += static_cast<unsigned>(j - i); });
  std::vector<int> label_to_region(count, -1);
  std::vector<std::vector<int>> members(count);
  std::vector<int*> next(count, nullptr);
  for (unsigned l = 0; l < count; ++l)
    if (sizes[l] > params.min_inliers) members[l].resize(sizes[l]), next[l] = members[l].data();
  for_each_run([&next](unsigned l, std::size_t i, std::size_t j) {
    if (int*& out = next[l]; out != nullptr)
      for (; i < j; ++i) *out++ = static_cast<int>(i);
  });

  std::vector<PlaneRegion> regions;
  /* As in PCL, the viewpoint that orients the normals is not reset per region: it is minus the
     sum of the centroids (w = 1 each) of the components fitted so far, this one included. */
  Eigen::Vector4f vp = Eigen::Vector4f::Zero();
  for (unsigned l = 0; l < count; ++l) {
    if (sizes[l] <= params.min_inliers) continue;
    Eigen::Matrix3f cov;
    Eigen::Vector4f centroid;
    pcl::computeMeanAndCovarianceMatrix(cloud, members[l], cov, centroid);
    float eigen_value;
    Eigen::Vector3f eigen_vector;
    pcl::eigen33(cov, eigen_value, eigen_vector);
    Eigen::Vector4f plane(eigen_vector[0], eigen_vector[1], eigen_vector[2], 0.0f);
    plane[3] = -1.0f * plane.dot(centroid);
    vp -= centroid;
    if (vp.dot(plane) < 0) {
      plane *= -1.0f;
      plane[3] = 0.0f;
      plane[3] = -1.0f * plane.dot(centroid);
    }
    const float trace = cov.coeff(0) + cov.coeff(4) + cov.coeff(8);
    const float curvature = trace != 0 ? std::abs(eigen_value / trace) : 0.0f;
    if (!(curvature < params.maximum_curvature)) continue;
    label_to_region[l] = static_cast<int>(regions.size());
    regions.push_back({plane, centroid.head<3>(), std::move(members[l])});
  }
  Refine(cloud, labels, label_to_region, regions);
  return regions;
}

}  // namespace sati::perception
