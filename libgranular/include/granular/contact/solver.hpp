// The one-step nonsmooth contact problem of Moreau-Jean Contact Dynamics, solved by
// nonlinear Gauss-Seidel over the contacts (Jean 1999; Moreau 1999; Radjai & Richefeu 2009).
//
// Contact alpha joins body i to body j (a wall is a body j with zero inverse mass and radius,
// moving at its prescribed velocity).
// With n the unit normal from i to j and t = (-n_y, n_x), the local velocity of j relative to i
//   u_n = (v_j - v_i).n,   u_t = (v_j - v_i).t - (r_i omega_i + r_j omega_j),
// and a local impulse P = (P_n, P_t) changes the bodies by
//   dv_i = -(P_n n + P_t t)/m_i,  domega_i = -r_i P_t/I_i,
//   dv_j = +(P_n n + P_t t)/m_j,  domega_j = -r_j P_t/I_j.
// The Delassus block is diagonal for disks: W_nn = 1/m_i + 1/m_j, W_tt = W_nn + r_i^2/I_i + r_j^2/I_j.
//
// Per step, given v = v_free + M^-1 sum_alpha H_alpha^T P_alpha, each contact obeys
//   Signorini-Newton at velocity level: 0 <= P_n  _|_  u_n^{n+1} - target >= 0,
//   Coulomb with implicit sliding:      |P_t| <= mu P_n;  |P_t| < mu P_n => u_t^{n+1} = 0,
//                                       else P_t = -mu P_n sign(u_t^{n+1}),
// with the normal target velocity
//   target = -e u_n^n   at an impact: u_n^n < 0 and no impulse in the previous step (Newton
//                       on the pre-impact velocity),
//   target = 0          otherwise (a persisting contact, or one separating at the step's start).
// Why persisting contacts are plain velocity Signorini: in a pile at rest the round-off
// approach velocities of the force-carrying contacts must not bounce, or the sweep chases
// flip-flopping contacts (velocities alternating in sign, invisible in the theta = 1/2
// positions) and the forces on the walls stop balancing the weight.
// The price, in the energy identity of system.hpp: a contact separating at the step's start
// (u_n^n > 0) and pressed back within the step (a triple collision inside one step) ends at
// u_n^{n+1} = 0 and adds P_n u_n^n / 2 > 0 to the energy. Letting such contacts reverse to
// the velocity that keeps their gap constant over the step, theta u^{n+1} + (1 - theta) u^n
// = 0 (zero work at theta = 1/2), was tried: applied to all separating contacts it sustains
// a growing flip-flop in a resting pile; restricted to contacts without a previous impulse
// it misses the gas's cases (the contact had just bounced). The module keeps this law and
// its tests bound the effect (docs/contact.md: the energy never rises but by this term).
// Tangential restitution is 0.
//
// Activation (the predicted gap). Positions follow the theta scheme,
// g^{n+1} = g^n + h ((1 - theta) u_n^n + theta u_n^{n+1}). A contact that stays passive this
// step and reacts in the next one with restitution would reach, at the end of the next step,
//   g_hat = g^n + h (1 - theta) u_n^n + h (1 - theta e') u_n,   e' = e at an impact, else 0,
// with u_n the current estimate of u_n^{n+1} (the caller forms the parts that do not change
// within the step, Contact::g_rest = g^n + h (1 - theta) u_n^n and Contact::g_slope =
// h (1 - theta e'), so that a sweep forms g_hat in one multiply-add: 5.5 % less time a sweep
// at W = 90 d, the same bits). The contact is active (the law above applies)
// iff g_hat <= 0, otherwise P = 0: it acts in the last step in which it can still prevent an
// overlap, so an impact leaves no interpenetration to first order in h (gravity's O(h^2 g)
// apart) and a residual gap below h |u_n^n|. There is no penalty and no position correction:
// an existing overlap is never pushed apart. A contact at rest under gravity becomes active
// once its gap is below about h^2 g (one step's approach), so resting contacts keep gaps of
// that size: a pile settled at one h and continued at a smaller one first drops by them
// (small impacts everywhere); settle at the h that will be used.
//
// NLGS (one contact at a time, Box2D-like flat arrays): with b = u - W P the local velocity
// without the contact's own impulse, P_n = max(0, (target - b_n)/W_nn) and
// P_t = clamp(-b_t/W_tt, -mu P_n, mu P_n); this projection is the exact single-contact
// solution because W_nt = 0 for disks. The body velocities are kept equal to
// v_free + M^-1 H^T P after every update, so each local velocity costs O(1). Convergence:
// the relative change of the impulses over a sweep, sum|dP| / sum|P| (both components),
// is checked every `check_every` sweeps against `tol`; `max_sweeps` caps the sweeps and the
// statistics say when the cap was hit. Warm start: the impulses the contacts enter with.
//
// Cycles (SolverParams::latch_cycles). The activation test makes the local law
// discontinuous, and a few contacts with small gaps can switch each other on and off for
// ever: the sweeps cycle (contact/cycles.hpp tells a cycle from a slow solve by its
// residuals). Once a cycle is found, the latch engages for the rest of the step: a contact
// that carries an impulse stays active whatever its predicted gap, and one without an
// impulse is still tested on g_hat. The cycling contacts then settle, and the solve goes on
// to `tol`. What it costs: a latched contact may end the step with its gap closing less
// than it could (at most its gap, below a few h |u_n|), never with an overlap. In the
// W = 30 d silo at dt = 4e-3 the latch engaged on 36 of 9725 steps, and all but one then
// converged; in the W = 90 d silo at dt = 2e-3 on 1387 of 129700, all converged, and the
// cap was then hit on 0.085 % of the steps instead of 1.12 % (docs/contact.md, "Steps that
// stall").
//
// Coloured sweeps (SolverParams::coloured). The contacts are coloured so that no two of one
// colour share a grain (walls, whose velocities the impulses do not change, do not count):
// greedy, in the contacts' order (space order after a rebuild), each contact taking the
// lowest colour its two grains do not have yet. A sweep visits the colours one after
// another; the contacts of a colour touch disjoint grains, so updating them in any order,
// or at once on several threads, gives the same bits. This is a true Gauss-Seidel sweep,
// in another order than the sequential one (each colour sees the updates of the colours
// before it), not a Jacobi iteration. The sums of the convergence check are formed in the
// coloured order by one thread, so the result does not depend on the number of threads.
// Threads join (one parallel region per solve, a barrier per colour) when the contacts
// number at least the caller's parallel threshold.
//
// Strips (SolverParams::strips = S >= 2). At each rebuild the grains are cut into S
// vertical strips of whole cell columns and sorted strip by strip (contact/detection.hpp);
// at each colouring the contacts whose grains lie in one strip (a wall
// counting as its grain's) form that strip's group, the others (a grain in each of two
// strips) the interface's group, and each group is coloured on its own. A sweep takes the
// strips' groups first, colour by colour within each, then the interface's. The strips'
// contacts touch disjoint grains, so the strips are swept at once, each by one thread,
// with no barrier between their colours: two barriers a sweep instead of one a colour,
// and each thread keeps to its own grains in cache. Any assignment of strips to threads
// gives the same bits, and so does one thread; S, not the thread count, sets the order.
// At W = 90 d on two threads the discharge's first time unit takes 20 % less time in 2
// strips than with the plain coloured sweep (bench_contact, docs/contact.md).
//
// Focused sweeps (SolverParams::focus = a > 0, coloured). A check's sweep goes over every
// contact; the sweeps between two checks go only over the contacts near those that
// changed most in it: every contact with a grain of a contact whose |dP| exceeded a times
// the check's mean |dP|. In a flowing silo the change left after the first sweeps lies on
// few contacts (half of it on 0.3 to 4 % of them, nine tenths on 2 to 12 %, docs/contact.md)
// while the rest of the pile is already at its fixed point. At each check the focused
// contacts' entries in the sweeps' arrays (ContactLanes) are moved to the front of their
// colour (the contacts of a colour touch disjoint grains, so their order within it changes
// no bit of a sweep), and the sweeps up to the next check stream through those fronts. A focus that takes more than half of
// the contacts is not held: the sweeps up to the next check go over all (beyond about
// 60 % a focused sweep saves nothing, its contacts streamed with gaps and the next check
// finding the others out of cache). Convergence is still judged on a full sweep, by the
// same sum|dP| / sum|P| <= tol: a focused solve stops only where a full sweep meets the
// tolerance, so the focus changes how the solve gets there, not what it accepts. The
// focus depends on the recorded changes only, so the bits are the same on any number of
// threads. `ContactStats::sweeps` counts the focused sweeps as sweeps.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

