"""Compiled kernels of the rigid-body-on-N-isolators model (paper Eq. 1).

These are the single implementation of the model's physics used by every compiled
solver. They work on the lowered arrays of a :class:`~hslds.model.system.System`:

``B``      (N, 3, 6)  ``T_i G_i``: local deflection of isolator i is ``B[i] @ q``
``T``      (N, 3, 3)  ``T_i``: global-to-local rotation
``kind``   (N, 3)     law code per isolator and local axis
``params`` (N, 3, P)  lowered law parameters
``damp``   (N, 3)     viscous damping per local axis

All functions write into caller-provided output arrays so that solver loops allocate
nothing. They compile with ``error_model="numpy"`` and call no function that can raise
(the laws are inlined): numba then prunes the reference counting of the array
arguments, which otherwise costs ~150 ns per call.
"""

from __future__ import annotations

import numba
import numpy as np

from .laws import KIND_POLYNOMIAL, axis_force, law_params_at, other_law_force_p, polynomial_force

__all__ = [
    "generalized_sums",
    "generalized_force",
    "generalized_and_transmitted_force",
    "local_isolator_forces",
    "tangent_stiffness",
]


@numba.njit(cache=True, inline="always", error_model="numpy")
def axis_deflection(B, i, a, x):
    """``B[i, a] . x``: deflection (rate) of isolator i along its axis a (Eq. 1 kinematics).

    Written out, six independent products summed pairwise: a loop would chain them.
    """
    return ((B[i, a, 0] * x[0] + B[i, a, 1] * x[1]) + (B[i, a, 2] * x[2] + B[i, a, 3] * x[3])
            + (B[i, a, 4] * x[4] + B[i, a, 5] * x[5]))


@numba.njit(cache=True, inline="always", error_model="numpy")
def generalized_sums(q, qd, B, W, kind, params, damp):
    """``sum_i W_i^T f_i`` as six scalars, ``f_i`` the isolator forces at the deflections
    ``B_i q`` (rates ``B_i qd``): the one loop behind the force kernels.

    ``W = B`` gives the generalized force (Eq. 1). The time integrator passes ``W_i =
    B_i M^-T`` (``W[i, a] = M^-1 B[i, a]``), which gives ``M^-1`` times it directly, so
    that no product with ``M^-1`` follows on the critical path of each stage.

    Inlined into its callers: a compiled call with this many array arguments costs
    ~200 ns, more than the whole sum for the paper's raft (~80 ns).

    Polynomial axes are evaluated in a first pass free of calls; other laws, if any, in a
    second pass through :func:`~hslds.model.laws.other_law_force_p`. Together this is
    :func:`~hslds.model.laws.axis_force` for every axis. Sums are kept in locals, which the
    compiler keeps in registers (it cannot for an output array that might alias).
    """
    g0 = g1 = g2 = g3 = g4 = g5 = 0.0
    n = B.shape[0]
    other = False
    for i in range(n):
        for a in range(3):
            if kind[i, a] != KIND_POLYNOMIAL:
                other = True
                continue
            c = damp[i, a]
            if params[i, a, 0] == 0.0 and c == 0.0:
                continue  # the zero law, undamped (free axes, the integrator's padding)
            f, _ = polynomial_force(params, i, a, axis_deflection(B, i, a, q))
            if c != 0.0:
                # undamped axes (e.g. the integrator's split RHS, where all damping is
                # in its linear part) skip the deflection rate
                f += c * axis_deflection(B, i, a, qd)
            g0 += W[i, a, 0] * f
            g1 += W[i, a, 1] * f
            g2 += W[i, a, 2] * f
            g3 += W[i, a, 3] * f
            g4 += W[i, a, 4] * f
            g5 += W[i, a, 5] * f
    if other:
        for i in range(n):
            for a in range(3):
                if kind[i, a] == KIND_POLYNOMIAL:
                    continue
                f, _ = other_law_force_p(kind[i, a], law_params_at(params, i, a),
                                         axis_deflection(B, i, a, q))
                f += damp[i, a] * axis_deflection(B, i, a, qd)
                g0 += W[i, a, 0] * f
                g1 += W[i, a, 1] * f
                g2 += W[i, a, 2] * f
                g3 += W[i, a, 3] * f
                g4 += W[i, a, 4] * f
                g5 += W[i, a, 5] * f
    return g0, g1, g2, g3, g4, g5


