#include "sati/perception/organized_cloud.h"

#include "height_scan.h"
#include "reused_cloud.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace sati::perception {
namespace {

/* Packed little-endian float32 triples to PointXYZ (x, y, z, 1), a point with any non-finite
   coordinate all-NaN. One pass over the sensor's frame, so it runs at memory speed: with SSE2
   (every x86-64) each point is one unaligned 16-byte load (its x, y, z and the next point's
   x), an exponent test and one aligned store; elsewhere the portable loop. */
void ConvertPoints(const unsigned char* bytes, std::size_t n, pcl::PointXYZ* pts) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::size_t i = 0;
#if defined(__SSE2__)
  const __m128i exponent = _mm_set1_epi32(0x7f800000);
  const __m128 xyz_lanes = _mm_castsi128_ps(_mm_setr_epi32(-1, -1, -1, 0));
  const __m128 one_w = _mm_setr_ps(0.0f, 0.0f, 0.0f, 1.0f);
  const __m128 missing = _mm_setr_ps(nan, nan, nan, 1.0f);
  for (; i + 1 < n; ++i) {  // the last point has no next x to over-read
    const __m128 p = _mm_loadu_ps(reinterpret_cast<const float*>(bytes + 12 * i));
    const __m128i e = _mm_and_si128(_mm_castps_si128(p), exponent);
    const int non_finite = _mm_movemask_ps(_mm_castsi128_ps(_mm_cmpeq_epi32(e, exponent))) & 7;
    const __m128 keep = _mm_castsi128_ps(_mm_set1_epi32(non_finite ? 0 : -1));
    const __m128 point = _mm_or_ps(_mm_and_ps(p, _mm_and_ps(keep, xyz_lanes)), one_w);
    _mm_store_ps(pts[i].data, _mm_or_ps(point, _mm_andnot_ps(keep, missing)));
  }
#endif
  for (; i < n; ++i) {
    float p[3];
    std::memcpy(p, bytes + 12 * i, sizeof p);  // the buffer need not be aligned
    const bool finite = std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]);
    pts[i].x = finite ? p[0] : nan;
    pts[i].y = finite ? p[1] : nan;
    pts[i].z = finite ? p[2] : nan;
    pts[i].data[3] = 1.0f;
  }
}

}  // namespace

void AssignOrganizedCloud(int width, int height, const void* xyz, const std::uint8_t* rgb, OrganizedCloud& out) {
  static_assert(sizeof(float) == 4, "float32 expected");
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ != __ORDER_LITTLE_ENDIAN__
#error "the wire format is little-endian; add byte swapping for this host"
#endif
  if (width < 1 || height < 1) throw std::invalid_argument("cloud width and height must be >= 1");
  const std::size_t n = static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
  if (!out.xyz) out.xyz.reset(new pcl::PointCloud<pcl::PointXYZ>);
  /* Reuses the storage when the size is unchanged (a sensor stream): no allocation, no
     page faults, no value-initialisation pass. */
  if (out.xyz->size() != n) out.xyz->resize(n);
  out.xyz->width = static_cast<std::uint32_t>(width);
  out.xyz->height = static_cast<std::uint32_t>(height);
  out.xyz->is_dense = false;
  ConvertPoints(static_cast<const unsigned char*>(xyz), n, out.xyz->points.data());
  if (rgb != nullptr)
    out.rgb.assign(rgb, rgb + 3 * n);
  else
    out.rgb.clear();
}

OrganizedCloud MakeOrganizedCloud(int width, int height, const void* xyz, const std::uint8_t* rgb) {
  OrganizedCloud out;
  AssignOrganizedCloud(width, height, xyz, rgb, out);
  return out;
}

bool HasFinitePoint(const PointView& cloud) {
  for (std::size_t i = 0; i < cloud.size(); ++i)
    if (cloud.Finite(i)) return true;
  return false;
}

std::size_t CountFinitePoints(const PointView& cloud) {
  std::size_t n = 0;
  internal::ScanFinite(cloud, [&n](std::size_t, unsigned mask) { n += static_cast<std::size_t>(__builtin_popcount(mask)); });
  return n;
}

pcl::PointCloud<pcl::PointXYZ>::Ptr DecimateOrganized(const PointView& cloud, int factor) {
  if (factor < 1) throw std::invalid_argument("decimation factor must be >= 1");
  const std::uint32_t k = static_cast<std::uint32_t>(factor);
  const std::uint32_t width = cloud.width(), height = cloud.height();
  const std::uint32_t w = (width + k - 1) / k;
  const std::uint32_t h = (height + k - 1) / k;
  /* The last call's cloud when nobody holds it any more; every point is written. */
  thread_local pcl::PointCloud<pcl::PointXYZ>::Ptr kept;
  pcl::PointCloud<pcl::PointXYZ>::Ptr out = internal::ReusedCloud<pcl::PointXYZ>(kept);
  if (out->size() != static_cast<std::size_t>(w) * h) out->points.resize(static_cast<std::size_t>(w) * h);
  out->width = w, out->height = h;
  out->is_dense = false;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  /* Each output pixel is the first finite point of its k x k block in row-major order, so
     that scattered missing returns do not punch holes into the decimated image (holes stop
     the integral-image normals from smoothing across them). */
  const std::size_t size = cloud.size(), kAhead = 4096 / std::max<std::size_t>(12, cloud.stride_bytes());
  for (std::uint32_t r = 0; r < h; ++r) {
    const std::uint32_t rows = std::min(k, height - r * k);
    for (std::uint32_t c = 0; c < w; ++c) {
      const std::uint32_t cols = std::min(k, width - c * k);
      std::size_t pick = static_cast<std::size_t>(r) * k * width + c * k;
      /* 4 KB ahead in the rows read (as the height scan): the frame was just received, and the
         hardware's stream prefetch stops at each page. */
      const std::size_t ahead = c * k + kAhead;
      const std::size_t next = ahead < width ? pick + kAhead : (static_cast<std::size_t>(r) + 1) * k * width + (ahead - width);
      if (next < size) __builtin_prefetch(cloud.bytes(next));
      bool found = cloud.Finite(pick);
      for (std::uint32_t dr = 0; dr < rows && !found; ++dr)
        for (std::uint32_t dc = 0; dc < cols; ++dc) {
          const std::size_t q = (static_cast<std::size_t>(r) * k + dr) * width + c * k + dc;
          if (cloud.Finite(q)) {
            pick = q, found = true;
            break;
          }
        }
      pcl::PointXYZ& o = out->points[static_cast<std::size_t>(r) * w + c];
      if (found) o.getVector3fMap() = cloud[pick];
      else o.x = o.y = o.z = nan;
    }
  }
  return out;
}

}  // namespace sati::perception
