"""The numba kernels of the fused DOC energy (compiled at first use, cached on disk).

Per target pixel ``p`` of a warp with ``A = K [R | t]`` (3x4): ``p' = A [X_p; 1]``,
``u = p'_0 / p'_2``, ``v = p'_1 / p'_2``, validity, bilinear samples of the source image and depth
(four neighbours, zero padding, exactly as ``grid_sample(align_corners=True)`` reads them after
:func:`docvo.geometry.warp.clamp_to_image`), the L1 error, the occlusion mask and, for the
gradient, the exact derivative of the bilinear patch,

``dI/du = (1 - a_y)(I_01 - I_00) + a_y (I_11 - I_10)`` (likewise ``dI/dv``),

chained through the clamp (zero gradient unless ``0 < u < W-1``, as ``torch.clamp``'s), the
normalisation round trip and the perspective division to ``g_p = dE/dp'``.  :func:`stats_pass`
(pass 1 of the truncated L1: per-row counts and error sums) and :func:`accumulate_pass` (the loss and
the sums of ``dE/dA``), :func:`loss_pass` (the loss alone) and :func:`normal_pass` (the Gauss-Newton
sums) run every row of every warp in parallel; :func:`count_valid_kernel` counts
valid pixels (the overlap guard) and :func:`pack_kernel` lays frames out for them
(:mod:`docvo.correction.fused.packing`).  The Python side is
:mod:`docvo.correction.fused.warp_losses`.
"""

from __future__ import annotations

import numpy as np

try:  # numba is a runtime dependency; without it the autograd path is used.
    from numba import njit, prange

    from docvo.correction.fused.vector_width import wide_vectors

    NUMBA_AVAILABLE = True
except ImportError:  # pragma: no cover - exercised only where numba is missing
    NUMBA_AVAILABLE = False

#: Occlusion codes of the kernels (entry 5 of the constants).
OCCLUSION_NONE, OCCLUSION_PRINTED, OCCLUSION_COMPENSATED = 0, 1, 2


