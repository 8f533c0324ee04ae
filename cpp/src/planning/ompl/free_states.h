#pragma once
/* internal: the states one search has found free, so that a motion validator can skip the
   quick check of an end it has seen before (RRTConnect checks a goal-tree motion from a state
   it has just checked towards a tree state; the simplifier checks motions between path
   states). */

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <unordered_set>
#include <vector>

namespace sati::planning::internal {

class FreeStates {
 public:
  /* At most max_states are kept (later ones are forgotten: memory stays bounded, about 7 MB
     for 7 joints; a second-long search in clutter adds about 10 000). */
  explicit FreeStates(std::size_t max_states = 1 << 16) : max_states_(max_states) {}

  void Clear() { states_.clear(); }
  /* The n values at v are free (under the setting the search checks with). */
  void Add(const double* v, std::size_t n) {
    if (states_.size() < max_states_) states_.emplace(v, v + n);
  }
  /* True when exactly these n values were added since the last Clear. */
  bool Contains(const double* v, std::size_t n) const {
    scratch_.assign(v, v + n);
    return states_.count(scratch_) > 0;
  }

 private:
  struct Hash {
    std::size_t operator()(const std::vector<double>& values) const {
      std::uint64_t h = 1469598103934665603ull;  // FNV-1a over the values' bits
      for (const double x : values) {
        std::uint64_t bits;
        std::memcpy(&bits, &x, sizeof bits);
        h = (h ^ bits) * 1099511628211ull;
        h ^= h >> 29;
      }
      return static_cast<std::size_t>(h);
    }
  };
  std::size_t max_states_;
  std::unordered_set<std::vector<double>, Hash> states_;
  mutable std::vector<double> scratch_;
};

}  // namespace sati::planning::internal
