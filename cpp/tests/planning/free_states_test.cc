#include "ompl/free_states.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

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
  known.Add(a, 2);  // after a Clear, a search of another dimension
  EXPECT_TRUE(known.Contains(a, 2));
  EXPECT_FALSE(known.Contains(a, 3));
}

/* Many states (the table grows past its first size) are all kept and found, and no other. */
TEST(FreeStatesTest, ThousandsOfStatesAreAllFound) {
  internal::FreeStates known;
  std::vector<double> values;
  for (int i = 0; i < 5000; ++i)
    for (int k = 0; k < 7; ++k) values.push_back(std::sin(0.37 * i + k));
  for (int i = 0; i < 5000; ++i) known.Add(&values[7 * i], 7);
  for (int i = 0; i < 5000; ++i) ASSERT_TRUE(known.Contains(&values[7 * i], 7)) << i;
  for (int i = 0; i < 5000; ++i) {
    std::vector<double> other(values.begin() + 7 * i, values.begin() + 7 * i + 7);
    other[3] += 1e-9;
    ASSERT_FALSE(known.Contains(other.data(), 7)) << i;
  }
}

}  // namespace
}  // namespace sati::planning
