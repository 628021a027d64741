// Krylov solvers preconditioned by one multigrid cycle, for any problem on the cycle: the
// high-contrast cases (coefficients jumping by 1e3 to 1e6), where the plain cycle slows
// down or stalls.
//
// A Krylov vector is a list of cell fields, one per component (1 for Poisson, 2 for the
// viscous operator), combined on the leaves. Dot products and norms are the tree's
// deterministic reductions (same bits on any thread count). BiCGStab for the general case:
// the sawtooth V(0, nu) cycle is not a symmetric preconditioner, and the jump ghosts make
// the operators non-symmetric at resolution jumps. CG for the symmetric case (a uniform
// tree), with the symmetric Galerkin cycle. Both restart from the true residual when the
// recurrence's residual has met the tolerance but the true one has not (they drift apart
// in round-off when the coefficients span 1e6).
//
// A Problem provides, besides the cycle's verbs:
//   Tree& tree();
//   std::vector<Scalar> unknown(), residual_fields(), correction_fields();
//   std::vector<Scalar> work_vector(int k);     k-th work vector, homogeneous conditions
//   void apply(in, out);                        out = the operator on `in` (homogeneous)
// The preconditioner is `precondition(in, out, stats)`, by default one cycle (mg_cycle) from a
// zero correction on the residual `in`.
#pragma once

#include "quadflow/solvers/multigrid.hpp"
#include "quadflow/tree/iterate.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <vector>

