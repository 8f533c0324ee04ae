#pragma once
/* internal: the box fit's passes (box_passes.h) eight points at a time, with AVX-512 (chosen
   at run time); the last group of a list is masked, so each kernel does all the points. The
   same double operations in the same order as the scalar definitions, the same bits. */

#include <cstddef>
#include <cstdint>
#include <limits>

#include <Eigen/Core>

#include "box_pass_data.h"
#include "sati/perception/point_view.h"
#include "tail_selection.h"

#if defined(SATI_HAVE_AVX2)
namespace sati::perception::internal {

/* Products and sums with their rounding spelt out: the compiler cannot then fuse them into
   the FMAs AVX-512 brings, which round once and would change the bits. */
constexpr int kNearest = _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC;
__attribute__((target("avx512f"))) inline __m512d Mul8(__m512d a, __m512d b) { return _mm512_mul_round_pd(a, b, kNearest); }
__attribute__((target("avx512f"))) inline __m512d Add8(__m512d a, __m512d b) { return _mm512_add_round_pd(a, b, kNearest); }
/* a0 b0 + a1 b1 + a2 b2, left to right. */
__attribute__((target("avx512f"))) inline __m512d Dot8(__m512d a0, __m512d a1, __m512d a2, __m512d b0, __m512d b1,
                                                        __m512d b2) {
  return Add8(Add8(Mul8(a0, b0), Mul8(a1, b1)), Mul8(a2, b2));
}

/* Project's loop, eight points at a time (the last group masked): all count points. */
__attribute__((target("avx512f,avx512vl,avx512dq"))) inline void Project8(const PointView& cloud, const int* idx,
                                                                         std::size_t count, const PlaneFrame& f,
                                                                         double min_height, Projection& out) {
  const __m512d u0 = _mm512_set1_pd(f.u.x()), u1 = _mm512_set1_pd(f.u.y()), u2 = _mm512_set1_pd(f.u.z());
  const __m512d v0 = _mm512_set1_pd(f.v.x()), v1 = _mm512_set1_pd(f.v.y()), v2 = _mm512_set1_pd(f.v.z());
  const __m512d n0 = _mm512_set1_pd(f.n.x()), n1 = _mm512_set1_pd(f.n.y()), n2 = _mm512_set1_pd(f.n.z());
  const __m512d dd = _mm512_set1_pd(f.d), floor_h = _mm512_set1_pd(min_height);
  __m512d lo_u = _mm512_set1_pd(std::numeric_limits<double>::infinity()), lo_v = lo_u;
  __m512d hi_u = _mm512_set1_pd(-std::numeric_limits<double>::infinity()), hi_v = hi_u;
  double *const pu_out = out.u, *const pv_out = out.v, *const ph_out = out.h;
  const unsigned char* const base = cloud.bytes(0);
  const __m512i stride = _mm512_set1_epi64(static_cast<long long>(cloud.stride_bytes()));
  const bool packed = cloud.stride_bytes() == 12;  // the wire format's triples
  const __m256i iota = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
  const __m512i take_x = _mm512_setr_epi32(0, 3, 6, 9, 12, 15, 18, 21, 0, 0, 0, 0, 0, 0, 0, 0);
  const __m512i take_y = _mm512_setr_epi32(1, 4, 7, 10, 13, 16, 19, 22, 0, 0, 0, 0, 0, 0, 0, 0);
  const __m512i take_z = _mm512_setr_epi32(2, 5, 8, 11, 14, 17, 20, 23, 0, 0, 0, 0, 0, 0, 0, 0);
  std::size_t raised = 0;
  for (std::size_t k = 0; k < count; k += 8) {
    const __mmask8 live = count - k >= 8 ? __mmask8(0xff) : static_cast<__mmask8>((1u << (count - k)) - 1);
    const __m256i ii = _mm256_maskz_loadu_epi32(live, idx + k);
    __m512d x, y, z;
    if (packed && live == 0xff && _mm256_cmpeq_epi32_mask(ii, _mm256_add_epi32(_mm256_set1_epi32(idx[k]), iota)) == 0xff) {
      /* Eight neighbours (a cluster's indices come in runs along the image's rows): their 24
         floats read at once and split into x, y and z. */
      const float* const first = reinterpret_cast<const float*>(base + static_cast<std::size_t>(idx[k]) * 12);
      const __m512 lo = _mm512_loadu_ps(first), hi = _mm512_castps256_ps512(_mm256_loadu_ps(first + 16));
      x = _mm512_cvtps_pd(_mm512_castps512_ps256(_mm512_permutex2var_ps(lo, take_x, hi)));
      y = _mm512_cvtps_pd(_mm512_castps512_ps256(_mm512_permutex2var_ps(lo, take_y, hi)));
      z = _mm512_cvtps_pd(_mm512_castps512_ps256(_mm512_permutex2var_ps(lo, take_z, hi)));
    } else {
      const __m512i off = _mm512_mul_epu32(_mm512_cvtepu32_epi64(ii), stride);
      const __m512i xy = _mm512_mask_i64gather_epi64(_mm512_setzero_si512(), live, off, base, 1);
      x = _mm512_cvtps_pd(_mm256_castsi256_ps(_mm512_cvtepi64_epi32(xy)));
      y = _mm512_cvtps_pd(_mm256_castsi256_ps(_mm512_cvtepi64_epi32(_mm512_srli_epi64(xy, 32))));
      z = _mm512_cvtps_pd(_mm512_mask_i64gather_ps(_mm256_setzero_ps(), live, off, base + 8, 1));
    }
    const __m512d pu = Dot8(x, y, z, u0, u1, u2), pv = Dot8(x, y, z, v0, v1, v2);
    const __m512d ph = Add8(Dot8(x, y, z, n0, n1, n2), dd);
    _mm512_mask_storeu_pd(pu_out + k, live, pu), _mm512_mask_storeu_pd(pv_out + k, live, pv);
    _mm512_mask_storeu_pd(ph_out + k, live, ph);
    const __mmask8 up = _mm512_mask_cmp_pd_mask(live, ph, floor_h, _CMP_GE_OQ);
    raised += static_cast<std::size_t>(__builtin_popcount(static_cast<unsigned>(up)));
    lo_u = _mm512_mask_min_pd(lo_u, up, lo_u, pu), hi_u = _mm512_mask_max_pd(hi_u, up, hi_u, pu);
    lo_v = _mm512_mask_min_pd(lo_v, up, lo_v, pv), hi_v = _mm512_mask_max_pd(hi_v, up, hi_v, pv);
  }
  out.raised_count += raised;
  alignas(64) double lanes[4][8];
  _mm512_store_pd(lanes[0], lo_u), _mm512_store_pd(lanes[1], lo_v), _mm512_store_pd(lanes[2], hi_u),
      _mm512_store_pd(lanes[3], hi_v);
  for (int i = 0; i < 8; ++i) {
    out.raised_lo = out.raised_lo.cwiseMin(Eigen::Vector2d(lanes[0][i], lanes[1][i]));
    out.raised_hi = out.raised_hi.cwiseMax(Eigen::Vector2d(lanes[2][i], lanes[3][i]));
  }
}
/* MarkCells' loop, eight points at a time (the last group masked): all count points, as
   MarkCells4 does four. */
__attribute__((target("avx512f,avx512vl,avx512dq"))) inline void MarkCells8(const Projection& p, std::size_t count,
                                                                           double min_height, const CellGrid& g) {
  const __m512d ox = _mm512_set1_pd(g.origin.x()), oy = _mm512_set1_pd(g.origin.y());
  const __m512d inv = _mm512_set1_pd(1.0 / g.cell), floor_h = _mm512_set1_pd(min_height);
  const __m512d near_lo = _mm512_set1_pd(1e-6), near_hi = _mm512_set1_pd(1.0 - 1e-6);
  const __m256i last_i = _mm256_set1_epi32(static_cast<int>(g.nx - 1)), last_j = _mm256_set1_epi32(static_cast<int>(g.ny - 1));
  const __m256i ny = _mm256_set1_epi32(static_cast<int>(g.ny)), spare = _mm256_set1_epi32(static_cast<int>(g.nx * g.ny));
  const double *const pu = p.u, *const pv = p.v, *const ph = p.h;
  std::uint8_t* const occupied = g.occupied;
  for (std::size_t k = 0; k < count; k += 8) {
    const __mmask8 live = count - k >= 8 ? __mmask8(0xff) : static_cast<__mmask8>((1u << (count - k)) - 1);
    const __m512d sx = Mul8(_mm512_sub_pd(_mm512_maskz_loadu_pd(live, pu + k), ox), inv);
    const __m512d sy = Mul8(_mm512_sub_pd(_mm512_maskz_loadu_pd(live, pv + k), oy), inv);
    const __m512d fx = _mm512_sub_pd(sx, _mm512_roundscale_pd(sx, _MM_FROUND_TO_ZERO | _MM_FROUND_NO_EXC));
    const __m512d fy = _mm512_sub_pd(sy, _mm512_roundscale_pd(sy, _MM_FROUND_TO_ZERO | _MM_FROUND_NO_EXC));
    const __mmask8 up = _mm512_mask_cmp_pd_mask(live, _mm512_maskz_loadu_pd(live, ph + k), floor_h, _CMP_GE_OQ);
    const __mmask8 near = _mm512_cmp_pd_mask(fx, near_lo, _CMP_LT_OQ) | _mm512_cmp_pd_mask(fx, near_hi, _CMP_GT_OQ) |
                          _mm512_cmp_pd_mask(fy, near_lo, _CMP_LT_OQ) | _mm512_cmp_pd_mask(fy, near_hi, _CMP_GT_OQ);
    const __m256i i = _mm256_min_epu32(last_i, _mm512_cvttpd_epi32(sx)), j = _mm256_min_epu32(last_j, _mm512_cvttpd_epi32(sy));
    alignas(32) std::uint32_t cells[8];
    _mm256_store_si256(reinterpret_cast<__m256i*>(cells),
                       _mm256_mask_blend_epi32(up, spare, _mm256_add_epi32(_mm256_mullo_epi32(i, ny), j)));
    if ((near & up) != 0) {
      for (std::size_t b = 0; b < 8; ++b)
        if ((up >> b) & 1)
          cells[b] = static_cast<std::uint32_t>(g.Index(pu[k + b] - g.origin.x(), g.nx - 1) * g.ny +
                                                g.Index(pv[k + b] - g.origin.y(), g.ny - 1));
    }
    for (std::size_t b = 0; b < 8; ++b) occupied[cells[b]] = 1;
  }
}
/* Appends to tail the lanes of x set in mask, in lane order (writes eight values: the tail's
   buffer has 7 spare slots). */
__attribute__((target("avx512f"))) inline void KeepLanes8(__mmask8 mask, __m512d x, Tail& tail) {
  _mm512_storeu_pd(tail.buf + tail.kept, _mm512_maskz_compress_pd(mask, x));
  tail.kept += static_cast<std::size_t>(__builtin_popcount(static_cast<unsigned>(mask)));
}

/* FeedExtents' loop, eight points at a time (the last group masked): all count points. */
__attribute__((target("avx512f,avx512vl,avx512dq"))) inline void FeedExtents8(const Projection& p, std::size_t count,
                                                                             const Eigen::Vector2d& major,
                                                                             const Eigen::Vector2d& minor,
                                                                             ExtentSelections& s) {
  const __m512d a0 = _mm512_set1_pd(major.x()), a1 = _mm512_set1_pd(major.y());
  const __m512d b0 = _mm512_set1_pd(minor.x()), b1 = _mm512_set1_pd(minor.y());
  ExtentTails t(s);
  const __m512d a_lo = _mm512_set1_pd(t.a_low.cut), a_hi = _mm512_set1_pd(t.a_high.cut);
  const __m512d b_lo = _mm512_set1_pd(t.b_low.cut), b_hi = _mm512_set1_pd(t.b_high.cut);
  const __m512d h_hi = _mm512_set1_pd(t.h_high.cut);
  const double *const pu = p.u, *const pv = p.v, *const ph = p.h;
  for (std::size_t k = 0; k < count; k += 8) {
    const __mmask8 live = count - k >= 8 ? __mmask8(0xff) : static_cast<__mmask8>((1u << (count - k)) - 1);
    const __m512d u = _mm512_maskz_loadu_pd(live, pu + k), v = _mm512_maskz_loadu_pd(live, pv + k);
    const __m512d h = _mm512_maskz_loadu_pd(live, ph + k);
    const __m512d a = Add8(Mul8(u, a0), Mul8(v, a1)), b = Add8(Mul8(u, b0), Mul8(v, b1));
    const __mmask8 ma_lo = _mm512_mask_cmp_pd_mask(live, a, a_lo, _CMP_LE_OQ);
    const __mmask8 ma_hi = _mm512_mask_cmp_pd_mask(live, a, a_hi, _CMP_GE_OQ);
    const __mmask8 mb_lo = _mm512_mask_cmp_pd_mask(live, b, b_lo, _CMP_LE_OQ);
    const __mmask8 mb_hi = _mm512_mask_cmp_pd_mask(live, b, b_hi, _CMP_GE_OQ);
    const __mmask8 mh_hi = _mm512_mask_cmp_pd_mask(live, h, h_hi, _CMP_GE_OQ);
    if ((ma_lo | ma_hi | mb_lo | mb_hi | mh_hi) == 0) continue;
    KeepLanes8(ma_lo, a, t.a_low), KeepLanes8(ma_hi, a, t.a_high), KeepLanes8(mb_lo, b, t.b_low);
    KeepLanes8(mb_hi, b, t.b_high), KeepLanes8(mh_hi, h, t.h_high);
  }
  t.StoreTo(s);
}
}  // namespace sati::perception::internal
#endif
