"""The flow map of the equations of motion, compiled: the state at t1 from a state at t0.

``flow(system, excitation, omega, y0, t1)`` integrates ``M q'' + R(q, q') = F(t)`` (paper
Eq. 1, with ``F(t) = Re(A(Omega) e^{i Omega t})``) from ``(t0, y0)`` to ``t1`` for many
initial states at once, in parallel, on the same compiled Dormand-Prince engine as the
steady state (the model kernel, the same step, error norm and step control). It is the
primitive of shooting methods: a periodic orbit is a fixed point of the flow over one
period, and its monodromy matrix is the Jacobian of that flow, which
:func:`flow_jacobian` gives by finite differences along one shared step sequence (the
perturbed starts replay the base trajectory's steps, so the difference quotients are
smooth in the perturbation; Bock's internal numerical differentiation), 12 (or 24,
central) perturbed starts in parallel.

States are ``y = (q, q')`` (12,) in the system's units; times in its time unit.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from ..._validation import as_real_array, check_in_range, check_positive
from ...model import Excitation, System
from . import _core
from .batch import design_of

__all__ = ["FlowResult", "flow", "flow_jacobian"]

_METHODS = {"DormandPrince": _core.METHOD_DP5, "Tsit5": _core.METHOD_TS5,
            "DormandPrince853": _core.METHOD_DOP853}
#: status of a flow, by code
FLOW_STATUS = {_core.CONVERGED: "completed", _core.DIVERGED: "diverged",
               _core.STEP_LIMIT: "step limit", _core.STEP_TOO_SMALL: "step size too small"}


@dataclass
class FlowResult:
    """States reached by :func:`flow` (leading axis = start).

    Attributes
    ----------
    y : ndarray (n, 12)
        State ``(q, q')`` at ``t1`` (where the integration stopped, if it failed).
    t_end : ndarray (n,)
        Time reached (``t1`` unless it failed).
    y_at : ndarray (n, K, 12) or None
        States at the requested times ``t_eval`` (dense output), NaN beyond a failure.
    statuses : tuple of str (n,)
        "completed", "diverged" (non-finite state), "step limit" or "step size too
        small".
    steps, rejected, nfev : ndarray (n,) int
        Accepted steps, rejected steps, right-hand-side evaluations.
    step_sizes : list of ndarray
        The accepted step sizes of each start (``record_steps=True``), to replay them.
    rtol : float
    atol : ndarray (n, 12)
    method : str
    elapsed_s : float
    """

    y: np.ndarray
    t_end: np.ndarray
    y_at: np.ndarray | None
    statuses: tuple
    steps: np.ndarray
    rejected: np.ndarray
    nfev: np.ndarray
    step_sizes: list
    rtol: float
    atol: np.ndarray
    method: str
    elapsed_s: float

    @property
    def success(self) -> bool:
        """True when every start reached ``t1``."""
        return all(s == "completed" for s in self.statuses)


def _broadcast(name, value, n):
    a = np.asarray(as_real_array(name, value), dtype=float)
    if a.ndim == 0:
        return np.full(n, float(a))
    if a.shape != (n,):
        raise ValueError(f"parameter '{name}' has shape {a.shape}: must be a number or "
                         f"({n},), one per start")
    return np.ascontiguousarray(a)


def _prepare(system, excitation, omega, y0, t1, t0, rtol, atol, method, max_steps):
    """Validated inputs of :func:`flow` (see :mod:`._core`)."""
    if not isinstance(system, System):
        raise ValueError(f"parameter 'system' = {system!r}: must be a hslds.System")
    if not isinstance(excitation, Excitation):
        raise ValueError(f"parameter 'excitation' = {excitation!r}: must be a "
                         "hslds.Excitation")
    if method not in _METHODS:
        raise ValueError(f"parameter 'method' = {method!r}: must be one of {tuple(_METHODS)}")
    check_in_range("rtol", rtol, 1e-14, 1.0, low_open=True)
    check_positive("max_steps", max_steps)
    y0 = as_real_array("y0", y0, (12,), allow_batch=True)
    if y0.ndim == 1:
        y0 = y0[None, :]
    if y0.ndim != 2:
        raise ValueError(f"parameter 'y0' has shape {y0.shape}: must be (12,) or (n, 12)")
    n = y0.shape[0]
    w = _broadcast("omega", omega, n)
    if np.any(w <= 0):
        raise ValueError(f"parameter 'omega' contains {float(w[w <= 0][0])!r}: every "
                         "frequency must be > 0")
    ta = _broadcast("t0", t0, n)
    tb = _broadcast("t1", t1, n)
    if np.any(tb < ta):
        raise ValueError("parameter 't1' is before t0: the flow runs forward in time")
    design = design_of(system)
    lin = design.linearised
    A = np.stack([excitation.amplitude_at(float(x)) for x in w]) if np.unique(w).size > 1 \
        else np.repeat(excitation.amplitude_at(float(w[0]))[None], n, axis=0)
    # the scale of the state: the linear response amplitude at Omega or the start
    # itself, whichever is larger (velocities: times Omega)
    Q = lin.frequency_response(A, w)
    qs = np.maximum(np.max(np.abs(Q), axis=1), np.max(np.abs(y0[:, :6]), axis=1))
    vs = np.maximum(qs * w, np.max(np.abs(y0[:, 6:]), axis=1))
    scale = np.maximum(np.concatenate([np.repeat(qs[:, None], 6, axis=1),
                                       np.repeat(vs[:, None], 6, axis=1)], axis=1), 1e-300)
    if atol is None:
        atol_q = 1e-3 * rtol * scale  # as DormandPrince's default
    else:
        atol_q = np.broadcast_to(np.asarray(atol, dtype=float), (n, 12)).copy()
        if not np.all(atol_q > 0):
            raise ValueError(f"parameter 'atol' = {atol!r}: must be > 0")
    lo = design.lowered_rhs(True)
    designs = (design.Minv[None], lo.L[None], lo.B[None], lo.kind[None], lo.params[None],
               lo.damp[None], *(np.ascontiguousarray(a[None]) for a in design.arrays))
    period = 2 * np.pi / w
    h_init = np.minimum(period / 20.0, 0.1 / lin.omega_max)
    h_max = np.minimum(period / 4.0, np.maximum(tb - ta, 1e-300))
    return dict(designs=designs, design=np.zeros(n, dtype=np.int64),
                Ar=np.ascontiguousarray(A.real), Ai=np.ascontiguousarray(A.imag), omega=w,
                y0=np.ascontiguousarray(y0), t0=ta, t1=tb, atol_q=atol_q,
                atol=np.ascontiguousarray(atol_q), h_init=h_init, h_max=h_max, n=n,
                scale=scale)


def _run(p, method, rtol, max_steps, fixed, n_fixed, t_eval, record):
    import numba

    n = p["n"]
    t_out = np.zeros(0) if t_eval is None else t_eval
    y_out = np.full((n, t_out.size, 12), np.nan)
    y_end = np.full((n, 12), np.nan)
    counts = np.zeros((n, 4), dtype=np.int64)
    steps_out = np.zeros((n, int(record)), dtype=float)
    t_end = np.full(n, np.nan)
    lanes = max(1, min(numba.get_num_threads(), n))
    _core.run_flows(_METHODS[method], p["designs"], p["design"], p["Ar"], p["Ai"], p["omega"],
                    p["y0"], p["t0"], p["t1"], float(rtol), p["atol"], p["h_init"],
                    p["h_max"], int(max_steps), fixed, n_fixed, t_out, y_out, y_end, counts,
                    steps_out, t_end, lanes)
    return y_out, y_end, counts, steps_out, t_end


def flow(system: System, excitation: Excitation, omega, y0, t1, *, t0=0.0,
         rtol: float = 1e-10, atol=None, t_eval=None, method: str = "DormandPrince",
         max_steps: int = 10_000_000, record_steps: bool = False) -> FlowResult:
    """Integrate ``M q'' + R(q, q') = Re(A(Omega) e^{i Omega t})`` from ``(t0, y0)`` to ``t1``.

    Parameters
    ----------
    system : System
    excitation : Excitation
    omega : float or array_like (n,)
        Excitation frequency [rad/time unit] (one for all starts, or one per start).
    y0 : array_like (12,) or (n, 12)
        Initial states ``(q, q')``; many starts run in parallel.
    t1 : float or array_like (n,)
        End time [time units] (>= t0). The excitation phase is ``Omega t``: with ``t0 = 0``
        and ``t1 = k 2 pi / Omega`` the flow is the k-period stroboscopic map.
    t0 : float or array_like (n,)
    rtol : float
        Relative tolerance of the local error (the engine's norm: RMS over the moving
        components, each against its running amplitude, see
        :class:`~hslds.solvers.timeint.DormandPrince`). Default 1e-10: shooting wants
        the orbit to round-off.
    atol : float or array_like (12,) or (n, 12), optional
        Absolute tolerance; default ``1e-3 rtol`` times the larger of the linear response
        amplitude at Omega and the start (velocities: times Omega).
    t_eval : array_like (K,), optional
        Increasing times within every start's ``[t0, t1]`` at which to return the state
        (dense output, 4th order; 7th for DOP853; ``y_at``).
    method : {"DormandPrince", "DormandPrince853", "Tsit5"}
    max_steps : int
        Bound on accepted plus rejected steps per start.
    record_steps : bool
        Keep the accepted step sizes (``step_sizes``), e.g. to replay them.

    Returns
    -------
    FlowResult

    Raises
    ------
    ValueError
        Bad input, before any integration.

    Notes
    -----
    Paper Eq. (1); the right-hand side is the model's compiled kernel
    (:mod:`hslds.model.kernels`). For the monodromy matrix of a periodic orbit use
    :func:`flow_jacobian`.
    """
    t_start = time.perf_counter()
    p = _prepare(system, excitation, omega, y0, t1, t0, rtol, atol, method, max_steps)
    n = p["n"]
    te = None
    if t_eval is not None:
        te = np.ascontiguousarray(as_real_array("t_eval", t_eval).reshape(-1))
        if np.any(np.diff(te) < 0):
            raise ValueError("parameter 't_eval' must be increasing")
        if te.size and (te[0] < p["t0"].min() - 1e-12 or te[-1] > p["t1"].max() + 1e-12):
            raise ValueError(f"parameter 't_eval' must lie within [t0, t1] = "
                             f"[{p['t0'].min():g}, {p['t1'].max():g}]")
    fixed = np.zeros((n, 1))
    n_fixed = np.zeros(n, dtype=np.int64)
    # room for the recorded steps: a guess (64 per period), once more if it was short
    periods = float(np.max((p["t1"] - p["t0"]) * p["omega"] / (2 * np.pi)))
    rec = int(min(max_steps, 64 * math.ceil(periods) + 1024)) if record_steps else 0
    y_out, y_end, counts, steps_out, t_end = _run(p, method, rtol, max_steps, fixed,
                                                  n_fixed, te, rec)
    if record_steps and int(counts[:, 1].max()) > rec:
        rec = int(counts[:, 1].max())
        y_out, y_end, counts, steps_out, t_end = _run(p, method, rtol, max_steps, fixed,
                                                      n_fixed, te, rec)
    sizes = [steps_out[i, :counts[i, 1]].copy() for i in range(n)] if record_steps else []
    return FlowResult(y=y_end, t_end=t_end, y_at=None if te is None else y_out,
                      statuses=tuple(FLOW_STATUS[int(c)] for c in counts[:, 0]),
                      steps=counts[:, 1].copy(), rejected=counts[:, 2].copy(),
                      nfev=counts[:, 3].copy(), step_sizes=sizes, rtol=float(rtol),
                      atol=p["atol_q"], method=method,
                      elapsed_s=time.perf_counter() - t_start)


def flow_jacobian(system: System, excitation: Excitation, omega, y0, t1, *, t0=0.0,
                  rtol: float = 1e-10, atol=None, eps=None, central: bool = False,
                  method: str = "DormandPrince", max_steps: int = 10_000_000):
    """End state and Jacobian ``d y(t1) / d y0`` of the flow, by finite differences.

    The base trajectory of each start is integrated adaptively; then 12 perturbed starts
    per base (24 with ``central``), all in parallel, replay its step sequence exactly
    (internal numerical differentiation), so the difference quotients carry no
    step-size-control noise. Over one period from phase 0 (``t0 = 0``, ``t1 = 2 pi /
    Omega``) the Jacobian at a periodic orbit is its monodromy matrix, whose eigenvalues
    are the Floquet multipliers.

    Parameters
    ----------
    system, excitation, omega, y0, t1, t0, rtol, atol, method, max_steps
        As for :func:`flow`.
    eps : float, optional
        Relative perturbation: component j is perturbed by ``eps`` times its scale (the
        larger of the linear response amplitude at Omega and ``|y0|``; velocities times
        Omega). Default ``1e-7`` (forward) or ``1e-5`` (central). Columns of perturbed
        starts that fail are NaN.
    central : bool
        Central instead of forward differences (twice the starts, error O(eps^2)).

    Returns
    -------
    y : ndarray (n, 12)
        End states of the base trajectories.
    jacobian : ndarray (n, 12, 12)
        ``jacobian[i, :, j] = d y_i(t1) / d y0_j``.
    base : FlowResult
        The base trajectories (statuses, counters, recorded steps).

    Raises
    ------
    ValueError
        Bad input, before any integration.
    """
    base = flow(system, excitation, omega, y0, t1, t0=t0, rtol=rtol, atol=atol,
                method=method, max_steps=max_steps, record_steps=True)
    p = _prepare(system, excitation, omega, y0, t1, t0, rtol, atol, method, max_steps)
    n = p["n"]
    eps = (1e-5 if central else 1e-7) if eps is None else float(eps)
    check_in_range("eps", eps, 0.0, 0.1, low_open=True)
    delta = eps * p["scale"]  # (n, 12)
    signs = (1.0, -1.0) if central else (1.0,)
    m = n * 12 * len(signs)
    rep = np.repeat(np.arange(n), 12 * len(signs))
    starts = np.repeat(p["y0"], 12 * len(signs), axis=0)
    k = 0
    for i in range(n):
        for s in signs:
            for j in range(12):
                starts[k, j] += s * delta[i, j]
                k += 1
    n_steps = base.steps
    width = int(max(1, n_steps.max()))
    fixed = np.zeros((m, width))
    for k in range(m):
        i = rep[k]
        fixed[k, :n_steps[i]] = base.step_sizes[i]
    q = {key: (v[rep] if isinstance(v, np.ndarray) and v.shape[:1] == (n,) else v)
         for key, v in p.items()}
    q["y0"] = np.ascontiguousarray(starts)
    q["n"] = m
    q["design"] = np.zeros(m, dtype=np.int64)
    _, y_pert, counts, _, _ = _run(q, method, rtol, max_steps, fixed,
                                   n_steps[rep].astype(np.int64), None, 0)
    J = np.empty((n, 12, 12))
    yp = y_pert.reshape(n, len(signs), 12, 12)  # (base, sign, column j, component)
    for i in range(n):
        if central:
            J[i] = ((yp[i, 0] - yp[i, 1]) / (2 * delta[i][:, None])).T
        else:
            J[i] = ((yp[i, 0] - base.y[i][None, :]) / delta[i][:, None]).T
    # a failed perturbed start leaves NaN (or inf) in its column; the base's statuses say
    # whether the base reached t1
    failed = counts[:, 0] != _core.CONVERGED
    if np.any(failed):
        cols = failed.reshape(n, len(signs), 12).any(axis=1)
        J[np.repeat(cols[:, None, :], 12, axis=1)] = np.nan
    return base.y, J, base
