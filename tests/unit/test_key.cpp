// Keys: Morton codes, parents and children round-trip, storage order puts families together.
#include <quadflow/tree/key.hpp>

#include <gtest/gtest.h>

#include <random>

using qf::Key;

TEST(Key, MortonInterleavesBits) {
  Key<2> k{5, {0b101, 0b011}};
  // bits x0 y0 x1 y1 x2 y2 = 1 1 0 1 1 0 -> 0b011011
  EXPECT_EQ(k.morton(), 0b011011u);
  EXPECT_EQ(qf::key_from_morton<2>(5, k.morton()), k);
}

TEST(Key, MortonRoundTripsRandomKeys2D3D) {
  std::mt19937 rng(7);
  for (int n = 0; n < 10000; ++n) {
    Key<2> k{20,
             {static_cast<std::int32_t>(rng() % (1u << 30)), static_cast<std::int32_t>(rng() % (1u << 30))}};
    EXPECT_EQ(qf::key_from_morton<2>(20, k.morton()), k);
    Key<3> q{12,
             {static_cast<std::int32_t>(rng() % (1u << 20)), static_cast<std::int32_t>(rng() % (1u << 20)),
              static_cast<std::int32_t>(rng() % (1u << 20))}};
    EXPECT_EQ(qf::key_from_morton<3>(12, q.morton()), q);
  }
}

TEST(Key, ParentChildAndZOrder) {
  Key<2> p{3, {5, 2}};
  for (int c = 0; c < 4; ++c) {
    const auto k = p.child(c);
    EXPECT_EQ(k.parent(), p);
    EXPECT_EQ(k.child_index(), c);
    EXPECT_EQ(k.morton(), p.morton() * 4 + static_cast<std::uint64_t>(c)); // siblings consecutive
    EXPECT_LT(p.zorder(10), k.zorder(10) + 1);                             // parent not after child
  }
}
