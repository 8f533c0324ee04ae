#pragma once
/// \file
/// The settings of the perception pipeline, with defaults suited to Kinect/Xtion-class
/// RGB-D data (VGA, fx ~ 525 px) of a tabletop 0.5-2 m from the sensor.

#include <cstdint>
#include <string>

namespace sati::perception {

/// How surface normals are estimated (pcl::IntegralImageNormalEstimation methods).
enum class NormalMethod { kAverage3dGradient, kCovarianceMatrix, kSimple3dGradient, kAverageDepthChange };

/// How object points are grouped into objects.
enum class ClusteringMethod {
  kOrganized,  ///< pcl::EuclideanClusterComparator + OrganizedConnectedComponentSegmentation
  kKdTree,     ///< pcl::EuclideanClusterExtraction over a kd-tree
};

/// Every setting of Segment(). Pixel counts are at the cloud's full resolution unless said
/// otherwise; lengths in metres, angles in radians.
struct SegmentParams {
  /// Normals and planes are computed on the cloud sub-sampled by this factor in each image
  /// direction (1 = full resolution). Objects are always extracted at full resolution. 5 (with
  /// smoothing 25) gave the same planes at 0.6x the normals' and planes' time but slightly
  /// different boxes and a flaky engine pick; 6 tilts the plane by up to 1.6 deg
  /// (docs/perception.md, "Decimation 5").
  int plane_decimation = 4;
  /// covariance_matrix holds on every shared real cloud and variation at smoothing 20 and 30;
  /// average_3d_gradient only at 20, not at 10 or 30 (docs/perception.md, "Defaults by
  /// measurement").
  NormalMethod normal_method = NormalMethod::kCovarianceMatrix;
  /// Integral-image smoothing window, full-resolution pixels (divided by plane_decimation: 5
  /// decimated pixels; with decimation 5 keep 25, as 20 there tilted a real plane by 0.45 deg).
  double normal_smoothing_size = 20.0;
  /// Depth change (relative to depth) beyond which neighbours are not smoothed together.
  double max_depth_change_factor = 0.02;
  /// Smallest planar region, in full-resolution points (divided by plane_decimation^2).
  int plane_min_inliers = 4000;
  /// Largest angle between the normals of neighbouring points of one plane.
  double plane_angular_threshold = 0.07;
  /// Largest difference of plane offset between neighbouring points of one plane (at 1 m;
  /// scaled with depth squared as PCL does).
  double plane_distance_threshold = 0.02;
  /// Largest curvature (smallest eigenvalue / trace of the covariance) of a planar region.
  double plane_max_curvature = 0.01;
  /// With a known up (sensor pose, or an up given by the caller): the table's normal must
  /// lie within this angle of up; a plane outside the cone is never the table.
  double up_max_angle = 0.785398;  // 45 deg
  /// Without a known up, "up" is the optical-frame convention -y (a camera held roughly
  /// level, at most tilted down); the cone is wider because such cameras are usually pitched
  /// down 40-55 deg at a table or floor (the shared real frames: ~43 deg; the synthetic
  /// scenes: 52 deg). A side wall is 90 deg from -y, a wall ahead 90 deg + the pitch.
  double optical_up_max_angle = 1.22173;  // 70 deg
  /// Smallest table, as a share of the finite points of the decimated cloud.
  double table_min_support = 0.05;
  /// Object points lie between these heights above the table plane. 2 cm drops rug edges,
  /// cables and floor steps; lower it for flat objects (a phone, a book).
  double object_min_height = 0.02;
  double object_max_height = 0.5;
  /// Unorganized path: largest point-to-plane distance of a table inlier (SAC), metres.
  double sac_distance_threshold = 0.015;
  /// Unorganized path: SAC iterations, and points the SAC samples from (a seeded random
  /// subset; the plane is then refitted to every inlier of the full cloud).
  int sac_max_iterations = 200;
  int sac_sample_points = 5000;
  ClusteringMethod clustering = ClusteringMethod::kOrganized;
  /// Organized clouds: an object with a pixel within this many pixels of the edge of the
  /// image's valid region (the rows and columns that hold finite points) is cut by the field
  /// of view, its box is not its extent, and it is not reported; 0 keeps every object.
  int edge_margin_px = 5;
  /// Largest distance between neighbouring points of one object, at 1 m depth. Must stay
  /// below the gap between objects that should be told apart (2 cm at 1 m in the tests).
  double cluster_tolerance = 0.01;
  /// Organized clustering: scale the tolerance with depth^2 beyond 1 m (sensor noise and
  /// pixel spacing grow with depth), i.e. tolerance * max(1, z^2), z in metres. Both
  /// clusterings: the smallest object is min_cluster_size / max(1, z^2) at mean depth z.
  bool cluster_depth_scaled = true;
  /// Smallest and largest object, in full-resolution points. 300 drops the thin "veils" of
  /// mixed points that stereo and ToF sensors leave along silhouettes. With
  /// cluster_depth_scaled the smallest is min_cluster_size / z^2 for an object at mean depth
  /// z > 1 m (its pixel count falls as 1 / z^2): the stacking scene's 3.5 cm cube, 1.18 m
  /// from the simulated head camera, has 260 points in the band, above its 215.
  int min_cluster_size = 300;
  int max_cluster_size = 300000;
  /// Grid cell for the boxes' 2D PCA (FitPseudo2dBox); 0 = plain PCA of all points.
  double box_pca_cell_size = 0.005;
  /// The 2D PCA uses only points at least this high above the plane (table points that
  /// depth noise lifts into the object band sit at its foot), unless fewer than 3 are.
  double box_pca_min_height = 0.01;
  /// Fraction of points ignored at each end when taking a box's extents (noise outliers);
  /// 0 = strict minimum and maximum as in the paper.
  double box_extent_quantile = 0.01;
  /// Return each object's point indices (row-major pixel indices of the input cloud).
  bool return_indices = false;
};

/// Parses "average_3d_gradient", "covariance_matrix", "simple_3d_gradient",
/// "average_depth_change". \throws std::invalid_argument on any other name.
NormalMethod ParseNormalMethod(const std::string& name);
/// Parses "organized" or "kdtree". \throws std::invalid_argument on any other name.
ClusteringMethod ParseClusteringMethod(const std::string& name);
const char* ToString(NormalMethod method);
const char* ToString(ClusteringMethod method);

/// Checks ranges (decimation 1..16, positive sizes, min < max, ...).
/// \throws std::invalid_argument naming the first bad field.
void ValidateParams(const SegmentParams& params);

}  // namespace sati::perception
