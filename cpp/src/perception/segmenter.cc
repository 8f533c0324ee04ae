#include "sati/perception/segmenter.h"

#include <chrono>
#include <cmath>
#include <stdexcept>

#include "sati/perception/object_extraction.h"

namespace sati::perception {
namespace {

using Clock = std::chrono::steady_clock;
double MsSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

bool IsFinite(const Eigen::Isometry3d& pose) { return pose.matrix().allFinite(); }

std::optional<Eigen::Vector3d> MeanColor(const std::uint8_t* rgb, const std::vector<int>& indices) {
  if (rgb == nullptr) return std::nullopt;
  /* Integer sums (exact, as the doubles' were below 2^53, and three independent additions per
     point instead of a chain of double ones). */
  std::uint64_t r = 0, g = 0, b = 0;
  for (int i : indices) {
    const std::uint8_t* c = rgb + 3 * static_cast<std::size_t>(i);
    r += c[0], g += c[1], b += c[2];
  }
  return Eigen::Vector3d(static_cast<double>(r), static_cast<double>(g), static_cast<double>(b)) /
         static_cast<double>(indices.size());
}

/* Re-expresses the table in the frame of pose (p_out = pose * p_in). */
Table TransformTable(const Table& t, const Eigen::Isometry3d& pose) {
  Table out = t;
  out.normal = pose.linear() * t.normal;
  out.centroid = pose * t.centroid;
  for (auto& v : out.hull) v = pose * v;
  /* -d n is the plane's point closest to the old origin; its image lies on the new plane. */
  const Eigen::Vector3d on_plane = pose * (-t.coefficients[3] * t.normal);
  out.coefficients << out.normal, -out.normal.dot(on_plane);
  return out;
}

}  // namespace

namespace {

/* The table of either path into detection, with its stage timings added to result; false when
   the cloud has no finite point. */
bool FindTable(const PointView& cloud, const UpPrior& prior, const SegmentParams& params, SegmentResult& result,
               TableDetection& detection) {
  if (result.method == "unorganized") {
    if (!HasFinitePoint(cloud)) return false;
    detection = DetectTableUnorganized(cloud, prior, params);
    result.timing_ms.emplace_back("sample", detection.normals_ms);
    result.timing_ms.emplace_back("planes", detection.planes_ms);
    result.timing_ms.emplace_back("hull", detection.hull_ms);
    return true;
  }
  const auto t0 = Clock::now();
  const auto small = DecimateOrganized(cloud, params.plane_decimation);
  result.timing_ms.emplace_back("decimate", MsSince(t0));
  /* Each block keeps a finite point when it has one: the decimated cloud has a finite point
     exactly when the cloud has (no extra pass over the full frame). */
  if (!HasFinitePoint(*small)) return false;
  if (small->width < 3 || small->height < 3)
    throw std::invalid_argument("the cloud is too small for plane_decimation " +
                                std::to_string(params.plane_decimation));
  detection = DetectTable(small, prior, params);
  result.timing_ms.emplace_back("normals", detection.normals_ms);
  result.timing_ms.emplace_back("planes", detection.planes_ms);
  result.timing_ms.emplace_back("hull", detection.hull_ms);
  return true;
}

}  // namespace

SegmentResult Segment(const OrganizedCloud& cloud, const std::optional<Eigen::Isometry3d>& sensor_to_world,
                      const SegmentParams& params, const std::optional<Eigen::Vector3d>& up_in_sensor) {
  if (!cloud.xyz || cloud.xyz->empty()) throw std::invalid_argument("the cloud is empty");
  if (cloud.has_rgb() && cloud.rgb.size() != 3 * cloud.xyz->size())
    throw std::invalid_argument("rgb must hold 3 bytes per point");
  return Segment(cloud.points(), cloud.has_rgb() ? cloud.rgb.data() : nullptr, sensor_to_world, params, up_in_sensor);
}

SegmentResult Segment(const PointView& cloud, const std::uint8_t* rgb,
                      const std::optional<Eigen::Isometry3d>& sensor_to_world, const SegmentParams& params,
                      const std::optional<Eigen::Vector3d>& up_in_sensor) {
  ValidateParams(params);
  if (cloud.empty()) throw std::invalid_argument("the cloud is empty");
  if (sensor_to_world && !IsFinite(*sensor_to_world))
    throw std::invalid_argument("sensor_to_world is not finite");

  SegmentResult result;
  result.frame = sensor_to_world ? "world" : "sensor";
  result.method = cloud.width() >= 3 && cloud.height() >= 3 ? "organized" : "unorganized";
  result.prior = ResolveUp(sensor_to_world, up_in_sensor, params);
  const auto t_start = Clock::now();
  TableDetection detection;
  if (!FindTable(cloud, result.prior, params, result, detection)) {
    result.status = SegmentStatus::kNoValidPoints;
    result.message = "the cloud has no finite point (every point is NaN or infinite)";
    result.timing_ms.clear();
    return result;
  }
  if (!detection.table) {
    result.status = SegmentStatus::kNoTable;
    result.message = detection.message;
    result.timing_ms.emplace_back("total", MsSince(t_start));
    return result;
  }
  const Table& table = *detection.table;

  auto t0 = Clock::now();
  /* Reused across calls (the service segments one frame after another): no allocation and no
     page faults for the band's indices per frame. */
  thread_local std::vector<int> candidates;
  ExtractBandPoints(cloud, table, params, candidates);
  result.timing_ms.emplace_back("band", MsSince(t0));

  t0 = Clock::now();
  SegmentParams cluster_params = params;
  if (result.method == "unorganized") cluster_params.clustering = ClusteringMethod::kKdTree;
  auto clusters = KeepObjectsOnTable(cloud, ClusterObjects(cloud, candidates, cluster_params), table);
  if (result.method == "organized") clusters = DropCutByImageEdge(cloud, std::move(clusters), params.edge_margin_px);
  result.timing_ms.emplace_back("clustering", MsSince(t0));

  t0 = Clock::now();
  const Eigen::Isometry3d pose = sensor_to_world.value_or(Eigen::Isometry3d::Identity());
  /* The result frame's x axis, seen from the sensor; its y axis if x is along the normal. */
  Eigen::Vector3d reference_x = pose.linear().transpose() * Eigen::Vector3d::UnitX();
  if (std::abs(reference_x.dot(table.normal)) > 0.99)
    reference_x = pose.linear().transpose() * Eigen::Vector3d::UnitY();
  for (std::size_t i = 0; i < clusters.size(); ++i) {
    DetectedObject obj;
    obj.id = static_cast<int>(i);
    obj.box = FitPseudo2dBox(cloud, clusters[i], table.coefficients, reference_x,
                             params.box_pca_cell_size, params.box_extent_quantile,
                             params.box_pca_min_height);
    obj.box.center = pose * obj.box.center;
    obj.box.axes = pose.linear() * obj.box.axes;
    obj.point_count = static_cast<int>(clusters[i].size());
    obj.mean_color = MeanColor(rgb, clusters[i]);
    if (params.return_indices) obj.indices = clusters[i];
    result.objects.push_back(std::move(obj));
  }
  result.table = sensor_to_world ? TransformTable(table, pose) : table;
  if (sensor_to_world) result.prior.up = Eigen::Vector3d::UnitZ();
  result.timing_ms.emplace_back("boxes", MsSince(t0));
  result.timing_ms.emplace_back("total", MsSince(t_start));
  return result;
}

}  // namespace sati::perception
