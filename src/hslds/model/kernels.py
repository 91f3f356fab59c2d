"""Compiled kernels of the rigid-body-on-N-isolators model (paper Eq. 1).

These are the single implementation of the model's physics used by every compiled
solver. They work on the lowered arrays of a :class:`~hslds.model.system.System`:

``B``      (N, 3, 6)  ``T_i G_i``: local deflection of isolator i is ``B[i] @ q``
``T``      (N, 3, 3)  ``T_i``: global-to-local rotation
``kind``   (N, 3)     law code per isolator and local axis
``params`` (N, 3, P)  lowered law parameters
``damp``   (N, 3)     viscous damping per local axis

All functions write into caller-provided output arrays so that solver loops allocate
nothing.
"""

from __future__ import annotations

import numba
import numpy as np

from .laws import axis_force

__all__ = [
    "generalized_force",
    "generalized_and_transmitted_force",
    "local_isolator_forces",
    "tangent_stiffness",
]


@numba.njit(cache=True)
def generalized_force(q, qd, B, kind, params, damp, out):
    """``out[:] = sum_i G_i^T T_i^T f_i(q, qd)`` (everything in Eq. 1 but M q'' and F)."""
    for j in range(6):
        out[j] = 0.0
    n = B.shape[0]
    for i in range(n):
        for a in range(3):
            u = 0.0
            du = 0.0
            for j in range(6):
                u += B[i, a, j] * q[j]
                du += B[i, a, j] * qd[j]
            f, _ = axis_force(kind[i, a], params[i, a], u)
            f += damp[i, a] * du
            for j in range(6):
                out[j] += B[i, a, j] * f


@numba.njit(cache=True)
def generalized_and_transmitted_force(q, qd, B, T, kind, params, damp, gen, trans):
    """Generalized force (6,) and total force on the foundation (3,), global axes (Eq. 13)."""
    for j in range(6):
        gen[j] = 0.0
    for j in range(3):
        trans[j] = 0.0
    n = B.shape[0]
    for i in range(n):
        for a in range(3):
            u = 0.0
            du = 0.0
            for j in range(6):
                u += B[i, a, j] * q[j]
                du += B[i, a, j] * qd[j]
            f, _ = axis_force(kind[i, a], params[i, a], u)
            f += damp[i, a] * du
            for j in range(6):
                gen[j] += B[i, a, j] * f
            for j in range(3):
                trans[j] += T[i, a, j] * f


@numba.njit(cache=True)
def local_isolator_forces(q, qd, B, kind, params, damp, u_out, f_out, k_out):
    """Local deflections, forces and tangent stiffnesses of every isolator, (N, 3) each."""
    n = B.shape[0]
    for i in range(n):
        for a in range(3):
            u = 0.0
            du = 0.0
            for j in range(6):
                u += B[i, a, j] * q[j]
                du += B[i, a, j] * qd[j]
            f, k = axis_force(kind[i, a], params[i, a], u)
            u_out[i, a] = u
            f_out[i, a] = f + damp[i, a] * du
            k_out[i, a] = k


@numba.njit(cache=True)
def tangent_stiffness(q, B, kind, params, K):
    """``K[:, :] = sum_i B_i^T diag(df/du) B_i`` at state ``q`` (6, 6)."""
    for r in range(6):
        for c in range(6):
            K[r, c] = 0.0
    n = B.shape[0]
    for i in range(n):
        for a in range(3):
            u = 0.0
            for j in range(6):
                u += B[i, a, j] * q[j]
            _, k = axis_force(kind[i, a], params[i, a], u)
            for r in range(6):
                br = B[i, a, r] * k
                for c in range(6):
                    K[r, c] += br * B[i, a, c]


@numba.njit(cache=True)
def all_finite(a):
    """True when every entry of the 1-D float array ``a`` is finite (fast input check)."""
    for k in range(a.shape[0]):
        if not np.isfinite(a[k]):
            return False
    return True


# ---------------------------------------------------------------- batch wrappers
@numba.njit(cache=True)
def batch_generalized_force(q, qd, B, kind, params, damp, out):
    for s in range(q.shape[0]):
        generalized_force(q[s], qd[s], B, kind, params, damp, out[s])


@numba.njit(cache=True)
def batch_generalized_and_transmitted(q, qd, B, T, kind, params, damp, gen, trans):
    for s in range(q.shape[0]):
        generalized_and_transmitted_force(q[s], qd[s], B, T, kind, params, damp, gen[s], trans[s])


@numba.njit(cache=True)
def batch_local_isolator_forces(q, qd, B, kind, params, damp, u, f, k):
    for s in range(q.shape[0]):
        local_isolator_forces(q[s], qd[s], B, kind, params, damp, u[s], f[s], k[s])


@numba.njit(cache=True)
def batch_tangent_stiffness(q, B, kind, params, K):
    for s in range(q.shape[0]):
        tangent_stiffness(q[s], B, kind, params, K[s])


def empty_like_batch(batch_shape, *trailing):
    return np.empty(tuple(batch_shape) + tuple(trailing))
