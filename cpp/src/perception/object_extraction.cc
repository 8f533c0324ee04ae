#include "sati/perception/object_extraction.h"

#include "sati/perception/convex_outline.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <cstdint>
#include <stdexcept>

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

/* One voxel of ClusterKdTree's reduction: its cell, the sum and the number of its points. */
struct Voxel {
  Eigen::Vector3i cell;
  Eigen::Vector3f sum = Eigen::Vector3f::Zero();
  int count = 0;
};

/* floor(v) as an int, for |v| < 2^31 (one conversion and a compare; plain SSE2 has no
   rounding instruction). */
inline int FloorToInt(float v) {
  const int i = static_cast<int>(v);  // truncates towards zero
  return i - (static_cast<float>(i) > v);
}

/* Packs voxel coordinates (21 bits each, wrapping) into one hash key. */
std::uint64_t CellKey(const Eigen::Vector3i& c) {
  const auto bits = [](int v) { return static_cast<std::uint64_t>(static_cast<std::int64_t>(v) & 0x1FFFFF); };
  return bits(c.x()) << 42 | bits(c.y()) << 21 | bits(c.z());
}

/* Cell key -> dense slot, open addressing with linear probing (std::unordered_map allocates a
   node per cell and was most of the clustering time of a flattened VGA floor). The table grows
   at half load, so it can start small and stay in cache (a floor's band has ~5 points per
   voxel). */
class CellSlots {
 public:
  explicit CellSlots(std::size_t expected) { Reset(std::max<std::size_t>(16, expected)); }
  /* The slot of key, inserted as next_slot (and fresh = true) when absent. Keys must be
     < 2^63 (CellKey uses 63 bits). */
  int FindOrInsert(std::uint64_t key, int next_slot, bool& fresh) {
    for (std::size_t i = Hash(key);; i = (i + 1) & mask_) {
      if (keys_[i] == key) return fresh = false, slots_[i];
      if (keys_[i] == kEmpty) {
        keys_[i] = key, slots_[i] = next_slot, fresh = true;
        if (2 * ++size_ > keys_.size()) Grow();
        return next_slot;
      }
    }
  }
  /* The slot of key, or -1. */
  int Find(std::uint64_t key) const {
    for (std::size_t i = Hash(key);; i = (i + 1) & mask_) {
      if (keys_[i] == key) return slots_[i];
      if (keys_[i] == kEmpty) return -1;
    }
  }

 private:
  static constexpr std::uint64_t kEmpty = ~std::uint64_t{0};
  std::size_t Hash(std::uint64_t key) const {
    return static_cast<std::size_t>((key * 0x9E3779B97F4A7C15ull) >> 20) & mask_;
  }
  void Reset(std::size_t expected) {
    std::size_t capacity = 16;
    while (capacity < 2 * expected) capacity *= 2;
    keys_.assign(capacity, kEmpty);
    slots_.assign(capacity, -1);
    mask_ = capacity - 1;
    size_ = 0;
  }
  void Grow() {
    const std::vector<std::uint64_t> keys = std::move(keys_);
    const std::vector<int> slots = std::move(slots_);
    Reset(keys.size());
    for (std::size_t i = 0; i < keys.size(); ++i) {
      if (keys[i] == kEmpty) continue;
      std::size_t j = Hash(keys[i]);
      while (keys_[j] != kEmpty) j = (j + 1) & mask_;
      keys_[j] = keys[i], slots_[j] = slots[i], ++size_;
    }
  }
  std::vector<std::uint64_t> keys_;
  std::vector<int> slots_;
  std::size_t mask_ = 0;
  std::size_t size_ = 0;
};

/* Euclidean clustering (pcl::EuclideanClusterExtraction's rule: join points within the
   tolerance) over voxel centroids instead of every point, on a hash grid instead of a
   kd-tree. The voxels are tolerance / sqrt(3) wide, so the points of one voxel lie within
   the tolerance of each other and belong together anyway; two voxels join when their
   centroids are within the tolerance, which puts them in the same or adjacent cells of a
   coarse grid 2 / sqrt(3) = 1.15 tolerances wide: each coarse cell is compared with itself
   and the 13 neighbours after it, and union-find merges.
   Size limits count the original points. */
