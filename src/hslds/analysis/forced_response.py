"""Force transmissibility of the nonlinear system by steady-state time integration.

``transmissibility(system, excitation, omega)`` integrates paper Eq. (1) (Eq. 11 for the
paper's raft) to a periodic steady state at each frequency and returns
``T_v = 20 log10(RMS(F_tv) / RMS(F_v))`` (paper Eq. 12-13) with the evidence that the
steady state was reached: a status per point, convergence and periodicity flags, the
detected period, the spread of T between windows where the response is not periodic,
the harmonic content of the transmitted force, per-isolator RMS forces and peak
deflections, solver counters, and, for nonlinear systems, the evidence of coexisting
steady states (the other protocols' T where they reach another one).
:func:`transmissibility_many` does the same for many systems in one compiled run.
"""

from __future__ import annotations

import functools
import math
import time
from dataclasses import dataclass, fields
from fractions import Fraction

import numpy as np

from ..model import Excitation, System
from ..model.limits import motion_checks
from ..model.system import UnitLabels
from ..results import PROTOCOLS, Interrupted, Result, contract_attrs, summarise_statuses
from ..solvers.timeint import (
    STATUS_NAMES,
    SteadyStateRun,
    SteadyStateSettings,
    TimeIntegrator,
    _core,
    default_solver,
    steady_state_many,
)
from .linear import check_frequencies, linear_transmissibility

__all__ = ["transmissibility", "transmissibility_many", "TransmissibilityResult",
           "Multistability", "TransmissibilityInterrupted", "harmonic_name",
           "MULTISTABILITY_MODES", "MULTISTABILITY_DB"]

DIRECTIONS = ("x", "y", "z")
_FAILED = (_core.DIVERGED, _core.STEP_LIMIT, _core.STEP_TOO_SMALL, _core.NOT_RUN)
#: the multistability checks: which other starts each point is also run from
MULTISTABILITY_MODES = {
    "auto": "'protocols' for a nonlinear system, 'off' for a linear one (one attractor)",
    "off": "no check: the given protocol only",
    "protocols": "also from rest and along both sweeps (the protocols not asked for)",
    "perturbed": "the protocols, and from the linear steady state and from the final "
                 "states of both neighbouring frequencies of the given protocol",
}
#: two starts reach different steady states where their T differ by more than this
#: [dB] in some direction (plus the mean of their spreads where not periodic)
MULTISTABILITY_DB = 0.1

#: the one interrupt exception (:class:`hslds.results.Interrupted`) under its old name
TransmissibilityInterrupted = Interrupted


def harmonic_name(order) -> str:
    """Readable name of a harmonic order: ``0 -> "DC"``, ``1 -> "Ω"``, ``3 -> "3Ω"``,
    ``1/2 -> "Ω/2"``, ``3/2 -> "3Ω/2"``."""
    fr = Fraction(order).limit_denominator(1000)
    if fr == 0:
        return "DC"
    num = "" if fr.numerator == 1 else str(fr.numerator)
    return f"{num}Ω" if fr.denominator == 1 else f"{num}Ω/{fr.denominator}"


def _direction_index(direction) -> int:
    if isinstance(direction, str) and direction in DIRECTIONS:
        return DIRECTIONS.index(direction)
    if direction in (0, 1, 2) and not isinstance(direction, bool):
        return int(direction)
    raise ValueError(f"parameter 'direction' = {direction!r}: must be 'x', 'y' or 'z'")


@dataclass(frozen=True, eq=False)
class Multistability:
    """Evidence of coexisting steady states: every point run from several starts.

    Attributes
    ----------
    mode : str
        ``"protocols"`` or ``"perturbed"`` (:data:`MULTISTABILITY_MODES`).
    starts : tuple of str
        Names of the starts, the result's own protocol first: protocols
        (:data:`hslds.results.PROTOCOLS`), ``"linear"``, ``"left neighbour"`` /
        ``"right neighbour"`` (from the final state of the next lower / higher frequency
        of the result's protocol).
    db : ndarray (S, F, 3)
        T from each start [dB] (NaN where it failed or has no reference).
    periodic : ndarray (S, F) bool
    spread_db : ndarray (S, F, 3)
    multistable : ndarray (F,) bool
        Some start reaches another steady state than the result's protocol: T differ by
        more than ``threshold_db`` (plus the mean spread of non-periodic starts).
    n_states : ndarray (F,) int
        Distinct steady states found (by that rule).
    db_max, db_min : ndarray (F, 3)
        Worst and best T over all starts [dB]: the envelope over the steady states found.
    threshold_db : float
    runs : tuple of SteadyStateRun
        The raw evidence of every start.
    """

    mode: str
    starts: tuple
    db: np.ndarray
    periodic: np.ndarray
    spread_db: np.ndarray
    multistable: np.ndarray
    n_states: np.ndarray
    db_max: np.ndarray
    db_min: np.ndarray
    threshold_db: float
    runs: tuple

    def alternatives(self) -> dict:
        """``{start: T (F, 3)}`` of every start."""
        return {s: self.db[k] for k, s in enumerate(self.starts)}


def _distinct(a, b, sa, sb, pa, pb, threshold):
    """Two starts' steady states differ at each point (T beyond tolerance)."""
    tol = threshold + 0.5 * (np.where(pa[:, None], 0.0, np.nan_to_num(sa))
                             + np.where(pb[:, None], 0.0, np.nan_to_num(sb)))
    with np.errstate(invalid="ignore"):
        return np.any(np.abs(a - b) > tol, axis=1)


def _multistability(mode, starts, results, threshold):
    db = np.stack([r.db for r in results])
    per = np.stack([r.periodic for r in results])
    spread = np.stack([r.spread_db for r in results])
    S, F = db.shape[:2]
    # greedy clustering of the starts' states per point
    n_states = np.ones(F, dtype=np.int64)
    reps = [[0] for _ in range(F)]
    for k in range(1, S):
        for i in range(F):
            if not np.any(np.isfinite(db[k, i])):
                continue
            same = False
            for r in reps[i]:
                d = _distinct(db[k, i][None], db[r, i][None], spread[k, i][None],
                              spread[r, i][None], per[k, i:i + 1], per[r, i:i + 1],
                              threshold)[0]
                if not d:
                    same = True
                    break
            if not same:
                reps[i].append(k)
                n_states[i] += 1
    with np.errstate(invalid="ignore"), _quiet():
        db_max = np.nanmax(db, axis=0)
        db_min = np.nanmin(db, axis=0)
    return Multistability(mode=mode, starts=tuple(starts), db=db, periodic=per,
                          spread_db=spread, multistable=n_states > 1, n_states=n_states,
                          db_max=db_max, db_min=db_min, threshold_db=float(threshold),
                          runs=tuple(r.run for r in results))


