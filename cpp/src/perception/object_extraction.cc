#include "sati/perception/object_extraction.h"

#include "sati/perception/convex_outline.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <cstdint>
#include <stdexcept>
#include <tuple>

#if defined(__SSE2__)
#include <xmmintrin.h>
#endif
#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#define SATI_HAVE_AVX2_BAND 1
#endif


namespace sati::perception {
namespace {

#if defined(SATI_HAVE_AVX2_BAND)
/* HeightBand's loop for packed triples (the wire format's 12-byte stride) on a CPU with AVX2,
   eight points at a time: six 16-byte loads deinterleaved into x, y, z lanes by three
   shuffles each, then the same float operations in the same order as the scalar loop (no
   FMA), so the same points. Returns the number of points done (a multiple of 8). */
__attribute__((target("avx2"))) std::size_t HeightBandPacked8(const unsigned char* bytes, std::size_t size,
                                                             const Eigen::Vector3f& n, float d, float lo, float hi,
                                                             std::vector<int>& band) {
  const __m256 nx = _mm256_set1_ps(n.x()), ny = _mm256_set1_ps(n.y()), nz = _mm256_set1_ps(n.z());
  const __m256 dd = _mm256_set1_ps(d), vlo = _mm256_set1_ps(lo), vhi = _mm256_set1_ps(hi);
  std::size_t i = 0;
  for (; i + 8 <= size; i += 8) {
    const float* p = reinterpret_cast<const float*>(bytes + 12 * i);
    /* lanes 0-3 hold points 0-3, lanes 4-7 points 4-7 */
    const __m256 m03 = _mm256_insertf128_ps(_mm256_castps128_ps256(_mm_loadu_ps(p)), _mm_loadu_ps(p + 12), 1);
    const __m256 m14 = _mm256_insertf128_ps(_mm256_castps128_ps256(_mm_loadu_ps(p + 4)), _mm_loadu_ps(p + 16), 1);
    const __m256 m25 = _mm256_insertf128_ps(_mm256_castps128_ps256(_mm_loadu_ps(p + 8)), _mm_loadu_ps(p + 20), 1);
    const __m256 xy = _mm256_shuffle_ps(m14, m25, _MM_SHUFFLE(2, 1, 3, 2));
    const __m256 yz = _mm256_shuffle_ps(m03, m14, _MM_SHUFFLE(1, 0, 2, 1));
    const __m256 x = _mm256_shuffle_ps(m03, xy, _MM_SHUFFLE(2, 0, 3, 0));
    const __m256 y = _mm256_shuffle_ps(yz, xy, _MM_SHUFFLE(3, 1, 2, 0));
    const __m256 z = _mm256_shuffle_ps(yz, m25, _MM_SHUFFLE(3, 0, 3, 1));
    const __m256 h =
        _mm256_add_ps(_mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(nx, x), _mm256_mul_ps(ny, y)), _mm256_mul_ps(nz, z)), dd);
    int mask = _mm256_movemask_ps(_mm256_and_ps(_mm256_cmp_ps(h, vlo, _CMP_GE_OQ), _mm256_cmp_ps(h, vhi, _CMP_LE_OQ)));
    while (mask != 0) {
      const int bit = __builtin_ctz(static_cast<unsigned>(mask));
      band.push_back(static_cast<int>(i) + bit);
      mask &= mask - 1;
    }
  }
  return i;
}

bool CpuHasAvx2() {
  static const bool has = __builtin_cpu_supports("avx2");
  return has;
}
#endif

/* The indices of the points whose height above the table, n . p + d, lies in [lo, hi]; a
   non-finite coordinate gives a non-finite height, which fails both tests. With SSE2 four
   points at a time (four unaligned 16-byte loads transposed into x, y, z lanes; the same float
   operations in the same order as the scalar tail, so the same points), since this pass reads
   the whole VGA frame. The band is written into `band` (its storage reused across frames). */
