"""The semi-active car's independent oracle, shared by its tests: scipy's solve_ivp (DOP853) with the numpy law."""

import numpy as np
from scipy.integrate import solve_ivp


def semiactive_reference(law, model, t, g):
    """solve_ivp DOP853 (rtol 1e-10, atol 1e-13) interval by interval on the piecewise-linear road ``g`` at ``t``,
    the numpy law ``DampingLaw.damping`` in a Python right-hand side (an independent solver and law code); the
    ``add`` law reads the body acceleration with the EM force at ``c_min`` (theory §10.9). Returns ``(N, 5)``: the
    states ``[x_s, v_s, x_u, v_u]`` and, integrated alongside, the energy a bidirectional converter's store
    supplies, ``∫ max(−c ṡ², 0) dt`` (0 for passive laws)."""
    p = model.params
    ms, mu, ks, kt, b = p.m_s, p.m_u, p.k_s, p.k_t, p.inertance
    det = ms * mu + b * (ms + mu)
    assert p.c_s == 0.0 and p.c_t == 0.0  # li2019_car: the RHS below has no passive or tire damper
    y = np.array([g[0], 0.0, g[0], 0.0, 0.0])
    out = [y.copy()]
    for k in range(t.size - 1):
        h, g0, sl = t[k + 1] - t[k], g[k], (g[k + 1] - g[k]) / (t[k + 1] - t[k])

        def f(tau, z, g0=g0, sl=sl):
            s, v = z[2] - z[0], z[3] - z[1]
            x_g = g0 + sl * tau
            r_min = ks * s + law.c_min * v
            a_min = ((mu + b) * r_min + b * (kt * (x_g - z[2]) - r_min)) / det
            c = float(law.damping(z[1], z[3], a_min))
            r_s = ks * s + c * v
            r_u = kt * (x_g - z[2]) - r_s
            return [
                z[1],
                ((mu + b) * r_s + b * r_u) / det,
                z[3],
                (b * r_s + (ms + b) * r_u) / det,
                max(-c * v * v, 0.0),
            ]

        y = solve_ivp(f, (0.0, h), y, method="DOP853", rtol=1e-10, atol=1e-13).y[:, -1]
        out.append(y.copy())
    return np.array(out)