class _quiet:
    """Silence numpy's all-NaN slice warnings (NaN is the documented answer there)."""

    def __enter__(self):
        import warnings

        self._w = warnings.catch_warnings()
        self._w.__enter__()
        warnings.simplefilter("ignore", RuntimeWarning)

    def __exit__(self, *exc):
        return self._w.__exit__(*exc)


@dataclass(eq=False)
class TransmissibilityResult(Result):
    """Force transmissibility from steady-state time integration (paper Eq. 12-13).

    Follows the result contract (:mod:`hslds.results`): ``status`` (one overall status,
    :func:`hslds.results.summarise_statuses` of :attr:`statuses`), ``success``,
    ``message``, ``warnings``, ``stats``, ``to_xarray()``, ``plot()``.

    Attributes
    ----------
    omega : ndarray (F,)
        Excitation frequencies [rad/time unit], in the order given.
    db : ndarray (F, 3)
        ``T_x, T_y, T_z`` [dB] from the RMS over the final window (whole periods); at
        points whose response is not periodic, over all windows after the first (the
        long-run RMS; :attr:`spread_db` gives the window-to-window spread).
        NaN where the excitation has no force component in that direction (no reference
        RMS), and at points whose integration failed (statuses "diverged", "step
        limit", "step size too small" or "not run"); :attr:`warnings` list both.
    statuses : tuple of str (F,)
        Per point: "converged", "not periodic", "not converged", "diverged", "step
        limit", "step size too small", "not run", or "under-resolved" (a periodic point
        whose T from the even and from the odd samples differ by more than ``tol_db``:
        the samples do not resolve the response, so it is not reported as converged),
        or "beyond validity" (converged, but the motion leaves the model's range).
    converged : ndarray (F,) bool
        The steady state was reached: successive windows agree within ``tol_db`` after
        extrapolating the residual transient, the stroboscopic map closes, and the
        samples resolve the response (the point's status is then "converged", or
        "beyond validity" when the motion leaves the model's range: a peak deflection
        of a cubic HSLDS law beyond 5 % of its three-spring law, or a rotation beyond
        0.1 rad, :func:`hslds.model.limits.motion_checks`).
    periodic : ndarray (F,) bool
        The stroboscopic map closes with some period k (see :attr:`period`).
    period : ndarray (F,) int
        Detected k of a period-k response (1: period of the excitation; 0: none found
        up to the number of periods per window).
    spread_db : ndarray (F, 3)
        Max minus min of T over the RMS windows after the first: the honest uncertainty
        of T where the response is not periodic (PHYSICS.md §3).
    isolator_rms : ndarray (F, N, 3)
        RMS force of each isolator on the foundation, global axes [force units].
    peak_deflection : ndarray (F, N, 3)
        Largest ``|local deflection|`` of each isolator axis over the final window
        [length units] (compare with the isolators' stroke).
    multistability : Multistability or None
        Evidence of coexisting steady states (``None`` when not checked).
    harmonic_orders : ndarray (H,)
        Orders ``k / L`` of the reported lines (multiples of Omega/L, L the least common
        multiple of the detected periods, so subharmonics appear).
    harmonics : ndarray (F, H, 3)
        Amplitude of the transmitted force at ``order * Omega`` [force units]; each
        entry collects the Fourier bins of the final window nearest that order (exact
        lines for periodic points). NaN above the orders a point resolves (half its
        samples per period, ``run.samples_per_period``), and at failed points.
    aliasing_db : ndarray (F,)
        Sampling check of the final window: T from the even against the odd samples
        (each half a uniform grid at half the rate), largest difference over the
        measured directions [dB]. Small values show the samples resolve the response
        (at non-periodic points the halves also differ because the response has content
        between the harmonics; T there is known only to :attr:`spread_db`).
    steps, rejected, nfev, sample_evals : ndarray (F,) int
        Solver counters per point (rejected = -1 where the solver does not report it).
    transient_time, window_time : ndarray (F,)
        Transient integrated before the first window and the window length actually
        used [time units] (whole periods).
    n_windows : ndarray (F,) int
    protocol : str
    solver : TimeIntegrator
    settings : SteadyStateSettings
    run : SteadyStateRun
        The raw evidence (window RMS values, samples, stroboscopic states).
    units : UnitLabels
        The system's units (frequency labels of plots and Datasets).
    """

    omega: np.ndarray
    db: np.ndarray
    converged: np.ndarray
    periodic: np.ndarray
    period: np.ndarray
    spread_db: np.ndarray
    statuses: tuple
    isolator_rms: np.ndarray
    peak_deflection: np.ndarray
    aliasing_db: np.ndarray
    steps: np.ndarray
    rejected: np.ndarray
    nfev: np.ndarray
    sample_evals: np.ndarray
    transient_time: np.ndarray
    window_time: np.ndarray
    n_windows: np.ndarray
    protocol: str
    solver: TimeIntegrator
    settings: SteadyStateSettings
    run: SteadyStateRun
    units: UnitLabels
    multistability: Multistability | None = None
    elapsed: float = float("nan")
    #: warnings of the motion against the model's range (hslds.model.limits.motion_checks)
    motion_warnings: tuple = ()

    # ------------------------------------------------------------ contract
    @property
    def status(self) -> str:
        """One overall status (:func:`hslds.results.summarise_statuses`)."""
        return summarise_statuses(self.statuses)

    @property
    def warnings(self) -> tuple:
        return tuple(_warnings(self))

    @property
    def message(self) -> str:
        n = self.omega.size
        nc = int(np.sum(self.converged))
        head = f"{nc} of {n} points converged to a periodic steady state"
        notes = []
        sym = "omega" if self.units.is_si else "Omega"
        for freqs, n_run, budget in self.run.extra.get("drift_continued", ()):
            after = (f", and the {n_run - len(freqs)} later point(s) of the sweep from "
                     "their state" if n_run > len(freqs) else "")
            notes.append(f"{len(freqs)} point(s) still settling after the windows allowed "
                         f"({sym} {_fmt_list(np.asarray(freqs))}) rerun with up to {budget}"
                         f" windows{after}")
        return "; ".join([head, *notes, *self.warnings])

    @property
    def stats(self) -> dict:
        """Total solver work over all points (and over the multistability starts)."""
        rej = self.rejected
        st = {"points": int(self.omega.size), "steps": int(self.steps.sum()),
              "rejected_steps": int(rej.sum()) if np.all(rej >= 0) else -1,
              "rhs_evaluations": int(self.nfev.sum()),
              "sample_evaluations": int(self.sample_evals.sum()),
              "rerun_with_more_windows": int(sum(n for _, n, _ in
                                                 self.run.extra.get("drift_continued", ())))}
        ms = self.multistability
        if ms is not None:
            others = ms.runs[1:]
            st["multistability_starts"] = len(ms.starts)
            st["multistability_steps"] = int(sum(int(r.steps.sum()) for r in others))
        st["elapsed_s"] = float(self.elapsed if math.isfinite(self.elapsed)
                                else self.run.elapsed_s)
        return st

    @property
    def counters(self) -> dict:
        """Alias of :attr:`stats` (the name before the result contract)."""
        return self.stats

    @property
    def elapsed_s(self) -> float:
        return self.stats["elapsed_s"]

    @property
    def ok(self) -> bool:
        """True when every point converged to a periodic steady state."""
        return bool(np.all(self.converged))

    @property
    def failed(self) -> np.ndarray:
        """Points whose integration failed or did not run (NaN in :attr:`db`), (F,) bool."""
        return np.isin(self.run.status, _FAILED)

    # ------------------------------------------------------------ multistability
    @property
    def multistable(self) -> np.ndarray:
        """Points where another start reached another steady state, (F,) bool (all
        False when not checked)."""
        ms = self.multistability
        return np.zeros(self.omega.size, bool) if ms is None else ms.multistable

    @property
    def db_worst(self) -> np.ndarray:
        """Worst (largest) T over every steady state found at each point, (F, 3) [dB];
        :attr:`db` where multistability was not checked."""
        ms = self.multistability
        return self.db if ms is None else ms.db_max

    @property
    def db_best(self) -> np.ndarray:
        """Best (smallest) T over every steady state found, (F, 3) [dB]."""
        ms = self.multistability
        return self.db if ms is None else ms.db_min

    # ------------------------------------------------------------ harmonics
    # computed on first use (an FFT per point, ~10 % of a sweep's time otherwise)
    @property
    def harmonic_orders(self) -> np.ndarray:
        return self._harmonic_lines[0]

    @property
    def harmonics(self) -> np.ndarray:
        return self._harmonic_lines[1]

    @functools.cached_property
    def _harmonic_lines(self):
        return _harmonics(self.run, self.period)

    def power_fraction(self, order, direction) -> np.ndarray:
        """Fraction of the oscillating power of ``F_t,direction`` at ``order * Omega``, (F,).

        The DC line is excluded from the total; NaN where the force is identically zero.
        """
        d = _direction_index(direction)
        k = int(np.argmin(np.abs(self.harmonic_orders - float(Fraction(order)))))
        if not math.isclose(self.harmonic_orders[k], float(Fraction(order)), abs_tol=1e-9):
            raise ValueError(
                f"parameter 'order' = {order!r}: not on the harmonic grid (multiples of "
                f"1/{self._denominator})"
            )
        p = self.harmonics[:, :, d] ** 2
        ac = np.nansum(p[:, self.harmonic_orders > 0], axis=1)
        live = self._nonzero(d)
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(live, p[:, k] / np.where(live, ac, 1.0), np.nan)

    def _nonzero(self, d) -> np.ndarray:
        """Points where the transmitted force along d is not zero up to rounding.

        Symmetric layouts cancel some components exactly (e.g. F_t,z under a pure roll
        moment); their "spectrum" is rounding noise, not a harmonic.
        """
        h = self.harmonics[:, self.harmonic_orders > 0, d]
        ac = np.where(np.all(np.isnan(h), axis=1), np.nan, np.sqrt(np.nansum(h**2, axis=1)))
        scale = np.nansum(self.isolator_rms[:, :, d], axis=1)
        return np.isfinite(ac) & (ac > 1e-9 * scale) & (ac > 0)

    @property
    def _denominator(self) -> int:
        if self.harmonic_orders.size < 2:
            return 1
        return int(round(1 / self.harmonic_orders[1]))

    def dominant_harmonic(self, direction) -> tuple[np.ndarray, list]:
        """Strongest oscillating line of ``F_t,direction`` at each point.

        Returns
        -------
        order : ndarray (F,)
            Its order (multiple of Omega; NaN where the force is zero up to rounding, as
            a component cancelled by symmetry, or was not computed).
        name : list of str
            ``"Ω"``, ``"3Ω"`` (superharmonic), ``"Ω/2"`` (subharmonic), ... or ``""``.
        """
        d = _direction_index(direction)
        ac = self.harmonic_orders > 0
        amp = self.harmonics[:, ac, d]
        orders = self.harmonic_orders[ac]
        out = np.full(self.omega.size, np.nan)
        names = []
        live = self._nonzero(d)
        for i in range(self.omega.size):
            a = amp[i]
            if not live[i]:
                names.append("")
                continue
            out[i] = orders[int(np.nanargmax(a))]
            names.append(harmonic_name(out[i]))
        return out, names

    def describe_point(self, i: int) -> str:
        """One line about point i: T, status, period, dominant harmonic per direction."""
        sym = "omega" if self.units.is_si else "Omega"
        parts = [f"{sym}={self.omega[i]:.4g}: {self.statuses[i]}"]
        if self.period[i]:
            parts.append(f"period {self.period[i]}")
        for d, v in enumerate(DIRECTIONS):
            if np.isfinite(self.db[i, d]):
                _, names = self.dominant_harmonic(v)
                parts.append(f"T_{v}={self.db[i, d]:.2f} dB ({names[i]})")
        return ", ".join(parts)

    # ------------------------------------------------------------ exports
    def to_xarray(self):
        """Everything as an :class:`xarray.Dataset` (dims omega, direction, isolator, order,
        and start where multistability was checked); the contract fields in the attrs."""
        import xarray as xr

        n_iso = self.isolator_rms.shape[1]
        fu = self.units.angular_frequency
        data = {
            "T": (("omega", "direction"), self.db,
                  {"units": "dB", "long_name": "force transmissibility (Eq. 12)"}),
            "spread": (("omega", "direction"), self.spread_db,
                       {"units": "dB", "long_name": "spread of T between windows"}),
            "converged": ("omega", self.converged),
            "periodic": ("omega", self.periodic),
            "period": ("omega", self.period, {"long_name": "k of period-k response"}),
            "statuses": ("omega", np.array(self.statuses, dtype=object)),
            "isolator_rms": (("omega", "isolator", "direction"), self.isolator_rms,
                             {"units": "force", "long_name": "RMS isolator force"}),
            "peak_deflection": (("omega", "isolator", "axis"), self.peak_deflection,
                                {"units": self.units.displacement,
                                 "long_name": "peak |local deflection| over the final "
                                              "window"}),
            "harmonics": (("omega", "order", "direction"), self.harmonics,
                          {"units": "force",
                           "long_name": "transmitted-force amplitude at order*Omega"}),
            "aliasing_check": ("omega", self.aliasing_db,
                               {"units": "dB",
                                "long_name": "T from even against odd samples"}),
            "samples_per_period": ("omega", self.run.samples_per_period),
            "steps": ("omega", self.steps),
            "rejected_steps": ("omega", self.rejected),
            "rhs_evaluations": ("omega", self.nfev),
            "transient_time": ("omega", self.transient_time, {"units": "time"}),
            "window_time": ("omega", self.window_time, {"units": "time"}),
            "n_windows": ("omega", self.n_windows),
        }
        coords = {"omega": ("omega", self.omega, {"units": fu}),
                  "direction": list(DIRECTIONS), "isolator": np.arange(1, n_iso + 1),
                  "axis": ["1", "2", "3"], "order": self.harmonic_orders}
        ms = self.multistability
        if ms is not None:
            data["T_start"] = (("start", "omega", "direction"), ms.db,
                               {"units": "dB", "long_name": "T from each start"})
            data["periodic_start"] = (("start", "omega"), ms.periodic)
            data["multistable"] = ("omega", ms.multistable,
                                   {"long_name": "another start reaches another steady "
                                                 f"state (T differ > {ms.threshold_db} dB)"})
            data["n_states"] = ("omega", ms.n_states,
                                {"long_name": "distinct steady states found"})
            data["T_worst"] = (("omega", "direction"), ms.db_max,
                               {"units": "dB", "long_name": "largest T over the starts"})
            data["T_best"] = (("omega", "direction"), ms.db_min,
                              {"units": "dB", "long_name": "smallest T over the starts"})
            coords["start"] = list(ms.starts)
        attrs = {
            **contract_attrs(self),
            "method": "steady-state time integration",
            "protocol": self.protocol,
            "multistability": "off" if ms is None else ms.mode,
            "solver": str(self.solver.describe()),
            "settings": str({f.name: getattr(self.settings, f.name)
                             for f in fields(self.settings)}),
            "decay_rate": self.run.decay.rate,
            "transient_basis": self.run.decay.note,
            "unit_system": self.units.system,
        }
        return xr.Dataset(data, coords=coords, attrs=attrs)

    def plot(self, ax=None, *, directions=None, xscale: str = "linear",
             frequency_scale: float = 1.0, unit=None, label=None, mark_nonperiodic=True,
             envelope=True, **line_kw):
        """Draw ``T_v`` [dB] against frequency; non-periodic points as open circles,
        failed points as x, the band between the steady states found where the point is
        multistable (shaded).

        Takes the shared frequency-response keywords of :mod:`hslds.results`, so that it
        overlays on :meth:`hslds.analysis.linear.LinearTransmissibility.plot`.

        Parameters
        ----------
        ax : matplotlib Axes, optional
        directions : sequence of "x", "y", "z", optional
            Default: every direction with a finite T.
        xscale : {"linear", "log"}
        frequency_scale, unit : float, str
            Factor and label of the frequency axis (default: the system's own unit).
        label : str, optional
            Legend label prefix.
        mark_nonperiodic, envelope : bool
        **line_kw
            Passed to ``Axes.plot``; each direction keeps its colour (x C0, y C1, z C2)
            unless ``color`` is given.

        Returns
        -------
        matplotlib.axes.Axes
        """
        from ..plotting import (
            check_frequency_plot_keywords,
            direction_color,
            frequency_axis_label,
            new_axes,
            style_context,
        )

        finite = np.any(np.isfinite(self.db), axis=0)
        directions = check_frequency_plot_keywords(directions, xscale, frequency_scale, finite)
        ms = self.multistability
        with style_context():
            _, ax = new_axes(ax)
            order = np.argsort(self.omega)
            f = self.omega[order] * frequency_scale
            lab = f"{label} " if label else ""
            for v in directions:
                d = _direction_index(v)
                y = self.db[order, d]
                kw = {"color": direction_color(v), **line_kw}
                (line,) = ax.plot(f, y, label=f"{lab}$T_{v}$", **kw)
                if mark_nonperiodic:
                    bad = ~self.periodic[order] & np.isfinite(y)
                    if np.any(bad):
                        ax.plot(f[bad], y[bad], "o", mfc="none", ms=4,
                                color=line.get_color(), label="_nolegend_")
                if envelope and ms is not None and np.any(ms.multistable):
                    m = ms.multistable[order]
                    ax.fill_between(f, ms.db_min[order, d], ms.db_max[order, d], where=m,
                                    color=line.get_color(), alpha=0.2, lw=0,
                                    label="_nolegend_")
            fail = self.failed[order]
            if np.any(fail):
                lo = np.nanmin(self.db) if np.any(np.isfinite(self.db)) else 0.0
                ax.plot(f[fail], np.full(fail.sum(), lo), "x", color="k",
                        label="integration failed")
            ax.set_xscale(xscale)
            ax.set_xlabel(frequency_axis_label(self.units, unit, frequency_scale))
            ax.set_ylabel("force transmissibility [dB]")
            ax.legend()
        return ax

    def _summary_rows(self):
        n = self.omega.size
        counts = {s: self.statuses.count(s) for s in dict.fromkeys(self.statuses)}
        rows = [("points", f"{n} (Ω {self.omega.min():.4g} to {self.omega.max():.4g})"),
                ("protocol", self.protocol), ("solver", self.solver.name),
                ("points by status", ", ".join(f"{k}: {v}" for k, v in counts.items()))]
        for d, v in enumerate(DIRECTIONS):
            col = self.db[:, d]
            if np.any(np.isfinite(col)):
                rows.append((f"T_{v} [dB]", f"{np.nanmin(col):.2f} to {np.nanmax(col):.2f}"))
        if self.multistability is not None:
            rows.append(("multistable points", str(int(np.sum(self.multistable)))))
        return rows

    def __repr__(self):
        return (f"TransmissibilityResult({self.omega.size} points, protocol={self.protocol!r}, "
                f"status={self.status!r}, converged={int(self.converged.sum())}/"
                f"{self.omega.size})")


