#include "sati/perception/height_band.h"

#include <cstddef>

#include "height_scan.h"

namespace sati::perception {
namespace {

/* The indices of the points whose height above the table, n . p + d, lies in [lo, hi], in
   order, into `band` (its storage reused across frames). */
void HeightBand(const PointView& cloud, const Table& table, double lo, double hi, std::vector<int>& band) {
  band.clear();
  internal::ScanHeightBand(cloud, table.coefficients.head<3>().cast<float>(), static_cast<float>(table.coefficients[3]),
                           static_cast<float>(lo), static_cast<float>(hi), [&band](std::size_t first, unsigned mask) {
                             for (; mask != 0; mask &= mask - 1)
                               band.push_back(static_cast<int>(first) + __builtin_ctz(mask));
                           });
}

}  // namespace

std::vector<int> ExtractBandPoints(const PointView& cloud, const Table& table, const SegmentParams& params) {
  std::vector<int> band;
  ExtractBandPoints(cloud, table, params, band);
  return band;
}

void ExtractBandPoints(const PointView& cloud, const Table& table, const SegmentParams& params,
                       std::vector<int>& band) {
  HeightBand(cloud, table, params.object_min_height, params.object_max_height, band);
}

}  // namespace sati::perception
