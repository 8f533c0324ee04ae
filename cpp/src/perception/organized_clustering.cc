#include "organized_clustering.h"

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>

#include "cluster_rules.h"
#include "cpu_features.h"

#if defined(SATI_HAVE_AVX2)
#include <immintrin.h>
#endif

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
   and the position of its first pixel in the candidates' list. */
struct Run {
  int first, last;
  std::size_t begin;
};

/* Sets bit k of joins (bytes of 8 bits, little-endian) when pixels[k] is the pixel right of
   pixels[k - 1] (in memory: the row's end is checked by the caller) and near it, for k in
   [from, to); returns false when the list does not ascend strictly there. */
bool ScalarJoins(const PointView& cloud, const int* pixels, std::size_t from, std::size_t to, const DepthScaledNear& near,
                 std::uint8_t* joins) {
  for (std::size_t k = std::max<std::size_t>(from, 1); k < to; ++k) {
    if (pixels[k] <= pixels[k - 1]) return false;
    if (pixels[k] == pixels[k - 1] + 1 &&
        near(cloud[static_cast<std::size_t>(pixels[k])], cloud[static_cast<std::size_t>(pixels[k - 1])]))
      joins[k / 8] = static_cast<std::uint8_t>(joins[k / 8] | (1u << (k % 8)));
  }
  return true;
}

#if defined(SATI_HAVE_AVX2)
/* ScalarJoins for k in [8, 8 + 8 m) of n > 8 m, eight pixels at a time: the same float
   operations (no FMA) in the same order as DepthScaledNear, so the same verdicts. Points are
   gathered at 32-bit byte offsets (the caller checks that the cloud's bytes fit). Returns the
   first k not done, or 0 when the list does not ascend strictly. */
__attribute__((target("avx2"))) std::size_t Avx2Joins(const PointView& cloud, const int* pixels, std::size_t n,
                                                     const DepthScaledNear& near, std::uint8_t* joins) {
  const float* const base = reinterpret_cast<const float*>(cloud.bytes(0));
  const __m256i stride = _mm256_set1_epi32(static_cast<int>(cloud.stride_bytes()));
  const __m256 tolerance = _mm256_set1_ps(near.tolerance), one = _mm256_set1_ps(1.0f);
  const __m256 scaled = _mm256_castsi256_ps(_mm256_set1_epi32(near.scaled ? -1 : 0));
  const __m256i one_i = _mm256_set1_epi32(1);
  __m256i descents = _mm256_setzero_si256();
  std::size_t k = 8;
  for (; k + 8 <= n; k += 8) {
    const __m256i here = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(pixels + k));
    const __m256i left = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(pixels + k - 1));
    descents = _mm256_or_si256(descents, _mm256_cmpgt_epi32(_mm256_add_epi32(left, one_i), here));
    const __m256i adjacent = _mm256_cmpeq_epi32(_mm256_add_epi32(left, one_i), here);
    /* The point 64 on (768 bytes when packed), asked for ahead of the hardware's prefetch. */
    if (k + 64 < n) _mm_prefetch(reinterpret_cast<const char*>(cloud.bytes(static_cast<std::size_t>(pixels[k + 64]))), _MM_HINT_T0);
    if (_mm256_movemask_epi8(adjacent) == 0) continue;
    const __m256i at_p = _mm256_mullo_epi32(here, stride), at_q = _mm256_mullo_epi32(left, stride);
    const __m256 px = _mm256_i32gather_ps(base, at_p, 1), py = _mm256_i32gather_ps(base + 1, at_p, 1);
    const __m256 pz = _mm256_i32gather_ps(base + 2, at_p, 1);
    const __m256 qx = _mm256_i32gather_ps(base, at_q, 1), qy = _mm256_i32gather_ps(base + 1, at_q, 1);
    const __m256 qz = _mm256_i32gather_ps(base + 2, at_q, 1);
    /* tol = tolerance, times z^2 (as tol *= z * z) where scaled and z > 1. */
    const __m256 far = _mm256_and_ps(scaled, _mm256_cmp_ps(pz, one, _CMP_GT_OQ));
    const __m256 tol = _mm256_blendv_ps(tolerance, _mm256_mul_ps(tolerance, _mm256_mul_ps(pz, pz)), far);
    const __m256 dx = _mm256_sub_ps(px, qx), dy = _mm256_sub_ps(py, qy), dz = _mm256_sub_ps(pz, qz);
    const __m256 d2 =
        _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(dx, dx), _mm256_mul_ps(dy, dy)), _mm256_mul_ps(dz, dz));
    const __m256 joined = _mm256_and_ps(_mm256_cmp_ps(d2, _mm256_mul_ps(tol, tol), _CMP_LT_OQ),
                                        _mm256_castsi256_ps(adjacent));
    joins[k / 8] = static_cast<std::uint8_t>(_mm256_movemask_ps(joined));
  }
  return _mm256_testz_si256(descents, descents) ? k : 0;
}
#endif

/* The join bits of the candidates (see ScalarJoins) in joins (n / 8 + 1 bytes); false when
   they do not ascend strictly. */
