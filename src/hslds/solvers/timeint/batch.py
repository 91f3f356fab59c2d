"""Prepared work for the steady-state engine: designs, points, sequences and outputs.

A *job* is one (system, excitation, frequency grid, protocol) computation, what
:func:`~hslds.solvers.timeint.steady_state` does once and
:func:`~hslds.solvers.timeint.steady_state_many` does for many systems at once. Jobs
are lowered to

* **designs**: the arrays of each distinct System (lowered right-hand side, inverse mass
  matrix, the full arrays), computed once per System and stacked on a design axis;
* **points**: every frequency point of every job, with its excitation amplitude, its
  transient and windows, its divergence bounds and the solver's engine parameters, and
  the index of its design;
* **sequences**: the order in which points run. A point alone in its sequence is
  independent (protocols "rest" and "linear"); a sweep is one sequence along which the
  final state of each point is the initial state of the next.

:class:`EngineBatch` is one chunk of sequences handed to a solver's
:meth:`~hslds.solvers.timeint.TimeIntegrator.integrate`, with output arrays for its
points (row ``m`` = the m-th point of the chunk's order). A point's result depends only
on its own inputs, so it is the same bits whether it runs alone, with its own grid, or
in a batch of many systems.
"""

from __future__ import annotations

import math
import weakref
from dataclasses import dataclass, field

import numpy as np

from . import _core
from .lowering import LoweredRHS, lower_rhs

__all__ = ["Design", "design_of", "EngineBatch", "OUTPUT_KEYS"]

#: the engine's per-point outputs, in the order of the compiled output bundle
OUTPUT_KEYS = ("counts", "win_rms", "samples", "iso_rms", "iso_peak", "strobe", "state_rms",
               "y_end", "info")


@dataclass
class Design:
    """What the engine needs of one System, computed once per System.

    Attributes
    ----------
    system : System
    linearised : Linearisation
        ``system.linearised()`` (decay rate, highest natural frequency, linear response).
    Minv : ndarray (6, 6)
    arrays : tuple
        ``system.arrays``: ``(B, T, kind, params, damp)``.
    lowered : dict
        ``{split_linear: LoweredRHS}``, filled on first use.
    """

    system: object
    linearised: object
    Minv: np.ndarray
    arrays: tuple
    lowered: dict = field(default_factory=dict)

    def lowered_rhs(self, split: bool) -> LoweredRHS:
        if split not in self.lowered:
            self.lowered[split] = lower_rhs(self.system, split=split)
        return self.lowered[split]

    @property
    def shape_key(self) -> tuple:
        """Designs with equal keys stack into one batch."""
        B, T, kind, params, damp = self.arrays
        return B.shape, params.shape


_DESIGNS = weakref.WeakKeyDictionary()


def design_of(system) -> Design:
    """The :class:`Design` of ``system``, computed once per System (a System does not
    change after it is built; repeated calls on one system reuse its arrays)."""
    d = _DESIGNS.get(system)
    if d is None:
        lin = system.linearised()
        M = np.asarray(system.mass_matrix, dtype=float)
        d = Design(system=system, linearised=lin,
                   Minv=np.ascontiguousarray(np.linalg.inv(M)), arrays=system.arrays)
        _DESIGNS[system] = d
    return d


def _stack(arrays):
    return np.ascontiguousarray(np.stack(arrays))