namespace granular::contact {

/// Marks a grain-grain contact in `Contact::wall`.
inline constexpr std::uint32_t no_wall = std::numeric_limits<std::uint32_t>::max();

/// One candidate contact: two bodies, its frozen geometry for the step, its impulse.
struct Contact {
  std::uint32_t i, j;     ///< body indices (for a wall, j = number of disks + wall index)
  std::uint32_t wall;     ///< wall index, or no_wall for two grains
  std::uint64_t key;      ///< stable key from the grains' ids (warm start across rebuilds)
  double nx, ny;          ///< unit normal from i to j
  double gap;             ///< gap at the start of the step
  double un0, ut0;        ///< local velocities at the start of the step (u^n)
  double wn, wt;          ///< Delassus diagonal W_nn, W_tt
  double wn_inv, wt_inv;  ///< 1/W_nn, 1/W_tt
  double en;              ///< Newton's e this step: e at an impact, else 0
  double target;          ///< the normal velocity the law aims at (see above)
  double g_rest, g_slope; ///< g_hat = g_rest + g_slope b_n (see above), formed once a step
  double pn, pt;          ///< impulses of the last solve (force = P / h)
  bool is_wall() const { return wall != no_wall; }
};

/// A body as the solver sees it: its velocity (updated in place) and constants.
struct SolverBody {
  double vx, vy, omega; ///< velocity: v_free + M^-1 H^T P
  double inv_m, inv_I;  ///< 1/m, 1/I (0 for a wall)
  double r;             ///< radius (0 for a wall)
};

/// The most strips (SolverParams::strips).
inline constexpr std::size_t max_strips = 8;

/// Parameters of the NLGS solve.
struct SolverParams {
  double tol = 1e-4;     ///< converged when sum|dP| / sum|P| over a sweep <= tol
  int check_every = 10;  ///< sweeps between convergence checks
  int max_sweeps = 1000; ///< cap (the statistics record when it is hit)
  double relax = 1.0;    ///< relaxation of each local update, in (0, 2)
  bool shuffle = false;  ///< sweep in a random order drawn anew each step (coloured: of the colours)
  bool coloured = false; ///< coloured sweeps (above), parallel over each colour's contacts
  /// coloured: between two checks, sweep only the contacts beside those whose change at
  /// the check exceeded this many times its mean (focused sweeps, above); 0: every sweep
  /// over all. (A float in the padding after `coloured`: the states written before it had
  /// none, System::load sets it to 0 for them.)
  float focus = 0.0f;
  std::uint64_t seed = 12345; ///< seed of the shuffle (with the step number: deterministic)
  bool latch_cycles = true;   ///< on a cycle of the sweeps, keep contacts with P_n > 0 active (above)
  int strips =
      0; ///< coloured: the grains in this many vertical strips, at most max_strips (above; 0, 1: none)
};

/// Per-step statistics, returned to the caller (the module never prints).
struct ContactStats {
  int sweeps = 0;                    ///< NLGS sweeps done
  double residual = 0.0;             ///< sum|dP| / sum|P| at the last check
  bool cap_hit = false;              ///< true when max_sweeps ran out before tol
  bool latched = false;              ///< true when a cycle was found and the latch engaged
  double max_interpenetration = 0.0; ///< max overlap -g^{n+1} after the step (length)
  std::size_t contacts = 0;          ///< candidate contacts
  std::size_t active = 0;            ///< contacts with P_n > 0
  bool rebuilt = false;              ///< whether detection rebuilt the candidate list
};

/// The contact law's data for one step.
struct StepLaw {
  double h;     ///< time step
  double theta; ///< theta of the position update
  double mu;    ///< Coulomb friction coefficient
  double e;     ///< Newton's normal restitution
};

/// The colours of a contact list: contacts of colour k are order[start[k]] ..
/// order[start[k + 1] - 1], in increasing index; no two of them share a grain.
struct Colouring {
  std::vector<std::uint32_t> order;
  std::vector<std::uint32_t> start;
  /// with strips: the colours of group g are start[groups[g]] .. start[groups[g + 1]] - 1,
  /// the strips' groups 0 .. strips - 1 first, the interface's last; empty without
  std::vector<std::uint32_t> groups;
  std::size_t colours() const { return start.empty() ? 0 : start.size() - 1; }
  /// colour `contacts` (bodies 0 .. grains - 1 are the grains, the rest walls); the
  /// vectors' capacity is reused. Throws std::length_error if a contact would need more
  /// than 64 colours (a grain with 64 or more candidate contacts).
  void build(const std::vector<Contact>& contacts, std::size_t grains);
  /// The same in groups (SolverParams::strips): the contacts whose grains both lie in strip
  /// s (`strip_of[grain]`, a wall counting as its grain's strip) form group s, the others
  /// the interface group; each group is coloured on its own, so that the strips' contacts
  /// touch disjoint grains.
  void build(const std::vector<Contact>& contacts, std::size_t grains,
             const std::vector<std::uint8_t>& strip_of, int strips);

private:
  std::vector<std::uint64_t> taken_;     ///< per grain, the colours its contacts have
  std::vector<std::uint32_t> grouped_;   ///< scratch of the grouping
  std::vector<std::uint32_t> colour_of_; ///< scratch: each contact's colour
};

/// The scratch arrays of the coloured solve (capacities reused: no allocation once grown).
/// The fields of the contacts that a coloured sweep reads and writes, one array each (the
/// vector kernels load four contacts' field at once, contact/colour_sweep.hpp), entry m for
/// the solve's m-th contact: `origin[m]` is its index in the list it was gathered from.
/// The arrays keep their capacity (room with headroom: no allocation once grown).
struct ContactLanes {
  std::vector<double> nx, ny, wn, wt, wn_inv, wt_inv, target, g_rest, g_slope, pn, pt;
  std::vector<std::uint32_t> i, j, origin;
  std::vector<std::uint8_t> on_wall;

