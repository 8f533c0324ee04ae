#include "voxel_clustering.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <tuple>

#if defined(__SSE2__)
#include <xmmintrin.h>
#endif

#include "cluster_rules.h"

namespace sati::perception::internal {
namespace {

/* floor(v) as an int, for |v| < 2^31 (one conversion and a compare; plain SSE2 has no
   rounding instruction). */
inline int FloorToInt(float v) {
  const int i = static_cast<int>(v);  // truncates towards zero
  return i - (static_cast<float>(i) > v);
}

/* floor(v / 2) for any int (a coarse cell is 2 x 2 x 2 voxels). */
inline int FloorHalf(int v) { return v >= 0 ? v / 2 : -((1 - v) / 2); }

/* Number of bits to hold every value in [0, v]. */
int BitsFor(std::uint64_t v) {
  int bits = 0;
  while (v >> bits) ++bits;
  return bits;
}

/* Stable LSD radix sort of values by their bits [lo, hi), 11 bits a pass (a 2048-bucket
   histogram stays in L1); scratch is working storage. */
void RadixSortBits(std::vector<std::uint64_t>& values, std::vector<std::uint64_t>& scratch, int lo, int hi) {
  constexpr int kDigit = 11;
  std::vector<std::uint32_t> count(std::size_t{1} << kDigit);
  scratch.resize(values.size());
  for (int shift = lo; shift < hi; shift += kDigit) {
    const std::uint64_t mask = (std::uint64_t{1} << std::min(kDigit, hi - shift)) - 1;
    std::fill(count.begin(), count.end(), 0u);
    for (std::uint64_t v : values) ++count[(v >> shift) & mask];
    std::uint32_t sum = 0;
    for (auto& c : count) {
      const std::uint32_t n = c;
      c = sum, sum += n;
    }
    for (std::uint64_t v : values) scratch[count[(v >> shift) & mask]++] = v;
    values.swap(scratch);
  }
}

/* Working storage of ClusterKdTree, kept between calls (the service segments one frame after
   another: no allocation and no page faults per frame). A run is a stretch of consecutive
   points of indices in one voxel (a sensor's scan order makes them ~2 points long). */
struct VoxelScratch {
  std::vector<Eigen::Vector3i> run_cell;  // per run: its voxel's cell
  std::vector<int> run_start;             // per run: its first point (+ one past the last)
  std::vector<std::uint64_t> order;       // (voxel key << run bits) | run, sorted by key
  std::vector<std::uint64_t> spare;       // radix sort's second buffer
  std::vector<int> voxel_of;              // per run: its voxel
  std::vector<Eigen::Vector3f> sum;       // per voxel, in key order
  std::vector<int> count;                 // per voxel
  std::vector<float> cx, cy, cz;          // per voxel: centroid, padded by 3 for 4-wide loads
  std::vector<int> parent;                // union-find over the voxels
  std::vector<Eigen::Vector3i> coarse;    // per coarse cell, in lexicographic order
  std::vector<int> start;                 // per coarse cell: its first voxel (+ one past the end)
};

/* The runs of indices (s.run_cell, s.run_start) and the bounding box of their cells. */
void FindRuns(const PointView& cloud, const std::vector<int>& indices, float inv_leaf, VoxelScratch& s,
              Eigen::Vector3i& lo, Eigen::Vector3i& hi) {
  const std::size_t n = indices.size();
  s.run_cell.resize(n), s.run_start.resize(n + 1);  // at most one run per point; trimmed below
  lo = Eigen::Vector3i::Constant(std::numeric_limits<int>::max()), hi = -lo;
  std::size_t runs = 0;
  Eigen::Vector3i last = lo;  // no cell: FloorToInt(v) < INT_MAX for |v| < 2^31
  for (std::size_t k = 0; k < n; ++k) {
    const Eigen::Vector3f p = cloud[static_cast<std::size_t>(indices[k])];
    const Eigen::Vector3i c(FloorToInt(p.x() * inv_leaf), FloorToInt(p.y() * inv_leaf), FloorToInt(p.z() * inv_leaf));
    if (c != last) {
      s.run_cell[runs] = c, s.run_start[runs] = static_cast<int>(k), ++runs;
      lo = lo.cwiseMin(c), hi = hi.cwiseMax(c), last = c;
    }
  }
  s.run_cell.resize(runs), s.run_start.resize(runs + 1);
  s.run_start[runs] = static_cast<int>(n);
}

/* The runs in lexicographic order of their voxel's coarse cell (2 x 2 x 2 voxels), then of
   the voxel's octant in it, then of the run (s.order's low bits): one stable radix sort of
   packed keys (a hash table's random accesses were most of the clustering time of a
   flattened VGA floor), or std::sort when the keys do not fit in 64 bits; returns the mask of
   the run bits. */
std::uint64_t SortRuns(const Eigen::Vector3i& lo, const Eigen::Vector3i& hi, VoxelScratch& s) {
  const std::size_t runs = s.run_cell.size();
  const Eigen::Vector3i base = lo.unaryExpr([](int v) { return FloorHalf(v); });
  int bits[3];
  for (int a = 0; a < 3; ++a)
    bits[a] = BitsFor(static_cast<std::uint64_t>(static_cast<std::int64_t>(FloorHalf(hi[a])) - base[a]));
  const int run_bits = BitsFor(runs - 1), key_bits = bits[0] + bits[1] + bits[2] + 3;
  s.order.resize(runs);
  if (run_bits + key_bits > 64) {
    /* A band kilometres wide: the same order by comparisons. */
    auto tuple = [&s](std::uint64_t r) {
      const Eigen::Vector3i& c = s.run_cell[r];
      return std::make_tuple(FloorHalf(c.x()), FloorHalf(c.y()), FloorHalf(c.z()), c.x() & 1, c.y() & 1, c.z() & 1, r);
    };
    for (std::size_t r = 0; r < runs; ++r) s.order[r] = r;
    std::sort(s.order.begin(), s.order.end(), [&](std::uint64_t a, std::uint64_t b) { return tuple(a) < tuple(b); });
    return ~std::uint64_t{0};
  }
  for (std::size_t r = 0; r < runs; ++r) {
    const Eigen::Vector3i& c = s.run_cell[r];
    std::uint64_t key = 0;
    for (int a = 0; a < 3; ++a) key = key << bits[a] | static_cast<std::uint64_t>(FloorHalf(c[a]) - base[a]);
    key = key << 3 | static_cast<std::uint64_t>((c.x() & 1) << 2 | (c.y() & 1) << 1 | (c.z() & 1));
    s.order[r] = key << run_bits | r;
  }
  RadixSortBits(s.order, s.spare, run_bits, run_bits + key_bits);
  return (std::uint64_t{1} << run_bits) - 1;
}

/* The voxels (cells tolerance / sqrt(3) wide) of the points of indices: s.voxel_of per run,
   the voxels in SortRuns' order with their point sums (added in the order of indices) and
   counts, and the coarse cells with the run of their voxels (s.coarse, s.start). */
void Voxelize(const PointView& cloud, const std::vector<int>& indices, float inv_leaf, VoxelScratch& s) {
  Eigen::Vector3i lo, hi;
  FindRuns(cloud, indices, inv_leaf, s, lo, hi);
  const std::uint64_t run_mask = SortRuns(lo, hi, s);
  const std::size_t runs = s.run_cell.size();
  /* At most one voxel and one coarse cell per run: sized once, trimmed below (indexed writes,
     no push_back per voxel). */
  s.voxel_of.resize(runs), s.count.resize(runs), s.coarse.resize(runs), s.start.resize(runs + 1);
  std::size_t voxels = 0, cells = 0;
  const Eigen::Vector3i none = Eigen::Vector3i::Constant(std::numeric_limits<int>::min());
  Eigen::Vector3i voxel = none;
  for (std::uint64_t entry : s.order) {
    const auto r = static_cast<std::size_t>(entry & run_mask);
    const Eigen::Vector3i& c = s.run_cell[r];
    if (c != voxel) {
      const Eigen::Vector3i cc = c.unaryExpr([](int v) { return FloorHalf(v); });
      if (cells == 0 || cc != s.coarse[cells - 1]) s.coarse[cells] = cc, s.start[cells] = static_cast<int>(voxels), ++cells;
      s.count[voxels++] = 0;
      voxel = c;
    }
    s.count[voxels - 1] += s.run_start[r + 1] - s.run_start[r];
    s.voxel_of[r] = static_cast<int>(voxels) - 1;
  }
  s.count.resize(voxels), s.coarse.resize(cells), s.start.resize(cells + 1);
  s.start[cells] = static_cast<int>(voxels);
  s.sum.assign(s.count.size(), Eigen::Vector3f::Zero());
  for (std::size_t r = 0; r + 1 < s.run_start.size(); ++r) {
    Eigen::Vector3f& sum = s.sum[static_cast<std::size_t>(s.voxel_of[r])];
    for (int k = s.run_start[r]; k < s.run_start[r + 1]; ++k) sum += cloud[static_cast<std::size_t>(indices[static_cast<std::size_t>(k)])];
  }
}

/* The voxels b in [b0, b1) whose centroid is within the tolerance of a's, as bits of a mask per
   4 (the same float operations as Eigen's squaredNorm: x^2 + (y^2 + z^2)), passed to visit. */
template <typename Visit>
void ForNear(const VoxelScratch& s, int a, int b0, int b1, float tol2, Visit&& visit) {
#if defined(__SSE2__)
  const __m128 ax = _mm_set1_ps(s.cx[static_cast<std::size_t>(a)]), ay = _mm_set1_ps(s.cy[static_cast<std::size_t>(a)]);
  const __m128 az = _mm_set1_ps(s.cz[static_cast<std::size_t>(a)]), t = _mm_set1_ps(tol2);
  for (int b = b0; b < b1; b += 4) {
    const __m128 dx = _mm_sub_ps(ax, _mm_loadu_ps(s.cx.data() + b));
    const __m128 dy = _mm_sub_ps(ay, _mm_loadu_ps(s.cy.data() + b));
    const __m128 dz = _mm_sub_ps(az, _mm_loadu_ps(s.cz.data() + b));
    const __m128 d2 = _mm_add_ps(_mm_mul_ps(dx, dx), _mm_add_ps(_mm_mul_ps(dy, dy), _mm_mul_ps(dz, dz)));
    int mask = _mm_movemask_ps(_mm_cmple_ps(d2, t));
    if (b1 - b < 4) mask &= (1 << (b1 - b)) - 1;
    while (mask != 0) {
      visit(b + __builtin_ctz(static_cast<unsigned>(mask)));
      mask &= mask - 1;
    }
  }
#else
  const auto i = static_cast<std::size_t>(a);
  for (int b = b0; b < b1; ++b) {
    const auto j = static_cast<std::size_t>(b);
    const float dx = s.cx[i] - s.cx[j], dy = s.cy[i] - s.cy[j], dz = s.cz[i] - s.cz[j];
    if (dx * dx + (dy * dy + dz * dz) <= tol2) visit(b);
  }
#endif
}

/* Joins the voxels whose centroids are within the tolerance (union-find in s.parent, roots
   the smallest voxel). Such centroids lie in the same or adjacent coarse cells (1.15
   tolerances wide): each coarse cell is compared with itself and the 13 neighbours after it
   in lexicographic order, which lie in 5 columns (x + dx, y + dy, z - 1 .. z + 1) whose cells
   are consecutive in the sorted list; a cursor per column walks it once. */
void JoinVoxels(float tol2, VoxelScratch& s) {
  const std::size_t voxels = s.count.size();
  s.parent.resize(voxels);
  for (std::size_t i = 0; i < voxels; ++i) s.parent[i] = static_cast<int>(i);
  auto before = [](const Eigen::Vector3i& a, const Eigen::Vector3i& b) {  // lexicographic a < b
    return a.x() != b.x() ? a.x() < b.x() : a.y() != b.y() ? a.y() < b.y() : a.z() < b.z();
  };
  constexpr int kColumns[5][3] = {{0, 0, 1}, {0, 1, -1}, {1, -1, -1}, {1, 0, -1}, {1, 1, -1}};  // dx, dy, first dz
  std::size_t cursor[5] = {0, 0, 0, 0, 0};
  const std::size_t cells = s.coarse.size();
  std::pair<int, int> ranges[6];  // the cell's own voxels after a, then each column's
  for (std::size_t c = 0; c < cells; ++c) {
    const Eigen::Vector3i& here = s.coarse[c];
    int n_ranges = 1;
    for (int j = 0; j < 5; ++j) {
      const Eigen::Vector3i first = here + Eigen::Vector3i(kColumns[j][0], kColumns[j][1], kColumns[j][2]);
      std::size_t& q = cursor[j];
      while (q < cells && before(s.coarse[q], first)) ++q;
      std::size_t o = q;
      while (o < cells && s.coarse[o].x() == first.x() && s.coarse[o].y() == first.y() && s.coarse[o].z() <= here.z() + 1)
        ++o;
      if (o > q) ranges[n_ranges++] = {s.start[q], s.start[o]};
    }
    const int end = s.start[c + 1];
    for (int a = s.start[c]; a < end; ++a) {
      /* a's root, kept current: a neighbour hanging off it directly is already joined. */
      int ra = Root(s.parent, a);
      ranges[0] = {a + 1, end};
      for (int i = 0; i < n_ranges; ++i)
        ForNear(s, a, ranges[i].first, ranges[i].second, tol2, [&](int b) {
          if (s.parent[static_cast<std::size_t>(b)] == ra) return;
          const int rb = Root(s.parent, b);
          if (rb < ra) s.parent[static_cast<std::size_t>(ra)] = rb, ra = rb;
          else if (rb > ra) s.parent[static_cast<std::size_t>(rb)] = ra;
        });
    }
  }
}

}  // namespace

std::vector<std::vector<int>> ClusterKdTree(const PointView& cloud,
                                            const std::vector<int>& indices, const SegmentParams& params) {
  thread_local VoxelScratch s;
  Voxelize(cloud, indices, static_cast<float>(std::sqrt(3.0) / params.cluster_tolerance), s);
  const std::size_t voxels = s.count.size();
  s.cx.resize(voxels + 3), s.cy.resize(voxels + 3), s.cz.resize(voxels + 3);
  for (std::size_t i = 0; i < voxels; ++i) {
    const Eigen::Vector3f centroid = s.sum[i] / static_cast<float>(s.count[i]);
    s.cx[i] = centroid.x(), s.cy[i] = centroid.y(), s.cz[i] = centroid.z();
  }
  JoinVoxels(static_cast<float>(params.cluster_tolerance * params.cluster_tolerance), s);
  /* Points per root voxel, then each cluster's points in the order of indices. */
  std::vector<int> cluster_of(voxels, -1), sizes;
  std::vector<double> depth_sum;
  for (std::size_t i = 0; i < voxels; ++i) {
    const auto root = static_cast<std::size_t>(Root(s.parent, static_cast<int>(i)));
    if (cluster_of[root] < 0)
      cluster_of[root] = static_cast<int>(sizes.size()), sizes.push_back(0), depth_sum.push_back(0.0);
    sizes[static_cast<std::size_t>(cluster_of[root])] += s.count[i];
    depth_sum[static_cast<std::size_t>(cluster_of[root])] += s.sum[i].z();
  }
  std::vector<std::vector<int>> points_of(sizes.size());
  for (std::size_t c = 0; c < sizes.size(); ++c)
    if (WithinSizeLimits(sizes[c], depth_sum[c], params))
      points_of[c].reserve(static_cast<std::size_t>(sizes[c]));
  /* Each voxel's kept cluster (-1: dropped by size), then one look-up per run. */
  std::vector<int> kept_of(voxels);
  for (std::size_t i = 0; i < voxels; ++i) {
    const int c = cluster_of[static_cast<std::size_t>(Root(s.parent, static_cast<int>(i)))];
    kept_of[i] = points_of[static_cast<std::size_t>(c)].capacity() > 0 ? c : -1;
  }
  for (std::size_t r = 0; r + 1 < s.run_start.size(); ++r) {
    const int c = kept_of[static_cast<std::size_t>(s.voxel_of[r])];
    if (c >= 0)
      points_of[static_cast<std::size_t>(c)].insert(points_of[static_cast<std::size_t>(c)].end(),
                                                    indices.begin() + s.run_start[r], indices.begin() + s.run_start[r + 1]);
  }
  std::vector<std::vector<int>> clusters;
  for (auto& m : points_of)
    if (!m.empty()) clusters.push_back(std::move(m));
  return clusters;
}

}  // namespace sati::perception::internal
