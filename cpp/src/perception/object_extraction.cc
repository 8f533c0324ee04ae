#include "sati/perception/object_extraction.h"

#include <algorithm>
#include <cstddef>
#include <limits>
#include <stdexcept>

#include "organized_clustering.h"
#if defined(__SSE2__)
#include <xmmintrin.h>
#endif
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

/* The first point with finite x, y and z among points [begin, end) of cloud (end if none), and
   the last (begin - 1 if none). Packed triples are read four points (three 16-byte loads) at a
   time with SSE2: a value v is finite when v - v == 0 (inf - inf and NaN - NaN are NaN). */
std::ptrdiff_t FirstFinite(const PointView& cloud, std::ptrdiff_t begin, std::ptrdiff_t end) {
  std::ptrdiff_t i = begin;
#if defined(__SSE2__)
  if (cloud.stride_bytes() == 12) {
    const __m128 zero = _mm_setzero_ps();
    for (; i + 4 <= end; i += 4) {
      const float* p = reinterpret_cast<const float*>(cloud.bytes(static_cast<std::size_t>(i)));
      unsigned bits = 0;
      for (int k = 0; k < 3; ++k) {
        const __m128 v = _mm_loadu_ps(p + 4 * k);
        bits |= static_cast<unsigned>(_mm_movemask_ps(_mm_cmpeq_ps(_mm_sub_ps(v, v), zero))) << (4 * k);
      }
      const unsigned whole = bits & (bits >> 1) & (bits >> 2) & 0x249u;  // x, y, z of point j at bits 3j..3j+2
      if (whole != 0) return i + __builtin_ctz(whole) / 3;
    }
  }
#endif
  for (; i < end; ++i)
    if (cloud.Finite(static_cast<std::size_t>(i))) return i;
  return end;
}

std::ptrdiff_t LastFinite(const PointView& cloud, std::ptrdiff_t begin, std::ptrdiff_t end) {
  std::ptrdiff_t i = end;
#if defined(__SSE2__)
  if (cloud.stride_bytes() == 12) {
    const __m128 zero = _mm_setzero_ps();
    for (; i - 4 >= begin; i -= 4) {
      const float* p = reinterpret_cast<const float*>(cloud.bytes(static_cast<std::size_t>(i - 4)));
      unsigned bits = 0;
      for (int k = 0; k < 3; ++k) {
        const __m128 v = _mm_loadu_ps(p + 4 * k);
        bits |= static_cast<unsigned>(_mm_movemask_ps(_mm_cmpeq_ps(_mm_sub_ps(v, v), zero))) << (4 * k);
      }
      const unsigned whole = bits & (bits >> 1) & (bits >> 2) & 0x249u;
      if (whole != 0) return i - 4 + (31 - __builtin_clz(whole)) / 3;
    }
  }
#endif
  for (; i > begin; --i)
    if (cloud.Finite(static_cast<std::size_t>(i - 1))) return i - 1;
  return begin - 1;
}

/* The bounding rows and columns of some pixels of an image. */
struct PixelBounds {
  int rmin, rmax, cmin, cmax;
};

/* Whether pixels[0, n) ascend (four comparisons at a time with SSE2). */
bool Ascending(const int* pixels, std::size_t n) {
  std::size_t k = 0;
#if defined(__SSE2__)
  __m128i descents = _mm_setzero_si128();
  for (; k + 5 <= n; k += 4)
    descents = _mm_or_si128(descents, _mm_cmpgt_epi32(_mm_loadu_si128(reinterpret_cast<const __m128i*>(pixels + k)),
                                                      _mm_loadu_si128(reinterpret_cast<const __m128i*>(pixels + k + 1))));
  if (_mm_movemask_epi8(descents) != 0) return false;
#endif
  for (; k + 1 < n; ++k)
    if (pixels[k] > pixels[k + 1]) return false;
  return true;
}

/* The bounding rows and columns of pixels (row-major indices into an image width wide; not
   empty). Ascending pixels (as ClusterObjects gives them): the rows are the first's and the
   last's, and each row's extreme columns those at the ends of its run, found by galloping (a
   few reads per row instead of one per pixel). Otherwise every pixel is read. */
