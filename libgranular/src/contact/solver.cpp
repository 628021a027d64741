// NLGS for the Moreau-Jean one-step problem: see contact/solver.hpp for the law.
#include "granular/contact/solver.hpp"

#include <algorithm>
#include <cmath>

namespace granular::contact {
namespace {

/// The impulse of contact c applied to its bodies: v += M^-1 H^T dP.
inline void apply(SolverBody& bi, SolverBody& bj, const Contact& c, double dpn, double dpt) {
  const double tx = -c.ny, ty = c.nx;
  const double px = dpn * c.nx + dpt * tx, py = dpn * c.ny + dpt * ty;
  bi.vx -= px * bi.inv_m;
  bi.vy -= py * bi.inv_m;
  bi.omega -= bi.r * dpt * bi.inv_I;
  bj.vx += px * bj.inv_m;
  bj.vy += py * bj.inv_m;
  bj.omega -= bj.r * dpt * bj.inv_I;
}

/// splitmix64: a small, well-mixed generator; the shuffle depends only on (seed, step).
inline std::uint64_t splitmix(std::uint64_t& s) {
  std::uint64_t z = (s += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

/// One local update of contact c; returns |dP_n| + |dP_t| and adds |P| to `sum_p`.
inline double relax_contact(std::vector<SolverBody>& bodies, Contact& c, const StepLaw& law, double relax,
                            double& sum_p) {
  SolverBody& bi = bodies[c.i];
  SolverBody& bj = bodies[c.j];
  const double tx = -c.ny, ty = c.nx;
  const double dvx = bj.vx - bi.vx, dvy = bj.vy - bi.vy;
  const double un = dvx * c.nx + dvy * c.ny;
  const double ut = dvx * tx + dvy * ty - (bi.r * bi.omega + bj.r * bj.omega);
  // local velocities without this contact's own impulse (W is diagonal for disks)
  const double bn = un - c.wn * c.pn;
  const double bt = ut - c.wt * c.pt;
  const double e_now = c.en;
  const double g_hat = c.gap + law.h * (1.0 - law.theta) * c.un0 + law.h * (1.0 - law.theta * e_now) * bn;
  double pn = 0.0, pt = 0.0;
  if (g_hat <= 0.0) {
    pn = std::max(0.0, (c.target - bn) * c.wn_inv);
    const double bound = law.mu * pn;
    pt = std::clamp(-bt * c.wt_inv, -bound, bound); // stick trial projected on Coulomb's segment
  }
  const double dpn = relax * (pn - c.pn), dpt = relax * (pt - c.pt);
  c.pn += dpn;
  c.pt += dpt;
  apply(bi, bj, c, dpn, dpt);
  sum_p += std::abs(c.pn) + std::abs(c.pt);
  return std::abs(dpn) + std::abs(dpt);
}

} // namespace

ContactStats solve_nlgs(std::vector<SolverBody>& bodies, std::vector<Contact>& contacts, const StepLaw& law,
                        const SolverParams& params, std::uint64_t step, std::vector<std::uint32_t>& order) {
  ContactStats st;
  st.contacts = contacts.size();
  const std::size_t nc = contacts.size();
  // warm start: the velocities must carry the impulses the contacts enter with
  for (const Contact& c : contacts)
    if (c.pn != 0.0 || c.pt != 0.0) apply(bodies[c.i], bodies[c.j], c, c.pn, c.pt);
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
  for (int sweep = 1;; ++sweep) {
    double sum_dp = 0.0, sum_p = 0.0;
    if (params.shuffle)
      for (std::size_t k = 0; k < nc; ++k)
        sum_dp += relax_contact(bodies, contacts[order[k]], law, params.relax, sum_p);
    else
      for (std::size_t k = 0; k < nc; ++k)
        sum_dp += relax_contact(bodies, contacts[k], law, params.relax, sum_p);
    st.sweeps = sweep;
    if (sweep % check == 0 || sweep == cap) {
      // no impulse at all and no change: every contact is passive, which is a solution
      st.residual = sum_p > 0.0 ? sum_dp / sum_p : (sum_dp > 0.0 ? 1.0 : 0.0);
      if (st.residual <= params.tol) break;
      if (sweep >= cap) {
        st.cap_hit = true;
        break;
      }
    }
  }
  for (const Contact& c : contacts) st.active += c.pn > 0.0 ? 1 : 0;
  return st;
}

} // namespace granular::contact
