"""Lowering of a System for the compiled right-hand side: linear part + nonlinear axes.

Most isolator axes of a raft are linear (the paper's lateral springs: 16 of 24 axes).
Their contribution to the generalized force is ``L (q, q')`` with a constant (6, 12)
matrix, so the compiled right-hand side evaluates the model kernel only on the
nonlinear axes, packed three to a slot, and adds ``L (q, q')``.

Nothing here re-implements the physics: ``L`` is extracted column by column from the
model's own kernel :func:`hslds.model.kernels.generalized_force` applied to unit states
(exact, because those axes are linear), and the nonlinear axes are evaluated by
:func:`hslds.model.kernels.generalized_and_transmitted_force` on a subset of the lowered
arrays ``System.arrays``. The kernel treats every (isolator, axis) entry independently,
so any packing of entries into ``(slot, 3)`` rows is equivalent.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...model import System, kernels

__all__ = ["LoweredRHS", "lower_rhs"]


@dataclass(frozen=True)
class LoweredRHS:
    """Arrays of the compiled right-hand side ``R(q, v) = L (q, v) + kernel(q, v; sub)``.

    Attributes
    ----------
    L : ndarray (6, 12)
        Linear generalized force ``[K_lin | C]`` of the axes moved out of the kernel call.
    B, T, kind, params, damp : ndarrays
        Lowered arrays of the entries still evaluated by the kernel (``(S, 3, ...)``).
    n_kernel_axes : int
        Axes the kernel evaluates per call (``3 S``, padding included).
    split : bool
        Whether linear axes were moved into ``L``.
    """

    L: np.ndarray
    B: np.ndarray
    T: np.ndarray
    kind: np.ndarray
    params: np.ndarray
    damp: np.ndarray
    n_kernel_axes: int
    split: bool


def lower_rhs(system: System, split: bool = True) -> LoweredRHS:
    """Lower ``system`` for the compiled integrator.

    Parameters
    ----------
    system : System
    split : bool
        True: linear axes (``law.is_linear``) and all viscous damping go into ``L``, the
        kernel sees only the nonlinear axes (undamped). False: the kernel sees the full
        ``System.arrays`` and ``L = 0``.
    """
    B, T, kind, params, damp = system.arrays
    if not split:
        return LoweredRHS(np.zeros((6, 12)), B, T, kind, params, damp, 3 * B.shape[0], False)
    n = system.n_isolators
    linear = np.array([[law.is_linear for law in iso.laws] for iso in system.isolators],
                      dtype=bool)
    # linear axes only (nonlinear axes replaced by the zero polynomial), with damping
    kind_lin = np.where(linear, kind, 0).astype(np.int64)
    params_lin = np.where(linear[..., None], params, 0.0)
    zero_damp = np.zeros_like(damp)
    L = np.zeros((6, 12))
    gen = np.empty(6)
    trans = np.empty(3)
    zeros = np.zeros(6)
    for j in range(6):
        e = np.zeros(6)
        e[j] = 1.0
        # stiffness column: linear laws only, no damping
        kernels.generalized_and_transmitted_force(e, zeros, B, T, kind_lin, params_lin,
                                                  zero_damp, gen, trans)
        L[:, j] = gen
        # damping column: all axes' dampers, laws switched off
        kernels.generalized_and_transmitted_force(zeros, e, B, T, kind_lin,
                                                  np.zeros_like(params), damp, gen, trans)
        L[:, 6 + j] = gen
    entries = [(i, a) for i in range(n) for a in range(3) if not linear[i, a]]
    S = (len(entries) + 2) // 3
    Bn = np.zeros((S, 3, 6))
    Tn = np.zeros((S, 3, 3))
    kn = np.zeros((S, 3), dtype=np.int64)
    pn = np.zeros((S, 3, params.shape[2]))
    dn = np.zeros((S, 3))
    for m, (i, a) in enumerate(entries):
        Bn[m // 3, m % 3] = B[i, a]
        Tn[m // 3, m % 3] = T[i, a]
        kn[m // 3, m % 3] = kind[i, a]
        pn[m // 3, m % 3] = params[i, a]
    return LoweredRHS(L, np.ascontiguousarray(Bn), np.ascontiguousarray(Tn), kn,
                      np.ascontiguousarray(pn), dn, 3 * S, True)


def evaluate(lowered: LoweredRHS, q, v) -> np.ndarray:
    """Generalized force ``R(q, v)`` from the lowered arrays (for tests), (6,)."""
    gen = np.empty(6)
    trans = np.empty(3)
    q = np.ascontiguousarray(q, dtype=float)
    v = np.ascontiguousarray(v, dtype=float)
    kernels.generalized_and_transmitted_force(q, v, lowered.B, lowered.T, lowered.kind,
                                              lowered.params, lowered.damp, gen, trans)
    return gen + lowered.L @ np.concatenate([q, v])
