"""Kernel of the one random-road spectral engine (:mod:`regensus.analysis.spectral_engine`, theory §2, §9.2).

A body on 1, 2 or 4 corners (the quarter car is the one-corner case) whose wheel block of the dynamic stiffness
``Z(ω) = K − ω² M + jω C`` is diagonal (the half car's and the quarter car's as they are; the full car's in the
sum and difference of each axle's wheels, where it splits into two such systems). For every design and every
frequency of a grid it condenses the wheels onto the body (``S = Z_bb − Z_bw diag(1/z_w) Z_wb``, at most 3×3),
solves for the few real road-input columns of a factor of the corners' cross-spectral matrix, and accumulates
the quadrature (Simpson's rule in ``ln f``) of the outputs' power spectral densities directly: the frequency
responses are never stored.

The kernel is declared with :func:`regensus.jit.njit`: compiled when numba is loaded (or the problem is large),
run as its own Python source for a one-design quarter car in a process that has not loaded numba.
"""

from __future__ import annotations

import numpy as np

from regensus.jit import njit

#: accumulated integrals per corner (slots): stroke s², stroke rate ω² s², tire deflection d², tire damping
#: power c_t ω² d², tire load |k_t + jω c_t|² d², body point acceleration ω⁴ z_b², damper force
#: |jω c − ω² b|² s² (all ``|·|²`` of the response per column, signed by the column, weighted)
PER_CORNER = 7
STROKE, STROKE_RATE, DEFLECTION, TIRE_POWER, TIRE_LOAD, BODY_POINT, DAMPER_FORCE = range(PER_CORNER)
#: the vehicle's per-corner outputs (:data:`regensus.mechanics.vehicle.CORNER_OUTPUTS`) and their slots
SLOTS = {
    "body_acceleration": BODY_POINT,
    "suspension_stroke": STROKE,
    "stroke_velocity": STROKE_RATE,
    "tire_deflection": DEFLECTION,
    "tire_load": TIRE_LOAD,
    "damper_force": DAMPER_FORCE,
}


