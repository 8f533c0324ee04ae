#include "sac_plane_model.h"

#include <cmath>
#include <numeric>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "cpu_features.h"
#if defined(SATI_HAVE_AVX2)
#include <immintrin.h>
#endif

namespace sati::perception::internal {
namespace {

/* The largest float below threshold: |h| < threshold (in double, as PCL compares) exactly
   when |h| <= it. */
float FloatBelow(double threshold) {
  float f = static_cast<float>(threshold);
  if (static_cast<double>(f) >= threshold) f = std::nextafter(f, -std::numeric_limits<float>::infinity());
  return f;
}

/* A point's |h|, h = (a x + c z) + (b y + d) (PCL's order, see CountingPlaneModel). */
inline float Height(const float plane[4], float x, float y, float z) {
  return std::abs((plane[0] * x + plane[2] * z) + (plane[1] * y + plane[3]));
}

#if defined(SATI_HAVE_AVX2)
/* Height's eight lanes for points i..i+7 (the broadcasts leave the callers' loops). */
__attribute__((target("avx2"))) inline __m256 Height8(const float* x, const float* y, const float* z, std::size_t i,
                                                     const float plane[4]) {
  const __m256 a = _mm256_set1_ps(plane[0]), b = _mm256_set1_ps(plane[1]), c = _mm256_set1_ps(plane[2]);
  const __m256 d = _mm256_set1_ps(plane[3]), sign = _mm256_set1_ps(-0.0f);
  const __m256 h = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(a, _mm256_loadu_ps(x + i)), _mm256_mul_ps(c, _mm256_loadu_ps(z + i))),
                                 _mm256_add_ps(_mm256_mul_ps(b, _mm256_loadu_ps(y + i)), d));
  return _mm256_andnot_ps(sign, h);
}

/* CountNearPlane's loop, 8 points at a time; returns the count of [0, done) in done's units. */
__attribute__((target("avx2"))) std::size_t Count8(const float* x, const float* y, const float* z, std::size_t n,
                                                  const float plane[4], float limit, std::size_t& done) {
  const __m256 t = _mm256_set1_ps(limit);
  __m256i count = _mm256_setzero_si256();
  std::size_t i = 0;
  for (; i + 8 <= n; i += 8)  // each lane's mask is -1 where it counts
    count = _mm256_sub_epi32(count, _mm256_castps_si256(_mm256_cmp_ps(Height8(x, y, z, i, plane), t, _CMP_LE_OQ)));
  alignas(32) int lanes[8];
  _mm256_store_si256(reinterpret_cast<__m256i*>(lanes), count);
  done = i;
  return static_cast<std::size_t>(lanes[0]) + lanes[1] + lanes[2] + lanes[3] + lanes[4] + lanes[5] + lanes[6] + lanes[7];
}

/* SelectNearPlane's loop, 8 points at a time; returns the points done. */
__attribute__((target("avx2"))) std::size_t Select8(const float* x, const float* y, const float* z, std::size_t n,
                                                   const float plane[4], float limit, pcl::Indices& indices,
                                                   std::vector<double>& distances) {
  const __m256 t = _mm256_set1_ps(limit);
  alignas(32) float h[8];
  std::size_t i = 0;
  for (; i + 8 <= n; i += 8) {
    const __m256 lanes = Height8(x, y, z, i, plane);
    auto mask = static_cast<unsigned>(_mm256_movemask_ps(_mm256_cmp_ps(lanes, t, _CMP_LE_OQ)));
    if (mask == 0) continue;
    _mm256_store_ps(h, lanes);
    for (; mask != 0; mask &= mask - 1) {
      const auto b = static_cast<std::size_t>(__builtin_ctz(mask));
      indices.push_back(static_cast<pcl::index_t>(i + b)), distances.push_back(h[b]);
    }
  }
  return i;
}
#endif

}  // namespace

