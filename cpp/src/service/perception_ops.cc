/* The perception op `segment`: the wire format of python/sati/protocol/ops/perception.json
   mapped onto sati::perception::Segment. */
#include <chrono>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>

#include "sati/perception/segmenter.h"
#include "sati/protocol/op_error.h"
#include "sati/service/op_registry.h"

namespace sati::service {
namespace {

using perception::SegmentParams;
using protocol::InvalidArgument;
using protocol::OpError;
using protocol::Value;
using protocol::View;

/* The request's points and colours, viewed in place in the request buffer (which outlives the
   handler): no conversion, no copy. */
struct CloudArgs {
  perception::PointView points;
  const std::uint8_t* rgb = nullptr;
};

CloudArgs ReadCloud(const View& cloud) {
  const std::int64_t width = cloud["width"].as_int(), height = cloud["height"].as_int();
  const std::size_t n = static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
  const std::string_view xyz = cloud["xyz"].as_bin();
  if (xyz.size() != 12 * n)
    throw InvalidArgument("args.cloud.xyz has " + std::to_string(xyz.size()) + " bytes; width*height*3 float32 = " +
                          std::to_string(12 * n) + " bytes expected for " + std::to_string(width) + "x" +
                          std::to_string(height));
  const std::uint8_t* rgb = nullptr;
  if (auto c = cloud.find("rgb")) {
    const std::string_view bytes = c->as_bin();
    if (bytes.size() != 3 * n)
      throw InvalidArgument("args.cloud.rgb has " + std::to_string(bytes.size()) + " bytes; width*height*3 = " +
                            std::to_string(3 * n) + " expected");
    rgb = reinterpret_cast<const std::uint8_t*>(bytes.data());
  }
  return {perception::PointView(xyz.data(), 12, static_cast<std::uint32_t>(width), static_cast<std::uint32_t>(height)),
          rgb};
}

Eigen::Isometry3d ReadPose(const View& pose) {
  const auto t = pose["position"].as_fixed<3>();
  const auto q = pose["orientation"].as_fixed<4>();
  const Eigen::Quaterniond quat(q[3], q[0], q[1], q[2]);
  if (std::abs(quat.norm() - 1.0) > 1e-3)
    throw InvalidArgument("args.sensor_to_world.orientation must be a unit quaternion (x, y, z, w); its norm is " +
                          std::to_string(quat.norm()));
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  out.linear() = quat.normalized().toRotationMatrix();
  out.translation() = Eigen::Vector3d(t[0], t[1], t[2]);
  return out;
}

SegmentParams ReadParams(const std::optional<View>& v) {
  SegmentParams p;
  if (!v) return p;
  p.plane_decimation = static_cast<int>(v->get_int_or("plane_decimation", p.plane_decimation));
  if (v->has("normal_method")) p.normal_method = perception::ParseNormalMethod(std::string((*v)["normal_method"].as_str()));
  p.normal_smoothing_size = v->get_or("normal_smoothing_size", p.normal_smoothing_size);
  p.max_depth_change_factor = v->get_or("max_depth_change_factor", p.max_depth_change_factor);
  p.plane_min_inliers = static_cast<int>(v->get_int_or("plane_min_inliers", p.plane_min_inliers));
  p.plane_angular_threshold = v->get_or("plane_angular_threshold", p.plane_angular_threshold);
  p.plane_distance_threshold = v->get_or("plane_distance_threshold", p.plane_distance_threshold);
  p.plane_max_curvature = v->get_or("plane_max_curvature", p.plane_max_curvature);
  p.up_max_angle = v->get_or("up_max_angle", p.up_max_angle);
  p.optical_up_max_angle = v->get_or("optical_up_max_angle", p.optical_up_max_angle);
  p.table_min_support = v->get_or("table_min_support", p.table_min_support);
  p.sac_distance_threshold = v->get_or("sac_distance_threshold", p.sac_distance_threshold);
  p.sac_max_iterations = static_cast<int>(v->get_int_or("sac_max_iterations", p.sac_max_iterations));
  p.sac_sample_points = static_cast<int>(v->get_int_or("sac_sample_points", p.sac_sample_points));
  p.object_min_height = v->get_or("object_min_height", p.object_min_height);
  p.object_max_height = v->get_or("object_max_height", p.object_max_height);
  if (v->has("clustering")) p.clustering = perception::ParseClusteringMethod(std::string((*v)["clustering"].as_str()));
  p.cluster_tolerance = v->get_or("cluster_tolerance", p.cluster_tolerance);
  p.edge_margin_px = static_cast<int>(v->get_int_or("edge_margin_px", p.edge_margin_px));
  p.cluster_depth_scaled = v->get_bool_or("cluster_depth_scaled", p.cluster_depth_scaled);
  p.min_cluster_size = static_cast<int>(v->get_int_or("min_cluster_size", p.min_cluster_size));
  p.max_cluster_size = static_cast<int>(v->get_int_or("max_cluster_size", p.max_cluster_size));
  p.box_pca_cell_size = v->get_or("box_pca_cell_size", p.box_pca_cell_size);
  p.box_pca_min_height = v->get_or("box_pca_min_height", p.box_pca_min_height);
  p.box_extent_quantile = v->get_or("box_extent_quantile", p.box_extent_quantile);
  p.return_indices = v->get_bool_or("return_indices", p.return_indices);
  return p;
}

Value Vec(const Eigen::Vector3d& v) { return Value::Floats(v.data(), 3); }

Value TableValue(const perception::Table& t) {
  Value hull = Value::MakeArray();
  for (const auto& p : t.hull) hull.push(Vec(p));
  Value out = Value::MakeMap();
  out.set("coefficients", Value::Floats(t.coefficients.data(), 4))
      .set("normal", Vec(t.normal))
      .set("centroid", Vec(t.centroid))
      .set("hull", std::move(hull))
      .set("inlier_count", t.inlier_count)
      .set("angle_to_up", t.angle_to_up)
      .set("confidence", t.confidence);
  return out;
}

Value ObjectValue(const perception::DetectedObject& o) {
  const Eigen::Quaterniond q = o.box.orientation();
  const double xyzw[4] = {q.x(), q.y(), q.z(), q.w()};
  Value out = Value::MakeMap();
  out.set("id", o.id)
      .set("centroid", Vec(o.box.center))
      .set("orientation", Value::Floats(xyzw, 4))
      .set("size", Vec(o.box.size))
      .set("point_count", o.point_count);
  if (o.mean_color) out.set("mean_color", Vec(*o.mean_color));
  if (!o.indices.empty()) {
    Value::Bin bytes(4 * o.indices.size());
    for (std::size_t i = 0; i < o.indices.size(); ++i) {
      const auto idx = static_cast<std::uint32_t>(o.indices[i]);
      std::memcpy(&bytes[4 * i], &idx, 4);  // little-endian host (checked in organized_cloud.cc)
    }
    out.set("indices", std::move(bytes));
  }
  return out;
}

Value Segment(const View& args) {
  const auto t0 = std::chrono::steady_clock::now();
  const CloudArgs cloud = ReadCloud(args["cloud"]);
  std::optional<Eigen::Isometry3d> pose;
  if (auto p = args.find("sensor_to_world")) pose = ReadPose(*p);
  std::optional<Eigen::Vector3d> up;
  if (auto u = args.find("up")) {
    const auto v = u->as_fixed<3>();
    up = Eigen::Vector3d(v[0], v[1], v[2]);
    if (!up->allFinite() || up->norm() < 1e-9) throw InvalidArgument("args.up must be a finite, non-zero direction");
  }
  perception::SegmentResult r;
  double input_ms = 0.0;
  try {  // the library states violated preconditions as std::invalid_argument
    const SegmentParams params = ReadParams(args.find("params"));
    input_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    r = perception::Segment(cloud.points, cloud.rgb, pose, params, up);
  } catch (const std::invalid_argument& e) {
    throw InvalidArgument(e.what());
  }
  if (r.status == perception::SegmentStatus::kNoValidPoints)
    throw InvalidArgument("args.cloud.xyz: " + r.message);
  if (r.status == perception::SegmentStatus::kNoTable) throw OpError("no_table", r.message);

  Value objects = Value::MakeArray();
  for (const auto& o : r.objects) objects.push(ObjectValue(o));
  Value timing = Value::MakeMap();
  timing.set("input", input_ms);
  for (const auto& [stage, ms] : r.timing_ms) timing.set(stage, stage == "total" ? ms + input_ms : ms);
  Value up_value = Value::MakeMap();
  up_value.set("direction", Vec(r.prior.up)).set("source", r.prior.source).set("max_angle", r.prior.max_angle);
  Value out = Value::MakeMap();
  out.set("frame", r.frame).set("method", r.method).set("up", std::move(up_value)).set("table", TableValue(r.table)).set("objects", std::move(objects)).set("timing_ms", std::move(timing));
  return out;
}

}  // namespace

void RegisterPerceptionOps(OpRegistry& registry) {
  registry.Add("segment", [](const View& args) { return Segment(args); });
}

}  // namespace sati::service
