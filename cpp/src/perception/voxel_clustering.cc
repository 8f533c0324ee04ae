#include "voxel_clustering.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>
#include <tuple>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "cluster_rules.h"
#include "cpu_features.h"
#if defined(SATI_HAVE_AVX2)
#include <immintrin.h>
#endif

namespace sati::perception::internal {
namespace {

/* floor(v) as an int, for |v| < 2^31 (one conversion and a compare; plain SSE2 has no
   rounding instruction). */
inline int FloorToInt(float v) {
  const int i = static_cast<int>(v);  // truncates towards zero
  return i - (static_cast<float>(i) > v);
}

/* floor(v / 2) for any int (a coarse cell is 2 x 2 x 2 voxels): an arithmetic shift (C++20's
   rule for a negative int, and GCC's and Clang's before it), no branch. */
inline int FloorHalf(int v) { return v >> 1; }

/* Number of bits to hold every value in [0, v]. */
int BitsFor(std::uint64_t v) {
  int bits = 0;
  while (v >> bits) ++bits;
  return bits;
}

/* Stable LSD radix sort of values by their bits [lo, hi) in as few passes of at most 12 bits
   as they need (a 4096-bucket histogram stays in L1; a frame's 24 key bits take 2 passes,
   not 11 + 11 + 2), every pass's histogram counted in one first read; scratch is working
   storage. */
void RadixSortBits(std::vector<std::uint64_t>& values, std::vector<std::uint64_t>& scratch, int lo, int hi) {
  constexpr int kMaxDigit = 12;
  const int passes = (hi - lo + kMaxDigit - 1) / kMaxDigit;
  if (passes == 0) return;
  const int digit = (hi - lo + passes - 1) / passes;
  const std::uint64_t mask = (std::uint64_t{1} << digit) - 1;
  thread_local std::vector<std::uint32_t> count;
  count.assign(static_cast<std::size_t>(passes) << digit, 0u);
  for (std::uint64_t v : values)
    for (int p = 0; p < passes; ++p) ++count[(static_cast<std::size_t>(p) << digit) + ((v >> (lo + p * digit)) & mask)];
  scratch.resize(values.size());
  for (int p = 0; p < passes; ++p) {
    std::uint32_t* c = count.data() + (static_cast<std::size_t>(p) << digit);
    std::uint32_t sum = 0;
    for (std::size_t b = 0; b <= mask; ++b) {
      const std::uint32_t n = c[b];
      c[b] = sum, sum += n;
    }
    const int shift = lo + p * digit;
    for (std::uint64_t v : values) scratch[c[(v >> shift) & mask]++] = v;
    values.swap(scratch);
  }
}

/* Makes v hold at least n elements (never shrinks it). */
template <typename T>
void Grow(std::vector<T>& v, std::size_t n) {
  if (v.size() < n) v.resize(n);
}

/* A point or a point sum as 4 floats (the 4th 0), a voxel cell as 4 ints (the 4th 0): one
   16-byte register each. */
struct alignas(16) Float4 {
  float v[4];
};
struct alignas(16) Cell4 {
  int v[4];
  bool operator!=(const Cell4& o) const { return v[0] != o.v[0] || v[1] != o.v[1] || v[2] != o.v[2]; }
};

/* Working storage of ClusterKdTree, kept between calls (the service segments one frame after
   another: no allocation and no page faults per frame). A run is a stretch of consecutive
   points of indices in one voxel (a sensor's scan order makes them ~2 points long). The arrays
   only grow: runs, voxels and cells say how much of them this call uses (shrinking a vector
   and growing it again zero-fills the difference, megabytes per frame). */
struct VoxelScratch {
  std::size_t runs = 0, voxels = 0, cells = 0;
  std::vector<Cell4> run_cell;            // per run: its voxel's cell
  std::vector<Float4> run_sum;            // per run: the sum of its points
  std::vector<int> run_start;             // per run: its first entry (+ one past the last)
  std::vector<std::uint64_t> order;       // (key << run bits) | run, sorted by key
  std::vector<std::uint64_t> spare;       // radix sort's second buffer
  std::vector<int> voxel_of;              // per run: its voxel
  std::vector<Float4> sum;                // per voxel, in key order
  std::vector<int> count;                 // per voxel
  std::vector<float> cx, cy, cz;          // per voxel: centroid
  std::vector<int> parent;                // union-find over the voxels
  std::vector<Eigen::Vector3i> coarse;    // per coarse cell, in lexicographic order
  std::vector<std::uint64_t> coarse_key;  // JoinVoxels: per coarse cell, packed (+ 3 sentinels)
  std::vector<int> start;                 // per coarse cell: its first voxel (+ one past the end)
  std::vector<int> near;                  // JoinVoxels: the voxels near one voxel
};

/* Point i of cloud as 4 floats, the 4th 0. A 16-byte load is in bounds for every point but the
   last (each holds at least 3 floats), which is copied. */
inline Float4 LoadPoint(const PointView& cloud, std::size_t i) {
  Float4 p{{0.0f, 0.0f, 0.0f, 0.0f}};
#if defined(__SSE2__)
  if (i + 1 < cloud.size()) {
    const __m128 lanes = _mm_loadu_ps(reinterpret_cast<const float*>(cloud.bytes(i)));
    _mm_store_ps(p.v, _mm_and_ps(lanes, _mm_castsi128_ps(_mm_set_epi32(0, -1, -1, -1))));
    return p;
  }
#endif
  std::memcpy(p.v, cloud.bytes(i), 3 * sizeof(float));
  return p;
}

/* The cell of p in voxels of side 1 / inv_leaf: FloorToInt of each coordinate times inv_leaf
   (the same float product and rounding four lanes at a time). */
inline Cell4 CellOf(const Float4& p, float inv_leaf) {
  Cell4 c;
#if defined(__SSE2__)
  const __m128 v = _mm_mul_ps(_mm_load_ps(p.v), _mm_set1_ps(inv_leaf));
  const __m128i t = _mm_cvttps_epi32(v);  // truncates towards zero; minus one where that rose
  _mm_store_si128(reinterpret_cast<__m128i*>(c.v),
                  _mm_add_epi32(t, _mm_castps_si128(_mm_cmpgt_ps(_mm_cvtepi32_ps(t), v))));
#else
  for (int a = 0; a < 4; ++a) c.v[a] = FloorToInt(p.v[a] * inv_leaf);
#endif
  return c;
}

/* The runs of indices (s.run_cell, s.run_start, s.run_sum: the sum of the run's points in
   their order) and the bounding box of their cells. Without a branch per point (a run ends at
   ~40 % of a scan's points, unpredictably): each point's cell and index are written to the
   next run's slot, which only a new cell keeps, and its run's running sum to its run's. */
constexpr std::size_t kPrefetchAhead = 64;  // points; the band's indices skip through the frame

void FindRuns(const PointView& cloud, const std::vector<int>& indices, float inv_leaf, VoxelScratch& s,
              Eigen::Vector3i& lo, Eigen::Vector3i& hi) {
  const std::size_t n = indices.size();
  Grow(s.run_cell, n + 1), Grow(s.run_start, n + 1), Grow(s.run_sum, n);  // at most a run per point
  std::size_t runs = 0;
#if defined(__SSE2__)
  __m128i last = _mm_set1_epi32(std::numeric_limits<int>::max());  // no cell: FloorToInt(v) < INT_MAX for |v| < 2^31
  __m128i vlo = last, vhi = _mm_set1_epi32(std::numeric_limits<int>::min());
  __m128 sum = _mm_setzero_ps();
  /* Raw pointers and a local copy of the view: a vector store may alias anything, so the
     compiler would otherwise reload every vector's data and the view's fields per point. */
  Cell4* const run_cell = s.run_cell.data();
  Float4* const run_sum = s.run_sum.data();
  int* const run_start = s.run_start.data();
  const int* const index = indices.data();
  const PointView view = cloud;
  for (std::size_t k = 0; k < n; ++k) {
    if (k + kPrefetchAhead < n) __builtin_prefetch(view.bytes(static_cast<std::size_t>(index[k + kPrefetchAhead])));
    const Float4 p = LoadPoint(view, static_cast<std::size_t>(index[k]));
    const Cell4 cell = CellOf(p, inv_leaf);
    const __m128i c = _mm_load_si128(reinterpret_cast<const __m128i*>(cell.v));
    _mm_store_si128(reinterpret_cast<__m128i*>(run_cell[runs].v), c);
    run_start[runs] = static_cast<int>(k);
    const bool fresh = (_mm_movemask_epi8(_mm_cmpeq_epi32(c, last)) & 0xFFF) != 0xFFF;
    runs += fresh;
    sum = _mm_add_ps(_mm_andnot_ps(_mm_castsi128_ps(_mm_set1_epi32(-static_cast<int>(fresh))), sum), _mm_load_ps(p.v));
    _mm_store_ps(run_sum[runs - 1].v, sum);
    last = c;
    const __m128i below = _mm_cmplt_epi32(c, vlo), above = _mm_cmpgt_epi32(c, vhi);
    vlo = _mm_or_si128(_mm_and_si128(below, c), _mm_andnot_si128(below, vlo));
    vhi = _mm_or_si128(_mm_and_si128(above, c), _mm_andnot_si128(above, vhi));
  }
  Cell4 l, h;
  _mm_store_si128(reinterpret_cast<__m128i*>(l.v), vlo), _mm_store_si128(reinterpret_cast<__m128i*>(h.v), vhi);
  lo = Eigen::Vector3i(l.v[0], l.v[1], l.v[2]), hi = Eigen::Vector3i(h.v[0], h.v[1], h.v[2]);
#else
  lo = Eigen::Vector3i::Constant(std::numeric_limits<int>::max()), hi = -lo;
  Cell4 last{{std::numeric_limits<int>::max(), 0, 0, 0}};
  for (std::size_t k = 0; k < n; ++k) {
    const Float4 p = LoadPoint(cloud, static_cast<std::size_t>(indices[k]));
    const Cell4 c = CellOf(p, inv_leaf);
    s.run_cell[runs] = c, s.run_start[runs] = static_cast<int>(k);
    if (c != last) s.run_sum[runs++] = Float4{{0.0f, 0.0f, 0.0f, 0.0f}};
    for (int a = 0; a < 3; ++a) s.run_sum[runs - 1].v[a] += p.v[a];
    last = c;
    const Eigen::Map<const Eigen::Vector3i> v(c.v);
    lo = lo.cwiseMin(v), hi = hi.cwiseMax(v);
  }
#endif
  s.runs = runs;
  s.run_start[runs] = static_cast<int>(n);
}

/* A run's coarse cell (2 x 2 x 2 voxels) and its voxel's octant in it. */
inline Eigen::Vector3i CoarseOf(const Cell4& c) { return {FloorHalf(c.v[0]), FloorHalf(c.v[1]), FloorHalf(c.v[2])}; }
inline int OctantOf(const Cell4& c) { return (c.v[0] & 1) << 2 | (c.v[1] & 1) << 1 | (c.v[2] & 1); }

/* The runs in lexicographic order of their voxel's coarse cell, then of the voxel's octant in
   it, then of the run, as s.order = (key << run bits) | run with keys equal exactly for the
   runs of one voxel and key >> 3 for those of one coarse cell: one stable radix sort of packed
   keys (a hash table's random accesses were most of the clustering time of a flattened VGA
   floor), or std::sort and keys from ranks when packed keys do not fit in 64 bits (a band
   kilometres wide); returns the number of run bits. */
int SortRuns(const Eigen::Vector3i& lo, const Eigen::Vector3i& hi, VoxelScratch& s) {
  const std::size_t runs = s.runs;
  const Eigen::Vector3i base = lo.unaryExpr([](int v) { return FloorHalf(v); });
  int bits[3];
  for (int a = 0; a < 3; ++a)
    bits[a] = BitsFor(static_cast<std::uint64_t>(static_cast<std::int64_t>(FloorHalf(hi[a])) - base[a]));
  const int run_bits = BitsFor(runs - 1), key_bits = bits[0] + bits[1] + bits[2] + 3;
  s.order.resize(runs);
  if (run_bits + key_bits <= 64) {
    for (std::size_t r = 0; r < runs; ++r) {
      const Eigen::Vector3i cc = CoarseOf(s.run_cell[r]) - base;
      std::uint64_t key = 0;
      for (int a = 0; a < 3; ++a) key = key << bits[a] | static_cast<std::uint64_t>(cc[a]);
      s.order[r] = (key << 3 | static_cast<std::uint64_t>(OctantOf(s.run_cell[r]))) << run_bits | r;
    }
    RadixSortBits(s.order, s.spare, run_bits, run_bits + key_bits);
    return run_bits;
  }
  auto tuple = [&s](std::uint64_t r) {
    const Eigen::Vector3i cc = CoarseOf(s.run_cell[r]);
    return std::make_tuple(cc.x(), cc.y(), cc.z(), OctantOf(s.run_cell[r]), r);
  };
  for (std::size_t r = 0; r < runs; ++r) s.order[r] = r;
  std::sort(s.order.begin(), s.order.end(), [&](std::uint64_t a, std::uint64_t b) { return tuple(a) < tuple(b); });
  /* Keys from ranks: coarse cells and runs are fewer than 2^31, so 31 + 3 + 31 bits would not
     fit either; the coarse rank < runs keeps it within 2 * run_bits + 3 <= 64 bits. */
  std::uint64_t rank = 0;
  for (std::size_t i = 0; i < runs; ++i) {
    const auto r = static_cast<std::size_t>(s.order[i]);
    if (i > 0 && CoarseOf(s.run_cell[r]) != CoarseOf(s.run_cell[static_cast<std::size_t>(s.order[i - 1] & ((std::uint64_t{1} << run_bits) - 1))])) ++rank;
    s.order[i] = (rank << 3 | static_cast<std::uint64_t>(OctantOf(s.run_cell[r]))) << run_bits | r;
  }
  return run_bits;
}

/* The voxels (cells tolerance / sqrt(3) wide) of the points of indices: s.voxel_of per run,
   the voxels in SortRuns' order with their point sums (the sums of their runs, in the order of
   indices) and counts, and the coarse cells with the run of their voxels (s.coarse,
   s.start). */
void Voxelize(const PointView& cloud, const std::vector<int>& indices, float inv_leaf, VoxelScratch& s) {
  Eigen::Vector3i lo, hi;
  FindRuns(cloud, indices, inv_leaf, s, lo, hi);
  const int run_bits = SortRuns(lo, hi, s);
  const std::uint64_t run_mask = (std::uint64_t{1} << run_bits) - 1;
  const std::size_t runs = s.runs;
  /* At most one voxel and one coarse cell per run (indexed writes, no push_back per voxel). */
  Grow(s.voxel_of, runs), Grow(s.count, runs), Grow(s.sum, runs), Grow(s.coarse, runs), Grow(s.start, runs + 1);
  std::size_t voxels = 0, cells = 0;
  std::uint64_t voxel_key = ~std::uint64_t{0};  // no key: keys are below 2^(64 - run bits)
  /* Without a branch per run (a voxel or a coarse cell begins at ~40 % of them,
     unpredictably), as in FindRuns: each run writes its coarse cell to the next cell's slot,
     which only a new cell keeps, and its voxel's running sum and count to its voxel's. */
  int* const count = s.count.data();
  Float4* const sum = s.sum.data();
  int* const voxel_of = s.voxel_of.data();
  Eigen::Vector3i* const coarse = s.coarse.data();
  int* const start = s.start.data();
  const Cell4* const run_cell = s.run_cell.data();
  const Float4* const run_sum = s.run_sum.data();
  const int* const run_start = s.run_start.data();
  const std::uint64_t* const order = s.order.data();
#if defined(__SSE2__)
  __m128 acc = _mm_setzero_ps();
#else
  Float4 acc{{0.0f, 0.0f, 0.0f, 0.0f}};
#endif
  int points = 0;
  for (std::size_t e = 0; e < runs; ++e) {
    const auto r = static_cast<std::size_t>(order[e] & run_mask);
    const std::uint64_t key = order[e] >> run_bits;
    const bool fresh = key != voxel_key, fresh_cell = key >> 3 != voxel_key >> 3;
    coarse[cells] = CoarseOf(run_cell[r]), start[cells] = static_cast<int>(voxels);
    cells += fresh_cell, voxels += fresh;
#if defined(__SSE2__)
    acc = _mm_add_ps(_mm_andnot_ps(_mm_castsi128_ps(_mm_set1_epi32(-static_cast<int>(fresh))), acc),
                     _mm_load_ps(run_sum[r].v));
    _mm_store_ps(sum[voxels - 1].v, acc);
#else
    for (int a = 0; a < 3; ++a) acc.v[a] = (fresh ? 0.0f : acc.v[a]) + run_sum[r].v[a];
    sum[voxels - 1] = acc;
#endif
    points = (fresh ? 0 : points) + run_start[r + 1] - run_start[r];
    count[voxels - 1] = points;
    voxel_of[r] = static_cast<int>(voxels) - 1;
    voxel_key = key;
  }
  s.voxels = voxels, s.cells = cells;
  s.start[cells] = static_cast<int>(voxels);
}

#if defined(SATI_HAVE_AVX2)
/* The set lanes of each 8-bit mask, in order (padded with 0), for NearRange8. */
struct LaneTable {
  alignas(8) unsigned char lanes[256][8];
  int bits[256];
  LaneTable() : lanes(), bits() {
    for (int m = 0; m < 256; ++m)
      for (int b = 0; b < 8; ++b)
        if (m >> b & 1) lanes[m][bits[m]++] = static_cast<unsigned char>(b);
  }
};
const LaneTable kLaneTable;

/* NearRange eight voxels at a time with AVX2 (no FMA: the same float operations). */
__attribute__((target("avx2"))) int NearRange8(const float* cx, const float* cy, const float* cz, float x, float y,
                                               float z, int j0, int j1, float tol2, int* near) {
  const __m256 ax = _mm256_set1_ps(x), ay = _mm256_set1_ps(y), az = _mm256_set1_ps(z), t = _mm256_set1_ps(tol2);
  int count = 0;
  for (int j = j0; j < j1; j += 8) {
    const __m256 dx = _mm256_sub_ps(ax, _mm256_loadu_ps(cx + j));
    const __m256 dy = _mm256_sub_ps(ay, _mm256_loadu_ps(cy + j));
    const __m256 dz = _mm256_sub_ps(az, _mm256_loadu_ps(cz + j));
    const __m256 d2 =
        _mm256_add_ps(_mm256_mul_ps(dx, dx), _mm256_add_ps(_mm256_mul_ps(dy, dy), _mm256_mul_ps(dz, dz)));
    /* The lanes from j1 on are other voxels (or the padding): masked off. */
    const int mask = _mm256_movemask_ps(_mm256_cmp_ps(d2, t, _CMP_LE_OQ)) & (0xFF >> (8 - std::min(8, j1 - j)));
    const __m256i lanes = _mm256_cvtepu8_epi32(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(kLaneTable.lanes[mask])));
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(near + count), _mm256_add_epi32(lanes, _mm256_set1_epi32(j)));
    count += kLaneTable.bits[mask];
  }
  return count;
}
#endif

