// The vector form of one colour's NLGS updates (contact/colour_sweep.hpp), four contacts at
// a time, for the target QF_VECTOR_TARGET in namespace QF_VECTOR_NAMESPACE: colour_sweep.cpp
// includes this file once for each instruction set it dispatches to (AVX2; AVX-512VL, whose
// 32 vector registers hold the kernel's lanes without spilling: 4.6 against 4.9 s for the
// W = 30 d silo's first 3 time units). No include guard, on purpose.
//
// Each lane computes detail::relax_contact's operations in its order; the file is compiled
// with -ffp-contract=off, so that no multiply-add is fused and the bits are the scalar ones.

#define QF_VECTOR __attribute__((target(QF_VECTOR_TARGET)))

namespace QF_VECTOR_NAMESPACE {

/// Four rows of four doubles, transposed: out[k] holds element k of each row.
QF_VECTOR inline void transpose(__m256d r0, __m256d r1, __m256d r2, __m256d r3, __m256d out[4]) {
  const __m256d t0 = _mm256_unpacklo_pd(r0, r1), t1 = _mm256_unpackhi_pd(r0, r1);
  const __m256d t2 = _mm256_unpacklo_pd(r2, r3), t3 = _mm256_unpackhi_pd(r2, r3);
  out[0] = _mm256_permute2f128_pd(t0, t2, 0x20);
  out[1] = _mm256_permute2f128_pd(t1, t3, 0x20);
  out[2] = _mm256_permute2f128_pd(t0, t2, 0x31);
  out[3] = _mm256_permute2f128_pd(t1, t3, 0x31);
}

/// Two doubles from each of four addresses: out[0] the first of each, out[1] the second.
QF_VECTOR inline void gather_pairs(const double* a0, const double* a1, const double* a2, const double* a3,
                                   __m256d out[2]) {
  const __m256d u01 = _mm256_insertf128_pd(_mm256_castpd128_pd256(_mm_loadu_pd(a0)), _mm_loadu_pd(a1), 1);
  const __m256d u23 = _mm256_insertf128_pd(_mm256_castpd128_pd256(_mm_loadu_pd(a2)), _mm_loadu_pd(a3), 1);
  // u01 = (x0, y0, x1, y1), u23 = (x2, y2, x3, y3)
  out[0] = _mm256_permute4x64_pd(_mm256_unpacklo_pd(u01, u23), 0xd8);
  out[1] = _mm256_permute4x64_pd(_mm256_unpackhi_pd(u01, u23), 0xd8);
}

/// The inverse of gather_pairs: lane k of x and y to a_k[0] and a_k[1].
QF_VECTOR inline void scatter_pairs(__m256d x, __m256d y, double* a0, double* a1, double* a2, double* a3) {
  const __m256d lo = _mm256_unpacklo_pd(x, y), hi = _mm256_unpackhi_pd(x, y); // (x0 y0 x2 y2), (x1 y1 x3 y3)
  _mm_storeu_pd(a0, _mm256_castpd256_pd128(lo));
  _mm_storeu_pd(a1, _mm256_castpd256_pd128(hi));
  _mm_storeu_pd(a2, _mm256_extractf128_pd(lo, 1));
  _mm_storeu_pd(a3, _mm256_extractf128_pd(hi, 1));
}

/// Four lanes of doubles, as the vector operators take them (the intrinsics' type carries an
/// attribute that a template argument would drop)
typedef double f64x4 __attribute__((vector_size(32)));

/// |x| as std::abs: the sign bit cleared
QF_VECTOR inline f64x4 abs(f64x4 x) { return _mm256_andnot_pd(_mm256_set1_pd(-0.0), x); }

/// Four contacts (a block): where their bodies are.
struct Block {
  SolverBody* bi[4];
  SolverBody* bj[4];
  bool grain_j[4];
};

/// The fields one update reads, lane k for the k-th contact (V: the lanes' vector type).
template <class V> struct Lanes {
  V nx, ny, wn, wt, wn_inv, wt_inv, target, g_rest, g_slope, pn, pt;
  V vxi, vyi, omegai, inv_mi, inv_Ii, ri, vxj, vyj, omegaj, inv_mj, inv_Ij, rj;
  V dp, p; // |dP| and |P| after the update
};

/// Entries m .. m + 3 and their bodies, in lanes.
QF_VECTOR inline void load(std::vector<SolverBody>& bodies, const ContactLanes& c, std::size_t m, Block& b,
                           Lanes<f64x4>& l) {
  for (std::size_t k = 0; k < 4; ++k) {
    b.bi[k] = &bodies[c.i[m + k]];
    b.bj[k] = &bodies[c.j[m + k]];
    b.grain_j[k] = c.on_wall[m + k] == 0;
  }
  l.nx = _mm256_loadu_pd(&c.nx[m]), l.ny = _mm256_loadu_pd(&c.ny[m]);
  l.wn = _mm256_loadu_pd(&c.wn[m]), l.wt = _mm256_loadu_pd(&c.wt[m]);
  l.wn_inv = _mm256_loadu_pd(&c.wn_inv[m]), l.wt_inv = _mm256_loadu_pd(&c.wt_inv[m]);
  l.target = _mm256_loadu_pd(&c.target[m]), l.g_rest = _mm256_loadu_pd(&c.g_rest[m]);
  l.g_slope = _mm256_loadu_pd(&c.g_slope[m]);
  l.pn = _mm256_loadu_pd(&c.pn[m]), l.pt = _mm256_loadu_pd(&c.pt[m]);
  __m256d row[4], pair[2];
  transpose(_mm256_loadu_pd(&b.bi[0]->vx), _mm256_loadu_pd(&b.bi[1]->vx), _mm256_loadu_pd(&b.bi[2]->vx),
            _mm256_loadu_pd(&b.bi[3]->vx), row);
  l.vxi = row[0], l.vyi = row[1], l.omegai = row[2], l.inv_mi = row[3];
  gather_pairs(&b.bi[0]->inv_I, &b.bi[1]->inv_I, &b.bi[2]->inv_I, &b.bi[3]->inv_I, pair);
  l.inv_Ii = pair[0], l.ri = pair[1];
  transpose(_mm256_loadu_pd(&b.bj[0]->vx), _mm256_loadu_pd(&b.bj[1]->vx), _mm256_loadu_pd(&b.bj[2]->vx),
            _mm256_loadu_pd(&b.bj[3]->vx), row);
  l.vxj = row[0], l.vyj = row[1], l.omegaj = row[2], l.inv_mj = row[3];
  gather_pairs(&b.bj[0]->inv_I, &b.bj[1]->inv_I, &b.bj[2]->inv_I, &b.bj[3]->inv_I, pair);
  l.inv_Ij = pair[0], l.rj = pair[1];
}

/// The updated impulses, velocities and (with `change`) |dP|, |P| of the block at m back in
/// place; a wall's velocity is not stored.
QF_VECTOR inline void store(ContactLanes& c, std::size_t m, const Block& b, const Lanes<f64x4>& l,
                            double* change) {
  _mm256_storeu_pd(&c.pn[m], l.pn);
  _mm256_storeu_pd(&c.pt[m], l.pt);
  if (change)
    scatter_pairs(l.dp, l.p, change + 2 * m, change + 2 * m + 2, change + 2 * m + 4, change + 2 * m + 6);
  scatter_pairs(l.vxi, l.vyi, &b.bi[0]->vx, &b.bi[1]->vx, &b.bi[2]->vx, &b.bi[3]->vx);
  alignas(32) double omega[4];
  _mm256_store_pd(omega, l.omegai);
  for (int k = 0; k < 4; ++k) b.bi[k]->omega = omega[k];
  if (b.grain_j[0] && b.grain_j[1] && b.grain_j[2] && b.grain_j[3]) {
    scatter_pairs(l.vxj, l.vyj, &b.bj[0]->vx, &b.bj[1]->vx, &b.bj[2]->vx, &b.bj[3]->vx);
    _mm256_store_pd(omega, l.omegaj);
    for (int k = 0; k < 4; ++k) b.bj[k]->omega = omega[k];
  } else {
    alignas(32) double vx[4], vy[4];
    _mm256_store_pd(vx, l.vxj);
    _mm256_store_pd(vy, l.vyj);
    _mm256_store_pd(omega, l.omegaj);
    for (int k = 0; k < 4; ++k)
      if (b.grain_j[k]) b.bj[k]->vx = vx[k], b.bj[k]->vy = vy[k], b.bj[k]->omega = omega[k];
  }
}

/// detail::relax_contact's operations, in its order, on every lane (GCC's and Clang's
/// vector operators: -x flips the sign bit, a comparison gives a lane mask, m ? a : b
/// selects). libstdc++'s std::max(0, x) is 0 < x ? x : 0, and std::clamp(v, lo, hi) is
/// min(max(v, lo), hi): t = v < lo ? lo : v, then hi < t ? hi : t. A passive contact's
/// impulse is formed and then replaced by zero.
template <class V> QF_VECTOR inline void update(Lanes<V>& l, double mu, double relax, bool latched) {
  const V zero{};
  const V tx = -l.ny, ty = l.nx;
  const V dvx = l.vxj - l.vxi, dvy = l.vyj - l.vyi;
  const V un = dvx * l.nx + dvy * l.ny;
  const V ut = dvx * tx + dvy * ty - (l.ri * l.omegai + l.rj * l.omegaj);
  const V bn = un - l.wn * l.pn;
  const V bt = ut - l.wt * l.pt;
  const V g_hat = l.g_rest + l.g_slope * bn;
  const auto active = latched ? (g_hat <= zero) | (l.pn > zero) : (g_hat <= zero);
  const V pn_trial = (l.target - bn) * l.wn_inv;
  V pn = zero < pn_trial ? pn_trial : zero;
  const V bound = mu * pn, low = -bound;
  const V pt_trial = -bt * l.wt_inv;
  V pt = pt_trial < low ? low : pt_trial;
  pt = bound < pt ? bound : pt;
  pn = active ? pn : zero;
  pt = active ? pt : zero;
  const V dpn = relax * (pn - l.pn), dpt = relax * (pt - l.pt);
  l.pn = l.pn + dpn;
  l.pt = l.pt + dpt;
  // detail::apply's
  const V px = dpn * l.nx + dpt * tx, py = dpn * l.ny + dpt * ty;
  l.vxi = l.vxi - px * l.inv_mi;
  l.vyi = l.vyi - py * l.inv_mi;
  l.omegai = l.omegai - l.ri * dpt * l.inv_Ii;
  l.vxj = l.vxj + px * l.inv_mj;
  l.vyj = l.vyj + py * l.inv_mj;
  l.omegaj = l.omegaj - l.rj * dpt * l.inv_Ij;
  l.dp = abs(dpn) + abs(dpt);
  l.p = abs(l.pn) + abs(l.pt);
}

QF_VECTOR void relax(std::vector<SolverBody>& bodies, ContactLanes& lanes, std::ptrdiff_t first,
                     std::ptrdiff_t last, double mu, double relax, bool latched, double* change) {
  std::ptrdiff_t m = first;
  for (; m + 4 <= last; m += 4) {
    Block b;
    Lanes<f64x4> l;
    load(bodies, lanes, static_cast<std::size_t>(m), b, l);
    update(l, mu, relax, latched);
    store(lanes, static_cast<std::size_t>(m), b, l, change);
  }
  relax_scalar(bodies, lanes, m, last, mu, relax, latched, change);
}

} // namespace QF_VECTOR_NAMESPACE

#undef QF_VECTOR