PixelBounds ImageBounds(const std::vector<int>& pixels, int width) {
  const std::size_t n = pixels.size();
  PixelBounds b{pixels.front() / width, pixels.back() / width, width, -1};
  if (!Ascending(pixels.data(), n)) {
    b.rmin = std::numeric_limits<int>::max(), b.rmax = -1;
    for (int i : pixels) {
      const int r = i / width, c = i - r * width;
      b.rmin = std::min(b.rmin, r), b.rmax = std::max(b.rmax, r), b.cmin = std::min(b.cmin, c), b.cmax = std::max(b.cmax, c);
    }
    return b;
  }
  for (std::size_t pos = 0; pos < n;) {
    const int r = pixels[pos] / width, row_end = (r + 1) * width;
    /* The run of row r is [pos, end): pixels[lo] is in it, pixels[hi] (hi < n) is not. */
    std::size_t lo = pos, hi = pos + 1;
    for (std::size_t step = 2; hi < n && pixels[hi] < row_end; step *= 2) lo = hi, hi = pos + step;
    const auto first = pixels.begin() + static_cast<std::ptrdiff_t>(lo + 1);
    const auto last = pixels.begin() + static_cast<std::ptrdiff_t>(std::min(hi, n));
    const std::size_t end = static_cast<std::size_t>(std::lower_bound(first, last, row_end) - pixels.begin());
    b.cmin = std::min(b.cmin, pixels[pos] - r * width), b.cmax = std::max(b.cmax, pixels[end - 1] - r * width);
    pos = end;
  }
  return b;
}

/* The valid region of an organized cloud (the bounding rows and columns of its finite points:
   the first and last rows with one, the least and greatest column with one in those rows) and
   which of its sides are the field of view's edge, each read from the image only when first
   needed. Whether a cluster is near a side is first decided from the rows and columns between
   it and that side (a row with a finite point there rules it out: the sky above a table, or a
   stereo camera's blind columns, are then never read). */
class ValidRegion {
 public:
  enum Side { kTop, kBottom, kLeft, kRight };

  ValidRegion(const PointView& cloud, int margin)
      : cloud_(cloud), width_(static_cast<int>(cloud.width())), height_(static_cast<int>(cloud.height())),
        margin_(margin), bottom_empty_(height_) {}

  /* Whether pixels with these bounds come within margin of a side that is the view's edge. */
  bool Cut(const PixelBounds& b) {
    BoundColumns((b.rmin + b.rmax) / 2);
    return (NearTop(b.rmin) && Edge(kTop)) || (NearBottom(b.rmax) && Edge(kBottom)) ||
           (b.cmin - c0_hi_ < margin_ && b.cmin - C0() < margin_ && Edge(kLeft)) ||
           (c1_lo_ - b.cmax < margin_ && C1() - b.cmax < margin_ && Edge(kRight));
  }

  /* A side is the field of view's edge when its outermost margin lines are finite along at
     least a third of it (a sensor's border cuts through the scene; a ragged border leaves
     holes in its very last line); lines holding only an object's outline, with nothing behind
     it within range, are the object's own edge. */
  bool Edge(Side side) {
    if (edge_[side] < 0) {
      const bool rows = side == kTop || side == kBottom;
      const int r0 = R0(), r1 = R1(), c0 = C0(), c1 = C1();
      const int first = side == kTop ? r0 : side == kBottom ? r1 : side == kLeft ? c0 : c1;
      const int step = side == kTop || side == kLeft ? 1 : -1;
      const int lo = rows ? c0 : r0, hi = rows ? c1 : r1;
      int hits = 0;
      for (int k = lo; k <= hi; ++k) {
        bool any = false;
        for (int m = 0; m < margin_ && !any; ++m) {
          const int line = first + step * m;
          if (line < (rows ? r0 : c0) || line > (rows ? r1 : c1)) break;
          any = cloud_.Finite(static_cast<std::size_t>(rows ? At(line, k) : At(k, line)));
        }
        hits += any;
      }
      edge_[side] = 3 * hits >= hi - lo + 1 ? 1 : 0;
    }
    return edge_[side] == 1;
  }

 private:
  std::ptrdiff_t At(int r, int c) const { return static_cast<std::ptrdiff_t>(r) * width_ + c; }
  bool RowHas(int r) const { return FirstFinite(cloud_, At(r, 0), At(r, width_)) < At(r, width_); }

  /* A row r with a finite point, seen by a scan. */
  void SawRow(int r) { top_hit_ = std::min(top_hit_, r), bottom_hit_ = std::max(bottom_hit_, r); }