if NUMBA_AVAILABLE:
    # Arithmetic and per-row sums are in the storage dtype (float32 inputs: 16 AVX-512 lanes instead
    # of 8; the rows are then summed in float64).  Every literal comes from ``c`` in that dtype, as a
    # Python float literal would promote the whole pixel to float64.  "reassoc" lets LLVM vectorise
    # the row loops (sums; gathers for the bilinear taps), "contract" lets it fuse multiply-adds.
    # Both change round-off only, except exactly at the kinks of the energy (sample positions on
    # integer pixel coordinates, e.g. the identity pose), where the two paths may take different
    # one-sided derivatives.  NaN/inf semantics stay IEEE (no "nnan"/"ninf").  error_model="numpy":
    # no ZeroDivisionError branch in the loops (a division by zero gives inf, as in torch).
    _FASTMATH = {"reassoc", "nsz", "contract"}

    @njit(inline="always", fastmath=_FASTMATH, error_model="numpy")
    def _pixel(x, xv, sf, Wp, tp, y, r, c):  # pragma: no cover - compiled
        """One target pixel of one warp, branch-free, so that the row loops vectorise (gathers).

        ``x`` the column and ``xv`` its coordinate, ``sf`` the padded source plane, ``Wp = W + 1``,
        ``tp (4, H, W)`` the target planes (depth, image), ``y`` the row, ``r`` the row's 9 projection
        constants of :func:`_row_pose`, ``c`` the 14 constants of :func:`docvo.correction.fused.warp_losses.kernel_constants` (all in the
        storage dtype).  The target point is ``X = d K^-1 [x, y, 1]``, so
        ``p' = A [X; 1] = d (M [x, y, 1]) + a_3`` with ``M = A_{:3} K^-1``: per pixel one product and
        sum per coordinate instead of loading ``X``.  Returns ``(valid, keep, e, q0, q1, q2, d)``:
        validity, ``valid & occlusion mask``, the L1 error, ``g = de/dp'`` (unweighted) and the depth.
        """
        m0, r0, a03, m1, r1, a13, m2, r2, a23 = r
        z_eps, edge_tol, d_max, omt, inv_c, occ_mode, wm1, hm1, sx, sy, hx, hy, zero, one = c
        d = tp[0, y, x]
        p0 = d * (m0 * xv + r0) + a03
        p1 = d * (m1 * xv + r1) + a13
        z = d * (m2 * xv + r2) + a23
        zpos = z > z_eps
        zs = z if zpos else one
        iz = one / zs
        u = p0 * iz
        v = p1 * iz
        valid = (d > zero) & zpos & (u >= -edge_tol) & (u <= wm1 + edge_tol) & (v >= -edge_tol) & (v <= hm1 + edge_tol)
        # clamp_to_image, then sample_bilinear's normalisation and grid_sample's unnormalisation.
        xs = (min(max(u, zero), wm1) * sx - one + one) * hx
        ys = (min(max(v, zero), hm1) * sy - one + one) * hy
        xf = np.floor(xs)
        yf = np.floor(ys)
        ax = xs - xf
        ay = ys - yf
        bx = one - ax
        by = one - ay
        w00 = by * bx
        w01 = by * ax
        w10 = ay * bx
        w11 = ay * ax
        # Source planes carry one zero column and row: grid_sample's zero padding.
        k0 = (np.int64(yf) * Wp + np.int64(xf)) * 4
        k1 = k0 + Wp * 4
        e = zero
        dxs = zero
        dys = zero
        for ch in range(3):
            i00 = sf[k0 + ch]
            i01 = sf[k0 + 4 + ch]
            i10 = sf[k1 + ch]
            i11 = sf[k1 + 4 + ch]
            diff = i00 * w00 + i01 * w01 + i10 * w10 + i11 * w11 - tp[1 + ch, y, x]
            sg = (one if diff > zero else zero) - (one if diff < zero else zero)  # d|diff|/d diff, sign(0) = 0
            e += abs(diff)
            dxs += sg * ((i01 - i00) * by + (i11 - i10) * ay)
            dys += sg * ((i10 - i00) * bx + (i11 - i01) * ax)
        e *= inv_c
        sd = sf[k0 + 3] * w00 + sf[k0 + 7] * w01 + sf[k1 + 3] * w10 + sf[k1 + 7] * w11
        ref = d if occ_mode == one else z
        keep = valid & ((occ_mode == zero) | (sd > ref * omt) | (d > d_max))
        # Through the clamp (torch.clamp's gradient is 0 on and beyond the bounds), then the
        # perspective division.
        gu = dxs * (inv_c * hx * sx) if (u > zero) & (u < wm1) else zero
        gv = dys * (inv_c * hy * sy) if (v > zero) & (v < hm1) else zero
        q0 = gu * iz
        q1 = gv * iz
        q2 = -(q0 * u + q1 * v)
        return valid, keep, e, q0, q1, q2, d

    @njit(inline="always")
    def _row_pose(P, j, yv):  # pragma: no cover - compiled
        """Row constants of warp ``j`` at row coordinate ``yv`` from ``P (J, 3, 4) = [M | a_3]``:
        ``(m_k0, m_k1 y + m_k2, a_k3)`` for ``k = 0, 1, 2``."""
        return (P[j, 0, 0], P[j, 0, 1] * yv + P[j, 0, 2], P[j, 0, 3],
                P[j, 1, 0], P[j, 1, 1] * yv + P[j, 1, 2], P[j, 1, 3],
                P[j, 2, 0], P[j, 2, 1] * yv + P[j, 2, 2], P[j, 2, 3])

    @njit(inline="always")
    def _row_consts(c):  # pragma: no cover - compiled
        return c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7], c[8], c[9], c[10], c[11], c[12], c[13]

    @njit(parallel=True, fastmath=_FASTMATH, error_model="numpy", cache=True)
    def stats_pass(src, tgt, xs, ys, src_idx, tgt_idx, P, c, acc):  # pragma: no cover - compiled
        """Pass 1 of the truncated L1: per row ``n_valid, n_kept, sum e, sum e^2`` into ``acc (J*H, 4)``.

        Arguments as :func:`accumulate_pass`.  (Storing per-pixel results for pass 2 stops the loop from
        vectorising, stores next to gathers from arrays that may alias: such a one-pass form was
        measured 4x slower than this pass, whose AVX-512 gathers make it about as fast as pass 2.)
        """
        J = P.shape[0]
        H = tgt.shape[2]
        W = tgt.shape[3]
        for row in prange(J * H):
            jr = wide_vectors(row)  # 16 float32 lanes (docvo.correction.fused.vector_width)
            j = jr // H
            y = jr - j * H
            r = _row_pose(P, j, ys[y])
            cc = _row_consts(c)
            zero = cc[12]
            one = cc[13]
            sf = src[src_idx[j]]
            tp = tgt[tgt_idx[j]]
            n_valid = n_keep = se = se2 = zero
            for x in range(W):
                valid, keep, e, _, _, _, _ = _pixel(x, xs[x], sf, W + 1, tp, y, r, cc)
                kf = one if keep else zero
                n_valid += one if valid else zero
                n_keep += kf
                se += kf * e
                se2 += kf * e * e
            acc[jr, 0], acc[jr, 1], acc[jr, 2], acc[jr, 3] = n_valid, n_keep, se, se2

    @njit(parallel=True, fastmath=_FASTMATH, error_model="numpy", cache=True)
    def accumulate_pass(src, tgt, expl, xs, ys, src_idx, tgt_idx, expl_idx, P, c, thr, acc):  # pragma: no cover - compiled
        """Per row ``n_valid``, ``sum w e`` and, for ``k = 0, 1, 2``, ``sum w g_k d x``,
        ``sum w g_k d``, ``sum w g_k`` into ``acc (J*H, 11)``, with ``w = keep * (e < thr[j]) *
        explain`` (``thr = inf``: untruncated L1); :func:`docvo.correction.fused.warp_losses.fused_warp_losses` turns these into
        ``dE/dA``.

        ``src (F, (H+1)*(W+1)*4)`` padded, interleaved image and depth; ``tgt (F, 4, H, W)`` target
        depth and image; ``expl (E, H, W)``; ``xs (W,)``, ``ys (H,)`` pixel coordinates; ``*_idx (J,)``
        planes of each warp; ``P (J, 3, 4) = [A_{:3} K^-1 | a_3]``, ``c`` (:func:`docvo.correction.fused.warp_losses.kernel_constants`),
        ``thr (J,)`` and ``acc`` in the storage dtype.
        """
        J = P.shape[0]
        H = tgt.shape[2]
        W = tgt.shape[3]
        for row in prange(J * H):
            jr = wide_vectors(row)  # 16 float32 lanes (docvo.correction.fused.vector_width)
            j = jr // H
            y = jr - j * H
            r = _row_pose(P, j, ys[y])
            cc = _row_consts(c)
            zero = cc[12]
            one = cc[13]
            th = thr[j]
            sf = src[src_idx[j]]
            tp = tgt[tgt_idx[j]]
            er = expl[expl_idx[j], y]
            n_valid = zero
            loss = zero
            s0x = s0d = s0 = s1x = s1d = s1 = s2x = s2d = s2 = zero
            for x in range(W):
                xv = xs[x]
                valid, keep, e, q0, q1, q2, d = _pixel(x, xv, sf, W + 1, tp, y, r, cc)
                n_valid += one if valid else zero
                wgt = er[x] if keep & (e < th) else zero
                loss += wgt * e
                q0 *= wgt
                q1 *= wgt
                q2 *= wgt
                s0 += q0
                s1 += q1
                s2 += q2
                q0 *= d
                q1 *= d
                q2 *= d
                s0x += q0 * xv
                s0d += q0
                s1x += q1 * xv
                s1d += q1
                s2x += q2 * xv
                s2d += q2
            acc[jr, 0], acc[jr, 1] = n_valid, loss
            acc[jr, 2], acc[jr, 3], acc[jr, 4] = s0x, s0d, s0
            acc[jr, 5], acc[jr, 6], acc[jr, 7] = s1x, s1d, s1
            acc[jr, 8], acc[jr, 9], acc[jr, 10] = s2x, s2d, s2

    @njit(parallel=True, fastmath=_FASTMATH, error_model="numpy", cache=True)
    def loss_pass(src, tgt, expl, xs, ys, src_idx, tgt_idx, expl_idx, P, c, thr, acc):  # pragma: no cover - compiled
        """Per row ``n_valid`` and ``sum w e`` into ``acc (J*H, 2)``: :func:`accumulate_pass` without
        the gradient sums (the energy of a Gauss-Newton / LM candidate, which needs no gradient; the
        unused parts of the inlined :func:`_pixel` are compiled away).  Arguments as
        :func:`accumulate_pass`."""
        J = P.shape[0]
        H = tgt.shape[2]
        W = tgt.shape[3]
        for row in prange(J * H):
            jr = wide_vectors(row)  # 16 float32 lanes (docvo.correction.fused.vector_width)
            j = jr // H
            y = jr - j * H
            r = _row_pose(P, j, ys[y])
            cc = _row_consts(c)
            zero = cc[12]
            one = cc[13]
            th = thr[j]
            sf = src[src_idx[j]]
            tp = tgt[tgt_idx[j]]
            er = expl[expl_idx[j], y]
            n_valid = zero
            loss = zero
            for x in range(W):
                valid, keep, e, _, _, _, _ = _pixel(x, xs[x], sf, W + 1, tp, y, r, cc)
                n_valid += one if valid else zero
                loss += (er[x] if keep & (e < th) else zero) * e
            acc[jr, 0], acc[jr, 1] = n_valid, loss

    @njit(parallel=True, fastmath=_FASTMATH, error_model="numpy", cache=True)
    def normal_pass(src, tgt, expl, xs, ys, src_idx, tgt_idx, expl_idx, P, Kq, c, thr, eps, acc):  # pragma: no cover - compiled
        """Gauss-Newton / LM: per row ``n_valid`` and the 27 sums of the IRLS normal equations of the
        warp in a left increment ``delta = (rho, phi)`` of ``T_src_tgt`` (``q -> q + rho + phi x q``
        for the source-frame point ``q``) into ``acc (J*H, 28)``: ``n_valid``, the 21 entries
        ``sum_c om_c J_c J_c^T`` (upper triangle, row by row) and the 6 of ``sum_c om_c e_c J_c``,
        where ``e_c`` is channel ``c``'s residual (warped - target), ``J_c = de_c / d delta`` and
        ``om_c = w / max(|e_c|, eps)`` with ``w = keep * (e < thr[j]) * explain`` (the weight of
        :func:`accumulate_pass`; the warp's ``1 / (C n)`` is applied by the caller).

        ``Kq (J, 18)``: ``K`` (row-major) then ``K^-1`` of each warp, in the storage dtype; the other
        arguments as :func:`accumulate_pass`.  The residual's derivative w.r.t. the homogeneous
        source pixel ``p' = K q`` is ``g' = (g_u / z, g_v / z, -(g_u u + g_v v) / z)`` with the
        bilinear-patch image gradient ``(g_u, g_v)`` (zero beyond the clamp, as in :func:`_pixel`),
        so ``J_c = [r, q x r]`` with ``r = K^T g'``.  Written out, channel by channel and entry by
        entry, and branch-free, so that the 27 sums stay in registers and the row loop vectorises:
        a loop over the entries kept them in memory and ran scalar (3x slower), and a loop over the
        three channels, even with scalar sums, made a GN iteration 2.6x slower (162 against 63 ms
        at 832x256, one thread).
        """
        J = P.shape[0]
        H = tgt.shape[2]
        W = tgt.shape[3]
        Wp = W + 1
        for row in prange(J * H):
            jr = wide_vectors(row)  # 16 float32 lanes (docvo.correction.fused.vector_width)
            j = jr // H
            y = jr - j * H
            m0, r0, a03, m1, r1, a13, m2, r2, a23 = _row_pose(P, j, ys[y])
            z_eps, edge_tol, d_max, omt, inv_c, occ_mode, wm1, hm1, sx, sy, hx, hy, zero, one = _row_consts(c)
            k00, k01, k02, k11, k12, k22 = Kq[j, 0], Kq[j, 1], Kq[j, 2], Kq[j, 4], Kq[j, 5], Kq[j, 8]
            i00, i01, i02, i11, i12, i22 = Kq[j, 9], Kq[j, 10], Kq[j, 11], Kq[j, 13], Kq[j, 14], Kq[j, 17]
            th = thr[j]
            ep = eps
            sf = src[src_idx[j]]
            tp = tgt[tgt_idx[j]]
            er = expl[expl_idx[j], y]
            gx = hx * sx
            gy = hy * sy
            n_valid = zero
            h00 = h01 = h02 = h03 = h04 = h05 = h11 = h12 = h13 = zero
            h14 = h15 = h22 = h23 = h24 = h25 = h33 = h34 = h35 = zero
            h44 = h45 = h55 = b0 = b1 = b2 = b3 = b4 = b5 = zero
            for x in range(W):
                xv = xs[x]
                d = tp[0, y, x]
                p0 = d * (m0 * xv + r0) + a03
                p1 = d * (m1 * xv + r1) + a13
                z = d * (m2 * xv + r2) + a23
                zpos = z > z_eps
                iz = one / (z if zpos else one)
                u = p0 * iz
                v = p1 * iz
                valid = (d > zero) & zpos & (u >= -edge_tol) & (u <= wm1 + edge_tol) & (v >= -edge_tol) & (v <= hm1 + edge_tol)
                n_valid += one if valid else zero
                xs_ = (min(max(u, zero), wm1) * sx - one + one) * hx
                ys_ = (min(max(v, zero), hm1) * sy - one + one) * hy
                xf = np.floor(xs_)
                yf = np.floor(ys_)
                ax = xs_ - xf
                ay = ys_ - yf
                bx = one - ax
                by = one - ay
                w00 = by * bx
                w01 = by * ax
                w10 = ay * bx
                w11 = ay * ax
                k0 = (np.int64(yf) * Wp + np.int64(xf)) * 4
                k1 = k0 + Wp * 4
                sd = sf[k0 + 3] * w00 + sf[k0 + 7] * w01 + sf[k1 + 3] * w10 + sf[k1 + 7] * w11
                ref = d if occ_mode == one else z
                keep = valid & ((occ_mode == zero) | (sd > ref * omt) | (d > d_max))
                # the 12 bilinear taps and 3 target values, then each channel's residual
                t00 = sf[k0 + 0]
                t01 = sf[k0 + 4]
                t02 = sf[k1 + 0]
                t03 = sf[k1 + 4]
                e0 = t00 * w00 + t01 * w01 + t02 * w10 + t03 * w11 - tp[1, y, x]
                t10 = sf[k0 + 1]
                t11 = sf[k0 + 5]
                t12 = sf[k1 + 1]
                t13 = sf[k1 + 5]
                e1 = t10 * w00 + t11 * w01 + t12 * w10 + t13 * w11 - tp[2, y, x]
                t20 = sf[k0 + 2]
                t21 = sf[k0 + 6]
                t22 = sf[k1 + 2]
                t23 = sf[k1 + 6]
                e2 = t20 * w00 + t21 * w01 + t22 * w10 + t23 * w11 - tp[3, y, x]
                e = (abs(e0) + abs(e1) + abs(e2)) * inv_c  # the L1 error of the truncation test, as in _pixel
                wgt = er[x] if keep & (e < th) else zero
                gxu = gx if (u > zero) & (u < wm1) else zero  # zero beyond the clamp, as in _pixel
                gyv = gy if (v > zero) & (v < hm1) else zero
                q0 = i00 * p0 + i01 * p1 + i02 * z  # the source point q = K^-1 p'
                q1 = i11 * p1 + i12 * z
                q2 = i22 * z
                gu = ((t01 - t00) * by + (t03 - t02) * ay) * gxu
                gv = ((t02 - t00) * bx + (t03 - t01) * ax) * gyv
                g0 = gu * iz
                g1 = gv * iz
                g2 = -(g0 * u + g1 * v)
                j0 = k00 * g0
                j1 = k01 * g0 + k11 * g1
                j2 = k02 * g0 + k12 * g1 + k22 * g2
                j3 = q1 * j2 - q2 * j1
                j4 = q2 * j0 - q0 * j2
                j5 = q0 * j1 - q1 * j0
                om = wgt / max(abs(e0), ep)
                o0 = om * j0
                o1 = om * j1
                o2 = om * j2
                o3 = om * j3
                o4 = om * j4
                o5 = om * j5
                h00 += o0 * j0
                h01 += o0 * j1
                h02 += o0 * j2
                h03 += o0 * j3
                h04 += o0 * j4
                h05 += o0 * j5
                h11 += o1 * j1
                h12 += o1 * j2
                h13 += o1 * j3
                h14 += o1 * j4
                h15 += o1 * j5
                h22 += o2 * j2
                h23 += o2 * j3
                h24 += o2 * j4
                h25 += o2 * j5
                h33 += o3 * j3
                h34 += o3 * j4
                h35 += o3 * j5
                h44 += o4 * j4
                h45 += o4 * j5
                h55 += o5 * j5
                b0 += o0 * e0
                b1 += o1 * e0
                b2 += o2 * e0
                b3 += o3 * e0
                b4 += o4 * e0
                b5 += o5 * e0
                gu = ((t11 - t10) * by + (t13 - t12) * ay) * gxu
                gv = ((t12 - t10) * bx + (t13 - t11) * ax) * gyv
                g0 = gu * iz
                g1 = gv * iz
                g2 = -(g0 * u + g1 * v)
                j0 = k00 * g0
                j1 = k01 * g0 + k11 * g1
                j2 = k02 * g0 + k12 * g1 + k22 * g2
                j3 = q1 * j2 - q2 * j1
                j4 = q2 * j0 - q0 * j2
                j5 = q0 * j1 - q1 * j0
                om = wgt / max(abs(e1), ep)
                o0 = om * j0
                o1 = om * j1
                o2 = om * j2
                o3 = om * j3
                o4 = om * j4
                o5 = om * j5
                h00 += o0 * j0
                h01 += o0 * j1
                h02 += o0 * j2
                h03 += o0 * j3
                h04 += o0 * j4
                h05 += o0 * j5
                h11 += o1 * j1
                h12 += o1 * j2
                h13 += o1 * j3
                h14 += o1 * j4
                h15 += o1 * j5
                h22 += o2 * j2
                h23 += o2 * j3
                h24 += o2 * j4
                h25 += o2 * j5
                h33 += o3 * j3
                h34 += o3 * j4
                h35 += o3 * j5
                h44 += o4 * j4
                h45 += o4 * j5
                h55 += o5 * j5
                b0 += o0 * e1
                b1 += o1 * e1
                b2 += o2 * e1
                b3 += o3 * e1
                b4 += o4 * e1
                b5 += o5 * e1
                gu = ((t21 - t20) * by + (t23 - t22) * ay) * gxu
                gv = ((t22 - t20) * bx + (t23 - t21) * ax) * gyv
                g0 = gu * iz
                g1 = gv * iz
                g2 = -(g0 * u + g1 * v)
                j0 = k00 * g0
                j1 = k01 * g0 + k11 * g1
                j2 = k02 * g0 + k12 * g1 + k22 * g2
                j3 = q1 * j2 - q2 * j1
                j4 = q2 * j0 - q0 * j2
                j5 = q0 * j1 - q1 * j0
                om = wgt / max(abs(e2), ep)
                o0 = om * j0
                o1 = om * j1
                o2 = om * j2
                o3 = om * j3
                o4 = om * j4
                o5 = om * j5
                h00 += o0 * j0
                h01 += o0 * j1
                h02 += o0 * j2
                h03 += o0 * j3
                h04 += o0 * j4
                h05 += o0 * j5
                h11 += o1 * j1
                h12 += o1 * j2
                h13 += o1 * j3
                h14 += o1 * j4
                h15 += o1 * j5
                h22 += o2 * j2
                h23 += o2 * j3
                h24 += o2 * j4
                h25 += o2 * j5
                h33 += o3 * j3
                h34 += o3 * j4
                h35 += o3 * j5
                h44 += o4 * j4
                h45 += o4 * j5
                h55 += o5 * j5
                b0 += o0 * e2
                b1 += o1 * e2
                b2 += o2 * e2
                b3 += o3 * e2
                b4 += o4 * e2
                b5 += o5 * e2
            acc[jr, 0] = n_valid
            acc[jr, 1] = h00
            acc[jr, 2] = h01
            acc[jr, 3] = h02
            acc[jr, 4] = h03
            acc[jr, 5] = h04
            acc[jr, 6] = h05
            acc[jr, 7] = h11
            acc[jr, 8] = h12
            acc[jr, 9] = h13
            acc[jr, 10] = h14
            acc[jr, 11] = h15
            acc[jr, 12] = h22
            acc[jr, 13] = h23
            acc[jr, 14] = h24
            acc[jr, 15] = h25
            acc[jr, 16] = h33
            acc[jr, 17] = h34
            acc[jr, 18] = h35
            acc[jr, 19] = h44
            acc[jr, 20] = h45
            acc[jr, 21] = h55
            acc[jr, 22] = b0
            acc[jr, 23] = b1
            acc[jr, 24] = b2
            acc[jr, 25] = b3
            acc[jr, 26] = b4
            acc[jr, 27] = b5

    @njit(parallel=True, fastmath=_FASTMATH, error_model="numpy", cache=True)
    def count_valid_kernel(depth, xs, ys, P, c, out):  # pragma: no cover - compiled
        """``out[j] =`` number of pixels of ``depth (J, H, W)`` that are valid under ``P[j]`` (as in
        :func:`_pixel`: depth > 0, z > eps, inside the image up to ``EDGE_TOL``)."""
        J, H, W = depth.shape
        for jj in prange(J):
            j = wide_vectors(jj)
            z_eps, edge_tol, wm1, hm1, zero, one = c[0], c[1], c[6], c[7], c[12], c[13]
            n = 0
            for y in range(H):
                r = _row_pose(P, j, ys[y])
                m0, r0, a03, m1, r1, a13, m2, r2, a23 = r
                for x in range(W):
                    d = depth[j, y, x]
                    xv = xs[x]
                    z = d * (m2 * xv + r2) + a23
                    zpos = z > z_eps
                    iz = one / (z if zpos else one)
                    u = (d * (m0 * xv + r0) + a03) * iz
                    v = (d * (m1 * xv + r1) + a13) * iz
                    ok = (d > zero) & zpos & (u >= -edge_tol) & (u <= wm1 + edge_tol) & (v >= -edge_tol) & (v <= hm1 + edge_tol)
                    n += 1 if ok else 0
            out[j] = n

    @njit(parallel=True, cache=True)
    def pack_kernel(image, depth, src, tgt):  # pragma: no cover - compiled
        """Lay out ``n`` frames for the kernels in one pass (see :class:`docvo.correction.fused.packing.FusedFrames`).

        ``image (n, C, H, W)``, ``depth (n, H, W)`` in the storage dtype; writes ``src (n, H+1, W+1, 4)``
        and ``tgt (n, 4, H, W)`` (every entry, padding included).
        """
        n, C, H, W = image.shape
        for fy in prange(n * (H + 1)):
            f = fy // (H + 1)
            y = fy - f * (H + 1)
            if y == H:  # the zero row of grid_sample's padding
                for x in range(W + 1):
                    for ch in range(4):
                        src[f, H, x, ch] = 0
                continue
            for x in range(W):
                d = depth[f, y, x]
                for ch in range(3):
                    v = image[f, ch, y, x] if ch < C else 0
                    src[f, y, x, ch] = v
                    tgt[f, 1 + ch, y, x] = v
                src[f, y, x, 3] = d
                tgt[f, 0, y, x] = d
            for ch in range(4):
                src[f, y, W, ch] = 0

