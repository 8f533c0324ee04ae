#include "sati/perception/convex_outline.h"

#include <algorithm>
#include <array>
#include <limits>
#include <stdexcept>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif
#include "cpu_features.h"
#if defined(SATI_HAVE_AVX2)
#include <immintrin.h>
#endif

#include <Eigen/Geometry>

namespace sati::perception {
namespace {

/* A point that can be a hull vertex, with its index in the input. */
struct Candidate {
  double x, y;
  std::size_t index;
};

/* The orientation of (o, a, b): > 0 when b is left of o -> a. */
double Cross(const Candidate& o, const Candidate& a, const Candidate& b) {
  return (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x);
}

/* The first index of the largest x, x + y, y, y - x, -x, -x - y, -y and x - y of the n points
   xy (interleaved), by the scan of the definition: a point takes direction d when it beats the
   best so far (a negated key's first maximum is the first minimum of the key). */
std::array<std::size_t, 8> ScanExtremes(const double* xy, std::size_t n) {
  std::array<std::size_t, 8> arg{};
  const auto keys = [xy](std::size_t i) {
    const double x = xy[2 * i], y = xy[2 * i + 1];
    return std::array<double, 4>{x, x + y, y, y - x};
  };
  std::array<double, 4> hi = keys(0), lo = hi;
  for (std::size_t i = 1; i < n; ++i) {
    const std::array<double, 4> k = keys(i);
    for (int d = 0; d < 4; ++d) {
      if (k[d] > hi[d]) hi[d] = k[d], arg[d] = i;
      if (k[d] < lo[d]) lo[d] = k[d], arg[d + 4] = i;
    }
  }
  return arg;
}

#if defined(__SSE2__)
/* (x + y, y - x) of p = (x, y). */
inline __m128d DiagonalKeys(__m128d p) {
  const __m128d q = _mm_shuffle_pd(p, p, 1);  // (y, x)
  return _mm_move_sd(_mm_sub_pd(p, q), _mm_add_pd(p, q));
}

/* Largest and smallest (x, y) and (x + y, y - x) over some points. */
struct KeyBounds {
  __m128d hi1, lo1, hi2, lo2;
};

KeyBounds BoundsOf(const double* xy, std::size_t begin, std::size_t end, __m128d& nan) {
  const __m128d p = _mm_loadu_pd(xy + 2 * begin), k = DiagonalKeys(p);
  KeyBounds b{p, p, k, k};
  for (std::size_t i = begin + 1; i < end; ++i) {
    const __m128d p = _mm_loadu_pd(xy + 2 * i), k = DiagonalKeys(p);
    b.hi1 = _mm_max_pd(b.hi1, p), b.lo1 = _mm_min_pd(b.lo1, p), b.hi2 = _mm_max_pd(b.hi2, k), b.lo2 = _mm_min_pd(b.lo2, k);
    nan = _mm_or_pd(nan, _mm_cmpunord_pd(p, p));
  }
  return b;
}

#if defined(SATI_HAVE_AVX2)
/* DiagonalKeys of two points: (x0 + y0, y0 - x0, x1 + y1, y1 - x1). */
__attribute__((target("avx2"))) inline __m256d DiagonalKeys2(__m256d p) {
  const __m256d q = _mm256_permute_pd(p, 0x5);
  return _mm256_blend_pd(_mm256_sub_pd(p, q), _mm256_add_pd(p, q), 0x5);
}

/* The larger (or smaller) of the two points' halves of a. */
__attribute__((target("avx2"))) inline __m128d MaxHalves(__m256d a) {
  return _mm_max_pd(_mm256_castpd256_pd128(a), _mm256_extractf128_pd(a, 1));
}
__attribute__((target("avx2"))) inline __m128d MinHalves(__m256d a) {
  return _mm_min_pd(_mm256_castpd256_pd128(a), _mm256_extractf128_pd(a, 1));
}

/* BoundsOf, two points at a time (max and min are exact: the same bounds). */
__attribute__((target("avx2"))) KeyBounds BoundsOf2(const double* xy, std::size_t begin, std::size_t end, __m128d& nan) {
  if (end - begin < 2) return BoundsOf(xy, begin, end, nan);
  __m256d hi1 = _mm256_loadu_pd(xy + 2 * begin), lo1 = hi1, hi2 = DiagonalKeys2(hi1), lo2 = hi2;
  __m256d bad = _mm256_cmp_pd(hi1, hi1, _CMP_UNORD_Q);
  std::size_t i = begin + 2;
  for (; i + 2 <= end; i += 2) {
    const __m256d p = _mm256_loadu_pd(xy + 2 * i), k = DiagonalKeys2(p);
    hi1 = _mm256_max_pd(hi1, p), lo1 = _mm256_min_pd(lo1, p), hi2 = _mm256_max_pd(hi2, k), lo2 = _mm256_min_pd(lo2, k);
    bad = _mm256_or_pd(bad, _mm256_cmp_pd(p, p, _CMP_UNORD_Q));
  }
  KeyBounds b{MaxHalves(hi1), MinHalves(lo1), MaxHalves(hi2), MinHalves(lo2)};
  nan = _mm_or_pd(nan, _mm_or_pd(_mm256_castpd256_pd128(bad), _mm256_extractf128_pd(bad, 1)));
  if (i < end) {
    const KeyBounds t = BoundsOf(xy, i, end, nan);
    b = {_mm_max_pd(b.hi1, t.hi1), _mm_min_pd(b.lo1, t.lo1), _mm_max_pd(b.hi2, t.hi2), _mm_min_pd(b.lo2, t.lo2)};
  }
  return b;
}
#endif

/* Bit d set when b reaches extreme d of all: x, x + y, y, y - x, then their minima. */
unsigned Reached(const KeyBounds& b, const KeyBounds& all) {
  const unsigned h1 = _mm_movemask_pd(_mm_cmpeq_pd(b.hi1, all.hi1)), h2 = _mm_movemask_pd(_mm_cmpeq_pd(b.hi2, all.hi2));
  const unsigned l1 = _mm_movemask_pd(_mm_cmpeq_pd(b.lo1, all.lo1)), l2 = _mm_movemask_pd(_mm_cmpeq_pd(b.lo2, all.lo2));
  return (h1 & 1) | (h2 & 1) << 1 | (h1 & 2) << 1 | (h2 & 2) << 2 |
         ((l1 & 1) | (l2 & 1) << 1 | (l1 & 2) << 1 | (l2 & 2) << 2) << 4;
}

/* ScanExtremes' indices. Without NaN, the same as: the extremes per block of points and of
   all, then the first point reaching each in the first block that reaches it (the points
   before it all fall short). */
std::array<std::size_t, 8> Extremes(const double* xy, std::size_t n) {
  constexpr std::size_t kBlock = 64;
  thread_local std::vector<KeyBounds> blocks;
  blocks.clear();
  __m128d nan = _mm_setzero_pd();
#if defined(SATI_HAVE_AVX2)
  if (internal::CpuHasAvx2())
    for (std::size_t b = 0; b < n; b += kBlock) blocks.push_back(BoundsOf2(xy, b, std::min(n, b + kBlock), nan));
  else
#endif
    for (std::size_t b = 0; b < n; b += kBlock) blocks.push_back(BoundsOf(xy, b, std::min(n, b + kBlock), nan));
  if (_mm_movemask_pd(nan) != 0) return ScanExtremes(xy, n);
  std::array<std::size_t, 8> arg{};
  KeyBounds all = blocks.front();
  for (const KeyBounds& b : blocks)
    all = {_mm_max_pd(all.hi1, b.hi1), _mm_min_pd(all.lo1, b.lo1), _mm_max_pd(all.hi2, b.hi2), _mm_min_pd(all.lo2, b.lo2)};
  unsigned found = 0;
  for (std::size_t b = 0; b < blocks.size() && found != 0xFF; ++b) {
    const unsigned in_block = Reached(blocks[b], all) & ~found;
    for (std::size_t i = b * kBlock; in_block & ~found; ++i) {
      const __m128d p = _mm_loadu_pd(xy + 2 * i), k = DiagonalKeys(p);
      const unsigned fresh = Reached({p, p, k, k}, all) & in_block & ~found;
      for (unsigned f = fresh; f != 0; f &= f - 1) arg[__builtin_ctz(f)] = i;
      found |= fresh;
    }
  }
  return arg;
}
#else
std::array<std::size_t, 8> Extremes(const double* xy, std::size_t n) { return ScanExtremes(xy, n); }
#endif

/* The edges of a convex counter-clockwise polygon: p is strictly inside when every
   (ex, ey) x (p - o) > 0, as Cross computes it (a NaN one counts as inside, as in Cross(...) <= 0
   being false). No fused multiply-add anywhere (the build and target("avx2") have none): the
   products round as in Cross. */
struct Edges {
  std::size_t count = 0;
  double ox[8], oy[8], ex[8], ey[8];
};

/* Whether the point (x, y) is strictly inside edges. */
bool StrictlyInside(double x, double y, const Edges& e) {
  bool inside = true;
  for (std::size_t k = 0; k < e.count; ++k) inside &= !(e.ex[k] * (y - e.oy[k]) - e.ey[k] * (x - e.ox[k]) <= 0);
  return inside;
}

/* Writes point i of xy to out[kept]; returns the count past it when keep, else kept (the
   next point overwrites it): no branch on a coin-toss condition. */
inline std::size_t Emit(const double* xy, std::size_t i, bool keep, Candidate* out, std::size_t kept) {
  out[kept] = {xy[2 * i], xy[2 * i + 1], i};
  return kept + keep;
}

/* Writes to out the points of xy[2 * begin, 2 * n) (interleaved) that are not strictly inside
   edges, in order, from out[kept]; returns the new count. Each point is written and the count
   moves past it only when kept. */
std::size_t KeepOutside1(const double* xy, std::size_t begin, std::size_t n, const Edges& e, Candidate* out, std::size_t kept) {
  for (std::size_t i = begin; i < n; ++i) {
    kept = Emit(xy, i, !StrictlyInside(xy[2 * i], xy[2 * i + 1], e), out, kept);
  }
  return kept;
}

#if defined(__SSE2__)
/* KeepOutside1 over all n points, two at a time. */
std::size_t KeepOutside2(const double* xy, std::size_t n, const Edges& e, Candidate* out) {
  std::size_t kept = 0, i = 0;
  for (; i + 2 <= n; i += 2) {
    const __m128d p0 = _mm_loadu_pd(xy + 2 * i), p1 = _mm_loadu_pd(xy + 2 * i + 2);
    const __m128d x = _mm_unpacklo_pd(p0, p1), y = _mm_unpackhi_pd(p0, p1);
    __m128d inside = _mm_castsi128_pd(_mm_set1_epi32(-1));
    for (std::size_t k = 0; k < e.count; ++k) {
      const __m128d c = _mm_sub_pd(_mm_mul_pd(_mm_load1_pd(e.ex + k), _mm_sub_pd(y, _mm_load1_pd(e.oy + k))),
                                   _mm_mul_pd(_mm_load1_pd(e.ey + k), _mm_sub_pd(x, _mm_load1_pd(e.ox + k))));
      inside = _mm_and_pd(inside, _mm_cmpnle_pd(c, _mm_setzero_pd()));
    }
    const int mask = _mm_movemask_pd(inside);
    if (mask == 3) continue;  // most points: both inside
    kept = Emit(xy, i, (mask & 1) == 0, out, kept);
    kept = Emit(xy, i + 1, (mask & 2) == 0, out, kept);
  }
  return KeepOutside1(xy, i, n, e, out, kept);
}
#endif

#if defined(SATI_HAVE_AVX2)
/* The x and y of points i, i + 2, i + 1 and i + 3 of xy (point i + j in lane (j & 1) * 2 + j / 2). */
__attribute__((target("avx2"))) inline void Load4(const double* xy, std::size_t i, __m256d& x, __m256d& y) {
  const __m256d a = _mm256_loadu_pd(xy + 2 * i), b = _mm256_loadu_pd(xy + 2 * i + 4);
  x = _mm256_unpacklo_pd(a, b), y = _mm256_unpackhi_pd(a, b);
}

/* Whether (x, y) is strictly left of edge (o, o + (ex, ey)) per lane, as StrictlyInside tests it. */
__attribute__((target("avx2"))) inline __m256d Left4(__m256d x, __m256d y, __m256d ox, __m256d oy, __m256d ex, __m256d ey) {
  const __m256d c = _mm256_sub_pd(_mm256_mul_pd(ex, _mm256_sub_pd(y, oy)), _mm256_mul_pd(ey, _mm256_sub_pd(x, ox)));
  return _mm256_cmp_pd(c, _mm256_setzero_pd(), _CMP_NLE_UQ);
}

/* Emits points i .. i + 3 of xy not inside by mask (lanes as Load4's). */
__attribute__((target("avx2"))) inline std::size_t Emit4(const double* xy, std::size_t i, int mask, Candidate* out, std::size_t kept) {
  if (mask == 0xF) return kept;  // most points: all four inside
  for (std::size_t j = 0; j < 4; ++j) kept = Emit(xy, i + j, (mask >> ((j & 1) << 1 | j >> 1) & 1) == 0, out, kept);
  return kept;
}

/* KeepOutside1 over all n points, eight (two groups of four sharing each edge) and then four at a time. */
__attribute__((target("avx2"))) std::size_t KeepOutside4(const double* xy, std::size_t n, const Edges& e, Candidate* out) {
  std::size_t kept = 0, i = 0;
  const __m256d all = _mm256_castsi256_pd(_mm256_set1_epi32(-1));
  for (; i + 8 <= n; i += 8) {
    __m256d x0, y0, x1, y1;
    Load4(xy, i, x0, y0), Load4(xy, i + 4, x1, y1);
    __m256d in0 = all, in1 = all;
    for (std::size_t k = 0; k < e.count; ++k) {
      const __m256d ox = _mm256_broadcast_sd(e.ox + k), oy = _mm256_broadcast_sd(e.oy + k);
      const __m256d ex = _mm256_broadcast_sd(e.ex + k), ey = _mm256_broadcast_sd(e.ey + k);
      in0 = _mm256_and_pd(in0, Left4(x0, y0, ox, oy, ex, ey)), in1 = _mm256_and_pd(in1, Left4(x1, y1, ox, oy, ex, ey));
    }
    kept = Emit4(xy, i, _mm256_movemask_pd(in0), out, kept);
    kept = Emit4(xy, i + 4, _mm256_movemask_pd(in1), out, kept);
  }
  for (; i + 4 <= n; i += 4) {
    __m256d x, y, in = all;
    Load4(xy, i, x, y);
    for (std::size_t k = 0; k < e.count; ++k)
      in = _mm256_and_pd(in, Left4(x, y, _mm256_broadcast_sd(e.ox + k), _mm256_broadcast_sd(e.oy + k),
                                   _mm256_broadcast_sd(e.ex + k), _mm256_broadcast_sd(e.ey + k)));
    kept = Emit4(xy, i, _mm256_movemask_pd(in), out, kept);
  }
  return KeepOutside1(xy, i, n, e, out, kept);
}
#endif

/* KeepOutside1 over all n points, on the widest vectors this CPU has. */
std::size_t KeepOutside(const double* xy, std::size_t n, const Edges& e, Candidate* out) {
#if defined(SATI_HAVE_AVX2)
  if (internal::CpuHasAvx2()) return KeepOutside4(xy, n, e, out);
#endif
#if defined(__SSE2__)
  return KeepOutside2(xy, n, e, out);
#else
  return KeepOutside1(xy, 0, n, e, out, 0);
#endif
}

/* The points of pts that can be hull vertices (Akl-Toussaint), in input order: all but those
   strictly inside the polygon of the first point of largest x, x + y, y, y - x, -x, -x - y, -y
   and x - y (the directions (1, 0), (1, 1), ... in angular order: a convex, counter-clockwise
   polygon), written to out (room for pts.size()); returns how many. */
std::size_t HullCandidates(const std::vector<Eigen::Vector2d>& pts, Candidate* out) {
  static_assert(sizeof(Eigen::Vector2d) == 2 * sizeof(double), "Vector2d is two packed doubles");
  const double* xy = pts.front().data();
  std::array<Eigen::Vector2d, 8> poly;
  std::size_t m = 0;
  for (std::size_t e : Extremes(xy, pts.size())) {
    const Eigen::Vector2d& extreme = pts[e];
    if (m == 0 || (extreme - poly[m - 1]).squaredNorm() > 0) poly[m++] = extreme;
  }
  if (m < 3) {  // a segment or a point: no inside
    for (std::size_t i = 0; i < pts.size(); ++i) out[i] = {pts[i].x(), pts[i].y(), i};
    return pts.size();
  }
  Edges edges;
  edges.count = m;
  for (std::size_t i = 0; i < m; ++i) {
    const Eigen::Vector2d &o = poly[i], &a = poly[i + 1 == m ? 0 : i + 1];
    edges.ox[i] = o.x(), edges.oy[i] = o.y(), edges.ex[i] = a.x() - o.x(), edges.ey[i] = a.y() - o.y();
  }
  return KeepOutside(xy, pts.size(), edges, out);
}

}  // namespace

std::vector<std::size_t> ConvexHull2d(const std::vector<Eigen::Vector2d>& pts) {
  if (pts.empty()) return {};
  /* Kept between calls: no allocation per frame. */
  thread_local std::vector<Candidate> kept;
  thread_local std::vector<std::size_t> chain;
  if (kept.size() < pts.size()) kept.resize(pts.size());
  const std::size_t count = HullCandidates(pts, kept.data());
  const auto first = kept.begin(), last = first + static_cast<std::ptrdiff_t>(count);
  std::sort(first, last, [](const Candidate& p, const Candidate& q) {
    return p.x < q.x || (p.x == q.x && (p.y < q.y || (p.y == q.y && p.index < q.index)));
  });
  std::vector<std::size_t> hull;
  if (count < 3) {
    for (auto it = first; it != last; ++it) hull.push_back(it->index);
    return hull;
  }
  /* Andrew's monotone chain over the sorted candidates: positions in kept. */
  if (chain.size() < 2 * count) chain.resize(2 * count);
  std::size_t k = 0;
  auto turns_left = [&](std::size_t c) { return Cross(kept[chain[k - 2]], kept[chain[k - 1]], kept[c]) > 0; };
  for (std::size_t i = 0; i < count; ++i) {  // lower chain
    while (k >= 2 && !turns_left(i)) --k;
    chain[k++] = i;
  }
  for (std::size_t i = count - 1, t = k + 1; i > 0; --i) {  // upper chain
    while (k >= t && !turns_left(i - 1)) --k;
    chain[k++] = i - 1;
  }
  hull.reserve(k - 1);
  for (std::size_t i = 0; i + 1 < k; ++i) hull.push_back(kept[chain[i]].index);
  return hull;
}

std::vector<Eigen::Vector3d> PlaneConvexHull(const pcl::PointCloud<pcl::PointXYZ>& points, const Eigen::Vector4d& plane) {
  const Eigen::Vector3d n = plane.head<3>();
  /* An orthonormal basis (u, v) of the plane with u x v = n: counter-clockwise in (u, v) is
     counter-clockwise about n. */
  const Eigen::Vector3d u = n.unitOrthogonal(), v = n.cross(u);
  /* Kept between calls: thousands of points per call, no page faults per frame. */
  thread_local std::vector<Eigen::Vector3d> projected;
  thread_local std::vector<Eigen::Vector2d> uv;
  projected.clear(), uv.clear();
  projected.reserve(points.size()), uv.reserve(points.size());
  double magnitude = 0.0;
  for (const auto& pt : points.points) {
    const Eigen::Vector3d p = pt.getVector3fMap().cast<double>();
    const Eigen::Vector3d q = (p - (n.dot(p) + plane[3]) * n).cast<float>().cast<double>();
    projected.push_back(q);
    uv.emplace_back(q.dot(u), q.dot(v));
    magnitude = std::max(magnitude, q.cwiseAbs().maxCoeff());
  }
  std::vector<Eigen::Vector3d> hull;
  if (projected.size() < 3) return hull;
  const std::vector<std::size_t> vertices = ConvexHull2d(uv);
  /* The float projections of collinear points stray from their line by up to their rounding:
     a polygon no wider than a few roundings is a line. */
  double area = 0.0, perimeter = 0.0;
  for (std::size_t i = 0; i < vertices.size(); ++i) {
    const Eigen::Vector2d& a = uv[vertices[i]];
    const Eigen::Vector2d& b = uv[vertices[(i + 1) % vertices.size()]];
    area += a.x() * b.y() - a.y() * b.x(), perimeter += (b - a).norm();
  }
  const double rounding = 8.0 * std::numeric_limits<float>::epsilon() * magnitude;
  if (vertices.size() < 3 || 0.5 * area <= rounding * perimeter) return hull;
  for (std::size_t i : vertices) hull.push_back(projected[i]);
  return hull;
}

ConvexOutline::ConvexOutline(const std::vector<Eigen::Vector3d>& hull, const Eigen::Vector3d& normal) {
  if (hull.size() < 3) throw std::invalid_argument("ConvexOutline needs a hull of >= 3 vertices");
  /* Shoelace area about the normal: negative for a clockwise hull, whose inward side is the
     other one. */
  double area = 0.0;
  for (std::size_t i = 0; i < hull.size(); ++i) area += hull[i].cross(hull[(i + 1) % hull.size()]).dot(normal);
  const double side = area < 0 ? -1.0 : 1.0;
  for (std::size_t i = 0; i < hull.size(); ++i) {
    const Eigen::Vector3d& a = hull[i];
    const Eigen::Vector3d& b = hull[(i + 1) % hull.size()];
    inward_.push_back(side * normal.cross(b - a));
    origin_.push_back(a);
  }
}

bool ConvexOutline::Contains(const Eigen::Vector3d& p) const {
  for (std::size_t e = 0; e < inward_.size(); ++e)
    if (inward_[e].dot(p - origin_[e]) < 0) return false;
  return true;
}

}  // namespace sati::perception
