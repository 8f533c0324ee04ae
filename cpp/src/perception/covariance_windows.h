#pragma once
/* internal: the covariance normals' integral image and windows (covariance_normals.cc), their
   vectorised solve (covariance_normals_avx2.cc), and the entry with the vectorised path
   allowed or not, so that a test can hold the two paths to the same normals. */

#include <cstddef>
#include <cstdint>
#include <vector>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include "cpu_features.h"

namespace sati::perception::internal {

/* The integral image: per cell (the sums over the finite points above and left of it), nine
   planes of sums, of x, y, z (double, as PCL's first order) and of xx, xy, xz, yy, yz, zz
   (float products summed in double, as PCL's second order), and their count; plane k of
   cell i at s[k * cells + i]. One plane per sum lets a vectorised reader load a sum of
   several windows at once. */
struct Integral {
  std::vector<double> s;
  std::vector<unsigned> n;
  std::size_t cells = 0;
  std::size_t stride = 0;  ///< cells per row: the image's width + 1
};

/* A pixel with a window: its index, the window's upper left integral cell and side. */
struct Candidate {
  std::uint32_t index, ul;
  int r;
};

void EstimateCovarianceNormals(const pcl::PointCloud<pcl::PointXYZ>& cloud, float smoothing_size,
                               float max_depth_change_factor, pcl::PointCloud<pcl::Normal>& normals, bool vectorised);

#if defined(SATI_HAVE_AVX2)
/* The normals of the candidates' windows, four at a time, in batches of groups (each window
   as WindowCovariance, SmallestEigenvalues and StoreNormal take it): the same float and double
   operations in the same order in every lane (no FMA: the target adds AVX2 only), so the
   normals are the scalar path's to the bit. Needs CpuHasAvx2(). */
void SolveWindowsAvx2(const pcl::PointCloud<pcl::PointXYZ>& cloud, const Integral& integral,
                      const std::vector<Candidate>& candidates, pcl::PointCloud<pcl::Normal>& normals);
#endif

}  // namespace sati::perception::internal
