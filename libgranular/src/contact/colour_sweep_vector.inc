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

/// The bodies' velocities and constants, lane k for the k-th contact.
struct BodyLanes {
  __m256d vx, vy, omega, inv_m, inv_I, r;
};

QF_VECTOR inline BodyLanes load_bodies(SolverBody* const b[4]) {
  BodyLanes l;
  __m256d row[4];
  transpose(_mm256_loadu_pd(&b[0]->vx), _mm256_loadu_pd(&b[1]->vx), _mm256_loadu_pd(&b[2]->vx),
            _mm256_loadu_pd(&b[3]->vx), row);
  l.vx = row[0], l.vy = row[1], l.omega = row[2], l.inv_m = row[3];
  __m256d pair[2];
  gather_pairs(&b[0]->inv_I, &b[1]->inv_I, &b[2]->inv_I, &b[3]->inv_I, pair);
  l.inv_I = pair[0], l.r = pair[1];
  return l;
}

/// Stores lane k's velocity into body b[k] where `store[k]`.
QF_VECTOR inline void store_bodies(const BodyLanes& l, SolverBody* const b[4], const bool store[4]) {
  alignas(32) double vx[4], vy[4], omega[4];
  _mm256_store_pd(vx, l.vx);
  _mm256_store_pd(vy, l.vy);
  _mm256_store_pd(omega, l.omega);
  for (int k = 0; k < 4; ++k)
    if (store[k]) b[k]->vx = vx[k], b[k]->vy = vy[k], b[k]->omega = omega[k];
}

QF_VECTOR inline void store_bodies(const BodyLanes& l, SolverBody* const b[4]) {
  scatter_pairs(l.vx, l.vy, &b[0]->vx, &b[1]->vx, &b[2]->vx, &b[3]->vx);
  alignas(32) double omega[4];
  _mm256_store_pd(omega, l.omega);
  for (int k = 0; k < 4; ++k) b[k]->omega = omega[k];
}

/// blend(a, b, mask): b where mask, else a
QF_VECTOR inline __m256d blend(__m256d a, __m256d b, __m256d mask) { return _mm256_blendv_pd(a, b, mask); }
/// -x and |x|, as the scalar negation and std::abs: the sign bit flipped, cleared
QF_VECTOR inline __m256d neg(__m256d x) { return _mm256_xor_pd(x, _mm256_set1_pd(-0.0)); }
QF_VECTOR inline __m256d abs(__m256d x) { return _mm256_andnot_pd(_mm256_set1_pd(-0.0), x); }

