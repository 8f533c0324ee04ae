#pragma once
/* internal: the passes over an object's points that FitPseudo2dBox (oriented_box.cc) makes:
   their plane coordinates and heights, the occupied PCA cells, and the values its extent
   quantiles are selected from. With AVX-512 eight points at a time (box_passes_avx512.h), with
   AVX2 four, else one (chosen at run time, BoxUses); every path does the same double operations
   in the same order (no FMA) as Eigen's scalar expressions (p.dot(u) = (p0 u0 + p1 u1) + p2 u2,
   q.dot(a) = q0 a0 + q1 a1), so they give the same bits. */

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include <Eigen/Core>

#include "box_pass_data.h"
#include "box_passes_avx512.h"
#include "sati/perception/point_view.h"
#include "tail_selection.h"

namespace sati::perception::internal {

#if defined(SATI_HAVE_AVX2)
/* Project's loop, four points at a time; returns the number done (a multiple of 4). Each
   point is read as 8 + 4 bytes (never past its z). */
__attribute__((target("avx2"))) inline std::size_t Project4(const PointView& cloud, const int* idx,
                                                           std::size_t count, const PlaneFrame& f,
                                                           double min_height, Projection& out) {
  const __m256d u0 = _mm256_set1_pd(f.u.x()), u1 = _mm256_set1_pd(f.u.y()), u2 = _mm256_set1_pd(f.u.z());
  const __m256d v0 = _mm256_set1_pd(f.v.x()), v1 = _mm256_set1_pd(f.v.y()), v2 = _mm256_set1_pd(f.v.z());
  const __m256d n0 = _mm256_set1_pd(f.n.x()), n1 = _mm256_set1_pd(f.n.y()), n2 = _mm256_set1_pd(f.n.z());
  const __m256d dd = _mm256_set1_pd(f.d), floor_h = _mm256_set1_pd(min_height);
  const __m256d inf = _mm256_set1_pd(std::numeric_limits<double>::infinity());
  const __m256d neg_inf = _mm256_set1_pd(-std::numeric_limits<double>::infinity());
  __m256d lo_u = inf, lo_v = inf, hi_u = neg_inf, hi_v = neg_inf;
  /* Locals, not out's members: the stores below cannot then alias them. */
  double *const pu_out = out.u, *const pv_out = out.v, *const ph_out = out.h;
  const unsigned char* const base = cloud.bytes(0);
  const std::size_t stride = cloud.stride_bytes();
  std::size_t raised = 0, k = 0;
  for (; k + 4 <= count; k += 4) {
    const unsigned char* const b0 = base + static_cast<std::size_t>(idx[k]) * stride;
    const unsigned char* const b1 = base + static_cast<std::size_t>(idx[k + 1]) * stride;
    const unsigned char* const b2 = base + static_cast<std::size_t>(idx[k + 2]) * stride;
    const unsigned char* const b3 = base + static_cast<std::size_t>(idx[k + 3]) * stride;
    /* (x, y) of points 0, 1 | 2, 3 and their z: transposed into x, y, z lanes. */
    const __m128 xy01 = _mm_castpd_ps(_mm_loadh_pd(_mm_castsi128_pd(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(b0))),
                                                   reinterpret_cast<const double*>(b1)));
    const __m128 xy23 = _mm_castpd_ps(_mm_loadh_pd(_mm_castsi128_pd(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(b2))),
                                                   reinterpret_cast<const double*>(b3)));
    const __m128 z01 = _mm_unpacklo_ps(_mm_load_ss(reinterpret_cast<const float*>(b0 + 8)),
                                       _mm_load_ss(reinterpret_cast<const float*>(b1 + 8)));
    const __m128 z23 = _mm_unpacklo_ps(_mm_load_ss(reinterpret_cast<const float*>(b2 + 8)),
                                       _mm_load_ss(reinterpret_cast<const float*>(b3 + 8)));
    const __m256d x = _mm256_cvtps_pd(_mm_shuffle_ps(xy01, xy23, _MM_SHUFFLE(2, 0, 2, 0)));
    const __m256d y = _mm256_cvtps_pd(_mm_shuffle_ps(xy01, xy23, _MM_SHUFFLE(3, 1, 3, 1)));
    const __m256d z = _mm256_cvtps_pd(_mm_movelh_ps(z01, z23));
    const __m256d pu = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(x, u0), _mm256_mul_pd(y, u1)), _mm256_mul_pd(z, u2));
    const __m256d pv = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(x, v0), _mm256_mul_pd(y, v1)), _mm256_mul_pd(z, v2));
    const __m256d ph = _mm256_add_pd(
        _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(x, n0), _mm256_mul_pd(y, n1)), _mm256_mul_pd(z, n2)), dd);
    _mm256_storeu_pd(pu_out + k, pu), _mm256_storeu_pd(pv_out + k, pv), _mm256_storeu_pd(ph_out + k, ph);
    const __m256d up = _mm256_cmp_pd(ph, floor_h, _CMP_GE_OQ);
    raised += static_cast<std::size_t>(__builtin_popcount(static_cast<unsigned>(_mm256_movemask_pd(up))));
    lo_u = _mm256_min_pd(lo_u, _mm256_blendv_pd(inf, pu, up)), hi_u = _mm256_max_pd(hi_u, _mm256_blendv_pd(neg_inf, pu, up));
    lo_v = _mm256_min_pd(lo_v, _mm256_blendv_pd(inf, pv, up)), hi_v = _mm256_max_pd(hi_v, _mm256_blendv_pd(neg_inf, pv, up));
  }
  out.raised_count += raised;
  alignas(32) double lanes[4][4];
  _mm256_store_pd(lanes[0], lo_u), _mm256_store_pd(lanes[1], lo_v), _mm256_store_pd(lanes[2], hi_u),
      _mm256_store_pd(lanes[3], hi_v);
  for (int i = 0; i < 4; ++i) {
    out.raised_lo = out.raised_lo.cwiseMin(Eigen::Vector2d(lanes[0][i], lanes[1][i]));
    out.raised_hi = out.raised_hi.cwiseMax(Eigen::Vector2d(lanes[2][i], lanes[3][i]));
  }
  return k;
}
#endif

