#include "sati/perception/height_band.h"

#include <cstddef>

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

}  // namespace sati::perception
