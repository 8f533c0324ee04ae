#pragma once
/// \file
/// The perception pipeline: table, objects and oriented boxes from one organized cloud.

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Geometry>

#include "sati/perception/organized_cloud.h"
#include "sati/perception/oriented_box.h"
#include "sati/perception/point_view.h"
#include "sati/perception/segment_params.h"
#include "sati/perception/table_detection.h"
#include "sati/perception/up_prior.h"

namespace sati::perception {

/// One object on the table, in the result's frame.
struct DetectedObject {
  int id = 0;  ///< 0..n-1, by decreasing point count
  OrientedBox box;
  int point_count = 0;
  /// Mean colour (r, g, b) in 0..255, when the cloud has colours.
  std::optional<Eigen::Vector3d> mean_color;
  /// Row-major pixel indices into the input cloud, when params.return_indices.
  std::vector<int> indices;
};

/// What Segment() can report. kNoTable and kNoValidPoints happen in normal use.
enum class SegmentStatus { kOk, kNoTable, kNoValidPoints };

struct SegmentResult {
  SegmentStatus status = SegmentStatus::kOk;
  std::string message;      ///< why, when status is not kOk
  std::string frame;        ///< "world" with a sensor pose, else "sensor"
  /// "organized" (integral-image normals + organized multi-plane segmentation + organized
  /// components) or "unorganized" (RANSAC + kd-tree Euclidean clustering), by the cloud's layout.
  std::string method;
  UpPrior prior;            ///< the up the table was judged against (sensor frame)
  Table table;              ///< valid when status is kOk
  std::vector<DetectedObject> objects;
  /// Milliseconds per stage, in pipeline order, ending with "total".
  std::vector<std::pair<std::string, double>> timing_ms;
};

/// Runs the pipeline. An organized cloud (height >= 3): decimate, normals, planes and table
/// (DetectTable), the height band (ExtractBandPoints), organized clustering (ClusterObjects),
/// the objects standing on the table (KeepObjectsOnTable), one pseudo-2D PCA box per object
/// (FitPseudo2dBox with reference_x = the result frame's x axis). An unorganized cloud
/// (height 1, or width or height below 3): DetectTableUnorganized and kd-tree clustering, the
/// rest the same.
/// \param[in] cloud the cloud in the sensor frame.
/// \param[in] sensor_to_world the sensor's pose; with it "up" is world +z and every output is
///   in the world frame, without it outputs are in the sensor frame.
/// \param[in] params settings (ValidateParams).
/// \param[in] up_in_sensor "up" in the sensor frame when the pose is unknown (ResolveUp).
/// \returns status kNoValidPoints for a cloud with no finite point, kNoTable when no plane
///   qualifies (message says why); zero objects is a normal kOk result.
/// \throws std::invalid_argument on bad params, an empty cloud, a zero up or a non-finite pose.
SegmentResult Segment(const OrganizedCloud& cloud, const std::optional<Eigen::Isometry3d>& sensor_to_world,
                      const SegmentParams& params,
                      const std::optional<Eigen::Vector3d>& up_in_sensor = std::nullopt);

/// As above on points viewed in place (the `segment` op's request buffer: no conversion).
/// \param[in] cloud the points, in the sensor frame; a point with a non-finite coordinate is
///   a missing return.
/// \param[in] rgb 3 bytes per point of cloud, row-major, or nullptr.
/// \throws std::invalid_argument as above.
SegmentResult Segment(const PointView& cloud, const std::uint8_t* rgb,
                      const std::optional<Eigen::Isometry3d>& sensor_to_world, const SegmentParams& params,
                      const std::optional<Eigen::Vector3d>& up_in_sensor = std::nullopt);

}  // namespace sati::perception
