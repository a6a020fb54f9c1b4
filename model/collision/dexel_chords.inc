// The interference query's chord kernels, one row of rays at a time: included by dexel_volume.cpp
// once per instruction set, inside a namespace that defines Vd (a GCC vector of kLanes doubles),
// vsqrt(Vd) and vany(mask) (whether any lane of a comparison's result is set). Each kernel
// evaluates the same expressions, in the same order, as the scalar per-ray chord (rayFrustum /
// rayPieceInterval's sphere case) lane by lane with no fused multiply-add, so the chords are
// equal bit for bit; only the empty chords are written in one form (lo = +inf, hi = -inf),
// which every reader treats like the scalar path's empty intervals.
//
// Rays k = 0..n-1 of row v are those at u = u0 + (i0 + k stride + 0.5) h. The kernels write
// lo[k], hi[k] for k < n rounded up to kLanes (the caller's buffers have room), and leave the
// chord empty where the ray's material [mlo[k], mhi[k]] lies outside the piece's extent along
// the rays (p.boxD0 .. p.boxD1), as the scalar path skips such a piece.

[[gnu::always_inline]] inline Vd splat(double x) { return Vd{} + x; }
[[gnu::always_inline]] inline Vd vload(const double* p) {
  Vd x;
  __builtin_memcpy(&x, p, sizeof(Vd));
  return x;
}
[[gnu::always_inline]] inline void vstore(double* p, const Vd& x) { __builtin_memcpy(p, &x, sizeof(Vd)); }

// The lanes' ray indices i0 + (k + l) stride, as doubles (exact).
[[gnu::always_inline]] inline Vd laneIndices(int i0, int stride) {
  Vd di = {};
  for (int l = 0; l < kLanes; ++l) di[l] = double(i0 + l * stride);
  return di;
}

// raySlab for a vector of heights: t with h0 + t ad in [0, len].
[[gnu::always_inline]] inline void slabLanes(const Vd& h0, double invAd, double len, Vd& slo, Vd& shi) {
  const Vd inf = splat(kInf);
  if (invAd == 0) {
    const auto in = (h0 >= 0) & (h0 <= len);
    slo = in ? -inf : inf;
    shi = in ? inf : -inf;
    return;
  }
  const Vd t0 = -h0 * invAd, t1 = (len - h0) * invAd;
  slo = t1 < t0 ? t1 : t0; // std::min(t0, t1)
  shi = t0 < t1 ? t1 : t0; // std::max(t0, t1)
}

// rayFrustum for a piece whose chord quadratic has A > 0 (|A| >= 1e-14): a cylinder or a cone
// not seen along its axis.
void frustumChords(const RayPiece& p, double v, double u0, double h, int i0, int stride, int n, const double* mlo,
                   const double* mhi, double* lo, double* hi) {
  const double dv = v - p.bv, dd = -p.bd;
  const double dvav = dv * p.av, ddad = dd * p.ad, dvdv = dv * dv, dddd = dd * dd;
  const Vd inf = splat(kInf), zero = splat(0.0);
  Vd di = laneIndices(i0, stride);
  const double step = double(kLanes) * double(stride);
  for (int k = 0; k < n; k += kLanes, di += step) {
    const Vd u = u0 + (di + 0.5) * h;
    const Vd du = u - p.bu;
    const Vd h0 = (du * p.au + dvav) + ddad;
    Vd slo, shi;
    slabLanes(h0, p.invAd, p.len, slo, shi);
    const Vd R0 = p.r0 + p.k * h0;
    const Vd B = (dd - p.ad * h0) - R0 * p.Rk;
    const Vd C = (((du * du + dvdv) + dddd) - h0 * h0) - R0 * R0;
    const Vd disc = B * B - p.A * C;
    const Vd s = vsqrt(disc >= 0 ? disc : zero);
    const Vd qlo = (-B - s) * p.invA, qhi = (-B + s) * p.invA;
    const Vd l = slo < qlo ? qlo : slo;  // std::max(slab.lo, lo)
    const Vd hh = qhi < shi ? qhi : shi; // std::min(slab.hi, hi)
    Vd ml, mh;
    __builtin_memcpy(&ml, mlo + k, sizeof(Vd));
    __builtin_memcpy(&mh, mhi + k, sizeof(Vd));
    const auto ok = (disc >= 0) & (l <= hh) & (ml <= p.boxD1) & (mh >= p.boxD0);
    const Vd outLo = ok ? l : inf, outHi = ok ? hh : -inf;
    __builtin_memcpy(lo + k, &outLo, sizeof(Vd));
    __builtin_memcpy(hi + k, &outHi, sizeof(Vd));
  }
}

