// NLGS for the Moreau-Jean one-step problem: see contact/solver.hpp for the law.
#include "granular/contact/solver.hpp"

#include "granular/contact/colour_sweep.hpp"
#include "granular/contact/cycles.hpp"

#include "local_update.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

namespace granular::contact {
namespace {

/// splitmix64: a small, well-mixed generator; the shuffle depends only on (seed, step).
inline std::uint64_t splitmix(std::uint64_t& s) {
  std::uint64_t z = (s += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

/// The residual of a check: sum|dP| / sum|P|; no impulse at all and no change: every
/// contact is passive, which is a solution.
inline double residual(double sum_dp, double sum_p) {
  return sum_p > 0.0 ? sum_dp / sum_p : (sum_dp > 0.0 ? 1.0 : 0.0);
}

/// the warm start: the velocities must carry the impulses the contacts enter with
void warm_start(std::vector<SolverBody>& bodies, const std::vector<Contact>& contacts) {
  for (const Contact& c : contacts)
    if (c.pn != 0.0 || c.pt != 0.0) detail::apply(bodies[c.i], bodies[c.j], c, c.pn, c.pt);
}

void count_active(ContactStats& st, const std::vector<Contact>& contacts) {
  for (const Contact& c : contacts) st.active += c.pn > 0.0 ? 1 : 0;
}

} // namespace

void Colouring::build(const std::vector<Contact>& contacts, std::size_t grains) {
  build(contacts, grains, {}, 0);
}

void Colouring::build(const std::vector<Contact>& contacts, std::size_t grains,
                      const std::vector<std::uint8_t>& strip_of, int strips) {
  const std::size_t nc = contacts.size();
  const int nstrips = strip_of.empty() ? 0 : strips;
  // the group of a contact: its grains' strip, or the interface (nstrips) when they differ
  const auto group = [&](const Contact& c) -> std::uint32_t {
    if (nstrips == 0) return 0;
    const std::uint32_t a = strip_of[c.i];
    return c.is_wall() || strip_of[c.j] == a ? a : static_cast<std::uint32_t>(nstrips);
  };
  const std::size_t ngroups = nstrips == 0 ? 1 : static_cast<std::size_t>(nstrips) + 1;
  // the colours each grain's contacts have taken, one bit per colour, per group
  std::vector<std::uint64_t>& taken = taken_;
  // room with headroom: a list that grows by a few contacts would otherwise reallocate
  // at every rebuild (resize beyond the capacity allocates the exact size)
  if (taken.capacity() < grains) taken.reserve(grains + grains / 2 + 16);
  if (order.capacity() < nc) order.reserve(nc + nc / 2 + 16);
  if (grouped_.capacity() < nc) grouped_.reserve(nc + nc / 2 + 16);
  if (colour_of_.capacity() < nc) colour_of_.reserve(nc + nc / 2 + 16);
  colour_of_.resize(nc);
  // the most colours there can be: no allocation when their count changes from build to build
  start.reserve((max_strips + 1) * 64 + 1);
  groups.reserve(max_strips + 2);
  groups.assign(1, 0);
  std::uint32_t first = 0; // the group's first colour
  for (std::size_t g = 0; g < ngroups; ++g) {
    taken.assign(grains, 0);
    std::uint32_t colours = 0;
    for (std::size_t k = 0; k < nc; ++k) {
      const Contact& c = contacts[k];
      if (group(c) != g) continue;
      const std::uint64_t busy = taken[c.i] | (c.is_wall() ? 0 : taken[c.j]);
      if (busy == ~std::uint64_t{0})
        throw std::length_error("contact colouring: grain " + std::to_string(c.i) +
                                " has 64 or more candidate contacts");
      const int colour = std::countr_one(busy);
      const std::uint64_t bit = std::uint64_t{1} << colour;
      taken[c.i] |= bit;
      if (!c.is_wall()) taken[c.j] |= bit;
      colour_of_[k] = first + static_cast<std::uint32_t>(colour);
      colours = std::max(colours, static_cast<std::uint32_t>(colour) + 1);
    }
    first += colours;
    groups.push_back(first);
  }
  start.assign(first + 1, 0);
  for (std::size_t k = 0; k < nc; ++k) ++start[colour_of_[k] + 1];
  for (std::size_t q = 0; q < first; ++q) start[q + 1] += start[q];
  std::vector<std::uint32_t>& next = grouped_; // scratch: the next slot of each colour
  next.assign(start.begin(), start.end() - 1);
  order.resize(nc);
  for (std::size_t k = 0; k < nc; ++k) order[next[colour_of_[k]]++] = static_cast<std::uint32_t>(k);
  if (nstrips == 0) groups.clear();
}

void ContactLanes::gather(const std::vector<Contact>& contacts) {
  const std::size_t n = contacts.size();
  const auto room = [n](auto& v) {
    if (v.capacity() < n) v.reserve(n + n / 2 + 16);
    v.resize(n);
  };
  room(nx), room(ny), room(wn), room(wt), room(wn_inv), room(wt_inv), room(target), room(g_rest);
  room(g_slope), room(pn), room(pt), room(i), room(j), room(origin), room(on_wall);
  for (std::size_t m = 0; m < n; ++m) {
    const Contact& c = contacts[m];
    nx[m] = c.nx, ny[m] = c.ny, wn[m] = c.wn, wt[m] = c.wt, wn_inv[m] = c.wn_inv, wt_inv[m] = c.wt_inv;
    target[m] = c.target, g_rest[m] = c.g_rest, g_slope[m] = c.g_slope, pn[m] = c.pn, pt[m] = c.pt;
    i[m] = c.i, j[m] = c.j, origin[m] = static_cast<std::uint32_t>(m), on_wall[m] = c.is_wall() ? 1 : 0;
  }
}

void ContactLanes::swap_entries(std::size_t a, std::size_t b) {
  using std::swap;
  swap(nx[a], nx[b]), swap(ny[a], ny[b]), swap(wn[a], wn[b]), swap(wt[a], wt[b]);
  swap(wn_inv[a], wn_inv[b]), swap(wt_inv[a], wt_inv[b]), swap(target[a], target[b]);
  swap(g_rest[a], g_rest[b]), swap(g_slope[a], g_slope[b]), swap(pn[a], pn[b]), swap(pt[a], pt[b]);
  swap(i[a], i[b]), swap(j[a], j[b]), swap(origin[a], origin[b]), swap(on_wall[a], on_wall[b]);
}

void ContactLanes::scatter_impulses(std::vector<Contact>& contacts) const {
  for (std::size_t m = 0; m < size(); ++m) contacts[origin[m]].pn = pn[m], contacts[origin[m]].pt = pt[m];
}

ContactStats solve_nlgs(std::vector<SolverBody>& bodies, std::vector<Contact>& contacts, const StepLaw& law,
                        const SolverParams& params, std::uint64_t step, std::vector<std::uint32_t>& order) {
  ContactStats st;
  st.contacts = contacts.size();
  const std::size_t nc = contacts.size();
  warm_start(bodies, contacts);
  if (nc == 0) return st;

  if (params.shuffle) {
    order.resize(nc);
    for (std::size_t k = 0; k < nc; ++k) order[k] = static_cast<std::uint32_t>(k);
    std::uint64_t s = params.seed ^ (step * 0xd1b54a32d192ed03ULL);
    for (std::size_t k = nc - 1; k > 0; --k) std::swap(order[k], order[splitmix(s) % (k + 1)]);
  }
  const int check = std::max(1, params.check_every);
  const int cap = std::max(1, params.max_sweeps);
  st.residual = std::numeric_limits<double>::infinity();
  CycleDetector detector;
  for (int sweep = 1;; ++sweep) {
    double sum_dp = 0.0, sum_p = 0.0;
    if (params.shuffle)
      for (std::size_t k = 0; k < nc; ++k)
        sum_dp += detail::relax_contact(bodies, contacts[order[k]], law.mu, params.relax, st.latched, sum_p);
    else
      for (std::size_t k = 0; k < nc; ++k)
        sum_dp += detail::relax_contact(bodies, contacts[k], law.mu, params.relax, st.latched, sum_p);
    st.sweeps = sweep;
    if (sweep % check == 0 || sweep == cap) {
      st.residual = residual(sum_dp, sum_p);
      if (st.residual <= params.tol) break;
      if (params.latch_cycles && !st.latched && detector.cycles(st.residual)) st.latched = true;
      if (sweep >= cap) {
        st.cap_hit = true;
        break;
      }
    }
  }
  count_active(st, contacts);
  return st;
}

ContactStats solve_nlgs_coloured(std::vector<SolverBody>& bodies, std::vector<Contact>& contacts,
                                 const StepLaw& law, const SolverParams& params, std::uint64_t step,
                                 const std::vector<std::uint32_t>& colour_start,
                                 const std::vector<std::uint32_t>& groups, SweepScratch& scratch,
                                 bool parallel) {
  ContactStats st;
  st.contacts = contacts.size();
  const std::size_t nc = contacts.size();
  if (colour_start.empty() ? nc != 0 : colour_start.front() != 0 || colour_start.back() != nc)
    throw std::logic_error("solve_nlgs_coloured: the colours do not cover the contacts");
  warm_start(bodies, contacts);
  if (nc == 0) return st;

  const std::size_t colours = colour_start.size() - 1;
  // the groups: the strips', then the interface's (one group of every colour without strips)
  const std::size_t ngroups = groups.empty() ? 1 : groups.size() - 1;
  const auto group_begin = [&](std::size_t g) {
    return groups.empty() ? std::size_t{0} : std::size_t{groups[g]};
  };
  const auto group_end = [&](std::size_t g) { return groups.empty() ? colours : std::size_t{groups[g + 1]}; };
  if (ngroups > max_strips + 1 || colours > (max_strips + 1) * 64 ||
      (!groups.empty() && (groups.front() != 0 || groups.back() != colours)))
    throw std::logic_error("solve_nlgs_coloured: the groups do not cover the colours");
  std::array<std::uint32_t, (max_strips + 1) * 64> sequence{};
  for (std::size_t q = 0; q < colours; ++q) sequence[q] = static_cast<std::uint32_t>(q);
  if (params.shuffle) { // within each group: its colours stay its own
    std::uint64_t s = params.seed ^ (step * 0xd1b54a32d192ed03ULL);
    for (std::size_t g = 0; g < ngroups; ++g) {
      const std::size_t begin = group_begin(g);
      for (std::size_t q = group_end(g); q-- > begin + 1;) // q from the group's last colour down to begin + 1
        std::swap(sequence[q], sequence[begin + splitmix(s) % (q - begin + 1)]);
    }
  }
  // |dP| and |P| of each contact, recorded in the sweeps that end with a check
  std::vector<double>& change = scratch.change;
  change.resize(2 * nc);
  const int check = std::max(1, params.check_every);
  const int cap = std::max(1, params.max_sweeps);
  st.residual = std::numeric_limits<double>::infinity();
  bool done = false;
  CycleDetector detector;
  const auto checks = [&](int sweep) { return sweep % check == 0 || sweep == cap; };
  // the focused sweeps' state: colour q's focused contacts are the first of its own, up to
  // contacts[focused_end[q] - 1]
  const bool focus = params.focus > 0.0f;
  bool focusing = false, start_focus = false;
  double focus_threshold = 0.0;
  std::vector<std::uint32_t>& focused_end = scratch.focused_end;
  // the focus's arrays, formed at the solve's first focus (a solve that converges at its
  // first check needs none); room with headroom, and for the most colours there can be: no
  // allocation when the contacts grow by a few or the colours by one from step to step
  bool focus_arrays = false;
  const auto form_focus_arrays = [&]() {
    if (scratch.marked.capacity() < bodies.size())
      scratch.marked.reserve(bodies.size() + bodies.size() / 2 + 16);
    focused_end.reserve((max_strips + 1) * 64);
    scratch.marked.resize(bodies.size());
    focused_end.resize(colours);
    focus_arrays = true;
  };
  // the sweeps' copy of the contacts, one array a field (contact/colour_sweep.hpp); the
  // focus reorders its entries, not the contacts
  ContactLanes& lanes = scratch.lanes;
  lanes.gather(contacts);
  // the grains of entry m (a wall's contact: its grain twice)
  const auto grain_i = [&](std::size_t m) { return lanes.i[m]; };
  const auto grain_j = [&](std::size_t m) { return lanes.on_wall[m] ? lanes.i[m] : lanes.j[m]; };
  // entries [first, last) of one colour: disjoint grains, so any split over threads gives
  // the same bits, and so does any kernel (contact/colour_sweep.hpp)
  const SweepKernel kernel = best_sweep_kernel();
  const auto relax_span = [&](std::ptrdiff_t first, std::ptrdiff_t last, bool record) {
    relax_colour(bodies, lanes, first, last, law.mu, params.relax, st.latched,
                 record ? change.data() : nullptr, kernel);
  };
  // the q-th colour of the sequence: its contacts, in a focused sweep its focused ones
  const auto range = [&](std::size_t q, bool record) {
    const std::uint32_t colour = sequence[q];
    return std::pair{
        static_cast<std::ptrdiff_t>(colour_start[colour]),
        static_cast<std::ptrdiff_t>(focusing && !record ? focused_end[colour] : colour_start[colour + 1])};
  };
  // The focus, group by group (a strip's contacts touch its grains only, so the strips'
  // groups run at once): the grains of the contacts that changed most are marked, then
  // each colour's entries beside a marked grain are moved to its front. The contacts of a
  // colour touch disjoint grains, so their order within it changes no bit of a sweep; the
  // move swaps only the entries that enter or leave the focus.
  const auto mark_group = [&](std::size_t g) {
    auto& marked = scratch.marked;
    const std::size_t first = colour_start[group_begin(g)], last = colour_start[group_end(g)];
    for (std::size_t m = first; m < last; ++m)
      if (change[2 * m] > focus_threshold) marked[grain_i(m)] = 1, marked[grain_j(m)] = 1;
  };
  const auto is_focused = [&](std::size_t m) {
    return (scratch.marked[grain_i(m)] | scratch.marked[grain_j(m)]) != 0;
  };
  std::array<std::size_t, max_strips + 2> focused_count{};
  const auto count_group = [&](std::size_t g) {
    std::size_t n = 0;
    for (std::size_t m = colour_start[group_begin(g)]; m < colour_start[group_end(g)]; ++m)
      n += is_focused(m);
    focused_count[g] = n;
  };
  // Once formed, the focus holds up to the next check if it takes at most half of the
  // contacts: a focused sweep streams its contacts with gaps (8.2 against 6.7 ns a contact
  // at the W = 90 d opening, one thread) and the check that follows finds the others out of
  // cache, so that beyond about 60 % the focus saves nothing (docs/contact.md). A focus
  // that does not hold moves no contact.
  const auto hold_focus = [&]() {
    std::size_t n = 0;
    for (std::size_t g = 0; g < ngroups; ++g) n += focused_count[g];
    focusing = 2 * n <= nc;
  };
  const auto focus_group = [&](std::size_t g) {
    for (std::size_t q = group_begin(g); q < group_end(g); ++q) {
      std::size_t a = colour_start[q], b = colour_start[q + 1];
      for (;;) { // Hoare's partition: [colour_start[q], a) focused, [b, end) not
        while (a < b && is_focused(a)) ++a;
        while (a < b && !is_focused(b - 1)) --b;
        if (a >= b) break;
        lanes.swap_entries(a, b - 1);
        ++a, --b;
      }
      focused_end[q] = static_cast<std::uint32_t>(a);
    }
  };
  // after each sweep, on one thread: the check, and whether a focus is formed
  const auto checked = [&](int sweep) {
    st.sweeps = sweep;
    start_focus = false;
    if (checks(sweep)) {
      double sum_dp = 0.0, sum_p = 0.0;
      for (std::size_t m = 0; m < nc; ++m) sum_dp += change[2 * m], sum_p += change[2 * m + 1];
      st.residual = residual(sum_dp, sum_p);
      if (st.residual <= params.tol) return true;
      if (params.latch_cycles && !st.latched && detector.cycles(st.residual)) st.latched = true;
      if (sweep >= cap) return st.cap_hit = true;
      start_focus = focus && !checks(sweep + 1);
      focus_threshold = static_cast<double>(params.focus) * sum_dp / static_cast<double>(nc);
      if (start_focus && !focus_arrays) form_focus_arrays();
      if (start_focus) std::fill(scratch.marked.begin(), scratch.marked.end(), std::uint8_t{0});
    }
    return false;
  };
  // a group's colours one after another, on the calling thread
  const auto sweep_group = [&](std::size_t g, bool record) {
    for (std::size_t q = group_begin(g); q < group_end(g); ++q) {
      const auto [first, last] = range(q, record);
      relax_span(first, last, record);
    }
  };
  if (!parallel) {
    // no OpenMP construct at all: a team of one still pays for each worksharing loop and
    // barrier, once per colour and sweep
    for (int sweep = 1; !done; ++sweep) {
      const bool record = checks(sweep);
      for (std::size_t g = 0; g < ngroups; ++g) sweep_group(g, record);
      done = checked(sweep);
      if (start_focus) {
        for (std::size_t g = 0; g < ngroups; ++g) mark_group(g);
        for (std::size_t g = 0; g < ngroups; ++g) count_group(g);
        hold_focus();
        if (focusing)
          for (std::size_t g = 0; g < ngroups; ++g) focus_group(g);
      }
    }
  } else if (!groups.empty()) {
    // the strips at once (their contacts touch disjoint grains: any thread takes any strip
    // for the same bits), then the interface; two barriers a sweep, four or five more
    // where a focus is formed
    const auto strips = static_cast<std::ptrdiff_t>(ngroups - 1);
#pragma omp parallel
    {
      for (int sweep = 1; !done; ++sweep) {
        const bool record = checks(sweep);
#pragma omp for schedule(static)
        for (std::ptrdiff_t g = 0; g < strips; ++g) sweep_group(static_cast<std::size_t>(g), record);
#pragma omp single
        {
          sweep_group(ngroups - 1, record);
          done = checked(sweep); // the single's barrier: every thread sees `done`
        }
        if (start_focus) { // every thread sees the single's flags
#pragma omp for schedule(static)
          for (std::ptrdiff_t g = 0; g < strips; ++g) mark_group(static_cast<std::size_t>(g));
#pragma omp single
          mark_group(ngroups - 1); // the interface's grains are the strips' as well
#pragma omp for schedule(static)
          for (std::ptrdiff_t g = 0; g <= strips; ++g) count_group(static_cast<std::size_t>(g));
#pragma omp single
          hold_focus();
          if (focusing) {
#pragma omp for schedule(static)
            for (std::ptrdiff_t g = 0; g <= strips; ++g) focus_group(static_cast<std::size_t>(g));
          }
        }
      }
    }
  } else {
#pragma omp parallel
    {
      for (int sweep = 1; !done; ++sweep) {
        const bool record = checks(sweep);
        for (std::size_t q = 0; q < colours; ++q) {
          const auto [first, last] = range(q, record);
          // in pieces of a vector kernel's width, whole ones but for the colour's last
          const std::ptrdiff_t pieces = (last - first + 3) / 4;
#pragma omp for schedule(static)
          for (std::ptrdiff_t k = 0; k < pieces; ++k)
            relax_span(first + 4 * k, std::min(last, first + 4 * k + 4), record);
        }
#pragma omp single
        {
          done = checked(sweep); // the single's barrier: every thread sees `done`
          if (start_focus) {
            mark_group(0), count_group(0), hold_focus();
            if (focusing) focus_group(0);
          }
        }
      }
    }
  }
  lanes.scatter_impulses(contacts);
  count_active(st, contacts);
  return st;
}

} // namespace granular::contact
