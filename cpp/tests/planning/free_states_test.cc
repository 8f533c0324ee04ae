#include "ompl/free_states.h"

#include <gtest/gtest.h>

#include <cmath>

namespace sati::planning {
namespace {

/* A state is known free only after it was added, exactly (the next double up is another
   state), until Clear; past the cap nothing more is kept. */
TEST(FreeStatesTest, KnowsExactlyTheAddedStatesUpToTheCap) {
  internal::FreeStates known(3);
  const double a[3] = {0.1, -0.2, 0.3};
  double b[3] = {0.1, -0.2, 0.3};
  b[2] = std::nextafter(b[2], 1.0);
  EXPECT_FALSE(known.Contains(a, 3));
  known.Add(a, 3);
  EXPECT_TRUE(known.Contains(a, 3));
  EXPECT_FALSE(known.Contains(b, 3));
  EXPECT_FALSE(known.Contains(a, 2));  // fewer values: another state
  const double c[3] = {1, 2, 3}, d[3] = {4, 5, 6}, e[3] = {7, 8, 9};
  known.Add(c, 3);
  known.Add(d, 3);
  known.Add(e, 3);  // the fourth: over the cap
  EXPECT_TRUE(known.Contains(d, 3));
  EXPECT_FALSE(known.Contains(e, 3));
  known.Clear();
  EXPECT_FALSE(known.Contains(a, 3));
}

}  // namespace
}  // namespace sati::planning