QF_VECTOR void relax(std::vector<SolverBody>& bodies, std::vector<Contact>& contacts, std::ptrdiff_t first,
                     std::ptrdiff_t last, double mu, double relax, bool latched, double* change) {
  const __m256d zero = _mm256_setzero_pd();
  const __m256d mu4 = _mm256_set1_pd(mu), relax4 = _mm256_set1_pd(relax);
  const __m256d latch = latched ? _mm256_castsi256_pd(_mm256_set1_epi64x(-1)) : zero;
  std::ptrdiff_t m = first;
  for (; m + 4 <= last; m += 4) {
    Contact* c[4];
    SolverBody* bi_at[4];
    SolverBody* bj_at[4];
    bool grain_j[4];
    for (int k = 0; k < 4; ++k) {
      c[k] = &contacts[static_cast<std::size_t>(m + k)];
      bi_at[k] = &bodies[c[k]->i];
      bj_at[k] = &bodies[c[k]->j];
      grain_j[k] = !c[k]->is_wall();
    }
    // the contacts' fields in lanes
    __m256d w[4], law[4], normal[2];
    transpose(_mm256_loadu_pd(&c[0]->wn), _mm256_loadu_pd(&c[1]->wn), _mm256_loadu_pd(&c[2]->wn),
              _mm256_loadu_pd(&c[3]->wn), w); // wn, wt, wn_inv, wt_inv
    transpose(_mm256_loadu_pd(&c[0]->target), _mm256_loadu_pd(&c[1]->target), _mm256_loadu_pd(&c[2]->target),
              _mm256_loadu_pd(&c[3]->target), law); // target, g_rest, g_slope, pn
    gather_pairs(&c[0]->nx, &c[1]->nx, &c[2]->nx, &c[3]->nx, normal);
    const __m256d pt_old = _mm256_set_pd(c[3]->pt, c[2]->pt, c[1]->pt, c[0]->pt);
    const __m256d nx = normal[0], ny = normal[1], wn = w[0], wt = w[1], wn_inv = w[2], wt_inv = w[3];
    const __m256d target = law[0], g_rest = law[1], g_slope = law[2], pn_old = law[3];
    BodyLanes bi = load_bodies(bi_at), bj = load_bodies(bj_at);

    // relax_contact's operations, in its order
    const __m256d tx = neg(ny), ty = nx;
    const __m256d dvx = _mm256_sub_pd(bj.vx, bi.vx), dvy = _mm256_sub_pd(bj.vy, bi.vy);
    const __m256d un = _mm256_add_pd(_mm256_mul_pd(dvx, nx), _mm256_mul_pd(dvy, ny));
    const __m256d spin = _mm256_add_pd(_mm256_mul_pd(bi.r, bi.omega), _mm256_mul_pd(bj.r, bj.omega));
    const __m256d ut = _mm256_sub_pd(_mm256_add_pd(_mm256_mul_pd(dvx, tx), _mm256_mul_pd(dvy, ty)), spin);
    const __m256d bn = _mm256_sub_pd(un, _mm256_mul_pd(wn, pn_old));
    const __m256d bt = _mm256_sub_pd(ut, _mm256_mul_pd(wt, pt_old));
    const __m256d g_hat = _mm256_add_pd(g_rest, _mm256_mul_pd(g_slope, bn));
    const __m256d active = _mm256_or_pd(_mm256_cmp_pd(g_hat, zero, _CMP_LE_OQ),
                                        _mm256_and_pd(latch, _mm256_cmp_pd(pn_old, zero, _CMP_GT_OQ)));
    // libstdc++'s std::max(0, x) is 0 < x ? x : 0, and std::clamp(v, lo, hi) is
    // min(max(v, lo), hi): t = v < lo ? lo : v, then hi < t ? hi : t
    const __m256d pn_trial = _mm256_mul_pd(_mm256_sub_pd(target, bn), wn_inv);
    __m256d pn = blend(zero, pn_trial, _mm256_cmp_pd(zero, pn_trial, _CMP_LT_OQ));
    const __m256d bound = _mm256_mul_pd(mu4, pn), low = neg(bound);
    const __m256d pt_trial = _mm256_mul_pd(neg(bt), wt_inv);
    __m256d pt = blend(pt_trial, low, _mm256_cmp_pd(pt_trial, low, _CMP_LT_OQ));
    pt = blend(pt, bound, _mm256_cmp_pd(bound, pt, _CMP_LT_OQ));
    pn = blend(zero, pn, active);
    pt = blend(zero, pt, active);
    const __m256d dpn = _mm256_mul_pd(relax4, _mm256_sub_pd(pn, pn_old));
    const __m256d dpt = _mm256_mul_pd(relax4, _mm256_sub_pd(pt, pt_old));
    const __m256d pn_new = _mm256_add_pd(pn_old, dpn), pt_new = _mm256_add_pd(pt_old, dpt);

    scatter_pairs(pn_new, pt_new, &c[0]->pn, &c[1]->pn, &c[2]->pn, &c[3]->pn);
    if (change) {
      const __m256d dp = _mm256_add_pd(abs(dpn), abs(dpt)), p = _mm256_add_pd(abs(pn_new), abs(pt_new));
      scatter_pairs(dp, p, change + 2 * m, change + 2 * m + 2, change + 2 * m + 4, change + 2 * m + 6);
    }
    // apply's operations, in its order
    const __m256d px = _mm256_add_pd(_mm256_mul_pd(dpn, nx), _mm256_mul_pd(dpt, tx));
    const __m256d py = _mm256_add_pd(_mm256_mul_pd(dpn, ny), _mm256_mul_pd(dpt, ty));
    bi.vx = _mm256_sub_pd(bi.vx, _mm256_mul_pd(px, bi.inv_m));
    bi.vy = _mm256_sub_pd(bi.vy, _mm256_mul_pd(py, bi.inv_m));
    bi.omega = _mm256_sub_pd(bi.omega, _mm256_mul_pd(_mm256_mul_pd(bi.r, dpt), bi.inv_I));
    bj.vx = _mm256_add_pd(bj.vx, _mm256_mul_pd(px, bj.inv_m));
    bj.vy = _mm256_add_pd(bj.vy, _mm256_mul_pd(py, bj.inv_m));
    bj.omega = _mm256_sub_pd(bj.omega, _mm256_mul_pd(_mm256_mul_pd(bj.r, dpt), bj.inv_I));

    store_bodies(bi, bi_at);
    if (grain_j[0] && grain_j[1] && grain_j[2] && grain_j[3])
      store_bodies(bj, bj_at);
    else
      store_bodies(bj, bj_at, grain_j);
  }
  relax_scalar(bodies, contacts, m, last, mu, relax, latched, change);
}

} // namespace QF_VECTOR_NAMESPACE

#undef QF_VECTOR