void HeightBand(const PointView& cloud, const Table& table, double lo, double hi, std::vector<int>& band) {
  band.clear();
  const Eigen::Vector3f n = table.coefficients.head<3>().cast<float>();
  const float d = static_cast<float>(table.coefficients[3]);
  const float flo = static_cast<float>(lo), fhi = static_cast<float>(hi);
  const std::size_t size = cloud.size();
  std::size_t i = 0;
#if defined(SATI_HAVE_AVX2_BAND)
  if (cloud.stride_bytes() == 12 && CpuHasAvx2()) i = HeightBandPacked8(cloud.bytes(0), size, n, d, flo, fhi, band);
#endif
#if defined(__SSE2__)
  /* A 16-byte load at the last point reads 4 bytes past a packed buffer: it stays scalar. */
  const std::size_t simd_end = size == 0 ? 0 : size - 1;
  const __m128 nx = _mm_set1_ps(n.x()), ny = _mm_set1_ps(n.y()), nz = _mm_set1_ps(n.z()), dd = _mm_set1_ps(d);
  const __m128 vlo = _mm_set1_ps(flo), vhi = _mm_set1_ps(fhi);
  const std::size_t stride = cloud.stride_bytes();
  for (; i + 4 <= simd_end; i += 4) {
    const unsigned char* b = cloud.bytes(i);
    __m128 x = _mm_loadu_ps(reinterpret_cast<const float*>(b));
    __m128 y = _mm_loadu_ps(reinterpret_cast<const float*>(b + stride));
    __m128 z = _mm_loadu_ps(reinterpret_cast<const float*>(b + 2 * stride));
    __m128 w = _mm_loadu_ps(reinterpret_cast<const float*>(b + 3 * stride));
    _MM_TRANSPOSE4_PS(x, y, z, w);
    const __m128 h = _mm_add_ps(_mm_add_ps(_mm_add_ps(_mm_mul_ps(nx, x), _mm_mul_ps(ny, y)), _mm_mul_ps(nz, z)), dd);
    int mask = _mm_movemask_ps(_mm_and_ps(_mm_cmpge_ps(h, vlo), _mm_cmple_ps(h, vhi)));
    while (mask != 0) {
      const int bit = __builtin_ctz(static_cast<unsigned>(mask));
      band.push_back(static_cast<int>(i) + bit);
      mask &= mask - 1;
    }
  }
#endif
  for (; i < size; ++i) {
    const Eigen::Vector3f p = cloud[i];
    const float h = n.x() * p.x() + n.y() * p.y() + n.z() * p.z() + d;  // NaN fails both tests
    if (h >= flo && h <= fhi) band.push_back(static_cast<int>(i));
  }
}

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

int Root(std::vector<int>& parent, int i) {
  while (parent[static_cast<std::size_t>(i)] != i) {
    parent[static_cast<std::size_t>(i)] = parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(i)])];
    i = parent[static_cast<std::size_t>(i)];
  }
  return i;
}

/* The smallest object at mean depth z: min_cluster_size at up to 1 m, and min_cluster_size /
   z^2 beyond with cluster_depth_scaled (an object's pixel count falls as 1 / z^2, as its
   points' spacing grows as z: the same rule as the tolerance's). */
double MinPointsAt(double z, const SegmentParams& params) {
  const double scale = params.cluster_depth_scaled && z > 1.0 ? z * z : 1.0;
  return params.min_cluster_size / scale;
}

void SortClusters(std::vector<std::vector<int>>& clusters) {
  for (auto& c : clusters)
    if (!std::is_sorted(c.begin(), c.end())) std::sort(c.begin(), c.end());  // kd-tree clusters come sorted
  std::sort(clusters.begin(), clusters.end(), [](const auto& a, const auto& b) {
    if (a.size() != b.size()) return a.size() > b.size();
    return a.front() < b.front();
  });
}

/* Organized connected components of the candidate pixels: two candidates that are image
   neighbours (left, above) and DepthScaledNear are one object (the graph
   pcl::OrganizedConnectedComponentSegmentation builds with that comparator on an image where
   every other pixel is NaN). Union-find over the candidates, with a slot image over their
   bounding box only: no copy of the cloud, no pass over the other pixels. */
/* Each pixel index's image row (width pixels a row): walked along for sorted indices (the
   band's, and ClusterObjects' clusters), which saves a division per index; divided otherwise. */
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
    const int n = sizes[c];
    if (n > params.max_cluster_size || n < 3) continue;
    if (n < params.min_cluster_size && n < MinPointsAt(depth_sums[c] / n, params)) continue;
    slot_of[c] = static_cast<int>(clusters.size());
    clusters.emplace_back().reserve(static_cast<std::size_t>(n));
  }
  for (std::size_t k = 0; k < indices.size(); ++k) {
    const int s = slot_of[static_cast<std::size_t>(component[k])];
    if (s >= 0) clusters[static_cast<std::size_t>(s)].push_back(indices[k]);
  }
  return clusters;
}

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

/* Euclidean clustering (pcl::EuclideanClusterExtraction's rule: join points within the
   tolerance) over voxel centroids instead of every point (Voxelize, JoinVoxels). The voxels
   are tolerance / sqrt(3) wide, so the points of one voxel lie within the tolerance of each
   other and belong together anyway; two voxels join when their centroids are within the
   tolerance. Size limits count the original points. */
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
    if (sizes[c] >= 3 && sizes[c] >= MinPointsAt(depth_sum[c] / sizes[c], params) &&
        sizes[c] <= params.max_cluster_size)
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

}  // namespace

std::vector<int> ExtractBandPoints(const PointView& cloud, const Table& table, const SegmentParams& params) {
  std::vector<int> band;
  ExtractBandPoints(cloud, table, params, band);
  return band;
}

void ExtractBandPoints(const PointView& cloud, const Table& table, const SegmentParams& params,
                       std::vector<int>& band) {
  HeightBand(cloud, table, params.object_min_height, params.object_max_height, band);
}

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
    const std::vector<int> rows = ImageRows(cluster, width);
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
                                               ? ClusterOrganized(cloud, indices, params)
                                               : ClusterKdTree(cloud, indices, params);
  SortClusters(clusters);
  return clusters;
}

}  // namespace sati::perception