@njit(cache=True, boundscheck=False, fastmath=True, error_model="numpy")
def spectral_moments(K, M, C, kt, ct, cb, g, seat, phase, R, sgn, omega, wts, wk2, out):  # pragma: no cover
    """Accumulate the variances of every design into ``out`` (shape ``(n_d, nb + 1 + PER_CORNER nc)``).

    Parameters
    ----------
    K, M, C : ndarray (n_d, n, n)
        Stiffness [N/m], mass [kg] and damping [N·s/m] matrices (``C`` without the tire damping), coordinates
        ``[body (nb), wheels (nc)]``; the wheel block must be diagonal.
    kt : ndarray (n_d, nc)
        Tire stiffness per corner [N/m].
    ct : ndarray (n_d, nc, n_ct)
        Tire damping per corner [N·s/m], constant (``n_ct = 1``) or at every frequency (``n_ct = n_f``).
    cb : ndarray (n_d, nc, 2)
        Suspension damping ``c`` [N·s/m] and inerter ``b`` [kg] per corner at the wheel (the damper force).
    g : ndarray (n_d, nc, nb)
        Body part of the stroke map: ``s_i = z_u,i + Σ_j g_ij q_b,j`` (the body point ``z_b,i = −Σ_j g_ij q_b,j``).
    seat : ndarray (nb,)
        Seat row over the body coordinates.
    phase : ndarray (n_p, n_f, nc), complex
        Road delay of each corner as ``e^{−jωτ}`` (``n_p`` 1: the same for every design, else ``n_d``).
    R : ndarray (n_g, n_f, r, nc)
        Real road-input columns (``S_u = D Σ_k sgn_k R_k R_kᵀ D*``, ``D = diag(e^{−jωτ})``) [m/√Hz].
    sgn : ndarray (n_g, n_f, r)
        Sign of each column (0: column unused).
    omega, wts, wk2 : ndarray (n_f,)
        Angular frequency [rad/s], quadrature weight [Hz], squared Wk weighting [-].
    out : ndarray (n_d, nb + 1 + PER_CORNER nc)
        Body accelerations' variances, the Wk-weighted seat's, then per corner the slots of
        :data:`PER_CORNER`. A design whose dynamic stiffness has a vanishing pivot gets NaN in its first entry.
    """
    nd, n = K.shape[0], K.shape[1]
    nc = kt.shape[1]
    nb = n - nc
    nf = omega.size
    ng, rmax = R.shape[0], R.shape[2]
    nct = ct.shape[2]
    S = np.empty((nb, nb), np.complex128)
    Zbw = np.empty((nb, nc), np.complex128)
    inv = np.empty(nc, np.complex128)
    y = np.empty(nc, np.complex128)
    xg = np.empty(nc, np.complex128)
    q = np.empty(nb, np.complex128)
    pb = np.empty(nb)
    dinv = np.empty(nb, np.complex128)
    ps = np.empty(nc)
    pd = np.empty(nc)
    pz = np.empty(nc)
    nout = out.shape[1]
    Kd = np.empty((n, n))  # one design's matrices, local (measured 15 % faster than reading the 3-D arrays)
    Md = np.empty((n, n))
    Cd = np.empty((n, n))
    for d in range(nd):
        for i in range(n):
            for j in range(n):
                Kd[i, j] = K[d, i, j]
                Md[i, j] = M[d, i, j]
                Cd[i, j] = C[d, i, j]
        gi = d if ng > 1 else 0
        pi = d if phase.shape[0] > 1 else 0
        for i in range(nout):
            out[d, i] = 0.0
        bad = False
        for k in range(nf):
            w = omega[k]
            w2 = w * w
            kc = k if nct > 1 else 0
            # the wheels: diagonal impedances, their coupling to the body, condensed onto the body
            for i in range(nc):
                a = nb + i
                cti = ct[d, i, kc]
                zr = Kd[a, a] - w2 * Md[a, a]
                zi = w * (Cd[a, a] + cti)
                mag = zr * zr + zi * zi
                scale = abs(Kd[a, a]) + w2 * abs(Md[a, a]) + w * (abs(Cd[a, a]) + abs(cti))
                if not mag > 1e-26 * scale * scale:
                    bad = True
                    break
                rm = 1.0 / mag
                inv[i] = complex(zr * rm, -zi * rm)
                for j in range(nb):
                    Zbw[j, i] = complex(Kd[j, a] - w2 * Md[j, a], w * Cd[j, a])
            if bad:
                break
            for j in range(nb):
                for m in range(j + 1):
                    acc = complex(Kd[j, m] - w2 * Md[j, m], w * Cd[j, m])
                    for i in range(nc):
                        acc -= Zbw[j, i] * Zbw[m, i] * inv[i]
                    S[j, m] = acc
            # LDLᵀ of the complex symmetric body block (lower triangle; L below the diagonal, D on it)
            for p in range(nb):
                piv = S[p, p]
                sc = abs(Kd[p, p]) + w2 * abs(Md[p, p]) + w * abs(Cd[p, p])
                if not piv.real * piv.real + piv.imag * piv.imag > 1e-26 * sc * sc:
                    bad = True
                    break
                a2 = piv.real * piv.real + piv.imag * piv.imag
                dinv[p] = complex(piv.real / a2, -piv.imag / a2)
                for i in range(p + 1, nb):
                    S[i, p] = S[i, p] * dinv[p]
                for i in range(p + 1, nb):
                    for m in range(p + 1, i + 1):
                        S[i, m] -= S[i, p] * S[m, p] * piv
            if bad:
                break
            # the PSDs at this frequency, Σ_c sgn_c |·|² over the columns
            for j in range(nb):
                pb[j] = 0.0
            pseat = 0.0
            for i in range(nc):
                ps[i] = 0.0
                pd[i] = 0.0
                pz[i] = 0.0
            for c in range(rmax):
                sgc = sgn[gi, k, c]
                if sgc == 0.0:
                    continue
                # wheels alone: y = F / z_w; the body's right-hand side −Z_bw y
                for i in range(nc):
                    xg[i] = R[gi, k, c, i] * phase[pi, k, i]
                    y[i] = complex(kt[d, i], w * ct[d, i, kc]) * xg[i] * inv[i]
                for j in range(nb):
                    acc = 0.0j
                    for i in range(nc):
                        acc -= Zbw[j, i] * y[i]
                    q[j] = acc
                for p in range(nb):  # L z = rhs, then D, then Lᵀ q = z
                    for m in range(p):
                        q[p] -= S[p, m] * q[m]
                for p in range(nb):
                    q[p] = q[p] * dinv[p]
                for p in range(nb - 1, -1, -1):
                    for m in range(p + 1, nb):
                        q[p] -= S[m, p] * q[m]
                sr = 0.0
                si = 0.0
                for j in range(nb):
                    v = q[j]
                    pb[j] += sgc * (v.real * v.real + v.imag * v.imag)
                    sr += seat[j] * v.real
                    si += seat[j] * v.imag
                pseat += sgc * (sr * sr + si * si)
                for i in range(nc):
                    acc = 0.0j
                    zb = 0.0j
                    for j in range(nb):
                        acc += Zbw[j, i] * q[j]
                        zb -= g[d, i, j] * q[j]
                    zu = y[i] - acc * inv[i]
                    s = zu - zb
                    dd = xg[i] - zu
                    ps[i] += sgc * (s.real * s.real + s.imag * s.imag)
                    pd[i] += sgc * (dd.real * dd.real + dd.imag * dd.imag)
                    pz[i] += sgc * (zb.real * zb.real + zb.imag * zb.imag)
            wt = wts[k]
            w4 = w2 * w2
            for j in range(nb):  # body accelerations −ω² q_b and the seat's
                out[d, j] += wt * w4 * pb[j]
            out[d, nb] += wt * w4 * wk2[k] * pseat
            for i in range(nc):
                cti = ct[d, i, kc]
                fr = -w2 * cb[d, i, 1]
                fi = w * cb[d, i, 0]
                o = nb + 1 + PER_CORNER * i
                out[d, o] += wt * ps[i]
                out[d, o + 1] += wt * w2 * ps[i]
                out[d, o + 2] += wt * pd[i]
                out[d, o + 3] += wt * cti * w2 * pd[i]
                out[d, o + 4] += wt * (kt[d, i] * kt[d, i] + w2 * cti * cti) * pd[i]
                out[d, o + 5] += wt * w4 * pz[i]
                out[d, o + 6] += wt * (fr * fr + fi * fi) * ps[i]
        if bad:
            out[d, 0] = np.nan
