#pragma once
/* internal: PCL's perpendicular-plane RANSAC model with a vectorised inlier count, for the
   unorganized table's plane search (sac_table_detection.cc). */

#include <vector>

#include <pcl/point_types.h>
#include <pcl/sample_consensus/sac_model_perpendicular_plane.h>

namespace sati::perception::internal {

/* pcl::SampleConsensusModelPerpendicularPlane whose countWithinDistance, the work of every
   RANSAC hypothesis, counts the same points (the same float operations as PCL's standard
   loop: |(a x + c z) + (b y + d)| < threshold, Eigen's order for a 4-float dot product) over
   a copy of the points in x, y, z arrays, 8 at a time with AVX2, else 4 with SSE2, and whose
   selectWithinDistance (the best model's inliers) picks the same points and distances 8 at a
   time. Samples, validity and coefficients are PCL's, so RandomSampleConsensus draws and keeps
   the same hypotheses and inliers. */
class CountingPlaneModel : public pcl::SampleConsensusModelPerpendicularPlane<pcl::PointXYZ> {
 public:
  /* The model over every point of cloud (as SACSegmentation builds it: indices 0..n-1, not
     random). */
  explicit CountingPlaneModel(const pcl::PointCloud<pcl::PointXYZ>::ConstPtr& cloud);

  std::size_t countWithinDistance(const Eigen::VectorXf& model_coefficients, double threshold) const override;
  /* PCL's selection (inliers in index order, error_sqr_dists_ their |h| as PCL stores it),
     except that an invalid model clears both (PCL logs an error and leaves them). */
  void selectWithinDistance(const Eigen::VectorXf& model_coefficients, double threshold,
                            pcl::Indices& inliers) override;

 private:
  std::vector<float> x_, y_, z_;
};

/* The number of points i of (x, y, z) with |(a x_i + c z_i) + (b y_i + d)| < threshold for the
   plane (a, b, c, d) (CountingPlaneModel's count, exposed for its test). */
std::size_t CountNearPlane(const std::vector<float>& x, const std::vector<float>& y, const std::vector<float>& z,
                           const float plane[4], double threshold);

/* The points CountNearPlane counts, in index order, into indices, with their |(a x_i + c z_i) +
   (b y_i + d)| (as double) into distances; both are cleared first (selectWithinDistance's
   selection, exposed for its test). */
void SelectNearPlane(const std::vector<float>& x, const std::vector<float>& y, const std::vector<float>& z,
                     const float plane[4], double threshold, pcl::Indices& indices, std::vector<double>& distances);

}  // namespace sati::perception::internal