bool Joins(const PointView& cloud, const std::vector<int>& pixels, const DepthScaledNear& near,
           std::vector<std::uint8_t>& joins) {
  const std::size_t n = pixels.size();
  joins.assign(n / 8 + 1, 0);
  std::size_t done = 0;
#if defined(SATI_HAVE_AVX2)
  if (CpuHasAvx2() && n > 16 && cloud.size() * cloud.stride_bytes() < (std::size_t{1} << 31)) {
    if (!ScalarJoins(cloud, pixels.data(), 0, 8, near, joins.data())) return false;
    done = Avx2Joins(cloud, pixels.data(), n, near, joins.data());
    if (done == 0) return false;
  }
#endif
  return ScalarJoins(cloud, pixels.data(), done, n, near, joins.data());
}

/* The first k >= from (at most to) whose join bit is clear. */
std::size_t NextBreak(const std::vector<std::uint8_t>& joins, std::size_t from, std::size_t to) {
  std::size_t k = from;
  while (k < to) {
    std::uint64_t word = 0;
    std::memcpy(&word, joins.data() + k / 8, std::min<std::size_t>(8, joins.size() - k / 8));
    const std::uint64_t clear = ~word >> (k % 8);
    if (clear != 0) return std::min(to, k + static_cast<std::size_t>(__builtin_ctzll(clear)));
    k += 64 - k % 8;
  }
  return to;
}

/* The depths of a run's count pixels summed from its first on (pixels: the run's first). */
double RunDepthSum(const PointView& cloud, const int* pixels, std::size_t count) {
  double sum = cloud.z(static_cast<std::size_t>(pixels[0]));
  for (std::size_t k = 1; k < count; ++k) sum += cloud.z(static_cast<std::size_t>(pixels[k]));
  return sum;
}

}  // namespace

std::vector<std::vector<int>> ClusterOrganized(const PointView& cloud, const std::vector<int>& indices,
                                               const SegmentParams& params) {
  const int width = static_cast<int>(cloud.width());
  const DepthScaledNear near{static_cast<float>(params.cluster_tolerance), params.cluster_depth_scaled};
  /* Pixels in image order, each once (the band comes so; other callers' lists are sorted), and
     which of them join their left neighbour. */
  thread_local std::vector<std::uint8_t> joins;  // kept between calls
  std::vector<int> sorted;
  if (!Joins(cloud, indices, near, joins)) {
    sorted = indices;
    std::sort(sorted.begin(), sorted.end());
    sorted.erase(std::unique(sorted.begin(), sorted.end()), sorted.end());
    Joins(cloud, sorted, near, joins);
  }
  const std::vector<int>& pixels = sorted.empty() ? indices : sorted;
  auto at = [&cloud](int pixel) { return cloud[static_cast<std::size_t>(pixel)]; };
  /* Runs: maximal stretches of a row in which each pixel's left neighbour is a candidate and
     near it. A run is one union-find node (roots are each set's first run); it joins a run of
     the row above when a pixel of their common columns is near the pixel above it (tried from
     the left until one is). The components are those of the pixel graph whose edges join near
     left and upper neighbours, with one near test per pixel and few per pair of runs. */
  thread_local std::vector<Run> runs;  // kept between calls
  thread_local std::vector<int> parent;
  runs.clear(), parent.clear();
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
    /* Joined pixels are adjacent, so the run ends at the row's end at the latest. */
    const std::size_t end = NextBreak(joins, k + 1, std::min(n, k + static_cast<std::size_t>(row_end - first)));
    const int last = pixels[end - 1];
    const int node = static_cast<int>(runs.size());
    runs.push_back(Run{first, last, k});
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
     storage (a noisy band has thousands of specks), each with its pixels in image order. The
     depths are summed only for those whose size alone does not settle it, run by run in their
     order (the sums a pass over all runs would give). */
  std::vector<int> component(runs.size());
  std::vector<int> sizes;
  for (std::size_t k = 0; k < runs.size(); ++k) {
    const auto root = static_cast<std::size_t>(Root(parent, static_cast<int>(k)));
    if (root == k) component[k] = static_cast<int>(sizes.size()), sizes.push_back(0);
    const auto c = static_cast<std::size_t>(component[root]);
    component[k] = static_cast<int>(c);
    sizes[c] += runs[k].last - runs[k].first + 1;
  }
  std::vector<double> depth_sums(sizes.size(), 0.0);
  for (std::size_t k = 0; k < runs.size(); ++k) {
    const auto c = static_cast<std::size_t>(component[k]);
    if (!SizeDecidesLimits(sizes[c], params))
      depth_sums[c] += RunDepthSum(cloud, pixels.data() + runs[k].begin, static_cast<std::size_t>(runs[k].last - runs[k].first + 1));
  }
  std::vector<int> slot_of(sizes.size(), -1);
  std::vector<std::vector<int>> clusters;
  std::vector<int> filled;
  for (std::size_t c = 0; c < sizes.size(); ++c) {
    if (!WithinSizeLimits(sizes[c], depth_sums[c], params)) continue;
    slot_of[c] = static_cast<int>(clusters.size());
    clusters.emplace_back(static_cast<std::size_t>(sizes[c]));
    filled.push_back(0);
  }
  for (std::size_t k = 0; k < runs.size(); ++k) {
    const int s = slot_of[static_cast<std::size_t>(component[k])];
    if (s < 0) continue;
    int* out = clusters[static_cast<std::size_t>(s)].data() + filled[static_cast<std::size_t>(s)];
    const int count = runs[k].last - runs[k].first + 1;
    for (int j = 0; j < count; ++j) out[j] = runs[k].first + j;
    filled[static_cast<std::size_t>(s)] += count;
  }
  return clusters;
}

}  // namespace sati::perception::internal
