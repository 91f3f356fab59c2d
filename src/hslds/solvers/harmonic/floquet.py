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
def _minv_stiffness(q, B, kind, params, Minv, MinvKlin, K, G):
    """``G = M^-1 K(q)``: the kernel's tangent stiffness of the axes in ``B`` plus the
    constant ``M^-1 K_lin`` of the linear axes left out of them (6, 6); K is scratch.
    An empty ``Minv`` (0, 0) stands for the identity."""
    kernels.tangent_stiffness(q, B, kind, params, K)
    if Minv.shape[0] == 0:  # M = I (as the paper's units make it): no product
        for r in range(6):
            for c in range(6):
                G[r, c] = MinvKlin[r, c] + K[r, c]
        return
    for r in range(6):
        for c in range(6):
            acc = MinvKlin[r, c]
            for m in range(6):
                acc += Minv[r, m] * K[m, c]
            G[r, c] = acc


@numba.njit(cache=True, error_model="numpy")
def _stiffness_bound(Z, B, kind, params, Minv, MinvKlin, n):
    """Largest row sum of ``|M^-1 K(q(theta))|`` over n phases: a bound on omega^2."""
    q = np.empty(6)
    K = np.empty((6, 6))
    G = np.empty((6, 6))
    best = 0.0
    for j in range(n):
        _orbit_state(Z, 2.0 * math.pi * j / n, q)
        _minv_stiffness(q, B, kind, params, Minv, MinvKlin, K, G)
        for r in range(6):
            s = 0.0
            for c in range(6):
                s += abs(G[r, c])
            if s > best:
                best = s
    return best


@numba.njit(cache=True, error_model="numpy", fastmath=True, inline="always")
def _rate(G, D, P, V, out):
    """Lower half of ``A X``, ``out = -G P - D V`` (6, 12), for ``X = [P; V]`` and
    ``A = [[0, I], [-G, -D]]`` (its upper half is V). The inner loops run over the 12
    contiguous columns."""
    for r in range(6):
        o = out[r]
        for c in range(12):
            o[c] = 0.0
        for m in range(6):
            g = G[r, m]
            d = D[r, m]
            pm = P[m]
            vm = V[m]
            for c in range(12):
                o[c] -= g * pm[c] + d * vm[c]


