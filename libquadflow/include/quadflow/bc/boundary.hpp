// Boundary conditions of a cell field on the sides of the domain, and on segments of a side.
//
// The tree fills two layers of ghost cells beyond each non-periodic side. A ghost at
// distance delta = (k - 1/2) h outside mirrors the interior cell at the same distance inside
// (value a), which makes both conditions second order and exact for linear fields:
//   Dirichlet  a_ghost = 2 g - a               (g the value on the side)
//   Neumann    a_ghost = a + 2 delta g         (g the outward normal derivative)
// A side is a sorted list of pieces that covers it (and extends to +-infinity, so ghosts in
// the corners beyond a side's ends take the end pieces). Setting a condition on [begin, end)
// splits the pieces under it: the silo's outlet is a Dirichlet segment of a no-slip bottom.
//
// The rule where a coarse cell's face lies partly on one piece and partly on another: its
// ghost is the length-weighted mean of the ghosts each piece gives, every piece's data taken
// at the face centre. The ghost enters the face flux linearly, so the coarse face carries
// the length-weighted sum of the fluxes its parts would carry; the rule is the same at both
// ends of a segment (no half-open tie rule treating the two edges of an outlet differently),
// and it stays exact for linear fields whatever the pieces.
#pragma once

#include <algorithm>
#include <functional>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace qf {

enum class Side { left = 0, right = 1, bottom = 2, top = 3 };

/// the direction (0: x, 1: y) normal to a side
constexpr int normal_direction(Side s) { return static_cast<int>(s) / 2; }

enum class BCType { dirichlet, neumann };

struct BC {
  BCType type = BCType::neumann;
  double value = 0.0;                       ///< used when fn is empty
  std::function<double(double, double)> fn; ///< value at the point (x, y) of the side

  double at(double x, double y) const { return fn ? fn(x, y) : value; }
};

inline BC dirichlet(double g) { return {BCType::dirichlet, g, {}}; }
inline BC dirichlet(std::function<double(double, double)> g) {
  return {BCType::dirichlet, 0.0, std::move(g)};
}
/// g: the derivative along the outward normal
inline BC neumann(double g = 0.0) { return {BCType::neumann, g, {}}; }
inline BC neumann(std::function<double(double, double)> g) { return {BCType::neumann, 0.0, std::move(g)}; }

/// The conditions along one side, as pieces [begin, end) of the tangential coordinate.
class SideBC {
public:
  struct Piece {
    double begin, end;
    BC bc;
  };

  SideBC() { set(neumann(0.0)); }
  /// one condition for the whole side
  void set(BC bc) {
    pieces_.clear();
    pieces_.push_back({-inf(), inf(), std::move(bc)});
  }
  /// a condition on [begin, end), splitting what was there
  void set(double begin, double end, BC bc) {
    if (!(begin < end))
      throw std::invalid_argument("boundary segment [" + std::to_string(begin) + ", " + std::to_string(end) +
                                  "): begin must be less than end");
    std::vector<Piece> out;
    for (auto& p : pieces_) {
      if (p.end <= begin || p.begin >= end) {
        out.push_back(p);
        continue;
      }
      if (p.begin < begin) out.push_back({p.begin, begin, p.bc});
      if (p.end > end) out.push_back({end, p.end, p.bc});
    }
    out.push_back({begin, end, std::move(bc)});
    std::sort(out.begin(), out.end(), [](const Piece& a, const Piece& b) { return a.begin < b.begin; });
    pieces_ = std::move(out);
  }
  const std::vector<Piece>& pieces() const { return pieces_; }
  /// The same pieces with zero data: the conditions a correction (a difference of two
  /// fields that both satisfy this side's conditions) satisfies.
  SideBC homogeneous() const {
    SideBC h = *this;
    for (auto& p : h.pieces_) p.bc = BC{p.bc.type, 0.0, {}};
    return h;
  }

  /// The ghost value for a face spanning [t0, t1] of the tangential coordinate, whose
  /// interior mirror cell has value `interior` at distance `delta` from the side.
  /// `point(t)` gives the (x, y) of tangential position t on the side.
  template <class Point>
  double ghost(double t0, double t1, double interior, double delta, Point&& point) const {
    double sum = 0.0;
    const auto [x, y] = point(0.5 * (t0 + t1));
    for (const auto& p : pieces_) {
      const double a = std::max(p.begin, t0), b = std::min(p.end, t1);
      if (b <= a) continue;
      const double g = p.bc.at(x, y);
      const double v = p.bc.type == BCType::dirichlet ? 2.0 * g - interior : interior + 2.0 * delta * g;
      if (a == t0 && b == t1) return v; // the usual case: one piece holds the whole face
      sum += (b - a) * v;
    }
    return sum / (t1 - t0);
  }

  /// The side's one condition, if one constant condition covers it all (then every ghost is
  /// 2 g - interior or interior + 2 delta g, with no piece to look up): nullptr otherwise.
  const BC* constant() const { return pieces_.size() == 1 && !pieces_[0].bc.fn ? &pieces_[0].bc : nullptr; }

  /// The fraction of [t0, t1] that pieces of this type cover.
  double fraction(double t0, double t1, BCType type) const {
    double covered = 0.0;
    for (const auto& p : pieces_)
      if (p.bc.type == type) covered += std::max(0.0, std::min(p.end, t1) - std::max(p.begin, t0));
    return covered / (t1 - t0);
  }

private:
  static constexpr double inf() { return std::numeric_limits<double>::infinity(); }
  std::vector<Piece> pieces_;
};

} // namespace qf
