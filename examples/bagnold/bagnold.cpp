// bagnold: a granular layer flowing down an incline, the mu(I) rheology's first validation.
//
// A layer of thickness h of grains (density rho) on a plane inclined at theta, periodic along
// the slope (x), no-slip bed at y = 0, stress-free top at y = h (p = 0, no shear; no air).
// Gravity along the slope: ax = g sin(theta), ay = -g cos(theta). The grains follow the mu(I)
// law (granular/rheology.hpp) with the viscosity clamped to [eta_min, eta_max]. Steady and
// uniform, the shear stress balances gravity, tau = rho g sin(theta) (h - y), under the
// hydrostatic pressure P = rho g cos(theta) (h - y): mu(I) = tan(theta) at every depth, so I
// is uniform, I_theta = I0 (tan theta - mu_s) / (mu_s + dmu - tan theta), and
//     u(y) = (2/3) (I_theta / d) sqrt(g cos theta) (h^(3/2) - (h - y)^(3/2))
// (Bagnold's profile; GDR MiDi 2004, Jop, Forterre & Pouliquen 2006), for
// atan(mu_s) < theta < atan(mu_s + dmu). With mu_s = 0.38, dmu = 0.26, I0 = 0.3, d = 0.04,
// theta = 0.43 and h = g = rho = 1 the surface velocity is 2.06631. Below atan(mu_s) no I
// balances gravity: the law asks for a viscosity above eta_max everywhere, and the capped
// layer creeps as a Newtonian fluid of viscosity eta_max, surface velocity
// g sin(theta) h^2 / (2 eta_max).
//
// The run. h = g = rho = 1, 2^N cells across the layer on one periodic root box. The start
// is at rest under the hydrostatic pressure (the law then sees P > 0 and gamma_dot = 0:
// eta_max). The flow is run as Stokes flow (NSParams::stokes: the advection u.grad u of a
// parallel flow vanishes identically, and so does its CFL limit's purpose) with a long step
// (--dt, 100 by default): the implicit viscous step with the viscosity of the step's start
// is then one iteration of the fixed point eta <- law(gamma_dot(u)), u <- the Stokes flow of
// that eta, which converges by a factor 1 - I mu'(I) / mu(I) a step near the steady state
// (0.88 here; the physical start-up, at the rate of the tangent viscosity mu'(I) I P /
// gamma_dot, would need about 36 time units per e-fold). The steady state is the
// Navier-Stokes one; the path to it is not the physical start-up. Steady: the largest change
// of u over a step below 1e-7 of max |u| (about 1e-6 from the fixed point at that rate).
//
//   build/examples/bagnold --mu-s MU_S --dmu DMU --i0 I0 --d D --theta RAD --level N
//                          [--eta-min E --eta-max E] [--dt DT] [--at WHERE]
//                          [--air [--rho-air R] [--eta-air E] [--mixture arithmetic|harmonic]
//                           [--transient-steps K]] --out DIR
// eta_min defaults to rho d sqrt(g d), eta_max to 1e4 eta_min. --at: where the law is
// evaluated, stresses (the faces and vertices, the default) or cells (ns/rheology.hpp).
//
// --air: the layer under a light phase above a VOF free surface at y = h, under a free-slip
// lid at y = 2h (bagnold_air.hpp: the closed form it is compared with, and why the Stokes
// pseudo-steps hold the interface, then K steps (200) of the full two-phase model check the
// state). rho_air defaults to 1e-2 rho, eta_air to 1e-2 eta_min, the mixture to arithmetic.
// The profile then covers 0 < y < 2h; summary.json adds the interface height, the grains'
// volume change, the air's velocity at the lid, the derived closed form's surface and lid
// velocities, the transient check's figures.
// Writes DIR/profile.csv (y,u at the cell centres), DIR/perfs.tsv (one row per step: t, dt,
// leaves, the viscous and pressure solves' iterations and residuals, the surface velocity,
// the relative change, wall seconds, cell-steps/s) and DIR/summary.json (surface_velocity,
// steady, steps, seconds, and the closed form's surface velocity and the profile's L2 error
// against it). Bad input: one line naming the parameter, exit code 1, nothing written. A run
// that fails (NaN, solves that keep failing) or does not become steady: a message and exit
// code 2.
#include "../case_file.hpp"
#include "bagnold_air.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

