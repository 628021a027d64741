// bingham: plane Poiseuille flow of a fluid with a yield stress, the Bingham law's validation.
//
// A channel |y| <= h between no-slip walls, periodic in x, driven by a body force G along x
// (the pressure gradient's place: a periodic channel carries no mean pressure gradient, as
// the Bagnold layer is driven by gravity). The Bingham fluid (plastic viscosity mu, yield
// stress tau_y) yields where the stress exceeds tau_y. Steady and parallel, the shear
// stress balances the force whatever the law, tau = G |y|, so the fluid is a rigid plug
// for |y| <= y0 = tau_y / G and sheared beyond it, tau_y + mu |du/dy| = G |y|:
//     u(y) = G / (2 mu) [(h - y0)^2 - (|y| - y0)^2]   for y0 <= |y| <= h,
//     plug velocity u_p = G (h - y0)^2 / (2 mu),   flux Q = G / (3 mu) (h - y0)^2 (2h + y0).
// With h = G = mu = 1 and tau_y = 0.3: y0 = 0.3, u_p = 0.245, Q = 0.3756667 (the reference's
// figures; Q derived in bingham_case.hpp and checked against a quadrature by the test).
//
// The law is granular::Bingham, regularised: eta = min(mu + tau_y / gamma_dot, eta_max).
// The plug is then a fluid of viscosity eta_max, sheared at G |y| / eta_max; its edge moves
// out to y_c = y0 eta_max / (eta_max - mu) and the plug velocity up by about G y0^2 /
// (2 eta_max): the regularisation's error falls like 1 / eta_max (closed form of the
// regularised law in bingham_case.hpp). The plug, in the program's summary, is where the
// shear rate is below 1e-3 of the wall's (0.7 here): the regularised plug's G y0 / eta_max
// is below that only for eta_max > y0 G / (1e-3 x 0.7) = 429 mu: at eta_max = 100 the
// edge measured is where G |y| / eta_max reaches the threshold (0.068), not y0.
//
// The run. The full width, 2^N cells across 2h (N = 6: 64, cells of h / 32) on four
// square root boxes of side h/2 stacked in y, one box along x: the flow does not vary
// along x, and the short box costs a quarter of a square domain. Both walls are in the
// domain (not a symmetric half channel) so that the symmetry of the result is a check
// rather than an assumption. The start is at rest (eta = eta_max everywhere). The flow is
// run as Stokes flow (NSParams::stokes: the advection u.grad u of a parallel flow
// vanishes identically, and so does its CFL limit's purpose) with a long step (--dt, 100
// by default): the implicit viscous step with the viscosity of the step's start is then
// one iteration of the fixed point eta <- law(gamma_dot(u)), u <- the Stokes flow of that
// eta, as in bagnold. Since the stress is G |y| at every iteration, the iteration is
// gamma <- G |y| gamma / (tau_y + mu gamma) in the yielded fluid, which contracts by
// tau_y / (G |y|) a step near its fixed point, slowest in the rows beside the plug. With
// the law at the stresses (the default) the first yielded row of vertices lies within a
// cell of y0 (y = 10/32 at 64 cells: 0.96 a step), and the run takes 250 steps from rest at
// eta_max = 1e3 (233 at 128 cells, 371 at 256, where that row is at 39/128: the count
// follows where y0 falls between two rows), about 60 more per decade of eta_max. With the
// law at the cells (--at cells) the eroded plug's yielded rows lay further out: 0.81 a
// step, 71 steps at 64 cells, and dt = 1, 10, 100, 1000 gave the same steady state in 70
// to 72 steps (the pseudo-time term rho / dt is small beside eta / dy^2 for any dt >= 1).
// Steady: the largest change of u over a step below 1e-7 of max |u|.
//
// What the discretisation does to the plug. The viscous solver computes its shear stress
// at the cell vertices. With the law evaluated there (ns/rheology.hpp, ViscosityAt::
// stresses), a vertex sees the gradient between the two rows beside it and each row of
// vertices solves eta(gamma) gamma = G |y| on its own: the yield surface falls between two
// rows of vertices, the plug's vertices see the plug's G |y| / eta_max. The plug edge by the
// 1e-3 criterion (read from the cell-centred shear rate, which averages the last plug row
// with the first sheared one) lies 1.03 cells inside y0 at 64 cells across, 0.63 at 128,
// 0.71 at 256; the plug velocity and the flux converge to the regularised law's closed form
// at about second order (orders 2.5, 1.7 and 2.1, 2.0 from 64 to 256 cells; the plug
// velocity's figures wander with where y0 falls between two rows).
//   With the law at the cells (--at cells), the law saw the cell-centred shear rate (the
// mean of the cell's two face gradients) and the viscous solver took the harmonic mean of
// the cells' viscosities on a face and at a vertex. The plug cell beside the first sheared
// cell saw half of that cell's shear, turned soft, and softened the face below it: the yield
// surface was eroded a few cells into the plug, the edge 3.5 cells inside y0 at 64 cells
// across, 4.0 at 128, 4.5 at 256, and the plug velocity and the flux converged at first
// order for that reason (a Newtonian channel's error, the shift G dy^2 / (8 mu) that the
// wall's mirror ghost makes, is second order).
//
//   build/examples/bingham [case.toml] [--set key=value] --tau-y T --eta-max E --level N [--dt DT] [--steady
//   S]
//                          [--at stresses|cells] --out DIR
// Defaults: h = G = mu = 1, tau_y = 0.3, eta_max = 1e3 mu, N = 6 (64 cells across 2h), the
// law at the stresses.
// Writes DIR/profile.csv (y,u,shear_rate: the rows' means over x at the cell centres),
// DIR/perfs.tsv (one row per step: t, dt, leaves, the viscous and pressure solves'
// iterations and residuals, the centre velocity, the relative change, wall seconds,
// cell-steps/s) and DIR/summary.json (plug velocity, flux, their closed forms and relative
// errors, the regularised law's closed forms, the plug edge and y0, the wall shear rate,
// cells across, steady, steps, seconds, cell-steps/s). Bad input: one line naming the
// parameter, exit code 1, nothing written. A run that fails (NaN, solves that keep
// failing) or does not become steady: a message and exit code 2 (a failed run writes
// nothing).
#include "../case_file.hpp"
#include "bingham_case.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