/* Projects the points indices[0, count) of cloud (out's arrays hold count values): exactly
   Eigen's p.dot(u), p.dot(v) and n.dot(p) + d of each point p (as double). */
inline void Project(const PointView& cloud, const std::vector<int>& indices, const PlaneFrame& f, double min_height,
                    Projection& out) {
  const double inf = std::numeric_limits<double>::infinity();
  out.raised_count = 0, out.raised_lo.setConstant(inf), out.raised_hi.setConstant(-inf);
  std::size_t k = 0;
#if defined(SATI_HAVE_AVX2)
  if (BoxUses(BoxSimd::kAvx512)) {
    Project8(cloud, indices.data(), indices.size(), f, min_height, out);
    return;
  }
  if (BoxUses(BoxSimd::kAvx2)) k = Project4(cloud, indices.data(), indices.size(), f, min_height, out);
#endif
  for (; k < indices.size(); ++k) {
    const Eigen::Vector3d p = cloud[static_cast<std::size_t>(indices[k])].cast<double>();
    const Eigen::Vector2d q(p.dot(f.u), p.dot(f.v));
    const double height = f.n.dot(p) + f.d;
    out.u[k] = q.x(), out.v[k] = q.y(), out.h[k] = height;
    if (height >= min_height) {
      ++out.raised_count;
      out.raised_lo = out.raised_lo.cwiseMin(q), out.raised_hi = out.raised_hi.cwiseMax(q);
    }
  }
}

#if defined(SATI_HAVE_AVX2)
/* MarkCells' loop, four points at a time; returns the number done. t / cell is taken as
   t * (1 / cell), whose truncation is t / cell's unless an integer lies within 1e-6 of it (the
   two differ by a few units in the last place): such lanes are divided exactly. */