namespace {

const char* const usage =
    "bagnold: a mu(I) granular layer of thickness h = 1 on an incline, run to its steady state\n"
    "  --mu-s MU_S --dmu DMU --i0 I0   the mu(I) law (0.38, 0.26, 0.3)\n"
    "  --d D                           grain diameter in units of h (0.04)\n"
    "  --theta RAD                     inclination (0.43)\n"
    "  --level N                       2^N cells across the layer, 3 to 10 (5)\n"
    "  --eta-min E --eta-max E         viscosity floor and cap (rho d sqrt(g d), 1e4 eta_min)\n"
    "  --dt DT                         the Stokes pseudo-step (100)\n"
    "  --air                           a light phase above a VOF free surface at y = h, under a\n"
    "                                  free-slip lid at y = 2h (default: stress-free top, no air)\n"
    "  --rho-air R                     with --air: its density, in (0, 1) (1e-2)\n"
    "  --eta-air E                     with --air: its viscosity (1e-2 eta_min)\n"
    "  --mixture arithmetic|harmonic   with --air: the viscosity mixture in mixed cells (arithmetic)\n"
    "  --transient-steps K             with --air: steps of the full two-phase model after the\n"
    "                                  relaxation, checking the state is steady (200)\n"
    "  --out DIR                       where profile.csv, perfs.tsv, summary.json go (required)\n";

} // namespace

