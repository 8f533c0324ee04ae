#pragma once
/// \file
/// Which pairs of robot links are never checked against each other (MoveIt's "allowed
/// collision matrix"), with the reason each pair was disabled.

#include <string>
#include <vector>

namespace sati::planning {

/// A disabled link pair; reason is "Adjacent", "Default", "Always", "Never" or "User" (SRDF).
struct DisabledPair {
  int link1 = -1;
  int link2 = -1;
  std::string reason;
};

class AllowedCollisions {
 public:
  AllowedCollisions() = default;
  /// \param[in] num_links the robot's link count; every pair starts enabled (checked).
  explicit AllowedCollisions(int num_links);

  /// Disables the pair (a, b) (order-free). Keeps the first reason given.
  /// \throws std::out_of_range if a or b is not a link index.
  void Disable(int a, int b, const std::string& reason);
  /// True when the pair is not checked. Same link: always true.
  bool disabled(int a, int b) const;
  int num_links() const { return n_; }
  /// Every disabled pair (link1 < link2), in index order.
  std::vector<DisabledPair> pairs() const;
  /// Number of disabled pairs with that reason.
  int Count(const std::string& reason) const;

 private:
  int n_ = 0;
  std::vector<std::string> reason_;  // n_*n_, empty = enabled
};

}  // namespace sati::planning
