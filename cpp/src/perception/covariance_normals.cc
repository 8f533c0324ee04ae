#include "sati/perception/covariance_normals.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include <Eigen/Core>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "covariance_windows.h"
#include "cpu_features.h"

namespace sati::perception {
namespace {

using internal::Candidate;
using internal::Integral;

/* PCL's depth-change map (0 at a jump larger than factor (|z| + 1) 2 to the right or below,
   or next to a missing return) turned into its chamfer distance map, with PCL's exact passes
   (they read one element past a row's end, the next row's first, as PCL does). Each pass
   takes a pixel's minimum over the row before it (or after it) four pixels at a time, then
   the chain along the row: a minimum of the same sums, in another order (exact). */
void DistanceMap(const pcl::PointCloud<pcl::PointXYZ>& cloud, float factor, std::vector<float>& dist) {
  const std::size_t w = cloud.width, h = cloud.height, size = w * h;
  /* Reused across calls: no allocation and no page faults per frame. */
  thread_local std::vector<std::uint8_t> change;
  change.assign(size, 255);
  std::uint8_t* const mark = change.data();
  const pcl::PointXYZ* const points = cloud.points.data();
  for (std::size_t ri = 0; ri + 1 < h; ++ri)
    for (std::size_t ci = 0; ci + 1 < w; ++ci) {
      const std::size_t index = ri * w + ci;
      const float depth = points[index].z, right = points[index + 1].z, down = points[index + w].z;
      const float jump = factor * (std::abs(depth) + 1.0f) * 2.0f;
      /* Without a branch (a jump is rare, a missing return not): 0 clears, 255 keeps. */
      const bool here = !std::isfinite(depth);
      const bool to_right = (std::fabs(depth - right) > jump) | here | !std::isfinite(right);
      const bool to_down = (std::fabs(depth - down) > jump) | here | !std::isfinite(down);
      const auto keep_right = static_cast<std::uint8_t>(to_right ? 0 : 255);
      const auto keep_down = static_cast<std::uint8_t>(to_down ? 0 : 255);
      mark[index] &= static_cast<std::uint8_t>(keep_right & keep_down);
      mark[index + 1] &= keep_right;
      mark[index + w] &= keep_down;
    }
  dist.resize(size);
  const float far = static_cast<float>(w + h);
  for (std::size_t i = 0; i < size; ++i) dist[i] = mark[i] == 0 ? 0.0f : far;
  float* d = dist.data();
  /* cur[c] = min(cur[c], other[c - 1] + 1.4, other[c] + 1, other[c + 1] + 1.4) for c in [c0, c1). */
  auto from_row = [](float* cur, const float* other, std::size_t c0, std::size_t c1) {
    std::size_t c = c0;
#if defined(__SSE2__)
    const __m128 one = _mm_set1_ps(1.0f), diagonal = _mm_set1_ps(1.4f);
    for (; c + 4 <= c1; c += 4) {
      const __m128 m = _mm_min_ps(_mm_min_ps(_mm_add_ps(_mm_loadu_ps(other + c - 1), diagonal),
                                             _mm_add_ps(_mm_loadu_ps(other + c), one)),
                                  _mm_add_ps(_mm_loadu_ps(other + c + 1), diagonal));
      _mm_storeu_ps(cur + c, _mm_min_ps(m, _mm_loadu_ps(cur + c)));
    }
#endif
    for (; c < c1; ++c)
      cur[c] = std::min(cur[c], std::min(std::min(other[c - 1] + 1.4f, other[c] + 1.0f), other[c + 1] + 1.4f));
  };
  for (std::size_t ri = 1; ri < h; ++ri) {
    float* cur = d + ri * w;
    from_row(cur, cur - w, 1, w);  // reads the row before's c + 1 = w: this row's first (kept)
    for (std::size_t ci = 1; ci < w; ++ci) cur[ci] = std::min(cur[ci], cur[ci - 1] + 1.0f);
  }
  for (std::ptrdiff_t ri = static_cast<std::ptrdiff_t>(h) - 2; ri >= 0; --ri) {
    float* cur = d + ri * static_cast<std::ptrdiff_t>(w);
    from_row(cur, cur + w, 0, w - 1);  // reads the next row's c - 1 = -1: this row's last (kept)
    for (std::ptrdiff_t ci = static_cast<std::ptrdiff_t>(w) - 2; ci >= 0; --ci) cur[ci] = std::min(cur[ci], cur[ci + 1] + 1.0f);
  }
}

/* Each cell is the cell above plus the running sum of its row: one addition per value on the
   row's dependency chain (the four-term update, above + left - above-left, has three). Sums of
   float terms of 24 significant bits over a frame stay exact in double unless the terms span
   more than about 2^25 in magnitude; any other difference of the two orders is double
   rounding, far below the float covariance that is taken from the cells. */
void IntegralImage(const pcl::PointCloud<pcl::PointXYZ>& cloud, Integral& out) {
  const std::size_t w = cloud.width, h = cloud.height, stride = w + 1, cells = stride * (h + 1);
  out.cells = cells, out.stride = stride;
  out.s.resize(9 * cells);
  out.n.resize(cells);
  for (int k = 0; k < 9; ++k) std::fill_n(out.s.begin() + static_cast<std::ptrdiff_t>(k * cells), stride, 0.0);
  std::fill_n(out.n.begin(), stride, 0u);
  /* The nine sums written out (a loop over them kept the running sums in memory). */
  double* const s0 = out.s.data();
  double *const s1 = s0 + cells, *const s2 = s1 + cells, *const s3 = s2 + cells, *const s4 = s3 + cells;
  double *const s5 = s4 + cells, *const s6 = s5 + cells, *const s7 = s6 + cells, *const s8 = s7 + cells;
  unsigned* const n = out.n.data();
  for (std::size_t r = 0; r < h; ++r) {
    const std::size_t row = (r + 1) * stride;
    s0[row] = s1[row] = s2[row] = s3[row] = s4[row] = s5[row] = s6[row] = s7[row] = s8[row] = 0.0;
    n[row] = 0;
    double r0 = 0, r1 = 0, r2 = 0, r3 = 0, r4 = 0, r5 = 0, r6 = 0, r7 = 0, r8 = 0;
    unsigned run_n = 0;
    for (std::size_t c = 0; c < w; ++c) {
      const pcl::PointXYZ& p = cloud.points[r * w + c];
      if (std::isfinite(p.x + p.y + p.z)) {
        r0 += p.x, r1 += p.y, r2 += p.z;
        r3 += p.x * p.x, r4 += p.x * p.y, r5 += p.x * p.z;
        r6 += p.y * p.y, r7 += p.y * p.z, r8 += p.z * p.z;
        ++run_n;
      }
      const std::size_t at = row + c + 1, up = at - stride;
      s0[at] = s0[up] + r0, s1[at] = s1[up] + r1, s2[at] = s2[up] + r2;
      s3[at] = s3[up] + r3, s4[at] = s4[up] + r4, s5[at] = s5[up] + r5;
      s6[at] = s6[up] + r6, s7[at] = s7[up] + r7, s8[at] = s8[up] + r8;
      n[at] = n[up] + run_n;
    }
  }
}

/* One window waiting for its eigen solve: the covariance scaled to entries in [-1, 1] (a, b,
   c, d, e, f = m00, m01, m02, m11, m12, m22), its scale and trace, the pixel, and the Newton state. */
struct Window {
  float m[6];
  float scale;
  float trace;  ///< of the unscaled covariance
  std::size_t index;
  double c0, c1, c2, lambda;
  bool active;
};

/* The smallest eigenvalue of each window's m, the smallest root of det(lambda I - m) =
   lambda^3 - c2 lambda^2 + c1 lambda - c0, by Newton's method from 0: the polynomial is
   increasing and concave left of its smallest root, so the iterates approach it from below.
   As PCL, a determinant below float epsilon or a root <= 0 gives 0. The windows of a row are
   iterated together, one step of each per sweep, so the steps of different windows (a chain of
   dependent divisions each) overlap in the pipeline; every window takes exactly the steps it
   would take alone (the same operations in the same order, the same exits), so the roots are
   the same to the bit. */
void SmallestEigenvalues(std::vector<Window>& windows) {
  for (Window& w : windows) {
    const double a = w.m[0], b = w.m[1], c = w.m[2], d = w.m[3], e = w.m[4], f = w.m[5];
    w.c0 = a * d * f + 2.0 * b * c * e - a * e * e - d * c * c - f * b * b;
    w.c1 = a * d - b * b + a * f - c * c + d * f - e * e;
    w.c2 = a + d + f;
    w.lambda = 0.0;
    w.active = std::abs(w.c0) >= std::numeric_limits<float>::epsilon();
  }
  bool any = true;
  for (int it = 0; it < 16 && any; ++it) {
    any = false;
    for (Window& w : windows) {
      const double lambda = w.lambda;
      const double p = ((lambda - w.c2) * lambda + w.c1) * lambda - w.c0;
      const double dp = (3.0 * lambda - 2.0 * w.c2) * lambda + w.c1;
      const bool step_taken = w.active && dp > 0.0;
      const double step = step_taken ? p / dp : 0.0;
      w.lambda = lambda - step;
      /* Quadratic convergence: after a step below 1e-5 the root is within ~1e-10 / gap (the
         matrix is scaled to entries in [-1, 1]), below the float rounding of the shifted
         matrix the eigenvector is taken from; PCL's float roots are no closer. */
      w.active = step_taken && std::abs(step) > 1e-5;
      any = any || w.active;
    }
  }
  for (Window& w : windows)
    if (!(w.lambda > 0.0)) w.lambda = 0.0;
}

/* The eigenvector of the window's smallest eigenvalue as PCL takes it, the longest cross
   product of two rows of m - lambda I, turned towards the sensor at p, and the curvature. */
void StoreNormal(const Window& w, const pcl::PointXYZ& p, pcl::Normal& out) {
  Eigen::Matrix3f shifted;
  shifted << w.m[0], w.m[1], w.m[2], w.m[1], w.m[3], w.m[4], w.m[2], w.m[4], w.m[5];
  shifted.diagonal().array() -= static_cast<float>(w.lambda);
  const Eigen::Vector3f r0 = shifted.row(0), r1 = shifted.row(1), r2 = shifted.row(2);
  const Eigen::Vector3f crosses[3] = {r0.cross(r1), r0.cross(r2), r1.cross(r2)};
  int best = 0;
  float best_norm = crosses[0].norm();
  for (int k = 1; k < 3; ++k) {
    const float norm = crosses[k].norm();
    if (norm > best_norm) best_norm = norm, best = k;
  }
  Eigen::Vector3f normal = crosses[best] / best_norm;  // 0 / 0 = NaN for a degenerate window, as PCL
  const float eigenvalue = static_cast<float>(w.lambda) * w.scale;
  if (-p.x * normal.x() - p.y * normal.y() - p.z * normal.z() < 0) normal = -normal;  // towards the sensor
  out.normal_x = normal.x(), out.normal_y = normal.y(), out.normal_z = normal.z();
  out.curvature = eigenvalue > 0.0f ? std::abs(eigenvalue / w.trace) : 0.0f;
}

/* The scaled covariance of the r x r window whose upper left cell is ul, as PCL's
   computePointNormal; false for a window without points. */
bool WindowCovariance(const Integral& ii, std::size_t ul, int r, Window& out) {
  const std::size_t ur = ul + r, ll = ul + r * ii.stride, lr = ll + r;
  const unsigned count = ii.n[lr] + ii.n[ul] - ii.n[ur] - ii.n[ll];
  if (count == 0) return false;
  float s[9];
  for (int k = 0; k < 9; ++k) {
    const double* plane = ii.s.data() + k * ii.cells;
    s[k] = static_cast<float>(plane[lr] + plane[ul] - plane[ur] - plane[ll]);
  }
  const float n = static_cast<float>(count);
  const float cov[6] = {s[3] - s[0] * s[0] / n, s[4] - s[0] * s[1] / n, s[5] - s[0] * s[2] / n,
                        s[6] - s[1] * s[1] / n, s[7] - s[1] * s[2] / n, s[8] - s[2] * s[2] / n};
  float scale = 0.0f;
  for (float v : cov) scale = std::max(scale, std::abs(v));
  if (scale <= std::numeric_limits<float>::min()) scale = 1.0f;
  for (int k = 0; k < 6; ++k) out.m[k] = cov[k] / scale;
  out.scale = scale;
  out.trace = cov[0] + cov[3] + cov[5];
  return true;
}

}  // namespace

namespace internal {

void EstimateCovarianceNormals(const pcl::PointCloud<pcl::PointXYZ>& cloud, float smoothing_size,
                               float max_depth_change_factor, pcl::PointCloud<pcl::Normal>& normals, bool vectorised) {
  /* Reused across calls (the service segments one frame after another): no allocation and
     no page faults per frame. */
  thread_local std::vector<float> dist;
  thread_local Integral integral;
  thread_local std::vector<Candidate> candidates;
  const int w = static_cast<int>(cloud.width), h = static_cast<int>(cloud.height);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  normals.resize(cloud.size());
  normals.width = cloud.width, normals.height = cloud.height, normals.is_dense = false;
  /* Every pixel without a normal is set NaN once: the border here, the others as they are
     found to have no window (no separate pass over the normals). */
  auto set_missing = [&normals, nan](std::size_t i) {
    pcl::Normal& n = normals.points[i];
    n.normal_x = n.normal_y = n.normal_z = n.curvature = nan;
  };
  const int border = static_cast<int>(smoothing_size);
  if (w <= 2 * border || h <= 2 * border) {
    for (std::size_t i = 0; i < normals.size(); ++i) set_missing(i);
    return;
  }
  for (int ri = 0; ri < h; ++ri) {
    const bool inside = ri >= border && ri < h - border;
    for (int ci = 0; ci < w; ci = inside && ci == border - 1 ? w - border : ci + 1)
      set_missing(static_cast<std::size_t>(ri) * w + ci);
  }
  DistanceMap(cloud, max_depth_change_factor, dist);
  IntegralImage(cloud, integral);
  /* The pixels with a window: finite, with a smoothing radius above 2 pixels. Written by
     index into storage that only grows (no push_back per pixel). */
  candidates.resize(static_cast<std::size_t>(w - 2 * border) * static_cast<std::size_t>(h - 2 * border));
  std::size_t found = 0;
  for (int ri = border; ri < h - border; ++ri) {
    const pcl::PointXYZ* points = cloud.points.data() + static_cast<std::size_t>(ri) * w;
    const float* row_dist = dist.data() + static_cast<std::size_t>(ri) * w;
    for (int ci = border; ci < w - border; ++ci) {
      const float depth = points[ci].z;
      const float smoothing = std::min(row_dist[ci], smoothing_size + depth / 10.0f);
      const std::size_t index = static_cast<std::size_t>(ri) * w + ci;
      if (!std::isfinite(depth) || !(smoothing > 2.0f)) {
        set_missing(index);
        continue;
      }
      const int r = static_cast<int>(smoothing);
      const std::size_t ul =
          static_cast<std::size_t>(ri - r / 2) * integral.stride + static_cast<std::size_t>(ci - r / 2);
      candidates[found++] = Candidate{static_cast<std::uint32_t>(index), static_cast<std::uint32_t>(ul), r};
    }
  }
  candidates.resize(found);
#if defined(SATI_HAVE_AVX2)
  if (vectorised && CpuHasAvx2()) {
    SolveWindowsAvx2(cloud, integral, candidates, normals);
    return;
  }
#endif
  (void)vectorised;
  /* Scalar: the windows' eigen solves batched by about an image row (SmallestEigenvalues). */
  thread_local std::vector<Window> windows;
  for (std::size_t first = 0; first < candidates.size(); first += 256) {
    windows.clear();
    const std::size_t last = std::min(candidates.size(), first + 256);
    for (std::size_t k = first; k < last; ++k) {
      Window window;
      window.index = candidates[k].index;
      if (WindowCovariance(integral, candidates[k].ul, candidates[k].r, window)) windows.push_back(window);
      else set_missing(window.index);
    }
    SmallestEigenvalues(windows);
    for (const Window& window : windows) StoreNormal(window, cloud.points[window.index], normals.points[window.index]);
  }
}

}  // namespace internal

void EstimateCovarianceNormals(const pcl::PointCloud<pcl::PointXYZ>& cloud, float smoothing_size,
                               float max_depth_change_factor, pcl::PointCloud<pcl::Normal>& normals) {
  internal::EstimateCovarianceNormals(cloud, smoothing_size, max_depth_change_factor, normals, true);
}

}  // namespace sati::perception