@numba.njit(cache=True, error_model="numpy", fastmath=True)
def _segment(Z, omega, B, kind, params, Minv, MinvC, MinvKlin, h, j0, j1, Phi):
    """Fundamental matrix ``Phi`` (12, 12) over RK4 steps ``j0 .. j1 - 1`` of size h,
    from the identity (``j0 = 0, j1 = n_steps``: the monodromy matrix).

    ``M^-1 K`` is evaluated at each step's start, midpoint (stages 2 and 3) and end (the
    next step's start) along the way. The state is kept as its halves ``P = Phi[:6]``,
    ``V = Phi[6:]``: the stages' upper halves are V plus multiples of the lower ones, so
    only the lower halves (:func:`_rate`) are computed. (Two segments in parallel threads
    were tried: on the shared 2-core machine the wait for the second thread made it
    4x slower.)
    """
    q = np.empty(6)
    K = np.empty((6, 6))
    Ga = np.empty((6, 6))
    Gm = np.empty((6, 6))
    Gb = np.empty((6, 6))
    P = np.zeros((6, 12))
    V = np.zeros((6, 12))
    for r in range(6):
        P[r, r] = 1.0
        V[r, 6 + r] = 1.0
    Ps = np.empty((6, 12))
    Vs = np.empty((6, 12))
    a1 = np.empty((6, 12))
    a2 = np.empty((6, 12))
    a3 = np.empty((6, 12))
    a4 = np.empty((6, 12))
    h2 = 0.5 * h
    h6 = h / 6.0
    dth = 0.5 * omega * h  # phase of half a step
    _orbit_state(Z, 2.0 * dth * j0, q)
    _minv_stiffness(q, B, kind, params, Minv, MinvKlin, K, Gb)
    for n in range(j0, j1):
        Ga, Gb = Gb, Ga
        _orbit_state(Z, dth * (2 * n + 1), q)
        _minv_stiffness(q, B, kind, params, Minv, MinvKlin, K, Gm)
        _orbit_state(Z, dth * (2 * n + 2), q)
        _minv_stiffness(q, B, kind, params, Minv, MinvKlin, K, Gb)
        # k1 = [V; a1]
        _rate(Ga, MinvC, P, V, a1)
        # k2 = [V + h/2 a1; a2] at X + h/2 k1
        for r in range(6):
            for c in range(12):
                Ps[r, c] = P[r, c] + h2 * V[r, c]
                Vs[r, c] = V[r, c] + h2 * a1[r, c]
        _rate(Gm, MinvC, Ps, Vs, a2)
        # k3 = [V + h/2 a2; a3] at X + h/2 k2
        for r in range(6):
            for c in range(12):
                Ps[r, c] = P[r, c] + h2 * (V[r, c] + h2 * a1[r, c])
                Vs[r, c] = V[r, c] + h2 * a2[r, c]
        _rate(Gm, MinvC, Ps, Vs, a3)
        # k4 = [V + h a3; a4] at X + h k3
        for r in range(6):
            for c in range(12):
                Ps[r, c] = P[r, c] + h * (V[r, c] + h2 * a2[r, c])
                Vs[r, c] = V[r, c] + h * a3[r, c]
        _rate(Gb, MinvC, Ps, Vs, a4)
        # X += h/6 (k1 + 2 k2 + 2 k3 + k4)
        for r in range(6):
            for c in range(12):
                v = V[r, c]
                k2t = v + h2 * a1[r, c]
                k3t = v + h2 * a2[r, c]
                k4t = v + h * a3[r, c]
                P[r, c] += h6 * (v + 2.0 * (k2t + k3t) + k4t)
                V[r, c] += h6 * (a1[r, c] + 2.0 * (a2[r, c] + a3[r, c]) + a4[r, c])
    for r in range(6):
        for c in range(12):
            Phi[r, c] = P[r, c]
            Phi[6 + r, c] = V[r, c]


def _unpack(arrays, Minv):
    """``(B, kind, params)`` of the kernel's axes and ``M^-1 K_lin``: ``arrays`` is
    ``(B, kind, params)`` (all axes) or ``(B, kind, params, K_lin)`` with the constant
    tangent stiffness ``K_lin`` (6, 6) of linear axes left out of ``B`` (the lowering of
    :func:`hslds.solvers.timeint.lowering.lower_rhs`: the kernel then runs on the
    nonlinear axes only)."""
    if len(arrays) == 4:
        B, kind, params, Klin = arrays
        MinvKlin = np.ascontiguousarray(Minv @ Klin)
    else:
        B, kind, params = arrays
        MinvKlin = np.zeros((6, 6))
    if np.array_equal(Minv, np.eye(6)):
        Minv = _IDENTITY
    return B, kind, params, MinvKlin, Minv


_IDENTITY = np.empty((0, 0))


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
    B, kind, params, MinvKlin, Mi = _unpack(arrays, Minv)
    H = (Z.shape[0] - 1) // 2
    n_probe = max(16, 8 * H)
    w2 = _stiffness_bound(Z, B, kind, params, Mi, MinvKlin, n_probe)
    rate = max(math.sqrt(max(w2, 0.0)), float(np.max(np.sum(np.abs(MinvC), axis=1))),
               H * omega, omega)
    period = 2.0 * math.pi / omega
    return max(16, int(math.ceil(period * rate / resolution)))


def monodromy(Z, omega, arrays, Minv, MinvC, n_steps: int | None = None):
    """Monodromy matrix (12, 12) of the orbit ``Z`` (2H+1, 6) at Omega."""
    Z = np.ascontiguousarray(Z, dtype=float)
    if n_steps is None:
        n_steps = steps_for(Z, omega, arrays, Minv, MinvC)
    B, kind, params, MinvKlin, Mi = _unpack(arrays, Minv)
    Phi = np.empty((12, 12))
    n_steps = int(n_steps)
    _segment(Z, float(omega), B, kind, params, Mi, MinvC, MinvKlin,
             2.0 * math.pi / omega / n_steps, 0, n_steps, Phi)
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