// rayPieceInterval's SphereSlab case: the ball (or the taper's tip ball) cut by its slab.
void sphereChords(const RayPiece& p, double v, double u0, double h, int i0, int stride, int n, const double* mlo,
                  const double* mhi, double* lo, double* hi) {
  const double dv = v - p.bv, dvdv = dv * dv, r0r0 = p.r0 * p.r0;
  const double vsvav = (v - p.sv) * p.av, sdad = p.sd * p.ad;
  const Vd inf = splat(kInf), zero = splat(0.0);
  Vd di = laneIndices(i0, stride);
  const double step = double(kLanes) * double(stride);
  for (int k = 0; k < n; k += kLanes, di += step) {
    const Vd u = u0 + (di + 0.5) * h;
    const Vd du = u - p.bu;
    const Vd disc = (r0r0 - du * du) - dvdv;
    const Vd s = vsqrt(disc >= 0 ? disc : zero);
    const Vd h0 = ((u - p.su) * p.au + vsvav) - sdad;
    Vd slo, shi;
    slabLanes(h0, p.invAd, p.slabLen, slo, shi);
    const Vd alo = p.bd - s, ahi = p.bd + s;
    const Vd l = alo < slo ? slo : alo;  // std::max(a.lo, b.lo)
    const Vd hh = shi < ahi ? shi : ahi; // std::min(a.hi, b.hi)
    Vd ml, mh;
    __builtin_memcpy(&ml, mlo + k, sizeof(Vd));
    __builtin_memcpy(&mh, mhi + k, sizeof(Vd));
    const auto ok = (disc >= 0) & (l <= hh) & (ml <= p.boxD1) & (mh >= p.boxD0);
    const Vd outLo = ok ? l : inf, outHi = ok ? hh : -inf;
    __builtin_memcpy(lo + k, &outLo, sizeof(Vd));
    __builtin_memcpy(hi + k, &outHi, sizeof(Vd));
  }
}

// Per ray k < n: its body element (the nb <= 2 body chords bLo/bHi[b][k], sorted and merged as
// the scalar path does) into rbL/rbH (empty: +inf, -inf) and its cutter chord (the hull of the nc
// chords cLo/cHi[c][k]) into rcL/rcH, bit for bit as the scalar path has them. cplx[k] becomes 1
// where the body chords stay two elements (that ray goes the scalar way); it is left alone
// elsewhere.
void rayElements(const double* const* bLo, const double* const* bHi, int nb, const double* const* cLo,
                 const double* const* cHi, int nc, int n, double* rbL, double* rbH, double* rcL, double* rcH,
                 double* cplx) {
  const Vd inf = splat(kInf), one = splat(1.0);
  for (int k = 0; k < n; k += kLanes) {
    Vd bl = inf, bh = -inf;
    if (nb >= 1) {
      const Vd al = vload(bLo[0] + k), ah = vload(bHi[0] + k);
      const auto aok = ah > al;
      bl = aok ? al : inf;
      bh = aok ? ah : -inf;
      if (nb == 2) {
        const Vd xl = vload(bLo[1] + k), xh = vload(bHi[1] + k);
        const auto xok = xh > xl;
        const auto both = aok & xok;
        // Insertion order: the second chord goes first only when the first starts after it.
        const auto swap = al > xl;
        const Vd fl = swap ? xl : al, fh = swap ? xh : ah, sl = swap ? al : xl, sh = swap ? ah : xh;
        const auto joined = sl <= fh + kMergeGap;
        const Vd mh = fh < sh ? sh : fh; // std::max(first.hi, second.hi)
        bl = both ? fl : (aok ? al : (xok ? xl : inf));
        bh = both ? mh : (aok ? ah : (xok ? xh : -inf));
        const Vd c = vload(cplx + k);
        vstore(cplx + k, (both & ~joined) ? one : c);
      }
    }
    Vd cl = inf, ch = -inf;
    for (int c = 0; c < nc; ++c) { // hull(civ, chord): an empty operand gives the other
      const Vd xl = vload(cLo[c] + k), xh = vload(cHi[c] + k);
      const auto ce = ~(cl <= ch), xe = ~(xl <= xh);
      const Vd ml = xl < cl ? xl : cl, mh = ch < xh ? xh : ch;
      cl = ce ? xl : (xe ? cl : ml);
      ch = ce ? xh : (xe ? ch : mh);
    }
    vstore(rbL + k, bl);
    vstore(rbH + k, bh);
    vstore(rcL + k, cl);
    vstore(rcH + k, ch);
  }
}