std::vector<std::vector<int>> ClusterKdTree(const PointView& cloud,
                                            const std::vector<int>& indices, const SegmentParams& params) {
  const float inv_leaf = static_cast<float>(std::sqrt(3.0) / params.cluster_tolerance);
  CellSlots slot(indices.size() / 8);
  std::vector<Voxel> voxels;
  std::vector<int> voxel_of(indices.size());  // per point of indices
  std::uint64_t last_key = ~std::uint64_t{0};
  int s = -1;
  for (std::size_t k = 0; k < indices.size(); ++k) {
    const Eigen::Vector3f p = cloud[static_cast<std::size_t>(indices[k])];
    const Eigen::Vector3i cell(FloorToInt(p.x() * inv_leaf), FloorToInt(p.y() * inv_leaf), FloorToInt(p.z() * inv_leaf));
    const std::uint64_t key = CellKey(cell);
    if (key != last_key) {  // a sensor's points come in scan order: neighbours often share a voxel
      bool fresh = false;
      s = slot.FindOrInsert(key, static_cast<int>(voxels.size()), fresh);
      if (fresh) voxels.push_back(Voxel{cell, Eigen::Vector3f::Zero(), 0});
      last_key = key;
    }
    Voxel& v = voxels[static_cast<std::size_t>(s)];
    v.sum += p;
    ++v.count;
    voxel_of[k] = s;
  }
  std::vector<Eigen::Vector3f> centroid(voxels.size());
  std::vector<int> parent(voxels.size());
  for (std::size_t i = 0; i < voxels.size(); ++i) {
    centroid[i] = voxels[i].sum / static_cast<float>(voxels[i].count);
    parent[i] = static_cast<int>(i);
  }
  /* The voxels by coarse cell (2 x 2 x 2 voxels, 1.15 tolerances wide): centroids within the
     tolerance are in the same or adjacent coarse cells. Each coarse cell's voxels are one
     run of `members` (counting sort by cell). */
  CellSlots coarse(voxels.size());  // ~8 slots per coarse cell: the 13 look-ups per cell mostly miss, cheaply
  std::vector<Eigen::Vector3i> coarse_cells;
  std::vector<int> coarse_of(voxels.size()), start;
  for (std::size_t i = 0; i < voxels.size(); ++i) {
    const Eigen::Vector3i cc = voxels[i].cell.unaryExpr([](int v) { return v >= 0 ? v / 2 : -((1 - v) / 2); });
    bool fresh = false;
    coarse_of[i] = coarse.FindOrInsert(CellKey(cc), static_cast<int>(coarse_cells.size()), fresh);
    if (fresh) coarse_cells.push_back(cc), start.push_back(0);
    ++start[static_cast<std::size_t>(coarse_of[i])];
  }
  start.push_back(0);
  for (std::size_t c = 0, sum = 0; c < start.size(); ++c) {
    const std::size_t count = static_cast<std::size_t>(start[c]);
    start[c] = static_cast<int>(sum), sum += count;
  }
  std::vector<int> members(voxels.size()), fill(start.begin(), start.end() - 1);
  for (std::size_t i = 0; i < voxels.size(); ++i)
    members[static_cast<std::size_t>(fill[static_cast<std::size_t>(coarse_of[i])]++)] = static_cast<int>(i);
  const float tol2 = static_cast<float>(params.cluster_tolerance * params.cluster_tolerance);
  auto join = [&](int a, int b) {
    /* Already one set, seen without walking to the roots: most neighbours after the first
       joins of a surface. */
    if (parent[static_cast<std::size_t>(a)] == parent[static_cast<std::size_t>(b)]) return;
    if ((centroid[static_cast<std::size_t>(a)] - centroid[static_cast<std::size_t>(b)]).squaredNorm() > tol2) return;
    const int ra = Root(parent, a), rb = Root(parent, b);
    if (ra != rb) parent[static_cast<std::size_t>(std::max(ra, rb))] = std::min(ra, rb);
  };
  for (std::size_t c = 0; c < coarse_cells.size(); ++c) {
    const int* here = members.data() + start[c];
    const int n_here = start[c + 1] - start[c];
    for (int a = 0; a < n_here; ++a)
      for (int b = a + 1; b < n_here; ++b) join(here[a], here[b]);
    for (int dx = 0; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          if (dx == 0 && (dy < 0 || (dy == 0 && dz <= 0))) continue;  // each pair of cells once
          const int other = coarse.Find(CellKey(coarse_cells[c] + Eigen::Vector3i(dx, dy, dz)));
          if (other < 0) continue;
          const int* there = members.data() + start[static_cast<std::size_t>(other)];
          const int n_there = start[static_cast<std::size_t>(other) + 1] - start[static_cast<std::size_t>(other)];
          for (int a = 0; a < n_here; ++a)
            for (int b = 0; b < n_there; ++b) join(here[a], there[b]);
        }
  }
  /* Points per root voxel, then each cluster's points in the order of indices. */
  std::vector<int> cluster_of(voxels.size(), -1), sizes;
  std::vector<double> depth_sum;
  for (std::size_t i = 0; i < voxels.size(); ++i) {
    const auto root = static_cast<std::size_t>(Root(parent, static_cast<int>(i)));
    if (cluster_of[root] < 0)
      cluster_of[root] = static_cast<int>(sizes.size()), sizes.push_back(0), depth_sum.push_back(0.0);
    sizes[static_cast<std::size_t>(cluster_of[root])] += voxels[i].count;
    depth_sum[static_cast<std::size_t>(cluster_of[root])] += voxels[i].sum.z();
  }
  std::vector<std::vector<int>> points_of(sizes.size());
  for (std::size_t c = 0; c < sizes.size(); ++c)
    if (sizes[c] >= 3 && sizes[c] >= MinPointsAt(depth_sum[c] / sizes[c], params) &&
        sizes[c] <= params.max_cluster_size)
      points_of[c].reserve(static_cast<std::size_t>(sizes[c]));
  /* Each voxel's kept cluster (-1: dropped by size), then one look-up per point. */
  std::vector<int> kept_of(voxels.size());
  for (std::size_t i = 0; i < voxels.size(); ++i) {
    const int c = cluster_of[static_cast<std::size_t>(Root(parent, static_cast<int>(i)))];
    kept_of[i] = points_of[static_cast<std::size_t>(c)].capacity() > 0 ? c : -1;
  }
  for (std::size_t k = 0; k < indices.size(); ++k) {
    const int c = kept_of[static_cast<std::size_t>(voxel_of[k])];
    if (c >= 0) points_of[static_cast<std::size_t>(c)].push_back(indices[k]);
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
