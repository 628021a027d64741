// The colour kernels (contact/colour_sweep.hpp) give the same bits. On the W = 30 d silo's
// stalled step (stalled_step.hpp: 852 grains, the outlet open, stepped 5 steps so that its
// contacts carry a step's law), the contacts coloured and gathered into ContactLanes, each
// kernel this processor runs and the scalar one sweep copies of the same bodies and lanes
// 40 times colour by colour,
// with the changes recorded every 4th sweep, at relax 1 and 1.3, latched and not: the
// velocities, the impulses and the recorded changes must agree bit for bit. The data hold
// active and passive contacts, wall contacts and colours whose length is not a multiple of
// four (the kernels' scalar tails), which the test checks so that it cannot pass vacuously.
#include <granular/contact/colour_sweep.hpp>
#include <granular/contact/silo.hpp>

#include "stalled_step.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <cstring>
#include <vector>

namespace {

using namespace granular::contact;

struct SweepData {
  std::vector<SolverBody> bodies;
  std::vector<Contact> contacts; // in colour order
  std::vector<std::uint32_t> colour_start;
};

SweepData stalled_step_contacts() {
  System s = stalled_step_silo([](Params& p) { p.solver.coloured = true; });
  for (int k = 0; k < 5; ++k) s.step();
  SweepData data;
  const Disks& d = s.disks();
  for (std::size_t k = 0; k < d.size(); ++k)
    data.bodies.push_back({d.vx[k], d.vy[k], d.omega[k], d.inv_m[k], d.inv_I[k], d.r[k]});
  for (std::size_t w = 0; w < s.walls().size(); ++w) data.bodies.push_back({0.0, 0.0, 0.0, 0.0, 0.0, 0.0});
  Colouring colouring;
  colouring.build(s.contacts(), d.size());
  for (const std::uint32_t k : colouring.order) data.contacts.push_back(s.contacts()[k]);
  data.colour_start = colouring.start;
  return data;
}

/// 40 sweeps of `kernel` over copies of the data; the changes of every 4th sweep recorded
struct SweepResult {
  std::vector<SolverBody> bodies;
  ContactLanes lanes;
  std::vector<double> change;
};
SweepResult sweep(const SweepData& data, SweepKernel kernel, double relax, bool latched) {
  SweepResult r{data.bodies, {}, std::vector<double>(2 * data.contacts.size(), -1.0)};
  r.lanes.gather(data.contacts);
  for (int sweep = 1; sweep <= 40; ++sweep)
    for (std::size_t q = 0; q + 1 < data.colour_start.size(); ++q)
      relax_colour(r.bodies, r.lanes, data.colour_start[q], data.colour_start[q + 1], 0.5, relax, latched,
                   sweep % 4 == 0 ? r.change.data() : nullptr, kernel);
  return r;
}

bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}
bool same_bits(const std::vector<SolverBody>& a, const std::vector<SolverBody>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(SolverBody)) == 0;
}
TEST(ContactColourSweep, EveryKernelGivesTheScalarBits) {
  const SweepData data = stalled_step_contacts();
  // what the data hold: active and passive contacts, walls, colours with a scalar tail
  std::size_t active = 0, walls = 0, odd_colours = 0;
  for (const Contact& c : data.contacts) active += c.pn > 0.0, walls += c.is_wall();
  for (std::size_t q = 0; q + 1 < data.colour_start.size(); ++q)
    odd_colours += (data.colour_start[q + 1] - data.colour_start[q]) % 4 != 0;
  std::printf("%zu contacts in %zu colours (%zu not a multiple of 4), %zu active, %zu on walls\n",
              data.contacts.size(), data.colour_start.size() - 1, odd_colours, active, walls);
  ASSERT_GT(active, 100u);
  ASSERT_GT(data.contacts.size() - active, 100u);
  ASSERT_GT(walls, 10u);
  ASSERT_GT(odd_colours, 0u);

  int compared = 0;
  for (const SweepKernel kernel : {SweepKernel::avx2, SweepKernel::avx512}) {
    if (!sweep_kernel_available(kernel)) {
      std::printf("kernel %s: not on this processor\n", sweep_kernel_name(kernel));
      continue;
    }
    for (const double relax : {1.0, 1.3})
      for (const bool latched : {false, true}) {
        const SweepResult scalar = sweep(data, SweepKernel::scalar, relax, latched);
        const SweepResult vector = sweep(data, kernel, relax, latched);
        EXPECT_FALSE(same_bits(scalar.bodies, data.bodies)) << "the sweeps changed nothing";
        EXPECT_TRUE(same_bits(scalar.bodies, vector.bodies))
            << sweep_kernel_name(kernel) << ", relax " << relax << ", latched " << latched << ": velocities";
        EXPECT_TRUE(same_bits(scalar.lanes.pn, vector.lanes.pn) &&
                    same_bits(scalar.lanes.pt, vector.lanes.pt))
            << sweep_kernel_name(kernel) << ", relax " << relax << ", latched " << latched << ": impulses";
        EXPECT_TRUE(same_bits(scalar.change, vector.change))
            << sweep_kernel_name(kernel) << ", relax " << relax << ", latched " << latched << ": changes";
        ++compared;
      }
  }
  std::printf("the solver's kernel on this processor: %s; %d comparisons\n",
              sweep_kernel_name(best_sweep_kernel()), compared);
  EXPECT_TRUE(sweep_kernel_available(best_sweep_kernel()));
  if (compared == 0) GTEST_SKIP() << "no vector kernel on this processor";
}

} // namespace
