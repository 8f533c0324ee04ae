#pragma once
/// \file
/// Test data: organized clouds rendered by ray casting from a pinhole camera looking at a
/// table with boxes and cylinders, with Kinect-like depth noise and missing returns.

#include <cstdint>
#include <vector>

#include <Eigen/Geometry>

#include "sati/perception/organized_cloud.h"

namespace sati::perception::testing {

/// A box resting on the table (z = 0 in the world), yawed about world z.
struct SceneBox {
  double x = 0, y = 0, yaw = 0;             ///< centre of the footprint, metres / radians
  double sx = 0.1, sy = 0.06, sz = 0.08;    ///< edge lengths, metres
};

/// An upright cylinder on the table.
struct SceneCylinder {
  double x = 0, y = 0, radius = 0.04, height = 0.12;
};

struct SceneParams {
  int width = 640, height = 480;
  double fx = 525.0, fy = 525.0, cx = 319.5, cy = 239.5;
  /// Table top: z = 0, |x| <= table_half_x, |y| <= table_half_y; a floor at floor_z,
  /// |x|, |y| <= floor_half (beyond it: no return).
  double table_half_x = 0.8, table_half_y = 0.5, floor_z = -0.72, floor_half = 1.1;
  /// Camera at distance from the table centre, elevation above the horizontal (radians),
  /// looking at the table centre from the -y side.
  double distance = 1.0, elevation = 0.9;
  bool noise = true;          ///< sigma = 0.0012 + 0.0019 (z - 0.4)^2 along the ray
  double dropout = 0.03;      ///< probability of a missing return per pixel
  std::uint32_t seed = 1;
  std::vector<SceneBox> boxes;
  std::vector<SceneCylinder> cylinders;
};

struct RenderedScene {
  OrganizedCloud cloud;              ///< in the camera's optical frame
  Eigen::Isometry3d sensor_to_world; ///< the camera pose
};

/// Ray-casts the scene. Deterministic for a given seed.
RenderedScene RenderScene(const SceneParams& scene);

}  // namespace sati::perception::testing
