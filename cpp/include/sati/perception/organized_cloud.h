#pragma once
/// \file
/// The input of the perception pipeline: one organized XYZ cloud with optional colours.

#include <cstddef>
#include <cstdint>
#include <vector>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include "sati/perception/point_view.h"

namespace sati::perception {

/// An organized cloud in the sensor frame (x right, y down, z forward for a camera, but any
/// frame works). Points with no return are NaN.
struct OrganizedCloud {
  pcl::PointCloud<pcl::PointXYZ>::Ptr xyz;
  /// Row-major RGB, 3 bytes per point, or empty when the sensor has no colour.
  std::vector<std::uint8_t> rgb;

  int width() const { return xyz ? static_cast<int>(xyz->width) : 0; }
  /// The points as the pipeline reads them (empty without xyz).
  PointView points() const { return xyz ? PointView(*xyz) : PointView(); }
  int height() const { return xyz ? static_cast<int>(xyz->height) : 0; }
  bool has_rgb() const { return !rgb.empty(); }
};

/// Builds a cloud from packed buffers (the wire format of the `segment` op).
/// \param[in] width,height image size in pixels, each >= 1.
/// \param[in] xyz width*height*3 float32 values, row-major, little-endian, any alignment.
///   A point with any non-finite coordinate becomes all-NaN (no return).
/// \param[in] rgb width*height*3 bytes, or nullptr.
/// \throws std::invalid_argument if a size is zero.
OrganizedCloud MakeOrganizedCloud(int width, int height, const void* xyz, const std::uint8_t* rgb);

/// As MakeOrganizedCloud, into out, reusing its storage when the point count is unchanged.
/// out.xyz must not be shared with a reader while this runs.
/// \throws std::invalid_argument if a size is zero.
void AssignOrganizedCloud(int width, int height, const void* xyz, const std::uint8_t* rgb, OrganizedCloud& out);

/// Whether any point has finite x, y and z (stops at the first one).
bool HasFinitePoint(const PointView& cloud);

/// Number of points with finite x, y and z.
std::size_t CountFinitePoints(const PointView& cloud);

/// Sub-samples an organized cloud by factor in each image direction: the result has
/// ceil(width/factor) x ceil(height/factor) pixels; pixel (r, c) is the first finite point
/// (row-major) of the input's factor x factor block at (r*factor, c*factor), or all-NaN when
/// the block has none. \throws std::invalid_argument if factor < 1.
pcl::PointCloud<pcl::PointXYZ>::Ptr DecimateOrganized(const PointView& cloud, int factor);

}  // namespace sati::perception
