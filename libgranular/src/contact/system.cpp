// The Moreau-Jean time step of a disk system: see contact/system.hpp.
#include "granular/contact/system.hpp"
#include "granular/contact/parallel.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace granular::contact {

System::System(const Params& p) : params_(p) {
  if (!(p.theta >= 0.5 && p.theta <= 1.0))
    throw std::invalid_argument("granular::contact: theta must be in [1/2, 1]");
  if (!(p.dt > 0)) throw std::invalid_argument("granular::contact: dt must be > 0");
  if (!(p.alert > 0)) throw std::invalid_argument("granular::contact: alert must be > 0");
}

std::uint32_t System::add_disk(double x, double y, double r, double m) {
  if (!(r > 0 && m > 0)) throw std::invalid_argument("granular::contact: a disk needs r > 0 and m > 0");
  if (next_id_ >= 0xffff0000u) throw std::length_error("granular::contact: ids exhausted");
  const std::uint32_t id = next_id_++;
  disks_.push_back(id, x, y, r, m);
  index_.push_back(static_cast<std::uint32_t>(disks_.size() - 1));
  need_rebuild_ = true;
  return id;
}

std::size_t System::add_wall(const Segment& s, WallVelocity v) {
  walls_.push_back(s);
  wall_v_.push_back(v);
  need_rebuild_ = true;
  return walls_.size() - 1;
}

void System::update_index() {
  std::fill(index_.begin(), index_.end(), none);
  for (std::size_t k = 0; k < disks_.size(); ++k) index_[disks_.id[k]] = static_cast<std::uint32_t>(k);
}

void System::compact() {
  const std::size_t n = disks_.size();
  remap_.resize(n + walls_.size());
  std::uint32_t kept = 0;
  for (std::size_t k = 0; k < n; ++k) remap_[k] = keep_[k] ? kept++ : none;
  // the walls' bodies follow the disks
  for (std::size_t w = 0; w < walls_.size(); ++w) remap_[n + w] = kept + static_cast<std::uint32_t>(w);
  disks_.for_each_array([&](auto& v) {
    for (std::size_t k = 0; k < n; ++k)
      if (keep_[k]) v[remap_[k]] = v[k];
    v.resize(kept);
  });
  if (x_ref_.size() == n) {
    for (std::size_t k = 0; k < n; ++k)
      if (keep_[k]) x_ref_[remap_[k]] = x_ref_[k], y_ref_[remap_[k]] = y_ref_[k];
    x_ref_.resize(kept), y_ref_.resize(kept);
  } else {
    need_rebuild_ = true;
  }
  if (strip_of_.size() == n) { // the remaining grains keep their strips, in order
    for (std::size_t k = 0; k < n; ++k)
      if (keep_[k]) strip_of_[remap_[k]] = strip_of_[k];
    strip_of_.resize(kept);
  }
  // the candidate list stays complete (no grain moved): drop the removed grains' contacts
  std::size_t m = 0;
  for (const Contact& c : contacts_) {
    if (remap_[c.i] == none || remap_[c.j] == none) continue;
    Contact& d = contacts_[m++];
    d = c;
    d.i = remap_[c.i], d.j = remap_[c.j];
  }
  contacts_.resize(m);
  colouring_stale_ = true;
  update_index();
}

void System::rebuild() {
  // keep the impulses by key, sorted for the look-up after the new list is built
  saved_.clear();
  // room for every contact: the number that carry impulses varies from rebuild to rebuild
  if (saved_.capacity() < contacts_.size()) saved_.reserve(contacts_.capacity());
  for (const Contact& c : contacts_)
    if (c.pn != 0.0 || c.pt != 0.0) saved_.push_back({c.key, c.pn, c.pt});
  std::sort(saved_.begin(), saved_.end(), [](const Saved& a, const Saved& b) { return a.key < b.key; });
  detector_.set_parallel_min(params_.parallel_min);
  sorted_strips_ = strips_wanted();
  detector_.rebuild(disks_, walls_, params_.alert, contacts_, sorted_strips_);
  strip_of_.assign(detector_.strip_of().begin(), detector_.strip_of().end());
  update_index();
  const auto nc = static_cast<std::ptrdiff_t>(contacts_.size());
  for_each_index(nc, nc >= params_.parallel_min, [&](std::size_t k) {
    Contact& c = contacts_[k];
    const auto it = std::lower_bound(saved_.begin(), saved_.end(), c.key,
                                     [](const Saved& s, std::uint64_t key) { return s.key < key; });
    if (it != saved_.end() && it->key == c.key) c.pn = it->pn, c.pt = it->pt;
  });
  x_ref_ = disks_.x;
  y_ref_ = disks_.y;
  walls_ref_ = walls_;
  need_rebuild_ = false;
  colouring_stale_ = true;
  ++rebuilds_;
}

