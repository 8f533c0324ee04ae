#include "covariance_windows.h"

#if defined(SATI_HAVE_AVX2)
#include <immintrin.h>

#include <algorithm>
#include <cstdint>
#include <limits>

namespace sati::perception::internal {
namespace {

/* plane[at[0..3]], one load when the four are adjacent. */
__attribute__((target("avx2"))) inline __m256d LoadCorners(const double* plane, const int* at, bool adjacent) {
  return adjacent ? _mm256_loadu_pd(plane + at[0])
                  : _mm256_setr_pd(plane[at[0]], plane[at[1]], plane[at[2]], plane[at[3]]);
}

__attribute__((target("avx2"))) inline __m256d Mul(__m256d x, __m256d y) { return _mm256_mul_pd(x, y); }

/* Four windows between the phases of SolveWindowsAvx2: the scaled covariance (m), its scale and
   trace, the point counts (0: no window), the polynomial's coefficients and the Newton state. */
struct Group4 {
  __m128 m[6], scale, trace;
  __m128i points;
  __m256d c0, c1, c2, lambda, active;
  std::uint32_t index[4];
};

/* Phase 1 of SolveWindowsAvx2 (WindowCovariance and the characteristic polynomial) for the four
   candidates from first on. */
__attribute__((target("avx2"))) void GroupCovariance(const Integral& ii, const std::vector<Candidate>& candidates,
                                                     std::size_t first, Group4& out) {
  const std::size_t count = candidates.size();
  const int stride = static_cast<int>(ii.stride);
  alignas(16) int ul[4], ur[4], ll[4], lr[4], side[4];
  for (int l = 0; l < 4; ++l) {
    const Candidate& c = candidates[std::min(first + l, count - 1)];  // the last group repeats its last window
    side[l] = c.r;
    ul[l] = static_cast<int>(c.ul), ur[l] = ul[l] + c.r;
    ll[l] = ul[l] + c.r * stride, lr[l] = ll[l] + c.r;
    out.index[l] = c.index;
  }
  /* Four neighbours of a row with one window size read each sum's corners as one load
     (gathers are slow on many CPUs); other groups load lane by lane. */
  const bool adjacent = ul[1] == ul[0] + 1 && ul[2] == ul[0] + 2 && ul[3] == ul[0] + 3 && side[1] == side[0] &&
                        side[2] == side[0] && side[3] == side[0];
  const int* counts = reinterpret_cast<const int*>(ii.n.data());
  auto load_i = [&](const int* at) {
    return adjacent ? _mm_loadu_si128(reinterpret_cast<const __m128i*>(counts + at[0]))
                    : _mm_setr_epi32(counts[at[0]], counts[at[1]], counts[at[2]], counts[at[3]]);
  };
  out.points =
      _mm_sub_epi32(_mm_sub_epi32(_mm_add_epi32(load_i(lr), load_i(ul)), load_i(ur)), load_i(ll));
  const __m128i points = out.points;
  __m128 sum[9];
  for (int k = 0; k < 9; ++k) {
    const double* plane = ii.s.data() + k * ii.cells;
    const __m256d v = _mm256_sub_pd(
        _mm256_sub_pd(_mm256_add_pd(LoadCorners(plane, lr, adjacent), LoadCorners(plane, ul, adjacent)),
                      LoadCorners(plane, ur, adjacent)),
        LoadCorners(plane, ll, adjacent));
    sum[k] = _mm256_cvtpd_ps(v);
  }
  const __m128 n = _mm_cvtepi32_ps(points);
  auto moment = [&](int second, int i, int j) {
    return _mm_sub_ps(sum[second], _mm_div_ps(_mm_mul_ps(sum[i], sum[j]), n));
  };
  const __m128 cov[6] = {moment(3, 0, 0), moment(4, 0, 1), moment(5, 0, 2),
                         moment(6, 1, 1), moment(7, 1, 2), moment(8, 2, 2)};
  __m128 scale = _mm_setzero_ps();
  for (const __m128 v : cov) scale = _mm_max_ps(_mm_andnot_ps(_mm_set1_ps(-0.0f), v), scale);
  scale = _mm_blendv_ps(scale, _mm_set1_ps(1.0f),
                        _mm_cmple_ps(scale, _mm_set1_ps(std::numeric_limits<float>::min())));
  out.scale = scale;
  for (int k = 0; k < 6; ++k) out.m[k] = _mm_div_ps(cov[k], scale);
  const __m128* m = out.m;
  out.trace = _mm_add_ps(_mm_add_ps(cov[0], cov[3]), cov[5]);

  const __m256d a = _mm256_cvtps_pd(m[0]), b = _mm256_cvtps_pd(m[1]), c = _mm256_cvtps_pd(m[2]);
  const __m256d d = _mm256_cvtps_pd(m[3]), e = _mm256_cvtps_pd(m[4]), f = _mm256_cvtps_pd(m[5]);
  out.c0 = _mm256_sub_pd(
      _mm256_sub_pd(_mm256_sub_pd(_mm256_add_pd(Mul(Mul(a, d), f), Mul(Mul(Mul(_mm256_set1_pd(2.0), b), c), e)),
                                  Mul(Mul(a, e), e)),
                    Mul(Mul(d, c), c)),
      Mul(Mul(f, b), b));
  out.c1 = _mm256_sub_pd(
      _mm256_add_pd(_mm256_sub_pd(_mm256_add_pd(_mm256_sub_pd(Mul(a, d), Mul(b, b)), Mul(a, f)), Mul(c, c)),
                    Mul(d, f)),
      Mul(e, e));
  out.c2 = _mm256_add_pd(_mm256_add_pd(a, d), f);
  out.active = _mm256_cmp_pd(_mm256_andnot_pd(_mm256_set1_pd(-0.0), out.c0),
                             _mm256_set1_pd(std::numeric_limits<float>::epsilon()), _CMP_GE_OQ);
  out.lambda = _mm256_setzero_pd();
}

/* Phase 2 of SolveWindowsAvx2 (SmallestEigenvalues): Newton sweeps over every group of a batch, one
   step of each per sweep (independent chains of divisions overlap); each lane steps until its
   own steps stop. */
__attribute__((target("avx2"))) void GroupEigenvalues(Group4* groups, std::size_t n) {
  const __m256d sign_d = _mm256_set1_pd(-0.0), zero_d = _mm256_setzero_pd();
  const __m256d three = _mm256_set1_pd(3.0), two = _mm256_set1_pd(2.0), tiny = _mm256_set1_pd(1e-5);
  bool any = true;
  for (int it = 0; it < 16 && any; ++it) {
    any = false;
    for (std::size_t g = 0; g < n; ++g) {
      Group4& w = groups[g];
      if (_mm256_movemask_pd(w.active) == 0) continue;  // every lane done: its steps would all be 0
      const __m256d lambda = w.lambda, c0 = w.c0, c1 = w.c1, c2 = w.c2;
      const __m256d p = _mm256_sub_pd(Mul(_mm256_add_pd(Mul(_mm256_sub_pd(lambda, c2), lambda), c1), lambda), c0);
      const __m256d dp = _mm256_add_pd(Mul(_mm256_sub_pd(Mul(three, lambda), Mul(two, c2)), lambda), c1);
      const __m256d taken = _mm256_and_pd(w.active, _mm256_cmp_pd(dp, zero_d, _CMP_GT_OQ));
      const __m256d step = _mm256_and_pd(taken, _mm256_div_pd(p, dp));
      w.lambda = _mm256_sub_pd(lambda, step);
      w.active = _mm256_and_pd(taken, _mm256_cmp_pd(_mm256_andnot_pd(sign_d, step), tiny, _CMP_GT_OQ));
      any = any || _mm256_movemask_pd(w.active) != 0;
    }
  }
  for (std::size_t g = 0; g < n; ++g)
    groups[g].lambda = _mm256_and_pd(groups[g].lambda, _mm256_cmp_pd(groups[g].lambda, zero_d, _CMP_GT_OQ));
}

/* Phase 3 of SolveWindowsAvx2 (StoreNormal) for the group's first `lanes` (<= 4) windows. */
__attribute__((target("avx2"))) void GroupNormals(const Group4& w, int lanes,
                                                  const pcl::PointCloud<pcl::PointXYZ>& cloud,
                                                  pcl::PointCloud<pcl::Normal>& normals) {
  const __m128 sign = _mm_set1_ps(-0.0f), zero = _mm_setzero_ps();
  const __m128 lf = _mm256_cvtpd_ps(w.lambda);
  const __m128 r0[3] = {_mm_sub_ps(w.m[0], lf), w.m[1], w.m[2]};
  const __m128 r1[3] = {w.m[1], _mm_sub_ps(w.m[3], lf), w.m[4]};
  const __m128 r2[3] = {w.m[2], w.m[4], _mm_sub_ps(w.m[5], lf)};
  struct V3 {
    __m128 x, y, z;
  };
  auto cross = [](const __m128* u, const __m128* v) {
    return V3{_mm_sub_ps(_mm_mul_ps(u[1], v[2]), _mm_mul_ps(u[2], v[1])),
              _mm_sub_ps(_mm_mul_ps(u[2], v[0]), _mm_mul_ps(u[0], v[2])),
              _mm_sub_ps(_mm_mul_ps(u[0], v[1]), _mm_mul_ps(u[1], v[0]))};
  };
  auto norm = [](const V3& v) {
    /* x^2 + (y^2 + z^2): the order of Eigen's unrolled sum for three coefficients */
    return _mm_sqrt_ps(_mm_add_ps(_mm_mul_ps(v.x, v.x), _mm_add_ps(_mm_mul_ps(v.y, v.y), _mm_mul_ps(v.z, v.z))));
  };
  const V3 crosses[3] = {cross(r0, r1), cross(r0, r2), cross(r1, r2)};
  V3 best = crosses[0];
  __m128 best_norm = norm(crosses[0]);
  for (int k = 1; k < 3; ++k) {
    const __m128 nk = norm(crosses[k]);
    const __m128 better = _mm_cmpgt_ps(nk, best_norm);
    best = V3{_mm_blendv_ps(best.x, crosses[k].x, better), _mm_blendv_ps(best.y, crosses[k].y, better),
              _mm_blendv_ps(best.z, crosses[k].z, better)};
    best_norm = _mm_blendv_ps(best_norm, nk, better);
  }
  V3 normal{_mm_div_ps(best.x, best_norm), _mm_div_ps(best.y, best_norm), _mm_div_ps(best.z, best_norm)};
  const __m128 eigenvalue = _mm_mul_ps(lf, w.scale);
  alignas(16) float px[4], py[4], pz[4];
  for (int l = 0; l < 4; ++l) {
    const pcl::PointXYZ& q = cloud.points[w.index[l]];
    px[l] = q.x, py[l] = q.y, pz[l] = q.z;
  }
  const __m128 facing = _mm_sub_ps(_mm_sub_ps(_mm_mul_ps(_mm_xor_ps(_mm_load_ps(px), sign), normal.x),
                                              _mm_mul_ps(_mm_load_ps(py), normal.y)),
                                   _mm_mul_ps(_mm_load_ps(pz), normal.z));
  const __m128 flip = _mm_and_ps(_mm_cmplt_ps(facing, zero), sign);  // towards the sensor
  normal = V3{_mm_xor_ps(normal.x, flip), _mm_xor_ps(normal.y, flip), _mm_xor_ps(normal.z, flip)};
  const __m128 curvature = _mm_and_ps(_mm_cmpgt_ps(eigenvalue, zero),
                                      _mm_andnot_ps(sign, _mm_div_ps(eigenvalue, w.trace)));
  alignas(16) float nx[4], ny[4], nz[4], cv[4];
  alignas(16) int valid[4];
  _mm_store_ps(nx, normal.x), _mm_store_ps(ny, normal.y), _mm_store_ps(nz, normal.z), _mm_store_ps(cv, curvature);
  _mm_store_si128(reinterpret_cast<__m128i*>(valid), w.points);
  for (int l = 0; l < lanes; ++l) {
    pcl::Normal& out = normals.points[w.index[l]];
    if (valid[l] == 0) {  // a window without points
      out.normal_x = out.normal_y = out.normal_z = out.curvature = std::numeric_limits<float>::quiet_NaN();
      continue;
    }
    out.normal_x = nx[l], out.normal_y = ny[l], out.normal_z = nz[l], out.curvature = cv[l];
  }
}

}  // namespace

__attribute__((target("avx2"))) void SolveWindowsAvx2(const pcl::PointCloud<pcl::PointXYZ>& cloud, const Integral& ii,
                                                      const std::vector<Candidate>& candidates,
                                                      pcl::PointCloud<pcl::Normal>& normals) {
  constexpr std::size_t kBatch = 32;
  Group4 groups[kBatch];
  const std::size_t count = candidates.size();
  for (std::size_t first = 0; first < count; first += 4 * kBatch) {
    const std::size_t n = std::min(kBatch, (count - first + 3) / 4);
    for (std::size_t g = 0; g < n; ++g) GroupCovariance(ii, candidates, first + 4 * g, groups[g]);
    GroupEigenvalues(groups, n);
    for (std::size_t g = 0; g < n; ++g)
      GroupNormals(groups[g], static_cast<int>(std::min<std::size_t>(4, count - first - 4 * g)), cloud, normals);
  }
}

}  // namespace sati::perception::internal
#endif
