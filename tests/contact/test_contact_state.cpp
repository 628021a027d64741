// A System saved and read back (System::save, System::load) steps on to the same bits as
// the one that went on, and a discharge's state with it (DischargeState): the W = 30 d
// silo's stalled step of test_contact_cycles (852 grains, the outlet open, grains falling
// out and removed, so the candidate list is compacted and coloured anew between the
// checkpoint and the end). Coloured sweeps, plain and in 2 strips (the grains' strips are
// part of the state), on two threads (a parallel threshold of 64 contacts) continued on
// one, and the sequential sweep. A truncated state is refused.
#include <granular/contact/silo.hpp>

#include "stalled_step.hpp"

#include <gtest/gtest.h>
#include <omp.h>

#include <algorithm>
#include <cstring>
#include <sstream>
#include <stdexcept>
#include <string>

namespace {

using namespace granular::contact;

/// the sweeps compared: sequential (-1), coloured (0), coloured in that many strips
System opened_silo(int sweep) {
  return stalled_step_silo([&](Params& p) {
    p.solver.coloured = sweep >= 0;
    p.solver.strips = std::max(sweep, 0);
    p.parallel_min = p.strips_parallel_min = 64;
  });
}

/// every disk array and every candidate's impulses, the same bytes
void expect_same_bits(const System& a, const System& b) {
  ASSERT_EQ(a.disks().size(), b.disks().size());
  ASSERT_EQ(a.contacts().size(), b.contacts().size());
  const std::size_t n = a.disks().size();
  const auto same = [n](const std::vector<double>& x, const std::vector<double>& y) {
    return std::memcmp(x.data(), y.data(), n * sizeof(double)) == 0;
  };
  EXPECT_TRUE(same(a.disks().x, b.disks().x));
  EXPECT_TRUE(same(a.disks().y, b.disks().y));
  EXPECT_TRUE(same(a.disks().vx, b.disks().vx));
  EXPECT_TRUE(same(a.disks().vy, b.disks().vy));
  EXPECT_TRUE(same(a.disks().omega, b.disks().omega));
  EXPECT_EQ(a.disks().id, b.disks().id);
  for (std::size_t k = 0; k < a.contacts().size(); ++k) {
    EXPECT_EQ(a.contacts()[k].key, b.contacts()[k].key);
    EXPECT_EQ(std::memcmp(&a.contacts()[k].pn, &b.contacts()[k].pn, sizeof(double)), 0);
    EXPECT_EQ(std::memcmp(&a.contacts()[k].pt, &b.contacts()[k].pt, sizeof(double)), 0);
  }
  EXPECT_EQ(a.time(), b.time());
  EXPECT_EQ(a.steps(), b.steps());
}

class ContactState : public ::testing::TestWithParam<int> {};

TEST_P(ContactState, ASavedDischargeContinuesBitwise) {
  const int sweep = GetParam();
  DischargeSpec spec;
  spec.L = 14.0625;
  // straight through to t = 0.6 on two threads
  omp_set_num_threads(2);
  System straight = opened_silo(sweep);
  spec.end = 0.6;
  DischargeState straight_state;
  const DischargeRun run = discharge(straight, 30.0, spec, {}, &straight_state);
  // to t = 0.2, saved there, read back and continued on one thread
  System first = opened_silo(sweep);
  spec.end = 0.2;
  DischargeState first_state;
  discharge(first, 30.0, spec, {}, &first_state);
  std::stringstream file;
  StateWriter w(file);
  first.save(w);
  first_state.save(w);
  ASSERT_TRUE(w.good());
  StateReader r(file);
  System continued = System::load(r);
  DischargeState continued_state = DischargeState::load(r);
  omp_set_num_threads(1);
  spec.end = 0.6;
  const DischargeRun rest = discharge(continued, 30.0, spec, {}, &continued_state);
  expect_same_bits(straight, continued);
  EXPECT_GT(run.removed_total, first_state.run.removed_total); // grains left after the checkpoint
  EXPECT_EQ(rest.removed_total, run.removed_total);
  EXPECT_EQ(rest.steps, run.steps);
  EXPECT_EQ(rest.area, run.area);
  EXPECT_EQ(rest.mean_sweeps, run.mean_sweeps);
  EXPECT_EQ(rest.max_interpenetration, run.max_interpenetration);
  std::printf("sweep %d: %llu steps, %zu grains removed, %zu after the checkpoint, the same bits\n", sweep,
              static_cast<unsigned long long>(run.steps), run.removed_total,
              run.removed_total - first_state.run.removed_total);
}

INSTANTIATE_TEST_SUITE_P(Sweeps, ContactState, ::testing::Values(0, 2, -1), [](const auto& sweep) {
  return sweep.param < 0 ? "Sequential" : sweep.param == 0 ? "Coloured" : "ColouredInStrips";
});

TEST(ContactState, ATruncatedStateIsRefused) {
  System s = opened_silo(2);
  s.step();
  std::stringstream file;
  StateWriter w(file);
  s.save(w);
  const std::string bytes = file.str();
  for (const std::size_t keep : {std::size_t{0}, std::size_t{7}, bytes.size() / 2, bytes.size() - 1}) {
    std::stringstream cut(bytes.substr(0, keep));
    StateReader r(cut);
    EXPECT_THROW(System::load(r), std::runtime_error) << keep << " bytes of " << bytes.size();
  }
}

} // namespace