int main(int argc, char** argv) {
  bagnold::Settings s;
  std::string out, mixture = "arithmetic", at = "stresses";
  bool air = false;
  int transient = static_cast<int>(s.transient_steps);
  case_file::Parameters parameters("bagnold", usage);
  parameters.number("mu_s", s.mu_s, {0.0, 10.0, false, false, "a number in [0, 10]"});
  parameters.number("dmu", s.dmu, {0.0, 10.0, false, false, "a number in [0, 10]"});
  parameters.number("i0", s.i0, {0.0, 10.0, true, false, "a number in (0, 10]"});
  parameters.number("d", s.d,
                    {0.0, 1.0, true, false, "a grain diameter in (0, 1] (units of the layer thickness)"});
  parameters.number("theta", s.theta, {0.0, 0.5 * M_PI, true, true, "an angle in (0, pi/2) radians"});
  parameters.whole("level", s.level, {3.0, 10.0, false, false, "a whole number from 3 to 10"});
  parameters.number("eta_min", s.eta_min, {0.0, 1e30, true, false, "a number in (0, 1e30]"});
  parameters.number("eta_max", s.eta_max, {0.0, 1e30, true, false, "a number in (0, 1e30]"});
  parameters.number("dt", s.dt, {0.0, 1e6, true, false, "a number in (0, 1e6]"});
  parameters.word("at", at, {"stresses", "cells"});
  parameters.toggle("air", air);
  parameters.number("rho_air", s.rho_air,
                    {0.0, 1.0, true, true, "a density in (0, 1) (units of the grains')"});
  parameters.number("eta_air", s.eta_air, {0.0, 1e30, true, false, "a number in (0, 1e30]"});
  parameters.word("mixture", mixture, {"arithmetic", "harmonic"});
  parameters.whole("transient_steps", transient, {0.0, 1e6, false, false, "a whole number from 0 to 1e6"});
  parameters.text("out", out);
  if (const auto code = parameters.exit_code(argc, argv)) return *code;
  s.mixture = mixture == "harmonic" ? qf::vof::Mixture::harmonic : qf::vof::Mixture::arithmetic;
  s.at = at == "cells" ? qf::ViscosityAt::cells : qf::ViscosityAt::stresses;
  for (const char* key : {"rho_air", "eta_air", "mixture", "transient_steps"})
    if (!air && parameters.origin(key) != "default") {
      std::fprintf(stderr, "bagnold: %s (%s): allowed only with air (--air)\n", key,
                   parameters.origin(key).c_str());
      return 1;
    }
  s.transient_steps = transient;
  const double eta_min = s.eta_min > 0.0 ? s.eta_min : bagnold::default_eta_min(s);
  const double eta_max = s.eta_max > 0.0 ? s.eta_max : 1e4 * eta_min;
  if (eta_max < eta_min) {
    std::fprintf(stderr, "bagnold: --eta-max %g: must be at least eta_min = %g\n", eta_max, eta_min);
    return 1;
  }
  if (!cli::make_directory("bagnold", "--out", out)) return 1;

  const auto r = air ? bagnold::run_under_air(s) : bagnold::run(s);
  if (r.failed) {
    std::fprintf(stderr, "bagnold: the run failed, nothing written: %s\n", r.failure.c_str());
    return 2;
  }
  const bool flows = std::atan(s.mu_s) < s.theta && s.theta < std::atan(s.mu_s + s.dmu);
  // the closed form: Bagnold's, or under air the derived profile (bagnold_air.hpp)
  const bagnold::AirProfile derived(s, r.eta_min, r.eta_max, s.rho_air, r.eta_air);
  const auto exact = [&](double y) { return air ? derived.velocity(y) : bagnold::exact_velocity(s, y); };
  const double exact_surface = flows ? exact(1.0) : 0.0;
  const double l2 = flows ? bagnold::relative_l2(r.profile, exact) : 0.0;
  const double creep_surface = bagnold::creep_velocity(s, r.eta_max, 1.0);
  nlohmann::json summary = {{"mu_s", s.mu_s},
                            {"dmu", s.dmu},
                            {"i0", s.i0},
                            {"d", s.d},
                            {"theta", s.theta},
                            {"level", s.level},
                            {"eta_min", r.eta_min},
                            {"eta_max", r.eta_max},
                            {"dt", s.dt},
                            {"air", air},
                            {"at", s.at == qf::ViscosityAt::cells ? "cells" : "stresses"},
                            {"surface_velocity", r.surface_velocity},
                            {"steady", r.steady},
                            {"steps", r.steps},
                            {"seconds", r.seconds},
                            {"leaves", r.leaves},
                            {"cell_steps_per_second", r.seconds > 0.0 ? r.leaves * r.steps / r.seconds : 0.0},
                            {"every_viscous_solve_converged", r.every_viscous_solve_converged},
                            {"largest_v", r.largest_v},
                            {"creep_surface_velocity", creep_surface}};
  if (flows) {
    summary["exact_surface_velocity"] = exact_surface;
    summary["surface_velocity_error"] = r.surface_velocity / exact_surface - 1.0;
    summary["profile_l2_error"] = l2;
  }
  if (air) {
    summary["rho_air"] = s.rho_air;
    summary["eta_air"] = r.eta_air;
    summary["mixture"] = s.mixture == qf::vof::Mixture::harmonic ? "harmonic" : "arithmetic";
    summary["interface_height"] = r.interface_height;
    summary["volume_change"] = r.volume_change;
    summary["largest_mixed_fraction"] = r.largest_mixed;
    summary["worst_excess"] = r.worst_excess;
    summary["worst_budget_residual"] = r.worst_budget;
    summary["lid_velocity"] = r.lid_velocity;
    summary["lid_pressure"] = r.lid_pressure;
    summary["lid_pressure_measured"] = r.lid_pressure_measured;
    summary["transient_steps"] = r.transient_steps;
    summary["transient_time"] = r.transient_time;
    summary["transient_change"] = r.transient_change;
    summary["transient_surface_change"] = r.transient_surface_change;
    if (flows) {
      summary["exact_lid_velocity"] = derived.lid();
      summary["lid_velocity_error"] = r.lid_velocity / derived.lid() - 1.0;
    }
  }
  std::ofstream f(out + "/summary.json");
  f << summary.dump(2) << "\n";
  std::ofstream prof(out + "/profile.csv");
  prof.precision(10);
  prof << "y,u\n";
  for (const auto& [y, u] : r.profile) prof << y << "," << u << "\n";
  std::ofstream perfs(out + "/perfs.tsv");
  perfs.precision(6);
  perfs << "step\tt\tdt\tleaves\tviscous_iterations\tviscous_cycles\tviscous_residual_before\t"
           "viscous_residual_after\tviscous_converged\tviscous_retried\tpressure_cycles\tpressure_residual_"
           "before\t"
           "pressure_residual_after\tpressure_converged\tsurface_velocity\tchange\tseconds\tcell_steps_per_"
           "second\n";
  for (const auto& row : r.table)
    perfs << row.step << "\t" << row.t << "\t" << row.dt << "\t" << row.leaves << "\t"
          << row.viscous.iterations << "\t" << row.viscous.cycles << "\t" << row.viscous.residual_before
          << "\t" << row.viscous.residual_after << "\t" << row.viscous.converged << "\t"
          << row.viscous_retried << "\t" << row.pressure.cycles << "\t" << row.pressure.residual_before
          << "\t" << row.pressure.residual_after << "\t" << row.pressure.converged << "\t"
          << row.surface_velocity << "\t" << row.change << "\t" << row.seconds << "\t"
          << (row.seconds > 0.0 ? row.leaves / row.seconds : 0.0) << "\n";
  if (!f || !prof || !perfs) {
    std::fprintf(stderr, "bagnold: cannot write into %s\n", out.c_str());
    return 2;
  }
  std::printf("theta %.4g, %d cells across%s: %s after %ld steps (%.2f s); surface velocity %.6g", s.theta,
              1 << s.level, air ? ", under air" : "", r.steady ? "steady" : "not steady", r.steps, r.seconds,
              r.surface_velocity);
  if (flows)
    std::printf(" (closed form %.6g, %+.3f%%), profile L2 error %.3f%%\n", exact_surface,
                100.0 * (r.surface_velocity / exact_surface - 1.0), 100.0 * l2);
  else
    std::printf(" (below atan(mu_s): creep at eta_max gives %.6g, %+.3f%%)\n", creep_surface,
                100.0 * (r.surface_velocity / creep_surface - 1.0));
  if (air)
    std::printf("  under air: lid velocity %.6g (closed form %.6g), grains' volume change %.3e, interface at "
                "%.15g, the transient check: %ld steps, max change of u %.3e\n",
                r.lid_velocity, derived.lid(), r.volume_change, r.interface_height, r.transient_steps,
                r.transient_change);
  if (!r.steady) {
    std::fprintf(stderr, "bagnold: not steady after %ld steps (last relative change %.3e)\n", r.steps,
                 r.table.empty() ? 0.0 : r.table.back().change);
    return 2;
  }
  return 0;
}
