#pragma once
/* Short vectors for the planning tests: V({1, 2, 3}). */

#include <Eigen/Core>
#include <initializer_list>

namespace sati::planning::testing {

inline Eigen::VectorXd V(std::initializer_list<double> v) {
  Eigen::VectorXd out(static_cast<Eigen::Index>(v.size()));
  Eigen::Index i = 0;
  for (double x : v) out[i++] = x;
  return out;
}

}  // namespace sati::planning::testing
