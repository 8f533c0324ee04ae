#include "sati/perception/organized_cloud.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>

namespace sati::perception {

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
  const auto* bytes = static_cast<const unsigned char*>(xyz);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  pcl::PointXYZ* pts = out.xyz->points.data();
  for (std::size_t i = 0; i < n; ++i) {
    float p[3];
    std::memcpy(p, bytes + 12 * i, sizeof p);  // the buffer need not be aligned
    const bool finite = std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]);
    pts[i].x = finite ? p[0] : nan;
    pts[i].y = finite ? p[1] : nan;
    pts[i].z = finite ? p[2] : nan;
  }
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

std::size_t CountFinitePoints(const pcl::PointCloud<pcl::PointXYZ>& cloud) {
  std::size_t n = 0;
  for (const auto& p : cloud.points) n += std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z);
  return n;
}

pcl::PointCloud<pcl::PointXYZ>::Ptr DecimateOrganized(const pcl::PointCloud<pcl::PointXYZ>& cloud,
                                                      int factor) {
  if (factor < 1) throw std::invalid_argument("decimation factor must be >= 1");
  const std::uint32_t k = static_cast<std::uint32_t>(factor);
  const std::uint32_t w = (cloud.width + k - 1) / k;
  const std::uint32_t h = (cloud.height + k - 1) / k;
  pcl::PointCloud<pcl::PointXYZ>::Ptr out(new pcl::PointCloud<pcl::PointXYZ>(w, h));
  out->is_dense = false;
  out->header = cloud.header;
  /* Each output pixel is the first finite point of its k x k block in row-major order, so
     that scattered missing returns do not punch holes into the decimated image (holes stop
     the integral-image normals from smoothing across them). */
  for (std::uint32_t r = 0; r < h; ++r) {
    const std::uint32_t rows = std::min(k, cloud.height - r * k);
    for (std::uint32_t c = 0; c < w; ++c) {
      const std::uint32_t cols = std::min(k, cloud.width - c * k);
      const pcl::PointXYZ* pick = &cloud.points[static_cast<std::size_t>(r) * k * cloud.width + c * k];
      for (std::uint32_t dr = 0; dr < rows && !std::isfinite(pick->z); ++dr)
        for (std::uint32_t dc = 0; dc < cols; ++dc) {
          const pcl::PointXYZ* q = &cloud.points[(static_cast<std::size_t>(r) * k + dr) * cloud.width + c * k + dc];
          if (std::isfinite(q->z)) {
            pick = q;
            break;
          }
        }
      out->points[static_cast<std::size_t>(r) * w + c] = *pick;
    }
  }
  return out;
}

}  // namespace sati::perception
