// What the cases record of every Navier-Stokes step: the step's number, time, length and
// its limit, the leaves, the two solves' statistics and whether they were retried. A case's
// own per-step row derives from StepRecord and adds its measures.
#pragma once

#include <quadflow/ns/navier_stokes.hpp>

#include <cstdint>
#include <exception>
#include <string>

namespace step_record {

struct StepRecord {
  long step = 0;
  double t = 0.0, dt = 0.0; ///< the time at the step's end, the step's length
  std::string limit;        ///< which limit set dt (StepStats::dt_limit: a few letters)
  std::int64_t leaves = 0;
  qf::MGStats viscous, pressure;
  bool viscous_retried = false, pressure_retried = false;
  bool failed = false; ///< a solve failed even when retried (the run goes on: NSParams::max_failed_steps)
};

/// One step of ns, recorded into `row`; false, with the failure's message, when the run
/// cannot go on: qf::SolveFailure (non-finite velocities, solves that kept failing), or any
/// other error a solver threw on the way (a coarsest level that a NaN made singular, say),
/// so that the case stops with what it measured so far instead of losing it.
inline bool step(qf::NavierStokes& ns, StepRecord& row, std::string& failure) {
  qf::StepStats st;
  try {
    st = ns.step();
  } catch (const qf::SolveFailure& e) {
    failure = e.what();
    return false;
  } catch (const std::exception& e) {
    failure = "step " + std::to_string(ns.steps() + 1) + " (from t = " + std::to_string(ns.time()) +
              "): " + e.what();
    return false;
  }
  row.step = ns.steps();
  row.t = ns.time();
  row.dt = st.dt;
  row.limit = st.dt_limit;
  row.leaves = ns.tree().leaf_cells();
  row.viscous = st.viscous;
  row.pressure = st.pressure;
  row.viscous_retried = st.viscous_retried;
  row.pressure_retried = st.pressure_retried;
  row.failed = st.failed;
  return true;
}

} // namespace step_record
