// The multigrid cycle, generic: it knows only the verbs of a problem on a hierarchy of
// levels 0 (coarsest, solved exactly) to depth (the leaves), not what the equation is.
// The level-k grid is the tree cut at level k: its blocks of level k and the leaves coarser
// (Basilisk's "level or leaf").
//
// Correction scheme, as Gerris and Basilisk: the sawtooth V(0, nu). The residual on the
// leaves is restricted to every level, level 0 is solved exactly, and on each finer level
// the correction starts as the prolongation of the coarser one and is relaxed nu times; the
// leaves' correction is added to the solution. No smoothing on the way down: the down-leg
// is the restriction alone. (A symmetric cycle, for CG, is solvers/galerkin.hpp.)
//   The level-k grid holds the leaves coarser than k too, so a coarse leaf is relaxed again
// at every finer level, nu times each: where most leaves are coarse (a static bulk, the
// air) that is most of the work. MGParams::coarser_leaf_relaxations lets only the first few
// of a level's relaxations take them in: their correction still answers the finer one
// across the resolution jump, at a fraction of the cost. On Galerkin levels,
// MGParams::refined_relaxations does the same for the refined blocks, whose stored
// stencils are the dearest to relax.
//
// A Problem provides:
//   int depth() const;                 finest level
//   double residual();                 residual on the leaves; returns its max norm
//   void restrict_residual();          residual to every level
//   void coarse_solve();               exact correction on level 0
//   void prolong_correction(int k);    level-k correction from level k - 1
//   void relax(int k, bool coarser, bool refined);
//                                      one relaxation of the level-k correction, the leaves
//                                      coarser than k included or not, the refined blocks of
//                                      a Galerkin level included or not
//   void apply_correction();           solution += leaves' correction
// Solvers return statistics and never print; the caller logs and decides what a solve that
// reached its cap means.
#pragma once

#include <chrono>
#include <cmath>

namespace qf {

/// How a linear problem is solved: multigrid cycles alone, or a Krylov method preconditioned
/// by one cycle per application (solvers/krylov.hpp).
enum class Method { multigrid, bicgstab, cg };

inline const char* method_name(Method m) {
  return m == Method::multigrid ? "multigrid" : m == Method::bicgstab ? "BiCGStab" : "CG";
}

struct MGParams {
  double tolerance = 1e-8; ///< on the max norm of the residual
  bool relative = true;    ///< tolerance relative to the initial residual (else absolute)
  int max_cycles = 30;
  int min_cycles = 0;
  int nrelax = 4; ///< relaxations per level and cycle (CG's symmetric cycle: nrelax / 2 each way)
  /// of the nrelax relaxations of level k in the sawtooth, how many (the first) relax the
  /// leaves coarser than k too; the others relax the level-k blocks only (all: the default)
  int coarser_leaf_relaxations = 1 << 30;
  /// on Galerkin coarse levels, of the nrelax relaxations of level k, how many (the first)
  /// relax its refined blocks, on their stored stencils (the dearest to read: 100
  /// coefficients a cell for the viscous operator); the others relax its leaves only (all:
  /// the default)
  int refined_relaxations = 1 << 30;
  /// coarse levels by Galerkin products (solvers/galerkin.hpp) instead of rediscretised
  /// coefficients, in the cycle and in the Krylov solvers' preconditioner: for coefficient
  /// jumps of 1e4 to 1e6
  bool galerkin = false;
  /// BiCGStab stops at an iteration's half step when its residual s meets the target, a
  /// preconditioning and an operator application early. Off by default: the solves then end
  /// just below their target instead of well below it, and a run integrated to a steady
  /// state settles no closer than the tolerance allows (the steady-state tests assert
  /// changes far below it).
  bool half_step_exit = false;
};

struct MGStats {
  int cycles = 0;               ///< V-cycles applied
  int iterations = 0;           ///< Krylov iterations (0 for plain multigrid)
  double residual_before = 0.0; ///< max norm before the first cycle
  double residual_after = 0.0;  ///< max norm after the last
  long relaxations = 0;         ///< level relaxations done (all levels, all cycles)
  double seconds = 0.0;
  bool converged = false; ///< false: the cycle cap was reached first (or a NaN appeared)
};

/// One cycle on the residual the problem holds: restrict it, solve level 0, climb with
/// prolongation and nrelax relaxations per level. The correction is left on the leaves.
template <class Problem> void mg_cycle(Problem& p, const MGParams& params, MGStats& st) {
  p.restrict_residual();
  p.coarse_solve();
  for (int k = 1; k <= p.depth(); ++k) {
    p.prolong_correction(k);
    for (int n = 0; n < params.nrelax; ++n)
      p.relax(k, n < params.coarser_leaf_relaxations, n < params.refined_relaxations);
    st.relaxations += params.nrelax;
  }
  ++st.cycles;
}

template <class Problem> MGStats mg_solve(Problem& p, const MGParams& params) {
  const auto start = std::chrono::steady_clock::now();
  MGStats st;
  double res = p.residual();
  st.residual_before = res;
  const double target = params.relative ? params.tolerance * res : params.tolerance;
  while (std::isfinite(res) && (res > target || st.cycles < params.min_cycles) &&
         st.cycles < params.max_cycles) {
    mg_cycle(p, params, st);
    p.apply_correction();
    res = p.residual();
  }
  st.residual_after = res;
  st.converged = std::isfinite(res) && res <= target;
  st.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return st;
}

} // namespace qf
