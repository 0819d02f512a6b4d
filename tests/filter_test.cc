#include "ceres_asker/internal/filter.h"

#include <cmath>
#include <limits>

#include "gtest/gtest.h"

namespace ceres_asker {
namespace internal {
namespace {

constexpr double kMargin = 0.1;  // large, so the shift is visible by hand

TEST(Filter, EmptyFilterAcceptsEveryFinitePoint) {
  Filter filter(kMargin);
  EXPECT_TRUE(filter.IsAcceptable(1e9, 1e9));
  EXPECT_TRUE(filter.IsAcceptable(-5.0, 0.0));
  EXPECT_EQ(filter.size(), 0);
}

TEST(Filter, NeverAcceptsNonFinitePoints) {
  Filter filter(kMargin);
  EXPECT_FALSE(filter.IsAcceptable(std::nan(""), 1.0));
  EXPECT_FALSE(filter.IsAcceptable(1.0, std::numeric_limits<double>::infinity()));
}

TEST(Filter, TemporaryEntryIsShiftedByTheMargin) {
  // (f, h) = (10, 4) enters as (10 − 0.1·4, 0.9·4) = (9.6, 3.6).
  Filter filter(kMargin);
  filter.AddTemporary(10.0, 4.0);
  EXPECT_EQ(filter.size(), 1);
  // The point itself is dominated by its own shifted entry.
  EXPECT_FALSE(filter.IsAcceptable(10.0, 4.0));
  // Lower f but not below 9.6, h not below 3.6: still dominated.
  EXPECT_FALSE(filter.IsAcceptable(9.7, 3.7));
  EXPECT_FALSE(filter.IsAcceptable(9.6, 3.6));  // ≥ in both: dominated
  // Beating the shifted f is enough, whatever h does.
  EXPECT_TRUE(filter.IsAcceptable(9.59, 100.0));
  // So is beating the shifted h.
  EXPECT_TRUE(filter.IsAcceptable(100.0, 3.59));
}

TEST(Filter, RejectsPairDominatedWithinMargin) {
  Filter filter(kMargin);
  filter.AddTemporary(10.0, 4.0);
  filter.KeepTemporary();
  // Improves f by less than α·h = 0.4 and h by less than 0.4.
  EXPECT_FALSE(filter.IsAcceptable(9.8, 3.8));
}

TEST(Filter, DroppedTemporaryEntryNoLongerDecides) {
  Filter filter(kMargin);
  filter.AddTemporary(10.0, 4.0);
  EXPECT_FALSE(filter.IsAcceptable(11.0, 5.0));
  filter.DropTemporary();
  EXPECT_EQ(filter.size(), 0);
  EXPECT_TRUE(filter.IsAcceptable(11.0, 5.0));
}

TEST(Filter, KeptEntriesAccumulateAndFormAStaircase) {
  Filter filter(kMargin);
  filter.AddTemporary(10.0, 0.0);  // → (10, 0)
  filter.KeepTemporary();
  filter.AddTemporary(5.0, 10.0);  // → (4, 9)
  filter.KeepTemporary();
  EXPECT_EQ(filter.size(), 2);
  EXPECT_FALSE(filter.IsAcceptable(10.0, 1.0));  // by (10, 0)
  EXPECT_FALSE(filter.IsAcceptable(4.5, 9.5));   // by (4, 9)
  EXPECT_TRUE(filter.IsAcceptable(6.0, 5.0));    // between the two steps
  EXPECT_TRUE(filter.IsAcceptable(3.9, 50.0));   // left of everything
}

TEST(Filter, KeepingAnEntryRemovesTheEntriesItDominates) {
  Filter filter(0.0);
  filter.AddTemporary(10.0, 10.0);
  filter.KeepTemporary();
  filter.AddTemporary(5.0, 5.0);  // dominates (10, 10)'s region
  filter.KeepTemporary();
  ASSERT_EQ(filter.permanent_entries().size(), 1u);
  EXPECT_EQ(filter.permanent_entries()[0].f, 5.0);
  EXPECT_EQ(filter.permanent_entries()[0].h, 5.0);
}

TEST(Filter, AddingATemporaryEntryReplacesAnUndecidedOne) {
  Filter filter(kMargin);
  filter.AddTemporary(10.0, 4.0);
  filter.AddTemporary(20.0, 8.0);
  EXPECT_EQ(filter.size(), 1);
  EXPECT_TRUE(filter.IsAcceptable(15.0, 1.0));
}

}  // namespace
}  // namespace internal
}  // namespace ceres_asker