class EngineBatch:
    """A chunk of sequences of points, ready for a solver (see the module docstring).

    Attributes used by solvers
    --------------------------
    designs : list of Design
    points : dict of ndarray
        Per point (all points of the run, indexed by point number ``i``): ``design``,
        ``Ar``, ``Ai``, ``omega``, ``n_tr``, ``P``, ``n_samp``, ``atol``, ``h_init``,
        ``h_max``, ``bound_q``, ``bound_v``, ``ref``, ``conv_rate``, ``relax_rate``.
    params : EngineParameters
        The solver's scalar parameters (``method``, ``rtol``, ``relax_max``,
        ``max_steps``); the per-point ones are in ``points``.
    settings : SteadyStateSettings
    order : ndarray (m,)
        Point numbers in the order they run; outputs row ``k`` belongs to ``order[k]``.
    seq_ptr : ndarray (n_seq + 1,)
        Sequence j is ``order[seq_ptr[j]:seq_ptr[j + 1]]``.
    y_start : ndarray (n_seq, 12)
        Initial state of each sequence.
    out : dict of ndarray
        Outputs, one row per entry of ``order`` (:data:`OUTPUT_KEYS`).
    """

    def __init__(self, designs, stacked, points, params, settings, order, seq_ptr, y_start,
                 out):
        self.designs = designs
        self._stacked = stacked
        self.points = points
        self.params = params
        self.settings = settings
        self.order = order
        self.seq_ptr = seq_ptr
        self.y_start = y_start
        self.out = out

    # -------------------------------------------------------------- compiled
    def queue(self) -> np.ndarray:
        """The sequences in the order the lanes take them: the costliest first.

        Sweeps by their number of points, then the independent points by their number of
        periods (transient and the least number of windows), which grows with their cost;
        each lane (one per thread) takes the next one when it has finished its last, so
        the lanes end together within about one point.
        """
        length = np.diff(self.seq_ptr)
        first = self.order[self.seq_ptr[:-1]]
        p = self.points
        periods = p["n_tr"][first] + int(self.settings.min_windows) * p["P"][first]
        # lexsort: last key first; stable within equal keys (sequence order)
        return np.lexsort((-periods, -length)).astype(np.int64)

    def run_compiled(self, split_linear: bool) -> None:
        """Run the chunk in the compiled engine (:func:`._core.run_sequences`)."""
        import numba

        designs = self._stacked(split_linear)
        p = self.points
        pts = (p["design"], p["Ar"], p["Ai"], p["omega"], p["n_tr"], p["P"], p["n_samp"],
               p["atol"], p["h_init"], p["h_max"], p["bound_q"], p["bound_v"], p["ref"],
               p["conv_rate"], p["relax_rate"])
        st = self.settings
        prm = self.params
        cfg = (int(prm.method), int(st.min_windows), int(st.max_windows), float(prm.rtol),
               float(prm.relax_max), int(prm.max_steps), float(st.window_tol_db),
               float(st.periodic_tol),
               _core.gate_settings(prm.gated))
        outs = tuple(self.out[k] for k in OUTPUT_KEYS)
        queue = self.queue()
        n_lanes = max(1, min(numba.get_num_threads(), queue.size))
        _core.run_sequences(designs, pts, cfg, outs, self.order, self.seq_ptr, self.y_start,
                            queue, n_lanes)


def stacked_designs(designs):
    """``split -> compiled design bundle`` (see :mod:`._core`), built once per split."""
    cache = {}

    def get(split):
        if split not in cache:
            lo = [d.lowered_rhs(split) for d in designs]
            # designs with fewer nonlinear axes are padded with the zero law, undamped,
            # which the kernel skips: the same sums, bit for bit
            S = max(x.B.shape[0] for x in lo)

            def pad(a):
                return np.concatenate([a, np.zeros((S - a.shape[0],) + a.shape[1:],
                                                   dtype=a.dtype)])

            cache[split] = (
                _stack([d.Minv for d in designs]), _stack([x.L for x in lo]),
                _stack([pad(x.B) for x in lo]),
                _stack([pad(x.kind) for x in lo]), _stack([pad(x.params) for x in lo]),
                _stack([pad(x.damp) for x in lo]),
                *(_stack([d.arrays[k] for d in designs]) for k in range(5)))
        return cache[split]

    return get


def allocate_outputs(n, n_iso, n_samples, n_strobe, max_windows):
    """Output arrays for ``n`` points (NaN where a point leaves entries unused)."""
    out = dict(
        counts=np.zeros((n, _core.N_COUNTS), dtype=np.int64),
        win_rms=np.full((n, max_windows, 3), np.nan),
        samples=np.full((n, n_samples, 3), np.nan),
        iso_rms=np.full((n, n_iso, 3), np.nan),
        iso_peak=np.full((n, n_iso, 3), np.nan),
        strobe=np.full((n, n_strobe, 12), np.nan),
        state_rms=np.full((n, 12), np.nan),
        y_end=np.full((n, 12), np.nan),
        info=np.full((n, _core.N_INFO), np.nan),
    )
    out["counts"][:, _core.C_STATUS] = _core.NOT_RUN
    return out


def default_chunk(n: int, threads: int, progress: bool, sweep: bool) -> int:
    """Points per compiled call: about 20 progress updates; without a progress callback
    at least 64 points per thread, so the threads of a parallel chunk stay balanced (a
    chunk waits for its slowest point) while Ctrl-C still acts within a fraction of the
    run; chunks of equal size, at most 4096 points (bounded memory)."""
    c = max(4, int(math.ceil(n / 20)))
    if not progress and not sweep:
        c = max(c, 64 * threads)
    c = min(c, 4096)
    return int(math.ceil(n / math.ceil(n / c)))