namespace qf {

/// y = sum_k c[k] x[k] on the leaves, componentwise
template <std::size_t N>
void combine(Tree& t, const Fields& y, const std::array<double, N>& c,
             const std::array<const Fields*, N>& x) {
  const int B = t.block_size();
  const auto P = t.stride();
  for (std::size_t m = 0; m < y.size(); ++m)
    for_each_leaf(t, [&](std::int32_t b) {
      double* out = t.cells(y[m], b);
      std::array<const double*, N> in;
      for (std::size_t k = 0; k < N; ++k) in[k] = t.cells((*x[k])[m], b);
      for (int j = 0; j < B; ++j)
        for (int i = 0; i < B; ++i) {
          double v = 0.0;
          for (std::size_t k = 0; k < N; ++k) v += c[k] * in[k][i + j * P];
          out[i + j * P] = v;
        }
    });
}

/// sum over the leaves and components of x . y (fixed order)
inline double dot(const Tree& t, const Fields& x, const Fields& y, std::vector<double>& scratch) {
  const int B = t.block_size();
  const auto P = t.stride();
  double s = 0.0;
  for (std::size_t m = 0; m < x.size(); ++m)
    s += sum_over_leaves(t, scratch, [&](std::int32_t b) {
      const double* u = t.cells(x[m], b);
      const double* v = t.cells(y[m], b);
      double part = 0.0;
      for (int j = 0; j < B; ++j)
        for (int i = 0; i < B; ++i) part += u[i + j * P] * v[i + j * P];
      return part;
    });
  return s;
}

/// max over the leaves and components of |x| (NaN propagates)
inline double max_norm(const Tree& t, const Fields& x, std::vector<double>& scratch) {
  const int B = t.block_size();
  const auto P = t.stride();
  double worst = 0.0;
  for (const auto f : x) {
    const double m = max_over_leaves(t, scratch, [&](std::int32_t b) {
      const double* u = t.cells(f, b);
      double part = 0.0;
      for (int j = 0; j < B; ++j)
        for (int i = 0; i < B; ++i) {
          const double a = std::abs(u[i + j * P]);
          part = (a > part || std::isnan(a)) ? a : part;
        }
      return part;
    });
    worst = (m > worst || std::isnan(m)) ? m : worst;
  }
  return worst;
}

/// out = one multigrid cycle on the residual `in`. The sawtooth needs no zeroed correction:
/// level 0 is solved outright and every finer level's correction starts as the prolongation
/// of the coarser one, each ghost filled before it is read.
template <class Problem>
void precondition(Problem& pb, const Fields& in, const Fields& out, const MGParams& params, MGStats& st) {
  Tree& t = pb.tree();
  const Fields r = pb.residual_fields(), e = pb.correction_fields();
  combine<1>(t, r, {1.0}, {&in});
  mg_cycle(pb, params, st);
  combine<1>(t, out, {1.0}, {&e});
}

/// The frame both Krylov solvers share: the residual before, the target, and up to 4 runs
/// of `iterate(r, x, norm, target, stats)` from the true residual r (x = 0, norm its max
/// norm), each run's x added to the unknown and the true residual taken again (a run stops
/// on the recurrence's residual, which drifts from the true one in round-off when the
/// coefficients span 1e6); then the statistics.
template <class Problem, class Iterate>
MGStats krylov_restarts(Problem& pb, const MGParams& params, const Fields& x, const Fields& r,
                        Iterate&& iterate) {
  const auto start = std::chrono::steady_clock::now();
  Tree& t = pb.tree();
  const Fields a = pb.unknown(), res = pb.residual_fields();
  MGStats st;
  st.residual_before = pb.residual();
  const double target = params.relative ? params.tolerance * st.residual_before : params.tolerance;
  double true_residual = st.residual_before;
  for (int restart = 0; restart < 4 && std::isfinite(true_residual) && true_residual > target &&
                        st.iterations < params.max_cycles;
       ++restart) {
    combine<1>(t, r, {1.0}, {&res});
    combine<1>(t, x, {0.0}, {&res});
    iterate(true_residual, target, st);
    combine<2>(t, a, {1.0, 1.0}, {&a, &x});
    true_residual = pb.residual();
  }
  st.residual_after = true_residual;
  st.converged = std::isfinite(true_residual) && true_residual <= target;
  st.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return st;
}

template <class Problem, class Precondition>
MGStats bicgstab_solve(Problem& pb, const MGParams& params, Precondition&& precondition) {
  Tree& t = pb.tree();
  std::vector<double> scratch;
  const Fields x = pb.work_vector(0), r = pb.work_vector(1), rhat = pb.work_vector(2), p = pb.work_vector(3),
               v = pb.work_vector(4), s = pb.work_vector(5), tt = pb.work_vector(6), y = pb.work_vector(7),
               z = pb.work_vector(8);
  return krylov_restarts(pb, params, x, r, [&](double norm, double target, MGStats& st) {
    combine<1>(t, rhat, {1.0}, {&r});
    for (const Fields* f : {&p, &v}) combine<1>(t, *f, {0.0}, {&r});
    double rho = 1.0, alpha = 1.0, omega = 1.0;
    while (std::isfinite(norm) && norm > target && st.iterations < params.max_cycles) {
      const double rho_new = dot(t, rhat, r, scratch);
      const double beta = (rho_new / rho) * (alpha / omega);
      rho = rho_new;
      combine<3>(t, p, {1.0, beta, -beta * omega}, {&r, &p, &v});
      precondition(p, y, st);
      pb.apply(y, v);
      alpha = rho / dot(t, rhat, v, scratch);
      combine<2>(t, s, {1.0, -alpha}, {&r, &v});
      // the half step's residual s may already meet the target: x + alpha y is then the
      // answer, a preconditioning and an operator application early (a max norm's cost)
      if (params.half_step_exit) {
        if (const double half = max_norm(t, s, scratch); half <= target) {
          combine<2>(t, x, {1.0, alpha}, {&x, &y});
          combine<1>(t, r, {1.0}, {&s});
          norm = half;
          ++st.iterations;
          break;
        }
      }
      precondition(s, z, st);
      pb.apply(z, tt);
      const double tt2 = dot(t, tt, tt, scratch);
      omega = tt2 > 0.0 ? dot(t, tt, s, scratch) / tt2 : 0.0;
      combine<3>(t, x, {1.0, alpha, omega}, {&x, &y, &z});
      combine<2>(t, r, {1.0, -omega}, {&s, &tt});
      norm = max_norm(t, r, scratch);
      ++st.iterations;
      if (omega == 0.0 || rho == 0.0) break; // breakdown: restart from the true residual
    }
  });
}

template <class Problem> MGStats bicgstab_solve(Problem& pb, const MGParams& params) {
  return bicgstab_solve(pb, params, [&](const Fields& in, const Fields& out, MGStats& st) {
    precondition(pb, in, out, params, st);
  });
}

/// The relaxations per level and direction of CG's symmetric V(nu, nu) cycle: half the
/// sawtooth's, at least one.
inline int symmetric_relaxations(const MGParams& params) { return std::max(1, params.nrelax / 2); }

/// Conjugate gradients preconditioned by one symmetric V(nu, nu) cycle, in the flexible
/// form (Notay 2000): each new direction is A-orthogonalised explicitly against the last
/// `kept` ones, so that what makes the preconditioner not exactly symmetric (restriction by
/// volume average, not the transpose of the bilinear prolongation; the jump ghosts) does not
/// break the conjugacy CG lives on. MGStats::iterations counts the iterations, one cycle
/// and one operator application each; max_cycles caps them.
/// `precondition(in, out, stats)` sets out = M in for a symmetric definite M and counts its
/// cycles in stats; the other overload uses the problem's own V(nu, nu) cycle.
template <class Problem, class Precondition>
MGStats cg_solve(Problem& pb, const MGParams& params, Precondition&& precondition, int kept = 4) {
  Tree& t = pb.tree();
  std::vector<double> scratch;
  const Fields x = pb.work_vector(0), r = pb.work_vector(1), z = pb.work_vector(2);
  std::vector<Fields> d, q; // the kept directions and their images A d, a ring
  for (int k = 0; k < kept; ++k) {
    d.push_back(pb.work_vector(3 + 2 * k));
    q.push_back(pb.work_vector(4 + 2 * k));
  }
  std::vector<double> dq(static_cast<std::size_t>(kept), 0.0); // d . A d of each
  return krylov_restarts(pb, params, x, r, [&](double norm, double target, MGStats& st) {
    for (int n = 0; std::isfinite(norm) && norm > target && st.iterations < params.max_cycles; ++n) {
      const auto slot = static_cast<std::size_t>(n % kept);
      precondition(r, z, st);
      combine<1>(t, d[slot], {1.0}, {&z});
      for (int back = 1; back <= std::min(n, kept - 1); ++back) {
        const auto o = static_cast<std::size_t>((n - back) % kept);
        const double beta = dot(t, z, q[o], scratch) / dq[o];
        combine<2>(t, d[slot], {1.0, -beta}, {&d[slot], &d[o]});
      }
      pb.apply(d[slot], q[slot]);
      dq[slot] = dot(t, d[slot], q[slot], scratch);
      ++st.iterations;
      if (!(dq[slot] != 0.0) || !std::isfinite(dq[slot])) break; // breakdown: restart
      const double alpha = dot(t, d[slot], r, scratch) / dq[slot];
      combine<2>(t, x, {1.0, alpha}, {&x, &d[slot]});
      combine<2>(t, r, {1.0, -alpha}, {&r, &q[slot]});
      norm = max_norm(t, r, scratch);
    }
  });
}

} // namespace qf
