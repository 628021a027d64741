// Walls: smooth straight segments, fixed or translating at a prescribed velocity.
//
// A disk of centre x and radius r meets the segment [a, b] at the segment's closest point
//   c = a + s (b - a),  s = clamp((x - a).(b - a) / |b - a|^2, 0, 1),
// with gap g = |c - x| - r and unit normal n = (c - x) / |c - x| pointing from the disk to
// the wall (the Contact Dynamics convention: n goes from body i, the disk, to body j, the
// wall). Segments are two-sided and their ends are rounded (the clamp), so the edges of an
// outlet or a hopper need no special case. Walls carry the same friction coefficient and
// restitution as grain-grain contacts (the module's contact law is one law). A wall may
// translate at a prescribed velocity (a piston lowered slowly mobilises the wall friction
// of a column, as in Janssen experiments): it is a body of infinite mass whose velocity
// enters the contact's relative velocity, and it moves by h v per step.
#pragma once

#include <algorithm>
#include <cmath>

namespace granular::contact {

/// A fixed wall segment from (ax, ay) to (bx, by).
struct Segment {
  double ax, ay, bx, by;
};

/// A wall's prescribed velocity.
struct WallVelocity {
  double vx = 0.0, vy = 0.0;
};

/// The contact geometry of a disk and a wall: gap and unit normal from the disk to the wall.
struct WallGap {
  double gap, nx, ny;
};

/// Gap and normal between a disk (centre (x, y), radius r) and the segment. A centre lying
/// on the segment (distance 0, a broken state) gets the segment's left normal.
inline WallGap wall_gap(const Segment& w, double x, double y, double r) {
  const double ex = w.bx - w.ax, ey = w.by - w.ay;
  const double len2 = ex * ex + ey * ey;
  const double s = len2 > 0 ? std::clamp(((x - w.ax) * ex + (y - w.ay) * ey) / len2, 0.0, 1.0) : 0.0;
  const double dx = w.ax + s * ex - x, dy = w.ay + s * ey - y;
  const double dist = std::sqrt(dx * dx + dy * dy);
  if (dist == 0.0) {
    const double l = std::sqrt(len2);
    return {-r, -ey / l, ex / l};
  }
  return {dist - r, dx / dist, dy / dist};
}

} // namespace granular::contact
