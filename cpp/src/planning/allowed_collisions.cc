#include "sati/planning/allowed_collisions.h"

#include <stdexcept>

namespace sati::planning {

AllowedCollisions::AllowedCollisions(int num_links)
    : n_(num_links), reason_(static_cast<std::size_t>(num_links) * num_links) {}

void AllowedCollisions::Disable(int a, int b, const std::string& reason) {
  if (a < 0 || b < 0 || a >= n_ || b >= n_) {
    throw std::out_of_range("AllowedCollisions::Disable: link index out of range");
  }
  if (a == b) return;
  auto& r1 = reason_[static_cast<std::size_t>(a) * n_ + b];
  if (!r1.empty()) return;
  r1 = reason;
  reason_[static_cast<std::size_t>(b) * n_ + a] = reason;
}

bool AllowedCollisions::disabled(int a, int b) const {
  if (a == b) return true;
  return !reason_[static_cast<std::size_t>(a) * n_ + b].empty();
}

std::vector<DisabledPair> AllowedCollisions::pairs() const {
  std::vector<DisabledPair> out;
  for (int a = 0; a < n_; ++a) {
    for (int b = a + 1; b < n_; ++b) {
      const auto& r = reason_[static_cast<std::size_t>(a) * n_ + b];
      if (!r.empty()) out.push_back({a, b, r});
    }
  }
  return out;
}

int AllowedCollisions::Count(const std::string& reason) const {
  int count = 0;
  for (const auto& p : pairs()) count += p.reason == reason ? 1 : 0;
  return count;
}

}  // namespace sati::planning
