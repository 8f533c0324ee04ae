#pragma once
/* internal: the one vectorised pass over a cloud's heights above a plane, n . p + d, that the
   object band (height_band.cc) and the unorganized table's refit (sac_table_detection.cc)
   both run over the full frame. */

#include <cstddef>

#include <Eigen/Core>

#include "sati/perception/point_view.h"

#if defined(__SSE2__)
#include <xmmintrin.h>
#endif
#include "cpu_features.h"
#if defined(SATI_HAVE_AVX2)
#include <immintrin.h>
#endif

namespace sati::perception::internal {

#if defined(SATI_HAVE_AVX2)
/* ScanHeightBand's loop for packed triples (the wire format's 12-byte stride) on a CPU with
   AVX2, eight points at a time: six 16-byte loads deinterleaved into x, y, z lanes by three
   shuffles each. Returns the number of points done (a multiple of 8). */
template <class Visit>
__attribute__((target("avx2"))) std::size_t ScanPacked8(const unsigned char* bytes, std::size_t size,
                                                       const Eigen::Vector3f& n, float d, float lo, float hi,
                                                       Visit& visit) {
  const __m256 nx = _mm256_set1_ps(n.x()), ny = _mm256_set1_ps(n.y()), nz = _mm256_set1_ps(n.z());
  const __m256 dd = _mm256_set1_ps(d), vlo = _mm256_set1_ps(lo), vhi = _mm256_set1_ps(hi);
  std::size_t i = 0;
  for (; i + 8 <= size; i += 8) {
    const float* p = reinterpret_cast<const float*>(bytes + 12 * i);
    /* 4 KB ahead: the frame was just received, and the hardware's stream prefetch stops at
       each 4 KB page (the unorganized table's refit pass 0.39 -> 0.30 ms on a flattened
       floor frame in the service, A/B). */
    __builtin_prefetch(p + 1024);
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
    visit(i, static_cast<unsigned>(
                 _mm256_movemask_ps(_mm256_and_ps(_mm256_cmp_ps(h, vlo, _CMP_GE_OQ), _mm256_cmp_ps(h, vhi, _CMP_LE_OQ)))));
  }
  return i;
}
#endif

/* Calls visit(first, mask) for consecutive blocks of the cloud's points in index order, bit b
   of mask set when point first + b has n . p + d in [lo, hi] (a non-finite coordinate gives a
   non-finite height, which fails both tests). Blocks of 8 points with AVX2 for packed triples
   (chosen at run time), of 4 with SSE2 (four unaligned 16-byte loads transposed into x, y, z
   lanes; a packed buffer's last point stays scalar, a 16-byte load there would read 4 bytes
   past it), else single points. Every path does the same float operations in the same order
   as the scalar one (no FMA), so the same points pass. */
template <class Visit>
void ScanHeightBand(const PointView& cloud, const Eigen::Vector3f& n, float d, float lo, float hi, Visit&& visit) {
  const std::size_t size = cloud.size();
  std::size_t i = 0;
#if defined(SATI_HAVE_AVX2)
  if (cloud.stride_bytes() == 12 && CpuHasAvx2()) i = ScanPacked8(cloud.bytes(0), size, n, d, lo, hi, visit);
#endif
#if defined(__SSE2__)
  const std::size_t simd_end = size == 0 ? 0 : size - 1;
  const __m128 nx = _mm_set1_ps(n.x()), ny = _mm_set1_ps(n.y()), nz = _mm_set1_ps(n.z()), dd = _mm_set1_ps(d);
  const __m128 vlo = _mm_set1_ps(lo), vhi = _mm_set1_ps(hi);
  const std::size_t stride = cloud.stride_bytes();
  for (; i + 4 <= simd_end; i += 4) {
    const unsigned char* b = cloud.bytes(i);
    __m128 x = _mm_loadu_ps(reinterpret_cast<const float*>(b));
    __m128 y = _mm_loadu_ps(reinterpret_cast<const float*>(b + stride));
    __m128 z = _mm_loadu_ps(reinterpret_cast<const float*>(b + 2 * stride));
    __m128 w = _mm_loadu_ps(reinterpret_cast<const float*>(b + 3 * stride));
    _MM_TRANSPOSE4_PS(x, y, z, w);
    const __m128 h = _mm_add_ps(_mm_add_ps(_mm_add_ps(_mm_mul_ps(nx, x), _mm_mul_ps(ny, y)), _mm_mul_ps(nz, z)), dd);
    visit(i, static_cast<unsigned>(_mm_movemask_ps(_mm_and_ps(_mm_cmpge_ps(h, vlo), _mm_cmple_ps(h, vhi)))));
  }
#endif
  for (; i < size; ++i) {
    const Eigen::Vector3f p = cloud[i];
    const float h = n.x() * p.x() + n.y() * p.y() + n.z() * p.z() + d;
    if (h >= lo && h <= hi) visit(i, 1u);
  }
}

/* Calls visit(first, mask) over cloud's points as ScanHeightBand does, bit b of mask set when
   point first + b is finite (x, y and z): 0 . p + 0 is 0 for a finite point and NaN otherwise. */
template <class Visit>
void ScanFinite(const PointView& cloud, Visit&& visit) {
  ScanHeightBand(cloud, Eigen::Vector3f::Zero(), 0.0f, 0.0f, 0.0f, visit);
}

}  // namespace sati::perception::internal