__attribute__((target("avx2"))) inline std::size_t MarkCells4(const Projection& p, std::size_t count, double min_height,
                                                             const CellGrid& g) {
  const __m256d ox = _mm256_set1_pd(g.origin.x()), oy = _mm256_set1_pd(g.origin.y());
  const __m256d inv = _mm256_set1_pd(1.0 / g.cell), floor_h = _mm256_set1_pd(min_height);
  const __m256d near_lo = _mm256_set1_pd(1e-6), near_hi = _mm256_set1_pd(1.0 - 1e-6);
  const __m128i last_i = _mm_set1_epi32(static_cast<int>(g.nx - 1)), last_j = _mm_set1_epi32(static_cast<int>(g.ny - 1));
  const __m128i ny = _mm_set1_epi32(static_cast<int>(g.ny)), spare = _mm_set1_epi32(static_cast<int>(g.nx * g.ny));
  const __m256i even = _mm256_setr_epi32(0, 2, 4, 6, 0, 2, 4, 6);  // a 64-bit lane mask's low halves
  const double *const pu = p.u, *const pv = p.v, *const ph = p.h;
  std::uint8_t* const occupied = g.occupied;
  std::size_t k = 0;
  for (; k + 4 <= count; k += 4) {
    const __m256d tx = _mm256_sub_pd(_mm256_loadu_pd(pu + k), ox), ty = _mm256_sub_pd(_mm256_loadu_pd(pv + k), oy);
    const __m256d sx = _mm256_mul_pd(tx, inv), sy = _mm256_mul_pd(ty, inv);
    const __m256d fx = _mm256_sub_pd(sx, _mm256_round_pd(sx, _MM_FROUND_TO_ZERO | _MM_FROUND_NO_EXC));
    const __m256d fy = _mm256_sub_pd(sy, _mm256_round_pd(sy, _MM_FROUND_TO_ZERO | _MM_FROUND_NO_EXC));
    const __m256d near = _mm256_or_pd(_mm256_or_pd(_mm256_cmp_pd(fx, near_lo, _CMP_LT_OQ), _mm256_cmp_pd(fx, near_hi, _CMP_GT_OQ)),
                                      _mm256_or_pd(_mm256_cmp_pd(fy, near_lo, _CMP_LT_OQ), _mm256_cmp_pd(fy, near_hi, _CMP_GT_OQ)));
    const __m256d up = _mm256_cmp_pd(_mm256_loadu_pd(ph + k), floor_h, _CMP_GE_OQ);
    /* As min(last, size_t(s)) for s in (-2^31, 2^31): truncation, then the unsigned minimum
       (a negative index is a huge size_t); lanes below min_height go to the spare byte. */
    const __m128i i = _mm_min_epu32(last_i, _mm256_cvttpd_epi32(sx)), j = _mm_min_epu32(last_j, _mm256_cvttpd_epi32(sy));
    const __m128i cell = _mm_add_epi32(_mm_mullo_epi32(i, ny), j);
    const __m128i keep = _mm256_castsi256_si128(_mm256_permutevar8x32_epi32(_mm256_castpd_si256(up), even));
    alignas(16) std::uint32_t cells[4];
    _mm_store_si128(reinterpret_cast<__m128i*>(cells), _mm_blendv_epi8(spare, cell, keep));
    if (_mm256_movemask_pd(_mm256_and_pd(near, up)) != 0) {
      for (std::size_t b = 0; b < 4; ++b)
        if (ph[k + b] >= min_height)
          cells[b] = static_cast<std::uint32_t>(g.Index(pu[k + b] - g.origin.x(), g.nx - 1) * g.ny +
                                                g.Index(pv[k + b] - g.origin.y(), g.ny - 1));
    }
    occupied[cells[0]] = 1, occupied[cells[1]] = 1, occupied[cells[2]] = 1, occupied[cells[3]] = 1;
  }
  return k;
}
#endif

/* Marks the cells of the points at least min_height high, all inside the grid's rectangle. */
inline void MarkCells(const Projection& p, std::size_t count, double min_height, const CellGrid& g) {
  std::size_t k = 0;
#if defined(SATI_HAVE_AVX2)
  if (BoxUses(BoxSimd::kAvx512)) return MarkCells8(p, count, min_height, g);
  if (BoxUses(BoxSimd::kAvx2)) k = MarkCells4(p, count, min_height, g);
#endif
  for (; k < count; ++k)
    if (p.h[k] >= min_height)
      g.occupied[g.Index(p.u[k] - g.origin.x(), g.nx - 1) * g.ny + g.Index(p.v[k] - g.origin.y(), g.ny - 1)] = 1;
}

#if defined(SATI_HAVE_AVX2)
/* For each 4-bit mask, the 32-bit lane indices that pack the set 64-bit lanes of a vector of
   four doubles to its front, in order. */
struct PackTable {
  alignas(32) std::int32_t lanes[16][8];
  constexpr PackTable() : lanes() {
    for (int mask = 0; mask < 16; ++mask)
      for (int b = 0, out = 0; b < 4; ++b)
        if (mask & (1 << b)) lanes[mask][out] = 2 * b, lanes[mask][out + 1] = 2 * b + 1, out += 2;
  }
};
inline constexpr PackTable kPackTable{};

