#pragma once
/// \file
/// The perception pipeline: table, objects and oriented boxes from one organized cloud.

#include <array>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Geometry>

#include "sati/perception/organized_cloud.h"
#include "sati/perception/oriented_box.h"
#include "sati/perception/segment_params.h"
#include "sati/perception/table_detection.h"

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
  Table table;              ///< valid when status is kOk
  std::vector<DetectedObject> objects;
  /// Milliseconds per stage, in pipeline order, ending with "total".
  std::vector<std::pair<std::string, double>> timing_ms;
};

/// Runs the pipeline: decimate, normals, planes and table (DetectTable), prism
/// (ExtractPrismPoints), clustering (ClusterObjects), one pseudo-2D PCA box per object
/// (FitPseudo2dBox with reference_x = the result frame's x axis).
/// \param[in] cloud organized cloud in the sensor frame.
/// \param[in] sensor_to_world the sensor's pose; with it "up" is world +z and every output is
///   in the world frame, without it outputs are in the sensor frame.
/// \param[in] params settings (ValidateParams).
/// \returns status kNoValidPoints for a cloud with no finite point, kNoTable when no plane
///   qualifies; zero objects is a normal kOk result.
/// \throws std::invalid_argument on bad params, an empty cloud or a non-finite pose.
SegmentResult Segment(const OrganizedCloud& cloud, const std::optional<Eigen::Isometry3d>& sensor_to_world,
                      const SegmentParams& params);

}  // namespace sati::perception
