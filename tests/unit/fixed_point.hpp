// A relaxation's fixed point: for a problem on the multigrid cycle (solvers/multigrid.hpp,
// the Krylov verbs of solvers/krylov.hpp), a correction e0 with the residual r = A e0 (A the
// operator apply() uses) must come out of a sweep unchanged, whatever e0, if the sweep
// solves the same equations: the check that a relaxation written apart from the operator
// (rows gathered ahead, say) encodes the same stencil, coefficient for coefficient.
#pragma once

#include <quadflow/tree/tree.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>

/// Fill the correction with uniform random values in [-1, 1] on the leaves (a fixed seed),
/// set the residual to A of it, relax the leaves' level once; returns the largest change
/// over the leaves, relative to the largest value.
template <class Problem> double relaxation_moves_its_fixed_point(Problem& pb) {
  qf::Tree& t = pb.tree();
  const int B = t.block_size();
  const auto P = t.stride();
  const auto in = pb.work_vector(0), out = pb.work_vector(1);
  std::mt19937_64 random(20261224);
  std::uniform_real_distribution<double> value(-1.0, 1.0);
  for (const auto f : in)
    for (const auto b : t.leaves())
      for (int j = 0; j < B; ++j)
        for (int i = 0; i < B; ++i) t.cells(f, b)[i + j * P] = value(random);
  pb.apply(in, out);
  const auto e = pb.correction_fields(), r = pb.residual_fields();
  for (std::size_t m = 0; m < e.size(); ++m)
    for (const auto b : t.leaves())
      for (int j = 0; j < B; ++j)
        for (int i = 0; i < B; ++i) {
          t.cells(e[m], b)[i + j * P] = t.cells(in[m], b)[i + j * P];
          t.cells(r[m], b)[i + j * P] = t.cells(out[m], b)[i + j * P];
        }
  pb.relax(pb.depth()); // the cut at the finest level: every leaf
  double moved = 0.0, scale = 0.0;
  for (std::size_t m = 0; m < e.size(); ++m)
    for (const auto b : t.leaves())
      for (int j = 0; j < B; ++j)
        for (int i = 0; i < B; ++i) {
          const double a = t.cells(in[m], b)[i + j * P];
          moved = std::max(moved, std::abs(t.cells(e[m], b)[i + j * P] - a));
          scale = std::max(scale, std::abs(a));
        }
  return moved / scale;
}