/* The voxels j in [j0, j1) whose centroids (s.cx, s.cy, s.cz, padded by 7) are within the
   tolerance of (x, y, z) (the same float operations as Eigen's squaredNorm: x^2 + (y^2 +
   z^2)), in order into near; returns their number. near has room for their number + 8.
   Without a branch per block: each block's hits are written by a table of the mask's set
   lanes (the masks are ~1 hit in 5 and unpredictable). */
int NearRange(const VoxelScratch& s, float x, float y, float z, int j0, int j1, float tol2, int* near) {
#if defined(SATI_HAVE_AVX2)
  if (CpuHasAvx2()) return NearRange8(s.cx.data(), s.cy.data(), s.cz.data(), x, y, z, j0, j1, tol2, near);
#endif
  int count = 0;
#if defined(__SSE2__)
  alignas(16) static constexpr int kLanes[16][4] = {{0, 0, 0, 0}, {0, 0, 0, 0}, {1, 0, 0, 0}, {0, 1, 0, 0},
                                                    {2, 0, 0, 0}, {0, 2, 0, 0}, {1, 2, 0, 0}, {0, 1, 2, 0},
                                                    {3, 0, 0, 0}, {0, 3, 0, 0}, {1, 3, 0, 0}, {0, 1, 3, 0},
                                                    {2, 3, 0, 0}, {0, 2, 3, 0}, {1, 2, 3, 0}, {0, 1, 2, 3}};
  static constexpr int kBits[16] = {0, 1, 1, 2, 1, 2, 2, 3, 1, 2, 2, 3, 2, 3, 3, 4};
  const __m128 ax = _mm_set1_ps(x), ay = _mm_set1_ps(y), az = _mm_set1_ps(z), t = _mm_set1_ps(tol2);
  for (int j = j0; j < j1; j += 4) {
    const __m128 dx = _mm_sub_ps(ax, _mm_loadu_ps(s.cx.data() + j));
    const __m128 dy = _mm_sub_ps(ay, _mm_loadu_ps(s.cy.data() + j));
    const __m128 dz = _mm_sub_ps(az, _mm_loadu_ps(s.cz.data() + j));
    const __m128 d2 = _mm_add_ps(_mm_mul_ps(dx, dx), _mm_add_ps(_mm_mul_ps(dy, dy), _mm_mul_ps(dz, dz)));
    const int mask = _mm_movemask_ps(_mm_cmple_ps(d2, t)) & (0xF >> (4 - std::min(4, j1 - j)));
    const __m128i lanes = _mm_load_si128(reinterpret_cast<const __m128i*>(kLanes[mask]));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(near + count), _mm_add_epi32(lanes, _mm_set1_epi32(j)));
    count += kBits[mask];
  }
