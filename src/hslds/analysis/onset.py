"""Onset of isolation: the frequency where a transmissibility curve falls through a level.

``onset_frequency(system, excitation, result)`` locates where ``T`` of ``result`` (a
:class:`~hslds.analysis.forced_response.TransmissibilityResult` over a frequency grid,
any system, any excitation, any direction) falls through ``level_db`` (0 dB: the start of
isolation), and refines it with a *refinement solver*: both ends of every bracket are
computed with that solver, from the initial states the protocol prescribes, so the answer
never rests on a value of the coarser solver that made ``result``.

For a nonlinear isolator the onset is often a *jump* (a fold of the response curve or the
edge of a basin of attraction): it depends on the protocol (from rest, sweep up, sweep
down), and the answer is only as good as the integration of the transient that decides
which attractor is reached. An optional check against a tight reference integrator
(``verify_with=ScipyReference(method="DOP853", rtol=1e-10)``) from the same initial
states confirms the crossing lies within ``verify_offset`` of the onset.

References
----------
B. Li, C. Shuai, J. Ma, "Mechanical characteristics analysis of high dimensional vibration
isolation systems based on high-static-low-dynamic stiffness technology", Scientific
Reports 14 (2024) 8212 (cited as "paper Eq. N"); PHYSICS.md (the specification, cited as
"PHYSICS.md §N").
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from ..results import Result, contract_attrs
from ..solvers.timeint import DormandPrince, SteadyStateSettings

__all__ = ["onset_frequency", "OnsetFrequency", "REFINEMENT_SOLVER", "REFINEMENT_TOL_DB"]

#: the default refinement solver: a uniform tolerance (no transient relaxation, neither
#: from t = 0 nor contraction-gated: the refinement runs at the basin edges) and 100x
#: tighter than the default
REFINEMENT_SOLVER = DormandPrince(rtol=1e-6, relax_transient=False, contraction_gate=False)
#: the steady-state tolerance [dB] of the refinement runs
REFINEMENT_TOL_DB = 1e-3
_DIRS = ("x", "y", "z")


@dataclass
class OnsetFrequency(Result):
    """Where ``T`` falls through ``level_db``, refined; follows the result contract.

    Attributes
    ----------
    onset : float
        The onset frequency [the system's frequency unit]: linear interpolation of T [dB]
        to ``level_db`` inside the final bracket; NaN without a crossing.
    bracket : (float, float)
        The final bracket (T >= level at one end, below at the other), both ends computed
        with the refinement solver. Its width bounds the onset's error from the refinement.
    evaluations : int
        Frequency points integrated with the refinement solver (grid pass included).
    protocol, direction : str
    rounds : int
        Refinement rounds completed.
    status : str
        ``"converged"``: refined in every round (and, if checked, confirmed by the
        reference); ``"completed"``: an answer with a warning (the crossing was lost in a
        refinement round, or the reference disagreed); ``"failed"``: no crossing.
    omega_evaluated, db_evaluated : ndarray
        Every frequency integrated by the refinement solver and its T [dB] along
        ``direction`` (the grid pass and the rounds, in evaluation order).
    reference : dict
        The reference check, if run: ``{"solver", "offset", "omega", "db", "agrees"}``.
    """

    onset: float
    bracket: tuple
    evaluations: int
    protocol: str
    direction: str
    level_db: float
    rounds: int
    status: str
    message: str
    omega_evaluated: np.ndarray
    db_evaluated: np.ndarray
    solver: object
    settings: object
    reference: dict = field(default_factory=dict)
    warnings: tuple = ()
    stats: dict = field(default_factory=dict)

    # the old 4-tuple of hslds.paper.figures.dynamics.onset_frequency
    def __iter__(self):
        return iter((self.onset, self.bracket, self.evaluations, self.status_text))

    @property
    def status_text(self) -> str:
        """The refinement in words: ``"refined (3 rounds)"``, ``"no crossing on the grid"``
        or ``"crossing lost in refinement round k ..."``."""
        return self.stats.get("status_text", self.status)

    @property
    def width(self) -> float:
        """Width of the final bracket [frequency unit]."""
        return float(self.bracket[1] - self.bracket[0])

    def _summary_rows(self):
        return [("onset", f"{self.onset:.6g} (bracket {self.bracket[0]:.6g} to "
                          f"{self.bracket[1]:.6g})"),
                ("protocol", self.protocol), ("direction", self.direction)]

    def to_xarray(self):
        import xarray as xr

        attrs = contract_attrs(self)
        attrs.update({"onset": self.onset, "bracket_low": self.bracket[0],
                      "bracket_high": self.bracket[1], "protocol": self.protocol,
                      "direction": self.direction, "level_db": self.level_db,
                      "solver": str(self.solver.describe())})
        for k, v in self.reference.items():
            if isinstance(v, (int, float, str, bool)):
                attrs[f"reference_{k}"] = int(v) if isinstance(v, bool) else v
        return xr.Dataset(
            {"T": ("evaluation", self.db_evaluated,
                   {"units": "dB", "long_name": f"T_{self.direction}, refinement solver"})},
            coords={"omega": ("evaluation", self.omega_evaluated,
                              {"long_name": "frequency integrated"})},
            attrs=attrs)

    def plot(self, ax=None, **line_kw):
        """The refinement's points and the onset; returns the Axes."""
        from ..plotting import new_axes, style_context

        with style_context():
            fig, ax = new_axes(ax)
            o = np.argsort(self.omega_evaluated)
            ax.plot(self.omega_evaluated[o], self.db_evaluated[o], ".", ms=3,
                    label=line_kw.pop("label", f"T_{self.direction}, {self.protocol}"),
                    **line_kw)
            if np.isfinite(self.onset):
                ax.axvline(self.onset, color="0.4", lw=0.8, ls="--", label="onset")
            ax.axhline(self.level_db, color="0.6", lw=0.6, ls=":")
            ax.set_xlabel("Ω")
            ax.set_ylabel(f"T_{self.direction} [dB]")
            ax.legend()
        return ax


def _down_crossing(w, y, level):
    """Index i of the highest crossing T >= level at w[i] -> T < level at w[i+1] (w
    ascending): the last one along increasing w, which is also the first one a sweep
    down meets."""
    ok = np.isfinite(y)
    hits = [i for i in range(len(w) - 1)
            if ok[i] and ok[i + 1] and y[i] >= level > y[i + 1]]
    if not hits:
        return None
    return hits[-1]


def _run(transmissibility, system, excitation, omega, protocol, solver, settings, initial):
    if protocol.startswith("sweep"):
        return transmissibility(system, excitation, omega, protocol=protocol, solver=solver,
                                settings=settings, initial=initial, multistability="off")
    return transmissibility(system, excitation, omega, protocol=protocol, solver=solver,
                            settings=settings, multistability="off")


def onset_frequency(system, excitation, result, *, direction="z", level_db=0.0,
                    solver=None, settings=None, refinements=3, points=12, initial=None,
                    verify_with=None, verify_offset=5e-4) -> OnsetFrequency:
    """Onset of isolation: where ``T`` falls through ``level_db``, refined.

    Parameters
    ----------
    system, excitation :
        What ``result`` was computed for (any :class:`hslds.System`, any excitation).
    result : TransmissibilityResult
        A curve over a frequency grid, with the protocol to use (``result.protocol``).
        Only its grid and protocol are used: every T the onset rests on is recomputed.
    direction : {"x", "y", "z"}
    level_db : float
        The level [dB] (0: where the isolator starts to isolate).
    solver, settings :
        The refinement solver and its steady-state settings (default
        :data:`REFINEMENT_SOLVER`, ``tol_db`` = :data:`REFINEMENT_TOL_DB`). Points that
        ran out of windows while still settling (just past a fold) are rerun with more
        by :func:`hslds.analysis.transmissibility` itself.
    refinements, points : int
        Rounds of refinement and points per round inside the current bracket; the final
        bracket is ``(points + 1) ** refinements`` times narrower than the grid's.
    initial : array_like (12,), optional
        Sweeps: the state at the first point (default rest), as for ``result``.
    verify_with : TimeIntegrator, optional
        A reference solver (e.g. ``ScipyReference(method="DOP853", rtol=1e-10)``): T is
        recomputed with it at ``onset -+ verify_offset`` from the same initial states
        (rest; or, for a sweep, the refinement sweep's state at its last point before
        ``onset - verify_offset`` in the sweep direction) and must cross there.
    verify_offset : float
        Half-width of the reference check [frequency unit].

    Returns
    -------
    OnsetFrequency
        Iterating it gives the 4-tuple ``(onset, bracket, evaluations, status_text)`` of
        the function this one replaces (``hslds.paper.figures.dynamics``).

    Raises
    ------
    ValueError
        Bad ``direction``, ``refinements`` < 1 or ``points`` < 1, a negative
        ``verify_offset``, or a ``result`` with fewer than two frequencies.

    Notes
    -----
    The crossing used: from rest, along a sweep up and from the linear steady state, the
    last ``T >= level -> T < level`` along increasing frequency; along a sweep down the
    first one met sweeping down. First the whole grid of ``result`` is recomputed with the
    refinement solver (from rest, or as one sweep from ``initial``, so a sweep keeps its
    history under the refinement solver too); then each round integrates ``points``
    frequencies inside the bracket: independent points from rest, or a sweep through the
    bracket from the state the refinement sweep had at the bracket's entry. Paper Fig. 6
    and the text after Eq. (15); PHYSICS.md §3 (the QZS onset is a jump frequency).
    """
    from .forced_response import transmissibility

    t0 = time.perf_counter()
    if direction not in _DIRS:
        raise ValueError(f"parameter 'direction' = {direction!r}: must be 'x', 'y' or 'z'")
    if int(refinements) < 1:
        raise ValueError(f"parameter 'refinements' = {refinements!r}: must be >= 1")
    if int(points) < 1:
        raise ValueError(f"parameter 'points' = {points!r}: must be >= 1")
    if not (np.isfinite(verify_offset) and verify_offset > 0):
        raise ValueError(f"parameter 'verify_offset' = {verify_offset!r}: must be > 0")
    d = _DIRS.index(direction)
    solver = REFINEMENT_SOLVER if solver is None else solver
    settings = SteadyStateSettings(tol_db=REFINEMENT_TOL_DB) if settings is None else settings
    protocol = result.protocol
    sweep = protocol.startswith("sweep")
    down = protocol == "sweep-down"
    w = np.sort(np.asarray(result.omega, dtype=float))
    if w.size < 2:
        raise ValueError(f"parameter 'result' has {w.size} frequency: need at least two")
    level = float(level_db)

    def fail(msg, evals, ws, ys):
        return OnsetFrequency(
            onset=float("nan"), bracket=(float("nan"), float("nan")), evaluations=evals,
            protocol=protocol, direction=direction, level_db=level, rounds=0,
            status="failed", message=msg, omega_evaluated=np.asarray(ws, float),
            db_evaluated=np.asarray(ys, float), solver=solver, settings=settings,
            stats={"status_text": "no crossing on the grid",
                   "elapsed_s": time.perf_counter() - t0})

    # 1. the grid, recomputed with the refinement solver (both ends of every bracket)
    grid = _run(transmissibility, system, excitation, w, protocol, solver, settings, initial)
    y = grid.db[:, d]
    evals = w.size
    seen_w, seen_y = list(w), list(y)
    # states after each point, in sweep order, for the rounds and the reference check
    states = {float(wi): grid.run.y_end[k].copy() for k, wi in enumerate(w)} if sweep else {}
    i = _down_crossing(w, y, level)
    if i is None:
        return fail(f"T_{direction} does not fall through {level:g} dB on the grid "
                    f"({w.size} points, {w[0]:.4g} to {w[-1]:.4g}, protocol {protocol}, "
                    "refinement solver)", evals, seen_w, seen_y)
    lo, hi, ylo, yhi = float(w[i]), float(w[i + 1]), float(y[i]), float(y[i + 1])
    status, status_text, warns = "converged", f"refined ({int(refinements)} rounds)", []
    rounds = 0
    for rnd in range(int(refinements)):
        fine = np.linspace(lo, hi, int(points) + 2)[1:-1]
        entry = states.get(hi if down else lo) if sweep else None
        r = _run(transmissibility, system, excitation, fine, protocol, solver, settings, entry)
        evals += fine.size
        seen_w += list(fine)
        seen_y += list(r.db[:, d])
        if sweep:
            states.update({float(wi): r.run.y_end[k].copy() for k, wi in enumerate(fine)})
        ww = np.concatenate([[lo], fine, [hi]])
        yy = np.concatenate([[ylo], r.db[:, d], [yhi]])
        j = _down_crossing(ww, yy, level)
        if j is None:  # the refined curve lost the crossing (a history-dependent jump)
            status = "completed"
            status_text = (f"crossing lost in refinement round {rnd + 1} of "
                           f"{int(refinements)}: interpolated in the last bracket "
                           f"[{lo:.6g}, {hi:.6g}] that had one")
            warns.append(status_text)
            break
        lo, hi, ylo, yhi = float(ww[j]), float(ww[j + 1]), float(yy[j]), float(yy[j + 1])
        rounds += 1
    onset = lo + (hi - lo) * (ylo - level) / (ylo - yhi)

    reference = {}
    if verify_with is not None:
        a, b = onset - verify_offset, onset + verify_offset
        pts = np.array([a, b])
        start = None
        if sweep:
            # the refinement sweep's state at its last point before the check, in the
            # sweep direction (so the reference continues the same history)
            keys = np.array(sorted(states))
            before = keys[keys >= b] if down else keys[keys <= a]
            if before.size:
                start = states[float(before.min() if down else before.max())]
        if sweep and start is None:
            reference = {"solver": verify_with.name, "offset": verify_offset,
                         "agrees": False, "note": "no sweep state before the check"}
        else:
            ref = _run(transmissibility, system, excitation, pts, protocol, verify_with,
                       settings, start)
            ta, tb = float(ref.db[0, d]), float(ref.db[1, d])
            agrees = bool(ta >= level > tb)
            reference = {"solver": verify_with.name,
                         "method": getattr(verify_with, "method", ""),
                         "rtol": float(getattr(verify_with, "rtol", float("nan"))),
                         "offset": float(verify_offset), "omega_low": a, "omega_high": b,
                         "db_low": ta, "db_high": tb, "agrees": agrees}
        if not reference.get("agrees"):
            status = "completed"
            warns.append(f"the reference {verify_with.name} does not confirm the crossing "
                         f"within +-{verify_offset:g} of {onset:.6g}: "
                         + (f"T = {reference['db_low']:+.2f} dB at {a:.6g}, "
                            f"{reference['db_high']:+.2f} dB at {b:.6g}"
                            if "db_low" in reference else reference.get("note", "")))
    msg = (f"T_{direction} falls through {level:g} dB at {onset:.6g} (protocol {protocol}; "
           f"bracket [{lo:.6g}, {hi:.6g}], {status_text}; {evals} points with "
           f"{solver.name} rtol={getattr(solver, 'rtol', '-')})")
    if reference.get("agrees"):
        msg += (f"; confirmed by {reference['solver']} {reference.get('method', '')} "
                f"rtol={reference.get('rtol', float('nan')):g} within "
                f"+-{reference['offset']:g}")
    return OnsetFrequency(
        onset=float(onset), bracket=(lo, hi), evaluations=evals, protocol=protocol,
        direction=direction, level_db=level, rounds=rounds, status=status, message=msg,
        omega_evaluated=np.asarray(seen_w, float), db_evaluated=np.asarray(seen_y, float),
        solver=solver, settings=settings, reference=reference, warnings=tuple(warns),
        stats={"status_text": status_text, "evaluations": evals,
               "elapsed_s": time.perf_counter() - t0})