  /* rmin - r0 < margin, i.e. no row up to rmin - margin has a finite point (scanned from there
     upwards: the first such row settles it). With no finite point at all no side is an edge,
     so the answer then does not matter. */
  bool NearTop(int rmin) {
    if (r0_ >= 0) return rmin - r0_ < margin_;
    const int t = std::min(rmin - margin_, height_ - 1);
    if (top_hit_ <= t) return false;
    for (int r = t; r >= top_empty_; --r)
      if (RowHas(r)) return SawRow(r), false;
    top_empty_ = std::max(top_empty_, t + 1);
    return true;
  }
  /* r1 - rmax < margin, likewise from rmax + margin downwards. */
  bool NearBottom(int rmax) {
    if (r1_ >= 0) return r1_ - rmax < margin_;
    const int t = std::max(rmax + margin_, 0);
    if (bottom_hit_ >= t) return false;
    for (int r = t; r < bottom_empty_; ++r)
      if (RowHas(r)) return SawRow(r), false;
    bottom_empty_ = std::min(bottom_empty_, t);
    return true;
  }

  /* The bounding rows: the first row with a finite point (at most the last row), the last one
     (at least the first); rows known to be empty are not read again. */
  int R0() {
    if (r0_ < 0) {
      int r = std::min(top_empty_, height_ - 1);
      while (r < height_ - 1 && r != top_hit_ && !RowHas(r)) ++r;
      r0_ = r;
    }
    return r0_;
  }
  int R1() {
    if (r1_ < 0) {
      const int r0 = R0();
      int r = std::max(bottom_empty_ - 1, r0);
      while (r > r0 && r != bottom_hit_ && !RowHas(r)) --r;
      r1_ = r;
    }
    return r1_;
  }

  /* Bounds on the columns from row r, when it has a finite point (it then lies in r0..r1):
     c0 <= c0_hi_, c1 >= c1_lo_. */
  void BoundColumns(int r) {
    if (r < 0 || r >= height_) return;
    const std::ptrdiff_t first = FirstFinite(cloud_, At(r, 0), At(r, width_));
    if (first == At(r, width_)) return;
    SawRow(r);
    c0_hi_ = std::min(c0_hi_, static_cast<int>(first - At(r, 0)));
    c1_lo_ = std::max(c1_lo_, static_cast<int>(LastFinite(cloud_, At(r, 0), At(r, width_)) - At(r, 0)));
  }

  /* The bounding columns: the least and greatest column with a finite point in rows r0..r1,
     each row read from its ends inwards only as far as the best found so far (rows are
     contiguous in memory, columns are not); the last column when there is none. */
  void FindColumns() {
    if (c0_ >= 0) return;
    int c0 = width_, c1 = -1;
    for (int r = R0(), r1 = R1(); r <= r1; ++r) {
      const std::ptrdiff_t first = FirstFinite(cloud_, At(r, 0), At(r, c0));
      if (first < At(r, c0)) c0 = static_cast<int>(first - At(r, 0));
      const std::ptrdiff_t last = LastFinite(cloud_, At(r, c1 + 1), At(r, width_));
      if (last >= At(r, c1 + 1)) c1 = static_cast<int>(last - At(r, 0));
    }
    if (c1 < 0) c0 = c1 = width_ - 1;
    c0_ = c0, c1_ = c1;
  }
  int C0() { return FindColumns(), c0_; }
  int C1() { return FindColumns(), c1_; }

  const PointView& cloud_;
  const int width_, height_, margin_;
  int r0_ = -1, r1_ = -1, c0_ = -1, c1_ = -1;  // -1: not found yet
  int top_empty_ = 0, bottom_empty_;            // rows [0, top_empty_) and [bottom_empty_, height) have no finite point
  int top_hit_ = std::numeric_limits<int>::max(), bottom_hit_ = -1;  // rows known to have one
  int c0_hi_ = std::numeric_limits<int>::max(), c1_lo_ = -1;
  int edge_[4] = {-1, -1, -1, -1};  // unknown, no, yes
};

}  // namespace

std::vector<std::vector<int>> DropCutByImageEdge(const PointView& cloud, std::vector<std::vector<int>> clusters,
                                                 int margin) {
  if (margin <= 0 || clusters.empty() || !cloud.isOrganized()) return clusters;
  ValidRegion region(cloud, margin);
  /* Each side's test is monotone in the row or the column, so a cluster has a pixel near an
     edge exactly when its bounding rows and columns do (an empty cluster: any edge). */
  std::vector<std::vector<int>> out;
  for (auto& cluster : clusters) {
    const bool cut = cluster.empty() ? region.Edge(ValidRegion::kTop) || region.Edge(ValidRegion::kBottom) ||
                                           region.Edge(ValidRegion::kLeft) || region.Edge(ValidRegion::kRight)
                                     : region.Cut(ImageBounds(cluster, static_cast<int>(cloud.width())));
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