#else
  for (int j = j0; j < j1; ++j) {
    const auto k = static_cast<std::size_t>(j);
    const float dx = x - s.cx[k], dy = y - s.cy[k], dz = z - s.cz[k];
    if (dx * dx + (dy * dy + dz * dz) <= tol2) near[count++] = j;
  }
#endif
  return count;
}

/* Joins the voxels whose centroids are within the tolerance (union-find in s.parent, roots
   the smallest voxel, so parent[i] <= i). Such centroids lie in the same or adjacent coarse
   cells (1.15 tolerances wide): each coarse cell is compared with itself and the 13
   neighbours after it in lexicographic order, which lie in 5 columns (x + dx, y + dy, z - 1
   .. z + 1) whose cells, and so whose voxels, are consecutive in the sorted list; a cursor
   per column walks it once. Each voxel is compared with the voxels after it in its cell and
   with those 5 ranges of voxels where they lie (no copy of them per cell; ranges close
   together merged). */
void JoinVoxels(float tol2, VoxelScratch& s) {
  const std::size_t voxels = s.voxels;
  s.parent.resize(voxels);
  for (std::size_t i = 0; i < voxels; ++i) s.parent[i] = static_cast<int>(i);
  auto before = [](const Eigen::Vector3i& a, const Eigen::Vector3i& b) {  // lexicographic a < b
    return a.x() != b.x() ? a.x() < b.x() : a.y() != b.y() ? a.y() < b.y() : a.z() < b.z();
  };
  constexpr int kColumns[5][3] = {{0, 0, 1}, {0, 1, -1}, {1, -1, -1}, {1, 0, -1}, {1, 1, -1}};  // dx, dy, first dz
  std::size_t cursor[5] = {0, 0, 0, 0, 0};
  const std::size_t cells = s.cells;
  /* The coarse cells as 21-bit fields of one key (x, y, z from one below their least), when
     they fit with a neighbour's: lexicographic order is the keys' order, and a column's cells
     are those with keys in [its first, x y (z + 2)), one compare per step of a cursor (3
     sentinels end the list). Else the cells are compared coordinate by coordinate. */
  constexpr int kField = 21;
  Eigen::Vector3i least = Eigen::Vector3i::Constant(std::numeric_limits<int>::max()), most = -least;
  for (std::size_t c = 0; c < cells; ++c) least = least.cwiseMin(s.coarse[c]), most = most.cwiseMax(s.coarse[c]);
  bool packed = cells > 0;
  for (int a = 0; a < 3 && packed; ++a)
    packed = static_cast<std::int64_t>(most[a]) - least[a] + 3 < (std::int64_t{1} << kField);
  auto key_of = [&least](const Eigen::Vector3i& v) {
    return static_cast<std::uint64_t>(static_cast<std::int64_t>(v.x()) - least.x() + 1) << (2 * kField) |
           static_cast<std::uint64_t>(static_cast<std::int64_t>(v.y()) - least.y() + 1) << kField |
           static_cast<std::uint64_t>(static_cast<std::int64_t>(v.z()) - least.z() + 1);
  };
  if (packed) {
    Grow(s.coarse_key, cells + 3);
    for (std::size_t c = 0; c < cells; ++c) s.coarse_key[c] = key_of(s.coarse[c]);
    for (std::size_t c = cells; c < cells + 3; ++c) s.coarse_key[c] = ~std::uint64_t{0};
  }
  constexpr std::uint64_t kX = std::uint64_t{1} << (2 * kField), kY = std::uint64_t{1} << kField;
  const std::uint64_t* keys = s.coarse_key.data();
  for (std::size_t c = 0; c < cells; ++c) {
    const Eigen::Vector3i& here = s.coarse[c];
    int from[5], to[5];  // the columns' voxels
    for (int j = 0; j < 5; ++j) {
      std::size_t& q = cursor[j];
      std::size_t o;
      if (packed) {
        /* here's key plus the column's offset, then its z + 2 (every field stays in range) */
        const std::uint64_t column = keys[c] + kColumns[j][0] * kX + kColumns[j][1] * kY;
        const std::uint64_t first = column + kColumns[j][2], end = column + 2;
        /* Without a branch per step where the steps are few (a cursor moves 0-2 cells, a
           column holds 0-3 and the keys ascend; their trip counts are unpredictable): the
           first three steps and the column's cells as sums of compares (3 sentinels). */
        q += keys[q] < first;
        q += keys[q] < first;
        q += keys[q] < first;
        while (keys[q] < first) ++q;
        o = q + (keys[q] < end) + (keys[q + 1] < end) + (keys[q + 2] < end);
      } else {
        const Eigen::Vector3i first = here + Eigen::Vector3i(kColumns[j][0], kColumns[j][1], kColumns[j][2]);
        while (q < cells && before(s.coarse[q], first)) ++q;
        o = q;
        while (o < cells && s.coarse[o].x() == first.x() && s.coarse[o].y() == first.y() && s.coarse[o].z() <= here.z() + 1)
          ++o;
      }
      from[j] = s.start[q], to[j] = s.start[o];
    }
    /* The cell above in its column, when there is one, follows it: one range with it. */
    int own_end = s.start[c + 1], column = 0;
    if (from[0] == own_end) own_end = to[0], column = 1;
    /* Columns less than a block apart in the list are one range (fewer, longer calls): the
       cells between them are 2 coarse cells or more from this one, their voxels more than
       2 voxels = 1.15 tolerances away, so they add compares and no pair. */
    constexpr int kMergeGap = 8;
    int ranges = column;
    for (int j = column; j < 5; ++j) {
      if (from[j] == to[j]) continue;
      if (ranges > column && from[j] - to[ranges - 1] <= kMergeGap) to[ranges - 1] = to[j];
      else from[ranges] = from[j], to[ranges] = to[j], ++ranges;
    }
    /* The cell's voxels' near voxels first, then their joins: the hits are read back well
       after the vector stores that wrote them (a load right behind a wider store to the
       same place waits for it). */
    const int a0 = s.start[c], a1 = s.start[c + 1];
    int hits_of[8], hits = 0;  // a coarse cell holds at most 8 voxels
    for (int a = a0; a < a1; ++a) {
      const auto k = static_cast<std::size_t>(a);
      const float x = s.cx[k], y = s.cy[k], z = s.cz[k];
      int* near = s.near.data() + hits;
      int found = NearRange(s, x, y, z, a + 1, own_end, tol2, near);
      for (int j = column; j < ranges; ++j) found += NearRange(s, x, y, z, from[j], to[j], tol2, near + found);
      hits_of[a - a0] = found, hits += found;
    }
    for (int a = a0, h = 0; a < a1; ++a) {
      /* a's root, kept current: a neighbour hanging off it directly is already joined. */
      int ra = Root(s.parent, a);
      for (const int end = h + hits_of[a - a0]; h < end; ++h) {
        const int b = s.near[static_cast<std::size_t>(h)];
        if (s.parent[static_cast<std::size_t>(b)] == ra) continue;
        const int rb = Root(s.parent, b);
        if (rb < ra) s.parent[static_cast<std::size_t>(ra)] = rb, ra = rb;
        else if (rb > ra) s.parent[static_cast<std::size_t>(rb)] = ra;
      }
    }
  }
}

}  // namespace