// SumSink::Portion::add over n hits (k < n: on the ray at u[k] of row v in family D, depth dz[k]
// about tm[k] along it, the element's centre delta[k] beyond that; past n, dz = 0 for a whole
// vector) toward the portion's centre C: acc += {W, Px, Py, Pz, S, Rx, Ry, Rz, depth, hits}, in
// another order than hit by hit (equal to rounding).
template <int D>
void accumulateHits(const double* us, const double* tms, const double* dzs, const double* deltas, double v,
                    const double* C, int n, double* acc) {
  const Vd zero = splat(0.0), one = splat(1.0);
  Vd W = zero, Px = zero, Py = zero, Pz = zero, S = zero, Rx = zero, Ry = zero, Rz = zero, dep = zero, cnt = zero;
  for (int k = 0; k < n; k += kLanes) {
    const Vd u = vload(us + k), tm = vload(tms + k), dz = vload(dzs + k), delta = vload(deltas + k);
    // mid = familyPoint(D, u, v, tm)
    const Vd mx = D == 0 ? tm : (D == 1 ? splat(v) : u);
    const Vd my = D == 0 ? u : (D == 1 ? tm : splat(v));
    const Vd mz = D == 0 ? splat(v) : (D == 1 ? u : tm);
    const Vd ex = C[0] - mx, ey = C[1] - my, ez = C[2] - mz;
    const Vd nn = vsqrt(ex * ex + ey * ey + ez * ez);
    const auto ok = (dz > 0) & (nn > 0);
    const Vd w = ok ? dz / (ok ? nn : one) : zero, dw = delta * w;
    W += w;
    Px += w * mx;
    Py += w * my;
    Pz += w * mz;
    S += dw;
    Rx += dw * mx;
    Ry += dw * my;
    Rz += dw * mz;
    dep += ok ? dz : zero;
    cnt += ok ? one : zero;
  }
  const Vd* sums[10] = {&W, &Px, &Py, &Pz, &S, &Rx, &Ry, &Rz, &dep, &cnt};
  for (int q = 0; q < 10; ++q)
    for (int l = 0; l < kLanes; ++l) acc[q] += (*sums[q])[l];
}

// accumulateHits for the rays with one material segment, ray k < n of the span holding
// [s0[k], s1[k]] (the ray at u = u0 + (i0 + k stride + 0.5) h) and the portion's element
// [eL[k], eH[k]]: the hit is their overlap where it is not empty and sel[k] == 0. found counts
// the hits, depthMax their largest depth.
template <int D>
void accumulateRays(const double* s0, const double* s1, const double* eL, const double* eH, const double* sel,
                    double u0, double h, int i0, int stride, double v, const double* C, int n, double* acc,
                    size_t& found, double& depthMax) {
  const Vd zero = splat(0.0), one = splat(1.0);
  Vd W = zero, Px = zero, Py = zero, Pz = zero, S = zero, Rx = zero, Ry = zero, Rz = zero, dep = zero, cnt = zero;
  Vd nHit = zero, dmax = zero;
  Vd di = laneIndices(i0, stride);
  const double step = double(kLanes) * double(stride);
  for (int k = 0; k < n; k += kLanes, di += step) {
    const Vd a = vload(s0 + k), b = vload(s1 + k), el = vload(eL + k), eh = vload(eH + k);
    const Vd l = a < el ? el : a;  // std::max(s0, lo)
    const Vd hh = eh < b ? eh : b; // std::min(s1, hi)
    const auto valid = (hh > l) & (vload(sel + k) == zero);
    if (!vany(valid)) continue;
    const Vd u = u0 + (di + 0.5) * h;
    const Vd dz = valid ? hh - l : zero;
    const Vd tm = 0.5 * (l + hh), delta = 0.5 * (a + b) - tm;
    const Vd mx = D == 0 ? tm : (D == 1 ? splat(v) : u);
    const Vd my = D == 0 ? u : (D == 1 ? tm : splat(v));
    const Vd mz = D == 0 ? splat(v) : (D == 1 ? u : tm);
    const Vd ex = C[0] - mx, ey = C[1] - my, ez = C[2] - mz;
    const Vd nn = vsqrt(ex * ex + ey * ey + ez * ez);
    const auto ok = valid & (nn > 0);
    const Vd w = ok ? dz / (ok ? nn : one) : zero, dw = delta * w;
    W += w;
    Px += w * mx;
    Py += w * my;
    Pz += w * mz;
    S += dw;
    Rx += dw * mx;
    Ry += dw * my;
    Rz += dw * mz;
    dep += ok ? dz : zero;
    cnt += ok ? one : zero;
    nHit += valid ? one : zero;
    dmax = dmax < dz ? dz : dmax;
  }
  const Vd* sums[10] = {&W, &Px, &Py, &Pz, &S, &Rx, &Ry, &Rz, &dep, &cnt};
  for (int q = 0; q < 10; ++q)
    for (int l = 0; l < kLanes; ++l) acc[q] += (*sums[q])[l];
  for (int l = 0; l < kLanes; ++l) {
    found += size_t(nHit[l]);
    depthMax = std::max(depthMax, dmax[l]);
  }
}
