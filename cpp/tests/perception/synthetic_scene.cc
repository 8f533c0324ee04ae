#include "synthetic_scene.h"

#include <cmath>
#include <limits>
#include <random>

namespace sati::perception::testing {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

struct Hit {
  double t = kInf;
  std::uint8_t r = 0, g = 0, b = 0;
};

void Keep(Hit& best, double t, std::uint8_t r, std::uint8_t g, std::uint8_t b) {
  if (t > 1e-6 && t < best.t) best = Hit{t, r, g, b};
}

/* Ray o + t d against the horizontal plane z = h, limited to |x| <= hx, |y| <= hy. */
double PlaneHit(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double h, double hx, double hy) {
  if (std::abs(d.z()) < 1e-12) return kInf;
  const double t = (h - o.z()) / d.z();
  const Eigen::Vector3d p = o + t * d;
  return (std::abs(p.x()) <= hx && std::abs(p.y()) <= hy) ? t : kInf;
}

double BoxHit(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const SceneBox& b) {
  /* Slabs in the box frame. */
  const Eigen::Matrix3d r = Eigen::AngleAxisd(b.yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Vector3d c(b.x, b.y, b.sz / 2);
  const Eigen::Vector3d lo = r.transpose() * (o - c), ld = r.transpose() * d;
  const Eigen::Vector3d half(b.sx / 2, b.sy / 2, b.sz / 2);
  double t0 = -kInf, t1 = kInf;
  for (int i = 0; i < 3; ++i) {
    if (std::abs(ld[i]) < 1e-12) {
      if (std::abs(lo[i]) > half[i]) return kInf;
      continue;
    }
    double a = (-half[i] - lo[i]) / ld[i], z = (half[i] - lo[i]) / ld[i];
    if (a > z) std::swap(a, z);
    t0 = std::max(t0, a), t1 = std::min(t1, z);
  }
  return (t0 <= t1 && t0 > 0) ? t0 : kInf;
}

double CylinderHit(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const SceneCylinder& c) {
  double best = kInf;
  const double ox = o.x() - c.x, oy = o.y() - c.y;
  const double a = d.x() * d.x() + d.y() * d.y();
  const double bq = 2 * (ox * d.x() + oy * d.y());
  const double cq = ox * ox + oy * oy - c.radius * c.radius;
  const double disc = bq * bq - 4 * a * cq;
  if (a > 1e-12 && disc >= 0) {
    const double t = (-bq - std::sqrt(disc)) / (2 * a);
    const double z = o.z() + t * d.z();
    if (t > 0 && z >= 0 && z <= c.height) best = t;
  }
  if (std::abs(d.z()) > 1e-12) {  // top cap
    const double t = (c.height - o.z()) / d.z();
    const Eigen::Vector3d p = o + t * d;
    if (t > 0 && std::hypot(p.x() - c.x, p.y() - c.y) <= c.radius) best = std::min(best, t);
  }
  return best;
}

Eigen::Isometry3d CameraPose(const SceneParams& s) {
  const Eigen::Vector3d eye(0.0, -s.distance * std::cos(s.elevation), s.distance * std::sin(s.elevation));
  const Eigen::Vector3d forward = (-eye).normalized();  // looks at the origin
  const Eigen::Vector3d right = forward.cross(Eigen::Vector3d::UnitZ()).normalized();
  const Eigen::Vector3d down = forward.cross(right);
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear().col(0) = right;
  pose.linear().col(1) = down;
  pose.linear().col(2) = forward;
  pose.translation() = eye;
  return pose;
}

}  // namespace

RenderedScene RenderScene(const SceneParams& s) {
  RenderedScene out;
  out.sensor_to_world = CameraPose(s);
  const Eigen::Matrix3d rot = out.sensor_to_world.linear();
  const Eigen::Vector3d eye = out.sensor_to_world.translation();
  std::vector<float> xyz(static_cast<std::size_t>(s.width) * s.height * 3);
  std::vector<std::uint8_t> rgb(xyz.size());
  std::mt19937 rng(s.seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int v = 0; v < s.height; ++v) {
    for (int u = 0; u < s.width; ++u) {
      const Eigen::Vector3d ray_cam((u - s.cx) / s.fx, (v - s.cy) / s.fy, 1.0);  // z = 1: t is depth
      const Eigen::Vector3d d = rot * ray_cam;
      Hit hit;
      Keep(hit, PlaneHit(eye, d, 0.0, s.table_half_x, s.table_half_y), 150, 110, 70);
      Keep(hit, PlaneHit(eye, d, s.floor_z, s.floor_half, s.floor_half), 90, 90, 90);
      for (const auto& b : s.boxes) Keep(hit, BoxHit(eye, d, b), 200, 40, 40);
      for (const auto& c : s.cylinders) Keep(hit, CylinderHit(eye, d, c), 40, 60, 200);
      const std::size_t i = static_cast<std::size_t>(v) * s.width + u;
      const double noise = gauss(rng), drop = uniform(rng);
      if (!std::isfinite(hit.t) || drop < s.dropout) {
        xyz[3 * i] = xyz[3 * i + 1] = xyz[3 * i + 2] = nan;
        continue;
      }
      double z = hit.t;
      if (s.noise) z += (0.0012 + 0.0019 * (z - 0.4) * (z - 0.4)) * noise;
      const Eigen::Vector3d p = ray_cam * z;
      xyz[3 * i] = static_cast<float>(p.x());
      xyz[3 * i + 1] = static_cast<float>(p.y());
      xyz[3 * i + 2] = static_cast<float>(p.z());
      rgb[3 * i] = hit.r, rgb[3 * i + 1] = hit.g, rgb[3 * i + 2] = hit.b;
    }
  }
  out.cloud = MakeOrganizedCloud(s.width, s.height, xyz.data(), rgb.data());
  return out;
}

}  // namespace sati::perception::testing