/* Appends to tail the lanes of x set in mask, in lane order (writes four values: the tail's
   buffer has spare slots). */
__attribute__((target("avx2"))) inline void KeepLanes(int mask, __m256d x, Tail& tail) {
  const __m256i order = _mm256_load_si256(reinterpret_cast<const __m256i*>(kPackTable.lanes[mask]));
  _mm256_storeu_pd(tail.buf + tail.kept, _mm256_castps_pd(_mm256_permutevar8x32_ps(_mm256_castpd_ps(x), order)));
  tail.kept += static_cast<std::size_t>(__builtin_popcount(static_cast<unsigned>(mask)));
}

/* FeedExtents' loop, four points at a time; returns the number done. */
__attribute__((target("avx2"))) inline std::size_t FeedExtents4(const Projection& p, std::size_t count,
                                                               const Eigen::Vector2d& major, const Eigen::Vector2d& minor,
                                                               ExtentSelections& s) {
  const __m256d a0 = _mm256_set1_pd(major.x()), a1 = _mm256_set1_pd(major.y());
  const __m256d b0 = _mm256_set1_pd(minor.x()), b1 = _mm256_set1_pd(minor.y());
  ExtentTails t(s);
  const __m256d a_lo = _mm256_set1_pd(t.a_low.cut), a_hi = _mm256_set1_pd(t.a_high.cut);
  const __m256d b_lo = _mm256_set1_pd(t.b_low.cut), b_hi = _mm256_set1_pd(t.b_high.cut);
  const __m256d h_hi = _mm256_set1_pd(t.h_high.cut);
  const double *const pu = p.u, *const pv = p.v, *const ph = p.h;
  std::size_t k = 0;
  for (; k + 4 <= count; k += 4) {
    const __m256d u = _mm256_loadu_pd(pu + k), v = _mm256_loadu_pd(pv + k), h = _mm256_loadu_pd(ph + k);
    const __m256d a = _mm256_add_pd(_mm256_mul_pd(u, a0), _mm256_mul_pd(v, a1));
    const __m256d b = _mm256_add_pd(_mm256_mul_pd(u, b0), _mm256_mul_pd(v, b1));
    const int ma_lo = _mm256_movemask_pd(_mm256_cmp_pd(a, a_lo, _CMP_LE_OQ));
    const int ma_hi = _mm256_movemask_pd(_mm256_cmp_pd(a, a_hi, _CMP_GE_OQ));
    const int mb_lo = _mm256_movemask_pd(_mm256_cmp_pd(b, b_lo, _CMP_LE_OQ));
    const int mb_hi = _mm256_movemask_pd(_mm256_cmp_pd(b, b_hi, _CMP_GE_OQ));
    const int mh_hi = _mm256_movemask_pd(_mm256_cmp_pd(h, h_hi, _CMP_GE_OQ));
    if ((ma_lo | ma_hi | mb_lo | mb_hi | mh_hi) == 0) continue;
    KeepLanes(ma_lo, a, t.a_low), KeepLanes(ma_hi, a, t.a_high), KeepLanes(mb_lo, b, t.b_low);
    KeepLanes(mb_hi, b, t.b_high), KeepLanes(mh_hi, h, t.h_high);
  }
  t.StoreTo(s);
  return k;
}
#endif

/* Feeds every point's coordinates along major and minor (q.dot(major), q.dot(minor)) and its
   height to the selections. */
inline void FeedExtents(const Projection& p, std::size_t count, const Eigen::Vector2d& major,
                        const Eigen::Vector2d& minor, ExtentSelections& s) {
  std::size_t k = 0;
#if defined(SATI_HAVE_AVX2)
  if (BoxUses(BoxSimd::kAvx512)) return FeedExtents8(p, count, major, minor, s);
  if (BoxUses(BoxSimd::kAvx2)) k = FeedExtents4(p, count, major, minor, s);
#endif
  for (; k < count; ++k) {
    const Eigen::Vector2d q(p.u[k], p.v[k]);
    s.along_major.Add(q.dot(major)), s.along_minor.Add(q.dot(minor)), s.up.Add(p.h[k]);
  }
}

}  // namespace sati::perception::internal