@numba.njit(cache=True, inline="always", error_model="numpy")
def generalized_force(q, qd, B, kind, params, damp, out):
    """``out[:] = sum_i G_i^T T_i^T f_i(q, qd)`` (everything in Eq. 1 but M q'' and F)."""
    g0, g1, g2, g3, g4, g5 = generalized_sums(q, qd, B, B, kind, params, damp)
    out[0] = g0
    out[1] = g1
    out[2] = g2
    out[3] = g3
    out[4] = g4
    out[5] = g5


@numba.njit(cache=True, inline="always", error_model="numpy")
def generalized_and_transmitted_force(q, qd, B, T, kind, params, damp, gen, trans):
    """Generalized force (6,) and total force on the foundation (3,), global axes (Eq. 13).

    The total force on the foundation is ``sum_i T_i^T f_i``, which is the translational
    part of the generalized force (the first three columns of ``G_i`` are the identity);
    ``T`` is kept in the signature for callers that lower systems their own way.
    """
    generalized_force(q, qd, B, kind, params, damp, gen)
    trans[0] = gen[0]
    trans[1] = gen[1]
    trans[2] = gen[2]


@numba.njit(cache=True, error_model="numpy")
def local_isolator_forces(q, qd, B, kind, params, damp, u_out, f_out, k_out):
    """Local deflections, forces and tangent stiffnesses of every isolator, (N, 3) each.

    Not inlined: the integrator calls it once per sample of a point's final window only,
    and each inlined copy of the law dispatcher costs seconds of compilation.
    """
    n = B.shape[0]
    for i in range(n):
        for a in range(3):
            u = axis_deflection(B, i, a, q)
            du = axis_deflection(B, i, a, qd)
            f, k = axis_force(kind[i, a], params, i, a, u)
            u_out[i, a] = u
            f_out[i, a] = f + damp[i, a] * du
            k_out[i, a] = k


@numba.njit(cache=True, error_model="numpy")
def tangent_stiffness(q, B, kind, params, K):
    """``K[:, :] = sum_i B_i^T diag(df/du) B_i`` at state ``q`` (6, 6)."""
    for r in range(6):
        for c in range(6):
            K[r, c] = 0.0
    n = B.shape[0]
    for i in range(n):
        for a in range(3):
            _, k = axis_force(kind[i, a], params, i, a, axis_deflection(B, i, a, q))
            for r in range(6):
                br = B[i, a, r] * k
                for c in range(6):
                    K[r, c] += br * B[i, a, c]


@numba.njit(cache=True, error_model="numpy")
def all_finite(a):
    """True when every entry of the 1-D float array ``a`` is finite (fast input check)."""
    for k in range(a.shape[0]):
        if not np.isfinite(a[k]):
            return False
    return True


# ---------------------------------------------------------------- batch wrappers
@numba.njit(cache=True, error_model="numpy")
def batch_generalized_force(q, qd, B, kind, params, damp, out):
    for s in range(q.shape[0]):
        generalized_force(q[s], qd[s], B, kind, params, damp, out[s])


@numba.njit(cache=True, error_model="numpy")
def batch_generalized_and_transmitted(q, qd, B, T, kind, params, damp, gen, trans):
    for s in range(q.shape[0]):
        generalized_and_transmitted_force(q[s], qd[s], B, T, kind, params, damp, gen[s], trans[s])


@numba.njit(cache=True, error_model="numpy")
def batch_local_isolator_forces(q, qd, B, kind, params, damp, u, f, k):
    for s in range(q.shape[0]):
        local_isolator_forces(q[s], qd[s], B, kind, params, damp, u[s], f[s], k[s])


@numba.njit(cache=True, error_model="numpy")
def batch_tangent_stiffness(q, B, kind, params, K):
    for s in range(q.shape[0]):
        tangent_stiffness(q[s], B, kind, params, K[s])


def empty_like_batch(batch_shape, *trailing):
    return np.empty(tuple(batch_shape) + tuple(trailing))