# ------------------------------------------------------------------ building
def _harmonics(run: SteadyStateRun, period: np.ndarray):
    """Harmonic lines of the transmitted force on a common grid of orders k/L.

    Orders above half a point's samples per period are not resolved there: NaN.
    """
    ns_all = run.samples_per_period
    found = [int(p) for p in period if p > 0]
    L = 1
    for p in found:
        L = L * p // math.gcd(L, p)
    if L > 24:  # a grid this fine is unreadable; fall back to integer orders
        L = 1
    H = int(np.max(ns_all)) // 2
    orders = np.arange(H * L + 1) / L
    F = run.omega.size
    out = np.full((F, orders.size, 3), np.nan)
    for i in range(F):
        if run.n_windows[i] < 1 or run.status[i] in _FAILED:
            continue
        ns = int(ns_all[i])
        P = int(run.window_periods[i])
        p = int(period[i]) if period[i] > 0 else P
        m = max(P // p, 1)
        n = m * p * ns
        S = run.final_samples(i)[-n:]
        X = np.fft.rfft(S, axis=0)
        amp = np.abs(X) / n
        amp[1:] *= 2.0
        if n % 2 == 0:
            amp[-1] /= 2.0
        b = np.arange(X.shape[0])
        k = np.rint(b * L / (m * p)).astype(int)
        keep = k < orders.size
        pw = np.stack([np.bincount(k[keep], weights=amp[keep, d] ** 2, minlength=orders.size)
                       for d in range(3)], axis=1)
        pw[orders > ns // 2] = np.nan
        out[i] = np.sqrt(pw)
    return orders, out


def _warnings(res):
    """Every flag a careful user must read, one string each."""
    run = res.run
    omega = res.omega
    st = run.status
    out = []
    # the frequencies' symbol: the paper's Omega only in its units (SI: omega [rad/s])
    sym = "omega" if res.units.is_si else "Omega"
    nonper = np.flatnonzero(st == _core.NOT_PERIODIC)
    if nonper.size:
        out.append(
            f"{nonper.size} not periodic ({sym} {_fmt_list(omega[nonper])}): T is the "
            f"RMS over the windows after the first, spread between windows up to "
            f"{np.nanmax(res.spread_db[nonper]):.2g} dB")
    drift = np.flatnonzero(st == _core.NOT_CONVERGED)
    if drift.size:
        out.append(f"{drift.size} periodic but windows still drifting ({sym} "
                   f"{_fmt_list(omega[drift])}): increase max_windows")
    for code in _FAILED:
        idx = np.flatnonzero(st == code)
        if idx.size:
            out.append(f"{idx.size} {STATUS_NAMES[code]} ({sym} {_fmt_list(omega[idx])}): "
                       "T is NaN there")
    coarse = np.flatnonzero(np.array(res.statuses) == "under-resolved")
    if coarse.size:
        out.append(f"{coarse.size} under-resolved: T from the even and odd samples differ "
                   f"by more than tol_db (up to {np.nanmax(res.aliasing_db[coarse]):.2g} dB; "
                   f"{sym} {_fmt_list(omega[coarse])}): raise samples_per_period or "
                   "band_factor")
    ref = run.excitation_rms
    noref = [DIRECTIONS[d] for d in range(3) if np.all(ref[:, d] == 0)]
    if noref:
        out.append("T_" + ", T_".join(noref) + " NaN: the excitation has no force "
                   "component in that direction")
    out += list(res.motion_warnings)
    ms = res.multistability
    if ms is not None and np.any(ms.multistable):
        idx = np.flatnonzero(ms.multistable)
        with np.errstate(invalid="ignore"), _quiet():
            gap = np.nanmax(ms.db_max[idx] - ms.db_min[idx])
        out.append(f"{idx.size} multistable ({sym} {_fmt_list(omega[idx])}): starts "
                   f"({', '.join(ms.starts)}) reach different steady states, T differing by "
                   f"up to {gap:.3g} dB; db_worst / db_best hold the envelope")
    return out


def _point_statuses(run: SteadyStateRun):
    """Per-point statuses: the engine's, with periodic points that fail the sampling
    check (even against odd samples beyond tol_db) "under-resolved", never converged."""
    names = np.array(run.status_names, dtype=object)
    ok = ~np.isin(run.status, _FAILED + (_core.NOT_PERIODIC,))
    coarse = ok & (np.nan_to_num(run.aliasing_db) > run.settings.tol_db)
    names[coarse] = "under-resolved"
    return tuple(str(s) for s in names)


def _build(run: SteadyStateRun, units=None, multistability=None,
           elapsed=float("nan"), system=None) -> TransmissibilityResult:
    F = run.omega.size
    ref = run.excitation_rms
    idx = np.arange(F)
    last = np.clip(run.n_windows - 1, 0, None)
    rms = run.window_rms[idx, last]
    # not periodic: the long-run RMS over the windows after the first (equal lengths)
    nonper = (run.status == _core.NOT_PERIODIC) & (run.n_windows >= 2)
    for i in np.flatnonzero(nonper):
        rms[i] = np.sqrt(np.mean(run.window_rms[i, 1:run.n_windows[i]] ** 2, axis=0))
    failed = np.isin(run.status, _FAILED) | (run.n_windows < 1)
    with np.errstate(divide="ignore", invalid="ignore"):
        db = np.where(ref > 0, 20 * np.log10(rms / np.where(ref > 0, ref, 1.0)), np.nan)
        win_db = 20 * np.log10(run.window_rms / np.where(ref > 0, ref, 1.0)[:, None, :])
    db[failed] = np.nan
    # spread over the windows after the first (all windows when there are only two)
    nw = run.n_windows[:, None]
    k = np.arange(win_db.shape[1])[None, :]
    first = np.where(nw >= 3, 1, 0)
    inside = ((k >= first) & (k < nw))[..., None]
    with np.errstate(invalid="ignore"):
        hi = np.max(np.where(inside, win_db, -np.inf), axis=1)
        lo = np.min(np.where(inside, win_db, np.inf), axis=1)
        # (a direction whose force is exactly zero has -inf dB in every window: NaN)
        spread = np.where(((run.n_windows >= 2) & ~failed)[:, None], hi - lo, np.nan)
    spread[:, ~np.any(ref > 0, axis=0)] = np.nan
    period = np.where(failed, 0, run.period)
    periodic = period > 0
    statuses = _point_statuses(run)
    converged = np.array(statuses) == "converged"
    iso = run.isolator_rms.copy()
    iso[failed] = np.nan
    peak = run.peak_deflection.copy()
    peak[failed] = np.nan
    alias = run.aliasing_db.copy()
    alias[failed] = np.nan
    motion_warnings = ()
    if system is not None:
        # the motion against the model's range: cubic HSLDS laws within 5 % of their
        # three-spring law, rotations within 0.1 rad (their amplitude estimated as
        # sqrt(2) x the RMS over the final window, within a factor 0.8 to 1.4 of the peak)
        rot = np.sqrt(2.0) * run.state_rms[:, 3:6]
        rot[failed] = np.nan
        unit = "Omega" if units is None or not units.is_si else "omega"
        motion = motion_checks(system, peak, rot, labels=[
            f"{unit} {w:.4g}" for w in run.omega])
        # ``converged`` stays the engine's (the steady state was reached); the status
        # of a point beyond the model's range says "beyond validity"
        statuses = motion.statuses(statuses)
        motion_warnings = motion.warnings
    return TransmissibilityResult(
        omega=run.omega, db=db, converged=converged, periodic=periodic, period=period,
        spread_db=spread, statuses=statuses, isolator_rms=iso, peak_deflection=peak,
        aliasing_db=alias, steps=run.steps, rejected=run.rejected,
        nfev=run.nfev, sample_evals=run.sample_evals, transient_time=run.transient_time,
        window_time=run.window_time, n_windows=run.n_windows, protocol=run.protocol,
        solver=run.solver, settings=run.settings, run=run,
        units=UnitLabels.si() if units is None else units, multistability=multistability,
        elapsed=elapsed, motion_warnings=motion_warnings)


def _fmt_list(values, limit=6):
    s = ", ".join(f"{v:.4g}" for v in values[:limit])
    return s + (", ..." if len(values) > limit else "")


def settings_with(settings, options):
    """``settings`` (default :class:`SteadyStateSettings`) with the keyword ``options``
    replacing its fields; an unknown option name or a non-settings object is refused."""
    if settings is None:
        settings = SteadyStateSettings()
    if not isinstance(settings, SteadyStateSettings):
        raise ValueError(f"parameter 'settings' = {settings!r}: must be SteadyStateSettings")
    if options:
        names = {f.name for f in fields(SteadyStateSettings)}
        for k in options:
            if k not in names:
                raise ValueError(f"parameter '{k}' is unknown: the time-integration options are "
                                 f"{sorted(names)}")
        current = {f.name: getattr(settings, f.name) for f in fields(settings)}
        settings = SteadyStateSettings(**{**current, **options})
    return settings


def _progress_bar(progress, total):
    """``(callback, bar)``: a tqdm bar for ``progress=True``."""
    if progress is True:
        from tqdm.auto import tqdm

        bar = tqdm(total=total, desc="transmissibility", unit="pt")
        last = [0]

        def callback(done, n):
            bar.update(done - last[0])
            last[0] = done

        return callback, bar
    if progress is not None and not callable(progress):
        raise ValueError(f"parameter 'progress' = {progress!r}: must be callable or True")
    return progress, None


def _starts(system, excitation, w, protocol, initial, mode):
    """The jobs of one result: ``[(name, protocol, initial)]``, the asked protocol first.

    ``initial`` of "linear" is filled in by the caller; neighbour starts need the
    protocol's own final states and are added after it ran.
    """
    starts = [(protocol, protocol, initial)]
    if mode in ("protocols", "perturbed"):
        for p in ("rest", "sweep-up", "sweep-down"):
            if p != protocol:
                starts.append((p, p, None))
    if mode == "perturbed" and protocol != "linear":
        starts.append(("linear", "linear", None))
    return starts


def _linear_start(system, excitation, w):
    Q = linear_transmissibility(system, excitation, w).response
    return np.concatenate([Q.real, (1j * w[:, None] * Q).real], axis=1)


def _check_mode(multistability, system):
    if multistability not in MULTISTABILITY_MODES:
        raise ValueError(f"parameter 'multistability' = {multistability!r}: must be one of "
                         f"{tuple(MULTISTABILITY_MODES)}")
    if multistability == "auto":
        return "off" if system.is_linear else "protocols"
    return multistability


def transmissibility(system: System, excitation: Excitation, omega, protocol: str = "rest",
                     solver: TimeIntegrator | None = None, *,
                     settings: SteadyStateSettings | None = None, initial=None,
                     multistability: str = "auto", chunk_size=None, progress=None,
                     **options) -> TransmissibilityResult:
    """Force transmissibility ``T_x, T_y, T_z`` of a nonlinear system by time integration.

    Parameters
    ----------
    system : hslds.System
    excitation : hslds.Excitation
        Harmonic forces and moments at the centre of gravity (paper Eq. 14, 15), any
        complex amplitudes, or a rotating unbalance (``frequency_power = 2``).
    omega : array_like (F,)
        Excitation frequencies [rad/time unit] (paper: Omega = omega / omega_n), > 0.
    protocol : {"rest", "sweep-up", "sweep-down", "linear"}
        ``"rest"``: every point from rest, as the paper's ode45 runs (independent points,
        computed in parallel). ``"sweep-up"`` / ``"sweep-down"``: increasing / decreasing
        Omega, each point starting from the previous point's final state (jumps,
        hysteresis). ``"linear"``: every point from the steady state of the system
        linearised at rest (``linear_transmissibility``'s complex response).
    solver : TimeIntegrator, optional
        ``DormandPrince853(rtol, atol)`` (default: ``rtol=1e-4``, a uniform tolerance),
        ``DormandPrince(rtol, atol)``, ``Tsit5(rtol, atol)``, ``RK4(steps_per_period)`` or
        ``ScipyReference(method, rtol, atol)``.
    settings : SteadyStateSettings, optional
        Transient, windows, tolerance; ``**options`` override single fields
        (``tol_db=``, ``samples_per_period=``, ``max_windows=``, ``transient_time=``, ...).
    initial : array_like (12,), optional
        Sweeps only: state ``(q, q')`` at t = 0 of the first point (default rest), e.g.
        ``previous.run.y_end[i]`` to continue a sweep from point i of an earlier result.
    multistability : {"auto", "protocols", "perturbed", "off"}
        Evidence of coexisting steady states (:data:`MULTISTABILITY_MODES`). ``"auto"``
        (default): ``"protocols"`` for a nonlinear system (every point also from rest and
        along both sweeps, the sweeps side by side on two threads: about twice the
        time of one protocol), ``"off"`` for a linear one, which has one steady state.
        ``"perturbed"`` adds starts from the linear steady state and from both
        neighbouring frequencies' final states. Results: :attr:`~TransmissibilityResult.
        multistability`, ``multistable``, ``db_worst``, ``db_best``.
    chunk_size : int, optional
        Points per compiled call; progress and Ctrl-C act between chunks.
    progress : callable or True, optional
        ``progress(n_done, n_total)`` after each chunk (all starts counted), or True for
        a tqdm bar.

    Returns
    -------
    TransmissibilityResult

    Raises
    ------
    ValueError
        Bad input (Omega <= 0, NaN, empty grid, wrong types), before any integration.
    hslds.results.Interrupted
        On Ctrl-C (also importable as ``TransmissibilityInterrupted``); a
        KeyboardInterrupt whose ``.partial`` holds the points computed.

    Notes
    -----
    ``T_v = 20 log10(RMS(F_tv) / RMS(F_v))``, ``RMS(F_v) = |F_v(Omega)| / sqrt(2)``, with
    ``F_t`` the sum of the isolator forces on the foundation (paper Eq. 12-13) and the
    RMS over the final window of whole periods (over the windows after the first where
    the response is not periodic). ``T_v`` is NaN where the excitation has no
    force component along v (no reference); a pure moment excitation therefore has no
    finite T, though ``isolator_rms`` and ``harmonics`` are still computed.

    The transient (whole periods) follows from the slowest decay rate of the linearised
    damped system: long enough for a transient of the size of the response to fall
    below ``tol_db``; windows are about half a decay time long, successive windows are
    compared (residual extrapolated with the decay rate) and the stroboscopic map must
    close. Points that never become periodic (e.g. the QZS raft under eccentric
    excitation between about Omega 0.48 and 0.63, PHYSICS.md §3) are flagged with
    ``periodic = False`` and their ``spread_db``. Near its jumps the QZS raft has
    coexisting steady states; which one a start reaches is decided during the transient,
    integrated at full tolerance (docs/dynamics.md), and the multistability check shows
    the others.
    """
    return transmissibility_many([system], excitation, omega, protocol, solver,
                                 settings=settings, initial=None if initial is None
                                 else [initial], multistability=multistability,
                                 chunk_size=chunk_size, progress=progress,
                                 _single=True, **options)[0]


def transmissibility_many(systems, excitations, omega, protocol: str = "rest",
                          solver: TimeIntegrator | None = None, *,
                          settings: SteadyStateSettings | None = None, initial=None,
                          multistability: str = "auto", chunk_size=None, progress=None,
                          _single=False, **options) -> list:
    """:func:`transmissibility` for many systems in one compiled run (parameter studies).

    The set-up of each distinct System is done once, systems of equal array shapes run
    stacked in one call, and every point of every system (and of every multistability
    start) runs in parallel with the others. Each result equals, bit for bit,
    :func:`transmissibility` on its system alone.

    Parameters
    ----------
    systems : sequence of System (J,)
    excitations : Excitation or sequence of J
    omega : array_like (F,) or sequence of J grids
    initial : sequence of J entries (``None`` or (12,)), optional
        Sweeps: the first state of each system's sweep.
    protocol, solver, settings, multistability, chunk_size, progress, **options
        As for :func:`transmissibility` (``multistability="auto"`` decides per system).

    Returns
    -------
    list of TransmissibilityResult (J,)

    Raises
    ------
    ValueError
        Bad input, before any integration.
    hslds.results.Interrupted
        On Ctrl-C; ``.partial`` is the list of partial results.
    """
    t0 = time.perf_counter()
    if isinstance(systems, System):
        systems = [systems]
    systems = list(systems)
    J = len(systems)
    if J == 0:
        raise ValueError("parameter 'systems' is empty: give at least one System")
    for k, s in enumerate(systems):
        if not isinstance(s, System):
            name = "system" if _single else f"systems[{k}]"
            raise ValueError(f"parameter '{name}' = {s!r}: must be a hslds.System")
    if isinstance(excitations, Excitation):
        excs = [excitations] * J
    elif _single:
        raise ValueError(
            f"parameter 'excitation' = {excitations!r}: must be a hslds.Excitation (see "
            "hslds.paper.eccentric_excitation, Excitation.rotating_unbalance)")
    else:
        excs = list(excitations)
        if len(excs) != J or not all(isinstance(e, Excitation) for e in excs):
            raise ValueError(f"parameter 'excitations': must be one hslds.Excitation or one "
                             f"per system ({J})")
    if isinstance(omega, np.ndarray) and omega.ndim == 2:
        omega = list(omega)
    if isinstance(omega, (list, tuple)) and omega and np.ndim(omega[0]) == 1 and not _single:
        if len(omega) != J:
            raise ValueError(f"parameter 'omega' has {len(omega)} grids: must be one grid or "
                             f"one per system ({J})")
        grids = [check_frequencies(w) for w in omega]
    else:
        grids = [check_frequencies(omega)] * J
    if protocol not in PROTOCOLS:
        raise ValueError(f"parameter 'protocol' = {protocol!r}: must be one of "
                         f"{tuple(PROTOCOLS)}")
    solver = default_solver() if solver is None else solver
    if not isinstance(solver, TimeIntegrator):
        raise ValueError(
            f"parameter 'solver' = {solver!r}: must be a TimeIntegrator (DormandPrince853, "
            "DormandPrince, Tsit5, RK4, ScipyReference)")
    settings = settings_with(settings, options)
    inits = [None] * J if initial is None else list(initial)
    if len(inits) != J:
        raise ValueError(f"parameter 'initial' has {len(inits)} entries: must have one per "
                         f"system ({J})")
    if any(x is not None for x in inits) and not protocol.startswith("sweep"):
        raise ValueError(f"parameter 'initial' given with protocol {protocol!r}: only the "
                         "sweep protocols take a starting state")
    modes = [_check_mode(multistability, s) for s in systems]
    total = sum(g.size * (1 if m == "off" else 3 if m == "protocols" else 6)
                for g, m in zip(grids, modes, strict=True))
    callback, bar = _progress_bar(progress, total)

    # every (system, start) is one job of the engine, run together
    jobs = []   # (system index, start name, protocol, initial)
    for k in range(J):
        for name, p, ini in _starts(systems[k], excs[k], grids[k], protocol, inits[k],
                                    modes[k]):
            if p == "linear":
                ini = _linear_start(systems[k], excs[k], grids[k])
            jobs.append((k, name, p, ini))
    done = [0]

    def run_jobs(jobs_):
        base = done[0]

        def cb(n, _total):
            done[0] = base + n
            if callback is not None:
                callback(done[0], total)

        return steady_state_many([systems[k] for k, *_ in jobs_],
                                 [excs[k] for k, *_ in jobs_],
                                 [grids[k] for k, *_ in jobs_],
                                 protocol=[p for _, _, p, _ in jobs_], solver=solver,
                                 settings=settings, initial=[i for *_, i in jobs_],
                                 chunk_size=chunk_size,
                                 progress=None if callback is None else cb)

    runs = {}
    current = jobs
    try:
        for (k, name, _, _), run in zip(jobs, run_jobs(jobs), strict=True):
            runs[(k, name)] = run
        # a point whose windows ran out while its state still drifted one way (past a
        # fold) is continued with more windows, and a sweep's later points follow it
        current = []  # interrupted now: every job's run is kept as it was
        for k, name, p, ini in jobs:
            runs[(k, name)], _ = _settle_drifting(runs[(k, name)], systems[k], excs[k], p,
                                                  ini, solver, settings)
        # neighbour starts: from the final states of the asked protocol's neighbours
        extra = []
        for k in range(J):
            if modes[k] != "perturbed":
                continue
            main = runs[(k, protocol)]
            w = grids[k]
            srt = np.argsort(w, kind="stable")
            for name, shift in (("left neighbour", -1), ("right neighbour", 1)):
                y0 = np.zeros((w.size, 12))
                pos = np.clip(np.arange(w.size) + shift, 0, w.size - 1)
                good = ((np.arange(w.size) + shift == pos)
                        & (main.status[srt[pos]] < _core.DIVERGED))
                y0[srt[good]] = main.y_end[srt[pos[good]]]
                extra.append((k, name, "linear", y0))
        if extra:
            current = extra
            jobs = jobs + extra
            for (k, name, _, _), run in zip(extra, run_jobs(extra), strict=True):
                runs[(k, name)] = run
    except Interrupted as exc:
        for (k, name, _, _), run in zip(current, exc.partial if current else (),
                                        strict=True):
            runs.setdefault((k, name), run)
        results = _assemble(systems, jobs, runs, protocol, modes, t0)
        raise Interrupted(results[0] if _single else results, "transmissibility") from None
    finally:
        if bar is not None:
            bar.close()
    return _assemble(systems, jobs, runs, protocol, modes, t0)


#: windows over which a point's RMS must move one way to count as drifting (a state
#: lingering near an orbit that no longer exists, just past a fold), not as non-periodic
DRIFT_WINDOWS = 8
#: the last windows that must agree ten times better than all of them for a point that
#: settled late in its budget
SETTLED_WINDOWS = 4
#: the window budgets a drifting point is continued with, in turn (after the settings')
DRIFT_BUDGETS = (64, 256)


def _drifting(run) -> np.ndarray:
    """Points whose budget of windows ran out before they settled, but which are
    settling: periodic with windows still drifting, or not periodic with an RMS that
    moved one way over the last :data:`DRIFT_WINDOWS` windows or whose last
    :data:`SETTLED_WINDOWS` agree ten times better than all after the first (every
    direction that carries the response): a slow passage, typically just past a fold where the state
    lingers near the orbit that no longer exists. More windows settle them. A non-periodic
    response (quasi-periodic, chaotic) goes up and down and is left as it is."""
    out = run.status == _core.NOT_CONVERGED
    for i in np.flatnonzero(run.status == _core.NOT_PERIODIC):
        n = int(run.n_windows[i])
        if n < DRIFT_WINDOWS + 1:
            continue
        w = run.window_rms[i, n - DRIFT_WINDOWS - 1:n]
        # the directions that carry the response (not round-off in an unexcited one)
        moving = w[-1] > 1e-3 * w[-1].max()
        if not np.any(moving):
            continue
        d = np.diff(w[:, moving], axis=0)
        monotone = np.all((d > 0).all(axis=0) | (d < 0).all(axis=0))
        # or a transient that ended inside the budget: the last windows agree far better
        # than the windows after the first do (a stationary non-periodic response spreads
        # alike throughout)
        every = run.window_rms[i, 1:n][:, moving]
        tail = every[-SETTLED_WINDOWS:]
        settled = np.all(np.ptp(tail, axis=0) < 0.1 * np.ptp(every, axis=0))
        out[i] = bool(monotone or settled)
    return out


def _pad_to(a, n, axis=1):
    if a.shape[axis] >= n:
        return a
    width = [(0, 0)] * a.ndim
    width[axis] = (0, n - a.shape[axis])
    return np.pad(a, width)


def _point_arrays(run):
    """The names of ``run``'s per-point arrays (first axis: its frequencies)."""
    return [f.name for f in fields(run)
            if isinstance(getattr(run, f.name), np.ndarray)
            and getattr(run, f.name).ndim >= 1
            and getattr(run, f.name).shape[0] == run.omega.size]


def _splice(run, idx, new, order=None):
    """``run`` with the points ``idx`` replaced by the points ``order`` of ``new`` (all of
    them, in their order, by default); arrays sized by the window budget are padded."""
    from dataclasses import replace

    changes = {}
    for name in _point_arrays(run):
        a = getattr(run, name)
        b = getattr(new, name) if order is None else getattr(new, name)[order]
        if a.ndim >= 2 and a.shape[1] != b.shape[1]:
            n = max(a.shape[1], b.shape[1])
            a, b = _pad_to(a, n), _pad_to(b, n)
        a = a.copy()
        a[idx] = b
        changes[name] = a
    return replace(run, **changes)


def _settle_drifting(run, system, excitation, protocol, initial, solver, settings):
    """Continue the drifting points of ``run`` (:func:`_drifting`) with more windows, in
    turn :data:`DRIFT_BUDGETS`; along a sweep the rest of the sweep follows from the
    settled state. Returns the run and the list of (frequency, windows) continued."""
    continued = []
    for budget in (b for b in DRIFT_BUDGETS if b > settings.max_windows):
        drift = _drifting(run)
        if not drift.any():
            break
        more = settings_with(settings, {"max_windows": budget})
        w = run.omega
        if protocol.startswith("sweep"):
            order = np.argsort(w, kind="stable")
            if protocol == "sweep-down":
                order = order[::-1]
            pos = int(np.flatnonzero(drift[order])[0])
            tail = order[pos:]
            start = initial if pos == 0 else run.y_end[order[pos - 1]]
            new = steady_state_many([system], [excitation], [w[tail]], protocol=[protocol],
                                    solver=solver, settings=more, initial=[start])[0]
            # the engine orders the sweep itself: map its points back by frequency
            back = np.argsort(np.argsort(w[tail], kind="stable"), kind="stable")
            srt = np.argsort(new.omega, kind="stable")
            run = _splice(run, tail, new, srt[back])
            idx = tail
        else:
            idx = np.flatnonzero(drift)
            ini = None
            if initial is not None and np.ndim(initial) == 2:
                ini = np.asarray(initial)[idx]
            new = steady_state_many([system], [excitation], [w[idx]], protocol=[protocol],
                                    solver=solver, settings=more, initial=[ini])[0]
            run = _splice(run, idx, new)
        continued.append((w[drift], len(idx), more.max_windows))
        settings = more
    if continued:
        run.extra["drift_continued"] = [(np.asarray(f).tolist(), int(n), int(m))
                                        for f, n, m in continued]
    return run, continued


def _assemble(systems, jobs, runs, protocol, modes, t0):
    """One result per system from its starts' runs."""
    out = []
    el = time.perf_counter() - t0
    for k, system in enumerate(systems):
        names = [name for kk, name, _, _ in jobs if kk == k and (k, name) in runs]
        main = runs.get((k, protocol))
        if main is None:  # interrupted before the job existed: nothing to report
            continue
        ms = None
        if modes[k] != "off" and len(names) > 1:
            res = [_build(runs[(k, n)], system.units) for n in names]
            ms = _multistability(modes[k], names, res, MULTISTABILITY_DB)
        out.append(_build(main, system.units, ms, el, system=system))
    return out


