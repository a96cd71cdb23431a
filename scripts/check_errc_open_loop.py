#!/usr/bin/env python3
"""Exact check of the open loop (4.25)-(4.46) of errc_ltc (Fig. 4.12) against a 10-state model.

Builds the loop (plant theta_m, omega_m, theta_l, omega_l; FPIDO with ideal torque sensor; PI
velocity control; I-P integrator cut at its feedback; the LVOB of rt_core/blocks/lvob.hpp) with random
rational values of all sixteen symbols, computes tau_s / tau_l^cmd exactly, and compares every
coefficient with the printed d_i, n_i: once with (4.29) as printed, once corrected.
See rt_core/LVOB.md. Needs sympy (not part of the build or CI).
"""
import random

import sympy as sp

s = sp.symbols("s")
NAMES = "g Dm Jm Kt Kps Kis k1 k2 k3 b Kp Ki Ks Rg Jl Ke".split()
STATES = ["xI", "xv", "z", "thm", "wm", "thl", "wl", "tau_hat", "wl_hat", "al_hat"]


def loop(P):
    g, Dm, Jm, Kt, Kps, Kis, k1, k2, k3, b, Kp, Ki, Ks, Rg, Jl, Ke = (P[k] for k in NAMES)
    n = len(STATES)
    ix = {k: i for i, k in enumerate(STATES)}

    def row(u=0, **kw):  # a linear form over [states; u]
        r = sp.zeros(1, n + 1)
        r[n] = u
        for k, v in kw.items():
            r[ix[k]] += v
        return r

    taus = row(thm=Ks / Rg, thl=-Ks)
    wm = row(wm=1)
    w_tilde = Ki * row(xI=1) - Kp * taus                     # I-P, Fig. 4.14
    wref = b * w_tilde + (1 - b) * Rg * row(wl_hat=1)        # ERRC, Fig. 4.1
    ipi = Kps * (wref - wm) + Kis * row(xv=1)                # PI, (4.1)
    iq = ipi + (row(z=1) - g * Jm * wm + taus / Rg) / Kt     # FPIDO, Fig. 4.6
    e = taus - row(tau_hat=1)
    rows = {
        "xI": row(u=1),  # the integral path, its feedback cut
        "xv": wref - wm,
        "z": -g * row(z=1) + g * (Kt * iq + g * Jm * wm - taus / Rg),
        "thm": wm,
        "wm": (Kt * iq - Dm * wm - taus / Rg) / Jm,
        "thl": row(wl=1),
        "wl": (taus - Ke * row(thl=1)) / Jl,
        "tau_hat": Ks * (wm / Rg - row(wl_hat=1)) + k1 * e,  # LVOB
        "wl_hat": row(al_hat=1) + k2 * e,
        "al_hat": k3 * e,
    }
    A = sp.zeros(n, n + 1)
    for k, r in rows.items():
        A[ix[k], :] = r
    return A[:, :n], A[:, n], taus[:, :n]


def printed(P, corrected_d6):
    g, Dm, Jm, Kt, Kps, Kis, k1, k2, k3, b, Kp, Ki, Ks, Rg, Jl, Ke = (P[k] for k in NAMES)
    war2, wae2, wre2 = (Ke + Ks) / Jl, Ke / Jl, (Ke + b * Ks) / Jl
    G = g + Dm / Jm
    dA = Kis + g * Kps + k1 * Kps
    dB = g * Kis + k1 * Kis + g * k1 * Kps
    dC = g * k2 * Kis + k3 * Kis + g * k3 * Kps
    dD = k2 * Kis + g * k2 * Kps + k3 * Kps
    c = b * Ks * Kt / (Jm * Rg)
    d = {9: G + k1 + Kps * Kt / Jm,
         8: G * k1 + c * Kp * Kps + war2 + Kt / Jm * dA - k2 * Ks,
         7: G * (war2 - k2 * Ks) + k1 * war2 - k3 * Ks + Kt / Jm * dB + Kps * Kt / Jm * war2
            - k2 * Kps * Ks * Kt / Jm + c * Kp * dA,
         6: (k1 * war2 - k3 * Ks) * G - k2 * Ks * war2 + wae2 * Kt / Jm * dA + c * Kp * dB
            + (1 if corrected_d6 else Kis) * Ks * Kt / (Jm * Jl) * dA
            + (-1 if corrected_d6 else 1) * Ks * Kt / Jm * dD
            + g * k1 * Kis * Kt / Jm + wae2 * c * Kp * Kps - c * k2 * Kp * Kps * Ks,
         5: -Ks * war2 * (k2 * G + k3) + Kt / Jm * war2 * dB - Ks * Kt / Jm * dC
            - k2 * Kps * Ks * Kt / Jm * wre2 + c * Kp * (g * k1 * Kis + wae2 * dA - Ks * dD),
         4: -k3 * Ks * G * war2 + g * k1 * Kis * Kt / Jm * war2 - g * k3 * Kis * Ks * Kt / Jm
            - Ks * Kt / Jm * dD * wre2 - c * Kp * (wae2 * k2 * Kps * Ks - dB * wae2 + Ks * dC),
         3: wae2 * c * g * k1 * Kis * Kp - c * g * k3 * Kis * Kp * Ks - wre2 * Ks * Kt / Jm * dC
            - wae2 * c * Ks * Kp * dD,
         2: -wae2 * c * Ks * Kp * dC - wre2 * g * k3 * Kis * Ks * Kt / Jm,
         1: -wae2 * c * g * k3 * Kis * Kp * Ks,
         0: 0}
    ci = c * Ki
    n = {7: ci * Kps, 6: ci * dA, 5: ci * (dB + wae2 * Kps - k2 * Kps * Ks),
         4: ci * (g * k1 * Kis + wae2 * dA - Ks * dD),
         3: ci * (wae2 * dB - Ks * dC - wae2 * k2 * Kps * Ks),
         2: wae2 * ci * g * k1 * Kis - ci * g * k3 * Kis * Ks - wae2 * ci * Ks * dD,
         1: -wae2 * ci * Ks * dC, 0: -wae2 * ci * g * k3 * Kis * Ks}
    return d, n


def main():
    random.seed(1)
    for trial in range(2):
        P = {k: sp.Rational(random.randint(1, 97), random.randint(1, 23)) for k in NAMES}
        A, B, C = loop(P)
        I = sp.eye(A.rows)
        den = sp.Poly(sp.expand((s * I - A).det(method="berkowitz")), s)
        num = sp.Poly(sp.expand((s * I - A + B * C).det(method="berkowitz")) - den.as_expr(), s)
        dc, nc = den.all_coeffs()[::-1], num.all_coeffs()[::-1]
        print(f"trial {trial}: denominator degree {den.degree()}, numerator degree {num.degree()}")
        for corrected in (False, True):
            d, n = printed(P, corrected)
            bad = [f"d{i}" for i in range(10) if dc[i] != d[i]]
            bad += [f"n{i}" for i in range(8) if nc[i] != n[i]]
            label = "corrected (4.29)" if corrected else "as printed"
            print(f"  {label}: " + ("all coefficients match" if not bad else "mismatch " + ", ".join(bad)))


if __name__ == "__main__":
    main()