std::vector<std::vector<int>> ClusterKdTree(const PointView& cloud,
                                            const std::vector<int>& indices, const SegmentParams& params) {
  thread_local VoxelScratch s;
  Voxelize(cloud, indices, static_cast<float>(std::sqrt(3.0) / params.cluster_tolerance), s);
  const std::size_t voxels = s.voxels;
  /* Padded by 7 for NearRange's last block (masked off; infinitely far all the same). */
  s.cx.resize(voxels + 7), s.cy.resize(voxels + 7), s.cz.resize(voxels + 7);
  for (std::size_t i = 0; i < voxels; ++i) {
    const auto n = static_cast<float>(s.count[i]);
    s.cx[i] = s.sum[i].v[0] / n, s.cy[i] = s.sum[i].v[1] / n, s.cz[i] = s.sum[i].v[2] / n;
  }
  for (std::size_t i = voxels; i < voxels + 7; ++i) s.cx[i] = s.cy[i] = s.cz[i] = std::numeric_limits<float>::infinity();
  /* One coarse cell and its 13 neighbours hold at most 14 coarse cells' voxels, 8 each: at
     most 8 x 14 x 8 hits for a cell's voxels; the last range's block writes up to 7 past. */
  s.near.resize(8 * 14 * 8 + 8);
  JoinVoxels(static_cast<float>(params.cluster_tolerance * params.cluster_tolerance), s);
  /* Every parent is smaller than its child: one ascending pass points each voxel at its root. */
  for (std::size_t i = 0; i < voxels; ++i) s.parent[i] = s.parent[static_cast<std::size_t>(s.parent[i])];
  /* Points per root voxel, then each kept cluster's points in the order of indices. */
  std::vector<int> cluster_of(voxels, -1), sizes;
  std::vector<double> depth_sum;
  for (std::size_t i = 0; i < voxels; ++i) {
    const auto root = static_cast<std::size_t>(s.parent[i]);
    if (cluster_of[root] < 0)
      cluster_of[root] = static_cast<int>(sizes.size()), sizes.push_back(0), depth_sum.push_back(0.0);
    sizes[static_cast<std::size_t>(cluster_of[root])] += s.count[i];
    depth_sum[static_cast<std::size_t>(cluster_of[root])] += s.sum[i].v[2];
  }
  std::vector<std::vector<int>> clusters;
  std::vector<int> kept(sizes.size(), -1), filled;
  /* 3 spare slots each while they are filled (a run's indices are copied 4 at a time). */
  constexpr std::size_t kSpare = 3;
  for (std::size_t c = 0; c < sizes.size(); ++c)
    if (WithinSizeLimits(sizes[c], depth_sum[c], params))
      kept[c] = static_cast<int>(clusters.size()), clusters.emplace_back(static_cast<std::size_t>(sizes[c]) + kSpare),
      filled.push_back(0);
  /* Each voxel's kept cluster (-1: dropped by size), then one look-up per run. */
  std::vector<int> kept_of(voxels);
  for (std::size_t i = 0; i < voxels; ++i)
    kept_of[i] = kept[static_cast<std::size_t>(cluster_of[static_cast<std::size_t>(s.parent[i])])];
  const std::size_t n = indices.size();
  for (std::size_t r = 0; r < s.runs; ++r) {
    const int c = kept_of[static_cast<std::size_t>(s.voxel_of[r])];
    if (c < 0) continue;
    const auto k = static_cast<std::size_t>(c);
    const int first = s.run_start[r], length = s.run_start[r + 1] - first;
    int* out = clusters[k].data() + filled[k];
#if defined(__SSE2__)
    /* Most runs hold 1-4 points: one 16-byte copy instead of a memmove call each. */
    if (length <= 4 && static_cast<std::size_t>(first) + 4 <= n) {
      _mm_storeu_si128(reinterpret_cast<__m128i*>(out), _mm_loadu_si128(reinterpret_cast<const __m128i*>(indices.data() + first)));
      filled[k] += length;
      continue;
    }
#endif
    std::copy(indices.begin() + first, indices.begin() + first + length, out);
    filled[k] += length;
  }
  for (std::size_t k = 0; k < clusters.size(); ++k) clusters[k].resize(static_cast<std::size_t>(filled[k]));
  return clusters;
}

}  // namespace sati::perception::internal