namespace {

const char* usage =
    "usage: bingham [--tau-y T] [--eta-max E] [--level N] [--dt DT] [--steady S] [--at WHERE] --out DIR\n"
    "  plane Poiseuille flow of a Bingham fluid, h = G = mu = 1, walls at y = -1 and 1\n"
    "  --tau-y T    yield stress in [0, 1) (below G h), default 0.3\n"
    "  --eta-max E  the regularisation's cap, the plug's viscosity, in (1, 1e8], default 1e3\n"
    "  --level N    2^N cells across the full width 2h, N from 5 to 10, default 6 (64)\n"
    "  --dt DT      the pseudo-time step of the Stokes iteration, in (0, 1e6], default 100\n"
    "  --steady S   steady when the largest change of u over a step is below S max |u|, in\n"
    "               (0, 1e-2], default 1e-7\n"
    "  --at WHERE   where the law is evaluated: stresses (the faces and vertices, the default)\n"
    "               or cells (the cell centres, the solver's harmonic means between)\n"
    "  --out DIR    where profile.csv, perfs.tsv and summary.json go (required)\n";

} // namespace

int main(int argc, char** argv) {
  bingham::Settings s;
  std::string out, at = "stresses";
  s.eta_max = bingham::default_eta_max(s);
  case_file::Parameters parameters("bingham", usage);
  parameters.number(
      "tau_y", s.tau_y,
      {0.0, s.G * s.h, false, true, "a number in [0, 1) (a yield stress of G h = 1 or more leaves no flow)"});
  parameters.number("eta_max", s.eta_max,
                    {s.mu, 1e8, true, false, "a number in (1, 1e8] (the plug's viscosity, above mu = 1)"});
  parameters.whole("level", s.level, {5.0, 10.0, false, false, "a whole number from 5 to 10"});
  parameters.number("dt", s.dt, {0.0, 1e6, true, false, "a number in (0, 1e6]"});
  parameters.number("steady", s.steady, {0.0, 1e-2, true, false, "a number in (0, 1e-2]"});
  parameters.word("at", at, {"stresses", "cells"});
  parameters.text("out", out);
  if (const auto code = parameters.exit_code(argc, argv)) return *code;
  s.at = at == "cells" ? qf::ViscosityAt::cells : qf::ViscosityAt::stresses;
  if (!cli::make_directory("bingham", "--out", out)) return 1;

  const auto r = bingham::run(s);
  if (r.failed) {
    std::fprintf(stderr, "bingham: the run failed, nothing written: %s\n", r.failure.c_str());
    return 2;
  }
  const double up = bingham::exact_plug_velocity(s), q = bingham::exact_flux(s);
  const double up_reg = bingham::regularised_plug_velocity(s, r.eta_max);
  const double q_reg = bingham::regularised_flux(s, r.eta_max);
  const double y0 = bingham::plug_half_width(s);
  nlohmann::json summary = {{"h", s.h},
                            {"G", s.G},
                            {"mu", s.mu},
                            {"tau_y", s.tau_y},
                            {"eta_max", r.eta_max},
                            {"level", s.level},
                            {"cells_across", bingham::cells_across(s)},
                            {"cell_size", bingham::cell_size(s)},
                            {"dt", s.dt},
                            {"at", s.at == qf::ViscosityAt::cells ? "cells" : "stresses"},
                            {"plug_velocity", r.plug_velocity},
                            {"exact_plug_velocity", up},
                            {"plug_velocity_error", r.plug_velocity / up - 1.0},
                            {"flux", r.flux},
                            {"exact_flux", q},
                            {"flux_error", r.flux / q - 1.0},
                            {"regularised_plug_velocity", up_reg},
                            {"regularised_flux", q_reg},
                            {"plug_edge", r.plug_edge()},
                            {"plug_edge_lower", r.plug_edge_lower},
                            {"plug_edge_upper", r.plug_edge_upper},
                            {"y0", y0},
                            {"plug_edge_error_in_cells", (r.plug_edge() - y0) / bingham::cell_size(s)},
                            {"wall_shear_rate", r.wall_shear_rate},
                            {"exact_wall_shear_rate", bingham::exact_wall_shear_rate(s)},
                            {"steady", r.steady},
                            {"steps", r.steps},
                            {"seconds", r.seconds},
                            {"leaves", r.leaves},
                            {"cell_steps_per_second", r.seconds > 0.0 ? r.leaves * r.steps / r.seconds : 0.0},
                            {"every_viscous_solve_converged", r.every_viscous_solve_converged},
                            {"largest_v", r.largest_v},
                            {"asymmetry", r.asymmetry}};
  std::ofstream f(out + "/summary.json");
  f << summary.dump(2) << "\n";
  std::ofstream prof(out + "/profile.csv");
  prof.precision(10);
  prof << "y,u,shear_rate\n";
  for (const auto& row : r.profile) prof << row.y << "," << row.u << "," << row.shear_rate << "\n";
  std::ofstream perfs(out + "/perfs.tsv");
  perfs.precision(6);
  perfs << "step\tt\tdt\tleaves\tviscous_iterations\tviscous_cycles\tviscous_residual_before\t"
           "viscous_residual_after\tviscous_converged\tviscous_retried\tpressure_cycles\t"
           "pressure_residual_before\tpressure_residual_after\tpressure_converged\tcentre_velocity\t"
           "change\tseconds\tcell_steps_per_second\n";
  for (const auto& row : r.table)
    perfs << row.step << "\t" << row.t << "\t" << row.dt << "\t" << row.leaves << "\t"
          << row.viscous.iterations << "\t" << row.viscous.cycles << "\t" << row.viscous.residual_before
          << "\t" << row.viscous.residual_after << "\t" << row.viscous.converged << "\t"
          << row.viscous_retried << "\t" << row.pressure.cycles << "\t" << row.pressure.residual_before
          << "\t" << row.pressure.residual_after << "\t" << row.pressure.converged << "\t"
          << row.centre_velocity << "\t" << row.change << "\t" << row.seconds << "\t"
          << (row.seconds > 0.0 ? row.leaves / row.seconds : 0.0) << "\n";
  if (!f || !prof || !perfs) {
    std::fprintf(stderr, "bingham: cannot write into %s\n", out.c_str());
    return 2;
  }
  std::printf(
      "tau_y %g, eta_max %g, %d cells across: %s after %ld steps (%.2f s); plug velocity %.6g "
      "(closed form %.6g, %+.3f%%), flux %.6g (%.6g, %+.3f%%), plug edge %.4f (y0 %.4f, %+.2f cells)\n",
      s.tau_y, r.eta_max, bingham::cells_across(s), r.steady ? "steady" : "not steady", r.steps, r.seconds,
      r.plug_velocity, up, 100.0 * (r.plug_velocity / up - 1.0), r.flux, q, 100.0 * (r.flux / q - 1.0),
      r.plug_edge(), y0, (r.plug_edge() - y0) / bingham::cell_size(s));
  if (!r.steady) {
    std::fprintf(stderr, "bingham: not steady after %ld steps (last relative change %.3e)\n", r.steps,
                 r.table.empty() ? 0.0 : r.table.back().change);
    return 2;
  }
  return 0;
}
