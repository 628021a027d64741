// Uses the installed headers and libraries the way a solver would: a 2 x 2 forest, one
// scalar, one refinement, one ghost fill. The field is linear with matching Dirichlet
// sides, so bilinear prolongation, average restriction and the ghost fill must reproduce it
// exactly in every leaf cell and every ghost; anything else means the installed library
// does not match its headers (or is broken). Exit status 0 only if every value is what it
// must be.
#include <granular/granular.hpp>
#include <quadflow/quadflow.hpp>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>

namespace {
double linear(double x, double y) { return 1.0 + x + 2.0 * y; }
} // namespace

int main() {
  int failures = 0;
  auto check = [&](bool ok, const char* what) {
    if (!ok) {
      std::fprintf(stderr, "consumer: FAILED: %s\n", what);
      ++failures;
    }
  };

  qf::Domain domain;
  domain.nx = 2;
  domain.ny = 2;
  qf::Tree tree(domain, qf::TreeOptions{8, 6});
  const qf::Scalar c = tree.add_scalar("c");
  // Dirichlet ghosts mirror through the side's value, which is exact for a linear field
  // (the default, zero Neumann, is not, and would show at the walls).
  for (auto side : {qf::Side::left, qf::Side::right, qf::Side::bottom, qf::Side::top})
    tree.set_bc(c, side, qf::dirichlet(linear));
  const int B = tree.block_size();
  for (const auto b : tree.leaves())
    for (int j = 0; j < B; ++j)
      for (int i = 0; i < B; ++i) tree.at(c, b, i, j) = linear(tree.x(b, i), tree.y(b, j));

  // Refine the lower-left root box only: 3 coarse leaves and 4 fine ones, with resolution
  // jumps across faces and a corner for the ghost fill to handle.
  const auto stats = tree.adapt_cells([&](std::int32_t b, int i, int j) {
    return tree.x(b, i) < 1.0 && tree.y(b, j) < 1.0 ? qf::Decision::refine : qf::Decision::keep;
  });
  tree.fill_ghosts(c);

  check(stats.refined == 4, "adapt_cells created 4 blocks");
  check(stats.leaves == 7, "7 leaf blocks after one refinement");
  check(tree.leaves().size() == 7, "tree.leaves() has 7 blocks");
  check(tree.leaf_cells() == 7 * 64, "448 leaf cells");

  constexpr int G = qf::Tree::G;
  double worst = 0.0;
  for (const auto b : tree.leaves())
    for (int j = -G; j < B + G; ++j)
      for (int i = -G; i < B + G; ++i) {
        const double x = tree.x(b, i), y = tree.y(b, j);
        worst = std::fmax(worst, std::fabs(tree.at(c, b, i, j) - linear(x, y)));
      }
  check(worst < 1e-12, "linear field exact in leaf cells and ghosts");

  check(std::strcmp(qf::version(), QUADFLOW_VERSION) == 0, "library version matches headers");
  check(std::strcmp(granular::version(), qf::version()) == 0, "granular version matches quadflow");

  std::printf("leaves %zu\n", tree.leaves().size());
  std::printf("leaf cells %lld\n", static_cast<long long>(tree.leaf_cells()));
  std::printf("max error %.3g\n", worst);
  std::printf("version %s\n", qf::version());
  return failures == 0 ? 0 : 1;
}
