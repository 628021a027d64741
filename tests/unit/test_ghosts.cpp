#include <quadflow/tree/topology.hpp>
#include <gtest/gtest.h>
TEST(Topology, Uniform) {
  qf::Topology<2> t({3, 2}, {false, false}, 5);
  EXPECT_EQ(t.size(), 6);
}
