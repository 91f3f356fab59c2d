"""Floquet multipliers of a harmonic-balance orbit from its monodromy matrix.

The perturbation ``x = (dq, dq')`` of the periodic orbit ``q(t)`` obeys the linear
periodic variational equation of paper Eq. (1),

    dx/dt = A(t) x,   A(t) = [[0, I], [-M^-1 K(q(t)), -M^-1 C]],

with ``K`` the exact tangent stiffness of the laws (the model kernel
:func:`hslds.model.kernels.tangent_stiffness`) along the HB orbit and ``C`` the
damping matrix. Its fundamental matrix over one period, the monodromy matrix, has the
Floquet multipliers as eigenvalues. It is integrated here by the classical fourth-order
Runge-Kutta method with a fixed step that resolves both the fastest instantaneous
natural frequency and the orbit's highest harmonic of K (2H): compiled, 12 columns at
once, about a millisecond per orbit. Unlike Hill's method it has no truncation of the
perturbation and no selection of exponents (each multiplier is one Floquet family).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from ...model import kernels

__all__ = ["monodromy", "floquet_multipliers", "steps_for"]


@numba.njit(cache=True, error_model="numpy")
def _orbit_state(Z, theta, q):
    """``q = Z_0 + sum_k Z_{2k-1} cos k theta + Z_{2k} sin k theta`` (6,)."""
    H = (Z.shape[0] - 1) // 2
    c1 = math.cos(theta)
    s1 = math.sin(theta)
    for r in range(6):
        q[r] = Z[0, r]
    ck, sk = c1, s1
    for k in range(1, H + 1):
        for r in range(6):
            q[r] += Z[2 * k - 1, r] * ck + Z[2 * k, r] * sk
        ck, sk = ck * c1 - sk * s1, sk * c1 + ck * s1


@numba.njit(cache=True, error_model="numpy")
def _stiffness_bound(Z, B, kind, params, Minv, n):
    """Largest row sum of ``|M^-1 K(q(theta))|`` over n phases: a bound on omega^2."""
    q = np.empty(6)
    K = np.empty((6, 6))
    G = np.empty((6, 6))
    best = 0.0
    for j in range(n):
        _orbit_state(Z, 2.0 * math.pi * j / n, q)
        kernels.tangent_stiffness(q, B, kind, params, K)
        for r in range(6):
            for c in range(6):
                acc = 0.0
                for m in range(6):
                    acc += Minv[r, m] * K[m, c]
                G[r, c] = acc
        for r in range(6):
            s = 0.0
            for c in range(6):
                s += abs(G[r, c])
            if s > best:
                best = s
    return best


@numba.njit(cache=True, error_model="numpy", fastmath=True)
def _stage(G, MinvC, X, a, K, Y, b, S, out):
    """One RK stage: ``out = A(X + a K)`` with ``A = [[0, I], [-G, -M^-1 C]]`` (12, 12),
    and ``Y += b out``; S is scratch. Rows are contiguous: the inner loops run over the
    12 columns."""
    for r in range(12):
        for c in range(12):
            S[r, c] = X[r, c] + a * K[r, c]
    for r in range(6):
        for c in range(12):
            out[r, c] = S[6 + r, c]
    for r in range(6):
        o = out[6 + r]
        for c in range(12):
            o[c] = 0.0
        for m in range(6):
            g = G[r, m]
            d = MinvC[r, m]
            sm = S[m]
            sv = S[6 + m]
            for c in range(12):
                o[c] -= g * sm[c] + d * sv[c]
    for r in range(12):
        for c in range(12):
            Y[r, c] += b * out[r, c]


@numba.njit(cache=True, error_model="numpy")
def _monodromy(Z, omega, B, kind, params, Minv, MinvC, n_steps, Phi):
    """Fundamental matrix over one period by RK4 with ``n_steps`` equal steps."""
    period = 2.0 * math.pi / omega
    h = period / n_steps
    q = np.empty(6)
    K = np.empty((6, 6))
    # M^-1 K at the 2 n_steps + 1 half-step phases (stages 2 and 3 share the midpoint)
    G = np.empty((2 * n_steps + 1, 6, 6))
    for j in range(2 * n_steps + 1):
        _orbit_state(Z, math.pi * j / n_steps, q)
        kernels.tangent_stiffness(q, B, kind, params, K)
        for r in range(6):
            for c in range(6):
                acc = 0.0
                for m in range(6):
                    acc += Minv[r, m] * K[m, c]
                G[j, r, c] = acc
    for r in range(12):
        for c in range(12):
            Phi[r, c] = 1.0 if r == c else 0.0
    k0 = np.zeros((12, 12))
    k1 = np.empty((12, 12))
    k2 = np.empty((12, 12))
    k3 = np.empty((12, 12))
    k4 = np.empty((12, 12))
    Y = np.empty((12, 12))
    S = np.empty((12, 12))
    for n in range(n_steps):
        # Y accumulates Phi + h/6 (k1 + 2 k2 + 2 k3 + k4), written back at the end
        for r in range(12):
            for c in range(12):
                Y[r, c] = Phi[r, c]
        _stage(G[2 * n], MinvC, Phi, 0.0, k0, Y, h / 6.0, S, k1)
        _stage(G[2 * n + 1], MinvC, Phi, 0.5 * h, k1, Y, h / 3.0, S, k2)
        _stage(G[2 * n + 1], MinvC, Phi, 0.5 * h, k2, Y, h / 3.0, S, k3)
        _stage(G[2 * n + 2], MinvC, Phi, h, k3, Y, h / 6.0, S, k4)
        for r in range(12):
            for c in range(12):
                Phi[r, c] = Y[r, c]


def steps_for(Z, omega, arrays, Minv, MinvC, resolution: float = 0.2) -> int:
    """RK4 steps per period: ``h * max(omega_inst, |M^-1 C|, H Omega) <= resolution``.

    ``omega_inst`` bounds the fastest instantaneous natural frequency along the orbit
    (row-sum bound of ``M^-1 K(t)``); ``H Omega`` is the orbit's highest harmonic (K(t)
    has harmonics up to 2H, the upper half of them products of the orbit's small high
    harmonics: resolving 2H Omega instead changed the exponents' real parts by < 5e-7 on
    the eccentric QZS raft at Omega 0.05-0.62). With 0.2 the RK4 error of the exponents'
    real parts is about ``5e-6`` at the raft's fastest mode (omega 2.1), far less at the
    slower modes whose multipliers cross the unit circle.
    """
    B, kind, params = arrays
    H = (Z.shape[0] - 1) // 2
    n_probe = max(16, 8 * H)
    w2 = _stiffness_bound(Z, B, kind, params, Minv, n_probe)
    rate = max(math.sqrt(max(w2, 0.0)), float(np.max(np.sum(np.abs(MinvC), axis=1))),
               H * omega, omega)
    period = 2.0 * math.pi / omega
    return max(16, int(math.ceil(period * rate / resolution)))


def monodromy(Z, omega, arrays, Minv, MinvC, n_steps: int | None = None):
    """Monodromy matrix (12, 12) of the orbit ``Z`` (2H+1, 6) at Omega."""
    Z = np.ascontiguousarray(Z, dtype=float)
    if n_steps is None:
        n_steps = steps_for(Z, omega, arrays, Minv, MinvC)
    B, kind, params = arrays
    Phi = np.empty((12, 12))
    _monodromy(Z, float(omega), B, kind, params, Minv, MinvC, int(n_steps), Phi)
    return Phi


def floquet_multipliers(Z, omega, arrays, Minv, MinvC, n_steps: int | None = None):
    """Multipliers (12,) sorted by decreasing modulus, and the exponents ``log(mu)/T``."""
    Phi = monodromy(Z, omega, arrays, Minv, MinvC, n_steps)
    if not np.all(np.isfinite(Phi)):
        raise ValueError("non-finite monodromy matrix")
    mu = np.linalg.eigvals(Phi)
    order = np.argsort(-np.abs(mu), kind="stable")
    mu = mu[order]
    period = 2.0 * math.pi / omega
    with np.errstate(divide="ignore"):
        lam = np.log(mu.astype(complex)) / period
    return mu, lam
