#pragma once
/* internal: exact order statistics of a stream of values, selected among its tails only
   (the boxes' extent quantiles, oriented_box.cc). */

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <memory>
#include <vector>

namespace sati::perception::internal {

/* Scratch memory kept between calls: a floor's big clusters are tens of thousands of points,
   so no allocation, no zero-filling and no page faults per object and frame; only the part a
   call writes is touched. */
template <typename T>
class Scratch {
 public:
  T* Get(std::size_t n) {
    if (n > capacity_) data_.reset(new T[n]), capacity_ = n;
    return data_.get();
  }

 private:
  std::unique_ptr<T[]> data_;
  std::size_t capacity_ = 0;
};

/* The values of one tail kept so far: those at or beyond cut, in buf[0, kept); buf has room
   for 7 values more than the selection's count (a vector store of eight may run past). */
struct Tail {
  double cut;
  double* buf;
  std::size_t kept;
};

/* The k-th smallest (0-based, k < n) of a[0, n), exactly nth_element's value; a and tmp (room
   for n values) are overwritten. Each pass splits the values around a pivot into those below
   and above it with no branch per value (both sides written, the right one's end advanced:
   nth_element's branches mispredict on every other value of an unordered tail), the values
   equal to the pivot only counted (ties end the search), and goes on in the side holding k,
   swapping the buffers' roles. The pivot is the median of three values spread over the
   range, as nth_element's, or their smallest (largest) when k lies in the first (last)
   eighth: k's side is then likely the small one (a quantile's cut in a sample). The last 8
   values or fewer are sorted by insertion (nth_element's set-up cost more on the many short
   tails of small objects). */
inline double SelectRank(double* a, std::size_t n, std::size_t k, double* tmp) {
  while (n > 8) {
    double x0 = a[n / 4], x1 = a[n / 2], x2 = a[n - 1 - n / 4];
    if (x1 < x0) std::swap(x0, x1);
    if (x2 < x1) std::swap(x1, x2);
    if (x1 < x0) std::swap(x0, x1);
    const double pivot = k < n / 8 ? x0 : k >= n - n / 8 ? x2 : x1;
    std::size_t below = 0, above_start = n;
    for (std::size_t i = 0; i < n; ++i) {
      const double x = a[i];
      tmp[below] = x, tmp[above_start - 1] = x;  // both within the unfilled [below, above_start)
      below += static_cast<std::size_t>(x < pivot), above_start -= static_cast<std::size_t>(pivot < x);
    }
    if (k < below) {
      n = below;
    } else if (k < above_start) {
      return pivot;
    } else {
      k -= above_start, n -= above_start;
      tmp += above_start;
    }
    std::swap(a, tmp);
  }
  for (std::size_t i = 1; i < n; ++i)  // at most 8 values: insertion sort
    for (std::size_t j = i; j > 0 && a[j] < a[j - 1]; --j) std::swap(a[j], a[j - 1]);
  return a[k];
}

/* The k-th smallest (0-based) of values, which stay as they are. */
inline double KthSmallest(const std::vector<double>& values, std::size_t k) {
  thread_local std::vector<double> copy, tmp;
  copy.assign(values.begin(), values.end()), tmp.resize(values.size());
  return SelectRank(copy.data(), copy.size(), k, tmp.data());
}

/* The order statistics of rank lo and hi (0-based, lo <= hi < n) of n values fed one at a time
   (Add, or straight into the tails for a caller that tests the cuts itself), exactly the
   values nth_element over all of them gives, but selected among the tails only. Cuts taken
   from a sample of the values, a little beyond the ranks, keep the values at or below the lower
   cut and at or above the upper one. When a tail kept holds at least as many values as its
   rank needs, the rank's order statistic is the tail's own (every value not kept lies beyond
   the cut); when not (a misleading sample), Finish says so and the caller feeds every value
   again after Open, which keeps them all: the plain selection. The cuts only set how much is
   kept, never the result. */
class TailSelection {
 public:
  /* As lo: only the upper rank is wanted. */
  static constexpr std::size_t kNone = ~std::size_t{0};

  /* Starts a selection of n values; sample: some of them, spread over the stream. */
  void Plan(std::size_t n, std::size_t lo, std::size_t hi, const std::vector<double>& sample) {
    n_ = n, lo_ = lo, hi_ = hi;
    low_.buf = lo_scratch_.Get(n + 7), high_.buf = hi_scratch_.Get(n + 7);  // 7 spare: see Tail
    Open();
    const std::size_t m = sample.size();
    /* Sample values to take so that the cut keeps `needed` values or more, with a margin of 4
       standard deviations of the sample's count below the needed quantile, plus 4. */
    const auto sample_rank = [&](std::size_t needed) {
      const double expected = static_cast<double>(needed) * static_cast<double>(m) / static_cast<double>(n);
      return static_cast<std::size_t>(std::ceil(expected + 4.0 * std::sqrt(expected) + 4.0));
    };
    if (lo_ != kNone) {
      const std::size_t r = sample_rank(lo_ + 1);
      if (r < m) low_.cut = KthSmallest(sample, r - 1);
    }
    const std::size_t r = sample_rank(n - hi_);
    if (r < m) high_.cut = KthSmallest(sample, m - r);  // the r-th largest
  }

  /* Opens the cuts and forgets the values kept: every value fed from now on is kept. */
  void Open() {
    low_.kept = high_.kept = 0;
    low_.cut = lo_ == kNone ? -kInf : kInf, high_.cut = -kInf;
  }

  /* The tails (a caller feeding them itself keeps x in low when x <= low.cut, in high when
     x >= high.cut); low keeps nothing when lo = kNone. */
  Tail& low() { return low_; }
  Tail& high() { return high_; }

  void Add(double x) {
    if (x <= low_.cut) low_.buf[low_.kept++] = x;
    if (x >= high_.cut) high_.buf[high_.kept++] = x;
  }

  /* The order statistics of rank lo (left unset when lo = kNone) and hi; false (both unset)
     when a tail kept too few values. */
  bool Finish(double* low, double* high) {
    if ((lo_ != kNone && low_.kept < lo_ + 1) || high_.kept < n_ - hi_) return false;
    double* const tmp = tmp_scratch_.Get(std::max(low_.kept, high_.kept));
    if (lo_ != kNone) *low = SelectRank(low_.buf, low_.kept, lo_, tmp);
    const std::size_t k = hi_ - (n_ - high_.kept);  // hi's rank among the kept upper tail
    *high = SelectRank(high_.buf, high_.kept, k, tmp);
    return true;
  }

 private:
  static constexpr double kInf = std::numeric_limits<double>::infinity();
  Scratch<double> lo_scratch_, hi_scratch_, tmp_scratch_;
  Tail low_{kInf, nullptr, 0}, high_{-kInf, nullptr, 0};
  std::size_t n_ = 0, lo_ = 0, hi_ = 0;
};

}  // namespace sati::perception::internal
