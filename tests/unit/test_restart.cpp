// The Navier-Stokes run as a program sees it over its life: a checkpoint written and read
// back continues bitwise, and solves that fail are retried, then stop the run.
//   Restart: a lid-driven box with variable density (1 to 3) and viscosity (1e-2 to 1e-1)
//   under gravity, a band of finer cells (resolution jumps), and a stage that keeps a value
//   of its own (a time integral of the kinetic energy). 20 steps straight against 10 steps,
//   a checkpoint (write_snapshot), a new program's read_snapshot and 10 steps: the same bits
//   in every field and in the stage's value.
//   The viscous solve from the last step's change (NSParams::viscous_guess_from_previous)
//   carries that change through the checkpoint (the same test, with it on), and gives the
//   flow of the plain solve to one solve's tolerance in fewer cycles. A checkpoint from
//   before that change was carried (8 solver fields) still resumes.
//   Failures: a pressure solve capped at one cycle fails, is retried (logged), and
//   after max_failed_steps such steps step() throws SolveFailure; a non-finite velocity
//   throws at once.
#include <quadflow/io/snapshot.hpp>
#include <quadflow/ns/navier_stokes.hpp>

#include "refine.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>
#include <sstream>
#include <string>
#include <unistd.h>
#include <vector>

namespace {

using qf::Side;

qf::NSParams params(bool viscous_guess = false) {
  qf::NSParams p;
  p.ay = -1.0;
  p.dt_max = 0.01;
  p.viscous_guess_from_previous = viscous_guess; // its field then carries the run's state
  return p;
}

void set_conditions(qf::Tree& t, qf::NavierStokes& ns) {
  for (auto side : {Side::left, Side::right, Side::bottom, Side::top}) {
    t.set_bc(ns.u.x, side, qf::dirichlet(side == Side::top ? 1.0 : 0.0));
    t.set_bc(ns.u.y, side, qf::dirichlet(0.0));
    t.set_bc(ns.p, side, qf::neumann(0.0));
  }
}

/// The stage with a state of its own: the time integral of the kinetic energy.
struct Energy {
  double integral = 0.0;
  void attach(qf::NavierStokes& ns) {
    ns.add_hook(qf::Stage::end_of_step, "energy", [this](qf::NavierStokes& s) {
      qf::Tree& t = s.tree();
      double e = 0.0;
      for (const auto b : t.leaves())
        for (int j = 0; j < t.block_size(); ++j)
          for (int i = 0; i < t.block_size(); ++i)
            e += 0.5 * t.at(s.rho, b, i, j) *
                 (std::pow(t.at(s.u.x, b, i, j), 2) + std::pow(t.at(s.u.y, b, i, j), 2)) * t.h(b) * t.h(b);
      integral += e * s.dt();
    });
    ns.register_state(
        "energy", {}, {}, [this](qf::State& st) { st.set("energy.integral", integral); },
        [this](const qf::State& st) { integral = st.get<double>("energy.integral"); });
  }
};

std::unique_ptr<qf::Tree> box() {
  auto t = std::make_unique<qf::Tree>(qf::Domain{0.0, 0.0, 1.0, 1, 1}, qf::TreeOptions{8, 6});
  refine(*t, 4, 6, [](double, double y) { return std::abs(y - 0.6) < 0.1; });
  return t;
}

void start(qf::Tree& t, qf::NavierStokes& ns) {
  for (const auto b : t.leaves())
    for (int j = 0; j < 8; ++j)
      for (int i = 0; i < 8; ++i) {
        const double x = t.x(b, i), y = t.y(b, j);
        t.at(ns.rho, b, i, j) = 2.0 + std::tanh((y - 0.5) / 0.1);
        t.at(ns.eta, b, i, j) = 0.01 + 0.09 * x * x;
      }
  set_conditions(t, ns);
  ns.refresh();
}

bool same_bits(const qf::Array& a, const qf::Array& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

} // namespace

class RestartBitwise : public ::testing::TestWithParam<bool> {};

TEST_P(RestartBitwise, ACheckpointContinuesBitwise) {
  const bool guess = GetParam();
  // the run straight through
  auto straight_tree = box();
  qf::NavierStokes straight(*straight_tree, params(guess));
  Energy straight_energy;
  straight_energy.attach(straight);
  start(*straight_tree, straight);
  for (int n = 0; n < 20; ++n) straight.step();

  // the run interrupted after 10 steps; a file per case, as ctest runs the two side by side
  const std::string path = (std::filesystem::temp_directory_path() /
                            ("quadflow_test_restart_" + std::string(guess ? "guess" : "plain") + "_" +
                             std::to_string(::getpid()) + ".h5"))
                               .string();
  {
    auto tree = box();
    qf::NavierStokes ns(*tree, params(guess));
    Energy energy;
    energy.attach(ns);
    start(*tree, ns);
    for (int n = 0; n < 10; ++n) ns.step();
    qf::State state;
    ns.checkpoint(state);
    qf::write_snapshot(path, *tree, state);
  }
  // and continued by another program
  qf::Snapshot snap = qf::read_snapshot(path);
  qf::NavierStokes resumed(snap.tree, params(guess), snap.state);
  Energy energy;
  energy.attach(resumed);
  set_conditions(snap.tree, resumed);
  resumed.resume(snap.state);
  EXPECT_EQ(resumed.steps(), 10);
  for (int n = 0; n < 10; ++n) resumed.step();

  EXPECT_EQ(resumed.steps(), straight.steps());
  EXPECT_EQ(resumed.time(), straight.time());
  EXPECT_EQ(energy.integral, straight_energy.integral);
  EXPECT_GT(energy.integral, 0.0);
  for (const char* name : {"u.x", "u.y", "g.x", "g.y", "p", "u.viscous_change.x", "u.viscous_change.y"}) {
    const auto a = straight_tree->find_scalar(name), b = snap.tree.find_scalar(name);
    ASSERT_GE(b.id, 0) << name;
    EXPECT_TRUE(same_bits(straight_tree->data(a), snap.tree.data(b))) << name;
  }
  EXPECT_TRUE(same_bits(straight_tree->data(straight.uf), snap.tree.data(resumed.uf)));
  // the change is there to carry with the guess on, and stays 0 without it
  double change = 0.0;
  for (const double v : snap.tree.data(snap.tree.find_scalar("u.viscous_change.x")))
    change = std::max(change, std::abs(v));
  if (guess)
    EXPECT_GT(change, 0.0);
  else
    EXPECT_EQ(change, 0.0);
  // the restart kept the solver's fields and dropped the work fields the file carried
  EXPECT_EQ(snap.tree.scalar_count(), straight_tree->scalar_count());
  EXPECT_EQ(snap.tree.face_count(), straight_tree->face_count());
  std::filesystem::remove(path);
  std::filesystem::remove(qf::xdmf_path(path));
}

// the viscous solve's guess from the last step's change (NSParams) is state the checkpoint
// must carry: with it on, a resumed run that lost it would start its first solve elsewhere
INSTANTIATE_TEST_SUITE_P(ViscousGuess, RestartBitwise, ::testing::Values(false, true),
                         [](const ::testing::TestParamInfo<bool>& guess) {
                           return guess.param ? "FromTheLastChange" : "Plain";
                         });

TEST(Restart, FailedSolvesAreRetriedThenStopTheRun) {
  auto t = box();
  qf::NSParams p = params();
  p.pressure.max_cycles = 1; // one cycle cannot reach 1e-6 from rest under gravity
  p.retry_cycles_factor = 1; // nor can the retry's one
  p.max_failed_steps = 2;
  std::vector<std::string> log;
  p.log = [&](const std::string& line) { log.push_back(line); };
  qf::NavierStokes ns(*t, p);
  start(*t, ns);
  const auto first = ns.step();
  EXPECT_TRUE(first.pressure_retried);
  EXPECT_TRUE(first.failed);
  ASSERT_EQ(log.size(), 2u); // the cap, and the retry's failure
  EXPECT_NE(log[0].find("pressure solve (multigrid) reached its cap"), std::string::npos) << log[0];
  EXPECT_NE(log[0].find("retrying with BiCGStab"), std::string::npos) << log[0];
  EXPECT_NE(log[1].find("failed again (BiCGStab)"), std::string::npos) << log[1];
  EXPECT_THROW(ns.step(), qf::SolveFailure);
  EXPECT_EQ(ns.steps(), 1); // the failed step was not counted as made
}

TEST(Restart, ANonFiniteVelocityStopsTheRunAtOnce) {
  auto t = box();
  qf::NavierStokes ns(*t, params());
  start(*t, ns);
  t->at(ns.u.x, t->leaves()[3], 2, 2) = std::numeric_limits<double>::quiet_NaN();
  try {
    ns.step();
    FAIL() << "no SolveFailure";
  } catch (const qf::SolveFailure& e) {
    EXPECT_NE(std::string(e.what()).find("not finite"), std::string::npos) << e.what();
  }
}

// The viscous solve from the last step's change: the same flow, to the solves' tolerance,
// in fewer cycles. Each solve ends within tol max|u| of its solution (NSParams::viscous),
// so N steps of two runs could part by 2 N tol max|u| (2.0e-4 here) if the errors added
// up; they part by less than one solve's tolerance (measured 6.5e-8 against 2.5e-6), and
// with a 45% cut in the cycles (134 against 238 over 40 steps).
TEST(ViscousGuess, TheSameFlowToTheToleranceInFewerCycles) {
  constexpr int steps = 40;
  std::vector<qf::Array> velocity;
  std::vector<long> cycles;
  double umax = 0.0;
  for (const bool guess : {false, true}) {
    auto tree = box();
    qf::NSParams p = params(guess);
    p.viscous.half_step_exit = guess;
    qf::NavierStokes ns(*tree, p);
    start(*tree, ns);
    long c = 0;
    for (int n = 0; n < steps; ++n) {
      const auto st = ns.step();
      ASSERT_TRUE(st.viscous.converged);
      c += st.viscous.cycles;
    }
    cycles.push_back(c);
    qf::Array u = tree->data(ns.u.x);
    u.insert(u.end(), tree->data(ns.u.y).begin(), tree->data(ns.u.y).end());
    for (const double v : u) umax = std::max(umax, std::abs(v));
    velocity.push_back(std::move(u));
  }
  double apart = 0.0;
  for (std::size_t k = 0; k < velocity[0].size(); ++k)
    apart = std::max(apart, std::abs(velocity[0][k] - velocity[1][k]));
  const double one_solve = qf::NSParams{}.viscous.tolerance * umax;
  std::printf("max|u| %.4f, apart %.3e (one solve's tolerance %.3e); viscous cycles %ld plain, %ld from "
              "the last change\n",
              umax, apart, one_solve, cycles[0], cycles[1]);
  EXPECT_LE(apart, one_solve);
  EXPECT_LT(cycles[1], cycles[0]);
}

// A checkpoint written before the viscous change was carried names 8 fields: it resumes,
// its first solve starting from u* + dt g (the change made anew, zero).
TEST(Restart, ACheckpointWithoutTheViscousChangeResumes) {
  auto tree = box();
  qf::NavierStokes ns(*tree, params(true));
  start(*tree, ns);
  for (int n = 0; n < 5; ++n) ns.step();
  qf::State state;
  ns.checkpoint(state);
  std::istringstream names(state.get<std::string>("ns.fields"));
  std::string older, name;
  for (int k = 0; k < 8 && names >> name; ++k) older += (k ? " " : "") + name;
  state.set("ns.fields", older);
  qf::NavierStokes resumed(*tree, params(true), state);
  set_conditions(*tree, resumed);
  resumed.resume(state);
  EXPECT_EQ(resumed.steps(), 5);
  for (int n = 0; n < 5; ++n) EXPECT_TRUE(resumed.step().viscous.converged);
  state.set("ns.fields", std::string("u.x u.y"));
  EXPECT_THROW(qf::NavierStokes(*tree, params(true), state), std::runtime_error);
}
