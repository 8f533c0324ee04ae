#pragma once
/// \file
/// A read-only view of a cloud's points held elsewhere: the pipeline reads the request's
/// packed float buffer in place instead of converting it into a PCL cloud first.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>

#include <Eigen/Core>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

namespace sati::perception {

/// Points as x, y, z float32 triples at a fixed byte stride (12 for the wire format's packed
/// triples, 16 for PCL's PointXYZ), row-major over width x height pixels, any alignment. A
/// point with any non-finite coordinate is a missing return (no conversion marks it: readers
/// test Finite or compute with it, non-finite in, non-finite out). The viewed memory must
/// outlive the view and not change while it is read.
class PointView {
 public:
  PointView() = default;

  /// \param[in] data the first point's x; \param[in] stride_bytes >= 12, bytes from one point
  ///   to the next; \param[in] width,height the image size (height 1 for an unorganized cloud).
  PointView(const void* data, std::size_t stride_bytes, std::uint32_t width, std::uint32_t height)
      : bytes_(static_cast<const unsigned char*>(data)), stride_(stride_bytes), width_(width), height_(height) {}

  /// Views a PCL cloud (implicit: every pipeline function taking a view takes a PCL cloud).
  PointView(const pcl::PointCloud<pcl::PointXYZ>& cloud)  // NOLINT(google-explicit-constructor)
      : PointView(cloud.points.data(), sizeof(pcl::PointXYZ), cloud.width, cloud.height) {
    if (static_cast<std::size_t>(width_) * height_ != cloud.size())  // a cloud resized without its layout
      width_ = static_cast<std::uint32_t>(cloud.size()), height_ = 1;
  }

  std::uint32_t width() const { return width_; }
  std::uint32_t height() const { return height_; }
  std::size_t size() const { return static_cast<std::size_t>(width_) * height_; }
  bool empty() const { return size() == 0; }
  bool isOrganized() const { return height_ > 1; }
  std::size_t stride_bytes() const { return stride_; }
  /// The first byte of point i (for vectorised readers).
  const unsigned char* bytes(std::size_t i) const { return bytes_ + i * stride_; }

  /// Point i (0 <= i < size()).
  Eigen::Vector3f operator[](std::size_t i) const {
    Eigen::Vector3f p;
    std::memcpy(p.data(), bytes(i), 3 * sizeof(float));
    return p;
  }
  /// Coordinate k (0 = x, 1 = y, 2 = z) of point i.
  float coord(std::size_t i, int k) const {
    float v;
    std::memcpy(&v, bytes(i) + k * sizeof(float), sizeof v);
    return v;
  }
  float z(std::size_t i) const { return coord(i, 2); }
  /// Whether point i has finite x, y and z (a return).
  bool Finite(std::size_t i) const {
    const Eigen::Vector3f p = (*this)[i];
    return std::isfinite(p.x()) && std::isfinite(p.y()) && std::isfinite(p.z());
  }

 private:
  const unsigned char* bytes_ = nullptr;
  std::size_t stride_ = 12;
  std::uint32_t width_ = 0, height_ = 0;
};

}  // namespace sati::perception