  std::size_t size() const { return pn.size(); }
  /// entry m from contacts[m]
  void gather(const std::vector<Contact>& contacts);
  /// exchange entries a and b
  void swap_entries(std::size_t a, std::size_t b);
  /// the impulses back: contacts[origin[m]] gets entry m's
  void scatter_impulses(std::vector<Contact>& contacts) const;
};

struct SweepScratch {
  std::vector<double> change;             ///< per entry at a check: |dP|, |P|
  ContactLanes lanes;                     ///< the contacts as the sweeps read them
  std::vector<std::uint8_t> marked;       ///< per body: a grain of a contact that changed most
  std::vector<std::uint32_t> focused_end; ///< per colour: the end of its focused entries
};

/// Solve the step's contact problem by NLGS. `bodies` hold v_free on entry (the walls after
/// the disks) and v^{n+1} on return; contacts enter with their warm-start impulses and leave with
/// the solution. `order` is scratch (its capacity is reused: no allocation once grown).
ContactStats solve_nlgs(std::vector<SolverBody>& bodies, std::vector<Contact>& contacts, const StepLaw& law,
                        const SolverParams& params, std::uint64_t step, std::vector<std::uint32_t>& order);

/// The same with coloured sweeps. `contacts` are grouped by colour: colour k is
/// contacts[colour_start[k]] .. contacts[colour_start[k + 1] - 1] (a list put in the order of
/// its Colouring::build); `groups` are the Colouring's (empty: no strips); `scratch` holds
/// the work arrays; threads join when `parallel`. The contacts keep their order.
ContactStats solve_nlgs_coloured(std::vector<SolverBody>& bodies, std::vector<Contact>& contacts,
                                 const StepLaw& law, const SolverParams& params, std::uint64_t step,
                                 const std::vector<std::uint32_t>& colour_start,
                                 const std::vector<std::uint32_t>& groups, SweepScratch& scratch,
                                 bool parallel);

} // namespace granular::contact