std::size_t CountNearPlane(const std::vector<float>& x, const std::vector<float>& y, const std::vector<float>& z,
                           const float plane[4], double threshold) {
  const float limit = FloatBelow(threshold);
  const std::size_t n = x.size();
  std::size_t i = 0, count = 0;
#if defined(SATI_HAVE_AVX2)
  if (CpuHasAvx2()) count = Count8(x.data(), y.data(), z.data(), n, plane, limit, i);
#endif
#if defined(__SSE2__)
  const __m128 a = _mm_set1_ps(plane[0]), b = _mm_set1_ps(plane[1]), c = _mm_set1_ps(plane[2]);
  const __m128 d = _mm_set1_ps(plane[3]), t = _mm_set1_ps(limit), sign = _mm_set1_ps(-0.0f);
  for (; i + 4 <= n; i += 4) {
    const __m128 h = _mm_add_ps(_mm_add_ps(_mm_mul_ps(a, _mm_loadu_ps(&x[i])), _mm_mul_ps(c, _mm_loadu_ps(&z[i]))),
                                _mm_add_ps(_mm_mul_ps(b, _mm_loadu_ps(&y[i])), d));
    count += static_cast<std::size_t>(__builtin_popcount(static_cast<unsigned>(_mm_movemask_ps(_mm_cmple_ps(_mm_andnot_ps(sign, h), t)))));
  }
#endif
  for (; i < n; ++i) count += Height(plane, x[i], y[i], z[i]) <= limit;
  return count;
}

void SelectNearPlane(const std::vector<float>& x, const std::vector<float>& y, const std::vector<float>& z,
                     const float plane[4], double threshold, pcl::Indices& indices, std::vector<double>& distances) {
  const float limit = FloatBelow(threshold);
  indices.clear(), distances.clear();
  std::size_t i = 0;
#if defined(SATI_HAVE_AVX2)
  if (CpuHasAvx2()) i = Select8(x.data(), y.data(), z.data(), x.size(), plane, limit, indices, distances);
#endif
  for (; i < x.size(); ++i) {
    const float h = Height(plane, x[i], y[i], z[i]);
    if (h <= limit) indices.push_back(static_cast<pcl::index_t>(i)), distances.push_back(h);
  }
}

CountingPlaneModel::CountingPlaneModel(const pcl::PointCloud<pcl::PointXYZ>::ConstPtr& cloud)
    : pcl::SampleConsensusModelPerpendicularPlane<pcl::PointXYZ>(
          cloud, [&cloud] {
            pcl::Indices all(cloud->size());
            std::iota(all.begin(), all.end(), 0);
            return all;
          }(), false) {
  x_.resize(cloud->size()), y_.resize(cloud->size()), z_.resize(cloud->size());
  for (std::size_t i = 0; i < cloud->size(); ++i) x_[i] = (*cloud)[i].x, y_[i] = (*cloud)[i].y, z_[i] = (*cloud)[i].z;
}

std::size_t CountingPlaneModel::countWithinDistance(const Eigen::VectorXf& model_coefficients, double threshold) const {
  if (!isModelValid(model_coefficients)) return 0;
  const float plane[4] = {model_coefficients[0], model_coefficients[1], model_coefficients[2], model_coefficients[3]};
  return CountNearPlane(x_, y_, z_, plane, threshold);
}

void CountingPlaneModel::selectWithinDistance(const Eigen::VectorXf& model_coefficients, double threshold,
                                              pcl::Indices& inliers) {
  if (!isModelValid(model_coefficients)) {
    inliers.clear(), error_sqr_dists_.clear();
    return;
  }
  const float plane[4] = {model_coefficients[0], model_coefficients[1], model_coefficients[2], model_coefficients[3]};
  inliers.reserve(x_.size()), error_sqr_dists_.reserve(x_.size());
  SelectNearPlane(x_, y_, z_, plane, threshold, inliers, error_sqr_dists_);
}

}  // namespace sati::perception::internal