std::vector<KeyedImpulse> System::impulses() const {
  std::vector<KeyedImpulse> out;
  for (const Contact& c : contacts_)
    if (c.pn != 0.0 || c.pt != 0.0) out.push_back({c.key, c.pn, c.pt});
  std::sort(out.begin(), out.end(),
            [](const KeyedImpulse& a, const KeyedImpulse& b) { return a.key < b.key; });
  return out;
}

void System::set_impulses(std::vector<KeyedImpulse> impulses) {
  std::sort(impulses.begin(), impulses.end(),
            [](const KeyedImpulse& a, const KeyedImpulse& b) { return a.key < b.key; });
  contacts_.clear(); // nothing to carry over by key: the given impulses replace them
  rebuild();
  for (Contact& c : contacts_) {
    const auto it = std::lower_bound(impulses.begin(), impulses.end(), c.key,
                                     [](const KeyedImpulse& s, std::uint64_t key) { return s.key < key; });
    c.pn = c.pt = 0.0;
    if (it != impulses.end() && it->key == c.key) c.pn = it->pn, c.pt = it->pt;
  }
}

ContactStats System::step() {
  const Params& p = params_;
  const double h = p.dt, theta = p.theta;
  const std::size_t n = disks_.size();
  const auto sn = static_cast<std::ptrdiff_t>(n);
  const bool parallel = sn >= p.parallel_min;

  // 2. is the candidate list still complete? (the largest displacement since the rebuild
  // and the largest speed of this step's activation look-ahead)
  bool rebuilt = false;
  if (strips_wanted() != sorted_strips_) need_rebuild_ = true; // the strips changed: sort anew
  if (!need_rebuild_) {
    double d2 = max_over(sn, parallel, 0.0, [&](std::size_t k) {
      const double dx = disks_.x[k] - x_ref_[k], dy = disks_.y[k] - y_ref_[k];
      return dx * dx + dy * dy;
    });
    const double v2 = max_over(sn, parallel, 0.0, [&](std::size_t k) {
      return disks_.vx[k] * disks_.vx[k] + disks_.vy[k] * disks_.vy[k];
    });
    double vmax = std::sqrt(v2) + h * std::hypot(p.gx, p.gy);
    for (std::size_t w = 0; w < walls_.size(); ++w) {
      const double dx = walls_[w].ax - walls_ref_[w].ax, dy = walls_[w].ay - walls_ref_[w].ay;
      d2 = std::max(d2, dx * dx + dy * dy);
      vmax = std::max(vmax, std::hypot(wall_v_[w].vx, wall_v_[w].vy));
    }
    // relative speeds add: 2 (2 - theta) h v_max is the activation's reach this step
    need_rebuild_ = 2 * std::sqrt(d2) + 2 * (2 - theta) * h * vmax >= p.alert;
  }
  if (need_rebuild_) {
    rebuild();
    rebuilt = true;
  }

  // 1. free velocities; the walls' bodies after the disks
  const std::size_t nw = walls_.size();
  bodies_.resize(n + nw);
  for_each_index(sn, parallel, [&](std::size_t k) {
    bodies_[k] = {disks_.vx[k] + h * p.gx, disks_.vy[k] + h * p.gy, disks_.omega[k],
                  disks_.inv_m[k],         disks_.inv_I[k],         disks_.r[k]};
  });
  for (std::size_t w = 0; w < nw; ++w) bodies_[n + w] = {wall_v_[w].vx, wall_v_[w].vy, 0, 0, 0, 0};

  // 3. frozen geometry of every candidate: normal, gap, u^n, Delassus diagonal
  const auto nc = static_cast<std::ptrdiff_t>(contacts_.size());
  const Disks& d = disks_;
  for_each_index(nc, nc >= p.parallel_min, [&](std::size_t k) {
    Contact& c = contacts_[k];
    const std::size_t i = c.i;
    double vjx = 0, vjy = 0, rj_wj = 0, inv_mj = 0, rj2_inv_Ij = 0;
    if (c.is_wall()) {
      const WallGap g = wall_gap(walls_[c.wall], d.x[i], d.y[i], d.r[i]);
      c.nx = g.nx, c.ny = g.ny, c.gap = g.gap;
      vjx = wall_v_[c.wall].vx, vjy = wall_v_[c.wall].vy;
    } else {
      const std::size_t j = c.j;
      const double dx = d.x[j] - d.x[i], dy = d.y[j] - d.y[i];
      const double dist = std::sqrt(dx * dx + dy * dy);
      c.nx = dist > 0 ? dx / dist : 1.0, c.ny = dist > 0 ? dy / dist : 0.0;
      c.gap = dist - d.r[i] - d.r[j];
      vjx = d.vx[j], vjy = d.vy[j], rj_wj = d.r[j] * d.omega[j];
      inv_mj = d.inv_m[j], rj2_inv_Ij = d.r[j] * d.r[j] * d.inv_I[j];
    }
    const double dvx = vjx - d.vx[i], dvy = vjy - d.vy[i];
    c.un0 = dvx * c.nx + dvy * c.ny;
    c.ut0 = -dvx * c.ny + dvy * c.nx - (d.r[i] * d.omega[i] + rj_wj);
    c.wn = d.inv_m[i] + inv_mj;
    c.wt = c.wn + d.r[i] * d.r[i] * d.inv_I[i] + rj2_inv_Ij;
    c.wn_inv = 1.0 / c.wn, c.wt_inv = 1.0 / c.wt;
    // the law's target (contact/solver.hpp); c.pn is still the previous step's impulse
    c.en = c.un0 < 0.0 && c.pn == 0.0 ? p.e : 0.0;
    c.target = -c.en * c.un0;
    // the predicted gap's parts (solver.hpp), summed in the order of its formula
    c.g_rest = c.gap + h * (1.0 - theta) * c.un0;
    c.g_slope = h * (1.0 - theta * c.en);
  });

  // 4. the contact problem
  const StepLaw law{h, theta, p.mu, p.e};
  ContactStats st;
  if (p.solver.coloured) {
    if (colouring_stale_) {
      // the strips of the last rebuild's sort (each strip's grains contiguous in memory)
      if (sorted_strips_ >= 2 && strip_of_.size() == n && n > 0)
        colouring_.build(contacts_, n, strip_of_, sorted_strips_);
      else
        colouring_.build(contacts_, n);
      // the contacts in colour order: each colour's contacts contiguous in memory (a
      // sweep then streams through the list), the order within a colour kept
      if (grouped_.capacity() < contacts_.size()) grouped_.reserve(contacts_.capacity());
      grouped_.resize(contacts_.size());
      for (std::size_t k = 0; k < contacts_.size(); ++k) grouped_[k] = contacts_[colouring_.order[k]];
      contacts_.swap(grouped_);
    }
    colouring_stale_ = false;
    const bool in_strips = !colouring_.groups.empty();
    st = solve_nlgs_coloured(bodies_, contacts_, law, p.solver, steps_, colouring_.start, colouring_.groups,
                             scratch_, nc >= (in_strips ? p.strips_parallel_min : p.parallel_min));
  } else
    st = solve_nlgs(bodies_, contacts_, law, p.solver, steps_, order_);
  st.rebuilt = rebuilt;

  // 5. positions by the theta scheme, then v^{n+1}
  Disks& w = disks_;
  for_each_index(sn, parallel, [&](std::size_t k) {
    const SolverBody& b = bodies_[k];
    w.x[k] += h * (theta * b.vx + (1 - theta) * w.vx[k]);
    w.y[k] += h * (theta * b.vy + (1 - theta) * w.vy[k]);
    w.phi[k] += h * (theta * b.omega + (1 - theta) * w.omega[k]);
    w.vx[k] = b.vx, w.vy[k] = b.vy, w.omega[k] = b.omega;
  });

  for (std::size_t k = 0; k < nw; ++k) {
    Segment& seg = walls_[k];
    seg.ax += h * wall_v_[k].vx, seg.bx += h * wall_v_[k].vx;
    seg.ay += h * wall_v_[k].vy, seg.by += h * wall_v_[k].vy;
  }

  // interpenetration after the step, over the candidates (a pair outside the list has a
  // positive gap by the rebuild criterion)
  st.max_interpenetration = max_over(nc, nc >= p.parallel_min, 0.0, [&](std::size_t k) {
    const Contact& c = contacts_[k];
    if (c.is_wall()) return -wall_gap(walls_[c.wall], d.x[c.i], d.y[c.i], d.r[c.i]).gap;
    const double dx = d.x[c.j] - d.x[c.i], dy = d.y[c.j] - d.y[c.i];
    return d.r[c.i] + d.r[c.j] - std::sqrt(dx * dx + dy * dy);
  });
  time_ += h;
  ++steps_;
  last_ = st;
  return st;
}

double System::kinetic_energy() const {
  double e = 0.0;
  for (std::size_t k = 0; k < disks_.size(); ++k) {
    e += 0.5 * disks_.m[k] * (disks_.vx[k] * disks_.vx[k] + disks_.vy[k] * disks_.vy[k]);
    if (disks_.inv_I[k] > 0) e += 0.5 * disks_.omega[k] * disks_.omega[k] / disks_.inv_I[k];
  }
  return e;
}

double System::potential_energy() const {
  double e = 0.0;
  for (std::size_t k = 0; k < disks_.size(); ++k)
    e -= disks_.m[k] * (params_.gx * disks_.x[k] + params_.gy * disks_.y[k]);
  return e;
}

Force System::wall_force(std::size_t w) const {
  Force f;
  for (const Contact& c : contacts_)
    if (c.wall == w) {
      f.fx += (c.pn * c.nx - c.pt * c.ny) / params_.dt;
      f.fy += (c.pn * c.ny + c.pt * c.nx) / params_.dt;
    }
  return f;
}

} // namespace granular::contact
