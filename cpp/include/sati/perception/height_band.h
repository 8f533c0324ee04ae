#pragma once
/// \file
/// The points in a height band above the table: one linear pass over the full frame.

#include <vector>

#include "sati/perception/point_view.h"
#include "sati/perception/segment_params.h"
#include "sati/perception/table_detection.h"

namespace sati::perception {

/// Indices of the points between params.object_min_height and params.object_max_height
/// above the table plane, anywhere in the cloud (a linear pass). Whether a group of them stands
/// on the table is decided per object (KeepObjectsOnTable), so that an object standing on the
/// plane but partly outside its hull (at the image border, overhanging) stays whole.
/// \param[in] cloud the full-resolution cloud (organized or not).
/// \param[in] table the support plane, normal facing up.
/// \returns sorted indices.
std::vector<int> ExtractBandPoints(const PointView& cloud, const Table& table, const SegmentParams& params);

/// As above, into band (cleared first; its storage is reused, e.g. across a stream's frames).
void ExtractBandPoints(const PointView& cloud, const Table& table, const SegmentParams& params,
                       std::vector<int>& band);

}  // namespace sati::perception
