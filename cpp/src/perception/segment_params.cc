#include "sati/perception/segment_params.h"

#include <stdexcept>

namespace sati::perception {

NormalMethod ParseNormalMethod(const std::string& name) {
  if (name == "average_3d_gradient") return NormalMethod::kAverage3dGradient;
  if (name == "covariance_matrix") return NormalMethod::kCovarianceMatrix;
  if (name == "simple_3d_gradient") return NormalMethod::kSimple3dGradient;
  if (name == "average_depth_change") return NormalMethod::kAverageDepthChange;
  throw std::invalid_argument("unknown normal_method '" + name +
                              "' (expected average_3d_gradient, covariance_matrix, "
                              "simple_3d_gradient or average_depth_change)");
}

ClusteringMethod ParseClusteringMethod(const std::string& name) {
  if (name == "organized") return ClusteringMethod::kOrganized;
  if (name == "kdtree") return ClusteringMethod::kKdTree;
  throw std::invalid_argument("unknown clustering '" + name + "' (expected organized or kdtree)");
}

const char* ToString(NormalMethod method) {
  switch (method) {
    case NormalMethod::kAverage3dGradient: return "average_3d_gradient";
    case NormalMethod::kCovarianceMatrix: return "covariance_matrix";
    case NormalMethod::kSimple3dGradient: return "simple_3d_gradient";
    case NormalMethod::kAverageDepthChange: return "average_depth_change";
  }
  return "?";
}

const char* ToString(ClusteringMethod method) {
  return method == ClusteringMethod::kOrganized ? "organized" : "kdtree";
}

namespace {
void Require(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument("params." + what);
}
}  // namespace

void ValidateParams(const SegmentParams& p) {
  Require(p.plane_decimation >= 1 && p.plane_decimation <= 16, "plane_decimation must be in 1..16");
  Require(p.normal_smoothing_size > 0, "normal_smoothing_size must be positive");
  Require(p.max_depth_change_factor > 0, "max_depth_change_factor must be positive");
  Require(p.plane_min_inliers >= 3, "plane_min_inliers must be at least 3");
  Require(p.plane_angular_threshold > 0, "plane_angular_threshold must be positive");
  Require(p.plane_distance_threshold > 0, "plane_distance_threshold must be positive");
  Require(p.plane_max_curvature > 0, "plane_max_curvature must be positive");
  Require(p.up_max_angle >= 0 && p.up_max_angle <= 3.15, "up_max_angle must be in [0, pi]");
  Require(p.optical_up_max_angle >= 0 && p.optical_up_max_angle <= 3.15, "optical_up_max_angle must be in [0, pi]");
  Require(p.table_min_support >= 0 && p.table_min_support <= 1, "table_min_support must be in [0, 1]");
  Require(p.sac_distance_threshold > 0, "sac_distance_threshold must be positive");
  Require(p.sac_max_iterations >= 1, "sac_max_iterations must be at least 1");
  Require(p.sac_sample_points >= 3, "sac_sample_points must be at least 3");
  Require(p.object_min_height < p.object_max_height,
          "object_min_height must be below object_max_height");
  Require(p.cluster_tolerance > 0, "cluster_tolerance must be positive");
  Require(p.edge_margin_px >= 0, "edge_margin_px must be >= 0");
  Require(p.min_cluster_size >= 3, "min_cluster_size must be at least 3");
  Require(p.box_pca_cell_size >= 0, "box_pca_cell_size must be >= 0");
  Require(p.box_pca_min_height >= 0, "box_pca_min_height must be >= 0");
  Require(p.box_extent_quantile >= 0 && p.box_extent_quantile < 0.5,
          "box_extent_quantile must be in [0, 0.5)");
  Require(p.max_cluster_size >= p.min_cluster_size,
          "max_cluster_size must be at least min_cluster_size");
}

}  // namespace sati::perception
