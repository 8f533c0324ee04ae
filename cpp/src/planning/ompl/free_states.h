#pragma once
/* internal: the states one search has found free, so that a motion validator can skip the
   quick check of an end it has seen before (RRTConnect checks a goal-tree motion from a state
   it has just checked towards a tree state; the simplifier checks motions between path
   states). */

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <vector>

namespace sati::planning::internal {

class FreeStates {
 public:
  /* At most max_states are kept (later ones are forgotten: memory stays bounded, about 4.5 MB
     for 7 joints; a second-long search in clutter adds about 10 000). */
  explicit FreeStates(std::size_t max_states = 1 << 16) : max_states_(max_states) { Clear(); }

  void Clear() {
    values_.clear();
    slots_.assign(kFirstSlots, 0);
    count_ = dim_ = 0;
  }
  /* The n values at v are free (under the setting the search checks with). One search's
     states all have the same n; a state of another n is not kept. */
  void Add(const double* v, std::size_t n) {
    if (count_ >= max_states_ || n == 0) return;
    if (count_ == 0) dim_ = n;
    if (n != dim_ || Contains(v, n)) return;
    if (2 * (count_ + 1) > slots_.size()) Grow();
    values_.insert(values_.end(), v, v + n);
    Place(static_cast<std::uint32_t>(count_++));
  }
  /* True when exactly these n values were added since the last Clear. */
  bool Contains(const double* v, std::size_t n) const {
    if (n != dim_ || count_ == 0) return false;
    const std::size_t mask = slots_.size() - 1;
    for (std::size_t s = Hash(v) & mask; slots_[s] != 0; s = (s + 1) & mask)
      if (std::equal(v, v + n, State(slots_[s] - 1))) return true;
    return false;
  }

 private:
  static constexpr std::size_t kFirstSlots = 1024;  // a power of two

  std::uint64_t Hash(const double* v) const {
    std::uint64_t h = 1469598103934665603ull;  // FNV-1a over the values' bits
    for (std::size_t k = 0; k < dim_; ++k) {
      std::uint64_t bits;
      std::memcpy(&bits, v + k, sizeof bits);
      h = (h ^ bits) * 1099511628211ull;
      h ^= h >> 29;
    }
    return h;
  }
  const double* State(std::uint32_t index) const { return values_.data() + index * dim_; }
  /* Open addressing with linear probing; a slot holds a state's index + 1, 0 when empty. */
  void Place(std::uint32_t index) {
    const std::size_t mask = slots_.size() - 1;
    std::size_t s = Hash(State(index)) & mask;
    while (slots_[s] != 0) s = (s + 1) & mask;
    slots_[s] = index + 1;
  }
  void Grow() {
    slots_.assign(2 * slots_.size(), 0);
    for (std::uint32_t i = 0; i < count_; ++i) Place(i);
  }

  std::size_t max_states_;
  std::vector<double> values_;        // count_ states of dim_ values, one after another
  std::vector<std::uint32_t> slots_;  // a power-of-two size, at most half full
  std::size_t count_ = 0, dim_ = 0;
};

}  // namespace sati::planning::internal
