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

from .laws import (
    KIND_POLYNOMIAL,
    axis_force,
    cubic_force,
    law_params_at,
    other_law_force_p,
    polynomial_force,
)

__all__ = [
    "generalized_sums",
    "polynomial_block",
    "polynomial_block_sums",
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
def _add_axis_row(g, W, i, a, f):
    """``g + f W[i, a]`` for the tuple ``g`` of six sums (the accumulation of
    :func:`generalized_sums`)."""
    return (g[0] + W[i, a, 0] * f, g[1] + W[i, a, 1] * f, g[2] + W[i, a, 2] * f,
            g[3] + W[i, a, 3] * f, g[4] + W[i, a, 4] * f, g[5] + W[i, a, 5] * f)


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
    :func:`~hslds.model.laws.axis_force` for every axis. Sums are kept in a tuple of
    locals, which the compiler keeps in registers (it cannot for an output array that
    might alias).
    """
    g = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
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
            g = _add_axis_row(g, W, i, a, f)
    if other:
        for i in range(n):
            for a in range(3):
                if kind[i, a] == KIND_POLYNOMIAL:
                    continue
                f, _ = other_law_force_p(kind[i, a], law_params_at(params, i, a),
                                         axis_deflection(B, i, a, q))
                f += damp[i, a] * axis_deflection(B, i, a, qd)
                g = _add_axis_row(g, W, i, a, f)
    return g


#: lanes the polynomial block is padded to (AVX2: four doubles)
BLOCK_LANES = 4


@numba.njit(cache=True, inline="always", error_model="numpy")
def _block_or_rest(kind, params, damp, i, a):
    """Where :func:`polynomial_block` puts entry ``(i, a)``: 1 the block (an undamped
    polynomial law of degree 1-3), 2 the rest, 0 neither (the zero law, undamped)."""
    poly = kind[i, a] == KIND_POLYNOMIAL
    if poly and params[i, a, 0] == 0.0 and damp[i, a] == 0.0:
        return 0
    if poly and params[i, a, 0] <= 3.0 and damp[i, a] == 0.0:
        return 1
    return 2


@numba.njit(cache=True, inline="always", error_model="numpy")
def add_row8(g, M, k, x):
    """``g + x M[k, :8]`` for a tuple ``g`` of eight sums: kept in registers, two vector
    operations (the accumulation of the block's and the integrator's linear sums)."""
    return (g[0] + M[k, 0] * x, g[1] + M[k, 1] * x, g[2] + M[k, 2] * x, g[3] + M[k, 3] * x,
            g[4] + M[k, 4] * x, g[5] + M[k, 5] * x, g[6] + M[k, 6] * x, g[7] + M[k, 7] * x)


@numba.njit(cache=True, error_model="numpy")
def polynomial_block(B, W, kind, params, damp):
    """Split lowered entries into a polynomial block and the rest, for
    :func:`polynomial_block_sums` plus :func:`generalized_sums` on the rest.

    The block holds the undamped polynomial axes of degree 1-3 (the paper's law, its
    HSLDS relatives, linear springs), in entry order, transposed so that one loop over
    them vectorises: ``Bt`` (6, K) deflection rows, ``Wt`` (K, 8) accumulation rows
    (columns 6, 7 zero, two full vectors), ``P`` (3, K) the coefficients of ``u, u^2,
    u^3``; K is padded to a multiple of :data:`BLOCK_LANES` with zero entries. Every
    other entry (other laws, higher degrees, damped axes) goes, three to a slot, into
    the rest arrays ``Br, Wr, kindr, paramsr, dampr`` (shape ``(0, 3, ...)`` when none
    is left, so their loop costs nothing); the zero law, undamped, into neither.
    """
    n = B.shape[0]
    m_blk = 0
    m_rest = 0
    for i in range(n):
        for a in range(3):
            where = _block_or_rest(kind, params, damp, i, a)
            m_blk += where == 1
            m_rest += where == 2
    K = (m_blk + BLOCK_LANES - 1) // BLOCK_LANES * BLOCK_LANES
    Bt = np.zeros((6, K))
    Wt = np.zeros((K, 8))
    P = np.zeros((3, K))
    S = (m_rest + 2) // 3
    Br = np.zeros((S, 3, 6))
    Wr = np.zeros((S, 3, 6))
    kindr = np.zeros((S, 3), dtype=np.int64)
    paramsr = np.zeros((S, 3, params.shape[2]))
    dampr = np.zeros((S, 3))
    kb = 0
    kr = 0
    for i in range(n):
        for a in range(3):
            where = _block_or_rest(kind, params, damp, i, a)
            if where == 1:
                for c in range(6):
                    Bt[c, kb] = B[i, a, c]
                    Wt[kb, c] = W[i, a, c]
                for c in range(3):
                    P[c, kb] = params[i, a, 1 + c]
                kb += 1
            elif where == 2:
                s, b = kr // 3, kr % 3
                for c in range(6):
                    Br[s, b, c] = B[i, a, c]
                    Wr[s, b, c] = W[i, a, c]
                kindr[s, b] = kind[i, a]
                for c in range(params.shape[2]):
                    paramsr[s, b, c] = params[i, a, c]
                dampr[s, b] = damp[i, a]
                kr += 1
    return Bt, Wt, P, Br, Wr, kindr, paramsr, dampr


@numba.njit(cache=True, inline="always", error_model="numpy")
def polynomial_block_sums(q, Bt, Wt, P, f):
    """``sum_k Wt[k]^T f_k`` with ``f_k = cubic_force(P[:, k], Bt[:, k] . q)`` over the
    block of :func:`polynomial_block`, as eight scalars (the last two zero).

    The same sums as :func:`generalized_sums` on those entries, in the same order, bit
    for bit (the laws through :func:`~hslds.model.laws.cubic_force`, the padding adds
    zeros), at half its cost: no branch per entry, so the deflections and forces
    vectorise over the entries (into the scratch ``f``, length K) and the eight sums
    into two vector registers (measured on the paper's raft: 23 against 47 ns).
    """
    n = Bt.shape[1]
    q0 = q[0]
    q1 = q[1]
    q2 = q[2]
    q3 = q[3]
    q4 = q[4]
    q5 = q[5]
    for k in range(n):
        u = ((Bt[0, k] * q0 + Bt[1, k] * q1) + (Bt[2, k] * q2 + Bt[3, k] * q3)
             + (Bt[4, k] * q4 + Bt[5, k] * q5))
        f[k] = cubic_force(P[0, k], P[1, k], P[2, k], u)
    g = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    for k in range(n):
        g = add_row8(g, Wt, k, f[k])
    return g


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
