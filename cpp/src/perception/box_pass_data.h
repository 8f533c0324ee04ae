#pragma once
/* internal: what the box fit's passes (box_passes.h) read and write, and which vector path
   they take. */

#include <algorithm>
#include <cstddef>
#include <cstdint>

#include <Eigen/Core>

#include "tail_selection.h"

#include "cpu_features.h"
#if defined(SATI_HAVE_AVX2)
#include <immintrin.h>
#endif

namespace sati::perception::internal {

/* The table's frame: in-plane basis (u, v), unit normal n, offset d (height = n . p + d). */
struct PlaneFrame {
  Eigen::Vector3d u, v, n;
  double d;
};

/* The points' coordinates u, v and heights h (arrays of the points' count), and how many are
   at least Project's min_height high with their bounding rectangle (lo = +inf, hi = -inf when
   none is). */
struct Projection {
  double* u;
  double* v;
  double* h;
  std::size_t raised_count = 0;
  Eigen::Vector2d raised_lo, raised_hi;
};

/* The occupancy grid: nx x ny cells of size cell from origin, cell (i, j) at i * ny + j, and
   one spare byte after them (nx * ny < 2^31). */
struct CellGrid {
  Eigen::Vector2d origin;
  double cell;
  std::size_t nx, ny;
  std::uint8_t* occupied;

  /* The cell of t = x - origin.x() (or y) along an axis of last index `last`, as
     min(last, size_t(t / cell)). */
  std::size_t Index(double t, std::size_t last) const { return std::min(last, static_cast<std::size_t>(t / cell)); }
};

/* The three selections of a box's extents: along its major and minor axes and upwards. */
struct ExtentSelections {
  TailSelection along_major, along_minor, up;
};

/* The five tails a vector pass feeds, held as its locals (its stores into the tails' buffers
   cannot then alias their counts) and stored back at the end. */
struct ExtentTails {
  Tail a_low, a_high, b_low, b_high, h_high;

  explicit ExtentTails(ExtentSelections& s)
      : a_low(s.along_major.low()), a_high(s.along_major.high()), b_low(s.along_minor.low()),
        b_high(s.along_minor.high()), h_high(s.up.high()) {}
  void StoreTo(ExtentSelections& s) const {
    s.along_major.low() = a_low, s.along_major.high() = a_high, s.along_minor.low() = b_low;
    s.along_minor.high() = b_high, s.up.high() = h_high;
  }
};

/* The vector paths, narrowest first. */
enum class BoxSimd { kScalar, kAvx2, kAvx512 };

/* The widest path the passes may take (the CPU's unless lowered: the tests compare each path
   with the scalar definitions on one machine). */
inline BoxSimd& BoxSimdLimit() {
  static BoxSimd limit = BoxSimd::kAvx512;
  return limit;
}

/* Whether the passes take path `simd`: allowed and supported by the CPU (chosen at run time). */
inline bool BoxUses(BoxSimd simd) {
#if defined(SATI_HAVE_AVX2)
  if (BoxSimdLimit() < simd) return false;
  return simd == BoxSimd::kScalar || (simd == BoxSimd::kAvx2 && CpuHasAvx2()) ||
         (simd == BoxSimd::kAvx512 && CpuHasAvx512());
#else
  return simd == BoxSimd::kScalar;
#endif
}

}  // namespace sati::perception::internal
